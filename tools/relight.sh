#!/bin/sh
# Relighting validation on real photographs (docs/real-data.md): fit a Lambertian baseline (Phong
# with ks = 0), Phong, the layered plastic model, and plastic with a fitted ambient light to one
# photograph of a DiLiGenT-style folder, and plastic with and without ambient light jointly to the
# photographs of JOINT (issue 17: one capture, several views), then predict every photograph in
# the folder under its own light and compare (the fit's Y'CbCr error over the mask, clipped pixels
# left out). Writes OUT/relight.csv and, with matplotlib, OUT/relight.png. SHAPE: the geometry,
# normal_map (the folder's normals) or sphere (the sphere of the mask's silhouette, the mask
# restricting fits and comparisons: import-diligent --shape, docs/real-data.md).
#
#   tools/relight.sh [FOLDER [TRAIN [OUT [JOINT [SHAPE]]]]]
#   (default scenes/diligent-ball 052 relight-out 019,052,091 normal_map)
#   MATFIT=path/to/matfit tools/relight.sh ...
set -eu
M=${MATFIT:-build/matfit}
FOLDER=${1:-scenes/diligent-ball}
TRAIN=${2:-052}
OUT=${3:-relight-out}
JOINT=${4:-019,052,091}
SHAPE=${5:-normal_map}
PY=${MATFIT_PYTHON:-/usr/bin/python3}
MASK=""
[ "$SHAPE" = sphere ] && MASK="--mask $FOLDER/mask.png"
mkdir -p "$OUT"
"$M" import-diligent "$FOLDER" --image "$TRAIN" --shape "$SHAPE" -o "$OUT/scene-$TRAIN.json" > /dev/null
fit() {  # NAME FLAGS...
    name=$1
    shift
    # shellcheck disable=SC2086
    "$M" fit "$OUT/scene-$TRAIN.json" "$FOLDER/$TRAIN.png" --target-encoding linear $MASK --quiet --force "$@" -o "$OUT/$name" |
        sed -n "s/^image error/$name: image error/p"
}
fit lambertian --fix ks=0
fit phong
fit plastic --model plastic
fit plastic-ambient --model plastic --fit-ambient
"$M" import-diligent "$FOLDER" --image "$JOINT" --shape "$SHAPE" -o "$OUT/joint.json" > /dev/null
joint() {  # NAME FLAGS...
    name=$1
    shift
    "$M" fit --capture "$OUT/joint.json" --quiet --force "$@" -o "$OUT/$name" | sed -n "s/^image error/$name: image error/p"
}
joint joint-plastic --model plastic
joint joint-plastic-ambient --model plastic --fit-ambient
# The fitted ambient radiance as --ambient's R,G,B (result.json's ambient_r, ambient_g, ambient_b).
ambient_of() {
    "$PY" -c "import json, sys; p = json.load(open(sys.argv[1]))['parameters']; print(','.join(repr(p['ambient_' + c]) for c in 'rgb'))" "$1"
}
AMBIENT=$(ambient_of "$OUT/plastic-ambient/result.json")
JOINT_AMBIENT=$(ambient_of "$OUT/joint-plastic-ambient/result.json")
error() { sed -n 's/^error \([^ ]*\) .*/\1/p'; }
echo "photograph,lambertian_error,phong_error,plastic_error,plastic_ambient_error,joint_plastic_error,joint_plastic_ambient_error,clipped_pixels" > "$OUT/relight.csv"
for photo in "$FOLDER"/*.png; do
    name=$(basename "$photo" .png)
    grep -qx "$name.png" "$FOLDER/filenames.txt" || continue   # Normal_gt.png, mask.png
    "$M" import-diligent "$FOLDER" --image "$name" --shape "$SHAPE" -o "$OUT/scene-$name.json" > /dev/null
    line="$name"
    for model in lambertian phong plastic plastic-ambient joint-plastic joint-plastic-ambient; do
        extra=""
        [ "$model" = plastic-ambient ] && extra="--ambient $AMBIENT"
        [ "$model" = joint-plastic-ambient ] && extra="--ambient $JOINT_AMBIENT"
        # shellcheck disable=SC2086
        r=$("$M" compare "$OUT/scene-$name.json" "$photo" --target-encoding linear $MASK --material "$OUT/$model/material.json" $extra -o "$OUT/$model-$name" | head -n 1)
        line="$line,$(echo "$r" | error)"
    done
    clipped=$(echo "$r" | sed -n 's/.*(\([0-9]*\) clipped.*/\1/p')
    echo "$line,$clipped" >> "$OUT/relight.csv"
done
cat "$OUT/relight.csv"
if "$PY" -c "import matplotlib" 2> /dev/null; then
    "$PY" "$(dirname "$0")/relight_figure.py" "$OUT" "$TRAIN"
else
    echo "relight: no matplotlib for $PY: skipped relight.png (Debian: python3-matplotlib)"
fi
