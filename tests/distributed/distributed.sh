#!/usr/bin/env bash
# Data-parallel training end to end on a tiny task (docs/distributed.md). Usage:
#   distributed.sh MODE PLEX COMPARE WORKDIR [EXPERIMENT]
# MODE:
#   follow    1 process vs `plex train --nproc 2` (Gloo over loopback): after 20 steps the
#             weights agree to 1e-5 and the logged losses to 1e-5 (relative). Then the same with
#             the image encoder trained too: losses to 1e-5, weights to 1e-5 but for two biases,
#             which agree to 1e-3 (below)
#   launch    the same run started by hand with the torch.distributed variables, and by
#             torchrun --no-python (skipped, exit 77, without torchrun; torch 1.13's torchrun
#             spells its flags with underscores, later ones accept both)
#   resume    1 process stopped at step 10 resumed as 2 processes, and the other way round,
#             both end at the one-process weights
#   eval      `plex eval --nproc 2` splits the episodes (rank r runs r, r + 2, ...) and writes
#             the one-process episode table, byte for byte (one env per process: batches of 1)
#   gen_data  `plex gen-data --nproc 2` splits the tasks over the ranks and writes the files one
#             process writes: every dataset and attribute equal
#   experiment  a tiny generalisation experiment (EX, PL, zero-shot and finetuned evaluation)
#             run by EXPERIMENT (mw_generalization) with --nproc 2 against one process: the
#             stages' weights agree (1e-4, the two biases of `follow` 1e-3), the evaluations'
#             episode tables are equal, rank 0 wrote the results
#   faults    a rank that never joins, a rank killed mid-run (by hand and under --nproc): the
#             survivors exit non-zero naming it, within the timeout
# Windows are padded (context 4 over episodes that start at step 0), so the losses' position
# counts differ between the shards: the check covers the global normalisation too.
# The main config freezes the image encoder (its features come from the embedding cache, which
# rank 0 builds). Trained, the light trunk's last bias and the spatial softmax's bias get
# gradients that are zero or nearly zero in exact arithmetic (a per-channel shift before a
# softmax over positions), so what they receive is rounding, and Adam turns rounding into
# steps of size lr: the two runs part there by 2e-5 to 8e-5 after 20 steps (data seeds 0-6),
# for any change in summation order, while every other parameter agrees to ~1e-7
# (docs/distributed.md).
set -euo pipefail
mode=$1
plex=$2
compare=$3
work=$4
experiment=${5:-}
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$plex" gen-data --tasks reach --episodes 4 --image-size 16 --max-steps 12 --out data --no-progress > /dev/null

cat > tiny.yaml <<YAML
model:
  hidden: 16
  obs: {kind: image, image: {cameras: [corner], image_size: 16, crop_size: 16, trunk: light,
                             light_channels: 4, keypoints: 4, feature_dim: 8}}
  planner: {layers: 1, heads: 2, context: 4, resid_dropout: 0, attn_dropout: 0, embd_dropout: 0}
  executor: {layers: 1, heads: 2, context: 4, resid_dropout: 0, attn_dropout: 0, embd_dropout: 0}
data:
  context: 4
  batch_size: 4
  valid_fraction: 0.25
  threads: 1
  datasets: [{path: $work/data/reach.hdf5, modality: full}]
train: {stage: bc, tune: {image_encoder: none}, lr: 1.0e-3, iterations: 2, steps_per_iteration: 10, warmup_steps: 2, valid_batches: 2,
        log_every: 1, distributed: {timeout_s: 20}}
YAML

fail() { echo "distributed: $*" >&2; exit 1; }
train() { "$plex" train --config tiny.yaml --quiet "$@"; }
free_port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
same_weights() {  # RUN [REFERENCE] [TOLERANCE [IGNORED ...]]: latest checkpoints compared
  "$compare" "${2:-one}/checkpoints/latest" "$1/checkpoints/latest" "${3:-1e-5}" "${@:4}" ||
    fail "$1 does not follow the one-process run ${2:-one}"
}
# RUN [REFERENCE]: the loss columns of metrics.csv (train and valid rows) agree to 1e-5 relative
same_losses() {
  /usr/bin/python3 - "${2:-one}/metrics.csv" "$1/metrics.csv" <<'PY' || fail "$1: losses differ from the one-process run"
import csv, sys
a, b = (list(csv.DictReader(open(f))) for f in sys.argv[1:3])
assert len(a) == len(b), f"{len(a)} vs {len(b)} rows"
n = 0
for ra, rb in zip(a, b):
    for k in ra:
        if k == "loss" or k.startswith("loss_"):
            if ra[k] == "" and rb[k] == "":
                continue
            x, y = float(ra[k]), float(rb[k])
            assert abs(x - y) <= 1e-5 * max(1.0, abs(x)), f"step {ra['step']} {ra['split']} {k}: {x} vs {y}"
            n += 1
print(f"{n} logged losses agree")
PY
}

