"""Per-frame preprocessing: foreground points and the silhouette's distance transform."""

from __future__ import annotations

from typing import NamedTuple

import cv2
import numpy as np

from ..camera import Intrinsics


class FrameData(NamedTuple):
    """What the optimisation needs of one frame.

    Attributes
    ----------
    points : ndarray (N, 3) float64, camera frame, metres
        Subsampled foreground points.
    n_foreground : int
        Foreground pixels (mask and valid depth) before subsampling.
    inside : ndarray (H, W) uint8
        The silhouette at full resolution (1 = person).
    depth_mm : ndarray (H, W) uint16
    inside_ds : ndarray (h, w) uint8
        The silhouette for the free-space constraint at 1/ds resolution: the foreground and the
        pixels without depth next to it; a low-resolution pixel is inside if any of its pixels is.
    labels_ds, table_ds : ndarray (h, w) int32, ndarray (n + 1, 2) int32
        The nearest inside pixel of ``inside_ds`` for every pixel: its (row, column) is
        ``table_ds[labels_ds[v, u]]`` (see :func:`nearest_inside`).
    ds : int
        Downsampling factor of the distance transform.
    rows : (int, int)
        First and last image row holding foreground (for the scale of the silhouette).
    """

    points: np.ndarray
    n_foreground: int
    inside: np.ndarray
    depth_mm: np.ndarray
    inside_ds: np.ndarray
    labels_ds: np.ndarray
    table_ds: np.ndarray
    ds: int
    rows: tuple


def foreground_points(depth_mm: np.ndarray, fg: np.ndarray, intrinsics: Intrinsics, max_points: int):
    """Back-project a deterministic grid subsample of the foreground.

    Parameters
    ----------
    depth_mm : ndarray (H, W) uint16
    fg : ndarray (H, W) bool, foreground with valid depth
    max_points : int, upper bound on the points returned

    Returns
    -------
    points : ndarray (N, 3) float64, camera frame, metres, N <= max_points
    n_fg : int, foreground pixels
    """
    n_fg = int(np.count_nonzero(fg))
    if n_fg == 0:
        return np.zeros((0, 3)), 0
    step = max(1, int(np.ceil(np.sqrt(n_fg / max_points))))
    # offset the grid by half a step so that thin parts are not always missed at the same phase
    o = step // 2
    vs, us = np.nonzero(fg[o::step, o::step])
    if vs.size > max_points:
        keep = np.linspace(0, vs.size - 1, max_points).astype(np.int64)
        vs, us = vs[keep], us[keep]
    if vs.size == 0:
        vs, us = np.nonzero(fg)
        keep = np.linspace(0, vs.size - 1, min(vs.size, max_points)).astype(np.int64)
        vs, us = vs[keep], us[keep]
    else:
        vs = vs * step + o
        us = us * step + o
    z = depth_mm[vs, us].astype(np.float64) * 0.001
    pts = np.empty((vs.size, 3))
    pts[:, 0] = (us - intrinsics.cx) * z / intrinsics.fx
    pts[:, 1] = (vs - intrinsics.cy) * z / intrinsics.fy
    pts[:, 2] = z
    return pts, n_fg


def nearest_inside(inside: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nearest silhouette pixel of every pixel, as labels and a label table.

    Parameters
    ----------
    inside : ndarray (h, w) uint8, 1 = silhouette

    Returns
    -------
    labels : ndarray (h, w) int32, label of the nearest silhouette pixel (its own when inside)
    table : ndarray (n + 1, 2) int32, (row, column) of each label; row 0 is (-1, -1)
        (the label of every pixel when the silhouette is empty).
    """
    h, w = inside.shape
    rr, cc = np.nonzero(inside)
    table = np.empty((rr.size + 1, 2), np.int32)
    table[0] = -1
    table[1:, 0] = rr
    table[1:, 1] = cc
    if rr.size == 0:
        return np.zeros((h, w), np.int32), table
    # OpenCV labels every zero pixel of the source (here: the silhouette) with its own label, in
    # row-major order from 1, and every other pixel with the label of its nearest zero pixel.
    outside = np.ascontiguousarray(inside == 0, dtype=np.uint8)
    _, labels = cv2.distanceTransformWithLabels(outside, cv2.DIST_L2, cv2.DIST_MASK_3, labelType=cv2.DIST_LABEL_PIXEL)
    return labels, table


def preprocess(depth_mm: np.ndarray, mask: np.ndarray, intrinsics: Intrinsics, max_points: int,
               silhouette_max_width: int, need_silhouette: bool) -> FrameData:
    """Build the :class:`FrameData` of one frame (see the class for the fields)."""
    fg = mask & (depth_mm > 0)
    points, n_fg = foreground_points(depth_mm, fg, intrinsics, max_points)
    inside = fg.view(np.uint8)
    h, w = fg.shape
    ds = max(1, int(np.ceil(w / silhouette_max_width)))
    if need_silhouette and n_fg:
        # Pixels without a measurement near the person (sensor shadow, dropouts at edges,
        # speckle holes) are no evidence of free space: the silhouette keeps them.
        k = 2 * max(1, int(round(w / 160))) + 1
        near = cv2.dilate(inside, np.ones((k, k), np.uint8))
        sil = inside | (near & (depth_mm == 0).view(np.uint8))
        if ds > 1:
            # a low-resolution pixel is inside if any of its pixels is: thin limbs survive, and
            # the constraint never forbids a place the full-resolution silhouette allows
            hh, ww = -(-h // ds), -(-w // ds)
            pad = np.zeros((hh * ds, ww * ds), np.uint8)
            pad[:h, :w] = sil
            inside_ds = pad.reshape(hh, ds, ww, ds).max(axis=(1, 3))
        else:
            inside_ds = sil
        labels, table = nearest_inside(inside_ds)
    else:
        inside_ds = np.zeros((1, 1), np.uint8)
        labels, table = np.zeros((1, 1), np.int32), np.full((1, 2), -1, np.int32)
    if n_fg:
        rows_any = np.flatnonzero(fg.any(axis=1))
        rows = (int(rows_any[0]), int(rows_any[-1]))
    else:
        rows = (0, 0)
    return FrameData(points, n_fg, inside, depth_mm, inside_ds, labels, table, ds, rows)
