"""Why a tracked joint is wrong: a systematic offset (bias), scatter, or a whole-track failure.

    python benchmarks/bench_joint_bias.py SET_DIR [--split test] [--preset full] [--set k=v ...]
                                          [--jobs 2] [--cache DIR] [--json OUT.json]

Every sequence of ``SET_DIR/SPLIT`` is tracked (``--cache DIR`` keeps the tracks, keyed by the
sequence and the configuration, so a second look costs nothing).  Each frame is sorted into one
class (:func:`rangetrack.evaluation.joint_bias.frame_classes`): ``lost`` (no estimate),
``mirrored`` (the legs' or the arms' left and right exchanged: the swapped labels fit the truth
far better), ``failed`` (mean error over the joints above 25 cm) or ``ok``.  On the ``ok`` frames
each joint's error is expressed in the true body's own axes (outward = the subject's left for
left joints, right for right ones; up; forward), and split into its mean (the bias: where the
capsule model puts that joint against where the body's joint is) and the scatter about it.

Prints: the frame classes per sequence; per joint the accuracy (10 cm), the bias vector and its
length, the bias along the joint's bone (parent to joint: a bone too long or too short), the
spread of the per-sequence biases (a bias that varies from subject to subject is proportions,
one that does not a definition mismatch), the scatter (RMS about the bias), the accuracy with
the pooled bias removed (an upper bound of what correcting the bias can give), and how much of
the errors above 10 cm fall on the failed, mirrored and lost frames.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import hashlib  # noqa: E402
import json  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402
from _fields import parse_set  # noqa: E402  (benchmarks/_fields.py, beside this script)


def _track(args: tuple[str, str, dict, str | None]) -> tuple[str, np.ndarray, np.ndarray]:
    path, preset, changes, cache = args
    os.nice(10)
    from rangetrack.io import load_sequence_npz  # noqa: PLC0415
    from rangetrack.tracker import TrackerConfig, track_sequence  # noqa: PLC0415

    seq = load_sequence_npz(path)
    key = hashlib.sha1(repr((os.path.abspath(path), os.path.getmtime(path), preset, sorted(changes.items())))
                       .encode()).hexdigest()[:12]
    name = os.path.basename(path)[:-4]
    cached = os.path.join(cache, f"{name}_{key}.npz") if cache else None
    if cached and os.path.exists(cached):
        with np.load(cached) as z:
            return name, z["joints"], seq.joints
    track = track_sequence(seq, TrackerConfig.preset(preset).with_(**changes))
    joints = np.asarray(track.joints, dtype=np.float64)
    if cached:
        os.makedirs(cache, exist_ok=True)
        np.savez(cached + ".tmp.npz", joints=joints)
        os.replace(cached + ".tmp.npz", cached)
    return name, joints, seq.joints


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("set_dir")
    ap.add_argument("--split", default="test")
    ap.add_argument("--preset", default="full")
    ap.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--cache", default=None, help="folder keeping the tracks (reused when present)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    from rangetrack.evaluation.experiments import load_benchmark  # noqa: PLC0415
    from rangetrack.evaluation.joint_bias import CLASSES, bias_table  # noqa: PLC0415
    from rangetrack.joints import JOINT_NAMES  # noqa: PLC0415

    changes = parse_set(args.set)
    entries = load_benchmark(args.set_dir, args.split)
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(_track, [(e.path, args.preset, changes, args.cache) for e in entries]))
    table = bias_table([(n, est, gt) for n, est, gt in results])

    print(f"# {args.set_dir} {args.split} {args.preset} {changes}")
    print(f"{'sequence':34s} {'acc':>5s} " + " ".join(f"{c:>8s}" for c in CLASSES) + "   (fraction of frames)")
    for s in table["sequences"]:
        print(f"{s['name']:34s} {s['accuracy']:5.3f} " + " ".join(f"{s['classes'][c]:8.3f}" for c in CLASSES))
    tot = table["classes"]
    print(f"{'all':34s} {table['accuracy']:5.3f} " + " ".join(f"{tot[c]:8.3f}" for c in CLASSES))
    print("\nerrors above 10 cm, share on each frame class: "
          + ", ".join(f"{c} {table['miss_share'][c]:.3f}" for c in CLASSES))
    print(f"\nok frames, per joint (cm; body axes: out = away from the midline, up, fwd = the way it faces)")
    print(f"{'joint':15s} {'acc':>5s} {'acc_ok':>6s} | {'out':>5s} {'up':>5s} {'fwd':>5s} {'|b|':>5s} "
          f"{'bone':>5s} {'seqsd':>5s} | {'scat':>5s} {'acc-b':>6s}")
    for j, name in enumerate(JOINT_NAMES):
        r = table["joints"][name]
        b = r["bias_cm"]
        print(f"{name:15s} {r['accuracy']:5.3f} {r['accuracy_ok']:6.3f} | {b[0]:5.1f} {b[1]:5.1f} {b[2]:5.1f} "
              f"{r['bias_norm_cm']:5.1f} {r['bone_cm']:5.1f} {r['sequence_sd_cm']:5.1f} | {r['scatter_cm']:5.1f} "
              f"{r['accuracy_unbiased']:6.3f}")
    a = table["all_joints"]
    print(f"{'all':15s} {table['accuracy']:5.3f} {a['accuracy_ok']:6.3f} |                   {a['bias_norm_cm']:5.1f}"
          f"             | {a['scatter_cm']:5.1f} {a['accuracy_unbiased']:6.3f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"set_dir": args.set_dir, "split": args.split, "preset": args.preset,
                       "changes": {k: repr(v) for k, v in changes.items()}, **table}, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
