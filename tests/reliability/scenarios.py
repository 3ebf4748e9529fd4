"""Track loss and recovery scenarios built from rendered sequences, and how recovery is measured.

* :func:`hide_body`: the whole person removed (depth of the empty scene, empty mask) for a while.
* :func:`leave_and_return`: the person leaves the view and comes back elsewhere: removed for a
  while, then shown translated sideways (a new render of the same points, so the ground truth
  moves exactly with them).
* :func:`arm_hidden_intervals`: the frames where an arm is hidden behind the body, e.g. in the
  ``turn_sideways`` motion.

Recovery is counted in frames from the moment the person (or the arm) is back to the first
frame whose per-frame accuracy over the 15 joints (fraction within 0.10 m) is at least 0.9.

Used by tests/reliability/test_recovery.py (bounds) and benchmarks/bench_recovery.py (figures).
"""

from __future__ import annotations

import warnings

import cv2
import numpy as np

from rangetrack.camera import project
from rangetrack.evaluation.metrics import THRESHOLD_M, joint_errors
from rangetrack.io import ArraySequence
from rangetrack.joints import BONES, JOINT_INDEX

GOOD_ACCURACY = 0.9


def per_frame_accuracy(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """(T,) fraction of the joints within 0.10 m of the truth (NaN truth left out).

    Parameters
    ----------
    estimate, truth : ndarray (T, 15, 3) float64, camera frame, metres
    """
    err = joint_errors(estimate, truth)
    known = np.isfinite(err)
    with np.errstate(invalid="ignore"):
        good = np.where(known, err < THRESHOLD_M, False).sum(axis=1)
    return good / np.maximum(known.sum(axis=1), 1)


def recovery_frames(accuracy: np.ndarray, back: int, level: float = GOOD_ACCURACY) -> int | None:
    """Frames from ``back`` to the first frame at or above ``level`` accuracy (0: at once; None: never)."""
    ok = np.flatnonzero(accuracy[back:] >= level)
    return int(ok[0]) if ok.size else None


def background_plate(seq: ArraySequence) -> np.ndarray:
    """(H, W) uint16 depth of the empty scene: per pixel, the median over the frames where the
    person does not cover it; where the person always does, inpainted from around."""
    person = np.asarray(seq.extras["mask_true"], bool) | seq.mask
    depth = np.where(person | (seq.depth_mm == 0), np.nan, seq.depth_mm.astype(np.float64))
    with warnings.catch_warnings():  # "All-NaN slice" where the person always is: 0 below
        warnings.simplefilter("ignore", RuntimeWarning)
        plate = np.nanmedian(depth, axis=0)
    plate = np.nan_to_num(plate, nan=0.0).astype(np.uint16)
    # where the person never moved away, continue the wall and floor around them inwards
    holes = (plate == 0).astype(np.uint8)
    return cv2.inpaint(plate, holes, 5, cv2.INPAINT_TELEA) if holes.any() else plate


def _with_shadow(region: np.ndarray, depth_mm: np.ndarray) -> np.ndarray:
    """``region`` (H, W) bool and the pixels without depth around it (the sensor's shadow and
    edge dropouts of what is removed, which would otherwise outline it)."""
    near = cv2.dilate(region.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    return region | (near & (depth_mm == 0))


def _copy(seq: ArraySequence, name: str, **changes) -> ArraySequence:
    out = ArraySequence(
        depth_mm=seq.depth_mm.copy(), intrinsics=seq.intrinsics, mask=seq.mask.copy(), joints=seq.joints.copy(),
        fps=seq.fps, timestamps_s=seq.timestamps_s, name=name,
        extras={"mask_true": np.asarray(seq.extras["mask_true"]).copy()},
    )
    for key, value in changes.items():
        setattr(out, key, value)
    return out


def hide_body(seq: ArraySequence, start: int, frames: int) -> ArraySequence:
    """``seq`` with the person removed from frames ``start .. start+frames-1``.

    Depth there is the empty scene's (:func:`background_plate`), the mask empty; the ground
    truth is kept (the person is still somewhere, unseen).
    """
    out = _copy(seq, f"{seq.name}_hidden{frames}")
    plate = background_plate(seq)
    sl = slice(start, start + frames)
    for t in range(start, start + frames):
        person = _with_shadow(np.asarray(seq.extras["mask_true"][t], bool) | seq.mask[t], seq.depth_mm[t])
        out.depth_mm[t] = np.where(person, plate, seq.depth_mm[t])
    out.mask[sl] = False
    out.extras["mask_true"][sl] = 0
    return out


def _splat(depth_mm: np.ndarray, person: np.ndarray, k, shift_m: np.ndarray, plate: np.ndarray):
    """The person's pixels moved by ``shift_m`` (3,) in the camera frame, over the empty scene.

    Returns the new depth (H, W) uint16 and the moved person's mask (H, W) bool.
    """
    v, u = np.nonzero(person & (depth_mm > 0))
    z = depth_mm[v, u].astype(np.float64) * 0.001
    pts = np.stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z], axis=1) + shift_m
    uv = np.rint(project(pts, k)).astype(np.int64)
    h, w = depth_mm.shape
    far = np.iinfo(np.uint16).max
    zbuf = np.full((h, w), far, np.uint16)
    ok = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
    np.minimum.at(zbuf, (uv[ok, 1], uv[ok, 0]), np.rint(pts[ok, 2] * 1000.0).astype(np.uint16))
    hit = zbuf < far
    # a forward warp whose shift varies with depth leaves one-pixel cracks: close them with the
    # nearest neighbouring depth
    moved = cv2.morphologyEx(hit.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8)).astype(bool)
    filled = np.where(hit, zbuf, cv2.erode(zbuf, np.ones((3, 3), np.uint8)))
    return np.where(moved, filled, plate).astype(np.uint16), moved


