#!/usr/bin/env python3
"""Kills `plex gen-data`, `plex train` and `plex frames` at every write and rename, then resumes.

Every step of an atomic write in plex is a numbered fault point (plex/core/files.h):
PLEX_FAULT_LOG=FILE lists them, PLEX_FAULT_AT=N sends SIGKILL to the process at point N.
For each command this script
  1. runs it once uninterrupted (the reference) and counts its fault points;
  2. for every point N: runs it in a fresh directory with PLEX_FAULT_AT=N, checks the process
     was killed, checks that no file under its final name is half-written (every HDF5 file
     opens and validates, every checkpoint's files match the sizes and hashes meta.json
     records, every JSON parses, every CSV has whole rows, every PNG is complete), then runs
     it again (`--resume` for train) and checks the result equals the reference.

`plex frames` (frame files beside a gen-data directory) is killed at every write of each frame
file and at its rename; every frame file under its final name must pass `plex frames --check`,
and the rerun must write the uninterrupted run's bytes and leave no temporary.

An experiment stage is tested the same way: the EX stage of a tiny Meta-World
generalisation experiment (its data made once and copied in), killed at every point of that
stage outside its temporary directories, then rerun; its checkpoints and the experiment's results must equal the reference.

Usage: interrupt.py --plex build/plex/plex --work DIR [--experiment MW_GENERALIZATION]
                    [--only gen-data|train|frames|experiment]
Exit status 0 when every point passed; the failures are listed otherwise.
"""
import argparse
import csv
import io
import json
import os
import shutil
import signal
import subprocess
import sys

TINY_RUN = """
model:
  hidden: 16
  obs: {{kind: image, image: {{cameras: [corner], image_size: 16, crop_size: 12, trunk: light,
                             light_channels: 4, keypoints: 4, feature_dim: 8}}}}
  planner: {{layers: 1, heads: 2, context: 4}}
  executor: {{layers: 1, heads: 2, context: 4}}
data:
  context: 4
  batch_size: 4
  valid_fraction: 0.5
  threads: 1
  datasets: [{{path: {data}, modality: visuomotor}}]
train: {{stage: ex, iterations: 2, steps_per_iteration: 2, warmup_steps: 1, valid_batches: 1,
         log_every: 1, save_iterations: true, threads: 1}}
"""


# a tiny generalisation experiment: 2 video tasks, 1 target task, 1 seed, EX-only evaluation
TINY_EXPERIMENT = """
seeds: [0]
conditions: [ex_zero_shot]
data: {video_tasks: "reach,push", target_tasks: door-lock, video_episodes: 2, play_episodes: 2,
       target_episodes: 2, play_valid_episodes: 1, video_valid_episodes: 1, image_size: 16,
       max_episode_steps: 10, threads: 1, cameras: [corner]}
model:
  hidden: 16
  obs: {kind: image, image: {cameras: [corner], image_size: 16, crop_size: 12, trunk: light,
                             light_channels: 4, keypoints: 4, feature_dim: 8}}
  proprio_dim: 8
  action_dim: 4
  planner: {layers: 1, heads: 2, context: 4}
  executor: {layers: 1, heads: 2, context: 4}
sampler: {context: 4, batch_size: 4, threads: 1, valid_fraction: 0}
ex: {iterations: 2, steps_per_iteration: 2, warmup_steps: 1, valid_batches: 1, threads: 1}
pl: {iterations: 2, steps_per_iteration: 2, warmup_steps: 1, valid_batches: 1, threads: 1}
eval: {episodes: 2, num_envs: 2, threads: 1, max_steps: 10}
"""


def fnv1a64(path):
    h = 14695981039346656037  # FNV-1a 64 offset basis
    with open(path, "rb") as f:
        for byte in f.read():
            h = ((h ^ byte) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return "%016x" % h


def leftover(name):
    return ".tmp-" in name or ".old-" in name


def run(cmd, env_extra=None, timeout=300):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.update(env_extra or {})
    return subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=timeout, text=True)


