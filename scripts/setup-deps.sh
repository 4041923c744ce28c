#!/usr/bin/env bash
# Installs every Debian 12 package travsim needs to build, test and run.
# Idempotent: when everything is present it only runs dpkg-query and exits.
# Usage: setup-deps.sh [--tests] [--with-torch] [--with-slurm]
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake pkg-config
  # terrain: rasters (GDAL, also PNG), linear algebra, JSON
  libgdal-dev gdal-bin libeigen3-dev nlohmann-json3-dev
  # command line: subcommands, --help on every level, typed flags
  libcli11-dev
  # simulation: MuJoCo 2.2.2 (its CMake config needs qhull), its samples (testspeed)
  libmujoco-dev libqhull-dev libmujoco-samples
  # crash-safe stores
  libsqlite3-dev
  # learned models (MLP, decision trees, forests) and figures: only the OpenCV modules travsim uses
  libopencv-core-dev libopencv-ml-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  # headless rendering: MuJoCo's renderer on an off-screen OSMesa context (CPU, no display)
  libosmesa6-dev
  # planning: OMPL 1.5 (links against Boost serialization/filesystem/system); BGL for the benchmark
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev libboost-graph-dev
  # URDF import: parser, and mesh conversion (COLLADA, ASCII STL, OBJ -> binary STL)
  liburdfdom-dev libassimp-dev
  # the labelling service (travsim serve): HTTP server and client
  libcpp-httplib-dev
  # scale-out: campaigns and pose maps across MPI ranks (mpirun -n N travsim campaign ...)
  libopenmpi-dev openmpi-bin
  # the Python module (pybind11, for Debian's /usr/bin/python3 with numpy)
  pybind11-dev python3-dev python3-numpy
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
)
# --tests: also what only the test suite runs (a real browser for the report test, pytest), so the
# demo does not download a browser.
# --with-torch: PyTorch (CPU) and matplotlib for examples/patches_cnn.py (large; without them that
# example and its test skip with a line saying so).
# --with-slurm: Slurm and munge, for bench/slurm_one_node.sh (a one-node cluster to try scripts/slurm/).
for arg in "$@"; do
  case "$arg" in
    --tests) packages+=(chromium python3-pytest) ;;
    --with-torch) packages+=(python3-torch python3-matplotlib) ;;
    --with-slurm) packages+=(slurm-wlm munge) ;;
    *) echo "setup-deps: unknown option '$arg' (--tests, --with-torch, --with-slurm)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "setup-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "setup-deps: not root and no sudo; install: ${missing[*]}" >&2; exit 1; }
  SUDO="sudo"
fi

echo "setup-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup-deps: done"
