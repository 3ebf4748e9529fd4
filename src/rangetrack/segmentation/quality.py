"""How well a computed mask matches a reference mask."""

from __future__ import annotations

import numpy as np


def mask_iou(pred: np.ndarray, true: np.ndarray) -> np.ndarray:
    """Intersection over union per frame.

    Parameters
    ----------
    pred, true : ndarray (T, H, W) or (H, W) bool

    Returns
    -------
    iou : ndarray (T,) float64 (or a 0-d array for single frames); NaN where both masks are empty
    """
    pred = np.asarray(pred, bool)
    true = np.asarray(true, bool)
    if pred.shape != true.shape:
        raise ValueError(f"masks have shapes {pred.shape} and {true.shape}, expected equal shapes")
    axes = (-2, -1)
    inter = np.logical_and(pred, true).sum(axis=axes)
    union = np.logical_or(pred, true).sum(axis=axes)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(union > 0, inter / np.maximum(union, 1), np.nan).astype(np.float64)
