"""The track: the tracker's output per frame, and its ``.npz`` file of FORMAT.md."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..joints import JOINT_INFERRED, JOINT_NAMES, JOINT_NOT_TRACKED, JOINT_TRACKED, N_JOINTS, joint_summary
from ._npz import describe, read_npz, require_dtype, write_npz
from .atomic import atomic_path
from .sequence import check_joint_names

FORMAT_VERSION = 1


@dataclass(repr=False)
class Track:
    """Estimated poses of a sequence.

    Attributes
    ----------
    joints : ndarray (T, 15, 3) float64
        Estimated canonical joints, camera frame, metres.
    scale : ndarray (T,) float64
        Estimated body scale h.
    proposal : ndarray (T,) int16
        Which jump proposal won the frame (0 = smooth motion).
    objective : ndarray (T,) float64
        Final objective value of the frame; NaN for a frame with no foreground (track lost).
    model_joints : ndarray (T, J, 3) float64 or None
        The tracker's full internal state, when J differs from 15.
    body_shape : dict or None
        The tracker's estimate of the person's body at the end of the track
        (:meth:`rangetrack.body.shape.BodyShape.to_dict`), when it made one.
    person_ids : ndarray (P,) int32 or None
        A multi-person track's people (P >= 2), in order of first appearance; the
        single-person arrays above hold the first (column 0).  None: a single-person track.
    people_joints : ndarray (T, P, 15, 3) float64 or None
        Each person's joints, NaN where the person is not tracked.
    people_scale : ndarray (T, P) float64 or None
        Each person's body scale h, NaN where not tracked.
    people_objective : ndarray (T, P) float64 or None
        Each person's objective, NaN where not tracked or lost (hidden: the joints are the
        prediction).
    smoothing : dict or None
        The causal filter applied to the joints (:func:`rangetrack.filters.smooth_track`):
        ``method``, ``params``, ``preset`` and ``fps``; None: the tracker's raw output.
    joints_raw : ndarray (T, 15, 3) float64 or None
        A smoothed track's joints before the filter.
    people_joints_raw : ndarray (T, P, 15, 3) float64 or None
        A smoothed multi-person track's people's joints before the filter.
    joint_state : ndarray (T, 15) uint8 or None
        Each joint's state: 2 tracked (supported by the depth), 1 inferred (hidden or out of
        view: predicted), 0 not tracked (no estimate); :data:`rangetrack.joints.JOINT_TRACKED` ...
        None: a track written without states (:meth:`states` gives them as all tracked).
    joint_confidence : ndarray (T, 15) float32 or None
        Each joint's confidence in 0-1 (NaN where not tracked); None with ``joint_state``.
    people_joint_state : ndarray (T, P, 15) uint8 or None
        A multi-person track's per-joint states of every person (as ``joint_state``; 0 where the
        person is not tracked); None: written without them.
    people_joint_confidence : ndarray (T, P, 15) float32 or None
        Every person's per-joint confidence in 0-1 (NaN where not tracked); with ``people_joint_state``.
    """

    joints: np.ndarray
    scale: np.ndarray
    proposal: np.ndarray
    objective: np.ndarray
    model_joints: np.ndarray | None = None
    body_shape: dict | None = None
    person_ids: np.ndarray | None = None
    people_joints: np.ndarray | None = None
    people_scale: np.ndarray | None = None
    people_objective: np.ndarray | None = None
    smoothing: dict | None = None
    joints_raw: np.ndarray | None = None
    people_joints_raw: np.ndarray | None = None
    joint_state: np.ndarray | None = None
    joint_confidence: np.ndarray | None = None
    people_joint_state: np.ndarray | None = None
    people_joint_confidence: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.joints.shape[0])

    def __repr__(self) -> str:
        model = "" if self.model_joints is None else f", model_joints {self.model_joints.shape[1]}"
        people = "" if self.person_ids is None else f", {len(self.person_ids)} people"
        smooth = "" if self.smoothing is None else f", smoothed ({self.smoothing.get('method')})"
        return f"<Track: {len(self)} frames, {joint_summary()}, {int(self.lost.sum())} lost{model}{people}{smooth}>"

    @property
    def lost(self) -> np.ndarray:
        """(T,) bool: frames without foreground, where the pose was held from the last frame."""
        return ~np.isfinite(self.objective)

    def states(self) -> np.ndarray:
        """(T, 15) uint8 per-joint states: :attr:`joint_state`, or for a track written without
        them, tracked, inferred on lost frames (the pose held), not tracked where a joint is NaN."""
        if self.joint_state is not None:
            return self.joint_state
        out = np.full(self.joints.shape[:2], JOINT_TRACKED, dtype=np.uint8)
        out[self.lost] = JOINT_INFERRED
        out[~np.isfinite(self.joints).all(axis=2)] = JOINT_NOT_TRACKED
        return out

    def confidences(self) -> np.ndarray:
        """(T, 15) float32 per-joint confidence in 0-1: :attr:`joint_confidence`, or NaN (unknown)
        for a track written without states."""
        if self.joint_confidence is not None:
            return self.joint_confidence
        return np.full(self.joints.shape[:2], np.nan, dtype=np.float32)

    @classmethod
    def from_frames(cls, joints: ArrayLike, scale: ArrayLike, proposal: ArrayLike, objective: ArrayLike,
                    model_joints: ArrayLike | None = None, body_shape: dict | None = None,
                    joint_state: ArrayLike | None = None, joint_confidence: ArrayLike | None = None) -> "Track":  # fmt: skip
        """Stack per-frame lists into a track (``joint_state`` and ``joint_confidence``: both or neither)."""
        return cls(
            joints=np.asarray(joints, dtype=np.float64).reshape(-1, N_JOINTS, 3),
            scale=np.asarray(scale, dtype=np.float64),
            proposal=np.asarray(proposal, dtype=np.int16),
            objective=np.asarray(objective, dtype=np.float64),
            model_joints=None if model_joints is None else np.asarray(model_joints, dtype=np.float64),
            body_shape=body_shape,
            joint_state=None if joint_state is None else np.asarray(joint_state, dtype=np.uint8).reshape(-1, N_JOINTS),
            joint_confidence=None if joint_confidence is None
            else np.asarray(joint_confidence, dtype=np.float32).reshape(-1, N_JOINTS),
        )


def track_arrays(track: Track) -> dict[str, np.ndarray]:
    """The arrays of the track file, keyed as FORMAT.md."""
    arrays = {
        "joints": np.asarray(track.joints, dtype=np.float64),
        "joint_names": np.array(JOINT_NAMES),
        "scale": np.asarray(track.scale, dtype=np.float64),
        "proposal": np.asarray(track.proposal, dtype=np.int16),
        "objective": np.asarray(track.objective, dtype=np.float64),
        "format_version": np.int64(FORMAT_VERSION),
    }
    if track.model_joints is not None and track.model_joints.shape[1] != N_JOINTS:
        arrays["model_joints"] = np.asarray(track.model_joints, dtype=np.float64)
    if track.joint_state is not None:
        arrays["joint_state"] = np.asarray(track.joint_state, dtype=np.uint8)
        arrays["joint_confidence"] = np.asarray(track.joint_confidence, dtype=np.float32)
    if track.body_shape is not None:
        arrays["body_shape"] = np.array(json.dumps(track.body_shape, sort_keys=True))
    if track.person_ids is not None:
        arrays["person_ids"] = np.asarray(track.person_ids, dtype=np.int32)
        arrays["people_joints"] = np.asarray(track.people_joints, dtype=np.float64)
        arrays["people_scale"] = np.asarray(track.people_scale, dtype=np.float64)
        arrays["people_objective"] = np.asarray(track.people_objective, dtype=np.float64)
        if track.people_joint_state is not None:
            arrays["people_joint_state"] = np.asarray(track.people_joint_state, dtype=np.uint8)
            arrays["people_joint_confidence"] = np.asarray(track.people_joint_confidence, dtype=np.float32)
    if track.smoothing is not None:
        arrays["smoothing"] = np.array(json.dumps(track.smoothing, sort_keys=True))
        if track.joints_raw is not None:
            arrays["joints_raw"] = np.asarray(track.joints_raw, dtype=np.float64)
        if track.people_joints_raw is not None:
            arrays["people_joints_raw"] = np.asarray(track.people_joints_raw, dtype=np.float64)
    return arrays


PEOPLE_KEYS = ("person_ids", "people_joints", "people_scale", "people_objective")
STATE_KEYS = ("joint_state", "joint_confidence")
PEOPLE_STATE_KEYS = ("people_joint_state", "people_joint_confidence")


def _check_states(path: str, data: dict, t: int, keys: tuple[str, str] = STATE_KEYS,
                  shape: tuple | None = None) -> dict:  # fmt: skip
    """The per-joint states of a track file, validated (empty: a file written without them);
    ``keys`` (the state's, the confidence's) of ``shape`` (default (T, 15))."""
    present = [k for k in keys if k in data]
    if not present:
        return {}
    for key in keys:
        if key not in data:
            raise InputError(path, f"has {present[0]} but no '{key}', expected both of {', '.join(keys)}")
    shape = (t, N_JOINTS) if shape is None else shape
    skey, ckey = keys
    state, conf = data[skey], data[ckey]
    for key, a in ((skey, state), (ckey, conf)):
        if a.shape != shape:
            raise InputError(path, f"{key} has {describe(a)}, expected {shape}")
    require_dtype(path, skey, state, "iu", "uint8")
    bad = state[(state < JOINT_NOT_TRACKED) | (state > JOINT_TRACKED)]
    if bad.size:
        raise InputError(path, f"{skey} holds {int(bad[0])}, expected 0 (not tracked), 1 (inferred) or 2 (tracked)")
    require_dtype(path, ckey, conf, "f", "float32")
    known = conf[np.isfinite(conf)]
    if np.isinf(conf).any() or (known.size and (known.min() < 0.0 or known.max() > 1.0)):
        raise InputError(path, f"{ckey} holds values outside 0-1, expected a confidence in 0-1 (NaN: none)")
    return {skey: state.astype(np.uint8), ckey: conf.astype(np.float32)}


def _check_people_states(path: str, data: dict, t: int, people: dict) -> dict:
    """A multi-person track's ``people_joint_state`` and ``people_joint_confidence``, validated."""
    present = [k for k in PEOPLE_STATE_KEYS if k in data]
    if present and not people:
        raise InputError(path, f"has {present[0]} but no people_joints, expected it only in a multi-person track")
    if not present:
        return {}
    return _check_states(path, data, t, PEOPLE_STATE_KEYS, (t, len(people["person_ids"]), N_JOINTS))