def fault_points(cmd, log):
    if os.path.exists(log):
        os.remove(log)
    r = run(cmd, {"PLEX_FAULT_LOG": log})
    if r.returncode != 0:
        sys.exit("reference run failed:\n" + " ".join(cmd) + "\n" + r.stdout)
    with open(log) as f:
        return [line.rstrip("\n").split("\t") for line in f if line.strip()]


def check_hdf5_files(plex, root, problems, where):
    for dirpath, _, files in os.walk(root):
        for name in files:
            if name.endswith(".hdf5") and not leftover(name):
                path = os.path.join(dirpath, name)
                r = run([plex, "data", "inspect", path])
                if r.returncode != 0:
                    problems.append(f"{where}: {path} is under its final name but does not validate: "
                                    f"{r.stdout.strip().splitlines()[-1:]}")


def check_checkpoint(path, problems, where):
    meta = os.path.join(path, "meta.json")
    try:
        with open(meta) as f:
            files = json.load(f)["files"]
    except Exception as e:  # noqa: BLE001 - any failure is a finding
        problems.append(f"{where}: {meta}: {e}")
        return
    present = {n for n in os.listdir(path) if n != "meta.json"}
    if present != set(files):
        problems.append(f"{where}: {path}: files {sorted(present)} but meta.json lists {sorted(files)}")
    for name, rec in files.items():
        p = os.path.join(path, name)
        if not os.path.exists(p) or os.path.getsize(p) != rec["bytes"] or fnv1a64(p) != rec["fnv1a64"]:
            problems.append(f"{where}: {p} does not match meta.json")


def check_run_dir(root, problems, where):
    for dirpath, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if not leftover(d)]
        if "meta.json" in files:
            check_checkpoint(dirpath, problems, where)
        for name in files:
            if leftover(name):
                continue
            p = os.path.join(dirpath, name)
            try:
                if name.endswith(".json"):
                    with open(p) as f:
                        json.load(f)
                elif name.endswith(".csv"):
                    with open(p, newline="") as f:
                        text = f.read()
                    if not text.endswith("\n"):
                        raise ValueError("does not end with a newline")
                    rows = list(csv.reader(io.StringIO(text)))
                    if any(len(r) != len(rows[0]) for r in rows):
                        raise ValueError("rows of different lengths")
                elif name.endswith(".png"):
                    with open(p, "rb") as f:
                        data = f.read()
                    if not data.startswith(b"\x89PNG") or b"IEND" not in data[-16:]:
                        raise ValueError("not a complete PNG")
                elif os.path.getsize(p) == 0:
                    raise ValueError("empty")
            except Exception as e:  # noqa: BLE001
                problems.append(f"{where}: {p}: {e}")


def hdf5_content(path):
    import h5py  # python3-h5py
    import numpy as np
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = np.asarray(obj[()]).tobytes()
            for k, v in obj.attrs.items():
                out[name + "@" + k] = np.asarray(v).tobytes()
        f.visititems(visit)
        for k, v in f["data"].attrs.items():
            out["data@" + k] = np.asarray(v).tobytes()
    return out


