"""Python side of the TorchScript export parity test (tests/export/CMakeLists.txt).

Usage: check_export.py POLICY_PT INPUTS_PT

INPUTS_PT is a torch.save()'d dict written by the gtest ExportFiles.* (images/<i>,
goal/<i>, proprio, mask, timesteps, expected). Loads the export with torch.jit.load, runs
forward on the inputs and compares with the actions PlexModelImpl::Act returned in C++.
"""
import json
import sys

import torch


def main(policy_path, inputs_path):
    extra = {"config.yaml": "", "meta.json": ""}
    policy = torch.jit.load(policy_path, map_location="cpu", _extra_files=extra)
    policy.eval()
    meta = json.loads(extra["meta.json"])
    assert extra["config.yaml"].startswith(b"model:"), "config.yaml extra file is missing"
    inputs = torch.load(inputs_path)
    n = len(meta["cameras"])
    images = [inputs["images/%d" % i] for i in range(n)]
    goal = [inputs["goal/%d" % i] for i in range(n)]
    with torch.no_grad():
        got = policy(images, goal, inputs["proprio"], inputs["mask"], inputs["timesteps"])
        # dynamic batch: the first window alone gives the same action
        first = policy([x[:1] for x in images], [g[:1] for g in goal], inputs["proprio"][:1],
                       inputs["mask"][:1], inputs["timesteps"][:1])
    want = inputs["expected"]
    err = (got - want).abs().max().item()
    print("export %s: %s, cameras %s, context %d; actions %s, max |python - C++| = %.3g"
          % (policy_path, meta["signature"], meta["cameras"], meta["context"], tuple(got.shape), err))
    if got.shape != want.shape or err > 1e-5:
        print("MISMATCH", got, want)
        return 1
    if (first - want[:1]).abs().max().item() > 1e-5:
        print("MISMATCH for a batch of one", first, want[:1])
        return 1
    print("python parity OK")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
