#!/bin/sh
# Paper Table 3 on this machine: tet quality (SICN min, mean of the 10 worst, SIGE min, gamma min,
# inverted, time) of marching cubes + Laplacian / Taubin / HC surfaces and of the cold-start fit,
# same Gmsh settings (pelvimesh tetra defaults, i.e. with surface preparation and tet
# improvement), for the three real HRA meshes rasterised as sagittal masks and a few phantom
# subjects. Prints a markdown table.
#
#   bench/run_tetra.sh [BUILD_DIR] [WORK_DIR] [ITERATIONS]
# Fits take ~5 s each at 1000 iterations (the default); set ITERATIONS lower for a quick run.
set -eu
BUILD=${1:-build}
WORK=${2:-/tmp/pelvimesh_bench_tetra}
ITER=${3:-1000}
P="$BUILD/pelvimesh"
DATA=$(dirname "$0")/../../shared/data/real/meshes
[ -d "$DATA" ] || DATA=/work/shared/data/real/meshes
mkdir -p "$WORK"
cases=""
for o in hra_male_bladder hra_female_uterus hra_male_rectum; do
  "$P" rasterize --sagittal-mri "$DATA/$o.stl" -o "$WORK/$o.nii.gz" --force > /dev/null
  cases="$cases $o:1"
done
"$P" phantom -n 2 --seed 7 -o "$WORK/phantom" --force > /dev/null
for nii in $(find "$WORK/phantom" -name '*.nii.gz' | sort | head -2); do
  base=phantom_$(basename "$(dirname "$nii")")
  cp "$nii" "$WORK/$base.nii.gz"
  cases="$cases $base:1 $base:3"
done
echo "| case | surface | SICN min | SICN mean 10 worst | SIGE min | gamma min | inverted | tets | tetra s |"
echo "|---|---|---|---|---|---|---|---|---|"
for c in $cases; do
  name=${c%:*}; label=${c#*:}
  for m in laplacian taubin hc fit; do
    surf="$WORK/${name}_l${label}_$m.stl"
    if [ "$m" = fit ]; then
      "$P" fit "$WORK/$name.nii.gz" --label "$label" --iterations "$ITER" -o "$surf" --force > /dev/null 2>&1 || { echo "| $name:$label | $m | fit failed | | | | | | |"; continue; }
    else
      "$P" surface "$WORK/$name.nii.gz" --label "$label" --smooth "$m" -o "$surf" --force > /dev/null 2>&1
    fi
    q="$WORK/${name}_l${label}_$m.json"
    if "$P" tetra "$surf" -o "$WORK/${name}_l${label}_$m.msh" --quality "$q" --force > /dev/null 2> "$WORK/err.txt"; then
      python3 - "$q" "$name:$label" "$m" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
print("| %s | %s | %.3f | %.3f | %.3f | %.3f | %d | %d | %.2f |" % (sys.argv[2], sys.argv[3], j["sicn"]["min"],
      j["sicn"]["mean_worst10"], j["sige"]["min"], j["gamma"]["min"], j["inverted"], j["tets"], j["seconds"]))
PY
    else
      echo "| $name:$label | $m | refused: $(head -c 90 "$WORK/err.txt" | tr '\n|' '  ') | | | | | | |"
    fi
  done
done