train --out one > one.log
case $mode in
  follow)
    "$plex" train --config tiny.yaml --out two --nproc 2 > two.log 2>&1 || { cat two.log; fail "--nproc 2 failed"; }
    grep -q "trained bc: 2 iterations" two.log || { cat two.log; fail "rank 0 did not report the run"; }
    grep -q '"world_size": 2' two/run.json || fail "two/run.json does not record world_size 2"
    same_weights two
    same_losses two
    # the tolerance is far below what training moves: iteration 1 to 2 alone moves more than 1e-3
    if "$compare" one/checkpoints/iter_001 one/checkpoints/latest 1e-3 > /dev/null; then
      fail "the run hardly trained: the comparison would show nothing"
    fi
    echo "distributed: 2 processes follow 1 process (weights to 1e-5, losses)"
    enc=(--set train.tune.image_encoder=all)
    train --out one_enc "${enc[@]}" > one_enc.log
    "$plex" train --config tiny.yaml --out two_enc --nproc 2 "${enc[@]}" > two_enc.log 2>&1 || { cat two_enc.log; fail "--nproc 2 (encoder trained) failed"; }
    same_losses two_enc one_enc
    same_weights two_enc one_enc 1e-5 pool.nets.bias trunk.conv4.bias
    same_weights two_enc one_enc 1e-3
    echo "distributed: 2 processes follow 1 process with the image encoder trained (weights, losses)"
    ;;
  launch)
    port=$(free_port)
    for r in 0 1; do
      RANK=$r WORLD_SIZE=2 LOCAL_RANK=$r MASTER_ADDR=127.0.0.1 MASTER_PORT=$port train --out env > "env.$r.log" 2>&1 &
    done
    wait %1 || { cat env.0.log; fail "rank 0 (variables by hand) failed"; }
    wait %2 || { cat env.1.log; fail "rank 1 (variables by hand) failed"; }
    same_weights env
    echo "distributed: launched with RANK/WORLD_SIZE/MASTER_ADDR/MASTER_PORT by hand"
    if [ ! -x /usr/bin/torchrun ]; then echo "distributed: no torchrun here, skipped"; exit 77; fi
    # Debian's torch 1.13 on Python 3.11: torchrun's default --redirects/--tee "0" fails to parse
    # (IntFlag iteration skips 0 and combined flags there), so give 1: stdout to logs and console
    /usr/bin/torchrun --no_python --nproc_per_node 2 --master_port "$(free_port)" --redirects 1 --tee 1 \
      --log_dir torchrun_logs "$plex" train --config tiny.yaml --quiet --out torchrun > torchrun.log 2>&1 || { cat torchrun.log; fail "torchrun --no-python failed"; }
    same_weights torchrun
    echo "distributed: launched with torchrun --no-python"
    ;;
  resume)
    train --out a --stop-after 10 > a1.log
    "$plex" train --config tiny.yaml --quiet --out a --resume --nproc 2 > a2.log 2>&1 || { cat a2.log; fail "resume 1 -> 2"; }
    same_weights a
    "$plex" train --config tiny.yaml --quiet --out b --stop-after 10 --nproc 2 > b1.log 2>&1 || { cat b1.log; fail "2-process part"; }
    train --out b --resume > b2.log
    same_weights b
    same_losses b
    echo "distributed: resumed 1 -> 2 and 2 -> 1 processes, both at the one-process weights"
    ;;
  eval)
    ev=(eval one/checkpoints/latest --task reach --episodes 5 --max-steps 15 --num-envs 1 --threads 1
        --video-episodes 1 --video-size 32)
    "$plex" "${ev[@]}" --video-dir v1 --csv one.csv > eval1.log 2>&1 || { cat eval1.log; fail "eval (1 process)"; }
    "$plex" "${ev[@]}" --video-dir v2 --csv two.csv --nproc 2 > eval2.log 2>&1 || { cat eval2.log; fail "eval --nproc 2"; }
    sed 's#v1/#v2/#' one.csv | cmp - two.csv || { cat one.csv two.csv; fail "the episode tables differ"; }
    [ -s v2/reach-ep001-success.mp4 ] || [ -s v2/reach-ep001-failure.mp4 ] || fail "rank 1 wrote no video of episode 1"
    grep -q "success rate" eval2.log || fail "rank 0 printed no summary"
    echo "distributed: eval over 2 processes gives the one-process episodes"
    ;;
  gen_data)
    gd=(gen-data --tasks reach,push,door-lock --episodes 2 --image-size 16 --max-steps 10 --no-progress)
    "$plex" "${gd[@]}" --out g1 > g1.log 2>&1 || { cat g1.log; fail "gen-data (1 process)"; }
    "$plex" "${gd[@]}" --out g2 --nproc 2 > g2.log 2>&1 || { cat g2.log; fail "gen-data --nproc 2"; }
    # the same content (HDF5 object headers carry times, so two one-process runs differ in bytes)
    /usr/bin/python3 - g1 g2 reach push door-lock <<'PY' || fail "the files differ"
