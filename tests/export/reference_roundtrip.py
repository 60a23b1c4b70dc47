"""plex import-reference / export-reference end to end, against a state_dict laid out exactly as
the authors' trainer writes one for the paper's Meta-World instance.

The keys and shapes come from tests/data/golden/reference_paper_mw_state_dict_shapes.json (read
off a real checkpoint of the authors' code); the values are random. As in the real file, the
dict is an OrderedDict with a _metadata attribute, and every alias (VisualCore's backbone/pool,
context_encoder) is the same tensor as its original. Exits non-zero on the first failure.

usage: reference_roundtrip.py PLEX SHAPES.json MODEL.yaml WORK_DIR
"""
import collections
import json
import os
import re
import shutil
import subprocess
import sys

import torch

plex, shapes_file, config, work = sys.argv[1:5]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
shapes = json.load(open(shapes_file), object_pairs_hook=collections.OrderedDict)


def original(key):
    """The key an alias stands for (the rules of plex/models/reference_interop.h), or None."""
    k = re.sub(r"^context_encoder\.", "image_encoder.", key)
    k = re.sub(r"(\.obs_nets\.[^.]+)\.backbone\.", r"\1.nets.0.", k)
    k = re.sub(r"(\.obs_nets\.[^.]+)\.pool\.", r"\1.nets.1.", k)
    return None if k == key else k


def value(key, shape, gen):
    if key.endswith("num_batches_tracked"):
        return torch.randint(0, 10**6, shape, generator=gen, dtype=torch.int64)
    if key.endswith(".attn.bias"):
        n = shape[-1]
        return torch.tril(torch.ones(n, n, dtype=torch.uint8)).view(shape)
    return torch.randn(shape, generator=gen)


gen = torch.Generator().manual_seed(1234)
canonical = {k: value(k, s, gen) for k, s in shapes.items() if original(k) is None}
sd = collections.OrderedDict()
for k in shapes:
    sd[k] = canonical[original(k)] if original(k) else canonical[k]
sd._metadata = collections.OrderedDict([("", {"version": 1})])
assert len(sd) == 644, len(sd)

zip_file = os.path.join(work, "reference.pt")
legacy_file = os.path.join(work, "reference_legacy.pt")
torch.save(sd, zip_file)
torch.save(sd, legacy_file, _use_new_zipfile_serialization=False)


def run(*args, expect=0):
    p = subprocess.run([plex, *args], capture_output=True, text=True)
    out = p.stdout + p.stderr
    print("$ plex", " ".join(args), "->", p.returncode, "\n ", out.strip().replace("\n", "\n  "))
    if (expect == 0) != (p.returncode == 0):
        sys.exit(f"FAIL: exit status {p.returncode}, expected {'0' if expect == 0 else 'non-zero'}")
    return out


def check_roundtrip(exported, what):
    back = torch.load(exported)
    if set(back) != set(sd):
        sys.exit(f"FAIL {what}: keys differ: missing {sorted(set(sd) - set(back))[:5]}, "
                 f"extra {sorted(set(back) - set(sd))[:5]}")
    for k, t in sd.items():
        b = back[k]
        if b.dtype != t.dtype or b.shape != t.shape or not torch.equal(b, t):
            sys.exit(f"FAIL {what}: '{k}' differs ({b.dtype} {tuple(b.shape)} vs {t.dtype} {tuple(t.shape)})")
    print(f"{what}: all {len(sd)} tensors bit-identical under their reference names")


for name, src in (("zip", zip_file), ("legacy", legacy_file)):
    ck = os.path.join(work, "ck_" + name)
    out = run("import-reference", src, "--config", config, "--out", ck)
    if f"{name} format, 644 entries" not in out or "377 aliases checked equal" not in out:
        sys.exit("FAIL: import summary: " + out)
    exported = os.path.join(work, f"back_{name}.pt")
    run("export-reference", ck, "--out", exported)
    check_roundtrip(exported, name)

