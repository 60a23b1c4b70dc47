#!/usr/bin/env bash
# The README's main command. Until the task suite and trainer land, the main job is what
# the model library can do end to end: the paper model's parameter summary and a short
# optimisation of the CPU-sized PLEX on one synthetic batch (loss must fall).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
BUILD=${PLEX_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build "$BUILD" -j "${PLEX_JOBS:-$(nproc)}" --target plex
"$BUILD/plex/plex" model-summary --config experiments/configs/metaworld_paper.yaml
"$BUILD/plex/plex" overfit --config experiments/configs/metaworld_cpu.yaml --steps 100 --batch 4
