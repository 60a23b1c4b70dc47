"""Writes the small torch.save files the reader tests use (tests/models/torch_save_test.cc).
Run with Debian's python3-torch (1.13): /usr/bin/python3 make_fixtures.py DIR. The files are
committed; this script is their provenance. Values are fixed (no random draws)."""
import collections
import os
import sys

import torch

out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))

w = torch.arange(6, dtype=torch.float32).view(2, 3) / 4
sd = collections.OrderedDict()
sd["lin.weight"] = w
sd["lin.weight_t"] = w.t()                      # a strided view of the same storage
sd["lin.bias"] = torch.tensor([-1.5, 2.25], dtype=torch.float64)
sd["bn.num_batches_tracked"] = torch.tensor(7)  # int64 scalar
sd["attn.bias"] = torch.tril(torch.ones(3, 3, dtype=torch.uint8)).view(1, 1, 3, 3)
sd["flags"] = torch.tensor([True, False, True])
sd["half"] = torch.tensor([0.5, -2.0], dtype=torch.float16)
sd["empty"] = torch.zeros(0, 4)
sd["tail"] = torch.arange(10, dtype=torch.int32)[4:7]  # storage offset 4
sd._metadata = collections.OrderedDict([("", {"version": 1}), ("lin", {"version": 1})])

torch.save(sd, os.path.join(out, "state_dict_zip.pt"))
torch.save(sd, os.path.join(out, "state_dict_legacy.pt"), _use_new_zipfile_serialization=False)
torch.save(dict(sd), os.path.join(out, "plain_dict.pt"))
torch.save({"model": sd, "step": 3}, os.path.join(out, "training_checkpoint.pt"))
torch.save([w], os.path.join(out, "list.pt"))
torch.save(collections.OrderedDict([("p", torch.nn.Parameter(w.clone()))]), os.path.join(out, "parameter.pt"))