import sys, h5py, numpy as np
a_dir, b_dir, tasks = sys.argv[1], sys.argv[2], sys.argv[3:]
def items(f):
    out = {}
    def visit(name, obj):
        out[name] = obj[()] if isinstance(obj, h5py.Dataset) else None
        for k, v in obj.attrs.items():
            out[name + "@" + k] = v
    f.visititems(visit)
    for k, v in f.attrs.items():
        out["@" + k] = v
    return out
n = 0
for t in tasks:
    with h5py.File(f"{a_dir}/{t}.hdf5") as fa, h5py.File(f"{b_dir}/{t}.hdf5") as fb:
        ia, ib = items(fa), items(fb)
        assert ia.keys() == ib.keys(), f"{t}: different objects"
        for k in ia:
            assert np.array_equal(np.asarray(ia[k]), np.asarray(ib[k])), f"{t}: {k} differs"
        n += len(ia)
print(f"{n} datasets and attributes agree")
PY
    grep -q "^6 episodes" g2.log || { cat g2.log; fail "rank 0 does not report all 6 episodes"; }
    echo "distributed: gen-data over 2 processes writes the one-process files"
    ;;
  experiment)
    cat > exp.yaml <<YAML
seeds: [0]
conditions: [ex_zero_shot, plex_zero_shot, plex_ft_video]
data: {video_tasks: "reach,push", target_tasks: door-lock, video_episodes: 2, play_episodes: 2,
       target_episodes: 2, play_valid_episodes: 1, video_valid_episodes: 1, image_size: 16,
       max_episode_steps: 10, threads: 1, cameras: [corner]}
model:
  hidden: 16
  obs: {kind: image, image: {cameras: [corner], image_size: 16, crop_size: 16, trunk: light,
                             light_channels: 4, keypoints: 4, feature_dim: 8}}
  proprio_dim: 8
  action_dim: 4
  planner: {layers: 1, heads: 2, context: 4, resid_dropout: 0, attn_dropout: 0, embd_dropout: 0}
  executor: {layers: 1, heads: 2, context: 4, resid_dropout: 0, attn_dropout: 0, embd_dropout: 0}
