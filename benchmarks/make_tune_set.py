"""Render a large tuning set: many short sequences of the benchmark's tuning motions.

Usage: ``python benchmarks/make_tune_set.py [OUT_DIR] [--per-motion 6] [--frames 150]
[--walk-yaws DEG ...] [--motions NAME ...]``

The tracker's accuracy on one sequence swings by +-0.1 between near-identical configurations
(a handful of track losses decide it), so tuning on the 15 sequences of ``tune/`` alone still
follows noise.  This set holds ``--per-motion`` sequences of every motion of the benchmark's
``tune/`` split (never a motion of ``test/``), each with its own seed (subject, speed, camera,
scene, noise), one in three by the ToF sensor or at 640x480.  Write it into ``OUT_DIR/tune`` and
run ``python benchmarks/tune_tracker.py OUT_DIR``.

``--walk-yaws`` renders, instead, the tuning walk turned by each of the given angles about the
vertical (``--per-motion`` sequences each; 90: across the view, seen side-on), where the
benchmark's walks all come towards the camera: the walks that start side-on are the ones whose
facing direction is ambiguous to a front-back symmetric body.

``--motions`` renders the named motions instead, which must not be motions of the benchmark's
``test/`` split alone: e.g. ``tip_over``, a tuning-only motion that rotates the body in the image plane.
"""

from __future__ import annotations

import argparse

from rangetrack.synth.benchmark import BENCHMARK, BenchmarkItem, write_benchmark


def items(per_motion: int, frames: int, walk_yaws: list[float] | None = None,
          motions: list[str] | None = None) -> list[BenchmarkItem]:
    tune_motions = sorted({b.motion for b in BENCHMARK if b.split == "tune"})
    test_only = {b.motion for b in BENCHMARK if b.split == "test"} - set(tune_motions)
    if motions and set(motions) & test_only:
        raise SystemExit(f"--motions {sorted(set(motions) & test_only)}: motions of the test split only, "
                         "which must not be tuned on")
    explicit = bool(motions) and not walk_yaws
    motions = motions or tune_motions
    yaws = [0.0]
    if walk_yaws:
        motions = [m for m in motions if m.startswith("cmu_")]
        yaws = walk_yaws
    out = []
    for i, (motion, yaw) in enumerate((m, y) for m in motions for y in yaws):
        for k in range(per_motion):
            seed = (7000 if walk_yaws else 8000 if explicit else 5000) + 100 * i + k
            if k % 3 == 1:
                sensor, size = "tof", (176, 144)
            elif k % 6 == 2:
                sensor, size = "kinect", (640, 480)
            else:
                sensor, size = "kinect", (320, 240)
            out.append(BenchmarkItem("tune", motion, seed, sensor=sensor, resolution=size, frames=frames,
                                     yaw_deg=float(yaw)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", nargs="?", default="out/tune_large")
    ap.add_argument("--per-motion", type=int, default=6)
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--walk-yaws", type=float, nargs="*", metavar="DEG")
    ap.add_argument("--motions", nargs="*", metavar="NAME")
    args = ap.parse_args()
    entries = write_benchmark(args.out_dir, workers=args.workers,
                              items=items(args.per_motion, args.frames, args.walk_yaws, args.motions))
    print(f"{args.out_dir}: {len(entries)} sequences, {sum(e['frames'] for e in entries)} frames")


if __name__ == "__main__":
    main()
