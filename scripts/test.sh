#!/usr/bin/env bash
# The README's test command: installs dependencies, builds, runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
BUILD=${PLEX_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build "$BUILD" -j "${PLEX_JOBS:-$(nproc)}"
cd "$BUILD"
ctest --output-on-failure -j "${PLEX_JOBS:-$(nproc)}" --timeout 600
