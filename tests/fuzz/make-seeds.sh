#!/usr/bin/env bash
# Remakes the committed seed corpora of the fuzz targets (tests/fuzz/corpus/<name>/) from the
# project's own tools, kept small (each file < 100 KB). Not run by CI: the seeds are committed.
#   PLEX=build/plex/plex  a built `plex` program (gen-data)
#   needs /usr/bin/python3 with h5py (python3-h5py)
#
#   robomimic   recipes (tests/fuzz/h5_recipe.h, written by h5_recipe.py) of `plex gen-data`
#               files (sawyer reach, panda Lift; gzip and not, with and without next_obs)
#               and of one h5py file in the layout other tools write (int32 and bool-enum
#               attributes, variable-length strings, groups the reader skips)
#   mw_layout   recipes of h5py files in the PLEX authors' Meta-World layout
#   frame_file  `plex frames` of the gen-data files above, zstd and raw (sawyer reach: one camera; panda Lift: two)
#   config      experiments/configs/*.yaml, some followed by NUL and `--set` lines
#   torch_save  tests/data/torch_save/*.pt (tests/data/torch_save/make_fixtures.py)
#   pickle      left as committed (pickle_fuzz.cc says how they were made)
# Each corpus also holds the inputs of the bugs fuzzing found: written here where a script can
# say them (the h5py and printf lines below), kept as found otherwise (crash-<sha1>).
set -euo pipefail
cd "$(dirname "$0")/../.."
PLEX=${PLEX:-build/plex/plex}
C=tests/fuzz/corpus
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

# reproducers of fuzzer findings (crash-<sha1>, committed as found) stay; the rest is remade
mkdir -p "$C/robomimic" "$C/mw_layout" "$C/frame_file" "$C/config" "$C/torch_save"
find "$C/robomimic" "$C/mw_layout" "$C/frame_file" "$C/config" "$C/torch_save" -type f ! -name 'crash-*' -delete

