"""Depth-aware connected components of the foreground candidates, and which of them is the person."""

from __future__ import annotations

from typing import NamedTuple

import cv2
import numpy as np

from . import _kernels

# columns of the statistics table of :func:`_kernels.component_stats`
COUNT, AREA, CX, CY, CZ, HMIN, HMAX, LMIN, LMAX, ZMIN, ZMAX, UMEAN, RMIN, RMAX, CMIN, CMAX = range(16)


class Components(NamedTuple):
    """Labelled components of one frame.

    Attributes
    ----------
    labels : ndarray (H, W) int32, 0 = not a candidate, components 1..n
    n : int
    stats : ndarray (n + 1, 16) float64, see :func:`rangetrack.segmentation._kernels.component_stats`
    """

    labels: np.ndarray
    n: int
    stats: np.ndarray


def label_components(
    candidate: np.ndarray,
    z_m: np.ndarray,
    rays: np.ndarray,
    up: np.ndarray,
    up_offset: float,
    area_per_z2: float,
    jump_base_m: float = 0.06,
    jump_per_m: float = 0.02,
    jump_per_m2: float = 0.005,
) -> Components:
    """Connected components of ``candidate``, split at depth discontinuities.

    Parameters
    ----------
    candidate : ndarray (H, W) bool
    z_m : ndarray (H, W) float32, depth in metres
    rays : ndarray (H, W, 3) float32, each pixel's ray with unit z (the point is ``rays * z``)
    up : ndarray (3,) float64, unit up direction in the camera frame
    up_offset : float, metres; heights are ``up . p + up_offset`` (above the floor when known)
    area_per_z2 : float, ``1 / (fx * fy)``
    jump_base_m, jump_per_m, jump_per_m2 : float
        Neighbours whose depths differ by ``jump_base_m + jump_per_m * z + jump_per_m2 * z^2`` or
        more are not connected.

    Returns
    -------
    Components
    """
    labels, n = _kernels.label_depth_components(
        np.ascontiguousarray(candidate, dtype=np.bool_),
        np.ascontiguousarray(z_m, dtype=np.float32),
        float(jump_base_m),
        float(jump_per_m),
        float(jump_per_m2),
    )
    stats = _kernels.component_stats(
        labels, n, np.ascontiguousarray(z_m, dtype=np.float32), np.ascontiguousarray(rays, dtype=np.float32),
        np.asarray(up, np.float64), float(up_offset), float(area_per_z2),
    )  # fmt: skip
    return Components(labels, int(n), stats)


class PersonShape(NamedTuple):
    """What a person's component may look like (metres, square metres)."""

    min_height_m: float = 0.8
    max_height_m: float = 2.2
    max_width_m: float = 2.2
    max_depth_m: float = 1.5
    min_area_m2: float = 0.08
    max_fill: float = 0.6
    """Largest fraction of its bounding rectangle (height x width) a person covers: boxes fill theirs."""
    still_min_height_m: float = 1.3
    """A component never seen moving is taken for a new person only this tall (standing: 1.5-2 m;
    tables, chairs, sofas 0.7-1.1 m; the synthetic scenes' boxes at most 1.2 m) ..."""
    head_band_m: float = 0.15
    """... and with a head (:func:`has_head`): its top this high (metres) ..."""
    head_max_width_m: float = 0.3
    """... at most this wide (a head is 0.15-0.2 m wide, a hand or two raised less) ..."""
    head_max_ratio: float = 0.75
    """... and at most this fraction of its widest row below (shoulders 0.35-0.5 m facing the
    camera, a torso side-on 0.25-0.35 m with the arms)."""


def _heights(stats: np.ndarray, floor_known: bool) -> np.ndarray:
    # on the floor, a person's height is the top of the head above it (the feet are removed with
    # the floor); without a floor, the vertical extent
    if floor_known:
        return stats[:, HMAX]
    return stats[:, HMAX] - stats[:, HMIN]


