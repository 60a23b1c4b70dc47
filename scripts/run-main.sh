#!/usr/bin/env bash
# The README's main command. Until the trainer lands (training / evaluation issue), the main
# job runs what exists end to end: the task suite's target-task experts, a small generated
# dataset in Robomimic format, the paper model's parameter summary and a short optimisation of
# the CPU-sized PLEX on one synthetic batch (loss must fall).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
BUILD=${PLEX_BUILD_DIR:-build}
OUT=${PLEX_OUT_DIR:-out/main}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build "$BUILD" -j "${PLEX_JOBS:-$(nproc)}" --target plex
PLEX="$BUILD/plex/plex"
"$PLEX" envs list | tail -n 1
mkdir -p "$OUT"
"$PLEX" envs check --tasks ml45-test --episodes 10 --csv "$OUT/experts.csv"
"$PLEX" envs render --task door-lock --out "$OUT/door-lock.png" --video "$OUT/door-lock.mp4"
"$PLEX" gen-data --tasks ml45-test --kind target --episodes 2 --seed 0 --out "$OUT/target-demos"
"$PLEX" data inspect "$OUT/target-demos/door-lock.hdf5"
"$PLEX" model-summary --config experiments/configs/metaworld_paper.yaml
"$PLEX" overfit --config experiments/configs/metaworld_cpu.yaml --steps 100 --batch 4
echo "main job: outputs in $OUT"
