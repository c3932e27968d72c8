#!/usr/bin/env bash
# The export's round trip through a real renderer (issue 18, docs/export.md): each model exported
# with a scene (off-centre objects, a mesh and a sphere, two coloured point lights and a sun, a
# non-square image) to Blender, rendered to EXR by Debian's blender (Cycles: box filter, no
# denoiser, seed 0), then `matfit compare --spp 64` against matfit's own render of the same scene
# and material: the relative RMS over the object, into OUT/roundtrip.csv.
#   tools/blender_roundtrip.sh MATFIT OUT [SAMPLES] [--assert]
# --assert fails on Lambertian > 2%, plastic > 3% (the issue's targets), Phong > 25% and the dipole
# > 60% (sanity bounds of the approximations). Exit 77 (skipped) without blender.
set -euo pipefail
cd "$(dirname "$0")/.."
MATFIT=$1
OUT=$2
SAMPLES=${3:-512}
ASSERT=${4:-}
if ! command -v blender > /dev/null; then
  echo "blender_roundtrip: blender is not installed (scripts/install-deps.sh --with-blender); skipped"
  exit 77
fi
SCENE=tests/data/export/roundtrip.json
rm -rf "$OUT"
mkdir -p "$OUT"
declare -A MATERIAL=(
  [lambertian]='{"model": "phong", "kd": [0.15, 0.2, 0.25], "ks": 0, "b_deg": 10}'
  [plastic]='{"model": "plastic", "kd": [0.5, 0.3, 0.2], "alpha": 0.08, "eta": 1.5}'
  [phong]='{"model": "phong", "kd": [0.12, 0.09, 0.06], "ks": 0.35, "b_deg": 12}'
  [dipole]='{"preset": "marble", "sigma_a": [0.05, 0.1, 0.3]}'
)
declare -A LIMIT=([lambertian]=2 [plastic]=3 [phong]=25 [dipole]=60)
echo "model,relative_rms_percent,blender_samples,blender_ms" > "$OUT/roundtrip.csv"
status=0
for model in lambertian plastic phong dipole; do
  m=${MATERIAL[$model]}
  samples=$SAMPLES
  [ "$model" = dipole ] && samples=$((SAMPLES / 2))  # the random walk is slower; its noise is not asserted
  "$MATFIT" export "$m" --to blender --scene "$SCENE" -o "$OUT/$model" 2> "$OUT/$model.warnings" > /dev/null
  start=$(date +%s%N)
  blender -b --python-exit-code 1 --python "$OUT/$model/scene.py" -- --render "$OUT/$model/cycles.exr" \
    --samples "$samples" > "$OUT/$model/blender.log" 2>&1 || { cat "$OUT/$model/blender.log"; exit 1; }
  ms=$((($(date +%s%N) - start) / 1000000))
  spp=64
  [ "$model" = dipole ] && spp=4  # matfit's translucent tables grow with the samples per pixel
  line=$("$MATFIT" compare "$SCENE" "$OUT/$model/cycles.exr" --material "$m" --spp $spp -o "$OUT/$model/compare")
  rms=$(echo "$line" | head -n 1 | sed -n 's/.*relative RMS \([0-9.]*\)%.*/\1/p')
  echo "$model,$rms,$samples,$ms" >> "$OUT/roundtrip.csv"
  echo "blender_roundtrip: $model: relative RMS $rms% (limit ${LIMIT[$model]}%, Cycles $samples spp, ${ms} ms)"
  if [ -n "$ASSERT" ] && ! echo "$rms ${LIMIT[$model]}" | awk '{exit !($1 <= $2)}'; then
    echo "blender_roundtrip: FAIL: $model: $rms% > ${LIMIT[$model]}%"
    status=1
  fi
done
exit $status
