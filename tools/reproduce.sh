#!/usr/bin/env bash
# Regenerates everything docs/reproduction.md shows (make reproduce): the paper's Table 3 for a
# Phong material and for marble, its Figure 1 sweeps (Phong, and a smaller one for marble), its
# Figure 2 strips. About 10 minutes on the 2-core development machine. Full-size settings (the
# paper's ranges, more repeats) are in docs/reproduction.md.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
m="$root/build/matfit"
out="${1:-$root/reproduce-out}"
mkdir -p "$out"
log() { echo "== $*"; }

log "Table 3, Phong (matfit demo: the paper's GA on the bunny)"
"$m" demo -o "$out/table3-phong" | tee "$out/table3-phong.txt"
log "Table 3, marble (matfit demo --model dipole: the paper's GA, then BOBYQA)"
"$m" demo --model dipole -o "$out/table3-marble" | tee "$out/table3-marble.txt"

log "Table 3 as markdown (the GA's best by generation)"
python3 "$root/tools/table3.py" "$out/table3-phong/fit" "$out/table3-phong/truth.json" | tee "$out/table3-phong.md"
python3 "$root/tools/table3.py" "$out/table3-marble/fit" "$out/table3-marble/truth.json" | tee "$out/table3-marble.md"

log "Figure 2 strips"
"$m" fit "$root/scenes/bunny/scene.json" "$out/table3-phong/target.exr" --optimizer ga --strip -q --force \
    -o "$out/figure2-phong" > /dev/null
"$m" fit "$root/scenes/bunny/translucent.json" "$out/table3-marble/target.exr" --model dipole --optimizer ga --strip -q --force \
    -o "$out/figure2-marble" > /dev/null 2>&1

log "Figure 1, Phong: replacement, crossover, mutation, population; 5 fits each, paper settings otherwise"
"$m" study "$root/scenes/bunny/scene.json" --truth "$out/table3-phong/truth.json" \
    --sweep replacement=0.2,0.4,0.6,0.8,1 --sweep crossover=0.2,0.4,0.6,0.8,1 --sweep mutation=0.2,0.4,0.6,0.8,1 \
    --sweep population=10,20,40,80 --repeats 5 --plot --force -o "$out/figure1-phong" | tee "$out/figure1-phong.txt"

log "Figure 1, marble: the same parameters, 3 values, 2 fits each"
"$m" study "$root/scenes/bunny/translucent.json" --truth "$out/table3-marble/truth.json" \
    --sweep replacement=0.4,0.8,1 --sweep crossover=0.4,0.8,1 --sweep mutation=0.4,0.8,1 --sweep population=20,40,80 \
    --repeats 2 --plot --force -o "$out/figure1-marble" 2>/dev/null | tee "$out/figure1-marble.txt"
log "done: $out"
