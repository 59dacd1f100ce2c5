#!/usr/bin/env bash
# The fidelity table of docs/fidelity.md in one run: every organ (the three real HRA meshes and
# SUBJECTS phantom test subjects x 3 organs) rasterised as a sagittal MRI mask at PLACEMENTS slice
# placements (bench_fidelity), reconstructed by pelvimesh (the fit's default, slice
# interpolation, the in-house windowed sinc), then judged with the peers by the independent
# ../shared/peers/peer_fidelity.py: its own marching cubes, the 3D Slicer pipeline and the
# PyTorch3D recipe (2000 iterations, ~1-2 min a mask; cached by mask and truth hashes in
# OUT/peer_cache, so a rerun with other pelvimesh code only reruns our rows).
# Usage: [METHODS=a,b,...] bench/run_fidelity.sh [build-dir] [out-dir] [subjects] [placements] [peer-filter]
#   peer-filter: a regular expression on the case folders the PyTorch3D peer runs on (default
#   "hra_": the real organs; "." for every case)
# Needs Debian's python3-vtk9 python3-nibabel python3-scipy python3-torch (run with /usr/bin/python3).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-build/release}
out=${2:-fidelity_run}
subjects=${3:-10}
placements=${4:-8}
filter=${5:-hra_}
shared=${PELVIMESH_SHARED_DATA:-$here/../../shared/data}
methods=${METHODS:-"mc+windowed-sinc,interpolated,fit default"}
mkdir -p "$out"
echo "== $(date -u +%FT%TZ) $(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown), load: $(uptime)"
"$build/bench/bench_fidelity" "$shared" --subjects "$subjects" --placements "$placements" --out "$out/cases" \
  --methods "$methods" >"$out/bench.md" 2>"$out/bench.log"
/usr/bin/python3 "$here/fidelity_peers.py" peers "$out/cases" --cache "$out/peer_cache" --match "$filter" --torch-iterations 2000
/usr/bin/python3 "$here/fidelity_peers.py" judge "$out/cases"
/usr/bin/python3 "$here/fidelity_peers.py" table "$out/cases" --cache "$out/peer_cache" >"$out/table.md"
echo "== $(date -u +%FT%TZ) done: $out/table.md"
cat "$out/table.md"
