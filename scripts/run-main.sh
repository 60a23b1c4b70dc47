#!/usr/bin/env bash
# The README's main command: a quickstart of the paper's Meta-World generalisation pipeline on
# the built-in task suite (experiments/metaworld_generalization/quickstart.yaml): generate
# video, play and target data; EX pretraining on noisy play; PL pretraining on video demos;
# then per target task EX-only zero-shot, PLEX zero-shot and PLEX finetuned on 10 video-only
# demos, each evaluated in closed loop. Prints the success table; a rerun resumes.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
BUILD=${PLEX_BUILD_DIR:-build}
OUT=${PLEX_OUT_DIR:-out/main}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build "$BUILD" -j "${PLEX_JOBS:-$(nproc)}" --target plex mw_generalization
"$BUILD/plex/plex" envs check --tasks door-lock,door-unlock --episodes 4
"$BUILD/experiments/metaworld_generalization/mw_generalization" \
  --config experiments/metaworld_generalization/quickstart.yaml --out "$OUT" "$@"
echo "main job: data, runs, loss curves and results (results.md, results.png) in $OUT"
