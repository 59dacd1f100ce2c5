#!/usr/bin/env bash
# The main job's speed: `pelvimesh reconstruct` on a generated 3-organ phantom subject, surfaces +
# tets, with the bundled model, repeated; wall time of the whole command and its split (from the
# JSON summary), per thread count.
# Usage: bench/run_reconstruct.sh [build-dir] [repetitions] [model]
set -euo pipefail
build=${1:-build/release}
reps=${2:-5}
model=${3:-}
pelvimesh="$build/pelvimesh"
work=$(mktemp -d "${TMPDIR:-/tmp}/pelvimesh_bench_reconstruct.XXXXXX")
trap 'rm -rf "$work"' EXIT
echo "== load before: $(uptime)"
"$pelvimesh" phantom --subjects 1 --seed 11 -o "$work/cohort" >/dev/null
labels=$(ls "$work"/cohort/P*/labels.nii.gz | head -n 1)
model_args=()
[ -n "$model" ] && model_args=(--model "$model")
for threads in 2 1; do
  for r in $(seq "$reps"); do
    rm -rf "$work/out"
    start=$(date +%s.%N)
    "$pelvimesh" reconstruct "$labels" --labels bladder=1,uterus=2,rectum=3 --out-dir "$work/out" \
      --tetra "$work/out/model.msh" --json "$work/out/summary.json" --threads "$threads" "${model_args[@]}" >/dev/null
    end=$(date +%s.%N)
    /usr/bin/python3 - "$work/out/summary.json" "$threads" "$(echo "$end - $start" | bc)" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); threads = sys.argv[2]; wall = float(sys.argv[3])
o = s["organs"]
split = {k: sum(x["seconds"][k] for x in o) for k in ("input", "network", "start_distance", "refinement", "checks")}
net = max(x["seconds"]["network"] for x in o)
print(f"threads {threads}: wall {wall:.2f} s | read {s['seconds']['read']:.2f} | per-organ sums: input {split['input']:.2f} "
      f"network {split['network']:.3f} (max/organ {net*1000:.0f} ms) start distance {split['start_distance']:.2f} refinement {split['refinement']:.2f} checks {split['checks']:.2f} "
      f"| contacts {s['seconds']['contacts']:.2f} | tets {s['seconds']['tets']:.2f} | fe_ready {s['fe_ready']}")
PY
  done
done
echo "== load after: $(uptime)"
