#!/usr/bin/python3
"""Writes the recipe (tests/fuzz/h5_recipe.h) of an existing HDF5 file, for the seed corpora of
the HDF5 fuzz targets: groups, datasets (dtype, shape, chunking, gzip, the first bytes of the
data) and attributes, as far as the format can say them (long strings and data are cut to 255
bytes, names to 16, paths to 4 components).

    h5_recipe.py IN.hdf5 OUT.recipe
"""
import math
import sys

import h5py
import numpy as np

# tests/fuzz/h5_recipe.cc has the same table (keep them in step)
NAMES = [
    "data", "mask", "demo_0", "demo_1", "demo_2", "demo_10", "demo_", "demo_x1",
    "obs", "next_obs", "actions", "rewards", "dones", "successes", "states", "corner_image",
    "agentview_image", "proprio", "train", "valid", "num_samples", "total", "env_args", "model_file",
    "ep_meta", "success", "observations", "proprio_states", "terminals", "full_states", "infos", "goal",
    "metadata", "traj_0", "traj_1", "traj_10", "articulated", "state", "demo_99999999999999999999", ".",
    "image_convention", "plex_gen", "robot0_eef_pos", "traj_", "x", "y", "z", "w"]
assert len(NAMES) < 0xf0
BIG = [1000, 65536, 2**31 - 1, 2**32, 2**40, 2**62, 2**63, 2**64 - 2]  # dims 0xf8..0xff
U8, I8, I16, I32, I64, U64, F32, F64, BOOL, ENUM, FIXED_STR, VLEN_STR = range(12)
NUMERIC = {np.dtype("u1"): U8, np.dtype("i1"): I8, np.dtype("i2"): I16, np.dtype("i4"): I32,
           np.dtype("i8"): I64, np.dtype("u8"): U64, np.dtype("f4"): F32, np.dtype("f8"): F64}
out = bytearray()


def name(s):
    if s in NAMES:
        out.append(NAMES.index(s))
    else:
        b = s.encode()[:16]
        out.append(len(NAMES) + (len(b) - 1 - len(NAMES)) % 16)  # 1 + c % 16 == len(b)
        out.extend(b)


def path(p):
    parts = [x for x in p.split("/") if x][:4] or ["."]
    out.append(len(parts) - 1)
    for x in parts:
        name(x)


def string(s):
    if isinstance(s, bytes):
        s = s.decode("utf-8", "replace")
    if s in NAMES:
        out.append(NAMES.index(s))
    else:
        b = s.encode()[:255]
        out.extend([255, len(b)])
        out.extend(b)


def type_code(dt):
    """(code, extra bytes) of an h5py dtype, or None when the format has no such type."""
    info = h5py.check_string_dtype(dt)
    if info is not None:
        return (VLEN_STR, b"") if info.length is None else (FIXED_STR, bytes([min(info.length, 16) - 1]))
    if dt == np.bool_:
        return BOOL, b""
    if dt.newbyteorder("<") in NUMERIC and dt.byteorder in "<=|":
        return NUMERIC[dt.newbyteorder("<")], b""
    return None


def values(code, arr, n):
    if code in (FIXED_STR, VLEN_STR):
        for s in arr.reshape(-1)[:n]:
            string(s)
    else:
        data = np.ascontiguousarray(arr).astype(arr.dtype.newbyteorder("<")).tobytes()[:255] if n else b""
        out.append(len(data))
        out.extend(data)


def attrs(obj_path, obj):
    for key in obj.attrs:
        a = obj.attrs.get_id(key)
        tc = type_code(a.dtype)
        if tc is None:
            continue
        value = np.asarray(obj.attrs[key])
        out.append(2)
        path(obj_path)
        name(key)
        out.append(tc[0])
        out.extend(tc[1])
        n = 1 if a.shape == () else min(max(math.prod(a.shape), 1), 3)
        out.append(0 if a.shape == () else n)
        values(tc[0], value.reshape(-1) if value.shape else value.reshape(1), n)


def visit(p, obj):
    if isinstance(obj, h5py.Group):
        out.append(0)
        path(p)
    elif isinstance(obj, h5py.Dataset):
        tc = type_code(obj.dtype)
        dims = [d if d < 0xf8 else 0xf8 + BIG.index(d) if d in BIG else None for d in obj.shape]
        if tc is None or len(obj.shape) > 4 or None in dims:
            return
        out.append(1)
        path(p)
        out.append(tc[0])
        out.extend(tc[1])
        small = math.prod(obj.shape) <= 4096  # as the builder decides it (exact integers)
        flags = len(obj.shape) | (8 if obj.chunks else 0) | (16 if obj.compression == "gzip" else 0)
        out.append(flags)
        out.extend(dims)
        n = math.prod(obj.shape) if small else 0
        if tc[0] in (FIXED_STR, VLEN_STR) and not small:
            pass
        else:
            values(tc[0], obj[()] if n else np.zeros(0, obj.dtype), n)
    attrs(p, obj)


with h5py.File(sys.argv[1], "r") as f:
    attrs("/", f)
    f.visititems(visit)
with open(sys.argv[2], "wb") as o:
    o.write(out)
