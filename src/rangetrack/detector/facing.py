"""Which way the person faces: every body pixel votes for the whole body's left-right axis.

The per-pixel part forest has to learn left from right from local appearance; this one answers
one question for the whole person. Each training pixel is labelled with a *facing class* of its
frame: the azimuth of the body's left-right axis ``lat = (left shoulder + left hip) - (right
shoulder + right hip)`` about the image's vertical, relative to the direction to the camera
(:data:`N_YAW` bins of 30 degrees), and whether the body is upright or upside down (the spine,
neck minus mid-hip, pointing up or down in the image). A forest on the depth-difference features
(:mod:`.features`, with long offsets that reach the feet, the face and the buttocks) classifies
the detector's sampled pixels; their class distributions, pooled over the body, are the
estimate (:class:`Facing`): the lateral axis in the camera frame with a confidence, and the
probability that the body is upside down.

A facing model is a :class:`.model.DetectorModel` whose ``part_names`` are :data:`CLASS_NAMES`
(its leaves hold no votes; ``meta["kind"] == "facing"``), written and read by
:func:`.model.save_model` / :func:`.model.load_model`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..joints import JOINT_INDEX as J

#: Bins of the lateral axis' azimuth (30 degrees each).
N_YAW = 12
#: The facing classes: (upright | inverted) x azimuth bin of the left-right axis, relative to the
#: direction to the camera (0: the subject's left points at the camera).
CLASS_NAMES: tuple[str, ...] = tuple(f"{ud}_lat{30 * b:03d}" for ud in ("upright", "inverted") for b in range(N_YAW))
#: Bin centres, radians.
_CENTRES = np.radians(30.0 * np.arange(N_YAW) + 15.0)
#: Pairs exchanged when the detections' left and right are swapped (joint indices).
LR_PAIRS: tuple[tuple[int, int], ...] = tuple(
    (J[f"left_{p}"], J[f"right_{p}"]) for p in ("shoulder", "elbow", "hand", "hip", "knee", "foot"))  # fmt: skip
_SWAP = np.arange(len(J))
for _a, _b in LR_PAIRS:
    _SWAP[_a], _SWAP[_b] = _b, _a


def default_facing_path():
    """The facing model shipped inside the package (``rangetrack/_data/detector/facing.npz``;
    :func:`.model.load_model` refuses it in one line where none is shipped)."""
    import importlib.resources
    from pathlib import Path

    return Path(str(importlib.resources.files("rangetrack") / "_data/detector/facing.npz"))


#: Anchors lie within this distance of the person's centre (metres on the body), at least
#: :data:`MIN_ANCHORS` of them (the nearest).
ANCHOR_RADIUS_M = 0.1
MIN_ANCHORS = 6


def anchor_pixels(pixels: np.ndarray, depth_m: np.ndarray, fx: float, radius_m: float = ANCHOR_RADIUS_M,
                  min_count: int = MIN_ANCHORS) -> np.ndarray:  # fmt: skip
    """The anchors among a person's pixels: those within ``radius_m`` (at the median depth) of
    their mean in the image, or the ``min_count`` nearest to it. A facing forest classifies
    anchors only, so every one of its probes is laid out from about the same place on the body
    (its centre: the feet, the face, the buttocks at fixed reaches), a whole-body classifier
    rather than a per-pixel one.

    Parameters
    ----------
    pixels : ndarray (N, 2) int, (row, column) on the person
    depth_m : ndarray (N,) float, their depths, metres
    fx : float, the image's focal length, pixels

    Returns
    -------
    ndarray (M, 2) int32, M <= N
    """
    pixels = np.asarray(pixels)
    if len(pixels) == 0:
        return np.empty((0, 2), np.int32)
    centre = pixels.mean(axis=0)
    d2 = ((pixels - centre) ** 2).sum(axis=1)
    r = radius_m * fx / max(float(np.median(depth_m)), 0.1)
    near = d2 <= r * r
    if near.sum() < min_count:
        near = np.zeros(len(pixels), bool)
        near[np.argsort(d2)[:min_count]] = True
    return np.ascontiguousarray(pixels[near], dtype=np.int32)


def is_facing_model(model) -> bool:
    """Whether a :class:`.model.DetectorModel` is a facing model (its parts are :data:`CLASS_NAMES`)."""
    return tuple(model.part_names) == CLASS_NAMES


def _azimuth(v: np.ndarray) -> np.ndarray:
    """Angle about the camera's vertical (y) of vectors (..., 3): atan2(x, z), radians."""
    return np.arctan2(v[..., 0], v[..., 2])


def lateral_axis(joints_cam: np.ndarray) -> np.ndarray:
    """The body's left-right axis (..., 3) of joints (..., 15, 3): (left shoulder + left hip) -
    (right shoulder + right hip)."""
    j = np.asarray(joints_cam, dtype=np.float64)
    return j[..., J["left_shoulder"], :] + j[..., J["left_hip"], :] - j[..., J["right_shoulder"], :] - j[..., J["right_hip"], :]


