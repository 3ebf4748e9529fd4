"""RANSAC floor fit on synthetic point sets with a known plane."""

import numpy as np

from rangetrack.segmentation import fit_floor_plane


def _floor_scene(rng, tilt=np.radians(15), height=1.1, n_floor=1500, n_other=1500):
    up = np.array([0.0, -np.cos(tilt), -np.sin(tilt)])  # camera pitched down: floor normal tilts to -z
    # points on the plane up . p + height = 0, in front of the camera
    a = np.cross(up, [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(up, a)
    base = -height * up
    s, t = rng.uniform(-3, 3, n_floor), rng.uniform(-3, 3, n_floor)
    floor = base + s[:, None] * a + t[:, None] * b
    floor += rng.normal(scale=0.005, size=floor.shape)
    floor = floor[floor[:, 2] > 0.5]
    wall = np.stack([rng.uniform(-3, 3, n_other), rng.uniform(-1.5, 1.0, n_other), np.full(n_other, 5.0)], 1)
    clutter = rng.uniform([-1, -1, 1], [1, 1, 4], size=(300, 3))
    return np.vstack([floor, wall, clutter]), up, height


def test_recovers_tilted_floor_among_wall_and_clutter():
    rng = np.random.default_rng(4)
    pts, up, height = _floor_scene(rng)
    plane = fit_floor_plane(pts, rng)
    assert plane is not None
    assert np.degrees(np.arccos(np.clip(plane.normal @ up, -1, 1))) < 1.0
    assert abs(plane.offset - height) < 0.01
    np.testing.assert_allclose(np.linalg.norm(plane.normal), 1.0)
    # the camera is at the floor's height above it; the floor's own points at about zero
    np.testing.assert_allclose(plane.height_m(np.zeros(3)), plane.offset)
    assert np.median(np.abs(plane.height_m(pts[: len(pts) - 1800]))) < 0.01


def test_floor_in_the_bottom_rows_only_is_found_from_seeds():
    # a floor of 8 % of the points: random triplets almost never all lie on it
    rng = np.random.default_rng(7)
    pts, up, height = _floor_scene(rng, n_floor=300, n_other=3400)
    seeds = np.abs(pts @ up + height) < 0.02  # as the bottom rows of an image: mostly floor
    seeds[rng.random(len(pts)) < 0.02] = True
    plane = fit_floor_plane(pts, rng, iterations=32, min_inlier_fraction=0.03, seed_mask=seeds)
    assert plane is not None
    assert np.degrees(np.arccos(np.clip(plane.normal @ up, -1, 1))) < 2.0


def test_no_floor_in_view_gives_none():
    rng = np.random.default_rng(5)
    wall = np.stack([rng.uniform(-2, 2, 2000), rng.uniform(-1.5, 1.5, 2000), np.full(2000, 4.0)], 1)
    assert fit_floor_plane(wall, rng) is None


def test_prior_is_kept_when_the_floor_is_hidden():
    rng = np.random.default_rng(6)
    pts, up, height = _floor_scene(rng)
    plane = fit_floor_plane(pts, rng)
    # a refit on few floor points and much clutter still keeps a floor at least as good
    few = np.vstack([pts[:200], rng.uniform([-1, -1, 1], [1, 1, 4], size=(1000, 3))])
    refit = fit_floor_plane(few, rng, iterations=8, min_inlier_fraction=0.01, prior=plane)
    assert refit is not None
    assert np.degrees(np.arccos(np.clip(refit.normal @ up, -1, 1))) < 2.0
