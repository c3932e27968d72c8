#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) in build-fuzz/ and runs each for SECONDS
# (default 60) from the seed corpus in fuzz/corpus/, after replaying every input that once
# crashed (fuzz/regressions/). Any crash, sanitizer report or leak fails the run; libFuzzer leaves
# the input in build-fuzz/artifacts/. Usage: scripts/fuzz.sh [SECONDS]   (docs/reliability.md)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
# A fixed seed by default: CI explores the same inputs from the same corpus each run, so a run
# fails only for a change of ours, not by the luck of the draw. FUZZ_SEED=0: libFuzzer picks one
# (long exploratory runs: FUZZ_SEED=0 scripts/fuzz.sh 3600).
seed=${FUZZ_SEED:-1}
build=${FUZZ_BUILD:-build-fuzz}
CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMATFIT_FUZZ=ON \
  -DMATFIT_BUILD_TESTS=OFF -DMATFIT_BUILD_BENCHMARKS=OFF > "$build.configure.log"
cmake --build "$build" -j"$(nproc)" --target fuzz_scene fuzz_material fuzz_image fuzz_mesh
mkdir -p "$build/artifacts"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp:print_suppressions=0"
for target in scene material image mesh; do
  work="$build/corpus-$target"
  rm -rf "$work" && mkdir -p "$work"
  if compgen -G "fuzz/regressions/$target/*" > /dev/null; then
    echo "fuzz: $target: replaying fuzz/regressions/$target"
    "$build/fuzz/fuzz_$target" fuzz/regressions/"$target"/*
  fi
  echo "fuzz: $target: ${seconds}s"
  "$build/fuzz/fuzz_$target" -max_total_time="$seconds" -rss_limit_mb=4096 -timeout=20 -seed="$seed" -print_final_stats=1 \
    -artifact_prefix="$build/artifacts/$target-" "$work" "fuzz/corpus/$target" 2>&1 | tail -n 12
  test "${PIPESTATUS[0]}" -eq 0
done
echo "fuzz: no crash in ${seconds}s per target"
