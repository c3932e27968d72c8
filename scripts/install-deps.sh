#!/usr/bin/env bash
# Installs the Debian packages matfit builds against, only those that are missing.
# Usage: scripts/install-deps.sh [--with-blender] [--with-chromium]   (root, or with sudo)
#   --with-blender: also Debian's blender (Cycles), for the export's round-trip test (docs/export.md)
#   --with-chromium: also Debian's chromium, for the HTML report's browser test (docs/cli.md)
#   .ci/run uses both; the quick start needs neither.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libembree-dev      # Embree 3: every ray query (camera, shadow, single-scattering rays)
  libassimp-dev      # Assimp: OBJ / PLY / STL mesh loading
  libopenexr-dev     # OpenEXR 3: linear HDR images
  libstb-dev         # stb_image / stb_image_write: PNG, JPEG, HDR
  libtbb-dev         # oneTBB: parallel loops
  nlohmann-json3-dev # scene and material files
  libcli11-dev       # command line
  libgtest-dev libgmock-dev  # unit tests
  libbenchmark-dev   # bench/
  libpng-dev         # writing 8- and 16-bit PNG (stb_image_write has no 16-bit output)
  libnlopt-cxx-dev   # NLopt: BOBYQA and Nelder-Mead local refinement after the GA
  libpagmo-dev       # pagmo2: CMA-ES (IPOP restarts) and differential evolution
  libeigen3-dev      # Eigen: SVD of the Fresnel table (translucent fit path)
  python3-matplotlib # tools/plot_study.py: the study's Figure 1 (matfit study --plot)
  pybind11-dev python3-dev python3-numpy  # the Python module (python/, docs/python.md)
  python3-pytest     # its tests (tests/python)
  libopenmpi-dev openmpi-bin  # OpenMPI: mpirun -np N matfit study spreads the fits over ranks
  clang libclang-rt-14-dev    # libFuzzer targets (scripts/fuzz.sh, .ci/run; docs/reliability.md)
)

for arg in "$@"; do
  case "$arg" in
    --with-blender) packages+=(blender) ;;  # renders the exported scenes (tests/export, make export-roundtrip)
    --with-chromium) packages+=(chromium) ;;  # loads the HTML report headless (tests/report)
    *) echo "install-deps: unknown option '$arg' (expected --with-blender or --with-chromium)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: not root and no sudo; install: ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
