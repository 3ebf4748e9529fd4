"""Depth conversions shared by the readers of data sets and cameras."""

from __future__ import annotations

import numpy as np

from ..errors import InputError

#: Largest depth a uint16 millimetre image can hold, in metres.
MAX_DEPTH_M = 65.535


def depth_mm_from_m(depth_m: np.ndarray, source: str, what: str) -> tuple[np.ndarray, int]:
    """Convert a float depth image in metres to the uint16 millimetres of FORMAT.md.

    Non-finite pixels (NaN, inf) become 0 = no measurement and are counted, since data sets
    mark missing pixels either way; negative or out-of-range depth is refused rather than
    clipped, because it means the file is not what the reader takes it for.

    Parameters
    ----------
    depth_m : ndarray (H, W) float, metres
    source : file named in errors
    what : the field named in errors (e.g. ``"data[12]"``)

    Returns
    -------
    depth_mm : ndarray (H, W) uint16, millimetres, 0 = no measurement
    n_nonfinite : int, how many pixels were NaN or infinite
    """
    d = np.asarray(depth_m, dtype=np.float64)
    finite = np.isfinite(d)
    n_bad = int(d.size - np.count_nonzero(finite))
    d = np.where(finite, d, 0.0)
    if d.size and d.min() < 0:
        raise InputError(source, f"{what} holds negative depth {d.min():g} m, expected metres >= 0")
    if d.size and d.max() > MAX_DEPTH_M:
        raise InputError(
            source, f"{what} holds depth {d.max():g} m, expected at most {MAX_DEPTH_M} m (is it in millimetres?)"
        )
    return np.rint(d * 1000.0).astype(np.uint16), n_bad