def leave_and_return(seq: ArraySequence, start: int, frames: int, shift_fraction: float = 0.3):
    """``seq`` with the person gone for ``frames`` frames from ``start``, then back elsewhere.

    From ``start + frames`` on, the person is shown translated along the camera's x axis by
    ``shift_fraction`` of the image width (at the person's median depth), towards the side with
    more room; the ground-truth joints move with them.

    Returns
    -------
    sequence : ArraySequence
    shift_m : float, the lateral translation in metres (signed, camera x)
    """
    k = seq.intrinsics
    back = start + frames
    person_true = np.asarray(seq.extras["mask_true"], bool)
    cols = np.flatnonzero(person_true[back:].any(axis=(0, 1)))
    z = float(np.median(seq.depth_mm[back:][person_true[back:]])) * 0.001
    w = seq.width
    room_right, room_left = w - 1 - cols[-1], cols[0]
    px = min(shift_fraction * w, max(room_right, room_left) - 2)
    sign = 1.0 if room_right >= room_left else -1.0
    shift_m = sign * px * z / k.fx
    out = hide_body(seq, start, frames)
    out.name = f"{seq.name}_left{frames}_back{shift_m:+.2f}m"
    plate = background_plate(seq)
    t_shift = np.array([shift_m, 0.0, 0.0])
    for t in range(back, len(seq)):
        depth, moved = _splat(seq.depth_mm[t], person_true[t] | seq.mask[t], k, t_shift, plate)
        out.depth_mm[t] = depth
        out.mask[t] = moved
        out.extras["mask_true"][t] = moved
    out.joints[back:] = seq.joints[back:] + t_shift
    return out, float(shift_m)


ARMS = {"left": ("left_elbow", "left_hand"), "right": ("right_elbow", "right_hand")}


