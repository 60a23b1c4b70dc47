#!/usr/bin/env bash
# Builds the task suites with the EGL rendering backend (-DPLEX_RENDER_BACKEND=egl) and runs
# the suite tests there: both backends must build, render, and give the same pictures.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${PLEX_EGL_BUILD_DIR:-build-egl}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPLEX_RENDER_BACKEND=egl \
  -DPLEX_BUILD_BENCH=OFF > /dev/null
cmake --build "$BUILD" -j "${PLEX_JOBS:-$(nproc)}" --target plex_envs_tests plex-envs
"$BUILD/tests/plex_envs_tests" --gtest_brief=1
# identical pixels from both backends (llvmpipe either way)
OSMESA_BIN=${PLEX_BUILD_DIR:-build}/plex/plex-envs
if [ -x "$OSMESA_BIN" ]; then
  TMP=$(mktemp -d)
  trap 'rm -rf "$TMP"' EXIT
  "$BUILD/plex/plex-envs" render --task door-lock --size 96 --out "$TMP/egl.png" > /dev/null
  "$OSMESA_BIN" render --task door-lock --size 96 --out "$TMP/osmesa.png" > /dev/null
  cmp "$TMP/egl.png" "$TMP/osmesa.png"
  echo "check-egl: EGL and OSMesa pictures are identical"
fi
