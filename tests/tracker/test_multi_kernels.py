"""The multi-person tracker's kernels against their NumPy definitions."""

import cv2
import numpy as np
import pytest

from rangetrack.tracker._multi_kernels import masked_median_mm, occluder_pixels


@pytest.mark.parametrize("seed", range(6))
def test_masked_median_is_numpys(seed):
    rng = np.random.default_rng(seed)
    depth = rng.integers(0, [800, 3000, 65535, 2, 5000, 7000][seed], (40, 50)).astype(np.uint16)
    depth[rng.random(depth.shape) < 0.2] = 0  # (unmeasured pixels are left out)
    for p in (0.0, 0.001, 0.01, 0.3, 1.0):
        mask = rng.random(depth.shape) < p
        d = depth[mask]
        d = d[d > 0]
        got = masked_median_mm(depth, mask)
        if len(d):
            assert got == float(np.median(d)), (p, len(d))  # (bit for bit: odd and even counts)
        else:
            assert np.isnan(got)


def test_masked_median_even_and_odd_counts():
    depth = np.array([[1000, 1002, 0, 1003]], np.uint16)
    assert masked_median_mm(depth, np.array([[True, True, True, False]])) == 1001.0
    assert masked_median_mm(depth, np.array([[True, True, True, True]])) == 1002.0
    assert np.isnan(masked_median_mm(depth, np.array([[False, False, True, False]])))


@pytest.mark.parametrize("top", [0, 1, 1500, 2999, 65535])
def test_occluder_pixels_is_the_numpy_masks(top):
    rng = np.random.default_rng(top)
    depth = rng.integers(0, 4000, (30, 40)).astype(np.uint16)
    labels = rng.integers(0, 4, (30, 40)).astype(np.uint8)
    for own in (1, 2, 3):
        want = (depth >= 1) & (depth <= top) & (labels != 0) & (labels != own)
        got = occluder_pixels(depth, labels, own, top)
        assert got.dtype == bool and np.array_equal(got, want)
        if top >= 1:
            assert np.array_equal(got, cv2.inRange(depth, 1, top).view(bool) & (labels != 0) & (labels != own))
