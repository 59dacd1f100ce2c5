#!/usr/bin/env bash
# One training step of the default network (forward + loss + backward + Adam, batch 8) against
# the PyTorch peer of the same architecture, side by side in one run: the same inputs, graphs and
# initial weights (bench_train_step export), a parity check of the peer (outputs, loss and
# gradients equal to the engine's), then interleaved repetitions of both on 2 threads, and the
# ratio of samples/s per repetition (engine / the faster peer configuration of that repetition).
#
# Usage: bench/run_train_step.sh [build-dir] [repetitions] [steps] [threads]
# The peer uses OpenBLAS when PEER_BLAS_DIR (default: Debian libopenblas0-pthread's directory)
# holds a libblas.so.3: Debian's python3-torch is built against the generic libblas.so.3, which is
# the reference BLAS (~2 GFLOP/s) unless an optimised one is installed, and would make the peer
# several times slower than PyTorch on a usual install.
set -euo pipefail
build=${1:-build/release}
reps=${2:-3}
steps=${3:-5}
threads=${4:-2}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
inputs=$work/inputs.bin
blas=${PEER_BLAS_DIR:-/usr/lib/x86_64-linux-gnu/openblas-pthread}

peer() {
  if [ -e "$blas/libblas.so.3" ]; then
    LD_LIBRARY_PATH="$blas" OPENBLAS_NUM_THREADS=1 /usr/bin/python3 -W ignore "$here/torch_model_peer.py" "$@"
  else
    /usr/bin/python3 -W ignore "$here/torch_model_peer.py" "$@"
  fi
}

echo "== load before: $(uptime)"
"$build/bench/bench_train_step" export "$inputs"
if [ -e "$blas/libblas.so.3" ]; then echo "== peer BLAS: $blas (OpenBLAS, 1 BLAS thread; PyTorch intra-op threads: $threads)"
else echo "== peer BLAS: Debian's default libblas.so.3 ($blas not found: install libopenblas0-pthread for a fair peer)"; fi
echo "== parity"
peer check "$inputs"
echo "== $reps repetitions of $steps steps, $threads threads"
log=$work/log
for ((r = 1; r <= reps; ++r)); do
  "$build/bench/bench_train_step" time --threads "$threads" --steps "$steps" | sed "s/^/rep=$r /" | tee -a "$log"
  for batching in batched per-sample; do
    peer time "$inputs" --threads "$threads" --steps "$steps" --batching "$batching" | sed "s/^/rep=$r /" | tee -a "$log"
  done
done
echo "== load after: $(uptime)"
echo "== ratio of samples/s (engine / faster peer) per repetition"
awk '{ for (i = 1; i <= NF; ++i) { split($i, kv, "="); v[kv[1]] = kv[2] }
       r = v["rep"]; s = v["samples_per_s"] + 0
       if (v["engine"] == "pelvimesh") ours[r] = s; else if (s > peer[r]) peer[r] = s }
     END { for (r = 1; r in ours; ++r) printf "rep %d: %.1f / %.1f samples/s = %.2fx\n", r, ours[r], peer[r], ours[r] / peer[r] }' "$log" |
  tee "$work/ratios"
sort -t= -k2 -n "$work/ratios" | awk '{ x[NR] = $NF } END { printf "median ratio %s over %d repetitions\n", x[int((NR + 1) / 2)], NR }'
