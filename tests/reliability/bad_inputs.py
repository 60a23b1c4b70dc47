#!/usr/bin/python3
"""Hostile inputs for the `plex` program, and the reliability table they produce.

Every case feeds `plex` one bad input (a damaged HDF5 file, a wrong YAML config, a bad
`--set`, a damaged checkpoint, an output path that would destroy something, a bad number on
the command line) and checks the project's standard for bad input:

  * the exit status is the expected one (2 for a user error; never 0, never a signal);
  * the combined stdout + stderr matches the case's pattern: the message names the file,
    the key or path, what was expected and what was found;
  * no C++ backtrace, "terminate called", "Exception raised from" or "frame #" text;
  * no file that existed before the command (the fixtures, the case's inputs, a user's
    files) was modified or deleted;
  * it ends within the timeout (a timeout is a failure: "hang").

The valid fixtures are made first with plex itself (gen-data, train, export-reference);
each case derives its bad input from copies of them in its own directory $WORK/<id>.
Cases marked `pending=` are known to fail on the current code (the text says what is wrong
now): they run and are reported, but do not fail the suite, and the table says "pending".

    /usr/bin/python3 tests/reliability/bad_inputs.py --plex build/plex/plex \
        --work /tmp/plex-reliability --table /tmp/plex-reliability.md \
        [--check-docs docs/reliability-cases.md | --update-docs docs/reliability-cases.md]

Stdlib + numpy + h5py only (Debian's python3-numpy, python3-h5py).
"""

import argparse
import concurrent.futures
import difflib
import hashlib
import json
import os
import re
import resource
import shlex
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

TIMEOUT_S = 60
MEMORY_LIMIT = 8 << 30  # address space of each command: a huge allocation fails instead of swapping the machine
BACKTRACE = re.compile(r"terminate called|Exception raised from|frame #\d|\(no backtrace available\)|"
                       r"Segmentation fault|core dumped|AddressSanitizer")
MARKER = ".plex-reliability-work"  # --work is wiped only when it holds this file (or is empty)
REGENERATE = ("/usr/bin/python3 tests/reliability/bad_inputs.py --plex build/plex/plex "
              "--work /tmp/plex-reliability --update-docs docs/reliability-cases.md")


# ---------------------------------------------------------------------------------------------
# cases

class Case:
    """One hostile input. `args` follow `plex`; in args, setups and patterns {C} is this case's
    directory ($WORK/<id>), {FX} the fixtures ($WORK/fixtures), {W} the work directory."""

    def __init__(self, cls, id, name, args, expect, setup=(), exit=2, pending=None, timeout=TIMEOUT_S):
        self.cls, self.id, self.name, self.args, self.expect = cls, id, name, list(args), expect
        self.setup = list(setup) if isinstance(setup, (list, tuple)) else [setup]
        self.exit, self.pending, self.timeout = exit, pending, timeout


def allof(*parts):
    """A pattern that needs every part on one line, in any order (what the message must say,
    not how it says it)."""
    return "(?m)^" + "".join("(?=.*?%s)" % p for p in parts)


def lit(s):
    return re.escape(s)


# --- fixtures ------------------------------------------------------------------------------

TINY_MODEL = """\
model:
  hidden: 16
  obs: {kind: image, image: {cameras: [corner], image_size: 16, crop_size: 12, trunk: light,
                             light_channels: 4, keypoints: 4, feature_dim: 8}}
  planner: {layers: 1, heads: 2, context: 4}
  executor: {layers: 1, heads: 2, context: 4}
"""

# the tiny_run.yaml of tests/training/CMakeLists.txt; DATASET is replaced by a path
TINY_RUN = TINY_MODEL + """\
data:
  context: 4
  batch_size: 4
  valid_fraction: 0.5
  threads: 1
  datasets: [{path: DATASET, modality: visuomotor}]
train: {stage: ex, iterations: 2, steps_per_iteration: 2, warmup_steps: 2, valid_batches: 1, log_every: 1}
"""


def make_fixtures(ctx):
    """Valid inputs, made by plex itself: a Robomimic file, a run config, a run stopped after
    its first iteration (checkpoints/latest with optimizer.pt, rng.pt, trainer.json; best),
    a reference state_dict."""
    fx = ctx.fx
    os.makedirs(fx)
    steps = [
        ["gen-data", "--tasks", "reach", "--episodes", "2", "--image-size", "16", "--max-steps", "12",
         "--out", fx + "/data", "--no-progress"],
        ["train", "--config", fx + "/run.yaml", "--out", fx + "/run", "--stop-after", "2", "--quiet"],
        ["export-reference", fx + "/run/checkpoints/best", "--out", fx + "/state_dict.pt"],
    ]
    write(fx + "/run.yaml", TINY_RUN.replace("DATASET", fx + "/data/reach.hdf5"))
    write(fx + "/model.yaml", TINY_MODEL)
    for argv in steps:
        r = run_plex(ctx, argv, timeout=300)
        if r.returncode != 0:
            sys.exit("fixture failed: plex %s\n(exit %s)\n%s%s" % (" ".join(argv), r.returncode, r.stdout, r.stderr))
    for p in ["data/reach.hdf5", "run/checkpoints/latest/optimizer.pt", "run/checkpoints/latest/rng.pt",
              "run/checkpoints/latest/trainer.json", "run/checkpoints/best/model.pt", "state_dict.pt"]:
        if not os.path.exists(os.path.join(fx, p)):
            sys.exit("fixture missing after setup: " + os.path.join(fx, p))


# --- setup helpers: each returns f(ctx, case_dir) ---------------------------------------------

def write(path, text, mode="w"):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, mode) as f:
        f.write(text)


def expand(ctx, s, cdir):
    return s.replace("{C}", cdir).replace("{FX}", ctx.fx).replace("{W}", ctx.work)


def h5(edit=None, name="reach.hdf5"):
    """A copy of the fixture file as {C}/name, edited in place with h5py."""
    def f(ctx, c):
        dst = os.path.join(c, name)
        shutil.copy(os.path.join(ctx.fx, "data", "reach.hdf5"), dst)
        if edit:
            with h5py.File(dst, "r+") as fh:
                edit(fh)
    return f


def file_bytes(name, data):
    def f(ctx, c):
        write(os.path.join(c, name), data, "wb" if isinstance(data, bytes) else "w")
    return f


def truncate(path, keep):
    """Keep the first `keep` bytes (a fraction if < 1) of {C}-relative `path`."""
    def f(ctx, c):
        p = os.path.join(c, path)
        n = os.path.getsize(p)
        size = int(n * keep) if keep < 1 else int(keep)
        with open(p, "r+b") as fh:
            fh.truncate(size)
    return f


def flip_byte(path, where=0.5):
    def f(ctx, c):
        p = os.path.join(c, path)
        with open(p, "r+b") as fh:
            data = bytearray(fh.read())
            i = int(len(data) * where)
            data[i] ^= 0xFF
            fh.seek(0)
            fh.write(data)
    return f


def copy_fx(src, dst):
    """Copies fixture file or directory `src` ({FX}-relative) to {C}/dst."""
    def f(ctx, c):
        s, d = os.path.join(ctx.fx, src), os.path.join(c, dst)
        os.makedirs(os.path.dirname(d), exist_ok=True)
        if os.path.isdir(s):
            shutil.copytree(s, d)
        else:
            shutil.copy(s, d)
    return f


def run_yaml(dataset="{C}/reach.hdf5", edit=None, name="run.yaml", text=None):
    """{C}/run.yaml: the tiny run config on `dataset`, optionally text-edited (the edit must
    change the text: a case that tests nothing is an error)."""
    def f(ctx, c):
        t = text if text is not None else TINY_RUN.replace("DATASET", dataset)
        if edit:
            new = edit(t)
            if new == t:
                raise RuntimeError("setup: the YAML edit changed nothing")
            t = new
        write(os.path.join(c, name), expand(ctx, t, c))
    return f


def replace(old, new, count=1):
    def f(t):
        if old not in t:
            raise RuntimeError("setup: %r not in the YAML" % old)
        return t.replace(old, new, count)
    return f


