"""Accuracy of one tracker configuration on the tuning split, per sequence and pooled.

Usage: ``python benchmarks/tune_tracker.py [SET_DIR] [--split tune] [--preset full]
[--set field=value ...] [--body field=value ...] [--jobs 2]``

Every sequence of ``SET_DIR/SPLIT`` is tracked whole with ``TrackerConfig.preset(PRESET)``
changed by the ``--set`` fields (values parsed as Python literals), in ``--jobs`` processes at
lowered priority; ``--body`` changes the prototype body's geometry
(:class:`rangetrack.body.model.BodyGeometry` fields of ``PROTOTYPE_GEOMETRY``; ``--body xml``: the
humanoid XML's body as it is, the prototype of earlier versions).  Prints each sequence's
accuracy (fraction of joints within 0.1 m), the mean of the sequences' accuracies, the pooled
accuracy and mean error, and the pooled accuracy per joint.  Tune on ``tune/`` only.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import glob  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402
from _fields import parse_body, parse_set, use_prototype  # noqa: E402  (benchmarks/_fields.py, beside this script)


def _run(args: tuple[str, str, dict, dict]) -> tuple[str, np.ndarray]:
    path, preset, changes, body = args
    os.nice(10)
    use_prototype(body)
    from rangetrack.evaluation.metrics import joint_errors  # noqa: PLC0415
    from rangetrack.io import load_sequence_npz  # noqa: PLC0415
    from rangetrack.tracker import TrackerConfig, track_sequence  # noqa: PLC0415

    seq = load_sequence_npz(path)
    cfg = TrackerConfig.preset(preset).with_(**changes)
    return os.path.basename(path)[:-4], joint_errors(track_sequence(seq, cfg).joints, seq.joints)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("set_dir", nargs="?", default="out/bench")
    ap.add_argument("--split", default="tune")
    ap.add_argument("--preset", default="full")
    ap.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE")
    ap.add_argument("--body", nargs="*", default=[], metavar="FIELD=VALUE")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    from rangetrack.evaluation.metrics import accuracy, mean_error, per_joint_accuracy  # noqa: PLC0415

    changes = parse_set(args.set)
    body = parse_body(args.body)
    files = sorted(glob.glob(os.path.join(args.set_dir, args.split, "*.npz")))
    if not files:
        raise SystemExit(f"no sequences in {os.path.join(args.set_dir, args.split)}")
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(_run, [(f, args.preset, changes, body) for f in files]))
    accs = []
    for name, err in results:
        accs.append(accuracy(err))
        print(f"{name:32s} {accs[-1]:.3f}")
    allerr = np.concatenate([e for _, e in results])
    print("# per joint: " + " ".join(f"{k} {v:.3f}" for k, v in per_joint_accuracy(allerr).items()))
    print(f"# {args.split} {args.preset} {changes} body {body}: mean {np.mean(accs):.3f} pooled {accuracy(allerr):.3f} "
          f"error {mean_error(allerr):.3f} m")


if __name__ == "__main__":
    main()
