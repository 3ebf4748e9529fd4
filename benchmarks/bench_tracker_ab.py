"""Speed of the tracker at two versions of the code, alternating in one run: old against new.

Usage: ``python benchmarks/bench_tracker_ab.py OLD_SRC [SET_DIR] [--rounds 6] [--frames 120]
[--sequences 4] [--resolution 320x240] [--variants full aicp] [--new-set FIELD=VALUE ...]``
(``--new-set``: configuration changes for the new code's runs only, e.g. ``facing=True``)

``OLD_SRC`` is the ``src`` folder of another checkout (``git worktree add --detach /tmp/old
BASE`` then ``/tmp/old/src``); the new code is this checkout's ``src``.  Each round times both,
each in a process of its own (``PYTHONPATH``, one thread, the kernels compiled or loaded and a
warm-up run before the timing), in the order old-new, then new-old the next round (drift over a
round falls on both alike).  The sequences are :mod:`bench_tracker`'s (``SET_DIR/test``, resampled
to the resolution).  Printed: each round's fps (frames per second of the tracking thread's CPU
time) of each variant at each version, then per variant the median fps of each and the median of
the rounds' new / old ratios, with the load average.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
NEW_SRC = HERE.parent / "src"


def child(args) -> None:
    """Time the variants at the code on ``sys.path`` and print one JSON line."""
    import cv2  # noqa: PLC0415
    from bench_tracker import fps_of, load_set, resample  # noqa: PLC0415
    from _fields import parse_resolution  # noqa: PLC0415

    import rangetrack  # noqa: PLC0415
    from rangetrack.tracker import TrackerConfig, warm_up  # noqa: PLC0415

    cv2.setNumThreads(1)
    size = parse_resolution(args.resolution)
    seqs = [resample(s, size) for s in load_set(args.set_dir, args.sequences, args.frames)]
    first = seqs[0].frame(0)
    out = {"code": str(Path(rangetrack.__file__).parents[1]), "frames": sum(map(len, seqs))}
    from _fields import parse_set  # noqa: PLC0415

    changes = parse_set(args.set)
    for name in args.variants:
        cfg = TrackerConfig.preset(name).with_(**changes)
        warm_up(cfg, seqs[0].intrinsics, first.depth_mm, first.mask)
        fps_of(seqs[:1], cfg)  # (a first pass: the caches, the detector's model)
        out[name] = fps_of(seqs, cfg)[0]
    print(json.dumps(out))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old_src", nargs="?", help="the old checkout's src folder")
    ap.add_argument("set_dir", nargs="?", default="out/bench")
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--sequences", type=int, default=4)
    ap.add_argument("--resolution", default="320x240")
    ap.add_argument("--variants", nargs="+", default=["full", "aicp"])
    ap.add_argument("--new-set", nargs="*", default=[], metavar="FIELD=VALUE",
                    help="configuration changes for the new code's runs only (e.g. facing=True)")
    ap.add_argument("--set", nargs="*", default=[], help=argparse.SUPPRESS)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args)
        return 0
    if args.old_src is None:
        ap.error("OLD_SRC is required")
    sides = {"old": str(Path(args.old_src).resolve()), "new": str(NEW_SRC)}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", "-", args.set_dir, "--frames", str(args.frames),
           "--sequences", str(args.sequences), "--resolution", args.resolution, "--variants", *args.variants]
    print(f"# load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores at the start; old {sides['old']}, "
          f"new {sides['new']}; {args.resolution}, {args.sequences} sequences x {args.frames} frames")
    fps: dict[str, dict[str, list[float]]] = {s: {v: [] for v in args.variants} for s in sides}
    for r in range(args.rounds):
        order = ("old", "new") if r % 2 == 0 else ("new", "old")
        for side in order:
            env = dict(os.environ, PYTHONPATH=os.pathsep.join([sides[side], str(HERE)]))
            extra = ["--set", *args.new_set] if side == "new" and args.new_set else []
            res = subprocess.run(cmd + extra, env=env, capture_output=True, text=True, check=True)
            row = json.loads(res.stdout.strip().splitlines()[-1])
            if Path(row["code"]).resolve() != Path(sides[side]).resolve():
                raise SystemExit(f"the {side} child ran the code of {row['code']}, expected {sides[side]}")
            for v in args.variants:
                fps[side][v].append(row[v])
            print(f"round {r + 1} {side}: " + ", ".join(f"{v} {row[v]:.0f} fps" for v in args.variants)
                  + f"  (load {os.getloadavg()[0]:.2f})", flush=True)
    print("| variant | old fps | new fps | new / old (median of rounds) |")
    print("|---|---|---|---|")
    for v in args.variants:
        old, new = np.array(fps["old"][v]), np.array(fps["new"][v])
        print(f"| {v} | {np.median(old):.0f} ({old.min():.0f}-{old.max():.0f}) | {np.median(new):.0f} "
              f"({new.min():.0f}-{new.max():.0f}) | {np.median(new / old):.3f} |")
    print(f"# load average {os.getloadavg()[0]:.2f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
