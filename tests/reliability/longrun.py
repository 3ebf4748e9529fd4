"""Long runs: a rendered sequence looped for as many frames as wanted, tracked frame by frame,
with memory (tracemalloc, RSS) and speed sampled every block of frames.

Used by tests/reliability/test_longrun.py (a short run, bounded memory growth) and
benchmarks/bench_longrun.py (30,000 frames, the figures of docs/reliability.md).
"""

from __future__ import annotations

import gc
import os
import tracemalloc
from dataclasses import dataclass, field
from time import perf_counter, process_time
from typing import Iterator

import numpy as np

from rangetrack.io import ArraySequence, Frame, Sequence
from rangetrack.tracker import Tracker, TrackerConfig

_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


def rss_bytes() -> int:
    """Resident set size of this process (Linux ``/proc/self/statm``; 0 where unavailable)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * _PAGE
    except OSError:
        return 0


class LoopedSequence(Sequence):
    """``base`` played over and over, ``frames`` frames in all, streamed (nothing is copied).

    Frame ``t`` is ``base.frame(t % len(base))`` with index ``t`` and time ``t / fps``.
    """

    def __init__(self, base: ArraySequence, frames: int):
        self.base = base
        self.frames = int(frames)
        self.name = f"{base.name}_x{self.frames}"
        self.intrinsics = base.intrinsics
        self.height, self.width, self.fps = base.height, base.width, base.fps
        self.has_mask, self.has_joints = base.has_mask, base.has_joints

    def __len__(self) -> int:
        return self.frames

    def __iter__(self) -> Iterator[Frame]:
        n = len(self.base)
        for t in range(self.frames):
            f = self.base.frame(t % n)
            yield Frame(index=t, depth_mm=f.depth_mm, mask=f.mask, joints_gt=f.joints_gt, timestamp_s=t / self.fps)


@dataclass
class LongRun:
    """Samples taken at the end of every block of ``every`` frames.

    Attributes
    ----------
    frames : (B,) int, frames tracked when sampled
    traced_bytes : (B,) int, memory held by Python allocations (tracemalloc; numpy arrays
        included), or empty when not traced
    rss_bytes : (B,) int, resident set size
    block_fps : (B,) float, frames per second over the block (tracking only, wall clock)
    block_cpu_fps : (B,) float, the same per second of this process's CPU time: what the
        tracker costs, unaffected by other programs taking the CPU on a shared machine
    block_accuracy : (B,) float, fraction of joints within 0.10 m over the block
    lost : int, frames marked lost
    nonfinite : int, frames after the first found whose joints were not all finite
    """

    frames: list = field(default_factory=list)
    traced_bytes: list = field(default_factory=list)
    rss_bytes: list = field(default_factory=list)
    block_fps: list = field(default_factory=list)
    block_cpu_fps: list = field(default_factory=list)
    block_accuracy: list = field(default_factory=list)
    lost: int = 0
    nonfinite: int = 0

    def growth(self, key: str = "traced_bytes", skip: int = 1) -> int:
        """Bytes gained from the end of block ``skip`` (warm-up excluded) to the end of the run."""
        values = getattr(self, key)
        return int(values[-1] - values[skip - 1]) if len(values) > skip else 0

    def fps_drift(self, blocks: int = 1, key: str = "block_fps") -> float:
        """Relative change of fps from the first ``blocks`` blocks to the last ones (-0.05 = 5% slower)."""
        values = getattr(self, key)
        first = np.mean(values[:blocks])
        last = np.mean(values[-blocks:])
        return float(last / first - 1.0)


def track_long(sequence: Sequence, config: TrackerConfig, every: int = 1000, trace: bool = True,
               segment: bool = False, progress: bool = False) -> LongRun:
    """Track ``sequence`` frame by frame, keeping no per-frame output, and sample every block.

    Parameters
    ----------
    sequence : a (looped) sequence with ground truth
    config : TrackerConfig
    every : frames per block
    trace : run under tracemalloc (slower Python allocations; speed figures then include it)
    segment : ignore the given masks and segment each frame (the path of a camera without masks)
    progress : tqdm bar on stderr
    """
    from tqdm import tqdm

    from rangetrack.evaluation.metrics import THRESHOLD_M

    tracker = Tracker(config, sequence.intrinsics)
    seg = None
    if segment:
        from rangetrack.segmentation import Segmenter

        seg = Segmenter(sequence.intrinsics, (sequence.height, sequence.width))
    run = LongRun()
    gc.collect()
    if trace:
        tracemalloc.start()
    seen = False
    busy = cpu = 0.0
    good = known = 0
    last = None
    try:
        for frame in tqdm(sequence, total=len(sequence), desc=f"long run {sequence.name}", unit="frame",
                          disable=not progress, leave=False):
            t0, c0 = perf_counter(), process_time()
            mask = frame.mask if seg is None else seg(frame.depth_mm, near_joints=last)
            pose = tracker.step(frame.depth_mm, mask)
            busy += perf_counter() - t0
            cpu += process_time() - c0
            seen |= not pose.lost
            run.lost += int(pose.lost)
            if not pose.lost:
                last = pose.joints
            if seen and not np.isfinite(pose.joints).all():
                run.nonfinite += 1
            if frame.joints_gt is not None:
                err = np.linalg.norm(pose.joints - frame.joints_gt, axis=1)
                ok = np.isfinite(frame.joints_gt).all(axis=1)
                good += int(np.count_nonzero(err[ok] < THRESHOLD_M))
                known += int(np.count_nonzero(ok))
            if (frame.index + 1) % every == 0:
                gc.collect()
                run.frames.append(frame.index + 1)
                if trace:
                    run.traced_bytes.append(tracemalloc.get_traced_memory()[0])
                run.rss_bytes.append(rss_bytes())
                run.block_fps.append(every / busy)
                run.block_cpu_fps.append(every / cpu)
                run.block_accuracy.append(good / max(known, 1))
                busy, cpu, good, known = 0.0, 0.0, 0, 0
    finally:
        if trace:
            tracemalloc.stop()
    return run
