#!/usr/bin/env bash
# Runs the engine benchmarks and the PyTorch reference in one go and prints both.
# Usage: bench/run_autodiff.sh [build-dir]   (build with -DPELVIMESH_BENCH=ON first)
set -euo pipefail
build=${1:-build/release}
here=$(cd "$(dirname "$0")" && pwd)
echo "== pelvimesh (bench_autodiff)"
"$build/bench/bench_autodiff" --benchmark_counters_tabular=true
echo "== PyTorch $(/usr/bin/python3 -c 'import torch; print(torch.__version__)') (torch_autodiff.py)"
/usr/bin/python3 "$here/torch_autodiff.py"
