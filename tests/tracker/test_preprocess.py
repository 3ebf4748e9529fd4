"""The silhouette's low-resolution grid and its nearest-pixel transform (the numba kernel against
OpenCV, bit for bit)."""

import cv2
import numpy as np
import pytest
from scipy import ndimage

from rangetrack.tracker._dt import MAX_EXTENT, distance_labels
from rangetrack.tracker._kernels import foreground
from rangetrack.tracker.preprocess import _lowres, _nearest_inside_cv2, nearest_inside, silhouette_lowres


def _cv2_labels(src: np.ndarray) -> np.ndarray:
    return cv2.distanceTransformWithLabels(src, cv2.DIST_L2, cv2.DIST_MASK_3, labelType=cv2.DIST_LABEL_PIXEL)[1]


def _blobs(rng, shape, size, level):
    return (ndimage.uniform_filter(rng.random(shape), size) > level).astype(np.uint8)


def _structured():
    """Images whose ties and borders a transform easily gets wrong (zero = seed)."""
    out = []
    a = np.ones((9, 11), np.uint8)
    a[4, 5] = 0  # one seed: every ring of equidistant pixels is a tie
    out.append(a)
    a = np.ones((12, 15), np.uint8)
    a[[0, 0, 11, 11], [0, 14, 0, 14]] = 0  # the four corners: ties along the diagonals
    out.append(a)
    a = np.ones((10, 13), np.uint8)
    a[:, ::4] = 0  # vertical stripes: ties between neighbouring stripes
    out.append(a)
    a = np.ones((13, 10), np.uint8)
    a[::3, :] = 0  # horizontal stripes
    out.append(a)
    a = np.ones((16, 16), np.uint8)
    a[np.arange(16), np.arange(16)] = 0  # a diagonal line
    out.append(a)
    a = np.ones((20, 24), np.uint8)
    a[5:12, 6:15] = 0  # a rectangle
    a[15, 20] = 0
    out.append(a)
    out.append(np.zeros((7, 9), np.uint8))  # all seeds
    out.append(np.ones((7, 9), np.uint8))  # no seed: label 0 everywhere
    out.append(np.zeros((1, 1), np.uint8))
    out.append(np.ones((1, 5), np.uint8) - np.eye(1, 5, 3, dtype=np.uint8))  # one row
    out.append(np.ones((6, 1), np.uint8) - np.eye(6, 1, -4, dtype=np.uint8))  # one column
    return out


@pytest.mark.parametrize("src", _structured(), ids=lambda a: f"{a.shape[0]}x{a.shape[1]}")
def test_distance_labels_equal_opencv_on_structured_images(src):
    assert np.array_equal(distance_labels(src), _cv2_labels(src))


def test_distance_labels_equal_opencv_on_random_images():
    rng = np.random.default_rng(0)
    for k in range(150):
        h, w = rng.integers(1, 48, 2)
        if k % 3 == 0:
            src = (rng.random((h, w)) > rng.random()).astype(np.uint8)  # noise, any density
        elif k % 3 == 1:
            src = 1 - _blobs(rng, (h, w), int(rng.integers(1, 8)), rng.uniform(0.4, 0.6))
        else:
            src = (rng.random((h, w)) > 0.01).astype(np.uint8) * 255  # a few isolated seeds
        assert np.array_equal(distance_labels(src), _cv2_labels(src)), (k, h, w)


@pytest.mark.parametrize("margin", [None, 0, 3, 12])
def test_nearest_inside_equals_the_opencv_path(margin):
    rng = np.random.default_rng(1)
    for k in range(40):
        h, w = rng.integers(2, 60, 2)
        m = np.zeros((h, w), np.uint8)
        a, b = sorted(rng.integers(0, h, 2))
        c, d = sorted(rng.integers(0, w, 2))
        m[a:b + 1, c:d + 1] = _blobs(rng, (b + 1 - a, d + 1 - c), 3, 0.5)  # touches the border at times
        if k % 5 == 0:
            m[rng.integers(h), rng.integers(w)] = 1
        labels, table = nearest_inside(m, margin)
        want_labels, want_table = _nearest_inside_cv2(m, margin)
        assert labels.dtype == np.int32 and table.dtype == np.int32
        assert np.array_equal(labels, want_labels), k
        assert np.array_equal(table, want_table), k


@pytest.mark.parametrize("margin", [None, 4])
def test_table_points_at_silhouette_pixels(margin):
    rng = np.random.default_rng(2)
    m = _blobs(rng, (45, 37), 5, 0.55)
    assert 0 < m.sum() < m.size
    labels, table = nearest_inside(m, margin)
    assert table.shape == (m.sum() + 1, 2) and (table[0] == -1).all()
    near = table[labels]
    assert m[near[..., 0], near[..., 1]].all()
    assert (labels[m > 0] == np.arange(1, m.sum() + 1)).all()  # inside: its own label, row-major


@pytest.mark.parametrize("margin", [None, 0, 12])
def test_empty_silhouette_gives_label_zero_everywhere(margin):
    labels, table = nearest_inside(np.zeros((12, 16), np.uint8), margin)
    assert labels.shape == (12, 16) and (labels == 0).all()
    assert table.tolist() == [[-1, -1]]


def test_other_dtypes_and_layouts_are_taken_as_nonzero_silhouettes():
    rng = np.random.default_rng(3)
    m = _blobs(rng, (30, 40), 5, 0.55)
    labels, table = nearest_inside(m, 5)
    for other in (m.astype(bool), m * 255, np.asfortranarray(m), np.pad(m, 2)[2:-2, 2:-2]):
        got_labels, got_table = nearest_inside(other, 5)
        assert np.array_equal(got_labels, labels) and np.array_equal(got_table, table)


def test_boxes_too_large_for_the_kernel_fall_back_to_opencv():
    m = np.zeros((3, MAX_EXTENT), np.uint8)
    m[1, 10:20] = 1
    labels, table = nearest_inside(m, None)
    near = table[labels]
    assert m[near[..., 0], near[..., 1]].all()
    assert (near[:, :10, 1] == 10).all() and (near[:, 20:, 1] == 19).all()


@pytest.mark.parametrize("ds", [1, 2, 3, 4])
def test_silhouette_lowres_on_the_bounding_box_equals_the_whole_image(ds):
    rng = np.random.default_rng(ds)
    for k in range(60):
        h, w = int(rng.integers(5, 90)), int(rng.integers(5, 120))
        mask = np.zeros((h, w), bool)
        v0, u0 = int(rng.integers(0, h)), int(rng.integers(0, w))
        v1, u1 = int(rng.integers(v0, h + 1)), int(rng.integers(u0, w + 1))
        mask[v0:v1, u0:u1] = rng.random((v1 - v0, u1 - u0)) < 0.6  # often touching the edges
        depth = (rng.random((h, w)) > 0.2).astype(np.uint16) * 1500  # holes inside and out
        inside = np.empty((h, w), np.uint8)
        n = foreground(mask, depth, inside)[0]
        whole = _lowres(inside, depth, ds, -(-h // ds), -(-w // ds))
        assert np.array_equal(silhouette_lowres(inside, depth, ds), whole)
        if n == 0:
            assert not whole.any()
