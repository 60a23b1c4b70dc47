#!/usr/bin/env python3
"""Checks that no source file includes a header from a layer above its own.

The layers and the folders in each are those of docs/architecture.md and cmake/PlexTargets.cmake
(the CMake check covers links; this one covers #include lines, which can reach a header without
a link). The torch-free layers (ground, io) must also not include LibTorch.

    check_includes.py SOURCE_DIR      prints a summary line; exit 1 and one line per violation
    check_includes.py --self-test     the check finds the violations planted in a scratch tree
"""
import pathlib
import re
import sys
import tempfile

LAYERS = ["ground", "io", "models", "runtime", "learning", "experiment", "programs"]
# folder prefix -> layer; the longest matching prefix wins
FOLDERS = {
    "plex/core": "ground",
    "plex/report": "io",
    "envs": "io",
    "datasets/io": "io",
    "plex/models": "models",
    "plex/checkpoint": "runtime",
    "plex/deploy": "runtime",
    "plex/export": "runtime",
    "plex/distributed": "runtime",
    "datasets/sampling": "learning",
    "plex/training": "learning",
    "plex/eval": "learning",
    "plex/experiment": "experiment",
    "plex/cli": "programs",
    "experiments": "programs",
    "bench": "programs",
    "tests": "programs",
}
TORCH_FREE = {"ground", "io"}
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def layer_of(rel):
    best = None
    for prefix, layer in FOLDERS.items():
        if rel == prefix or rel.startswith(prefix + "/"):
            if best is None or len(prefix) > len(best[0]):
                best = (prefix, layer)
    return best[1] if best else None


def check(root):
    files = includes = 0
    problems = []
    for path in sorted(root.rglob("*")):
        if path.suffix not in (".h", ".cc") or not path.is_file():
            continue
        rel = path.relative_to(root).as_posix()
        if rel.startswith(("build", "third_party/", ".git/")):
            continue
        layer = layer_of(rel)
        if layer is None:
            continue
        files += 1
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            includes += 1
            bracket, target = m.groups()
            if bracket == "<":
                if layer in TORCH_FREE and target.startswith(("torch/", "ATen/", "c10/")):
                    problems.append(f"{rel}:{n}: layer {layer} is torch-free, but includes <{target}>")
                continue
            tlayer = layer_of(target)
            if tlayer is None:
                continue
            if LAYERS.index(tlayer) > LAYERS.index(layer):
                problems.append(f"{rel}:{n}: layer {layer} includes {target} (layer {tlayer}, above it)")
    return files, includes, problems


def self_test():
    planted = {
        "plex/models/a.h": '#include "plex/training/trainer.h"\n',   # models -> learning
        "plex/deploy/b.cc": '#include "datasets/sampling/sampler.h"\n',  # runtime -> learning
        "envs/c.cc": "#include <torch/torch.h>\n",                    # io is torch-free
        "plex/training/d.cc": '#include "plex/models/gpt2.h"\n#include <vector>\n',  # fine
    }
    with tempfile.TemporaryDirectory() as tmp:
        for rel, text in planted.items():
            p = pathlib.Path(tmp, rel)
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(text)
        files, includes, problems = check(pathlib.Path(tmp))
    found = sorted(p.split(":")[0] for p in problems)
    if (files, includes) != (4, 5) or found != ["envs/c.cc", "plex/deploy/b.cc", "plex/models/a.h"]:
        print(f"layering self-test FAILED: {files} files, {includes} includes, problems {problems}")
        return 1
    print("layering self-test: the 3 planted violations found, the allowed include passed")
    return 0


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
    files, includes, problems = check(root)
    for p in problems:
        print("layering: " + p)
    if problems:
        print(f"layering: {len(problems)} includes from a higher layer (docs/architecture.md)")
        return 1
    print(f"layering: {files} files, {includes} includes, no include from a higher layer")
    return 0


if __name__ == "__main__":
    sys.exit(main())