def oversized(stats: np.ndarray, shape: PersonShape, floor_known: bool) -> np.ndarray:
    """Components too large to be (part of) one person: walls, furniture. (n + 1,) bool."""
    with np.errstate(invalid="ignore"):
        return (
            (_heights(stats, floor_known) > shape.max_height_m + 0.3)
            | (stats[:, LMAX] - stats[:, LMIN] > shape.max_width_m + 0.3)
            # depth extent only when far beyond a person's: noisy pixels chained to the feet
            # or hands stretch it, and a wall is too wide or too high anyway
            | (stats[:, ZMAX] - stats[:, ZMIN] > 2.0 * shape.max_depth_m)
        )


def plausible(stats: np.ndarray, shape: PersonShape, floor_known: bool) -> np.ndarray:
    """Components that look like a whole person on their own. (n + 1,) bool, row 0 False."""
    heights = _heights(stats, floor_known)
    with np.errstate(invalid="ignore"):
        ok = (
            (heights >= shape.min_height_m)
            & (heights <= shape.max_height_m)
            & (stats[:, LMAX] - stats[:, LMIN] <= shape.max_width_m)
            & (stats[:, ZMAX] - stats[:, ZMIN] <= shape.max_depth_m)
            & (stats[:, AREA] >= shape.min_area_m2)
            & (stats[:, AREA] <= shape.max_fill * heights * (stats[:, LMAX] - stats[:, LMIN]))
        )
    ok[0] = False
    return ok


def standing_person(comps: Components, which: np.ndarray, fx: float, shape: "PersonShape",
                    floor_known: bool) -> np.ndarray:
    """Components of ``which`` that look like a person standing (still): at least
    ``shape.still_min_height_m`` tall and with a head (:func:`has_head`). (n + 1,) bool."""
    tall = which & (_heights(comps.stats, floor_known) >= shape.still_min_height_m)
    return has_head(comps, tall, fx, shape)


def has_head(comps: Components, which: np.ndarray, fx: float, shape: "PersonShape") -> np.ndarray:
    """Components whose top looks like a head: a person-shaped outline, not furniture's.

    The top ``shape.head_band_m`` of the component's image rows (metres at its mean depth) must
    be at most ``shape.head_max_width_m`` wide and at most ``shape.head_max_ratio`` of the
    component's widest row below (the shoulders, the torso, arms held out): a box, a chair's
    back or a cupboard is as wide at its top as below it.  Widths are each row's pixels times
    the depth over ``fx`` (metres); raised hands are narrower still, so they pass too.

    Parameters
    ----------
    comps : Components
    which : ndarray (n + 1,) bool, the components to test (the others are False)
    fx : float, focal length in pixels
    shape : PersonShape

    Returns
    -------
    ndarray (n + 1,) bool
    """
    st = comps.stats
    out = np.zeros(comps.n + 1, bool)
    for c in np.flatnonzero(which):
        r0, r1, c0, c1 = int(st[c, RMIN]), int(st[c, RMAX]) + 1, int(st[c, CMIN]), int(st[c, CMAX]) + 1
        z = max(float(st[c, CZ]), 0.3)
        widths = (comps.labels[r0:r1, c0:c1] == c).sum(axis=1) * (z / fx)  # metres, per row
        band = max(int(round(shape.head_band_m * fx / z)), 1)
        if len(widths) < 3 * band:
            continue
        head, below = widths[:band], widths[band:]
        out[c] = head.max() <= shape.head_max_width_m and head.max() <= shape.head_max_ratio * below.max()
    return out


