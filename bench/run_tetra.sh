#!/bin/sh
# Paper Table 3 on this machine: tet quality (SICN min, mean of the 10 worst, SIGE min, gamma min,
# inverted, tets, time of `pelvimesh tetra`) of marching cubes + Laplacian / Taubin / HC surfaces
# (METHOD.md §6 defaults) and of the cold-start fit, same Gmsh settings (pelvimesh tetra's
# defaults: surface remeshing + Gmsh Delaunay + tet improvement; TETRA_ARGS adds options), for the three real HRA meshes
# rasterised as sagittal masks and phantom subjects. Two cases run at a time. Prints markdown.
#
#   bench/run_tetra.sh [BUILD_DIR] [WORK_DIR] [ITERATIONS] [PHANTOMS]
# defaults: build, /tmp/pelvimesh_bench_tetra, 1000 fit iterations, 1 phantom subject
# (bladder, uterus, rectum); METHODS="fit" runs only the fit rows. Takes ~8 min on 2 cores: Gmsh on the marching-cubes surfaces
# (up to ~1M tets for a phantom bladder) dominates; the fit rows take ~2-5 s each.
set -eu
BUILD=${1:-build}
WORK=${2:-/tmp/pelvimesh_bench_tetra}
ITER=${3:-1000}
PHANTOMS=${4:-1}
P="$(cd "$BUILD" && pwd)/pelvimesh"
DATA="$(cd "$(dirname "$0")/../.." && pwd)/shared/data/real/meshes"
mkdir -p "$WORK/rows"
rm -f "$WORK"/rows/*
jobs=""
for o in hra_male_bladder hra_female_uterus hra_male_rectum; do
  "$P" rasterize --sagittal-mri "$DATA/$o.stl" -o "$WORK/$o.nii.gz" --force > /dev/null
  jobs="$jobs $o:1"
done
"$P" phantom -n "$PHANTOMS" --seed 7 -o "$WORK/phantom" --force > /dev/null
for nii in $(find "$WORK/phantom" -name 'labels.nii.gz' | sort); do
  base=phantom_$(basename "$(dirname "$nii")")
  cp "$nii" "$WORK/$base.nii.gz"
  jobs="$jobs $base:1 $base:2 $base:3"
done

one_case() {  # NAME:LABEL METHOD -> one markdown row in rows/
  name=${1%:*}; label=${1#*:}; m=$2
  stem="$WORK/${name}_l${label}_$m"
  row="$WORK/rows/$(printf '%s_%s_%s' "$name" "$label" "$m")"
  if [ "$m" = fit ]; then
    "$P" fit "$WORK/$name.nii.gz" --label "$label" --iterations "$ITER" --threads 1 -o "$stem.stl" --force > /dev/null 2>&1 ||
      { echo "| $name:$label | $m | fit failed | | | | | | | | |" > "$row"; return; }
  else
    "$P" surface "$WORK/$name.nii.gz" --label "$label" --smooth "$m" -o "$stem.stl" --force > /dev/null 2>&1
  fi
  # shellcheck disable=SC2086
  if "$P" tetra "$stem.stl" -o "$stem.msh" --quality "$stem.json" --force ${TETRA_ARGS:-} > /dev/null 2> "$stem.err"; then
    python3 - "$stem.json" "$name:$label" "$m" > "$row" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
imp = j["improvement"]
s = (imp["surface_prep"] or [{}])[0]
prep = "%.1f -> %.1f | %.2f / %.3f" % (s["min_angle_before_deg"], s["min_angle_after_deg"], s["hausdorff_mm"],
                                       s["mean_distance_mm"]) if s else "- | -"
print("| %s | %s | %.3f | %.3f | %.3f | %.3f | %d | %d | %s | %.2f (%.2f / %.2f / %.2f) |" % (sys.argv[2], sys.argv[3],
      j["sicn"]["min"], j["sicn"]["mean_worst10"], j["sige"]["min"], j["gamma"]["min"], j["inverted"], j["tets"], prep,
      j["seconds"], imp["seconds_prep"], imp["seconds_gmsh"], imp["seconds_improve"]))
PY
  else
    echo "| $name:$label | $m | refused: $(head -c 70 "$stem.err" | tr '\n|' '  ')... | | | | | | | | |" > "$row"
  fi
}

METHODS=${METHODS:-laplacian taubin hc fit}
for c in $jobs; do for m in $METHODS; do echo "$c $m"; done; done > "$WORK/jobs.txt"
n=0
while read -r c m; do
  one_case "$c" "$m" &
  n=$((n + 1))
  if [ $((n % 2)) -eq 0 ]; then wait; fi
done < "$WORK/jobs.txt"
wait
echo "| case | surface | SICN min | SICN mean 10 worst | SIGE min | gamma min | inverted | tets | surface min angle deg | prep Hausdorff / mean mm | tetra s (prep / gmsh / improve) |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
while read -r c m; do cat "$WORK/rows/$(printf '%s_%s_%s' "${c%:*}" "${c#*:}" "$m")"; done < "$WORK/jobs.txt"