# without --config the model config is derived from the shapes; for the paper's instance it
# is the same config as experiments/configs/metaworld_paper.yaml, so the same checkpoint
derived = os.path.join(work, "ck_derived")
out = run("import-reference", zip_file, "--out", derived)
for line in ("hidden: 256", "cameras [corner]", "obs_transformer: context (K) 30", "inv_d_transformer: context (K) 30",
             "position relative, heads 4", "layers 3", "keypoints 32, feature_dim 64", "proprio_dim: 8", "action_dim: 4"):
    if line not in out:
        sys.exit(f"FAIL: derived config lacks '{line}'")
derived_yaml = open(os.path.join(derived, "config.yaml")).read()
given_yaml = open(os.path.join(work, "ck_zip", "config.yaml")).read()
if derived_yaml != given_yaml:
    sys.exit("FAIL: the derived config differs from metaworld_paper.yaml:\n" + derived_yaml + "\nvs\n" + given_yaml)
exported = os.path.join(work, "back_derived.pt")
run("export-reference", derived, "--out", exported)
check_roundtrip(exported, "derived config")
# a setting the shapes cannot decide comes from --set; one they decide must agree with them
run("import-reference", zip_file, "--out", os.path.join(work, "ck_set"), "--set", "masked=[action]")
if "masked: [action]\n" not in open(os.path.join(work, "ck_set", "config.yaml")).read():
    sys.exit("FAIL: --set masked did not reach the config")
run("import-reference", zip_file, "--out", os.path.join(work, "ck_wrong"), "--set", "hidden=128", expect=2)

# the imported checkpoint is a normal one: the TorchScript export takes it
run("export", os.path.join(work, "ck_zip"), "--out", os.path.join(work, "policy.ts"))

# an alias that differs from its original by one value is refused, naming both keys
bad = collections.OrderedDict((k, v) for k, v in sd.items())
alias = "context_encoder.obs_nets.corner_image.nets.3.weight"
bad[alias] = sd[alias].clone()
bad[alias].view(-1)[7] += 1.0
bad_file = os.path.join(work, "bad_alias.pt")
torch.save(bad, bad_file)
out = run("import-reference", bad_file, "--config", config, "--out", os.path.join(work, "ck_bad"), expect=2)
if alias not in out or "differs" not in out or os.path.exists(os.path.join(work, "ck_bad")):
    sys.exit("FAIL: the changed alias was not refused by name (or a checkpoint was written)")

# an existing checkpoint is not replaced without --overwrite; --out onto the input is refused
run("import-reference", zip_file, "--config", config, "--out", os.path.join(work, "ck_zip"), expect=2)
run("export-reference", os.path.join(work, "ck_zip"), "--out", work, expect=2)

# --strict on a checkpoint without kept tensors (as if trained here) makes every reference key
ck = os.path.join(work, "ck_zip")
os.remove(os.path.join(ck, "reference_extra.pt"))
loose = os.path.join(work, "loose.pt")
out = run("export-reference", ck, "--out", loose)
if "strict=False" not in out:
    sys.exit("FAIL: a loose export must say strict=False")
missing = set(sd) - set(torch.load(loose))
strict = os.path.join(work, "strict.pt")
run("export-reference", ck, "--out", strict, "--strict")
back = torch.load(strict)
if set(back) != set(sd):
    sys.exit(f"FAIL strict: keys differ: missing {sorted(set(sd) - set(back))[:5]}, extra {sorted(set(back) - set(sd))[:5]}")
for k, s in shapes.items():
    if list(back[k].shape) != s or back[k].dtype != sd[k].dtype:
        sys.exit(f"FAIL strict: '{k}' is {back[k].dtype} {list(back[k].shape)}, the reference has {sd[k].dtype} {s}")
for k in sd:
    if k not in missing and not torch.equal(back[k], sd[k]):
        sys.exit(f"FAIL strict: model tensor '{k}' changed")
print(f"strict: {len(back)} keys with the reference's shapes and dtypes ({len(missing)} made)")
print("reference round trip OK")
