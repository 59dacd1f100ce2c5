#!/usr/bin/env bash
# One iteration of the shared objective against the PyTorch peer, in one run.
# Usage: bench/run_objective.sh [build-dir] [iterations]
set -euo pipefail
build=${1:-build/release}
iterations=${2:-200}
shared=$(cd "$(dirname "$0")/../.." && pwd)/shared
echo "== load before: $(uptime)"
echo "== pelvimesh (bench_objective)"
"$build/bench/bench_objective"
# The peer's ms_per_iter is wall time over its loop (a fit from the sphere: compare with
# fit_from_sphere's ms_per_step); its process CPU time is printed too, for loaded machines
# (CPU per iteration = the difference to a 1-iteration run, divided by iterations - 1).
for threads in 1 2; do
  for n in 1 "$iterations"; do
    echo "== PyTorch peer, $threads thread(s): $shared/peers/peer_torch_deform.py $n 4 $threads"
    /usr/bin/time -f "peer process: %U s user + %S s sys, %e s wall" \
      /usr/bin/python3 "$shared/peers/peer_torch_deform.py" "$n" 4 "$threads"
  done
done
echo "== load after: $(uptime)"