def rehash(ckpt):
    """Rewrites the size and FNV-1a hash meta.json records for every file of checkpoint
    directory {C}/ckpt, as if the edited files had been written by plex: the case then tests
    what the loader does with the content, past the corruption check."""
    def fnv1a64(p):
        h = 14695981039346656037  # FNV-1a 64 offset basis
        with open(p, "rb") as fh:
            for b in fh.read():
                h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
        return "%016x" % h

    def f(ctx, c):
        d = os.path.join(c, ckpt)
        meta = os.path.join(d, "meta.json")
        with open(meta) as fh:
            j = json.load(fh)
        for name in list(j["files"]):
            p = os.path.join(d, name)
            j["files"][name] = {"bytes": os.path.getsize(p), "fnv1a64": fnv1a64(p)}
        with open(meta, "w") as fh:
            json.dump(j, fh, indent=2)
    return f


def edit_file(path, fn):
    def f(ctx, c):
        p = os.path.join(c, path)
        with open(p) as fh:
            t = fh.read()
        new = fn(t)
        if new == t:
            raise RuntimeError("setup: the edit of %s changed nothing" % path)
        with open(p, "w") as fh:
            fh.write(new)
    return f


def edit_json(path, fn):
    """Parses {C}-relative JSON file `path`, lets fn change the object in place, writes it back."""
    def f(ctx, c):
        p = os.path.join(c, path)
        with open(p) as fh:
            j = json.load(fh)
        fn(j)
        with open(p, "w") as fh:
            json.dump(j, fh, separators=(",", ":"))
            fh.write("\n")
    return f


def user_dir(name="mine"):
    """A directory of the user's with a file in it: must survive every case."""
    def f(ctx, c):
        write(os.path.join(c, name, "notes.txt"), "my notes, not plex's\n")
    return f


def mkdir(name):
    def f(ctx, c):
        os.makedirs(os.path.join(c, name), exist_ok=True)
    return f


# --- h5py edits -------------------------------------------------------------------------------

def replace_ds(fh, path, data=None, **kw):
    attrs = dict(fh[path].attrs) if path in fh else {}
    if path in fh:
        del fh[path]
    if data is not None:
        fh.create_dataset(path, data=data, **kw)
    else:
        fh.create_dataset(path, **kw)
    for k, v in attrs.items():
        fh[path].attrs[k] = v


def set_value(path, fn):
    def e(fh):
        a = fh[path][()]
        fn(a)
        replace_ds(fh, path, a)
    return e


def zero_length_demo(fh):
    g = fh["data/demo_1"]
    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            todo.append((obj.name, obj.shape[1:], obj.dtype))
    todo = []
    g.visititems(visit)
    for path, rest, dtype in todo:
        replace_ds(fh, path, np.zeros((0,) + rest, dtype=dtype))
    g.attrs["num_samples"] = 0
    fh["data"].attrs["total"] = int(fh["data/demo_0"].attrs["num_samples"])


def chain(*edits):
    def e(fh):
        for x in edits:
            x(fh)
    return e


# --- the case list ----------------------------------------------------------------------------

TRAIN = ["train", "--config", "{C}/run.yaml", "--out", "{C}/out", "--quiet"]
TRAIN_FX = ["train", "--config", "{FX}/run.yaml", "--out", "{C}/out", "--quiet"]
CKPT = "{FX}/run/checkpoints/best"
EVAL_FAST = ["--episodes", "1", "--max-steps", "3"]
# where a message must name the case's HDF5 file
H5 = lit("{C}/reach.hdf5")


def h5case(id, name, edit, expect, pending=None, command="train", name_file="reach.hdf5", setup=None):
    """An HDF5 case: plex train on (or plex data inspect of) an edited copy of the fixture file."""
    if setup is None:
        setup = [h5(edit, name_file)]
    if command == "train":
        return Case("HDF5", id, name, TRAIN, expect, setup + [run_yaml("{C}/" + name_file)], pending=pending)
    return Case("HDF5", id, name, ["data", "inspect", "{C}/" + name_file], expect, setup, pending=pending)


