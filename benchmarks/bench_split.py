"""Tracking accuracy of one configuration on every sequence of a benchmark split, with a chosen detector.

    python benchmarks/bench_split.py SET_DIR [--split test] [--preset full|aicp] [--detector MODEL|none]
                                     [--set FIELD=VALUE ...] [--jobs 2]

Prints, per sequence, the fraction of joints within 10 cm, the mean error and the share of
mirrored frames (the track facing the wrong way, as ``bench_facing_track.py`` counts them), then
the mean over sequences, the pooled fraction, the pooled mirrored share and the worst sequence
(the figures of the issue's goals: mean >= 0.95, every sequence >= 0.85). ``--set``: changes to
the configuration (``TrackerConfig.with_``). The tracker runs on one thread per job.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402


def _one(args):
    path, preset, detector, changes = args
    import dataclasses

    import numpy as np
    from bench_facing_track import _mirrored

    from rangetrack.evaluation import metrics
    from rangetrack.io import load_sequence_npz
    from rangetrack.tracker import TrackerConfig
    from rangetrack.tracker.tracker import track_sequence

    cfg = TrackerConfig.preset(preset).with_(**changes)
    if detector is not None:
        cfg = dataclasses.replace(cfg, **({"detections": False} if detector == "none" else {"detector_model": detector}))
    seq = load_sequence_npz(path)
    track = track_sequence(seq, cfg)
    err = metrics.joint_errors(np.asarray(track.joints), seq.joints)
    mirrored = _mirrored(np.asarray(track.joints), seq.joints)
    upright = np.isfinite(mirrored)
    return (path, float(metrics.accuracy(err, 0.1)), float(metrics.mean_error(err)), int(np.isfinite(err).sum()),
            int(mirrored[upright].sum()), int(upright.sum()))  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("set_dir")
    ap.add_argument("--split", default="test")
    ap.add_argument("--preset", default="full")
    ap.add_argument("--detector", default=None, help="model file, or none (default: the config's)")
    ap.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE", help="configuration changes")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    from _fields import parse_set
    from rangetrack.evaluation.experiments import load_benchmark

    entries = load_benchmark(args.set_dir, args.split)
    changes = parse_set(args.set)
    jobs = [(e.path, args.preset, args.detector, changes) for e in entries]
    with ProcessPoolExecutor(args.jobs) as ex:
        results = list(ex.map(_one, jobs))
    accs = []
    pooled_n = pooled_ok = mirrored = upright = 0.0
    for path, acc, err, n, k_mirrored, n_upright in results:
        accs.append(acc)
        pooled_ok += acc * n
        pooled_n += n
        mirrored += k_mirrored
        upright += n_upright
        print(f"{os.path.basename(path):36s} {acc:.3f}  mean error {100 * err:5.1f} cm  "
              f"mirrored {k_mirrored / max(n_upright, 1):.3f}")
    worst = min(range(len(accs)), key=accs.__getitem__)
    print(f"mean over {len(accs)} sequences {sum(accs) / len(accs):.3f}, pooled {pooled_ok / pooled_n:.3f}, "
          f"mirrored {mirrored / max(upright, 1):.3f}, worst {accs[worst]:.3f} ({os.path.basename(results[worst][0])})")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"split": args.split, "preset": args.preset, "detector": args.detector, "set": changes,
                       "sequences": [{"file": r[0], "accuracy": r[1], "mean_error_m": r[2],
                                      "mirrored": r[4] / max(r[5], 1)} for r in results],
                       "mean": sum(accs) / len(accs), "pooled": pooled_ok / pooled_n,
                       "mirrored": mirrored / max(upright, 1)}, fh, indent=1)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