def arm_hidden(seq: ArraySequence, side: str, behind_m: float = 0.08) -> np.ndarray:
    """(T,) bool: frames where the elbow and the hand of one arm are both hidden.

    A joint is hidden where the nearest surface measured around its pixel (3x3, pixels without
    depth left out: sensors drop grazing surfaces and edges) lies more than ``behind_m`` in
    front of it: something, here the body, is between the camera and the joint.
    """
    k = seq.intrinsics
    far = np.iinfo(np.uint16).max
    hidden = np.ones(len(seq), bool)
    for name in ARMS[side]:
        j = seq.joints[:, JOINT_INDEX[name]]
        uv = np.rint(project(j, k)).astype(np.int64)
        front = np.full(len(seq), far * 0.001)
        for t, (u, v) in enumerate(uv):
            if 0 <= u < seq.width and 0 <= v < seq.height:
                win = seq.depth_mm[t, max(v - 1, 0):v + 2, max(u - 1, 0):u + 2]
                if (win > 0).any():
                    front[t] = win[win > 0].min() * 0.001
        hidden &= front < j[:, 2] - behind_m
    return hidden


def intervals(flags: np.ndarray, min_length: int = 3, max_gap: int = 0) -> list[tuple[int, int]]:
    """Runs of True at least ``min_length`` long, as (first, one past the last) frame; runs
    separated by at most ``max_gap`` False frames are merged first."""
    f = np.concatenate([[False], flags, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(f))
    merged: list[list[int]] = []
    for a, b in zip(edges[::2].tolist(), edges[1::2].tolist()):
        if merged and a - merged[-1][1] <= max_gap:
            merged[-1][1] = b
        else:
            merged.append([a, b])
    return [(a, b) for a, b in merged if b - a >= min_length]


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(((p - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def arm_pixels(depth_mm: np.ndarray, person: np.ndarray, joints: np.ndarray, k, side: str) -> np.ndarray:
    """(H, W) bool: the person's pixels nearest to one arm's bones (upper arm, forearm and hand).

    Each pixel's surface point is given to the nearest bone of :data:`rangetrack.joints.BONES`;
    the forearm is extended past the wrist by half its length to take the hand in.
    """
    v, u = np.nonzero(person & (depth_mm > 0))
    z = depth_mm[v, u].astype(np.float64) * 0.001
    pts = np.stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z], axis=1)
    shoulder, elbow, hand = (JOINT_INDEX[f"{side}_{n}"] for n in ("shoulder", "elbow", "hand"))
    arm_bones = {(shoulder, elbow), (elbow, hand)}
    dist, is_arm = [], []
    for a, b in BONES:
        end = joints[b] + 0.5 * (joints[b] - joints[a]) if (a, b) == (elbow, hand) else joints[b]
        dist.append(_segment_distance(pts, joints[a], end))
        is_arm.append((a, b) in arm_bones)
    nearest = np.argmin(np.stack(dist), axis=0)
    out = np.zeros(depth_mm.shape, bool)
    out[v, u] = np.asarray(is_arm)[nearest]
    return out


def hide_arm(seq: ArraySequence, side: str, start: int, frames: int) -> ArraySequence:
    """``seq`` with one arm cut out of depth (empty scene behind it) and mask for a while.

    As if the arm were behind the body or an object; the ground truth is kept.
    """
    out = _copy(seq, f"{seq.name}_{side}arm_hidden{frames}")
    plate = background_plate(seq)
    person = np.asarray(seq.extras["mask_true"], bool) | seq.mask
    for t in range(start, start + frames):
        arm = arm_pixels(seq.depth_mm[t], person[t], seq.joints[t], seq.intrinsics, side)
        arm = cv2.dilate(arm.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool) & person[t]
        out.depth_mm[t] = np.where(_with_shadow(arm, seq.depth_mm[t]), plate, seq.depth_mm[t])
        out.mask[t] &= ~arm
        out.extras["mask_true"][t] = np.asarray(out.extras["mask_true"][t], bool) & ~arm
    return out


def raised_arm(seq: ArraySequence) -> str:
    """The side whose hand is higher on average (the waving arm): image y points down."""
    y = {s: np.nanmean(seq.joints[:, JOINT_INDEX[f"{s}_hand"], 1]) for s in ("left", "right")}
    return min(y, key=y.get)
