#!/usr/bin/env bash
# One run of the performance figures in docs/benchmarks.md ("Side by side with the authors'
# code"): the authors' PLEX (bench/reference) and ours on the paper's Meta-World instance, each
# pinned to one core with one thread, then the trunk against SGEMM and the CPU-sized config.
# With --before DIR (a build of an earlier commit with the same benches) the same figures come
# from it too, in the same run. Every command's output lands in OUT as it is printed.
# Usage: bench/side_by_side.sh [--plex-repo PATH] [--build DIR] [--before DIR] [--out DIR]
#                              [--core N] [--steps N]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="$here/build"; before=""; repo=""; out="/tmp/plex-side-by-side"; core=0; steps=5
while [[ $# -gt 0 ]]; do
  case "$1" in
    --plex-repo) repo="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --before) before="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --core) core="$2"; shift 2 ;;
    --steps) steps="$2"; shift 2 ;;
    *) echo "side_by_side.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
paper="$here/experiments/configs/metaworld_paper.yaml"
pin=(taskset -c "$core")
run() {  # run NAME CMD...: the output to OUT/NAME.txt and the terminal
  local name="$1"; shift
  echo "== $name: $*" | tee "$out/$name.txt"
  "$@" 2>&1 | tee -a "$out/$name.txt"
}
{
  date -u; uname -a; lscpu | grep -E "Model name|^CPU\(s\)"; env | grep -E "^OPENBLAS" || true
  git -C "$here" log -1 --format="ours: %H %s"
  [[ -n "$repo" ]] && git -C "$repo" log -1 --format="reference: %H %s" 2>/dev/null || true
} > "$out/machine.txt"
cat "$out/machine.txt"

if [[ -n "$repo" ]]; then
  run reference_default "${pin[@]}" /usr/bin/python3 "$here/bench/reference/bench_reference.py" --plex-repo "$repo" \
    --steps "$steps" --json "$out/reference_default.json"
  run reference_keep_freed "${pin[@]}" /usr/bin/python3 "$here/bench/reference/bench_reference.py" --plex-repo "$repo" \
    --steps "$steps" --keep-freed-memory --json "$out/reference_keep_freed.json"
fi
for side in ours before; do
  dir="$build"; [[ "$side" == before ]] && dir="$before"
  [[ -z "$dir" ]] && continue
  run "${side}_training_paper" "${pin[@]}" "$dir/bench/bench_training" --config "$paper" --batch 8 --threads 1 \
    --steps "$steps" --breakdown
  run "${side}_deploy" "${pin[@]}" "$dir/bench/bench_deploy" --threads 1 --steps 30 --config "$paper"
  run "${side}_training_cpu" "${pin[@]}" "$dir/bench/bench_training" --threads 1 --steps 20 --breakdown
done
run trunk_resnet18 "${pin[@]}" "$build/bench/bench_trunk" --trunk resnet18 --frames 248 --steps 3
run trunk_light "${pin[@]}" "$build/bench/bench_trunk" --trunk light --frames 352 --steps 5
echo "outputs in $out"
