"""The facing check set: mesh-body sequences that turn people round, spin and roll them.

Motions of :mod:`rangetrack.synth.motions` that exercise the facing (``pirouette``,
``walk_away``, ``turn_around``, ``back_roll``; the tune split holds one of each) with other seeds
(other subjects, speeds and amplitudes) and other starting directions (``yaw_deg``), and the
upside-down ``hand_stand`` and ``cartwheel``; 300 frames each, Kinect 320x240, mesh bodies. For
checking, never for tuning (``benchmarks/tune_tracker.py DIR --split check``).

    python benchmarks/make_facing_set.py OUT_DIR [--jobs 2]
"""

from __future__ import annotations

import argparse

from rangetrack.synth.benchmark import BenchmarkItem, write_benchmark

#: (motion, seed, yaw_deg): none of them in the benchmark set.
CHECK: tuple[tuple[str, int, float], ...] = (
    ("pirouette", 3001, 0.0), ("pirouette", 3002, 90.0),
    ("walk_away", 3003, 30.0), ("walk_away", 3004, -45.0),
    ("turn_around", 3005, 0.0), ("turn_around", 3006, 150.0),
    ("back_roll", 3007, 60.0), ("back_roll", 3008, -20.0),
    ("hand_stand", 3009, 180.0), ("cartwheel", 3010, 0.0),
)  # fmt: skip
ITEMS = tuple(BenchmarkItem("check", m, s, yaw_deg=y, body="mesh") for m, s, y in CHECK)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out_dir")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    write_benchmark(args.out_dir, workers=args.jobs, items=ITEMS)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
