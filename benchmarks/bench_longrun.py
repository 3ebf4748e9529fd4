"""Long run: 30,000 frames (a rendered sequence looped), memory growth and fps drift.

Usage: ``python benchmarks/bench_longrun.py [--frames 30000] [--resolution 320x240] [--segment]
[--json OUT]``

Two passes over the same looped sequence, each keeping no per-frame output (a live tracker):

1. speed and RSS, untraced: fps of every block of 1,000 frames (tracking time only, by the
   wall clock and per CPU second of the process, which other programs' load does not change),
   the drift from the first to the last thousand (goal: under 5%), RSS growth (goal: under 10 MB);
2. under tracemalloc: the memory held by Python allocations, numpy arrays included, from the
   end of the first block (compilation and caches warmed) to the end (goal: under 10 MB).

``--segment`` drops the masks and segments every frame, as ``rangetrack track`` does for a
recording without masks. A ``rangetrack track`` run also keeps its output, the track:
``(15 + J) * 3 * 8 + 18`` bytes a frame (about 0.8 MB per 1,000 frames), which is not growth.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the loop lives beside its test

from _fields import parse_resolution  # noqa: E402  (benchmarks/_fields.py, beside this script)
from rangetrack.synth import make_sequence  # noqa: E402
from rangetrack.tracker import TrackerConfig  # noqa: E402
from tests.reliability.longrun import LoopedSequence, track_long  # noqa: E402

MB = 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=30_000)
    ap.add_argument("--resolution", default="320x240", help="WxH of the rendered sequence")
    ap.add_argument("--motion", default="wave")
    ap.add_argument("--body", choices=("mesh", "primitives"), default="mesh",
                    help="the person's surface (default mesh, as synth's; primitives: what the figures measured before it were)")
    ap.add_argument("--loop", type=int, default=300, help="frames of the rendered sequence that is looped")
    ap.add_argument("--every", type=int, default=1000, help="frames per sample block")
    ap.add_argument("--segment", action="store_true", help="segment every frame instead of using the masks")
    ap.add_argument("--no-trace", action="store_true", help="skip the tracemalloc pass")
    ap.add_argument("--json", help="also write the samples and figures to this file")
    args = ap.parse_args()
    try:
        import cv2

        cv2.setNumThreads(1)
    except ImportError:
        pass
    w, h = parse_resolution(args.resolution)
    base = make_sequence(args.motion, frames=args.loop, seed=0, resolution=(w, h), body=args.body)
    seq = LoopedSequence(base, args.frames)
    cfg = TrackerConfig.preset("full")
    print(f"{seq.name}: {args.frames} frames of {w}x{h}, loop of {len(base)}, "
          f"{'segmented' if args.segment else 'given masks'}", flush=True)

    speed = track_long(seq, cfg, every=args.every, trace=False, segment=args.segment, progress=True)
    out = {
        "frames": args.frames, "resolution": [w, h], "segment": args.segment,
        "block_frames": speed.frames, "block_fps": speed.block_fps,
        "rss_mb": [b / MB for b in speed.rss_bytes], "block_accuracy": speed.block_accuracy,
        "fps_first": speed.block_fps[0], "fps_last": speed.block_fps[-1], "fps_drift": speed.fps_drift(),
        "block_cpu_fps": speed.block_cpu_fps, "cpu_fps_drift": speed.fps_drift(key="block_cpu_fps"),
        "rss_growth_mb": speed.growth("rss_bytes") / MB, "lost": speed.lost, "nonfinite": speed.nonfinite,
    }
    print(f"fps first {args.every}: {out['fps_first']:.1f}, last {args.every}: {out['fps_last']:.1f}, "
          f"drift {100 * out['fps_drift']:+.2f}% (goal |drift| < 5%)")
    print(f"fps per block: min {min(speed.block_fps):.1f} max {max(speed.block_fps):.1f} "
          f"median {np.median(speed.block_fps):.1f}")
    cpu = speed.block_cpu_fps
    print(f"per CPU second (other programs' load excluded): first {cpu[0]:.1f}, last {cpu[-1]:.1f}, "
          f"drift {100 * out['cpu_fps_drift']:+.2f}%; min {min(cpu):.1f} max {max(cpu):.1f}")
    print(f"RSS {speed.rss_bytes[0] / MB:.1f} MB after block 1 -> {speed.rss_bytes[-1] / MB:.1f} MB: "
          f"growth {out['rss_growth_mb']:+.2f} MB (goal < 10 MB)")
    print(f"accuracy first block {speed.block_accuracy[0]:.3f}, last {speed.block_accuracy[-1]:.3f}; "
          f"lost frames {speed.lost}; non-finite poses {speed.nonfinite}")
    if not args.no_trace:
        traced = track_long(seq, cfg, every=args.every, trace=True, segment=args.segment, progress=True)
        out["traced_mb"] = [b / MB for b in traced.traced_bytes]
        out["traced_growth_mb"] = traced.growth("traced_bytes") / MB
        out["traced_rss_growth_mb"] = traced.growth("rss_bytes") / MB
        print(f"tracemalloc {traced.traced_bytes[0] / MB:.3f} MB after block 1 -> "
              f"{traced.traced_bytes[-1] / MB:.3f} MB: growth {out['traced_growth_mb']:+.3f} MB (goal < 10 MB)")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
