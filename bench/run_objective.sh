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
for threads in 1 2; do
  echo "== PyTorch peer, $threads thread(s): $shared/peers/peer_torch_deform.py $iterations 4 $threads"
  /usr/bin/python3 "$shared/peers/peer_torch_deform.py" "$iterations" 4 "$threads"
done
echo "== load after: $(uptime)"
