"""Read a track back from any format ``rangetrack track`` writes: ``.npz``, ``.csv``, ``.jsonl``, ``.bvh``.

The text formats carry the joints (and the ``.jsonl`` the scale and objective), and the per-joint
states where they were written with them (the CSV's ``state,confidence`` columns, the JSONL's
``state`` and ``confidence`` objects; one person only), but not the tracker's internal state or
the body shape; what they do not hold is NaN (objective: NaN where a frame has no joint, so
:attr:`Track.lost` still marks the frames without a pose). A ``.bvh``
holds one person; a multi-person BVH track is one file per person (``NAME_p<id>.bvh``).
"""

from __future__ import annotations

import csv
import json
import os

import numpy as np

from ..errors import InputError
from ..joints import JOINT_NAMES, JOINT_NOT_TRACKED, JOINT_STATE_NAMES, JOINT_TRACKED, N_JOINTS
from .track import Track, load_track_npz

#: The formats :func:`load_track` reads.
TRACK_FORMATS = (".npz", ".csv", ".jsonl", ".bvh")


def load_track(path: str | os.PathLike) -> Track:
    """Read a track file of any format ``rangetrack track`` writes (:data:`TRACK_FORMATS`).

    Raises
    ------
    InputError
        One line naming the file and what was expected.
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext not in TRACK_FORMATS:
        raise InputError(path, f"unknown track format '{ext}', expected one of {', '.join(TRACK_FORMATS)}")
    if not os.path.isfile(path):
        raise InputError(path, "file not found")
    if ext == ".npz":
        return load_track_npz(path)
    if ext == ".bvh":
        return _load_bvh(path)
    try:
        rows = _csv_rows(path) if ext == ".csv" else _jsonl_rows(path)
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(path, f"cannot be read as a {ext} track: {exc}") from None
    return _track_from_rows(path, rows)


def _number(path, where: str, value) -> float:
    if value is None or value == "":
        return float("nan")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(path, f"{where} is {value!r}, expected a number") from None
    if np.isinf(v):
        raise InputError(path, f"{where} is infinite, expected metres")
    return v


def _state(path, where: str, value) -> int:
    """A joint's state, 0 1 2 or its name (``tracked`` ...), checked."""
    if isinstance(value, str) and value in JOINT_STATE_NAMES:
        return JOINT_STATE_NAMES.index(value)
    try:
        v = int(value)
    except (TypeError, ValueError):
        v = -1
    if not JOINT_NOT_TRACKED <= v <= JOINT_TRACKED or isinstance(value, float):
        raise InputError(path, f"{where} is {value!r}, expected 0 (not tracked), 1 (inferred) or 2 (tracked)")
    return v


def _confidence(path, where: str, value) -> float:
    """A joint's confidence in 0-1, or NaN (empty, null), checked."""
    v = _number(path, where, value)
    if np.isfinite(v) and not 0.0 <= v <= 1.0:
        raise InputError(path, f"{where} is {value!r}, expected a confidence in 0-1 (empty: none)")
    return v


def _csv_rows(path):
    """(frame, person or None, {joint: xyz}, scale, objective, {joint: (state, confidence)})
    per row of a CSV track."""
    with open(path, encoding="utf-8", newline="") as fh:
        reader = csv.DictReader(fh)
        need = {"frame", "joint", "x", "y", "z"}
        if reader.fieldnames is None or not need <= set(reader.fieldnames):
            raise InputError(path, f"columns {reader.fieldnames}, expected frame,time,[person,]joint,x,y,z "
                             "(a track CSV of rangetrack track)")
        people = "person" in reader.fieldnames
        states = "state" in reader.fieldnames
        if states and "confidence" not in reader.fieldnames:
            raise InputError(path, "has a state column but no confidence column, expected both (FORMAT.md)")
        for i, r in enumerate(reader, start=2):
            if r["joint"] not in JOINT_NAMES:
                raise InputError(path, f"row {i}: joint {r['joint']!r}, expected one of the 15 canonical joints")
            try:
                frame, person = int(r["frame"]), int(r["person"]) if people else None
            except (TypeError, ValueError):
                raise InputError(path, f"row {i}: frame {r['frame']!r}, expected a whole number") from None
            xyz = [_number(path, f"row {i}: {k}", r[k]) for k in "xyz"]
            state = ({r["joint"]: (_state(path, f"row {i}: state", r["state"]),
                                   _confidence(path, f"row {i}: confidence", r["confidence"]))} if states else {})
            yield frame, person, {r["joint"]: xyz}, np.nan, np.nan, state