def interrupt_all(name, points, make_cmd, fresh, check_partial, resume_cmd, compare, problems):
    print(f"{name}: {len(points)} fault points")
    for n, step, path in points:
        n = int(n)
        work = fresh(n)
        r = run(make_cmd(work), {"PLEX_FAULT_AT": str(n)})
        where = f"{name} killed at point {n} ({step} {os.path.relpath(path, work) if path.startswith(work) else path})"
        if r.returncode != -signal.SIGKILL:
            problems.append(f"{where}: exit {r.returncode}, expected SIGKILL (is the point reached?)")
            continue
        check_partial(work, where)
        r = run(resume_cmd(work))
        if r.returncode != 0:
            problems.append(f"{where}: the rerun failed (exit {r.returncode}): {r.stdout.strip()[-400:]}")
            continue
        diff = compare(work)
        if diff:
            problems.append(f"{where}: the rerun differs from the uninterrupted run: {diff}")
    print(f"{name}: done")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--plex", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--experiment", help="the mw_generalization program (the experiment stage is skipped without it)")
    ap.add_argument("--only", choices=["gen-data", "train", "frames", "experiment"])
    a = ap.parse_args()
    plex = os.path.abspath(a.plex)
    work = os.path.abspath(a.work)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    problems = []

    gen = lambda out: [plex, "gen-data", "--tasks", "reach,push", "--episodes", "2", "--image-size", "16",
                       "--max-steps", "10", "--threads", "1", "--out", out, "--no-progress"]

    # ---- gen-data: two task files, each written to a temporary and renamed
    if a.only in (None, "gen-data"):
        ref = os.path.join(work, "gen_ref")
        points = fault_points(gen(ref), os.path.join(work, "gen.log"))
        reference = {t: hdf5_content(os.path.join(ref, t + ".hdf5")) for t in ("reach", "push")}

        def fresh_gen(n):
            d = os.path.join(work, f"gen_{n}")
            shutil.rmtree(d, ignore_errors=True)
            return d

        def compare_gen(d):
            for t in ("reach", "push"):
                got = hdf5_content(os.path.join(d, t + ".hdf5"))
                if got != reference[t]:
                    return f"{t}.hdf5: datasets differ ({sorted(k for k in got if got.get(k) != reference[t].get(k))[:3]})"
            left = [n for n in os.listdir(d) if leftover(n)]
            return f"leftover temporaries {left}" if left else ""

        interrupt_all("gen-data", points, gen, fresh_gen,
                      lambda d, where: check_hdf5_files(plex, d, problems, where), gen, compare_gen, problems)

    # ---- train: two iterations, latest/best/iter_NNN checkpoints, metrics, plots
    if a.only in (None, "train"):
        data = os.path.join(work, "train_data")
        r = run(gen(data))
        if r.returncode != 0:
            sys.exit("gen-data for the training run failed:\n" + r.stdout)
        config = os.path.join(work, "run.yaml")
        with open(config, "w") as f:
            f.write(TINY_RUN.format(data=os.path.join(data, "reach.hdf5")))
        train = lambda out: [plex, "train", "--config", config, "--out", out, "--quiet"]
        ref = os.path.join(work, "train_ref")
        points = fault_points(train(ref), os.path.join(work, "train.log"))

        def model_hashes(d):
            out = {}
            ck = os.path.join(d, "checkpoints")
            for name in sorted(os.listdir(ck)):
                with open(os.path.join(ck, name, "meta.json")) as f:
                    out[name] = json.load(f)["files"]["model.pt"]["fnv1a64"]
            return out

        reference = model_hashes(ref)

        def fresh_train(n):
            d = os.path.join(work, f"train_{n}")
            shutil.rmtree(d, ignore_errors=True)
            return d

        def compare_train(d):
            got = model_hashes(d)
            if got != reference:
                return f"checkpoint weights {got} != {reference}"
            left = []
            for dirpath, dirs, files in os.walk(d):
                left += [n for n in dirs + files if leftover(n)]
            return f"leftover temporaries {left}" if left else ""

        interrupt_all("train", points, train, fresh_train, lambda d, where: check_run_dir(d, problems, where),
                      lambda d: train(d) + ["--resume"], compare_train, problems)

    # ---- frames: one frame file per task file, each written to a temporary and renamed
    if a.only in (None, "frames"):
        data = os.path.join(work, "frames_data")
        r = run(gen(data))
        if r.returncode != 0:
            sys.exit("gen-data for the frames run failed:\n" + r.stdout)
        frames = lambda d: [plex, "frames", "--data", d, "--no-progress"]

        def fresh_frames(n):
            d = os.path.join(work, f"frames_{n}")
            shutil.rmtree(d, ignore_errors=True)
            shutil.copytree(data, d)  # copy2: the mtimes a frame file records are kept
            return d

        ref = fresh_frames("ref")
        points = fault_points(frames(ref), os.path.join(work, "frames.log"))

        def frame_bytes(d):
            out = {}
            for t in ("reach", "push"):
                p = os.path.join(d, t + ".hdf5.frames")
                if os.path.exists(p):
                    with open(p, "rb") as f:
                        out[t] = f.read()
            return out

        reference = frame_bytes(ref)

        def check_frames(d, where):
            for t in ("reach", "push"):
                if os.path.exists(os.path.join(d, t + ".hdf5.frames")):
                    r = run([plex, "frames", "--data", os.path.join(d, t + ".hdf5"), "--check"])
                    if r.returncode != 0:
                        problems.append(f"{where}: {t}.hdf5.frames is under its final name but does not check: "
                                        f"{r.stdout.strip().splitlines()[-1:]}")

        def compare_frames(d):
            got = frame_bytes(d)
            if got != reference:
                return f"frame files differ: {sorted(t for t in reference if got.get(t) != reference[t])}"
            left = [n for n in os.listdir(d) if leftover(n)]
            return f"leftover temporaries {left}" if left else ""

        interrupt_all("frames", points, frames, fresh_frames, check_frames, frames, compare_frames, problems)

    # ---- an experiment stage: EX of a tiny generalisation experiment
    if a.experiment and a.only in (None, "experiment"):
        exe = os.path.abspath(a.experiment)
        config = os.path.join(work, "experiment.yaml")
        with open(config, "w") as f:
            f.write(TINY_EXPERIMENT)
        experiment = lambda out: [exe, "--config", config, "--out", out]
        ref = os.path.join(work, "exp_ref")
        r = run(experiment(ref))
        if r.returncode != 0:
            sys.exit("the reference experiment failed:\n" + r.stdout)

        def fresh_exp(n):
            d = os.path.join(work, f"exp_{n}")
            shutil.rmtree(d, ignore_errors=True)
            shutil.copytree(os.path.join(ref, "data"), os.path.join(d, "data"))
            return d

        def results(d):
            with open(os.path.join(d, "results_runs.csv")) as f:
                return f.read()

        def exp_hashes(d):
            out = {}
            for dirpath, dirs, files in os.walk(d):
                if "meta.json" in files and not leftover(dirpath):
                    with open(os.path.join(dirpath, "meta.json")) as f:
                        out[os.path.relpath(dirpath, d)] = json.load(f)["files"]["model.pt"]["fnv1a64"]
            return out

        reference = (exp_hashes(ref), results(ref))
        points = fault_points(experiment(fresh_exp(0)), os.path.join(work, "exp.log"))
        # the points of the EX stage outside its temporaries: a kill inside a temporary checkpoint
        # directory is the same as a kill at its "wrote" point (the directory is discarded), and
        # every rerun here costs a whole tiny experiment; gen-data and train test every point
        stage = [p for p in points if "/seed_0/ex" in p[2] and ".tmp-" not in p[2]]

        def compare_exp(d):
            got = (exp_hashes(d), results(d))
            if got[0] != reference[0]:
                return "checkpoint weights differ: " + str(sorted(k for k in got[0] if got[0][k] != reference[0].get(k)))
            if got[1] != reference[1]:
                return "results_runs.csv differs"
            return ""

        interrupt_all("experiment EX stage", stage, experiment, fresh_exp,
                      lambda d, where: check_run_dir(os.path.join(d, "seed_0"), problems, where), experiment,
                      compare_exp, problems)

    if problems:
        print(f"{len(problems)} problem(s):")
        for p in problems:
            print("  " + p)
        return 1
    print("interrupt: every fault point resumed to the uninterrupted result")
    return 0


if __name__ == "__main__":
    sys.exit(main())
