#!/usr/bin/env python3
"""Times the authors' Python PLEX (microsoft/PLEX) on the paper's Meta-World instance, on CPU:
ms per EX, PL and FT training step (B = 8, K = 30) and ms per action through their evaluator's
action path. See README.md beside this file.

Usage: bench_reference.py --plex-repo PATH [--steps N] [--threads T] [--only ex|pl|ft|deploy]...
                          [--keep-freed-memory] [--json OUT]
"""
import argparse
import ctypes
import json
import os
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
WARMUP = 2
GOLDEN_NAME = "reference_paper_mw_state_dict_shapes.json"
# the checkout's copy, else the shared one
GOLDEN_DIRS = [HERE.parents[1] / "tests" / "data" / "golden", Path("/work/shared/golden")]
FIGURES = ["ex", "pl", "ft", "deploy"]


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--plex-repo", required=True, help="checkout of github.com/microsoft/PLEX")
    p.add_argument("--steps", type=int, default=5, help="timed steps per figure, after %d warm-up steps" % WARMUP)
    p.add_argument("--threads", type=int, default=1, help="torch, OpenMP and OpenBLAS threads")
    p.add_argument("--only", action="append", choices=FIGURES, help="figures to time (repeatable; default all)")
    p.add_argument("--keep-freed-memory", action="store_true",
                   help="keep freed heap memory in the process, as plex::KeepFreedMemory() does for our benches")
    p.add_argument("--json", help="also write the figures to this JSON file")
    args = p.parse_args()
    if args.steps < 1 or args.threads < 1:
        p.error("--steps and --threads must be positive")
    return args


def setup(args):
    # thread counts must be in the environment before numpy and torch load their thread pools
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(args.threads)
    sys.dont_write_bytecode = True  # leave the authors' checkout as it is
    if args.keep_freed_memory:
        # glibc otherwise hands each step's large activation buffers back to the OS and page-faults
        # them in again next step; these are plex/core/runtime.cc's mallopt settings
        m_trim_threshold, m_mmap_max = -1, -4
        libc = ctypes.CDLL(None)
        if not (libc.mallopt(m_mmap_max, 0) and libc.mallopt(m_trim_threshold, 1 << 30)):
            sys.exit("mallopt failed")
    sys.path[:0] = [str(HERE / "shims"), str(Path(args.plex_repo).resolve()), str(HERE)]
    import torch
    torch.set_num_threads(args.threads)


def time_steps(step, steps):
    """Wall and process-CPU ms of each of `steps` calls, after WARMUP untimed ones."""
    for _ in range(WARMUP):
        step()
    wall, cpu = [], []
    for _ in range(steps):
        w0, c0 = time.perf_counter(), time.process_time()
        step()
        wall.append((time.perf_counter() - w0) * 1e3)
        cpu.append((time.process_time() - c0) * 1e3)
    return wall, cpu


def summary(figure_id, label, wall, cpu=None):
    row = {"id": figure_id, "figure": label, "median_ms": statistics.median(wall), "min_ms": min(wall),
           "steps": len(wall), "wall_ms": wall}
    if cpu is not None:
        row["cpu_median_ms"] = statistics.median(cpu)
    return row


def check_model(ps, model, report):
    n = ps.param_count(model)
    note = "as expected" if n == ps.EXPECTED_PARAMS else f"EXPECTED {ps.EXPECTED_PARAMS:,}"
    print(f"parameters: {n:,} ({note})")
    report["parameters"] = n
    golden = next((d / GOLDEN_NAME for d in GOLDEN_DIRS if (d / GOLDEN_NAME).is_file()), None)
    if golden is None:
        print(f"state_dict check skipped: no {GOLDEN_NAME} in {', '.join(map(str, GOLDEN_DIRS))}")
        return
    check = ps.check_state_dict(model, golden)
    bad = check["missing"] or check["unexpected"] or check["shape_mismatches"]
    print(f"state_dict vs {golden}: {check['keys']} keys, {len(check['missing'])} missing, "
          f"{len(check['unexpected'])} unexpected, {len(check['shape_mismatches'])} shape mismatches, "
          f"key order {'identical' if check['same_order'] else 'differs'}")
    for kind in ("missing", "unexpected", "shape_mismatches"):
        for item in check[kind][:20]:
            print(f"  {kind}: {item}")
    report["state_dict_check"] = dict(check, golden=str(golden), ok=not bad)


def run(args):
    import plex_stages as ps
    import torch

    wanted = [f for f in FIGURES if f in (args.only or FIGURES)]
    data = ps.SyntheticMetaWorld()
    report = {"plex_repo": str(Path(args.plex_repo).resolve()), "batch": ps.BATCH, "K": 30,
              "threads": torch.get_num_threads(), "torch": torch.__version__, "warmup_steps": WARMUP,
              "keep_freed_memory": args.keep_freed_memory,
              "trainable_parameters": {}, "stage_cmdlines": {}, "figures": []}
    figures = report["figures"]
    # deploy runs the finetuned model, so it needs the FT stage's setup
    stages = [s for s in ("ex", "pl", "ft") if s in wanted or (s == "ft" and "deploy" in wanted)]
    for i, stage in enumerate(stages):
        st = ps.Stage(args.plex_repo, stage, data)
        if i == 0:  # every stage builds the same architecture
            check_model(ps, st.model, report)
        print(f"{stage}: {st.trainable:,} trainable parameters")
        report["trainable_parameters"][stage] = st.trainable
        report["stage_cmdlines"][stage] = st.cmdline
        name = stage.upper()
        if stage in wanted:
            wall, cpu = time_steps(st.step, args.steps)
            figures.append(summary(stage, f"{name} train step (B={ps.BATCH}, K=30)", wall, cpu))
            figures.append(summary(f"{stage}.batch", f"{name}: of which batch (uint8->float, sample_batch)",
                                   st.batch_ms[WARMUP:]))
        if stage == "ft" and "deploy" in wanted:
            loop = ps.EvaluatorLoop(st, data)
            wall, cpu = time_steps(loop.step, args.steps)
            figures.append(summary("deploy", "deploy ms/action (evaluator loop, K=30, window full)", wall, cpu))
            figures.append(summary("deploy.get_action_for_eval", "deploy: of which get_action_for_eval",
                                   loop.action_ms[WARMUP:]))
        st.close()
    return report


def print_table(report):
    print()
    print("| figure | median ms | min ms | steps |")
    print("|---|---:|---:|---:|")
    for f in report["figures"]:
        print(f"| {f['figure']} | {f['median_ms']:.1f} | {f['min_ms']:.1f} | {f['steps']} |")


def write_json(report, path):
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(report, indent=2) + "\n")
    os.replace(tmp, path)  # readers never see a half-written file


def main():
    args = parse_args()
    setup(args)
    report = run(args)
    print_table(report)
    if args.json:
        write_json(report, args.json)


if __name__ == "__main__":
    main()
