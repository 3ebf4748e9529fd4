"""Speed of the synthetic sequence generator.

Prints, per sensor and resolution, the frames per second of the whole per-frame pipeline
(ray casting or rasterizing, projector shadow, sensor model, masks) with each body (``--body``:
the mesh, synth's default, and the primitives, alternately) and of the ray caster alone, then
renders the benchmark set (``rangetrack synth --benchmark``: mesh bodies and ``test_primitives/``)
and prints its time, CPU time and size.

    .venv/bin/python benchmarks/bench_synth.py [--frames 120] [--body mesh,primitives] [--no-set]
        [--out out/bench_synth]

Single-threaded kernels; numba compilation is excluded by a warm-up. The machine may be
shared: the figures are wall-clock, so run it when the machine is quiet.
"""

from __future__ import annotations

import argparse
import os
import resource
import time
from pathlib import Path

import numpy as np

from rangetrack.synth import make_sequence
from rangetrack.synth.benchmark import BENCHMARK, PRIMITIVES_TEST, write_benchmark
from rangetrack.synth.body import Subject, body_primitives
from rangetrack.synth.motions import PROCEDURAL
from rangetrack.synth.render import Scene, place_camera, render_depth, scene_primitives
from rangetrack.synth.sensors import make_sensor


def raycast_fps(sensor: str, resolution, frames: int) -> float:
    """Frames per second of the camera ray cast alone (one image per frame)."""
    model = make_sensor(sensor, resolution)
    rng = np.random.default_rng(0)
    subject = Subject.random(rng)
    points = PROCEDURAL["tennis_swing"].points(frames, 30.0, rng, subject.height)
    kinds, params = body_primitives(points, subject)
    pose = place_camera(points, model.intrinsics, model.width, model.height, rng)
    scene = Scene.random(points, rng, camera_z=float(pose.centre_world[2]))
    kinds, params_cam = scene_primitives(kinds, params, scene, pose)
    render_depth(kinds, params_cam[0], model.intrinsics, model.width, model.height)
    start = time.perf_counter()
    for t in range(frames):
        render_depth(kinds, params_cam[t], model.intrinsics, model.width, model.height)
    return frames / (time.perf_counter() - start)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--no-set", action="store_true", help="skip rendering the benchmark set")
    ap.add_argument("--out", default="out/bench_synth", help="folder for the benchmark set")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--body", default="mesh,primitives", help="the bodies to time, comma-separated")
    args = ap.parse_args()
    print(f"cpus: {os.cpu_count()}, load average: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    bodies = [b.strip() for b in args.body.split(",") if b.strip()]
    for body in bodies:  # numba warm-up
        make_sequence("wave", frames=2, seed=0, resolution=(160, 120), body=body)
        make_sequence("wave", frames=2, seed=0, sensor="tof", body=body)
    for sensor, res in (("kinect", (320, 240)), ("kinect", (640, 480)), ("tof", (176, 144))):
        full = {}
        for body in bodies:
            start = time.perf_counter()
            seq = make_sequence("tennis_swing", frames=args.frames, seed=1, sensor=sensor, resolution=res, body=body)
            full[body] = len(seq) / (time.perf_counter() - start)
        cast = raycast_fps(sensor, res, args.frames)
        each = ", ".join(f"{fps:7.1f} frames/s full pipeline ({body})" for body, fps in full.items())
        print(f"{sensor:6s} {res[0]}x{res[1]}: {each}, {cast:7.1f} frames/s ray cast only")
    if not args.no_set:
        start = time.perf_counter()
        cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime + resource.getrusage(resource.RUSAGE_SELF).ru_utime
        entries = write_benchmark(args.out, workers=args.workers, items=BENCHMARK + PRIMITIVES_TEST)
        elapsed = time.perf_counter() - start
        cpu = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime + resource.getrusage(resource.RUSAGE_SELF).ru_utime - cpu0
        size = sum(f.stat().st_size for f in Path(args.out).rglob("*.npz"))
        frames = sum(e["frames"] for e in entries)
        print(f"benchmark set: {len(entries)} sequences, {frames} frames, {size / 1e6:.1f} MB, "
              f"{elapsed:.1f} s with {args.workers} workers ({frames / elapsed:.1f} frames/s incl. compression)")
        print(f"  CPU time (user) of the set: {cpu:.1f} s, i.e. {cpu / args.workers:.1f} s on {args.workers} idle cores")
        print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
