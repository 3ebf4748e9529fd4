"""Numba kernels of :mod:`.multi` (the people's per-frame pixel work: one pass each)."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def occluder_pixels(depth_mm: np.ndarray, labels: np.ndarray, own: int, top_mm: int) -> np.ndarray:
    """The other people's pixels measured at 1-``top_mm`` millimetres: (H, W) bool, the pixels
    where ``1 <= depth_mm <= top_mm``, ``labels != 0`` and ``labels != own`` (one pass; see
    :meth:`.multi.MultiTracker._occluder`).

    Parameters
    ----------
    depth_mm : ndarray (H, W) uint16; labels : ndarray (H, W) uint8, 0 = no person
    own : int, the person's label; top_mm : int, the farthest depth that occludes
    """
    h, w = depth_mm.shape
    out = np.empty((h, w), np.bool_)
    for r in range(h):
        for c in range(w):
            d = depth_mm[r, c]
            lab = labels[r, c]
            out[r, c] = d >= 1 and d <= top_mm and lab != 0 and lab != own
    return out


@numba.njit(cache=True)
def masked_median_mm(depth_mm: np.ndarray, mask: np.ndarray) -> float:
    """``np.median`` of the measured depths (``> 0``) under ``mask``, millimetres, exactly
    (the middle value, or the mean of the two middle ones); NaN when there are none.  A
    histogram over the values' range, not a sort.

    Parameters
    ----------
    depth_mm : ndarray (H, W) uint16; mask : ndarray (H, W) bool
    """
    h, w = depth_mm.shape
    lo, hi, n = 65535, 0, 0
    for r in range(h):
        for c in range(w):
            if mask[r, c]:
                d = np.int64(depth_mm[r, c])
                if d > 0:
                    n += 1
                    lo = min(lo, d)
                    hi = max(hi, d)
    if n == 0:
        return np.nan
    counts = np.zeros(hi - lo + 1, np.int64)
    for r in range(h):
        for c in range(w):
            if mask[r, c]:
                d = np.int64(depth_mm[r, c])
                if d > 0:
                    counts[d - lo] += 1
    # the values of rank (n - 1) // 2 and n // 2 (0-based): equal when n is odd
    k0, k1 = (n - 1) // 2, n // 2
    v0, v1 = -1, -1
    seen = 0
    for i in range(len(counts)):
        seen += counts[i]
        if v0 < 0 and seen > k0:
            v0 = lo + i
        if seen > k1:
            v1 = lo + i
            break
    return (np.float64(v0) + np.float64(v1)) / 2.0
