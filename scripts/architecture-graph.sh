#!/usr/bin/env bash
# The figure of docs/architecture.md: CMake's own view of the library graph (`cmake --graphviz`
# on a scratch configure, no build), grouped by the layers plex_check_layers() records, drawn
# by Graphviz's dot.
#   scripts/architecture-graph.sh          writes docs/img/architecture.{dot,png}
#   scripts/architecture-graph.sh --check  fails if docs/img/architecture.dot is out of date
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/build"
cp cmake/graphviz-options.cmake "$work/build/CMakeGraphVizOptions.cmake"
cmake -S . -B "$work/build" -G Ninja -DPLEX_BUILD_TESTS=OFF -DPLEX_BUILD_BENCH=OFF \
  --graphviz="$work/cmake.dot" > "$work/configure.log" 2>&1 || { cat "$work/configure.log" >&2; exit 1; }
python3 scripts/architecture_graph.py "$work/cmake.dot" "$work/build/plex_layers.txt" "$work/architecture.dot"
if [ "${1:-}" = "--check" ]; then
  if ! diff -u docs/img/architecture.dot "$work/architecture.dot"; then
    echo "architecture-graph: docs/img/architecture.dot is out of date; run scripts/architecture-graph.sh" >&2
    exit 1
  fi
  echo "architecture-graph: docs/img/architecture.dot matches the CMake graph"
  exit 0
fi
cp "$work/architecture.dot" docs/img/architecture.dot
dot -Tpng -Gdpi=110 docs/img/architecture.dot -o docs/img/architecture.png
echo "wrote docs/img/architecture.dot and docs/img/architecture.png"
