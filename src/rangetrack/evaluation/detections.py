"""Simulated body-part detectors of a given recall and precision (section 5.4 of the paper).

The paper samples, for every motion capture marker and frame, a detection with probability
P_recall; a sampled detection is correct with probability P_precision and otherwise lies at a
wrong, randomly chosen marker location, "the nature of a detector to confuse body parts". Here
the markers are the 15 ground-truth joints and a wrong detection sits at another joint's true
position in the same frame.

The random numbers are drawn once per (sequence, seed) and thresholded by recall and precision
(common random numbers), so a higher recall detects a superset of the joints and a higher
precision corrects a superset of the labels: the curves of the study differ by the detector's
quality only, not by sampling noise.
"""

from __future__ import annotations

import numpy as np

from ..joints import N_JOINTS


def sample_detections(joints_gt: np.ndarray, recall: float, precision: float, seed: int) -> list[np.ndarray]:
    """Detections of every frame, sampled from the ground truth.

    Parameters
    ----------
    joints_gt : ndarray (T, 15, 3) float64, ground-truth joints, camera frame, metres, NaN where unknown
    recall : float in [0, 1], probability that a joint is detected in a frame
    precision : float in [0, 1], probability that a detection carries the right location
    seed : int, seeds the random draws (the same for every recall and precision level)

    Returns
    -------
    detections : list of T ndarray (n_t, 5) float64
        Rows (joint index, x, y, z, confidence = 1) in the format of
        :meth:`rangetrack.tracker.Tracker.step`; joints with unknown truth, and wrong detections
        whose chosen location is unknown, are left out.
    """
    joints_gt = np.asarray(joints_gt, dtype=np.float64)
    if joints_gt.ndim != 3 or joints_gt.shape[1:] != (N_JOINTS, 3):
        raise ValueError(f"joints_gt has shape {joints_gt.shape}, expected (T, {N_JOINTS}, 3)")
    if not (0.0 <= recall <= 1.0 and 0.0 <= precision <= 1.0):
        raise ValueError(f"recall {recall} and precision {precision} must lie in [0, 1]")
    t_frames = joints_gt.shape[0]
    rng = np.random.default_rng(seed)
    u_detect = rng.random((t_frames, N_JOINTS))
    u_correct = rng.random((t_frames, N_JOINTS))
    # A wrong label is one of the 14 other joints, uniformly: draw in 0..13 and skip the joint itself.
    other = rng.integers(0, N_JOINTS - 1, size=(t_frames, N_JOINTS))
    own = np.arange(N_JOINTS)[None, :]
    other = other + (other >= own)

    detected = u_detect < recall
    correct = u_correct < precision
    source = np.where(correct, own, other)
    out = []
    for t in range(t_frames):
        j = np.flatnonzero(detected[t])
        xyz = joints_gt[t, source[t, j]]
        keep = np.isfinite(joints_gt[t, j]).all(axis=1) & np.isfinite(xyz).all(axis=1)
        j, xyz = j[keep], xyz[keep]
        rows = np.empty((len(j), 5), dtype=np.float64)
        rows[:, 0] = j
        rows[:, 1:4] = xyz
        rows[:, 4] = 1.0
        out.append(rows)
    return out
