"""Speed of the tracker: fps and per-stage milliseconds of ``full`` and ``aicp``, one thread.

Usage: ``python benchmarks/bench_tracker.py [SET_DIR] [--frames N] [--sequences K] [--rounds R]
       [--resolution WxH ...] [--set FIELD=VALUE ...]``
       ``python benchmarks/bench_tracker.py [SET_DIR] --ablation [--split test]``

``--ablation`` prints instead the accuracy of the 8 combinations of Z-surface, silhouette and
jumps (the paper's Fig. 6) on every sequence of the split, whole.

SET_DIR is a benchmark set of ``rangetrack synth --benchmark`` (its ``test/`` sequences are
used; default ``out/bench``).  When it is absent, a few sequences are rendered with
``make_sequence``.  Every sequence is tracked at 320x240, 160x120 and 640x480: sequences of
another size are resampled (nearest neighbour, intrinsics scaled), which keeps the person and
the mask but not the sensor's noise pattern at that resolution.  At each resolution the two
variants are timed alternately ``--rounds`` times (the machine's speed drifts by 10-30% over a
minute): each fps is the median of its rounds, and the full / aicp ratio the median of the
rounds' ratios.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import glob  # noqa: E402
import time  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402
from _fields import parse_resolution, parse_set  # noqa: E402  (benchmarks/_fields.py, beside this script)

from rangetrack.io import ArraySequence, load_sequence_npz  # noqa: E402
from rangetrack.tracker import STAGES, TrackerConfig, track_sequence, warm_up  # noqa: E402

RESOLUTIONS = ((320, 240), (160, 120), (640, 480))


def resample(seq: ArraySequence, size: tuple[int, int]) -> ArraySequence:
    w, h = size
    if (seq.width, seq.height) == (w, h):
        return seq
    f = w / seq.width
    depth = np.stack([cv2.resize(d, (w, h), interpolation=cv2.INTER_NEAREST) for d in seq.depth_mm])
    mask = np.stack([cv2.resize(m.astype(np.uint8), (w, h), interpolation=cv2.INTER_NEAREST) > 0 for m in seq.mask])
    return ArraySequence(depth, seq.intrinsics.scaled(f), mask=mask, joints=seq.joints, name=seq.name)


def load_set(path: str, count: int, frames: int) -> list[ArraySequence]:
    files = sorted(glob.glob(os.path.join(path, "test", "*.npz")))[:count]
    if files:
        out = []
        for f in files:
            s = load_sequence_npz(f)
            out.append(s.subsequence(0, min(frames, len(s))))
        return out
    from rangetrack.synth import make_sequence  # noqa: PLC0415

    print(f"# {path}/test not found: rendering {count} sequences with make_sequence")
    motions = ("wave", "kick", "tennis_swing", "cartwheel", "arms_cross", "sit_floor")[:count]
    return [make_sequence(m, frames=frames, seed=9000 + i, resolution=(320, 240)) for i, m in enumerate(motions)]


def fps_of(seqs, cfg) -> tuple[float, float]:
    """Frames per second of tracking ``seqs`` whole: of the thread's CPU time, and wall clock."""
    n = 0
    t0, c0 = time.perf_counter(), time.thread_time()
    for s in seqs:
        track_sequence(s, cfg)
        n += len(s)
    return n / (time.thread_time() - c0), n / (time.perf_counter() - t0)


def stages_of(seqs, cfg) -> dict:
    """Mean milliseconds per frame of each stage (instrumented pass)."""
    poses = []
    for s in seqs:
        track_sequence(s, cfg.with_(timing=True), poses=poses)
    return {k: 1000.0 * float(np.mean([p.timings.get(k, 0.0) for p in poses])) for k in STAGES}


