"""Tracking with and without the facing estimate: accuracy and mirrored frames per sequence.

Every sequence of ``SET_DIR/SPLIT`` is tracked whole by ``full`` and by ``full`` with ``facing``
(the facing model ``--facing-model``, or the shipped one) changed by the ``--set`` fields; printed
per sequence and pooled: the fraction of joints within 10 cm, and the fraction of frames whose
track faces the wrong way (its left-right axis, (left shoulder + left hip) - (right shoulder +
right hip), more than 90 degrees from the true one's in the camera's x-z plane, among the frames
whose true spine is within 70 degrees of vertical) and the proposals that won (the mirror's 15).

    python benchmarks/bench_facing_track.py SET_DIR [--split check] [--facing-model F.npz] [--set k=v ...] [--jobs 2]
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import glob  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402
from _fields import parse_set  # noqa: E402


def _mirrored(est: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """Per frame: 1 where the track faces the wrong way, 0 where it does not, NaN where the true
    body lies (spine within 20 degrees of horizontal)."""
    from rangetrack.detector.facing import lateral_axis  # noqa: PLC0415
    from rangetrack.joints import JOINT_INDEX as J  # noqa: PLC0415

    xz = np.array([1.0, 0.0, 1.0])
    up = gt[:, J["neck"]] - 0.5 * (gt[:, J["left_hip"]] + gt[:, J["right_hip"]])
    upright = np.abs(up[:, 1]) >= 0.34 * np.linalg.norm(up, axis=1)
    wrong = (np.sum(lateral_axis(est) * xz * lateral_axis(gt), axis=1) < 0).astype(float)
    return np.where(upright, wrong, np.nan)


def _run(job):
    path, name, changes = job
    os.nice(5)
    from rangetrack.evaluation.metrics import joint_errors  # noqa: PLC0415
    from rangetrack.io import load_sequence_npz  # noqa: PLC0415
    from rangetrack.tracker import TrackerConfig, track_sequence  # noqa: PLC0415

    seq = load_sequence_npz(path)
    track = track_sequence(seq, TrackerConfig.preset("full").with_(**changes))
    err = joint_errors(track.joints, seq.joints)
    return (os.path.basename(path)[:-4], name, err, _mirrored(track.joints, seq.joints),
            np.bincount(np.asarray(track.proposal, int), minlength=16))  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("set_dir")
    ap.add_argument("--split", default="check")
    ap.add_argument("--facing-model", default=None)
    ap.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE", help="changes to the facing variant")
    ap.add_argument("--only-facing", action="store_true", help="the facing variant alone")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    files = sorted(glob.glob(os.path.join(args.set_dir, args.split, "*.npz")))
    new = {"facing": True, "facing_model": args.facing_model, **parse_set(args.set)}
    variants = [("facing", new)] if args.only_facing else [("full", {}), ("facing", new)]
    jobs = [(f, n, c) for f in files for n, c in variants]
    with ProcessPoolExecutor(args.jobs) as ex:
        results = list(ex.map(_run, jobs))
    print(f"{'sequence':36s} " + "  ".join(f"{n:>7s} acc  mirrored  won15" for n, _ in variants))
    pooled = {n: ([], []) for n, _ in variants}
    means = {n: [] for n, _ in variants}
    for f in files:
        name = os.path.basename(f)[:-4]
        cells = []
        for n, _ in variants:
            _, _, err, mir, props = next(r for r in results if r[0] == name and r[1] == n)
            acc = float((err <= 0.1).mean())
            means[n].append(acc)
            pooled[n][0].append(err.ravel())
            pooled[n][1].append(mir)
            cells.append(f"{acc:11.3f} {np.nanmean(mir) if np.isfinite(mir).any() else float('nan'):9.3f} {props[15]:6d}")
        print(f"{name[:36]:36s} " + "  ".join(cells))
    print(f"{'mean / pooled':36s} " + "  ".join(
        f"{np.mean(means[n]):5.3f}/{(np.concatenate(pooled[n][0]) <= 0.1).mean():5.3f} "
        f"{np.nanmean(np.concatenate(pooled[n][1])):9.3f}       " for n, _ in variants))  # fmt: skip
    print("load average:", " ".join(f"{v:.2f}" for v in os.getloadavg()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
