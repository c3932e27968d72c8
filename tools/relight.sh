#!/bin/sh
# Relighting validation on real photographs (docs/real-data.md): fit Phong, and a Lambertian
# baseline (ks = 0), to one photograph of a DiLiGenT-style folder, then predict every other
# photograph in the folder under its own light and compare (the fit's Y'CbCr error over the mask,
# clipped pixels left out). Writes OUT/relight.csv and, with matplotlib, OUT/relight.png.
#
#   tools/relight.sh [FOLDER [TRAIN [OUT]]]     (default scenes/diligent-ball 052 relight-out)
#   MATFIT=path/to/matfit tools/relight.sh ...
set -eu
M=${MATFIT:-build/matfit}
FOLDER=${1:-scenes/diligent-ball}
TRAIN=${2:-052}
OUT=${3:-relight-out}
PY=${MATFIT_PYTHON:-/usr/bin/python3}
mkdir -p "$OUT"
"$M" import-diligent "$FOLDER" --image "$TRAIN" -o "$OUT/scene-$TRAIN.json" > /dev/null
"$M" fit "$OUT/scene-$TRAIN.json" "$FOLDER/$TRAIN.png" --target-encoding linear --quiet --force -o "$OUT/phong" | tail -n 3
"$M" fit "$OUT/scene-$TRAIN.json" "$FOLDER/$TRAIN.png" --target-encoding linear --quiet --force --fix ks=0 -o "$OUT/lambertian" | tail -n 3
error() { sed -n 's/^error \([^ ]*\) .*/\1/p'; }
echo "photograph,phong_error,lambertian_error,clipped_pixels" > "$OUT/relight.csv"
for photo in "$FOLDER"/*.png; do
    name=$(basename "$photo" .png)
    grep -qx "$name.png" "$FOLDER/filenames.txt" || continue   # Normal_gt.png, mask.png
    "$M" import-diligent "$FOLDER" --image "$name" -o "$OUT/scene-$name.json" > /dev/null
    p=$("$M" compare "$OUT/scene-$name.json" "$photo" --target-encoding linear --material "$OUT/phong/material.json" -o "$OUT/phong-$name" | head -n 1)
    l=$("$M" compare "$OUT/scene-$name.json" "$photo" --target-encoding linear --material "$OUT/lambertian/material.json" -o "$OUT/lambertian-$name" | head -n 1)
    clipped=$(echo "$p" | sed -n 's/.*(\([0-9]*\) clipped.*/\1/p')
    echo "$name,$(echo "$p" | error),$(echo "$l" | error),$clipped" >> "$OUT/relight.csv"
done
cat "$OUT/relight.csv"
if "$PY" -c "import matplotlib" 2> /dev/null; then
    "$PY" "$(dirname "$0")/relight_figure.py" "$OUT" "$TRAIN"
else
    echo "relight: no matplotlib for $PY: skipped relight.png (Debian: python3-matplotlib)"
fi
