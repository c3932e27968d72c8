#!/bin/sh
# Which photograph a one-photo fit is taken from (docs/real-data.md, "The lights' brightness"): fit
# a Lambertian baseline (Phong with ks = 0) and the plastic model to each photograph of a
# DiLiGenT-style folder in turn and predict every other one under its own calibrated light, with
# matfit compare's error and its brightness diagnostic (the photograph's linear sum over the
# render's, per channel, and the error at the render's best gain). Writes OUT/each.csv, a row per
# (fitted, predicted) pair, and prints each fit's median over the photographs it did not see.
#
#   tools/relight_each.sh [FOLDER [OUT [SHAPE]]]
#   (default scenes/diligent-ball relight-out/each normal_map; SHAPE as tools/relight.sh's)
#   MATFIT=path/to/matfit tools/relight_each.sh ...
set -eu
M=${MATFIT:-build/matfit}
FOLDER=${1:-scenes/diligent-ball}
OUT=${2:-relight-out/each}
SHAPE=${3:-normal_map}
MASK=""
[ "$SHAPE" = sphere ] && MASK="--mask $FOLDER/mask.png"
mkdir -p "$OUT"
photos=""
for photo in "$FOLDER"/*.png; do
    name=$(basename "$photo" .png)
    grep -qx "$name.png" "$FOLDER/filenames.txt" || continue # Normal_gt.png, mask.png
    "$M" import-diligent "$FOLDER" --image "$name" --shape "$SHAPE" -o "$OUT/scene-$name.json" > /dev/null
    photos="$photos $name"
done
echo "fitted,model,predicted,error,ratio_r,ratio_g,ratio_b,best_gain,error_at_best_gain" > "$OUT/each.csv"
for train in $photos; do
    for model in lambertian plastic; do
        flags="--fix ks=0"
        [ "$model" = plastic ] && flags="--model plastic"
        # shellcheck disable=SC2086
        "$M" fit "$OUT/scene-$train.json" "$FOLDER/$train.png" --target-encoding linear $MASK --quiet --force \
            $flags -o "$OUT/$model-$train" > /dev/null
        for name in $photos; do
            [ "$name" = "$train" ] && continue
            # shellcheck disable=SC2086
            "$M" compare "$OUT/scene-$name.json" "$FOLDER/$name.png" --target-encoding linear $MASK \
                --material "$OUT/$model-$train/material.json" |
                sed -n -e 's/^error \([^ ]*\) .*/\1/p' \
                    -e 's/^brightness: target \/ render \([^ ]*\) \([^ ]*\) \([^ ]*\) .*best gain, \([^,]*\), error \(.*\)$/\1,\2,\3,\4,\5/p' |
                paste -sd, - | sed "s/^/$train,$model,$name,/" >> "$OUT/each.csv"
        done
    done
done
# Each fit's median error over the photographs it did not see, and the ratio to Lambertian's.
awk -F, 'NR > 1 { v[$1 "," $2] = v[$1 "," $2] " " $4 }
END {
    for (k in v) {
        n = split(substr(v[k], 2), a, " ")
        for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
        med[k] = n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
    }
    for (k in med) {
        split(k, f, ",")
        if (f[2] == "plastic")
            printf "fitted to %s: plastic median unseen %.3e (%.2e per channel), Lambertian %.3e, %.2fx\n", f[1],
                med[k], med[k] / 3, med[f[1] ",lambertian"], med[f[1] ",lambertian"] / med[k]
    }
}' "$OUT/each.csv" | sort
