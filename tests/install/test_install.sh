#!/usr/bin/env bash
# The installed package as another project uses it: `cmake --install` into a fresh prefix, the
# examples configured on their own with find_package(pelvimesh), built, and the reconstruction
# example run on a generated phantom subject with the installed (bundled) model.
#   test_install.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d "${TMPDIR:-/tmp}/pelvimesh_test_install.XXXXXX")
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
test -x "$work/prefix/bin/pelvimesh"
test -f "$work/prefix/share/pelvimesh/models/pelvimesh.pmw"
test -f "$work/prefix/lib/cmake/pelvimesh/pelvimeshConfig.cmake"
cmake -S "$source/examples" -B "$work/examples" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/examples" --target example_reconstruct_organ -j2 >/dev/null
# The example links pelvimesh::recon only: neither Gmsh nor the phantom library.
if ldd "$work/examples/example_reconstruct_organ" | grep -q gmsh; then
  echo "example_reconstruct_organ links Gmsh" >&2
  exit 1
fi
"$work/prefix/bin/pelvimesh" phantom --subjects 1 --seed 3 -o "$work/cohort" >/dev/null
labels=$(ls "$work"/cohort/P*/labels.nii.gz | head -n 1)
# The installed CLI finds the installed model without configuration, and so does the example.
(cd "$work" && env -u PELVIMESH_MODEL "$work/examples/example_reconstruct_organ" "$labels" 1 bladder "$work/bladder.stl")
"$work/prefix/bin/pelvimesh" info "$work/bladder.stl" | grep -q "FE-ready"
(cd "$work" && env -u PELVIMESH_MODEL "$work/prefix/bin/pelvimesh" reconstruct "$labels" --labels bladder=1,uterus=2,rectum=3 \
   --out-dir "$work/patient" --json "$work/patient.json" 2>/dev/null)
for organ in bladder uterus rectum; do test -s "$work/patient/$organ.stl"; done
grep -q "share/pelvimesh/models/pelvimesh.pmw" "$work/patient.json"
echo "install test: ok"