def _jsonl_rows(path):
    with open(path, encoding="utf-8") as fh:
        for i, line in enumerate(fh, start=1):
            if not line.strip():
                continue
            try:
                obj = json.loads(line)
                frame = int(obj["frame"])
                entries = obj["people"] if "people" in obj else [obj]
                for e in entries:
                    joints = {name: [_number(path, f"line {i}: {name}", v) for v in xyz]
                              for name, xyz in e["joints"].items()}
                    obj_value = _number(path, f"line {i}: objective", e.get("objective"))
                    if e.get("lost") is False and not np.isfinite(obj_value):
                        obj_value = 0.0
                    yield (frame, int(e["person"]) if "people" in obj else None, joints,
                           _number(path, f"line {i}: scale", e.get("scale")), obj_value, _jsonl_states(path, i, e))
            except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
                raise InputError(path, f"line {i} is not a frame of a JSON lines track ({exc})") from None


def _jsonl_states(path, i: int, e: dict) -> dict:
    """{joint: (state, confidence)} of one JSONL entry (empty without ``state``), checked."""
    if "state" not in e and "confidence" not in e:
        return {}
    state, conf = e.get("state"), e.get("confidence")
    if not isinstance(state, dict) or not isinstance(conf, dict):
        raise InputError(path, f"line {i}: state and confidence are {type(state).__name__} and "
                         f"{type(conf).__name__}, expected both objects {{joint: value}} (FORMAT.md)")
    out = {}
    for name, value in state.items():
        if name not in JOINT_NAMES:
            raise InputError(path, f"line {i}: state of joint {name!r}, expected one of the 15 canonical joints")
        out[name] = (_state(path, f"line {i}: state of {name}", value),
                     _confidence(path, f"line {i}: confidence of {name}", conf.get(name)))
    return out


def _track_from_rows(path, rows) -> Track:
    frames: dict = {}
    states: dict = {}
    for frame, person, joints, scale, objective, state in rows:
        if frame < 0:
            raise InputError(path, f"frame {frame}, expected 0 or more")
        entry = frames.setdefault(frame, {}).setdefault(person, [np.full((N_JOINTS, 3), np.nan), np.nan, np.nan])
        for name, xyz in joints.items():
            if name not in JOINT_NAMES:
                raise InputError(path, f"joint {name!r}, expected one of the 15 canonical joints")
            entry[0][JOINT_NAMES.index(name)] = xyz
        entry[1], entry[2] = scale, objective
        for name, value in state.items() if person is None else ():  # (the people's states are not kept)
            states[(frame, JOINT_NAMES.index(name))] = value
    if not frames:
        raise InputError(path, "holds no frames, expected a track")
    t = max(frames) + 1
    ids = sorted({p for per in frames.values() for p in per})
    if ids == [None]:
        joints = np.full((t, N_JOINTS, 3), np.nan)
        scale, objective = np.full(t, np.nan), np.full(t, np.nan)
        for f, per in frames.items():
            joints[f], scale[f], objective[f] = per[None]
        seen = np.isfinite(joints).all(axis=2).any(axis=1)
        objective = np.where(np.isnan(objective) & seen, 0.0, objective)  # (a CSV has no objective)
        joint_state = joint_confidence = None
        if states:  # (a joint of a frame the file gives no state for: not tracked)
            joint_state = np.full((t, N_JOINTS), JOINT_NOT_TRACKED, np.uint8)
            joint_confidence = np.full((t, N_JOINTS), np.nan, np.float32)
            for (f, j), (sv, cv) in states.items():
                joint_state[f, j], joint_confidence[f, j] = sv, cv
        return Track(joints=joints, scale=scale, proposal=np.zeros(t, np.int16), objective=objective,
                     joint_state=joint_state, joint_confidence=joint_confidence)
    if None in ids:
        raise InputError(path, "mixes rows with and without a person, expected one or the other")
    p = len(ids)
    pj = np.full((t, p, N_JOINTS, 3), np.nan)
    ps, po = np.full((t, p), np.nan), np.full((t, p), np.nan)
    for f, per in frames.items():
        for pid, (j, s, o) in per.items():
            c = ids.index(pid)
            pj[f, c], ps[f, c] = j, s
            po[f, c] = o if np.isfinite(o) or not np.isfinite(j).any() else 0.0
    first = pj[:, 0]
    obj0 = po[:, 0]
    return Track(joints=first.copy(), scale=ps[:, 0].copy(), proposal=np.zeros(t, np.int16), objective=obj0.copy(),
                 person_ids=np.array(ids, np.int32), people_joints=pj, people_scale=ps, people_objective=po)


def _load_bvh(path) -> Track:
    from ..synth.bvh import forward_kinematics, read_bvh  # noqa: PLC0415

    motion = read_bvh(path)
    missing = [n for n in JOINT_NAMES if n not in motion.names]
    if missing:
        raise InputError(path, f"has no joint {missing[0]!r}, expected a BVH track written by rangetrack track")
    pos = forward_kinematics(motion)[:, [motion.names.index(n) for n in JOINT_NAMES]]
    joints = pos * np.array([1.0, -1.0, -1.0])  # BVH world (y up, z to the camera) -> camera frame
    t = len(joints)
    return Track(joints=joints, scale=np.full(t, np.nan), proposal=np.zeros(t, np.int16), objective=np.zeros(t))
