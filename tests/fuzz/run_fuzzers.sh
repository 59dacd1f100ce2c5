#!/usr/bin/env bash
# run_fuzzers.sh BUILD_DIR SECONDS [PARALLEL]: runs every fuzz_<target> of BUILD_DIR for SECONDS
# each, PARALLEL at a time, on a corpus that starts from the generated seeds and the kept
# crashers (tests/fuzz/crashers/<target>) and grows across runs (BUILD_DIR/corpus/<target>).
# Prints the executions of each; exits 1 on any finding, whose input is kept in
# BUILD_DIR/findings/ (add it to tests/fuzz/crashers/<target>/ once fixed).
set -uo pipefail
build=$1 seconds=$2 parallel=${3:-2}
here=$(cd "$(dirname "$0")" && pwd)
bin=$build/tests/fuzz
rm -rf "$build/seeds" "$build/logs"
mkdir -p "$build/findings" "$build/logs"
"$bin/pelvimesh_fuzz_seeds" "$build/seeds" >/dev/null || exit 1
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions="$here/../../.ci/lsan.supp":print_suppressions=0

run_one() {  # run_one TARGET
  local t=$1 corpus=$build/corpus/$1
  mkdir -p "$corpus"
  local dirs=("$corpus" "$build/seeds/$t")
  [ -d "$here/crashers/$t" ] && dirs+=("$here/crashers/$t")
  "$bin/fuzz_$t" -max_total_time="$seconds" -print_final_stats=1 -timeout=20 -rss_limit_mb=2048 \
    -malloc_limit_mb=1024 -max_len=65536 -artifact_prefix="$build/findings/$t-" "${dirs[@]}" \
    >"$build/logs/$t.log" 2>&1
  local rc=$?
  local runs
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/logs/$t.log" | grep -o '[0-9]*$')
  if [ $rc -eq 0 ]; then
    printf 'fuzz %-13s %10s executions in %s s, no finding\n' "$t" "${runs:-?}" "$seconds"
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
names=()
for t in "${targets[@]}"; do
  run_one "$t" &
  pids+=($!)
  names+=("$t")
  if [ ${#pids[@]} -ge "$parallel" ]; then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || failed=1; done
exit $failed
