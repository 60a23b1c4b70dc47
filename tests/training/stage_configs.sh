#!/usr/bin/env bash
# The shipped stage configs (experiments/train/{ex,pl,ft,bc}.yaml) run as their README says, on
# tiny generated data and with a shortened schedule. Usage: stage_configs.sh PLEX SOURCE_DIR WORKDIR
set -euo pipefail
plex=$1
src=$2
work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
gen() { "$plex" gen-data --tasks "$1" --kind "$2" --episodes "$3" --image-size 84 --max-steps 40 --out "$4" --no-progress > /dev/null; }
gen reach play 3 data/play
gen reach,push video 3 data/video
gen door-lock target 3 data/target
short=(--set train.iterations=1 --set train.steps_per_iteration=2 --set train.warmup_steps=1
       --set train.valid_batches=1 --set data.batch_size=2 --set data.valid_fraction=0.34)
for stage in ex pl ft bc; do
  "$plex" train --config "$src/experiments/train/$stage.yaml" --out "runs/$stage" "${short[@]}" > "$stage.log" 2>&1 ||
    { cat "$stage.log" >&2; echo "stage_configs: $stage failed" >&2; exit 1; }
  [ -f "runs/$stage/checkpoints/best/model.pt" ] || { echo "stage_configs: $stage wrote no best checkpoint" >&2; exit 1; }
  grep -q "^  stage: $stage" "runs/$stage/config.yaml" || { echo "stage_configs: runs/$stage/config.yaml is not stage $stage" >&2; exit 1; }
done
echo "stage_configs: ex, pl (from ex), ft (from pl) and bc trained from the shipped configs"
