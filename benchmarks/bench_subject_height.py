"""Accuracy and finiteness for subjects from child size to very tall.

Usage: ``python benchmarks/bench_subject_height.py [--resolution 160x120] [--frames 90] [--seeds 2]``

``make_sequence`` draws a random adult (1.5-1.95 m); here the subject is fixed to each height
(girth 0.75 below 1.3 m, a child's build, else 1.0) and the motions of MOTIONS are tracked.
Prints, per height, the accuracy (fraction of joints within 0.10 m), the final body scale h
of the track (reference 1.70 m; the tracker clamps h to ``scale_min``..``scale_max``) and
whether every pose was finite.
"""

from __future__ import annotations

import argparse

import numpy as np
from _fields import parse_resolution  # benchmarks/_fields.py, beside this script

from rangetrack.evaluation.metrics import accuracy, joint_errors
from rangetrack.synth import make_sequence
from rangetrack.synth.body import Subject
from rangetrack.tracker import TrackerConfig, track_sequence

HEIGHTS = (1.0, 1.2, 1.5, 1.75, 1.95, 2.1)
MOTIONS = ("wave", "arms_cross", "kick")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="160x120")
    ap.add_argument("--frames", type=int, default=90)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--body", choices=("mesh", "primitives"), default="mesh",
                    help="the person's surface (default mesh, as synth's; primitives: what the figures measured before it were)")
    args = ap.parse_args()
    w, h = parse_resolution(args.resolution)
    cfg = TrackerConfig.preset("full")
    random_subject = Subject.random
    print(f"height m  accuracy  final scale h (x 1.70 m)  all finite   [{len(MOTIONS)} motions x {args.seeds} seeds, "
          f"{args.frames} frames, {w}x{h}; h clamped to {cfg.scale.min}..{cfg.scale.max}]")
    try:
        for height in HEIGHTS:
            subject = Subject(height=height, girth=0.75 if height < 1.3 else 1.0)
            Subject.random = classmethod(lambda cls, rng, s=subject: s)
            accs, scales, finite = [], [], True
            for motion in MOTIONS:
                for seed in range(args.seeds):
                    seq = make_sequence(motion, frames=args.frames, seed=seed, resolution=(w, h), body=args.body)
                    track = track_sequence(seq, cfg)
                    accs.append(accuracy(joint_errors(track.joints, seq.joints)))
                    scales.append(track.scale[-1])
                    found = np.flatnonzero(~track.lost)
                    finite &= bool(found.size and np.isfinite(track.joints[found[0]:]).all())
            print(f"{height:8.2f}  {np.mean(accs):8.3f}  {np.mean(scales):5.2f} ({np.mean(scales) * 1.70:.2f} m)"
                  f"{'':14s}{finite}", flush=True)
    finally:
        Subject.random = random_subject


if __name__ == "__main__":
    main()
