#!/usr/bin/env bash
# run_fuzzers.sh BUILD_DIR (ci | SECONDS) [PARALLEL]: runs every fuzz_<target> of BUILD_DIR,
# PARALLEL at a time, from the generated seeds and the kept crashers (tests/fuzz/crashers/<target>).
#   ci       a fixed number of executions per target (the table below, ~20-30 s each on a CI
#            machine) from an empty corpus with a fixed seed: the same inputs on every machine, so
#            a run that passes here passes in CI. The gate of .ci/run.
#   SECONDS  a search for that long per target on a corpus that grows across runs
#            (BUILD_DIR/corpus/<target>), with a new seed each time: how new findings are made.
# Prints the executions of each; exits 1 on any finding, whose input is kept in
# BUILD_DIR/findings/ (add it to tests/fuzz/crashers/<target>/ once fixed).
set -uo pipefail
build=$1 mode=$2 parallel=${3:-2}
here=$(cd "$(dirname "$0")" && pwd)
bin=$build/tests/fuzz
# Executions per target in ci mode: about 60 % of what a 40 s search made on the CI machine.
declare -A ci_runs=([gzip]=25000 [json]=400000 [model_config]=600000 [nifti]=18000 [obj]=300000 [off]=600000
                    [param_file]=1200000 [ply]=400000 [stl]=150000 [training_set]=12000 [vtk]=500000)
rm -rf "$build/seeds" "$build/logs"
mkdir -p "$build/findings" "$build/logs"
"$bin/pelvimesh_fuzz_seeds" "$build/seeds" >/dev/null || exit 1
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions="$here/../../.ci/lsan.supp":print_suppressions=0

run_one() {  # run_one TARGET
  local t=$1 corpus limit
  if [ "$mode" = ci ]; then
    corpus=$build/ci_corpus/$t
    rm -rf "$corpus"
    # Without these, two runs of one seed part after ~1 s: -use_cmp=0 (the comparison operands
    # it would splice into inputs include heap addresses), -entropic=0 and -reload=0 (the
    # clock). With them, two runs make the same corpus byte for byte.
    limit=(-runs="${ci_runs[$t]:?no ci run count for fuzz target $t in run_fuzzers.sh}" -seed=1 -use_cmp=0
           -entropic=0 -reload=0)
  else
    corpus=$build/corpus/$t
    limit=(-max_total_time="$mode")
  fi
  mkdir -p "$corpus"
  local dirs=("$corpus" "$build/seeds/$t")
  [ -d "$here/crashers/$t" ] && dirs+=("$here/crashers/$t")
  local start=$SECONDS
  "$bin/fuzz_$t" "${limit[@]}" -print_final_stats=1 -timeout=20 -rss_limit_mb=2048 \
    -malloc_limit_mb=1024 -max_len=65536 -artifact_prefix="$build/findings/$t-" "${dirs[@]}" \
    >"$build/logs/$t.log" 2>&1
  local rc=$?
  local runs
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/logs/$t.log" | grep -o '[0-9]*$')
  if [ $rc -eq 0 ]; then
    printf 'fuzz %-13s %10s executions in %s s, no finding\n' "$t" "${runs:-?}" "$((SECONDS - start))"
  else
    printf 'fuzz %-13s FINDING after %s executions (log: %s):\n' "$t" "${runs:-?}" "$build/logs/$t.log"
    grep -m 5 -E 'ERROR|runtime error|terminate|Assertion|fuzz check' "$build/logs/$t.log" | sed 's/^/    /'
  fi
  return $rc
}

targets=()
for f in "$bin"/fuzz_*; do targets+=("$(basename "$f" | sed 's/^fuzz_//')"); done
failed=0
pids=()
for t in "${targets[@]}"; do
  run_one "$t" &
  pids+=($!)
  if [ ${#pids[@]} -ge "$parallel" ]; then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || failed=1; done
exit $failed
