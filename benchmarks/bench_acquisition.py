"""Acquisition mid-motion: a fresh tracker started at many frames of each sequence.

Usage: ``python benchmarks/bench_acquisition.py [SET_DIR] [--split tune] [--every 40]
[--window 30] [--preset full] [--set field=value ...] [--jobs 2]``

A sequence's first frame is often a rest pose; a person who walks into view, or comes back
after the track was lost, is caught mid-motion.  For every ``--every``-th frame k of each
sequence of ``SET_DIR/SPLIT`` (while ``k + window`` frames remain), a new ``Tracker`` is
started at frame k and run for ``--window`` frames.  Prints, per sequence and pooled, the
accuracy (fraction of joints within 0.1 m) on the first frame (the acquisition itself), on the
first 5 frames and on the whole window, and the fraction of starts whose window ends above 0.9.
Tune on ``tune/`` only.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import glob  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402
from _fields import parse_set  # noqa: E402  (benchmarks/_fields.py, beside this script)


def _run(args: tuple[str, str, dict, int, int]) -> tuple[str, np.ndarray]:
    """Track windows of one sequence; return (name, errors (starts, window, 15) metres)."""
    path, preset, changes, every, window = args
    os.nice(10)
    from rangetrack.evaluation.metrics import joint_errors  # noqa: PLC0415
    from rangetrack.io import load_sequence_npz  # noqa: PLC0415
    from rangetrack.tracker import Tracker, TrackerConfig  # noqa: PLC0415

    seq = load_sequence_npz(path)
    cfg = TrackerConfig.preset(preset).with_(**changes)
    frames = [seq.frame(i) for i in range(len(seq))]
    if seq.joints is None or any(f.mask is None for f in frames):
        raise ValueError(f"{path}: needs a mask on every frame and ground-truth joints (a rendered set)")
    out = []
    for k in range(0, len(seq) - window + 1, every):
        tracker = Tracker(cfg, seq.intrinsics)
        joints = np.array([tracker.step(f.depth_mm, f.mask).joints for f in frames[k:k + window]])
        out.append(joint_errors(joints, seq.joints[k:k + window]))
    return os.path.basename(path)[:-4], np.array(out).reshape(-1, window, seq.joints.shape[1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("set_dir", nargs="?", default="out/bench")
    ap.add_argument("--split", default="tune")
    ap.add_argument("--every", type=int, default=40, help="frames between starts")
    ap.add_argument("--window", type=int, default=30, help="frames tracked from each start")
    ap.add_argument("--preset", default="full")
    ap.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    if args.every < 1 or args.window < 5:
        raise SystemExit("--every must be at least 1 and --window at least 5")
    changes = parse_set(args.set)
    files = sorted(glob.glob(os.path.join(args.set_dir, args.split, "*.npz")))
    if not files:
        raise SystemExit(f"no sequences in {os.path.join(args.set_dir, args.split)}")
    from tqdm import tqdm  # noqa: PLC0415

    jobs = [(f, args.preset, changes, args.every, args.window) for f in files]
    try:
        with ProcessPoolExecutor(args.jobs) as pool:
            results = list(tqdm(pool.map(_run, jobs), total=len(jobs), desc="acquisition", unit="sequence"))
    except ValueError as e:
        raise SystemExit(str(e)) from None
    print("| sequence | starts | first frame | first 5 | window | window >= 0.9 |\n|---|---|---|---|---|---|")
    rows = []
    for name, err in results:
        if len(err) == 0:
            continue
        ok = err < 0.1
        row = (ok[:, 0].mean(), ok[:, :5].mean(), ok.mean(), (ok.mean(axis=(1, 2)) >= 0.9).mean())
        rows.append((len(err),) + row)
        print(f"| {name} | {len(err)} | " + " | ".join(f"{v:.3f}" for v in row) + " |")
    n = np.array([r[0] for r in rows], float)
    pooled = [float((n * np.array([r[i] for r in rows])).sum() / n.sum()) for i in range(1, 5)]
    print(f"# {args.split} {args.preset} {changes} every {args.every} window {args.window}: starts {int(n.sum())} "
          f"first {pooled[0]:.3f} first5 {pooled[1]:.3f} window {pooled[2]:.3f} ok {pooled[3]:.3f}")


if __name__ == "__main__":
    main()
