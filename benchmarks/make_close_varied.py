"""Render the varied close-range set (:data:`rangetrack.synth.benchmark.CLOSE_VARIED_BENCHMARK`).

Usage: ``python benchmarks/make_close_varied.py OUT_DIR [--jobs 2]``

Writes ``OUT_DIR/close/{tune,test}/*.npz`` and ``OUT_DIR/close/manifest.json``, the layout of
``rangetrack synth --benchmark --only close``, so ``benchmarks/bench_closerange.py OUT_DIR --split
close/tune`` scores it: Kinect v2 at 512x424 and Kinect v1 at 640x480, the image's side edge
cutting a shoulder and an arm as well as the lower edge cutting the body, things standing
beside the person at its depth (docs/synth.md).
"""

from __future__ import annotations

import argparse

from rangetrack.synth.benchmark import CLOSE_VARIED_BENCHMARK, write_benchmark


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    write_benchmark(args.out_dir, workers=args.jobs, items=(), close=CLOSE_VARIED_BENCHMARK)


if __name__ == "__main__":
    main()
