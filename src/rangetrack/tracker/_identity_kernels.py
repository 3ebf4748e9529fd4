"""Numba kernels of :mod:`.identity` (the body signature's measurements)."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def chest_half_width(mask: np.ndarray, depth_mm: np.ndarray, x: int, y: int, w: int, r0: int, r1: int,
                     fx: float) -> float:  # fmt: skip
    """Median over rows ``r0``-``r1`` (exclusive) of the half-width, metres, of the run of
    ``mask`` (within columns ``x``-``x + w``) holding each row's middle pixel, at the run's median
    measured depth; NaN without a row of at least 3 pixels and 3 depths (see
    :func:`.identity.silhouette_width_m`)."""
    out = np.empty(max(r1 - r0, 0))
    n_out = 0
    cols = np.empty(w, np.int64)
    d = np.empty(w)
    for r in range(r0, r1):
        n = 0
        for c in range(x, x + w):
            if mask[r, c]:
                cols[n] = c
                n += 1
        if n < 3:
            continue
        mid = n // 2
        a = mid
        while a > 0 and cols[a - 1] == cols[a] - 1:
            a -= 1
        b = mid
        while b < n - 1 and cols[b + 1] == cols[b] + 1:
            b += 1
        if cols[b] - cols[a] < 2:
            continue
        m = 0
        for c in range(cols[a], cols[b] + 1):
            v = depth_mm[r, c]
            if v > 0:
                d[m] = v
                m += 1
        if m < 3:
            continue
        out[n_out] = (cols[b] - cols[a] + 1) * np.median(d[:m]) * 1e-3 / fx / 2.0
        n_out += 1
    if n_out == 0:
        return np.nan
    return np.median(out[:n_out])