gen() {  # name args...
  local name=$1; shift
  "$PLEX" gen-data --image-size 8 --threads 1 --no-progress --out "$TMP/$name" "$@" > /dev/null
  cp "$TMP/$name"/*.hdf5 "$TMP/$name.hdf5"
}
gen reach --tasks reach --episodes 1 --max-steps 5
gen reach_plain --tasks reach --episodes 2 --max-steps 3 --gzip 0 --no-next-obs --valid-fraction 0.5
gen lift --suite panda --tasks Lift --episodes 1 --max-steps 3 --no-next-obs
for f in reach lift; do
  for codec in zstd raw; do
    "$PLEX" frames --data "$TMP/$f.hdf5" --codec $codec --no-progress > /dev/null
    cp "$TMP/$f.hdf5.frames" "$C/frame_file/${f}_$codec.frames"
  done
done

/usr/bin/python3 - "$TMP" <<'PY'
import sys, json, h5py, numpy as np
C = sys.argv[1]
# Robomimic as robomimic's own scripts and h5py write it
with h5py.File(C + "/foreign.hdf5", "w") as f:
    data = f.create_group("data")
    data.attrs["env_args"] = np.string_(json.dumps({"env_name": "Lift", "type": 1, "env_kwargs": {}}))
    data.attrs["repository_version"] = "1.4.1"
    lengths = {1: 3, 12: 2}
    for num, n in lengths.items():
        g = data.create_group("demo_%d" % num)
        g.attrs["num_samples"] = np.int32(n)
        g.attrs["success"] = np.bool_(num != 3)
        g.attrs["model_file"] = "<mujoco model='m%d'/>" % num
        g.create_dataset("actions", data=np.full((n, 7), num, dtype=np.float32))
        img = (np.arange(n * 4 * 5 * 3).reshape(n, 4, 5, 3) + num) % 256
        g.create_dataset("obs/agentview_image", data=img.astype(np.uint8), compression="gzip", chunks=(1, 4, 5, 3))
        g.create_dataset("obs/robot0_eef_pos", data=np.arange(n * 3, dtype=np.float64).reshape(n, 3))
        g.create_dataset("dones", data=np.arange(n) == n - 1)
        g.create_dataset("rewards", data=np.zeros(n, dtype=np.float32))
        g.create_dataset("states/articulated/qpos", data=np.zeros((n, 2)))
    data.attrs["total"] = np.int32(sum(lengths.values()))
    data.create_dataset("not_a_demo", data=np.zeros(3))
    f.create_dataset("mask/train", data=np.array([b"demo_1"], dtype="S7"))
    f.create_dataset("mask/valid", data=["demo_12"], dtype=h5py.string_dtype())

# the authors' Meta-World layout (as tests/datasets/sampler_test.cc writes it)
def mw(path, lengths, gzip, extras):
    with h5py.File(path, "w") as f:
        f.attrs["metadata"] = json.dumps({"task": "door-lock", "camera": "corner", "image_format": "bgr"})
        for i, n in enumerate(lengths):
            g = f.create_group("traj_%d" % i)
            rgb = np.zeros((n, 4, 5, 3), dtype=np.uint8)
            rgb[..., 0] = 200; rgb[..., 1] = np.arange(n)[:, None, None]; rgb[..., 2] = 10 + i
            g.create_dataset("observations", data=rgb[..., ::-1], compression="gzip" if gzip else None)
            g.create_dataset("proprio_states", data=np.arange(n * 8, dtype=np.float32).reshape(n, 8))
            g.create_dataset("actions", data=np.full((n, 4), 0.5, dtype=np.float32))
            g.create_dataset("rewards", data=np.zeros(n))
            g.create_dataset("terminals", data=np.arange(n) == n - 1)
            if extras:
                g.attrs["metadata"] = json.dumps({"seed": i})
                g.create_dataset("full_states", data=np.zeros((n, 6)))
                g.create_dataset("successes", data=np.arange(n) >= 1)
                g.create_dataset("infos/goal", data=np.ones((n, 3)))
            else:
                g.create_dataset("states", data=np.zeros((n, 2)))
                g.create_dataset("infos/success", data=np.arange(n) >= 1)
mw(C + "/mw_two_traj.hdf5", [3, 2], True, True)
mw(C + "/mw_plain.hdf5", [2], False, False)

# the inputs of bugs found (kept as regression seeds)
with h5py.File(C + "/demo_number_overflow.hdf5", "w") as f:  # DemoNumber overflowed int64
    f.create_group("data/demo_99999999999999999999").attrs["num_samples"] = np.int64(2)
with h5py.File(C + "/huge_dims.hdf5", "w") as f:  # shapes whose byte counts overflow int64
    g = f.create_group("data/demo_0")
    g.attrs["num_samples"] = np.int64(2)
    g.create_dataset("obs/corner_image", shape=(2, 2**40, 2**40, 3), chunks=(1, 8, 8, 3), maxshape=(None,) * 4, dtype="u1")
    g.create_dataset("actions", data=np.zeros((2, 4)))
    g.create_dataset("obs/proprio", shape=(2, 2**62), chunks=(1, 8), maxshape=(None, None), dtype="f8")
with h5py.File(C + "/num_samples_1e28.hdf5", "w") as f:  # casting the float to int64 was UB
    g = f.create_group("data/demo_0")
    g.attrs["num_samples"] = np.float32(1.85e28)
    g["actions"] = np.zeros((2, 4))
with h5py.File(C + "/rewards_2d.hdf5", "w") as f:  # [N, 3] rewards made 3N rewards
    g = f.create_group("data/demo_0")
    g.attrs["num_samples"] = np.int64(2)
    g["actions"] = np.zeros((2, 4))
    g["rewards"] = np.zeros((2, 3))
with h5py.File(C + "/mw_rewards_2d.hdf5", "w") as f:  # likewise
    g = f.create_group("traj_0")
    g["observations"] = np.zeros((2, 4, 5, 3), np.uint8)
    g["proprio_states"] = np.zeros((2, 8))
    g["actions"] = np.zeros((2, 4))
    g["rewards"] = np.zeros((2, 3))
for name, t in (("mw_huge_dims", 2), ("mw_zero_frames", 0)):  # T * H * W * 3 overflowed int64
    with h5py.File(C + "/" + name + ".hdf5", "w") as f:
        g = f.create_group("traj_0")
        g.create_dataset("observations", shape=(t, 2**40, 2**40, 3), chunks=(1, 8, 8, 3), maxshape=(None,) * 4, dtype="u1")
        g.create_dataset("proprio_states", data=np.zeros((t, 8)))
        g.create_dataset("actions", data=np.zeros((t, 4)))
with h5py.File(C + "/mw_terminals_2d.hdf5", "w") as f:  # [T, 3] flags made 3T dones
    g = f.create_group("traj_0")
    g["observations"] = np.zeros((2, 4, 5, 3), np.uint8)
    g["proprio_states"] = np.zeros((2, 8))
    g["actions"] = np.zeros((2, 4))
    g["terminals"] = np.zeros((2, 3))
PY
for f in reach reach_plain lift foreign demo_number_overflow huge_dims rewards_2d num_samples_1e28; do
  /usr/bin/python3 tests/fuzz/h5_recipe.py "$TMP/$f.hdf5" "$C/robomimic/$f.recipe"
done
for f in two_traj plain terminals_2d rewards_2d huge_dims zero_frames; do
  /usr/bin/python3 tests/fuzz/h5_recipe.py "$TMP/mw_$f.hdf5" "$C/mw_layout/$f.recipe"
done

cp experiments/configs/*.yaml "$C/config/"
with_sets() {  # name config sets...
  local name=$1 config=$2; shift 2
  { cat "experiments/configs/$config"; printf '\0'; printf '%s\n' "$@" | head -c -1; } > "$C/config/$name"
}
with_sets cpu_sets.yaml metaworld_cpu.yaml train.lr=1e-4 data.batch_size=32 'model.masked=[action]'
with_sets finetune_sets.yaml metaworld_paper_finetune.yaml train.stage=pl 'train.tune={planner: last_block}' \
  'data.datasets=[{path: a.hdf5, modality: video, weight: 2}]'
with_sets paper_sets.yaml metaworld_paper.yaml train.stage=ft data.goal_style=random-next \
  'data.datasets=[{path: d.hdf5, image_keys: [corner_image], camera_names: [corner], max_per_task: 3, lazy: true}, {path: v, modality: video}]'
with_sets bc_rnn_sets.yaml bc_rnn_robosuite_paper.yaml 'data={datasets: [{path: lift.hdf5}], lookahead: 0, context: 10}'
# the inputs of bugs found (kept as regression seeds)
printf 'just a scalar' > "$C/config/scalar_root.yaml"                  # ["data"] on a scalar threw
printf 'train: 5\ndata: {datasets: [{path: a}]}\n' > "$C/config/train_scalar.yaml"  # ["stage"] likewise
printf 'model: {[a]: 1}\n' > "$C/config/list_key.yaml"                  # as<std::string>() on a list key
printf 'a: &x [*x]\n' > "$C/config/alias_cycle.yaml"                    # endless recursion
printf 'model: &a {obs: *a}\n' > "$C/config/alias_cycle_map.yaml"
printf 'model: {kind: plex}\0model.masked=&a [*a]' > "$C/config/alias_cycle_set.yaml"
printf 'data: {return_scale: .inf, valid_fraction: .nan, datasets: [{path: a}]}\n' > "$C/config/not_finite.yaml"
{ printf 'a0: &a0 [x, x]\n'; for i in $(seq 1 24); do printf 'a%d: &a%d [*a%d, *a%d]\n' $i $i $((i-1)) $((i-1)); done; } \
  > "$C/config/alias_bomb.yaml"                                          # 2^25 paths through aliases

cp tests/data/torch_save/*.pt "$C/torch_save/"
ls -l "$C"/*/ | awk '$5 > 100000 {print "make-seeds: large seed: " $0; bad=1} END {exit bad}'
echo "make-seeds: $(find "$C" -type f | wc -l) seed files"
