#!/usr/bin/env bash
# Installs every Debian package plex-cpp needs. Idempotent: packages already present are
# skipped by apt, and `apt-get update` runs only when a package is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config
  libtorch-dev                      # LibTorch 1.13 (CPU)
  libgloo-dev                       # gloo's headers, for c10d's ProcessGroupGloo (data-parallel training)
  libopenblas0-pthread              # the default libblas.so.3 is netlib's slow reference BLAS
  libmujoco-dev libqhull-dev        # MuJoCo 2.2; its CMake config needs libqhull_r headers
  libmujoco-samples                 # mujoco-compile / mujoco-simulate: open `plex envs xml` scenes (tested)
  graphviz                          # dot: docs/img/architecture.png from `cmake --graphviz` (scripts/architecture-graph.sh)
  clang-format                      # .clang-format (scripts/check-format.sh)
  libopencv-dev libyaml-cpp-dev libhdf5-dev
  zlib1g-dev                        # gen-data deflates HDF5 chunks in its workers (datasets/io/hdf5.h)
  libzstd-dev                       # frame files store each image as a zstd frame (datasets/io/frame_file.h)
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev
  nlohmann-json3-dev                # metrics, run records and checkpoint metadata (JSON)
  libosmesa6-dev libegl-dev         # headless rendering (OSMesa default, EGL optional)
  python3-torch python3-h5py        # interop tests: read our exports the way Python users do
  python3-torchvision               # bench/reference: the authors' code's ResNet-18 (not needed by tests)
  clang libclang-rt-14-dev          # libFuzzer and the sanitizers (scripts/check-fuzz.sh)
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