def _check_people(path: str, data: dict, t: int) -> dict:
    """The per-person arrays of a multi-person track file, validated (empty: a single-person one)."""
    present = [k for k in PEOPLE_KEYS if k in data]
    if not present:
        return {}
    for key in PEOPLE_KEYS:
        if key not in data:
            raise InputError(path, f"has {present[0]} but no '{key}', expected all of {', '.join(PEOPLE_KEYS)}")
    ids = data["person_ids"]
    if ids.ndim != 1 or len(ids) < 2:
        raise InputError(path, f"person_ids has {describe(ids)}, expected (P,) with P >= 2")
    require_dtype(path, "person_ids", ids, "iu", "int32")
    if len(np.unique(ids)) != len(ids):
        raise InputError(path, "person_ids holds repeated ids, expected one column per person")
    n = len(ids)
    pj = data["people_joints"]
    if pj.shape != (t, n, N_JOINTS, 3):
        raise InputError(path, f"people_joints has {describe(pj)}, expected ({t}, {n}, {N_JOINTS}, 3)")
    require_dtype(path, "people_joints", pj, "f", "float64")
    if np.isinf(pj).any():
        raise InputError(path, "people_joints holds infinite values, expected finite metres (NaN where absent)")
    for key in ("people_scale", "people_objective"):
        a = data[key]
        if a.shape != (t, n):
            raise InputError(path, f"{key} has {describe(a)}, expected ({t}, {n})")
        require_dtype(path, key, a, "f", "float64")
    return {"person_ids": ids.astype(np.int32), "people_joints": pj.astype(np.float64),
            "people_scale": data["people_scale"].astype(np.float64),
            "people_objective": data["people_objective"].astype(np.float64)}


