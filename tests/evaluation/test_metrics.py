import numpy as np
import pytest

from rangetrack.errors import InputError
from rangetrack.evaluation.metrics import (
    accuracy,
    accuracy_curve,
    evaluate,
    joint_errors,
    mean_error,
    per_frame_error,
    per_joint_accuracy,
)


def _pair():
    rng = np.random.default_rng(3)
    gt = rng.normal(size=(4, 15, 3))
    est = gt.copy()
    est[:, :, 0] += 0.05  # all within 10 cm ...
    est[0, 2, 0] += 0.2  # ... except this one (0.25 m)
    gt[1, 4] = np.nan  # unknown truth: left out
    return est, gt


def test_accuracy_counts_pairs_within_threshold_and_skips_nan_truth():
    est, gt = _pair()
    err = joint_errors(est, gt)
    assert np.isnan(err[1, 4])
    assert accuracy(err) == pytest.approx(58 / 59)
    assert mean_error(err) == pytest.approx((58 * 0.05 + 0.25) / 59)
    pj = per_joint_accuracy(err)
    assert pj["torso"] == pytest.approx(3 / 4) and pj["left_elbow"] == 1.0 and len(pj) == 15
    pf = per_frame_error(err)
    assert pf[1] == pytest.approx(0.05) and pf[0] == pytest.approx((14 * 0.05 + 0.25) / 15)


def test_missing_estimate_counts_as_wrong_and_curve_is_monotone():
    est, gt = _pair()
    est[3] = np.nan
    err = joint_errors(est, gt)
    assert accuracy(err) == pytest.approx(43 / 59)
    th, acc = accuracy_curve(err)
    assert np.all(np.diff(acc) >= 0) and acc[0] == 0.0
    summary = evaluate(est, gt)
    assert summary["frames"] == 4 and set(summary) == {"frames", "accuracy", "per_joint", "mean_error_m"}


def test_shape_mismatch_refused():
    with pytest.raises(InputError, match="expected both"):
        joint_errors(np.zeros((2, 15, 3)), np.zeros((3, 15, 3)))
