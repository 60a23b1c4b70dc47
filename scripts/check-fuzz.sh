#!/usr/bin/env bash
# Builds the torch-free libFuzzer targets with clang under ASan + UBSan and runs each for a
# bounded time on its committed seed corpus (tests/fuzz/corpus/<target>). Any crash, leak,
# sanitizer report or timeout fails CI and leaves the reproducer in $OUT/<target>/.
#   PLEX_FUZZ_SECONDS  seconds per target (default 60; the landing check runs 600)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
SECONDS_PER_TARGET=${PLEX_FUZZ_SECONDS:-60}
OUT=${PLEX_FUZZ_DIR:-build-fuzz}
mkdir -p "$OUT"
FLAGS=(-std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I.)

build() {  # target sources...
  local target=$1; shift
  clang++ "${FLAGS[@]}" "tests/fuzz/${target}.cc" "$@" -o "$OUT/$target"
}
build pickle_fuzz plex/core/pickle.cc

for target in pickle_fuzz; do
  corpus="tests/fuzz/corpus/${target%_fuzz}"
  work="$OUT/${target}_corpus"
  mkdir -p "$work" "$OUT/$target.artifacts"
  echo "check-fuzz: $target for ${SECONDS_PER_TARGET}s (seeds: $corpus)"
  if ! "$OUT/$target" -max_total_time="$SECONDS_PER_TARGET" -timeout=5 -rss_limit_mb=1024 -print_final_stats=1 \
      -artifact_prefix="$OUT/$target.artifacts/" "$work" "$corpus" > "$OUT/$target.log" 2>&1; then
    tail -40 "$OUT/$target.log" >&2
    echo "check-fuzz: $target failed; reproducer(s): $(ls "$OUT/$target.artifacts")" >&2
    exit 1
  fi
  grep -E "^(Done|stat::(number_of_executed_units|average_exec_per_sec|new_units_added|peak_rss_mb))" "$OUT/$target.log"
done
echo "check-fuzz: OK"