def facing_class(joints_cam: np.ndarray, min_horizontal: float = 0.5, min_vertical: float = 0.34) -> int:
    """The facing class (index into :data:`CLASS_NAMES`) of a frame's true joints, -1 where it is
    ill-defined: the lateral axis within 30 degrees of the image's vertical (a body lying on its
    side: less than ``min_horizontal`` of it horizontal) or the spine within 20 degrees of
    horizontal (lying: neither upright nor upside down, ``min_vertical``).

    Parameters
    ----------
    joints_cam : ndarray (15, 3), camera frame (y down), metres
    """
    j = np.asarray(joints_cam, dtype=np.float64)
    lat = lateral_axis(j)
    up = j[J["neck"]] - 0.5 * (j[J["left_hip"]] + j[J["right_hip"]])
    n_lat, n_up = np.linalg.norm(lat), np.linalg.norm(up)
    if n_lat < 1e-9 or n_up < 1e-9 or np.hypot(lat[0], lat[2]) < min_horizontal * n_lat:
        return -1
    if abs(up[1]) < min_vertical * n_up:
        return -1
    rel = (_azimuth(lat) - _azimuth(-j[J["torso"]])) % (2.0 * np.pi)
    b = int(rel // np.radians(30.0)) % N_YAW
    return b + (N_YAW if up[1] > 0.0 else 0)  # camera y points down: the neck below the hips


class Facing(NamedTuple):
    """A frame's facing estimate.

    Attributes
    ----------
    probs : ndarray (24,) float64, the pooled distribution over :data:`CLASS_NAMES`
    lateral : ndarray (3,) float64, the subject's left-right axis (its left), camera frame, unit,
        in the plane of the camera's x and z axes
    confidence : float in [0, 1], the resultant length of the pooled azimuth distribution (1: all
        the mass in one bin, 0: none preferred)
    inverted : float in [0, 1], the probability that the body is upside down
    view : float, radians, the azimuth (about the camera's y) of the direction from the person to
        the camera, which the classes are relative to
    """

    probs: np.ndarray
    lateral: np.ndarray
    confidence: float
    inverted: float
    view: float

    def agreement(self, lateral_cam: np.ndarray) -> float:
        """The pooled probability that the body's left-right axis lies within 90 degrees of
        ``lateral_cam`` (3,) (camera frame; its x and z count)."""
        p_az = self.probs[:N_YAW] + self.probs[N_YAW:]
        a = float(_azimuth(np.asarray(lateral_cam, np.float64))) - self.view
        return float(p_az[np.cos(_CENTRES - a) > 0.0].sum())


def pool_facing(probs: np.ndarray, weight: np.ndarray, centroid_cam: np.ndarray) -> Facing:
    """The estimate from the classified pixels' class distributions.

    Parameters
    ----------
    probs : ndarray (N, 24) float32, per-pixel distributions over :data:`CLASS_NAMES`
    weight : ndarray (N,) float, each pixel's weight (its surface area)
    centroid_cam : ndarray (3,), the person's centre, camera frame, metres (the direction to the
        camera the classes are relative to)
    """
    w = np.asarray(weight, np.float64)
    p = (np.asarray(probs, np.float64) * w[:, None]).sum(axis=0)
    p = p / max(float(p.sum()), 1e-12)
    p_az = p[:N_YAW] + p[N_YAW:]
    s, c = p_az @ np.sin(_CENTRES), p_az @ np.cos(_CENTRES)
    view = float(_azimuth(-np.asarray(centroid_cam, np.float64)))
    a = np.arctan2(s, c) + view
    lateral = np.array([np.sin(a), 0.0, np.cos(a)])
    return Facing(p, lateral, float(np.hypot(s, c)), float(p[N_YAW:].sum()), view)


def detections_lateral(det: np.ndarray) -> np.ndarray | None:
    """The left-right axis (3,) of detections (n, 5) (each joint's first row: the most confident),
    from the shoulders and hips detected on both sides; None without such a pair."""
    top: dict[int, np.ndarray] = {}
    for row in det:
        top.setdefault(int(row[0]), row[1:4])
    lat = np.zeros(3)
    found = False
    for a, b in ((J["left_shoulder"], J["right_shoulder"]), (J["left_hip"], J["right_hip"])):
        if a in top and b in top:
            lat += top[a] - top[b]
            found = True
    return lat if found else None


def swap_detections(det: np.ndarray) -> np.ndarray:
    """A copy of detections (n, 5) with left and right exchanged (the joint indices of
    :data:`LR_PAIRS`), each joint's rows still together, in joint order."""
    out = det.copy()
    out[:, 0] = _SWAP[det[:, 0].astype(np.int64)]
    order = np.argsort(out[:, 0], kind="stable")
    return out[order]


def oriented_detections(det: np.ndarray, facing: Facing, min_confidence: float) -> tuple[np.ndarray, bool]:
    """Detections (n, 5) with left and right exchanged when their left-right axis (the shoulders'
    and the hips', :func:`detections_lateral`) points against the facing estimate's (a confident
    one: ``facing.confidence >= min_confidence``); the detections and whether they were
    exchanged.  (Orienting the arms by the shoulders and the legs by the hips apart measured
    worse: ``bench_facing.py`` min over the yaw bins 0.47 against 0.55, upside down 0.40 against
    0.51.)"""
    lat = detections_lateral(det)
    if lat is None or facing.confidence < min_confidence:
        return det, False
    if facing.agreement(lat) < 0.5:
        return swap_detections(det), True
    return det, False
