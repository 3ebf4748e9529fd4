"""Track as CSV: ``frame,time,joint,x,y,z``, one row per (frame, joint), written frame by frame.

Coordinates are the camera frame of FORMAT.md (x right, y down, z forward), metres; time in
seconds. NaN coordinates are written as empty fields.  A multi-person track has a ``person``
column (the person's id) after ``time``: ``frame,time,person,joint,x,y,z``, one row per (frame,
person tracked in it, joint); single-person tracks are written without it, as before.  A track
with per-joint states adds two columns at the end: ``frame,time,joint,x,y,z,state,confidence``
(state 2 tracked, 1 inferred, 0 not tracked; confidence 0-1, empty where unknown).
"""

from __future__ import annotations

import contextlib
import os
from typing import Iterator

import numpy as np

from ..joints import JOINT_NAMES, JOINT_TRACKED, N_JOINTS
from .atomic import atomic_path
from .track import Track

HEADER = "frame,time,joint,x,y,z\n"
STATE_HEADER = "frame,time,joint,x,y,z,state,confidence\n"
PEOPLE_HEADER = "frame,time,person,joint,x,y,z\n"
PEOPLE_STATE_HEADER = "frame,time,person,joint,x,y,z,state,confidence\n"


def frame_times(n: int, sequence=None, default_fps: float = 30.0) -> np.ndarray:
    """Times of frames ``0..n-1`` in seconds: the sequence's timestamps, else ``frame / fps``.

    A streamed sequence is not read again for its timestamps; its ``fps`` gives the times.
    """
    if sequence is not None and hasattr(sequence, "timestamp") and len(sequence) >= n:
        return np.array([sequence.timestamp(t) for t in range(n)], dtype=np.float64)
    fps = float(getattr(sequence, "fps", default_fps) or default_fps)
    return np.arange(n, dtype=np.float64) / fps


def _num(v: float) -> str:
    return "" if not np.isfinite(v) else f"{v:.6f}"


class CsvTrackWriter:
    """Append frames to a CSV track file; memory does not grow with the number of frames.

    Use as a context manager: the file appears under its name only when the block ends
    without an exception (atomic).
    """

    def __init__(self, fh, states: bool = False):
        self._fh = fh
        self._states = states
        fh.write(STATE_HEADER if states else HEADER)

    def write(self, frame: int, time_s: float, joints: np.ndarray, state: np.ndarray | None = None,
              confidence: np.ndarray | None = None, *, scale=None, proposal=None, objective=None) -> None:  # fmt: skip
        """Write one frame: ``joints`` (15, 3) float, camera frame, metres; with ``states``, also
        ``state`` (15,) int and ``confidence`` (15,) float (None: tracked, unknown confidence).
        ``scale``, ``proposal`` and ``objective`` have no column in the CSV layout: they are taken
        so that every streamed writer (this, the JSONL one) takes the same frame
        (``rangetrack live``)."""
        j = np.asarray(joints, dtype=np.float64).reshape(N_JOINTS, 3)
        t = f"{time_s:.6f}"
        if not self._states:
            self._fh.write(
                "".join(f"{frame},{t},{name},{_num(x)},{_num(y)},{_num(z)}\n" for name, (x, y, z) in zip(JOINT_NAMES, j))
            )
            return
        s = np.full(N_JOINTS, JOINT_TRACKED) if state is None else np.asarray(state).reshape(N_JOINTS)
        c = np.full(N_JOINTS, np.nan) if confidence is None else np.asarray(confidence, dtype=np.float64).reshape(N_JOINTS)
        self._fh.write("".join(f"{frame},{t},{name},{_num(x)},{_num(y)},{_num(z)},{int(si)},{_conf(ci)}\n"
                               for name, (x, y, z), si, ci in zip(JOINT_NAMES, j, s, c)))  # fmt: skip


def _conf(v: float) -> str:
    return "" if not np.isfinite(v) else f"{v:.3f}"


@contextlib.contextmanager
def open_csv_writer(path: str | os.PathLike, states: bool = False) -> Iterator[CsvTrackWriter]:
    """A :class:`CsvTrackWriter` on ``path``, written atomically (``states``: with the state columns)."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        yield CsvTrackWriter(fh, states)


def save_track_csv(track: Track, path: str | os.PathLike, sequence=None) -> None:
    """Write a whole track as CSV (times from ``sequence`` when given, else frame / 30)."""
    times = frame_times(len(track), sequence)
    if track.person_ids is not None:
        _save_people_csv(track, path, times)
        return
    states = track.joint_state is not None
    with open_csv_writer(path, states) as w:
        for t in range(len(track)):
            if states:
                w.write(t, times[t], track.joints[t], track.joint_state[t], track.joint_confidence[t])
            else:
                w.write(t, times[t], track.joints[t])


def _save_people_csv(track: Track, path: str | os.PathLike, times: np.ndarray) -> None:
    """A multi-person track: the ``person`` column, rows only for the people tracked in a frame."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        states = track.people_joint_state is not None
        fh.write(PEOPLE_STATE_HEADER if states else PEOPLE_HEADER)
        for t in range(len(track)):
            tt = f"{times[t]:.6f}"
            for c, pid in enumerate(track.person_ids):
                j = track.people_joints[t, c]
                if not np.isfinite(j).any():
                    continue
                if not states:
                    fh.write("".join(f"{t},{tt},{int(pid)},{name},{_num(x)},{_num(y)},{_num(z)}\n"
                                     for name, (x, y, z) in zip(JOINT_NAMES, j)))
                    continue
                s, cf = track.people_joint_state[t, c], track.people_joint_confidence[t, c]
                fh.write("".join(f"{t},{tt},{int(pid)},{name},{_num(x)},{_num(y)},{_num(z)},{int(si)},{_conf(ci)}\n"
                                 for name, (x, y, z), si, ci in zip(JOINT_NAMES, j, s, cf)))


def load_track_csv(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a single-person CSV track back: ``joints`` (T, 15, 3) metres (NaN for empty fields),
    ``times`` (T,) s (a multi-person one: the first person's rows)."""
    import csv

    rows = {}
    times = {}
    with open(path, encoding="utf-8", newline="") as fh:
        first = None
        for r in csv.DictReader(fh):
            if "person" in r:
                first = r["person"] if first is None else first
                if r["person"] != first:
                    continue
            t = int(r["frame"])
            times[t] = float(r["time"])
            rows.setdefault(t, {})[r["joint"]] = [float(r[k]) if r[k] else np.nan for k in "xyz"]
    n = max(rows) + 1 if rows else 0
    joints = np.full((n, N_JOINTS, 3), np.nan)
    for t, per in rows.items():
        for i, name in enumerate(JOINT_NAMES):
            if name in per:
                joints[t, i] = per[name]
    return joints, np.array([times.get(t, np.nan) for t in range(n)])
