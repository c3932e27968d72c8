#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) in build-fuzz/ and runs each for SECONDS
# (default 60) from the seed corpus in fuzz/corpus/, after replaying every input that once
# crashed (fuzz/regressions/). Any crash, sanitizer report or leak fails the run; libFuzzer leaves
# the input in build-fuzz/artifacts/. Usage: scripts/fuzz.sh [SECONDS | ci]   (docs/reliability.md)
# ci: a fixed number of inputs per target instead of a time (about 20 s each on the development
# machine), so that every machine, fast or slow, tries the same inputs: under a time limit a
# machine of another speed reaches inputs this one never tried (how an Assimp hang stopped
# session 13's CI run, fuzz/regressions/mesh/assimp-ply-magic-case).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
declare -A ci_runs=([scene]=500000 [material]=500000 [image]=12000 [mesh]=30000)
# Address-space randomisation off where the system allows it: libFuzzer learns from the values
# the code compares, pointers among them, so with ASLR two runs of the same inputs diverge (checked).
launch=()
if [ "$seconds" = ci ] && setarch "$(uname -m)" -R true 2> /dev/null; then launch=(setarch "$(uname -m)" -R); fi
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
  if [ "$seconds" = ci ]; then
    # The time limit only guards against a much slower machine: the inputs come in the same order
    # everywhere (the seed fixed), so a run it cuts short has tried a prefix of this machine's.
    # -reload=0: libFuzzer otherwise rereads its corpus folder every second, and what it finds
    # there depends on timing; with it off two runs keep and mutate the same inputs (checked).
    budget=(-runs="${ci_runs[$target]}" -max_total_time=120 -reload=0)
    echo "fuzz: $target: ${ci_runs[$target]} inputs"
  else
    budget=(-max_total_time="$seconds")
    echo "fuzz: $target: ${seconds}s"
  fi
  "${launch[@]}" "$build/fuzz/fuzz_$target" "${budget[@]}" -rss_limit_mb=4096 -timeout=20 -seed="$seed" -print_final_stats=1 \
    -artifact_prefix="$build/artifacts/$target-" "$work" "fuzz/corpus/$target" 2>&1 | tail -n 12
  test "${PIPESTATUS[0]}" -eq 0
done
echo "fuzz: no crash ($seconds per target)"
