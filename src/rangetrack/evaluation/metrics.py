"""Joint-accuracy metrics of the paper (section 5.1): a joint is correct within 10 cm of the truth.

Every function leaves out (frame, joint) pairs whose ground truth is NaN (any coordinate).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..joints import JOINT_NAMES, N_JOINTS

#: The paper's threshold: a joint estimate within this distance of the truth is correct (metres).
THRESHOLD_M = 0.10


def joint_errors(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Euclidean error of every (frame, joint), NaN where the truth is unknown.

    Parameters
    ----------
    estimate, truth : ndarray (T, 15, 3), camera frame, metres

    Returns
    -------
    ndarray (T, 15) float64, metres; NaN where the truth is unknown, +inf where the truth is
    known but the estimate is not (a tracker that has not found the person yet)
    """
    est = np.asarray(estimate, dtype=np.float64)
    gt = np.asarray(truth, dtype=np.float64)
    if est.shape != gt.shape or est.ndim != 3 or est.shape[1:] != (N_JOINTS, 3):
        raise InputError("joints", f"estimate {est.shape} and truth {gt.shape}, expected both (T, {N_JOINTS}, 3)")
    err = np.linalg.norm(est - gt, axis=2)
    err[~np.isfinite(est).all(axis=2)] = np.inf
    err[~np.isfinite(gt).all(axis=2)] = np.nan
    return err


def accuracy(errors: np.ndarray, threshold: float = THRESHOLD_M) -> float:
    """Fraction of (frame, joint) pairs with known truth whose error is within ``threshold``.

    An estimate that is NaN where the truth is known counts as wrong.  NaN if nothing is known.
    """
    err = np.asarray(errors, dtype=np.float64)
    known = ~np.isnan(err)
    if not known.any():
        return float("nan")
    return float(np.mean(err[known] <= threshold))


def per_joint_accuracy(errors: np.ndarray, threshold: float = THRESHOLD_M) -> dict[str, float]:
    """Accuracy of each canonical joint (name -> fraction; NaN for a joint never known)."""
    err = np.asarray(errors, dtype=np.float64)
    return {name: accuracy(err[:, j], threshold) for j, name in enumerate(JOINT_NAMES)}


def mean_error(errors: np.ndarray) -> float:
    """Mean error in metres over the (frame, joint) pairs with known truth and an estimate."""
    err = np.asarray(errors, dtype=np.float64)
    known = np.isfinite(err)
    return float(err[known].mean()) if known.any() else float("nan")


def per_frame_error(errors: np.ndarray) -> np.ndarray:
    """Mean error of each frame over its known joints, (T,) metres (NaN for a frame with none)."""
    err = np.asarray(errors, dtype=np.float64)
    known = np.isfinite(err)
    n = known.sum(axis=1)
    total = np.where(known, err, 0.0).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, total / np.maximum(n, 1), np.nan)


def accuracy_curve(errors: np.ndarray, thresholds=None) -> tuple[np.ndarray, np.ndarray]:
    """Accuracy as a function of the threshold.

    Returns
    -------
    thresholds : ndarray (K,) metres (default 0 to 0.3 m in 1 cm steps)
    accuracies : ndarray (K,)
    """
    th = np.arange(0.0, 0.3001, 0.01) if thresholds is None else np.asarray(thresholds, dtype=np.float64)
    return th, np.array([accuracy(errors, t) for t in th])


def evaluate(estimate: np.ndarray, truth: np.ndarray, threshold: float = THRESHOLD_M) -> dict:
    """The figures of the evaluation JSON: accuracy, per_joint, mean_error_m, frames.

    ``frames`` counts frames with at least one known joint.
    """
    err = joint_errors(estimate, truth)
    frames = int(np.isfinite(np.asarray(truth, dtype=np.float64)).all(axis=2).any(axis=1).sum())
    return {
        "frames": frames,
        "accuracy": accuracy(err, threshold),
        "per_joint": per_joint_accuracy(err, threshold),
        "mean_error_m": mean_error(err),
    }