def cases():
    C = []
    add = C.append

    # ---- HDF5 / Robomimic files ------------------------------------------------------------
    add(h5case("h5-not-hdf5", "a text file named .hdf5", None,
               allof(H5, "not an HDF5 file"), command="inspect",
               setup=[file_bytes("reach.hdf5", "demo_0,demo_1\n1,2,3\n")]))
    add(h5case("h5-not-hdf5-train", "a text file named .hdf5 as a training dataset", None,
               allof(H5, "not an HDF5 file"), setup=[file_bytes("reach.hdf5", "actions: [1, 2, 3]\n")]))
    add(h5case("h5-empty", "an empty (0-byte) file", None, allof(H5, "empty"),
               setup=[file_bytes("reach.hdf5", b"")]))
    add(h5case("h5-truncated", "truncated to half its size", None,
               allof(H5, "(truncat|corrupt)"), command="inspect", setup=[h5(), truncate("reach.hdf5", 0.5)]))
    add(h5case("h5-truncated-train", "truncated to half its size, as a training dataset", None,
               allof(H5, "(truncat|corrupt)"), setup=[h5(), truncate("reach.hdf5", 0.5)]))
    add(h5case("h5-missing-file", "the dataset path does not exist", None,
               allof(lit("{C}/no-such.hdf5"), "(no such file|does not exist|not found)"),
               setup=[], name_file="no-such.hdf5"))
    add(h5case("h5-dir-no-files", "a dataset directory without .hdf5 files", None,
               allof(lit("{C}/empty-dir"), r"\.hdf5"), setup=[mkdir("empty-dir")], name_file="empty-dir"))
    add(h5case("h5-no-data-group", "no 'data' group", lambda f: f.move("data", "dataz"),
               allof(H5, "'data'", "missing")))
    add(h5case("h5-no-demos", "a 'data' group without demos", chain(
        lambda f: [f["data"].move(k, "x" + k) for k in list(f["data"].keys())],
        lambda f: f["data"].attrs.__setitem__("total", 0), lambda f: f.__delitem__("mask")),
        allof(H5, "demo")))
    add(h5case("h5-actions-missing-demo1", "'actions' missing in demo_1 (demo_0 is fine)",
               lambda f: f.__delitem__("data/demo_1/actions"), allof(H5, "demo_1", "'actions'", "missing")))
    add(h5case("h5-actions-wrong-dim", "actions with 7 columns, the model has action_dim 4",
               chain(lambda f: replace_ds(f, "data/demo_0/actions", np.zeros((12, 7))),
                     lambda f: replace_ds(f, "data/demo_1/actions", np.zeros((12, 7)))),
               allof(H5, "actions", r"\b7\b", r"\b4\b")))
    add(h5case("h5-actions-dim-differs", "demo_1's actions have 5 columns, demo_0's 4",
               lambda f: replace_ds(f, "data/demo_1/actions", np.zeros((12, 5))),
               allof(H5, "demo_1", "actions", r"\b5\b", r"\b4\b")))
    add(h5case("h5-actions-1d", "actions of shape (12,) instead of (N, A)",
               lambda f: replace_ds(f, "data/demo_0/actions", np.zeros(12)),
               allof(H5, "demo_0", "actions", lit("(12,)"), r"\(N, A\)")))
    add(h5case("h5-actions-strings", "actions stored as strings",
               lambda f: replace_ds(f, "data/demo_0/actions", np.array([[b"a"] * 4] * 12)),
               allof(H5, "demo_0", "actions", "string", "numeric")))
    add(h5case("h5-nan-actions", "NaN in demo_1's actions",
               set_value("data/demo_1/actions", lambda a: a.__setitem__((3, 1), np.nan)),
               allof(H5, "demo_1", "actions", "(NaN|nan|finite)")))
    add(h5case("h5-inf-actions", "+Inf in demo_0's actions",
               set_value("data/demo_0/actions", lambda a: a.__setitem__((0, 0), np.inf)),
               allof(H5, "demo_0", "actions", "(inf|finite)")))
    add(h5case("h5-nan-proprio", "NaN in demo_0's obs/proprio",
               set_value("data/demo_0/obs/proprio", lambda a: a.__setitem__((5, 2), np.nan)),
               allof(H5, "demo_0", "proprio", "(NaN|nan|finite)")))
    add(h5case("h5-zero-length-demo", "demo_1 has 0 steps (num_samples 0, empty datasets)", zero_length_demo,
               allof(H5, "demo_1", r"\b0\b", "(step|sample|empty|length)")))
    add(h5case("h5-num-samples-mismatch", "num_samples 20 but 12 rows",
               lambda f: f["data/demo_1"].attrs.__setitem__("num_samples", 20),
               allof(H5, "demo_1", r"\b12\b", r"\b20\b", "num_samples")))
    add(h5case("h5-num-samples-negative", "num_samples = -5",
               lambda f: f["data/demo_0"].attrs.__setitem__("num_samples", -5),
               allof(H5, "demo_0", "num_samples", "-5", "(>= ?0|negative|expected)"), command="inspect"))
    add(h5case("h5-num-samples-missing", "no num_samples attribute",
               lambda f: f["data/demo_1"].attrs.__delitem__("num_samples"),
               allof(H5, "demo_1", "num_samples", "missing"), command="inspect"))
    add(h5case("h5-num-samples-string", "num_samples is the string '12'",
               lambda f: f["data/demo_0"].attrs.__setitem__("num_samples", "12"),
               allof(H5, "demo_0", "num_samples", "string", "integer"), command="inspect"))
    add(h5case("h5-total-mismatch", "data.total = 99, the demos sum to 24",
               lambda f: f["data"].attrs.__setitem__("total", 99),
               allof(H5, "total", r"\b99\b", r"\b24\b"), command="inspect"))
    add(h5case("h5-env-args-int", "data.env_args is an integer, not a JSON string",
               lambda f: f["data"].attrs.__setitem__("env_args", 7), allof(H5, "env_args", "string")))
    add(h5case("h5-env-args-not-json", "data.env_args is not JSON",
               lambda f: f["data"].attrs.__setitem__("env_args", "{env_name: [reach"), allof(H5, "env_args", "JSON")))
    add(h5case("h5-image-missing", "obs/corner_image missing in demo_1",
               lambda f: f.__delitem__("data/demo_1/obs/corner_image"),
               allof(H5, "demo_1", "obs/corner_image", "missing")))
    add(h5case("h5-proprio-missing", "obs/proprio missing in demo_1",
               lambda f: f.__delitem__("data/demo_1/obs/proprio"), allof(H5, "demo_1", "obs/proprio", "missing")))
    add(h5case("h5-image-rank3", "an image dataset of rank 3 (no channel axis)",
               lambda f: replace_ds(f, "data/demo_0/obs/corner_image", np.zeros((12, 16, 16), np.uint8)),
               allof(H5, "demo_0", "obs/corner_image", lit("(12, 16, 16)"), r"\(N, H, W, 3\)")))
    add(h5case("h5-image-float", "float32 images instead of uint8",
               lambda f: replace_ds(f, "data/demo_0/obs/corner_image", np.zeros((12, 16, 16, 3), np.float32)),
               allof(H5, "demo_0", "obs/corner_image", "float32", "uint8")))
    add(h5case("h5-image-size-differs", "demo_1's images are 8x8, demo_0's 16x16",
               lambda f: replace_ds(f, "data/demo_1/obs/corner_image", np.zeros((12, 8, 8, 3), np.uint8)),
               allof(H5, "demo_1", "corner_image", "8x8", "16x16")))
    add(h5case("h5-image-huge-dims", "images claiming 65536x65536 pixels (nothing stored)",
               lambda f: replace_ds(f, "data/demo_0/obs/corner_image", shape=(12, 65536, 65536, 3), dtype="u1",
                                    chunks=(1, 64, 64, 3)),
               allof(H5, "demo_0", "corner_image", "65536")))
    add(h5case("h5-actions-huge-dims", "actions claiming 2^31 columns (nothing stored)",
               chain(*[lambda f, d=d: replace_ds(f, "data/%s/actions" % d, shape=(12, 2 ** 31), dtype="f8",
                                                 chunks=(1, 1024)) for d in ("demo_0", "demo_1")]),
               allof(H5, "actions", "2147483648")))
    add(h5case("h5-mask-missing-demo", "mask/valid names demo_7, which does not exist",
               lambda f: replace_ds(f, "mask/valid", np.array([b"demo_7"])), allof(H5, "mask/valid", "demo_7")))
    add(h5case("h5-mask-ints", "mask/train holds integers, not demo names",
               lambda f: replace_ds(f, "mask/train", np.array([0])), allof(H5, "mask/train", "string")))
    add(Case("HDF5", "h5-split-file-no-masks", "split: file but the file has no masks", TRAIN,
             allof(H5, "mask/train", "(none|missing|no mask)"),
             [h5(lambda f: f.__delitem__("mask")),
              run_yaml(edit=replace("modality: visuomotor", "modality: visuomotor, split: file"))]))
    add(Case("HDF5", "h5-filter-key-missing", "filter_key names a mask the file lacks", TRAIN,
             allof(H5, "20_percent", "train", "valid"),
             [h5(), run_yaml(edit=replace("modality: visuomotor", "modality: visuomotor, filter_key: 20_percent"))]))
    add(h5case("h5-dangling-external-link", "obs/corner_image is an external link to a missing file",
               lambda f: (f.__delitem__("data/demo_1/obs/corner_image"),
                          f["data/demo_1/obs"].__setitem__("corner_image", h5py.ExternalLink("gone.hdf5", "/img"))),
               allof(H5, "demo_1", "corner_image", r"gone\.hdf5")))
    add(h5case("h5-demo-is-dataset", "data/demo_1 is a dataset, not a group",
               chain(lambda f: f.__delitem__("data/demo_1"),
                     lambda f: f["data"].create_dataset("demo_1", data=np.zeros(3)),
                     lambda f: f["data"].attrs.__setitem__("total", 12)),
               allof(H5, "demo_1", "group")))
    add(Case("HDF5", "h5-goal-demos-not-hdf5", "eval --goal-demos names a text file",
             ["eval", CKPT, "--task", "reach", "--goal-source", "demos", "--goal-demos", "{C}/goals.hdf5"] + EVAL_FAST,
             allof(lit("{C}/goals.hdf5"), "not an HDF5 file"), [file_bytes("goals.hdf5", "nope\n")]))
    add(Case("HDF5", "h5-inspect-missing", "data inspect of a missing file", ["data", "inspect", "{C}/none.hdf5"],
             allof(lit("{C}/none.hdf5"), "no such file")))

    # ---- YAML run configs (plex train --config) ------------------------------------------------
    RUN = lit("{C}/run.yaml")

    def ycase(id, name, edit, expect, pending=None, text=None):
        return Case("YAML", id, name, TRAIN, expect, [run_yaml("{FX}/data/reach.hdf5", edit=edit, text=text)],
                    pending=pending)

    add(ycase("yaml-unknown-key", "unknown key train.stagee", replace("stage: ex", "stagee: ex"),
              allof(RUN, lit("'train.stagee'"), "unknown key", "stage")))
    add(ycase("yaml-unknown-model-key", "unknown key model.planner.layerz", replace("layers: 1", "layerz: 1"),
              allof(RUN, lit("'model.planner.layerz'"), "unknown key")))
    add(ycase("yaml-unknown-section", "unknown top-level section", lambda t: t + "evaluate: {episodes: 3}\n",
              allof(RUN, lit("'evaluate'"), "unknown key")))
    add(ycase("yaml-wrong-type", "batch_size: four", replace("batch_size: 4", "batch_size: four"),
              allof(RUN, lit("data.batch_size"), "'four'", "integer")))
    add(ycase("yaml-list-for-scalar", "lr given as a list", replace("stage: ex,", "stage: ex, lr: [1, 2],"),
              allof(RUN, lit("train.lr"), "scalar")))
    add(ycase("yaml-map-for-list", "datasets given as a map",
              lambda t: t.replace("datasets: [{path:", "datasets: {a: {path:").replace("visuomotor}]", "visuomotor}}"),
              allof(RUN, lit("data.datasets"), "list")))
    add(ycase("yaml-duplicate-key", "batch_size given twice", replace("batch_size: 4", "batch_size: 4\n  batch_size: 8"),
              allof(RUN, "batch_size", "(duplicate|twice|more than once)")))
    add(ycase("yaml-duplicate-section", "two train: sections", lambda t: t + "train: {stage: bc}\n",
              allof(RUN, "train", "(duplicate|twice|more than once)")))
    add(ycase("yaml-negative-batch", "batch_size: -4", replace("batch_size: 4", "batch_size: -4"),
              allof(RUN, lit("data.batch_size"), ">= 1", "-4")))
    add(ycase("yaml-zero-context", "data.context: 0", replace("context: 4\n  batch", "context: 0\n  batch"),
              allof(RUN, lit("data.context"), ">= 1", r"\b0\b")))
    add(ycase("yaml-zero-hidden", "model.hidden: 0", replace("hidden: 16", "hidden: 0"),
              allof(RUN, lit("model.hidden"), ">= 2", r"\b0\b")))
    add(ycase("yaml-negative-lr", "train.lr: -1", replace("stage: ex,", "stage: ex, lr: -1,"),
              allof(RUN, lit("train.lr"), "> 0", "-1")))
    add(ycase("yaml-zero-iterations", "train.iterations: 0", replace("iterations: 2", "iterations: 0"),
              allof(RUN, lit("train.iterations"), ">= 1", r"\b0\b")))
    add(ycase("yaml-valid-fraction", "valid_fraction: 1.5", replace("valid_fraction: 0.5", "valid_fraction: 1.5"),
              allof(RUN, lit("data.valid_fraction"), lit("[0, 1)"), lit("1.5"))))
    add(ycase("yaml-weight-zero", "a dataset with weight 0",
              replace("modality: visuomotor", "modality: visuomotor, weight: 0"),
              allof(RUN, r"datasets\[0\]", "weight", "> 0", r"\b0\b")))
    add(ycase("yaml-image-keys-empty", "image_keys: []",
              replace("modality: visuomotor", "modality: visuomotor, image_keys: []"),
              allof(RUN, "image_keys", "(empty|at least one|no image)")))
    add(ycase("yaml-cameras-empty", "model cameras: []", replace("cameras: [corner]", "cameras: []"),
              allof(RUN, lit("model.obs.image.cameras"), "at least one")))
    add(ycase("yaml-bad-stage", "train.stage: pretrain", replace("stage: ex", "stage: pretrain"),
              allof(RUN, lit("train.stage"), "'pretrain'", "ex", "bc")))
    add(ycase("yaml-context-too-long", "data.context 8 > planner.context 4",
              replace("context: 4\n  batch", "context: 8\n  batch"),
              allof(RUN, lit("data.context"), r"\b8\b", r"\b4\b")))
    add(ycase("yaml-device-cuda", "train.device: cuda on a CPU build", replace("stage: ex,", "stage: ex, device: cuda,"),
              allof(RUN, lit("train.device"), "cuda", "CUDA")))
    add(ycase("yaml-int-overflow", "batch_size: 99999999999 (no int)",
              replace("batch_size: 4", "batch_size: 99999999999"),
              allof(RUN, lit("data.batch_size"), "99999999999", "integer")))
    add(ycase("yaml-empty", "an empty file", None, allof(RUN, "empty"), text=""))
    add(ycase("yaml-not-a-map", "a list, not a mapping", None, allof(RUN, "map", "(list|sequence)"),
              text="- model\n- data\n- train\n"))
    add(ycase("yaml-scalar", "a bare string", None, allof(RUN, "map", "(string|scalar)"), text="hello\n"))
    add(ycase("yaml-tab-indent", "a tab used for indentation", lambda t: t.replace("  context: 4", "\tcontext: 4"),
              allof(RUN, "(line|tab)")))
    add(ycase("yaml-syntax-error", "an unclosed flow map", replace("train: {stage: ex,", "train: {stage: ex, [,"),
              allof(RUN, "(syntax|line)")))
    add(Case("YAML", "yaml-binary", "binary data (an HDF5 file given as the config)",
             ["train", "--config", "{C}/reach.hdf5", "--out", "{C}/out", "--quiet"],
             allof(lit("{C}/reach.hdf5"), "(syntax|map|YAML|UTF)"), [h5()]))
    add(Case("YAML", "yaml-missing-file", "the config file does not exist",
             ["train", "--config", "{C}/nope.yaml", "--out", "{C}/out", "--quiet"],
             allof(lit("{C}/nope.yaml"), "(cannot open|no such file|does not exist)")))
    add(Case("YAML", "yaml-is-directory", "the config path is a directory",
             ["train", "--config", "{C}/confdir", "--out", "{C}/out", "--quiet"],
             allof(lit("{C}/confdir"), "directory"), [mkdir("confdir")]))
    add(Case("YAML", "yaml-init-missing", "train.init names a missing checkpoint", TRAIN,
             allof(lit("{C}/nockpt"), "train.init", "(no such|does not exist|not found)"),
             [run_yaml("{FX}/data/reach.hdf5", edit=replace("stage: ex,", "stage: ex, init: {C}/nockpt,"))]))
    add(Case("YAML", "yaml-model-config-bad", "model-summary of a file with an unknown key",
             ["model-summary", "--config", "{C}/model.yaml"],
             allof(lit("{C}/model.yaml"), lit("'model.planner.layerz'"), "unknown key"),
             [file_bytes("model.yaml", "model:\n  planner: {layerz: 2}\n")]))

    # ---- --set overrides: the message names the --set, not only the file it overrides ------------
    def scase(id, name, spec, expect, pending=None):
        return Case("--set", id, name, TRAIN_FX + ["--set", spec], expect, pending=pending)

    NOT_SET = "exit 2, but the message blames run.yaml, not the --set: "
    add(scase("set-no-equals", "no '='", "train.lr", allof(lit("--set train.lr"), "key.path=value")))
    add(scase("set-empty-key", "empty key", "=5", allof(lit("--set =5"), "key.path=value")))
    add(scase("set-empty-segment", "empty segment in the key path", "train..lr=1",
              allof(lit("--set train..lr=1"), "empty key")))
    add(scase("set-unknown-key", "unknown key", "train.stagee=ex",
              allof("--set", lit("'train.stagee'"), "unknown key")))
    add(scase("set-bad-type", "an integer key given 'abc'", "data.batch_size=abc",
              allof("--set", lit("data.batch_size"), "'abc'", "integer")))
    add(scase("set-bad-number", "a number key given '1e'", "train.lr=1e",
              allof("--set", lit("train.lr"), "'1e'", "number")))
    add(scase("set-float-for-int", "an integer key given 2.5", "train.iterations=2.5",
              allof("--set", lit("train.iterations"), "'2.5'", "integer")))
    add(scase("set-nan", "lr = nan", "train.lr=nan", allof("--set", lit("train.lr"), "nan")))
    add(scase("set-negative", "batch_size = -3", "data.batch_size=-3",
              allof("--set", lit("data.batch_size"), ">= 1", "-3")))
    add(scase("set-into-scalar", "a key path through a scalar", "data.batch_size.x=1",
              allof(lit("--set data.batch_size.x=1"), "'batch_size'", "not a map")))
    add(scase("set-bad-yaml", "an unparsable value", "train={", allof(lit("--set train={"), "(parse|syntax)")))
    add(scase("set-list-for-scalar", "a list for a scalar", "train.lr=[1,2]",
              allof("--set", lit("train.lr"), "scalar")))
    add(scase("set-bad-enum", "stage = xx", "train.stage=xx", allof("--set", lit("train.stage"), "'xx'", "ex")))

    # ---- checkpoints ---------------------------------------------------------------------------
    ck = lit("{C}/ckpt")
    EXPORT = ["export", "{C}/ckpt", "--out", "{C}/policy.pt"]
    RESUME = ["train", "--config", "{FX}/run.yaml", "--out", "{C}/run", "--resume", "--quiet"]
    BACKTRACE_NOW = "exit 1: 'error: PytorchStreamReader failed reading zip archive: failed finding central directory' " \
                    "and a c10 backtrace ('Exception raised from ...', 'frame #0: ...'); the file is not named"

    add(Case("checkpoint", "ckpt-missing-dir", "export of a missing directory", EXPORT,
             allof(ck, "(no such|does not exist|not found)")))
    add(Case("checkpoint", "ckpt-is-file", "export of a file, not a directory", EXPORT,
             allof(ck, "(not a checkpoint|directory)"), [file_bytes("ckpt", "x\n")]))
    add(Case("checkpoint", "ckpt-no-model", "model.pt missing", EXPORT, allof(ck, "model.pt", "missing"),
             [copy_fx("run/checkpoints/best", "ckpt"), lambda ctx, c: os.remove(c + "/ckpt/model.pt")]))
    add(Case("checkpoint", "ckpt-no-config", "config.yaml missing", EXPORT, allof(ck, "config.yaml", "missing"),
             [copy_fx("run/checkpoints/best", "ckpt"), lambda ctx, c: os.remove(c + "/ckpt/config.yaml")]))
    add(Case("checkpoint", "ckpt-model-truncated", "model.pt truncated to half", EXPORT,
             allof(lit("{C}/ckpt/model.pt"), "(truncat|corrupt|not a model archive)"),
             [copy_fx("run/checkpoints/best", "ckpt"), truncate("ckpt/model.pt", 0.5)]))
    add(Case("checkpoint", "ckpt-model-empty", "model.pt is empty", EXPORT,
             allof(lit("{C}/ckpt/model.pt"), "(empty|truncat|corrupt|not a model archive)"),
             [copy_fx("run/checkpoints/best", "ckpt"), truncate("ckpt/model.pt", 0)]))
    add(Case("checkpoint", "ckpt-model-flipped", "one byte flipped in model.pt's tensor data", EXPORT,
             allof(lit("{C}/ckpt/model.pt"), "(corrupt|checksum|CRC|hash)"),
             [copy_fx("run/checkpoints/best", "ckpt"), flip_byte("ckpt/model.pt", 0.5)]))
    add(Case("checkpoint", "ckpt-other-model", "config.yaml of another model (hidden 32) beside model.pt", EXPORT,
             allof(lit("{C}/ckpt/model.pt"), "parameter", "shape", "32", "16"),
             [copy_fx("run/checkpoints/best", "ckpt"),
              edit_file("ckpt/config.yaml", lambda t: t.replace("hidden: 16", "hidden: 32")), rehash("ckpt")]))
    add(Case("checkpoint", "ckpt-config-garbage", "config.yaml with an unknown key", EXPORT,
             allof(lit("{C}/ckpt/config.yaml"), "'model.colour'", "unknown key"),
             [copy_fx("run/checkpoints/best", "ckpt"), edit_file("ckpt/config.yaml", lambda t: t + "  colour: red\n"),
              rehash("ckpt")]))
    add(Case("checkpoint", "ckpt-config-edited", "config.yaml edited by hand (meta.json's hash no longer matches)",
             EXPORT, allof(lit("{C}/ckpt/config.yaml"), "(hash|bytes)", "(edited|corrupt|replaced)"),
             [copy_fx("run/checkpoints/best", "ckpt"), edit_file("ckpt/config.yaml", lambda t: t + "# edited\n")]))
    add(Case("checkpoint", "ckpt-eval-truncated", "eval of a checkpoint with a truncated model.pt",
             ["eval", "{C}/ckpt", "--task", "reach"] + EVAL_FAST,
             allof(lit("{C}/ckpt/model.pt"), "(truncat|corrupt|not a model archive)"),
             [copy_fx("run/checkpoints/best", "ckpt"), truncate("ckpt/model.pt", 0.7)]))
    add(Case("checkpoint", "ckpt-init-truncated", "train.init from a checkpoint with a truncated model.pt", TRAIN,
             allof(lit("{C}/ckpt/model.pt"), "(truncat|corrupt|not a model archive)"),
             [copy_fx("run/checkpoints/best", "ckpt"), truncate("ckpt/model.pt", 0.5),
              run_yaml("{FX}/data/reach.hdf5", edit=replace("stage: ex,", "stage: ex, init: {C}/ckpt,"))]))
    add(Case("checkpoint", "ckpt-init-other-model", "train.init from a checkpoint of another model (hidden 32)", TRAIN,
             allof(lit("{C}/ckpt"), "train.init", "hidden"),
             [copy_fx("run/checkpoints/best", "ckpt"),
              edit_file("ckpt/config.yaml", lambda t: t.replace("hidden: 16", "hidden: 32")), rehash("ckpt"),
              run_yaml("{FX}/data/reach.hdf5", edit=replace("stage: ex,", "stage: ex, init: {C}/ckpt,"))]))

    L = "run/checkpoints/latest/"
    add(Case("checkpoint", "resume-optimizer-truncated", "--resume with a truncated optimizer.pt", RESUME,
             allof(lit("{C}/" + L + "optimizer.pt"), "(truncat|corrupt|cannot)"),
             [copy_fx("run", "run"), truncate(L + "optimizer.pt", 0.5)]))
    add(Case("checkpoint", "resume-rng-truncated", "--resume with a truncated rng.pt", RESUME,
             allof(lit("{C}/" + L + "rng.pt"), "(truncat|corrupt|cannot)"),
             [copy_fx("run", "run"), truncate(L + "rng.pt", 0.5)]))
    add(Case("checkpoint", "resume-model-flipped", "--resume with a byte flipped in latest/model.pt", RESUME,
             allof(lit("{C}/" + L + "model.pt"), "(corrupt|checksum|CRC|hash)"),
             [copy_fx("run", "run"), flip_byte(L + "model.pt", 0.5)]))
    add(Case("checkpoint", "resume-step-negative", "--resume with trainer.json step -100", RESUME,
             allof(lit("{C}/" + L + "trainer.json"), "step", "-100"),
             [copy_fx("run", "run"), edit_json(L + "trainer.json", lambda j: j.__setitem__("step", -100)),
              rehash("run/checkpoints/latest")], timeout=20))
    add(Case("checkpoint", "resume-trainer-edited", "--resume with trainer.json edited (meta.json's hash no longer matches)",
             RESUME, allof(lit("{C}/" + L + "trainer.json"), "(hash|bytes)", "(edited|replaced|corrupt)"),
             [copy_fx("run", "run"), edit_json(L + "trainer.json", lambda j: j.__setitem__("step", 1))]))
    add(Case("checkpoint", "resume-trainer-not-json", "--resume with trainer.json cut in half (not JSON)", RESUME,
             allof(lit("{C}/" + L + "trainer.json"), "(parse|JSON|json)"),
             [copy_fx("run", "run"), edit_file(L + "trainer.json", lambda t: t[: len(t) // 2])]))
    add(Case("checkpoint", "resume-trainer-key-missing", "--resume with trainer.json lacking 'rows'", RESUME,
             allof(lit("{C}/" + L + "trainer.json"), "rows"),
             [copy_fx("run", "run"), edit_json(L + "trainer.json", lambda j: j.__setitem__("rowz", j.pop("rows"))),
              rehash("run/checkpoints/latest")]))
    add(Case("checkpoint", "resume-other-config", "--resume with another config (--set train.lr=1)",
             RESUME + ["--set", "train.lr=1"],
             allof(lit("{C}/run/config.yaml"), "--resume", "config"), [copy_fx("run", "run")]))
    add(Case("checkpoint", "import-ref-truncated", "import-reference of a truncated state_dict",
             ["import-reference", "{C}/sd.pt", "--config", "{FX}/model.yaml", "--out", "{C}/imported"],
             allof(lit("{C}/sd.pt"), "(truncat|corrupt|zip|end of|not a)"),
             [copy_fx("state_dict.pt", "sd.pt"), truncate("sd.pt", 0.5)]))
    add(Case("checkpoint", "import-ref-not-torch", "import-reference of a text file",
             ["import-reference", "{C}/sd.pt", "--config", "{FX}/model.yaml", "--out", "{C}/imported"],
             allof(lit("{C}/sd.pt"), "(not a|format|zip|torch.save)"), [file_bytes("sd.pt", "hello\n")]))

    # ---- output paths: nothing of the user's (or an input) may be replaced -------------------------
    mine = lit("{C}/mine")
    EVAL = ["eval", CKPT, "--task", "reach"] + EVAL_FAST
    add(Case("output path", "export-out-user-dir", "export --out: an existing directory holding a user's file",
             ["export", CKPT, "--out", "{C}/mine"], allof(mine, "directory"), [user_dir()]))
    add(Case("output path", "export-out-is-input", "export --out: the input checkpoint directory itself",
             ["export", "{C}/ckpt", "--out", "{C}/ckpt"], allof(ck, "(input|directory)"),
             [copy_fx("run/checkpoints/best", "ckpt")]))
    add(Case("output path", "export-out-model-pt", "export --out: the checkpoint's own model.pt",
             ["export", "{C}/ckpt", "--out", "{C}/ckpt/model.pt"], allof(lit("{C}/ckpt/model.pt"), "input"),
             [copy_fx("run/checkpoints/best", "ckpt")]))
    add(Case("output path", "export-out-no-parent", "export --out: the parent is a file",
             ["export", CKPT, "--out", "{C}/afile/policy.pt"], allof(lit("{C}/afile"), "(directory|not a)"),
             [file_bytes("afile", "x\n")]))
    add(Case("output path", "export-ref-out-is-input", "export-reference --out: the input checkpoint",
             ["export-reference", "{C}/ckpt", "--out", "{C}/ckpt"], allof(ck, "input"),
             [copy_fx("run/checkpoints/best", "ckpt")]))
    add(Case("output path", "export-ref-out-user-dir", "export-reference --out: a user's directory",
             ["export-reference", CKPT, "--out", "{C}/mine"], allof(mine, "directory"), [user_dir()]))
    add(Case("output path", "import-ref-out-user-dir", "import-reference --out: a user's non-checkpoint directory",
             ["import-reference", "{FX}/state_dict.pt", "--config", "{FX}/model.yaml", "--out", "{C}/mine", "--overwrite"],
             allof(mine, "not a checkpoint"), [user_dir()]))
    add(Case("output path", "import-ref-out-exists", "import-reference --out: an existing checkpoint, no --overwrite",
             ["import-reference", "{FX}/state_dict.pt", "--config", "{FX}/model.yaml", "--out", "{C}/ckpt"],
             allof(ck, "exists", "--overwrite"), [copy_fx("run/checkpoints/best", "ckpt")]))
    add(Case("output path", "eval-json-dir", "eval --json: an existing directory holding a user's file",
             EVAL + ["--json", "{C}/mine"], allof(mine, "--json", "directory"), [user_dir()]))
    add(Case("output path", "eval-csv-dir", "eval --csv: an existing directory holding a user's file",
             EVAL + ["--csv", "{C}/mine"], allof(mine, "--csv", "directory"), [user_dir()]))
    add(Case("output path", "eval-json-is-model", "eval --json: the checkpoint's own model.pt",
             ["eval", "{C}/ckpt", "--task", "reach"] + EVAL_FAST + ["--json", "{C}/ckpt/model.pt"],
             allof(lit("{C}/ckpt/model.pt"), "--json", "input"), [copy_fx("run/checkpoints/best", "ckpt")]))
    add(Case("output path", "eval-json-is-ckpt-dir", "eval --json: the checkpoint directory",
             ["eval", "{C}/ckpt", "--task", "reach"] + EVAL_FAST + ["--json", "{C}/ckpt"],
             allof(ck, "--json", "(input|directory)"), [copy_fx("run/checkpoints/best", "ckpt")]))
    add(Case("output path", "eval-csv-json-same", "eval --csv and --json name the same file",
             EVAL + ["--csv", "{C}/out.txt", "--json", "{C}/out.txt"],
             allof(lit("{C}/out.txt"), "--csv", "--json", "same")))
    add(Case("output path", "eval-video-dir-file", "eval --video-dir: an existing regular file",
             EVAL + ["--video-episodes", "0", "--video-dir", "{C}/afile"],
             allof(lit("{C}/afile"), "(directory|not a)"), [file_bytes("afile", "mine\n")]))
    add(Case("output path", "envs-check-csv-dir", "envs check --csv: an existing directory holding a user's file",
             ["envs", "check", "--tasks", "reach", "--episodes", "1", "--csv", "{C}/mine"],
             allof(mine, "--csv", "directory"), [user_dir()]))
    add(Case("output path", "render-out-dir", "envs render --out: an existing directory holding a user's file",
             ["envs", "render", "--task", "reach", "--size", "16", "--out", "{C}/mine"],
             allof(mine, "directory"), [user_dir()]))
    add(Case("output path", "gen-data-out-file", "gen-data --out: an existing regular file",
             ["gen-data", "--tasks", "reach", "--episodes", "1", "--max-steps", "3", "--image-size", "16",
              "--out", "{C}/afile", "--no-progress"],
             allof(lit("{C}/afile"), "(not a directory|directory)"), [file_bytes("afile", "mine\n")]))
    add(Case("output path", "train-out-nonempty", "train into an existing run directory without --resume",
             ["train", "--config", "{FX}/run.yaml", "--out", "{C}/run", "--quiet"],
             allof(lit("{C}/run"), "(not empty|exists)", "--resume"), [copy_fx("run", "run")]))
    add(Case("output path", "train-out-user-dir", "train --out: a user's directory with other files",
             ["train", "--config", "{FX}/run.yaml", "--out", "{C}/mine", "--quiet"],
             allof(mine, "(not empty|exists)"), [user_dir()]))
    add(Case("output path", "train-out-file", "train --out: an existing regular file",
             ["train", "--config", "{FX}/run.yaml", "--out", "{C}/afile", "--quiet"],
             allof(lit("{C}/afile"), "(file|directory)"), [file_bytes("afile", "mine\n")]))

    # ---- CLI: devices, tasks, cameras, subcommands -----------------------------------------------------
    add(Case("CLI", "eval-device-cuda", "eval --device cuda on a CPU build",
             ["eval", CKPT, "--task", "reach", "--device", "cuda"] + EVAL_FAST, allof("--device", "cuda", "CUDA")))
    add(Case("CLI", "eval-device-bogus", "eval --device tpu9",
             ["eval", CKPT, "--task", "reach", "--device", "tpu9"] + EVAL_FAST, allof("device", "'tpu9'", "cpu")))
    add(Case("CLI", "eval-unknown-task", "eval --task no-such-task",
             ["eval", CKPT, "--task", "no-such-task"] + EVAL_FAST, allof("'no-such-task'", "(unknown|no such)")))
    add(Case("CLI", "gen-data-unknown-task", "gen-data --tasks reach,no-such-task",
             ["gen-data", "--tasks", "reach,no-such-task", "--episodes", "1", "--out", "{C}/data", "--no-progress"],
             allof("'no-such-task'", "(unknown|no such)")))
    add(Case("CLI", "gen-data-bad-camera", "gen-data --cameras nosuchcam",
             ["gen-data", "--tasks", "reach", "--episodes", "1", "--max-steps", "3", "--cameras", "nosuchcam",
              "--out", "{C}/data", "--no-progress"], allof("nosuchcam", "corner")))
    add(Case("CLI", "render-bad-camera", "envs render --camera nosuchcam",
             ["envs", "render", "--task", "reach", "--size", "16", "--camera", "nosuchcam", "--out", "{C}/r.png"],
             allof("nosuchcam", "corner")))
    add(Case("CLI", "unknown-subcommand", "an unknown subcommand", ["no-such-command"], allof("no-such-command")))
    add(Case("CLI", "missing-required", "train without --out", ["train", "--config", "{FX}/run.yaml"],
             allof("--out", "required")))
    add(Case("CLI", "inspect-directory", "data inspect of a directory", ["data", "inspect", "{C}/adir"],
             allof(lit("{C}/adir"), "directory"), [mkdir("adir")]))

    # ---- several processes (docs/distributed.md) --------------------------------------------------
    add(Case("distributed", "nproc-batch-indivisible", "train --nproc 2 with a global batch of 3",
             TRAIN_FX + ["--nproc", "2", "--set", "data.batch_size=3"],
             allof("data.batch_size", r"\b3\b", "multiple of the 2 processes")))
    add(Case("distributed", "nproc-nccl-on-cpu", "train --nproc 2 with backend nccl on a CPU LibTorch",
             TRAIN_FX + ["--nproc", "2", "--set", "train.distributed.backend=nccl"], allof("nccl", "CUDA LibTorch")))
    add(Case("distributed", "dist-backend-unknown", "train.distributed.backend: mpi",
             TRAIN_FX + ["--set", "train.distributed.backend=mpi"], allof("train.distributed.backend", "mpi", "gloo")))
    add(Case("distributed", "dist-timeout-zero", "train.distributed.timeout_s: 0",
             TRAIN_FX + ["--set", "train.distributed.timeout_s=0"], allof("train.distributed.timeout_s", "> 0")))
    add(Case("distributed", "nproc-zero", "train --nproc 0", TRAIN_FX + ["--nproc", "0"], allof("--nproc", r"\b0\b")))

    # ---- numbers on the command line -------------------------------------------------------------
    GEN = ["gen-data", "--tasks", "reach", "--max-steps", "3", "--image-size", "16", "--out", "{C}/data", "--no-progress"]
    GEN1 = GEN + ["--episodes", "1"]
    HUGE_BOUND = "(the upper bound is DBL_MAX written out: 309 digits)"

    def ncase(id, name, argv, expect, pending=None):
        return Case("CLI number", id, name, argv, expect, pending=pending)

    add(ncase("gen-seed-negative", "gen-data --seed -1", GEN1 + ["--seed", "-1"], allof("--seed", "-1")))
    add(ncase("gen-noise-negative", "gen-data --noise-std -2", GEN1 + ["--noise-std", "-2"],
              allof("--noise-std", "-2")))
    add(ncase("gen-noise-nan", "gen-data --noise-std nan", GEN1 + ["--noise-std", "nan"],
              allof("--noise-std", "nan")))
    add(ncase("gen-episodes-zero", "gen-data --episodes 0", GEN + ["--episodes", "0"],
              allof("--episodes", r"\b0\b", "(positive|>= ?1|at least 1)")))
    add(ncase("gen-episodes-huge", "gen-data --episodes 99999999999 (no int)", GEN + ["--episodes", "99999999999"],
              allof("--episodes", "99999999999", "(integer|range|too large)")))
    add(ncase("gen-episodes-word", "gen-data --episodes two", GEN + ["--episodes", "two"],
              allof("--episodes", "two", "integer")))
    add(ncase("gen-image-size-huge", "gen-data --image-size 100000", GEN1 + ["--image-size", "100000"],
              allof("--image-size", "100000", "512")))
    add(ncase("gen-valid-fraction", "gen-data --valid-fraction 1.5", GEN1 + ["--valid-fraction", "1.5"],
              allof("--valid-fraction", lit("1.5"), "(range|between|\\[0, 1\\])")))
    add(ncase("gen-threads-negative", "gen-data --threads -1", GEN1 + ["--threads", "-1"],
              allof("--threads", "-1", "(>= ?0|negative)")))
    add(ncase("eval-seed-negative", "eval --seed -1", EVAL + ["--seed", "-1"], allof("--seed", "-1")))
    add(ncase("eval-episodes-zero", "eval --episodes 0", ["eval", CKPT, "--task", "reach", "--episodes", "0"],
              allof("--episodes", r"\b0\b", "(positive|>= ?1|at least 1)")))
    add(ncase("eval-max-steps-negative", "eval --max-steps -5", ["eval", CKPT, "--task", "reach", "--max-steps", "-5"],
              allof("--max-steps", "-5", "(>= ?0|negative)")))
    add(ncase("eval-num-envs-huge", "eval --num-envs 99999999999 (no int)", EVAL + ["--num-envs", "99999999999"],
              allof("--num-envs", "99999999999", "(integer|range|too large)")))
    add(ncase("eval-video-size-word", "eval --video-size big", ["eval", CKPT, "--task", "reach", "--video-size", "big"],
              allof("--video-size", "big", "(integer|16)")))
    add(ncase("check-noise-nan", "envs check --noise-std nan",
              ["envs", "check", "--tasks", "reach", "--episodes", "1", "--noise-std", "nan"],
              allof("--noise-std", "nan")))
    add(ncase("check-min-success-range", "envs check --min-success 2 (a rate is in [0, 1])",
              ["envs", "check", "--tasks", "reach", "--episodes", "1", "--min-success", "2"],
              allof("--min-success", r"\b2\b")))
    add(ncase("overfit-lr-nan", "overfit --lr nan", ["overfit", "--config", "{FX}/model.yaml", "--lr", "nan", "--steps", "2"],
              allof("--lr", "nan")))
    add(ncase("overfit-steps-negative", "overfit --steps -3", ["overfit", "--config", "{FX}/model.yaml", "--steps", "-3"],
              allof("--steps", "-3", "(positive|>= ?1|at least 1)")))
    add(ncase("train-stop-after-word", "train --stop-after soon", TRAIN_FX + ["--stop-after", "soon"],
              allof("--stop-after", "soon", "integer")))
    return C


# ---------------------------------------------------------------------------------------------
# running

class Ctx:
    def __init__(self, plex, work):
        self.plex = os.path.abspath(plex)
        self.work = os.path.abspath(work)
        self.fx = os.path.join(self.work, "fixtures")


def limits():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def wait_for_binary(path, patience=600):
    """The binary may be relinked under us: wait until it exists and has not changed for 3 s."""
    t0 = time.time()
    while True:
        try:
            st = os.stat(path)
            if os.access(path, os.X_OK) and time.time() - st.st_mtime > 3:
                return
        except FileNotFoundError:
            pass
        if time.time() - t0 > patience:
            sys.exit("plex binary %s missing or changing for %d s" % (path, patience))
        time.sleep(1)


class Result:
    def __init__(self, returncode, stdout, stderr, seconds, hang=False):
        self.returncode, self.stdout, self.stderr, self.seconds, self.hang = returncode, stdout, stderr, seconds, hang


def run_plex(ctx, argv, timeout=TIMEOUT_S, cwd=None):
    env = dict(os.environ, OMP_NUM_THREADS="1", LP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    for attempt in range(3):
        wait_for_binary(ctx.plex)
        t0 = time.time()
        try:
            p = subprocess.Popen([ctx.plex] + argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=cwd or ctx.work,
                                 env=env, preexec_fn=limits, start_new_session=True)
        except OSError as e:  # ETXTBSY / ENOENT / ENOEXEC while the binary is being relinked
            if attempt == 2:
                raise
            time.sleep(5)
            continue
        try:
            out, err = p.communicate(timeout=timeout)
            return Result(p.returncode, out.decode("utf-8", "replace"), err.decode("utf-8", "replace"), time.time() - t0)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            out, err = p.communicate()
            return Result(None, out.decode("utf-8", "replace"), err.decode("utf-8", "replace"), time.time() - t0, hang=True)


def snapshot(paths):
    """{file: (sha256, size, mtime_ns)} of every file under `paths`, and the set of directories."""
    files, dirs = {}, set()
    for root in paths:
        if not os.path.exists(root):
            continue
        walk = [(root, [], [])] if os.path.isfile(root) else os.walk(root)
        for d, _, names in walk:
            if os.path.isfile(d):
                names, d = [os.path.basename(d)], os.path.dirname(d)
            else:
                dirs.add(d)
            for n in names:
                p = os.path.join(d, n)
                if os.path.islink(p) or not os.path.isfile(p):
                    continue
                st = os.stat(p)
                h = hashlib.sha256()
                with open(p, "rb") as f:
                    for block in iter(lambda: f.read(1 << 20), b""):
                        h.update(block)
                files[p] = (h.hexdigest(), st.st_size, st.st_mtime_ns)
    return files, dirs


def damage(before, after, ctx, cdir):
    """What happened to files that existed before the command."""
    bf, bd = before
    af, ad = after
    out = []
    for p, (h, size, mtime) in sorted(bf.items()):
        rel = normalize(p, ctx, cdir)
        if p not in af:
            out.append("deleted " + rel)
        elif af[p][0] != h:
            out.append("modified " + rel)
        elif af[p][2] != mtime:
            out.append("rewritten (same content) " + rel)
    for d in sorted(bd - ad):
        out.append("directory removed " + normalize(d, ctx, cdir))
    return out


def normalize(text, ctx, cdir=None):
    """Scratch paths as $C (the case's directory) and $WORK; no PIDs or addresses."""
    if cdir:
        for p in sorted({cdir, os.path.realpath(cdir)}, key=len, reverse=True):
            text = text.replace(p, "$C")
    for p in sorted({ctx.work, os.path.realpath(ctx.work)}, key=len, reverse=True):
        text = text.replace(p, "$WORK")
    for p in {ctx.plex, os.path.realpath(ctx.plex)}:
        text = text.replace(p, "plex")
    text = re.sub(r"\.(tmp|old)-\d+", r".\1-PID", text)
    text = re.sub(r"0x[0-9a-fA-F]{6,}", "0x…", text)
    text = re.sub(r"\b[1-9][0-9]* bytes\b", "N bytes", text)  # file sizes depend on the simulator and gzip
    # checkpoint sizes and content hashes: trainer.json holds timings, so they differ run to run
    text = re.sub(r"meta\.json records [0-9]+", "meta.json records N", text)
    text = re.sub(r"\b[0-9a-f]{16}\b", "HASH", text)
    return text


def first_line(res):
    for stream in (res.stderr, res.stdout):
        for line in stream.splitlines():
            if line.strip():
                return line.strip()
    return ""


def run_case(ctx, case):
    cdir = os.path.join(ctx.work, case.id)
    os.makedirs(cdir)
    problems = []
    try:
        for s in case.setup:
            s(ctx, cdir)
    except Exception as e:  # a broken fixture edit is the suite's bug: fail loudly
        return dict(case=case, problems=["setup failed: %s: %s" % (type(e).__name__, e)], res=None, message="", cdir=cdir)
    argv = [expand(ctx, a, cdir) for a in case.args]
    before = snapshot([ctx.fx, cdir])
    res = run_plex(ctx, argv, timeout=case.timeout, cwd=cdir)
    after = snapshot([ctx.fx, cdir])
    text = normalize(res.stdout + res.stderr, ctx, cdir)
    if res.hang:
        problems.append("hang: no exit within %d s" % case.timeout)
    elif res.returncode < 0:
        try:
            name = signal.Signals(-res.returncode).name
        except ValueError:
            name = "?"
        problems.append("killed by signal %d (%s)" % (-res.returncode, name))
    elif res.returncode == 0:
        problems.append("exit 0 on bad input")
    elif res.returncode != case.exit:
        problems.append("exit %d, expected %d" % (res.returncode, case.exit))
    if not res.hang:
        if not re.search(pattern_for(case.expect), text):
            problems.append("message does not match %s" % pattern_for(case.expect))
    m = BACKTRACE.search(text)
    if m:
        problems.append("backtrace/crash text in the output: %r" % m.group(0))
    problems += damage(before, after, ctx, cdir)
    return dict(case=case, problems=problems, res=res, message=normalize(first_line(res), ctx, cdir), cdir=cdir)


def pattern_for(expect):
    """The case's pattern with {C}/{FX}/{W} standing for the normalised paths ($C, $WORK/fixtures,
    $WORK). Patterns hold lit('{C}/x') = re.escape('{C}/x'), which escapes the braces too."""
    p = expect
    for token, value in (("{C}", "$C"), ("{FX}", "$WORK/fixtures"), ("{W}", "$WORK")):
        p = p.replace(re.escape(token), re.escape(value)).replace(token, re.escape(value))
    return p


# ---------------------------------------------------------------------------------------------
# the table

def shown_command(ctx, case):
    argv = [a for a in case.args if a not in ("--quiet", "--no-progress")]
    argv = [a.replace("{C}", "$C").replace("{FX}", "$WORK/fixtures").replace("{W}", "$WORK") for a in argv]
    s = "plex " + " ".join(a if a.startswith("$") else shlex.quote(a) for a in argv)
    return trim(s, 120)


def trim(s, n):
    return s if len(s) <= n else s[: n - 1] + "…"


def cell(s):
    return s.replace("|", "\\|").replace("`", "'")


def table(ctx, results):
    lines = [
        "# Reliability cases: hostile inputs to `plex`",
        "",
        "Generated by `tests/reliability/bad_inputs.py` (CTest: `reliability.bad_inputs`, which fails when this",
        "file differs from what the script generates). Do not edit by hand; regenerate with",
        "",
        "    " + REGENERATE,
        "",
        "Each row is one bad input, derived from valid fixtures that plex itself wrote (`gen-data`, a `train` run",
        "stopped after its first iteration, `export-reference`) in the scratch directory `$WORK`; `$C` is the",
        "case's own directory, `$WORK/<case id>` (run one case with `--only <case id>`). A case passes when plex",
        "exits with the expected status (2: a user error), its message names the file, key or path, what was",
        "expected and what was found, it prints no C++ backtrace, and no file that existed before the command",
        "(an input, a user's file) was modified or deleted. *pending* rows fail on the current code: their last",
        "column says what happens now instead of the message.",
        "",
        "| # | input | case | command | exit | first line of the message |",
        "|---|---|---|---|---|---|",
    ]
    for i, r in enumerate(results, 1):
        c = r["case"]
        if c.pending:
            exit_col, msg = "pending", "*now:* " + cell(c.pending)
        else:
            exit_col = str(r["res"].returncode) if r["res"] and not r["res"].hang else "hang"
            msg = "`" + cell(trim(r["message"], 160)) + "`"
        lines.append("| %d | %s | %s (`%s`) | `%s` | %s | %s |" % (i, c.cls, cell(c.name), c.id,
                                                                   cell(shown_command(ctx, c)), exit_col, msg))
    counts = {}
    for r in results:
        counts[r["case"].cls] = counts.get(r["case"].cls, 0) + 1
    pending = sum(1 for r in results if r["case"].pending)
    lines += ["", "%d cases (%s); %d pending." % (len(results), ", ".join("%s %d" % kv for kv in counts.items()), pending), ""]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plex", required=True, help="the plex binary")
    ap.add_argument("--work", required=True, help="scratch directory (wiped at start)")
    ap.add_argument("--table", help="write the generated Markdown table here")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--check-docs", metavar="MD", help="fail if this committed table differs from the generated one")
    g.add_argument("--update-docs", metavar="MD", help="rewrite this table")
    ap.add_argument("--only", metavar="REGEX", help="run only the cases whose id matches (no docs check/update)")
    ap.add_argument("--jobs", type=int, default=2, help="cases run side by side (default 2)")
    ap.add_argument("-v", "--verbose", action="store_true", help="print every case's output")
    a = ap.parse_args()

    ctx = Ctx(a.plex, a.work)
    if not os.path.exists(ctx.plex):
        wait_for_binary(ctx.plex, patience=120)
    all_cases = cases()
    ids = [c.id for c in all_cases]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        sys.exit("duplicate case ids: %s" % ", ".join(sorted(dup)))
    selected = [c for c in all_cases if not a.only or re.search(a.only, c.id)]
    if a.only and a.update_docs:
        sys.exit("--only and --update-docs do not go together (the table lists every case)")

    t0 = time.time()
    if os.path.isdir(ctx.work) and os.listdir(ctx.work):
        if not os.path.exists(os.path.join(ctx.work, MARKER)):
            sys.exit("--work %s is not empty and was not made by this script; refusing to wipe it" % ctx.work)
        shutil.rmtree(ctx.work)
    elif os.path.exists(ctx.work) and not os.path.isdir(ctx.work):
        sys.exit("--work %s is not a directory" % ctx.work)
    os.makedirs(ctx.work, exist_ok=True)
    write(os.path.join(ctx.work, MARKER), "scratch directory of tests/reliability/bad_inputs.py (wiped at its start)\n")
    make_fixtures(ctx)
    print("fixtures: %.1f s" % (time.time() - t0), flush=True)

    results = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        futures = [pool.submit(run_case, ctx, c) for c in selected]
        for c, fut in zip(selected, futures):
            r = fut.result()
            results.append(r)
            report(ctx, r, a.verbose)

    failed = [r for r in results if r["problems"] and not r["case"].pending]
    pending = [r for r in results if r["case"].pending]
    fixed = [r for r in pending if not r["problems"]]
    elapsed = time.time() - t0
    print("\n%d cases: %d passed, %d FAILED, %d pending (%d of them pass now); %.0f s" % (
        len(results), len(results) - len(failed) - len(pending), len(failed), len(pending), len(fixed), elapsed))
    for r in failed:
        print("  FAILED %s: %s" % (r["case"].id, "; ".join(r["problems"])))
    for r in fixed:
        print("  pending case %s passes now: remove its pending= and regenerate the table" % r["case"].id)

    status = 1 if failed else 0
    if not a.only:
        md = table(ctx, results)
        if a.table:
            write(os.path.abspath(a.table), md)
        if a.update_docs:
            write(os.path.abspath(a.update_docs), md)
            print("wrote " + a.update_docs)
        if a.check_docs:
            try:
                with open(a.check_docs) as f:
                    old = f.read()
            except FileNotFoundError:
                old = ""
            if old != md:
                sys.stdout.writelines(difflib.unified_diff(old.splitlines(True), md.splitlines(True),
                                                           a.check_docs + " (committed)", "generated"))
                print("\n%s differs from the generated table; regenerate it with\n    %s" % (a.check_docs, REGENERATE))
                status = 1
            else:
                print(a.check_docs + " is up to date")
    elif a.check_docs:
        print("--only: the docs check is skipped")
    return status


def report(ctx, r, verbose):
    """One line per case; a failure (or -v) with its problems and the tail of its output."""
    c, res = r["case"], r["res"]
    took = " (%.1f s)" % res.seconds if res else ""
    if c.pending:
        tag = "pending" if r["problems"] else "PENDING-NOW-PASSES"
    else:
        tag = "FAIL" if r["problems"] else "ok"
    print("%-18s %-12s %-28s%s" % (tag, c.cls, c.id, took), flush=True)
    if c.pending and r["problems"] and not verbose:
        exit = "hang" if res and res.hang else (res.returncode if res else "-")
        print("    now: exit %s: %s" % (exit, trim(r["message"], 200)))
        print("    problems: " + trim("; ".join(r["problems"]), 400))
        return
    if r["problems"] or verbose or c.pending:
        for p in r["problems"]:
            print("    - " + p)
        if c.pending:
            print("    (pending: %s)" % c.pending)
        if res:
            print("    exit %s; output:" % ("hang" if res.hang else res.returncode))
            out = normalize((res.stdout + res.stderr).strip(), ctx, r["cdir"])
            for line in out.splitlines()[-12:]:
                print("      | " + line[:300])


if __name__ == "__main__":
    sys.exit(main())
