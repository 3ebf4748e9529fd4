"""Track as JSON lines: one object per frame, written frame by frame.

``{"frame": 0, "time": 0.0, "joints": {"head": [x, y, z], ...}, "scale": 1.0, "proposal": 0,
"objective": 12.3}`` -- camera frame of FORMAT.md, metres, seconds; NaN becomes ``null``
(JSON has no NaN), e.g. the objective of a frame where the track was lost.

A track with per-joint states adds ``"state": {"head": "tracked", ...}`` (``tracked``,
``inferred`` or ``not_tracked``) and ``"confidence": {"head": 0.93, ...}`` (0-1, ``null`` where
unknown) to each frame's object.

A multi-person track writes, per frame, ``{"frame": 0, "time": 0.0, "people": [{"person": 3,
"joints": {...}, "scale": 1.0, "objective": 12.3, "lost": false}, ...]}``: one entry per person
tracked in the frame (``lost``: hidden, the joints are the prediction), with ``state`` and
``confidence`` as above when the track has the people's states.  Single-person tracks are
written as before.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from typing import Iterator

import numpy as np

from ..joints import JOINT_NAMES, JOINT_STATE_NAMES, N_JOINTS
from .atomic import atomic_path
from .export_csv import frame_times
from .track import Track


def _f(v) -> float | None:
    v = float(v)
    return round(v, 6) if math.isfinite(v) else None


class JsonlTrackWriter:
    """Append frames to a JSON-lines track file; memory does not grow with the number of frames."""

    def __init__(self, fh):
        self._fh = fh

    def write(self, frame: int, time_s: float, joints, scale=float("nan"), proposal: int = 0,
              objective=float("nan"), state=None, confidence=None) -> None:
        """Write one frame: ``joints`` (15, 3) float, camera frame, metres; ``state`` (15,) int and
        ``confidence`` (15,) float, optional (both or neither)."""
        j = np.asarray(joints, dtype=np.float64).reshape(N_JOINTS, 3)
        obj = {
            "frame": int(frame),
            "time": _f(time_s),
            "joints": {name: [_f(c) for c in xyz] for name, xyz in zip(JOINT_NAMES, j)},
            "scale": _f(scale),
            "proposal": int(proposal),
            "objective": _f(objective),
        }
        if state is not None:
            obj["state"] = {name: JOINT_STATE_NAMES[int(v)] for name, v in zip(JOINT_NAMES, state)}
            obj["confidence"] = {name: _f(v) for name, v in zip(JOINT_NAMES, confidence)}
        self._fh.write(json.dumps(obj, allow_nan=False) + "\n")


@contextlib.contextmanager
def open_jsonl_writer(path: str | os.PathLike) -> Iterator[JsonlTrackWriter]:
    """A :class:`JsonlTrackWriter` on ``path``, written atomically."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        yield JsonlTrackWriter(fh)


def save_track_jsonl(track: Track, path: str | os.PathLike, sequence=None) -> None:
    """Write a whole track as JSON lines (times from ``sequence`` when given, else frame / 30)."""
    times = frame_times(len(track), sequence)
    if track.person_ids is not None:
        _save_people_jsonl(track, path, times)
        return
    with open_jsonl_writer(path) as w:
        for t in range(len(track)):
            states = {} if track.joint_state is None else {"state": track.joint_state[t],
                                                            "confidence": track.joint_confidence[t]}
            w.write(t, times[t], track.joints[t], track.scale[t], track.proposal[t], track.objective[t], **states)


def _save_people_jsonl(track: Track, path: str | os.PathLike, times: np.ndarray) -> None:
    """A multi-person track: a ``people`` list per frame."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        for t in range(len(track)):
            people = []
            for c, pid in enumerate(track.person_ids):
                j = track.people_joints[t, c]
                if not np.isfinite(j).any():
                    continue
                people.append({
                    "person": int(pid),
                    "joints": {name: [_f(v) for v in xyz] for name, xyz in zip(JOINT_NAMES, j)},
                    "scale": _f(track.people_scale[t, c]),
                    "objective": _f(track.people_objective[t, c]),
                    "lost": not math.isfinite(float(track.people_objective[t, c])),
                })
                if track.people_joint_state is not None:
                    people[-1]["state"] = {name: JOINT_STATE_NAMES[int(v)]
                                           for name, v in zip(JOINT_NAMES, track.people_joint_state[t, c])}
                    people[-1]["confidence"] = {name: _f(v) for name, v in
                                                zip(JOINT_NAMES, track.people_joint_confidence[t, c])}
            fh.write(json.dumps({"frame": t, "time": _f(times[t]), "people": people}, allow_nan=False) + "\n")
