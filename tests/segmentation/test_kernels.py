"""The numba kernels against independent computations (SciPy labelling, breadth-first search, NumPy)."""

from collections import deque

import numpy as np
from scipy import ndimage

from rangetrack.segmentation import _kernels


def _same_partition(a: np.ndarray, b: np.ndarray) -> bool:
    if not np.array_equal(a > 0, b > 0):
        return False
    pairs = set(zip(a[a > 0].tolist(), b[b > 0].tolist()))
    return len(pairs) == len(np.unique(a[a > 0])) == len(np.unique(b[b > 0]))


def _bfs_labels(cand, z, base, per, per2):
    h, w = cand.shape
    labels = np.zeros((h, w), int)
    n = 0
    for r0 in range(h):
        for c0 in range(w):
            if not cand[r0, c0] or labels[r0, c0]:
                continue
            n += 1
            labels[r0, c0] = n
            queue = deque([(r0, c0)])
            while queue:
                r, c = queue.popleft()
                for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
                    if 0 <= rr < h and 0 <= cc < w and cand[rr, cc] and not labels[rr, cc]:
                        zm = min(z[r, c], z[rr, cc])
                        if abs(z[r, c] - z[rr, cc]) < base + per * zm + per2 * zm * zm:
                            labels[rr, cc] = n
                            queue.append((rr, cc))
    return labels, n


def test_labels_match_scipy_on_constant_depth():
    rng = np.random.default_rng(1)
    cand = rng.random((30, 40)) < 0.55
    z = np.full(cand.shape, 2.0, np.float32)
    labels, n = _kernels.label_depth_components(cand, z, 0.1, 0.0, 0.0)
    ref, n_ref = ndimage.label(cand)  # 4-connectivity by default
    assert n == n_ref
    assert _same_partition(labels, ref)


def test_labels_split_at_depth_jumps_like_bfs():
    rng = np.random.default_rng(2)
    cand = rng.random((25, 35)) < 0.8
    z = rng.choice([1.0, 1.05, 1.3, 2.0, 2.08], size=cand.shape).astype(np.float32)
    labels, n = _kernels.label_depth_components(cand, z, 0.06, 0.02, 0.01)
    ref, n_ref = _bfs_labels(cand, z, 0.06, 0.02, 0.01)
    assert n == n_ref
    assert _same_partition(labels, ref)
    # raster order numbering: the first candidate pixel is component 1
    assert labels.flat[np.flatnonzero(cand)[0]] == 1


def test_component_stats_match_numpy():
    rng = np.random.default_rng(3)
    labels = rng.integers(0, 4, size=(12, 16)).astype(np.int32)
    pts = rng.normal(size=(12, 16, 3)).astype(np.float32)
    pts[..., 2] += 3.0
    up = np.array([0.0, -np.cos(0.2), -np.sin(0.2)])
    z = np.ascontiguousarray(pts[..., 2])
    rays = np.ascontiguousarray(pts / pts[..., 2:3])
    stats = _kernels.component_stats(labels, 3, z, rays, up, 1.5, 1e-4)
    for k in range(1, 4):
        sel = labels == k
        p = pts[sel].astype(np.float64)
        hgt = p @ up + 1.5
        lateral = np.cross(up, [0.0, 0.0, 1.0])
        lateral /= np.linalg.norm(lateral)
        lat = p @ lateral
        np.testing.assert_allclose(stats[k, 0], sel.sum())
        np.testing.assert_allclose(stats[k, 1], (p[:, 2] ** 2).sum() * 1e-4, rtol=1e-5)
        np.testing.assert_allclose(stats[k, 2:5], p.mean(axis=0), rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(stats[k, 5:7], [hgt.min(), hgt.max()], rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(sorted(stats[k, 7:9]), sorted([lat.min(), lat.max()]), rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(stats[k, 9:11], [p[:, 2].min(), p[:, 2].max()], rtol=1e-6)
        rows, cols = np.nonzero(sel)
        np.testing.assert_allclose(stats[k, 11], cols.mean())
        np.testing.assert_array_equal(stats[k, 12:16], [rows.min(), rows.max(), cols.min(), cols.max()])


def test_background_update_cases():
    bg = np.array([[0.0, 2.0, 2.0, 2.0, 2.0]], np.float32)
    certain = np.zeros((1, 5), bool)
    still = np.zeros((1, 5), np.int32)
    z = np.array([[1.5, 3.0, 2.02, 1.0, 3.0]], np.float32)
    frozen = np.array([[True, False, False, False, True]])
    near = np.zeros((1, 5), bool)
    thr = np.full((1, 5), 0.1, np.float32)
    _kernels.update_background(bg, certain, still, z, frozen, near, thr, 0.5, 2)
    # unknown -> first reference even when frozen; revealed farther -> certain; noise band ->
    # averaged; in front -> untouched; frozen and known -> untouched
    np.testing.assert_allclose(bg, [[1.5, 3.0, 2.01, 2.0, 2.0]], rtol=1e-6)
    assert certain.tolist() == [[False, True, False, False, False]]
    assert still[0, 2] == 1
    near_copy = near.copy()
    near_copy[0, 2] = True
    bg2, certain2, still2 = bg.copy(), certain.copy(), still.copy()
    for _ in range(2):
        _kernels.update_background(bg, certain, still, z, frozen, near, thr, 0.5, 2)
        _kernels.update_background(bg2, certain2, still2, z, frozen, near_copy, thr, 0.5, 2)
    assert certain[0, 2]  # stayed unchanged away from the person long enough
    assert not certain2[0, 2]  # ... but not next to it
    assert not certain[0, 3]


def test_lut_labels_is_numpys_gather():
    rng = np.random.default_rng(4)
    labels = rng.integers(0, 9, (30, 40)).astype(np.int32)
    for lut in (rng.integers(0, 4, 9).astype(np.uint8), rng.random(9) < 0.5):
        got = _kernels.lut_labels(labels, lut)
        assert got.dtype == lut.dtype and np.array_equal(got, lut[labels])
        crop = labels[3:20, 5:31]  # (a view, not contiguous)
        assert np.array_equal(_kernels.lut_labels(crop, lut), lut[crop])
