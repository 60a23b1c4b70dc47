#!/usr/bin/env bash
# Installs plex into a temporary prefix and builds experiments/external_example against it
# with find_package(plex), the way a researcher's own experiment file would.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${PLEX_BUILD_DIR:-build}
PREFIX=$(mktemp -d)
trap 'rm -rf "$PREFIX" "$PREFIX-build"' EXIT
cmake --install "$BUILD" --prefix "$PREFIX" > /dev/null
cmake -S experiments/external_example -B "$PREFIX-build" -G Ninja -DCMAKE_PREFIX_PATH="$PREFIX"
cmake --build "$PREFIX-build"
"$PREFIX-build/my_experiment" "$PREFIX/share/plex/configs/metaworld_cpu.yaml"