def ablation(set_dir: str, split: str, changes: dict) -> None:
    import itertools  # noqa: PLC0415

    from rangetrack.evaluation.metrics import accuracy, joint_errors, mean_error  # noqa: PLC0415

    files = sorted(glob.glob(os.path.join(set_dir, split, "*.npz")))
    if not files:
        raise SystemExit(f"no sequences in {os.path.join(set_dir, split)}")
    seqs = [load_sequence_npz(f) for f in files]
    names = [os.path.basename(f)[:-4] for f in files]
    print(f"# {split}: {len(seqs)} sequences, {sum(map(len, seqs))} frames")
    print("| zsurface | silhouette | jumps | accuracy | mean error m | " + " | ".join(names) + " |")
    print("|---|---|---|---|---|" + "---|" * len(names))
    for z, s, j in itertools.product((True, False), repeat=3):
        cfg = TrackerConfig().with_(**changes).with_(zsurface=z, silhouette=s, jumps=j)
        errs = [joint_errors(track_sequence(q, cfg).joints, q.joints) for q in seqs]
        allerr = np.concatenate(errs)
        mark = lambda b: "x" if b else "-"  # noqa: E731
        print(f"| {mark(z)} | {mark(s)} | {mark(j)} | {accuracy(allerr):.3f} | {mean_error(allerr):.3f} | "
              + " | ".join(f"{accuracy(e):.2f}" for e in errs) + " |", flush=True)
    print("# all off = the articulated-ICP baseline (preset aicp)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("set_dir", nargs="?", default="out/bench")
    ap.add_argument("--frames", type=int, default=120, help="frames per sequence")
    ap.add_argument("--sequences", type=int, default=4, help="number of sequences")
    ap.add_argument("--rounds", type=int, default=3, help="alternating timing rounds of full and aicp")
    ap.add_argument("--ablation", action="store_true", help="print the 8-way ablation of accuracy instead")
    ap.add_argument("--split", default="test", help="split of the set for --ablation (default test)")
    ap.add_argument("--resolution", nargs="*", default=[], metavar="WxH",
                    help="time only these resolutions (default 320x240 160x120 640x480)")
    ap.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE",
                    help="change fields of both variants, or of every --ablation configuration "
                         "(values as Python literals)")
    args = ap.parse_args()
    changes = parse_set(args.set)
    cv2.setNumThreads(1)
    if args.ablation:
        ablation(args.set_dir, args.split, changes)
        return
    base = load_set(args.set_dir, args.sequences, args.frames)
    print(f"# load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores at the start; "
          f"{sum(map(len, base))} frames per run")
    print("fps: frames per second of the tracking thread's CPU time, median of the rounds (in brackets:")
    print("wall clock, which other processes on a shared machine lower; the rounds' range); stage ms:")
    print("wall clock, instrumented pass")
    print("| resolution | variant | fps | " + " | ".join(f"{s} ms" for s in STAGES) + " |")
    print("|---|---|---|" + "---|" * len(STAGES))
    n_rounds = max(1, args.rounds)
    results, ratios = {}, {}
    variants = {name: TrackerConfig.preset(name).with_(**changes) for name in ("full", "aicp")}
    sizes = [parse_resolution(r) for r in args.resolution] or RESOLUTIONS
    for size in sizes:
        seqs = [resample(s, size) for s in base]
        first = seqs[0].frame(0)
        for cfg in variants.values():
            warm_up(cfg, seqs[0].intrinsics, first.depth_mm, first.mask)
        rounds = {name: [] for name in variants}
        for _ in range(n_rounds):
            for name, cfg in variants.items():
                rounds[name].append(fps_of(seqs, cfg))
        ratios[size] = float(np.median([f[0] / a[0] for f, a in zip(rounds["full"], rounds["aicp"])]))
        for name, cfg in variants.items():
            fps = float(np.median([r[0] for r in rounds[name]]))
            fps_wall = float(np.median([r[1] for r in rounds[name]]))
            lo, hi = min(r[0] for r in rounds[name]), max(r[0] for r in rounds[name])
            results[(size, name)] = fps
            st = stages_of(seqs, cfg)
            print(f"| {size[0]}x{size[1]} | {name} | {fps:.0f} ({fps_wall:.0f}; {lo:.0f}-{hi:.0f}) | "
                  + " | ".join(f"{st[s]:.3f}" for s in STAGES) + " |", flush=True)
    for size, ratio in ratios.items():
        print(f"# full / aicp speed at {size[0]}x{size[1]}: {ratio:.2f} (median of {n_rounds} alternating rounds)")
    if ((160, 120), "full") in results and ((640, 480), "full") in results:
        t_small = 1 / results[((160, 120), "full")]
        t_large = 1 / results[((640, 480), "full")]
        print(f"# full time per frame 640x480 / 160x120: {t_large / t_small:.2f} (pixel count ratio 16)")
    print(f"# load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
