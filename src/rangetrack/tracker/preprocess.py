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
    inside_ds : ndarray (h, w) uint8
        The silhouette for the free-space constraint at 1/ds resolution: the foreground and the
        pixels without depth next to it; a low-resolution pixel is inside if any of its pixels is.
    labels_ds, table_ds : ndarray (h, w) int32, ndarray (n + 1, 2) int32
        The nearest inside pixel of ``inside_ds`` for every pixel: its (row, column) is
        ``table_ds[labels_ds[v, u]]`` (see :func:`nearest_inside`).
    front_ds : ndarray (h, w) uint16
        Nearest foreground depth (mm) around each low-resolution cell, 0 = no foreground
        (see :func:`front_depth_lowres`).
    ds : int
        Downsampling factor of the distance transform and of ``front_ds``.
    rows : (int, int)
        First and last image row holding foreground (for the scale of the silhouette).
    """

    points: np.ndarray
    n_foreground: int
    inside_ds: np.ndarray
    labels_ds: np.ndarray
    table_ds: np.ndarray
    front_ds: np.ndarray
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


def silhouette_lowres(inside: np.ndarray, depth_mm: np.ndarray, ds: int) -> np.ndarray:
    """The free-space silhouette at 1/ds resolution.

    A low-resolution cell is inside if any of its pixels is foreground, or if it holds a pixel
    without depth (sensor shadow, edge dropout, speckle: no evidence of free space) next to a
    foreground cell (8-connected).

    Parameters
    ----------
    inside : ndarray (H, W) uint8, foreground with depth; depth_mm : ndarray (H, W) uint16

    Returns
    -------
    ndarray (ceil(H / ds), ceil(W / ds)) uint8
    """
    h, w = inside.shape
    hh, ww = -(-h // ds), -(-w // ds)
    hole = (depth_mm == 0).view(np.uint8)
    if ds > 1:
        if (hh * ds, ww * ds) != (h, w):
            inside = cv2.copyMakeBorder(inside, 0, hh * ds - h, 0, ww * ds - w, cv2.BORDER_CONSTANT, value=0)
            hole = cv2.copyMakeBorder(hole, 0, hh * ds - h, 0, ww * ds - w, cv2.BORDER_CONSTANT, value=0)
        # INTER_AREA averages each ds x ds block: non-zero iff any pixel of the block is set
        fg = cv2.resize(inside * np.uint8(255), (ww, hh), interpolation=cv2.INTER_AREA) > 0
        holes = cv2.resize(hole * np.uint8(255), (ww, hh), interpolation=cv2.INTER_AREA) > 0
    else:
        fg, holes = inside > 0, hole > 0
    fg8 = fg.view(np.uint8)
    near = cv2.dilate(fg8, np.ones((3, 3), np.uint8))
    return fg8 | (near & holes.view(np.uint8))


def front_depth_lowres(depth_mm: np.ndarray, inside: np.ndarray, ds: int) -> np.ndarray:
    """Nearest foreground depth around each cell of the image at 1/ds resolution.

    The minimum over a (2 ds + 1)-pixel square centred on the cell: the front-most surface the
    camera saw there, so that one noisy or mixed (flying) pixel never counts as free space.

    Parameters
    ----------
    depth_mm : ndarray (H, W) uint16; inside : ndarray (H, W) uint8, foreground with depth
    ds : int

    Returns
    -------
    ndarray (ceil(H / ds), ceil(W / ds)) uint16, millimetres, 0 where there is no foreground
    """
    h, w = inside.shape
    hh, ww = -(-h // ds), -(-w // ds)
    far = np.where(inside > 0, depth_mm, np.uint16(65535)).astype(np.uint16)
    if (hh * ds, ww * ds) != (h, w):
        far = cv2.copyMakeBorder(far, 0, hh * ds - h, 0, ww * ds - w, cv2.BORDER_CONSTANT, value=65535)
    k = 2 * ds + 1
    near = cv2.erode(far, np.ones((k, k), np.uint8), borderType=cv2.BORDER_CONSTANT, borderValue=65535)
    o = ds // 2
    out = np.ascontiguousarray(near[o::ds, o::ds])
    out[out == 65535] = 0
    return out


def preprocess(depth_mm: np.ndarray, mask: np.ndarray, intrinsics: Intrinsics, max_points: int,
               silhouette_max_width: int, need_silhouette: bool, need_front: bool = True) -> FrameData:
    """Build the :class:`FrameData` of one frame (see the class for the fields)."""
    fg = mask & (depth_mm > 0)
    points, n_fg = foreground_points(depth_mm, fg, intrinsics, max_points)
    inside = fg.view(np.uint8)
    h, w = fg.shape
    ds = max(1, int(np.ceil(w / silhouette_max_width)))
    if need_silhouette and n_fg:
        inside_ds = silhouette_lowres(inside, depth_mm, ds)
        labels, table = nearest_inside(inside_ds)
    else:
        inside_ds = np.zeros((1, 1), np.uint8)
        labels, table = np.zeros((1, 1), np.int32), np.full((1, 2), -1, np.int32)
    front = front_depth_lowres(depth_mm, inside, ds) if need_front and n_fg else np.zeros((1, 1), np.uint16)
    if n_fg:
        rows_any = np.flatnonzero(fg.any(axis=1))
        rows = (int(rows_any[0]), int(rows_any[-1]))
    else:
        rows = (0, 0)
    return FrameData(points, n_fg, inside_ds, labels, table, front, ds, rows)
