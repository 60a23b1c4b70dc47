#!/usr/bin/env bash
# ASan + UBSan build (PLEX_SANITIZE=ON, cmake/PlexSanitize.cmake) of the torch-free libraries
# plex_core, plex_report, plex_envs, plex_envs_video and plex_datasets_io, and a run of their
# tests (plex_core_tests, plex_envs_tests, plex_datasets_io_tests) and of the torch-free
# program plex-envs (list, a short expert check, a render). Any sanitizer report fails. The
# configure step still needs LibTorch found; nothing built here links it.
#   PLEX_ASAN_DIR  build directory (default build-asan)
#   PLEX_JOBS      parallel compile jobs (default: every core)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
BUILD=${PLEX_ASAN_DIR:-build-asan}
JOBS=${PLEX_JOBS:-$(nproc)}
begin=$SECONDS

# -O1 -g1: half the compile time of -O2 -g, line numbers in every report; asserts on
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" -DPLEX_SANITIZE=ON \
  -DPLEX_BUILD_BENCH=OFF > /dev/null
cmake --build "$BUILD" -j "$JOBS" --target plex_core plex_report plex_envs plex_envs_video plex_datasets_io \
  plex_core_tests plex_envs_tests plex_datasets_io_tests plex-envs
echo "check-sanitizers: built in $((SECONDS - begin)) s"

# halt on the first report of either sanitizer; leaks of the system's GL stack: tests/sanitize.supp
export ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/tests/sanitize.supp:print_suppressions=0
export OMP_NUM_THREADS=1 LP_NUM_THREADS=1

failed=()
run() {  # name command...: every step runs, so one failure hides no report of another
  local name=$1; shift
  local t=$SECONDS
  if ! "$@" > "$BUILD/$name.log" 2>&1; then
    tail -60 "$BUILD/$name.log" >&2
    echo "check-sanitizers: $name FAILED (log: $BUILD/$name.log)" >&2
    failed+=("$name")
    return 0
  fi
  echo "check-sanitizers: $name OK ($((SECONDS - t)) s)"
}
T="$BUILD/tests"
run plex_core_tests "$T/plex_core_tests"
run plex_datasets_io_tests "$T/datasets_io/plex_datasets_io_tests"
run plex_envs_tests "$T/plex_envs_tests"
ENVS="$BUILD/plex/plex-envs"
run plex-envs_list "$ENVS" list
run plex-envs_check "$ENVS" check --tasks reach,door-lock,Lift --episodes 1 --threads 2
run plex-envs_render "$ENVS" render --task reach --size 32 --out "$BUILD/reach.png" --video "$BUILD/reach.mp4"
if [ "${#failed[@]}" -gt 0 ]; then
  echo "check-sanitizers: ${#failed[@]} failed: ${failed[*]} ($((SECONDS - begin)) s)" >&2
  exit 1
fi
echo "check-sanitizers: OK ($((SECONDS - begin)) s)"