sampler: {context: 4, batch_size: 4, threads: 1, valid_fraction: 0}
ex: {iterations: 2, steps_per_iteration: 3, warmup_steps: 1, valid_batches: 1, threads: 1}
pl: {iterations: 2, steps_per_iteration: 3, warmup_steps: 1, valid_batches: 1, threads: 1}
ft: {iterations: 2, steps_per_iteration: 3, warmup_steps: 1, valid_batches: 1, threads: 1}
eval: {episodes: 3, num_envs: 1, threads: 1, max_steps: 10}
eval_every: 1
YAML
    "$experiment" --config exp.yaml --out e1 > e1.log 2>&1 || { cat e1.log; fail "the experiment (1 process)"; }
    "$experiment" --config exp.yaml --out e2 --nproc 2 > e2.log 2>&1 || { cat e2.log; fail "the experiment --nproc 2"; }
    grep -q "wrote e2/results" e2.log || { cat e2.log; fail "rank 0 did not report the results"; }
    [ "$(grep -c '^\[experiment\] training' e2.log)" = "$(grep -c '^\[experiment\] training' e1.log)" ] ||
      fail "rank 0 alone should speak: the 2-process log has another number of stage lines"
    for st in ex pl door-lock/plex_ft_video; do
      # EX trains the image encoder (see `follow`); PL and FT start from its weights, so its two
      # biases' rounding walk reaches them (measured: 4e-6 there): 1e-4 for all but those two
      "$compare" "e1/seed_0/$st/checkpoints/latest" "e2/seed_0/$st/checkpoints/latest" 1e-4 pool.nets.bias \
        trunk.conv4.bias || fail "stage $st differs"
      "$compare" "e1/seed_0/$st/checkpoints/latest" "e2/seed_0/$st/checkpoints/latest" 1e-3 || fail "stage $st differs"
    done
    for f in door-lock/ex_zero_shot_episodes.csv door-lock/plex_zero_shot_episodes.csv \
             door-lock/plex_ft_video/eval_iter_002.csv; do
      cmp "e1/seed_0/$f" "e2/seed_0/$f" || fail "$f differs"
    done
    cmp <(cut -d, -f1-6 e1/results_runs.csv) <(cut -d, -f1-6 e2/results_runs.csv) || fail "results_runs.csv differs"
    echo "distributed: the experiment over 2 processes follows one process (weights, episodes, results)"
    ;;
  faults)
    # a rank that never joins
    start=$(date +%s)
    if RANK=0 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=$(free_port) train --out lonely \
         --set train.distributed.timeout_s=3 > lonely.log 2>&1; then fail "a job missing rank 1 succeeded"; fi
    grep -q "rank 1 of 2 did not join within 3 s" lonely.log || { cat lonely.log; fail "the missing rank is not named"; }
    echo "distributed: a rank that never joins is named after $(($(date +%s) - start)) s"
    # a rank killed mid-run (variables by hand): rank 0 names it well within timeout_s (20 s)
    long=(--set train.iterations=1 --set train.steps_per_iteration=100000 --set train.log_every=1)
    port=$(free_port)
    RANK=0 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=$port "$plex" train --config tiny.yaml --out killed "${long[@]}" > killed.0.log 2>&1 &
    pid0=$!
    RANK=1 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=$port "$plex" train --config tiny.yaml --out killed "${long[@]}" > killed.1.log 2>&1 &
    pid1=$!
    for _ in $(seq 600); do grep -q "step 3/" killed.0.log && break; sleep 0.1; done
    grep -q "step 3/" killed.0.log || { cat killed.0.log killed.1.log; fail "the 2-process run did not start"; }
    kill -9 $pid1
    start=$(date +%s)
    if wait $pid0; then fail "rank 0 went on after rank 1 was killed"; fi
    took=$(($(date +%s) - start))
    grep -q "rank 1 stopped" killed.0.log || { cat killed.0.log; fail "rank 0 does not name rank 1"; }
    [ "$took" -le 20 ] || fail "rank 0 took $took s to notice (timeout 20 s)"
    echo "distributed: rank 0 named the killed rank 1 after $took s: $(grep -o 'rank 1 stopped[^(]*' killed.0.log | head -1)"
    # the same under --nproc: the launcher says which rank failed, the job exits non-zero
    "$plex" train --config tiny.yaml --out nproc --nproc 2 "${long[@]}" > nproc.log 2>&1 &
    launcher=$!
    for _ in $(seq 600); do grep -q "step 3/" nproc.log && break; sleep 0.1; done
    child=$(pgrep -P $launcher | tail -1)
    [ -n "$child" ] || fail "no rank under --nproc"
    kill -9 "$child"
    if wait $launcher; then fail "--nproc exited 0 after a rank was killed"; fi
    grep -q "plex --nproc 2: rank 1 was killed by signal" nproc.log || { cat nproc.log; fail "the launcher does not name rank 1"; }
    grep -q "rank 1 stopped" nproc.log || { cat nproc.log; fail "rank 0 does not name rank 1 under --nproc"; }
    echo "distributed: --nproc names the killed rank and exits non-zero"
    ;;
  *) fail "unknown mode $mode" ;;
esac
