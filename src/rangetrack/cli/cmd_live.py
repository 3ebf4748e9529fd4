"""``rangetrack live --camera realsense|k4a|kinect1 [-o TRACK]``: track from a live depth camera.

Frames are segmented automatically (a live camera gives no mask), tracked one by one, the
frame rate is printed on stderr, and Ctrl-C stops the capture, writing what was tracked.
``.csv`` and ``.jsonl`` tracks are written frame by frame as they come (memory stays bounded
however long the capture); ``.npz`` and ``.bvh`` need the whole track and are written at the end.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import time

import numpy as np

from ..errors import InputError
from ..io import Track, write_track
from ..io.cameras import CAMERAS, open_camera
from ..io.export_csv import open_csv_writer
from ..io.export_jsonl import open_jsonl_writer
from ..filters import PoseSmoother, Smoothing, smooth_track
from ..tracker.config import PRESETS
from ._common import add_output, declare_io, frames_arg, track_summary
from ._help import examples
from ._smoothing import add_smoothing_args, smoothing_from_args
from ._tracking import add_upper_body_argument, people_arg, rounds_arg

#: the formats written frame by frame (the CSV with its per-joint state columns, as ``track`` writes
#: a track with states)
STREAMED = {".csv": functools.partial(open_csv_writer, states=True), ".jsonl": open_jsonl_writer}

#: A live camera sees people walk in and out, caught mid-motion: the acquisition rounds
#: (``TrackerConfig.acquisition_rounds``) cut the median recovery after a hidden second from
#: 25.5 frames to 0.5 (``benchmarks/bench_recovery.py``), for about 27 ms per acquisition.
LIVE_ACQUISITION_ROUNDS = 2


def register(sub) -> None:
    p = sub.add_parser("live", help="track from a live depth camera (needs the camera's extra)",
                       epilog=examples("rangetrack live --camera realsense -o live.csv", "rangetrack live --camera k4a --frames 300 -o live.npz",
                                       "rangetrack live --camera k4a --people auto -o people.jsonl",
                                       "rangetrack live --camera k4a --smooth one-euro --smooth-params interaction -o live.csv"))
    p.add_argument("--camera", required=True, choices=sorted(CAMERAS), help="which camera library to use")
    add_output(p, "TRACK", "write the track here (.npz, .csv, .jsonl, .bvh)", required=False)
    # checked by run (one line, exit 2), against the presets of TrackerConfig
    p.add_argument("--variant", default="full", metavar="|".join(PRESETS),
                   help="tracker preset (default: full; aicp: the articulated-ICP baseline)")
    p.add_argument("--frames", type=frames_arg, default=None, metavar="N", help="stop after N frames")
    p.add_argument("--acquisition-rounds", type=rounds_arg, default=LIVE_ACQUISITION_ROUNDS, metavar="N",
                   help=f"rounds of the jump library when a person is (re-)acquired (default {LIVE_ACQUISITION_ROUNDS}: "
                        "people walk in and out of a live view; 0 as in rangetrack track)")
    add_upper_body_argument(p)
    p.add_argument("--people", type=people_arg, default=1, metavar="N|auto",
                   help="track up to N people at once, each with a stable id (auto: any number); default 1. The "
                        "multi-person track is written when the capture ends, whatever the format")
    add_smoothing_args(p)
    declare_io(p, reads={}, writes={"output": "-o"})
    p.set_defaults(func=run)


class _Accumulator:
    """Keeps the per-frame results for writers that need the whole track."""

    def __init__(self):
        self.joints, self.scale, self.proposal, self.objective = [], [], [], []
        self.state, self.confidence = [], []

    def write(self, frame, time_s, joints, scale, proposal, objective, state=None, confidence=None):
        self.joints.append(np.asarray(joints, dtype=np.float64))
        self.scale.append(scale)
        self.proposal.append(proposal)
        self.objective.append(objective)
        self.state.append(state)
        self.confidence.append(confidence)

    def track(self) -> Track:
        states = all(s is not None for s in self.state) and bool(self.state)
        return Track.from_frames(self.joints, self.scale, self.proposal, self.objective,
                                 joint_state=self.state if states else None,
                                 joint_confidence=self.confidence if states else None)  # fmt: skip


def _default_segmenter(intrinsics, shape):
    try:
        from ..segmentation import Segmenter  # noqa: PLC0415 - built by another part of the project
    except ImportError:
        raise InputError("--camera", "live tracking needs automatic segmentation, which is unavailable") from None
    return Segmenter(intrinsics, shape)


def _default_tracker(variant, intrinsics, acquisition_rounds: int = 0, upper_body: bool = False):
    from ..tracker import Tracker, TrackerConfig  # noqa: PLC0415 - loads numba kernels

    return Tracker(TrackerConfig.preset(variant).with_(acquisition_rounds=acquisition_rounds, upper_body=upper_body),
                   intrinsics)


def _output_extension(output: str | None) -> str | None:
    """The track file's extension (lower case; None without an output), or InputError for a
    format neither streamed nor written at the end."""
    ext = os.path.splitext(output)[1].lower() if output else None
    if output and ext not in STREAMED and ext not in (".npz", ".bvh"):
        raise InputError(output, f"unknown track format '{ext}', expected .npz, .csv, .jsonl or .bvh")
    return ext


def _print_done(n: int, t_start: float, log) -> None:
    """The closing line: frames tracked since ``t_start`` (perf_counter seconds) and their rate."""
    elapsed = time.perf_counter() - t_start
    print(f"\rtracked {n} frames in {elapsed:.1f} s ({n / max(elapsed, 1e-9):.1f} fps)", file=log)


def run_live(camera, output: str | None = None, variant: str = "full", max_frames: int | None = None,
             make_tracker=_default_tracker, make_segmenter=_default_segmenter, log=sys.stderr,
             smoothing: Smoothing | None = None) -> int:
    """Track frames from ``camera`` (a :class:`~rangetrack.io.cameras.LiveCamera`) until it stops,
    ``max_frames`` are done or Ctrl-C; write the track to ``output`` if given.

    ``smoothing`` filters each pose as it comes (:class:`~rangetrack.filters.PoseSmoother`) for
    the streamed formats; a track written at the end is filtered the same way
    (:func:`~rangetrack.filters.smooth_track`, the raw joints kept).  The tracker never sees
    the filtered poses.

    Returns
    -------
    int, the number of frames tracked
    """
    ext = _output_extension(output)
    tracker = make_tracker(variant, camera.intrinsics)
    seg = make_segmenter(camera.intrinsics, (camera.height, camera.width))
    acc = _Accumulator()
    smoothing = smoothing or Smoothing()
    fps = getattr(camera, "fps", 30.0) or 30.0
    smoother = PoseSmoother(smoothing, fps)
    with contextlib.ExitStack() as stack:
        sink = stack.enter_context(STREAMED[ext](output)) if ext in STREAMED else acc
        n, lost, last, t_start, t_report = 0, 0, None, time.perf_counter(), time.perf_counter()
        try:
            for depth_mm, time_s in camera.frames():
                mask = seg(depth_mm, near_joints=last)
                pose = tracker.step(depth_mm, mask)
                if not pose.lost:
                    last = pose.joints
                lost += bool(pose.lost)
                joints = pose.joints if sink is acc else smoother.step(pose.joints, pose.lost, pose.proposal)
                sink.write(n, time_s, joints, scale=pose.scale, proposal=pose.proposal, objective=pose.objective,
                           state=pose.joint_state, confidence=pose.joint_confidence)  # fmt: skip
                n += 1
                now = time.perf_counter()
                if now - t_report >= 1.0:
                    print(f"\rframe {n}: {n / (now - t_start):.1f} fps", end="", file=log, flush=True)
                    t_report = now
                if max_frames is not None and n >= max_frames:
                    break
        except KeyboardInterrupt:
            pass  # stop capturing; what was tracked is still written below
        _print_done(n, t_start, log)
        if output and ext not in STREAMED and n:
            write_track(smooth_track(acc.track(), smoothing, fps), output, camera)
    if output and n:
        print(f"{output}: {n} frames, {lost} lost, 1 person", file=log)
    return n


def run_live_people(camera, output: str | None, variant: str, max_frames: int | None, max_people: int | None,
                    acquisition_rounds: int = LIVE_ACQUISITION_ROUNDS, log=sys.stderr,
                    smoothing: Smoothing | None = None, upper_body: bool = False) -> int:
    """:func:`run_live` for several people (:class:`~rangetrack.tracker.multi.MultiTracker`,
    segmented from the depth); the track is written at the end (filtered per person by
    ``smoothing``). Returns the frames tracked."""
    from ..tracker import TrackerConfig  # noqa: PLC0415 - loads numba kernels
    from ..tracker.multi import MultiTracker  # noqa: PLC0415

    _output_extension(output)  # an unknown format is refused before capturing; the track is written at the end
    cfg = TrackerConfig.preset(variant).with_(acquisition_rounds=acquisition_rounds, upper_body=upper_body)
    mt = MultiTracker(cfg, camera.intrinsics, (camera.height, camera.width), getattr(camera, "fps", 30.0) or 30.0,
                      max_people)
    n, t_start, t_report = 0, time.perf_counter(), time.perf_counter()
    try:
        for depth_mm, _ in camera.frames():
            poses = mt.step(depth_mm)
            n += 1
            now = time.perf_counter()
            if now - t_report >= 1.0:
                seen = ", ".join(str(p.id) for p in poses if not p.lost) or "nobody"
                print(f"\rframe {n}: {n / (now - t_start):.1f} fps, people {seen}   ", end="", file=log, flush=True)
                t_report = now
            if max_frames is not None and n >= max_frames:
                break
    except KeyboardInterrupt:
        pass  # stop capturing; what was tracked is still written below
    _print_done(n, t_start, log)
    if output and n:
        fps = getattr(camera, "fps", 30.0) or 30.0
        track = smooth_track(mt.track(), smoothing or Smoothing(), fps)
        write_track(track, output, camera)
        print(track_summary(track, output), file=log)
    return n


def run(args) -> int:
    if args.variant not in PRESETS:
        raise InputError("--variant", f"{args.variant!r}, expected {' or '.join(PRESETS)}")
    smoothing = smoothing_from_args(args)
    if args.people != 1:
        with open_camera(args.camera) as camera:
            run_live_people(camera, args.output, args.variant, args.frames, args.people, args.acquisition_rounds,
                            smoothing=smoothing, upper_body=args.upper_body)
        return 0
    with open_camera(args.camera) as camera:
        run_live(camera, args.output, args.variant, args.frames,
                 make_tracker=functools.partial(_default_tracker, acquisition_rounds=args.acquisition_rounds,
                                                upper_body=args.upper_body),
                 smoothing=smoothing)
    return 0