def save_track_npz(track: Track, path: str | os.PathLike) -> None:
    """Write a track ``.npz`` file atomically (temporary name, then rename)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            write_npz(fh, track_arrays(track))


def load_track_npz(path: str | os.PathLike) -> Track:
    """Load and validate a track ``.npz`` file.

    Raises
    ------
    InputError
        One line naming the file, the key and what was expected.
    """
    path = os.fspath(path)
    data = read_npz(path)
    for key in ("joints", "joint_names", "scale", "proposal", "objective", "format_version"):
        if key not in data:
            raise InputError(path, f"missing required key '{key}'")
    version = data["format_version"]
    if version.shape != () or version.dtype.kind not in "iu" or int(version) != FORMAT_VERSION:
        raise InputError(path, f"format_version is {version.tolist()!r}, expected {FORMAT_VERSION}")
    joints = data["joints"]
    if joints.ndim != 3 or joints.shape[1:] != (N_JOINTS, 3):
        raise InputError(path, f"joints has {describe(joints)}, expected (T, {N_JOINTS}, 3)")
    require_dtype(path, "joints", joints, "f", "float64")
    if np.isinf(joints).any():
        raise InputError(path, "joints holds infinite values, expected finite metres (NaN before the person is found)")
    t = joints.shape[0]
    check_joint_names(data["joint_names"], path)
    for key, kinds, expected in (("scale", "f", "float64"), ("proposal", "iu", "int16"), ("objective", "f", "float64")):
        a = data[key]
        if a.shape != (t,):
            raise InputError(path, f"{key} has {describe(a)}, expected ({t},)")
        require_dtype(path, key, a, kinds, expected)
    model = data.get("model_joints")
    if model is not None and (model.ndim != 3 or model.shape[0] != t or model.shape[2] != 3):
        raise InputError(path, f"model_joints has {describe(model)}, expected ({t}, J, 3)")
    shape = _json_object(path, data, "body_shape") if "body_shape" in data else None
    people = _check_people(path, data, t)
    smoothing = _check_smoothing(path, data, t, people)
    states = _check_states(path, data, t)
    states.update(_check_people_states(path, data, t, people))
    return Track(
        joints=joints.astype(np.float64),
        scale=data["scale"].astype(np.float64),
        proposal=data["proposal"].astype(np.int16),
        objective=data["objective"].astype(np.float64),
        model_joints=None if model is None else model.astype(np.float64),
        body_shape=shape,
        **people,
        **smoothing,
        **states,
    )


def _json_object(path: str, data: dict, key: str) -> dict:
    raw = data[key]
    try:
        obj = json.loads(str(raw)) if raw.shape == () and raw.dtype.kind == "U" else None
    except json.JSONDecodeError:
        obj = None
    if not isinstance(obj, dict):
        raise InputError(path, f"{key} has {describe(raw)}, expected a JSON object string (FORMAT.md)")
    return obj


def _check_smoothing(path: str, data: dict, t: int, people: dict) -> dict:
    """A smoothed track's ``smoothing``, ``joints_raw`` and ``people_joints_raw``, validated."""
    out: dict = {}
    raw_keys = [k for k in ("joints_raw", "people_joints_raw") if k in data]
    if "smoothing" not in data:
        if raw_keys:
            raise InputError(path, f"has {raw_keys[0]} but no 'smoothing', expected both (FORMAT.md)")
        return out
    out["smoothing"] = _json_object(path, data, "smoothing")
    for key, shape in (("joints_raw", (t, N_JOINTS, 3)),
                       ("people_joints_raw", None if not people else people["people_joints"].shape)):
        if key not in data:
            continue
        a = data[key]
        if shape is None:
            raise InputError(path, f"has {key} but no people_joints, expected {key} only in a multi-person track")
        if a.shape != shape:
            raise InputError(path, f"{key} has {describe(a)}, expected {shape}")
        require_dtype(path, key, a, "f", "float64")
        out[key] = a.astype(np.float64)
    return out