def behind_person(comps: Components, which: np.ndarray, front: np.ndarray, fx: float, shape: "PersonShape",
                  floor_known: bool, min_gap_m: float = 0.3, reach_px: int = 2) -> np.ndarray:  # fmt: skip
    """Components of ``which`` that look like a person standing partly hidden behind one of
    ``front``: at least ``shape.still_min_height_m`` tall, a top no wider than a head
    (``shape.head_max_width_m``), and an outline that touches (within ``reach_px``) a component of
    ``front`` at least ``min_gap_m`` nearer.  The head test's ratio to the widest row below
    (:func:`has_head`) is left out: the body below is partly hidden by the one in front, its
    widest row is not the shoulders'.  (n + 1,) bool.
    """
    st = comps.stats
    out = np.zeros(comps.n + 1, bool)
    tall = which & (_heights(st, floor_known) >= shape.still_min_height_m)
    tall[0] = False
    if not tall.any() or not front[1:].any():
        return out
    labels = comps.labels
    k = np.ones((2 * reach_px + 1, 2 * reach_px + 1), np.uint8)
    for f in np.flatnonzero(front):
        if f == 0:
            continue
        near = cv2.dilate((labels == f).view(np.uint8), k)
        for c in np.flatnonzero(tall & ~out):
            if st[c, CZ] - st[f, CZ] < min_gap_m:
                continue
            r0, r1, c0, c1 = int(st[c, RMIN]), int(st[c, RMAX]) + 1, int(st[c, CMIN]), int(st[c, CMAX]) + 1
            mine = labels[r0:r1, c0:c1] == c
            if not (near[r0:r1, c0:c1].view(bool) & mine).any():
                continue
            z = max(float(st[c, CZ]), 0.3)
            band = max(int(round(shape.head_band_m * fx / z)), 1)
            widths = mine.sum(axis=1) * (z / fx)
            out[c] = len(widths) >= 3 * band and widths[:band].max() <= shape.head_max_width_m
    return out


def pick_largest(stats: np.ndarray, ok: np.ndarray, width: int) -> int:
    """The largest component (area facing the camera) among ``ok``, nearer the image centre on a near-tie.

    Returns 0 when none is ``ok``.
    """
    if not ok.any():
        return 0
    off_centre = np.abs(stats[:, UMEAN] - (width - 1) / 2.0) / (width / 2.0)
    score = np.where(ok, stats[:, AREA] * (1.0 - 0.25 * np.clip(off_centre, 0.0, 1.0)), -np.inf)
    return int(np.argmax(score))


def joint_votes(
    labels: np.ndarray,
    z_m: np.ndarray,
    joints_uv: np.ndarray,
    joints_z: np.ndarray,
    n: int,
    radius_px: int,
    max_dz_m: float,
) -> np.ndarray:
    """Votes of a pose's joints for the components around their projections.

    Each joint votes once for every component present in a square window of ``radius_px``
    around its projection at a depth within ``max_dz_m`` of the joint's (a joint lies a few
    centimetres behind the surface it projects onto).

    Parameters
    ----------
    labels : ndarray (H, W) int32
    z_m : ndarray (H, W) float32, metres
    joints_uv : ndarray (J, 2) float, pixel column and row
    joints_z : ndarray (J,) float, metres
    n : int, number of components
    radius_px : int
    max_dz_m : float

    Returns
    -------
    votes : ndarray (n + 1,) int, row 0 unused
    """
    h, w = labels.shape
    votes = np.zeros(n + 1, np.int64)
    for (u, v), zj in zip(joints_uv, joints_z):
        if not (np.isfinite(u) and np.isfinite(v) and np.isfinite(zj)) or zj <= 0:
            continue
        c, r = int(round(u)), int(round(v))
        r0, r1, c0, c1 = max(r - radius_px, 0), min(r + radius_px + 1, h), max(c - radius_px, 0), min(c + radius_px + 1, w)
        if r0 >= r1 or c0 >= c1:
            continue
        lab = labels[r0:r1, c0:c1]
        near = (lab > 0) & (np.abs(z_m[r0:r1, c0:c1] - zj) < max_dz_m)
        votes[np.unique(lab[near])] += 1
    votes[0] = 0
    return votes
