"""Segmentation into people: separation, the kernels against NumPy references."""

from __future__ import annotations

import numpy as np
import pytest

from rangetrack.segmentation import _kernels
from rangetrack.segmentation.components import joint_votes
from rangetrack.segmentation.people import BONE_RADII_M, BONES, PeopleSegmenter, body_distance_m
from tests.people_scenes import people_scene


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max((a | b).sum(), 1))


def _best_ious(labels: np.ndarray, truth: np.ndarray) -> list[float]:
    """For each true person, the best IoU of a label with its mask."""
    out = []
    for k in range(1, int(truth.max()) + 1):
        t = truth == k
        out.append(max((_iou(labels == lab, t) for lab in range(1, int(labels.max()) + 1)), default=0.0))
    return out


def test_two_people_side_by_side_are_separated_from_depth_alone():
    seq = people_scene("side_by_side", 0, frames=30)
    seg = PeopleSegmenter(seq.intrinsics, (seq.height, seq.width))
    labels = None
    for t in range(30):
        labels = seg(seq.depth_mm[t], max_new=2)
    assert labels.dtype == np.uint8 and labels.max() == 2
    assert min(_best_ious(labels, seq.people_mask[29])) > 0.7


def test_given_foreground_is_split_into_people_and_kept_by_predictions():
    seq = people_scene("side_by_side", 0, frames=30)
    seg = PeopleSegmenter(seq.intrinsics, (seq.height, seq.width))
    fg = seq.people_mask[5] > 0
    labels = seg.split(fg, seq.depth_mm[5], (), max_new=2)
    assert labels.max() == 2
    assert min(_best_ious(labels, seq.people_mask[5])) > 0.9
    # with the people predicted (their true joints, in reverse order) no one is new and each
    # keeps its slot: slot k + 1 is predicted[k]
    pred = [seq.people_joints[5, 1], seq.people_joints[5, 0]]
    labels = seg.split(fg, seq.depth_mm[5], pred, max_new=0)
    assert _iou(labels == 1, seq.people_mask[5] == 2) > 0.9
    assert _iou(labels == 2, seq.people_mask[5] == 1) > 0.9


def test_touching_people_are_split_by_the_nearest_predicted_body():
    # two bodies' pixels made one component (a bridge of foreground at their depth between them)
    seq = people_scene("side_by_side", 0, frames=30)
    t = 5
    pm = seq.people_mask[t]
    depth = seq.depth_mm[t].copy()
    fg = pm > 0
    rows = np.flatnonzero((pm == 1).any(axis=1) & (pm == 2).any(axis=1))
    r = rows[len(rows) // 2]
    c1, c2 = np.flatnonzero(pm[r] == 1), np.flatnonzero(pm[r] == 2)
    lo, hi = (c1.max(), c2.min()) if c1.max() < c2.min() else (c2.max(), c1.min())
    z = int(np.median(depth[pm > 0]))
    depth[r - 1:r + 2, lo:hi + 1] = z
    fg[r - 1:r + 2, lo:hi + 1] = True
    seg = PeopleSegmenter(seq.intrinsics, (seq.height, seq.width))
    pred = [seq.people_joints[t, 0], seq.people_joints[t, 1]]
    labels = seg.split(fg, depth, pred, max_new=0)
    assert _iou(labels == 1, pm == 1) > 0.85 and _iou(labels == 2, pm == 2) > 0.85


def test_nearest_body_kernel_matches_numpy():
    rng = np.random.default_rng(1)
    bodies = rng.normal(scale=0.4, size=(3, 15, 3)) + np.array([0.0, 0.0, 3.0])
    bodies[1, 4] = np.nan  # an unknown joint drops its bones
    pts = rng.normal(scale=0.6, size=(500, 3)) + np.array([0.0, 0.0, 3.0])
    ref = np.argmin(np.stack([body_distance_m(pts, b) for b in bodies]), axis=0)
    got = _kernels.nearest_body(pts, np.ascontiguousarray(bodies[:, BONES[:, 0]]),
                                np.ascontiguousarray(bodies[:, BONES[:, 1]]), BONE_RADII_M)
    assert np.array_equal(got, ref)


def test_body_distance_is_distance_to_a_bone_less_its_radius():
    joints = np.full((15, 3), np.nan)
    joints[BONES[0, 0]] = (0.0, 0.0, 2.0)
    joints[BONES[0, 1]] = (0.0, 1.0, 2.0)
    d = body_distance_m(np.array([[0.5, 0.5, 2.0], [0.0, 2.0, 2.0]]), joints)
    assert d == pytest.approx([0.5 - BONE_RADII_M[0], 1.0 - BONE_RADII_M[0]])


def test_component_votes_kernel_matches_joint_votes():
    rng = np.random.default_rng(2)
    labels = rng.integers(0, 6, size=(40, 50)).astype(np.int32)
    z = rng.uniform(2.0, 3.0, size=(40, 50)).astype(np.float32)
    uv = rng.uniform(-5, 55, size=(15, 2))
    zj = rng.uniform(2.0, 3.0, size=15)
    zj[3] = np.nan
    ref = joint_votes(labels, z, uv, zj, 5, 3, 0.2)
    assert np.array_equal(_kernels.component_votes(labels, z, uv, zj, 5, 3, 0.2), ref)


def test_cleaning_each_person_on_its_box_is_the_cleaning_on_the_image():
    seq = people_scene("crossing", 1, frames=40)
    seg = PeopleSegmenter(seq.intrinsics, (seq.height, seq.width))
    added = 0
    for t in range(0, 40, 3):
        scene = seg.single._analyse(seq.depth_mm[t])
        labels = np.where(scene.candidate, seq.people_mask[t], 0).astype(np.uint8)
        expected = labels.copy()
        for k in np.unique(labels[labels > 0]):
            m = seg.single._clean(labels == k, scene.z, scene.valid, scene.edge, scene.candidate, scene.band,
                                  scene.weak)
            expected[m & (expected == 0)] = k
        assert np.array_equal(seg._clean(labels, scene), expected)
        added += int((expected != labels).sum())
    assert added > 0  # (the cleaning did add pixels)


def _figure(z_img, top_m, cx_m, z_m, rects, fx):
    """Paint rectangles (width, height, dx, dy) metres, their top centre (dx, dy) from (``cx_m``,
    ``top_m``) (y down), at depth ``z_m``."""
    h, w = z_img.shape
    for width, height, dx, dy in rects:
        y, x = top_m + dy, cx_m + dx
        r0, r1 = int(round(y * fx / z_m + h / 2)), int(round((y + height) * fx / z_m + h / 2))
        c0, c1 = int(round((x - width / 2) * fx / z_m + w / 2)), int(round((x + width / 2) * fx / z_m + w / 2))
        z_img[r0:r1, c0:c1] = z_m


#: A person 1.8 m tall facing the camera: head, neck, torso, arms held a little out (upper arms,
#: forearms), legs apart.
_PERSON = [(0.18, 0.24, 0, 0), (0.12, 0.06, 0, 0.24), (0.36, 0.7, 0, 0.3), (0.08, 0.3, -0.22, 0.32),
           (0.08, 0.3, 0.22, 0.32), (0.08, 0.35, -0.28, 0.6), (0.08, 0.35, 0.28, 0.6), (0.13, 0.8, -0.09, 1.0),
           (0.13, 0.8, 0.09, 1.0)]


def test_a_still_person_is_tall_with_a_head_furniture_is_not():
    from rangetrack.segmentation.components import PersonShape, label_components, plausible, standing_person  # noqa: PLC0415

    h, w, fx = 240, 320, 285.0
    z = np.full((h, w), 8.0, np.float32)
    _figure(z, -0.9, -1.3, 3.0, _PERSON, fx)
    # an open shelf 1.7 m tall: as wide at its top as below
    _figure(z, -0.9, 0.0, 3.0, [(0.06, 1.7, -0.4, 0), (0.06, 1.7, 0.4, 0), (0.86, 0.05, 0, 0), (0.86, 0.05, 0, 0.8)], fx)
    # the person's top 0.9 m (a head on something 0.9 m tall: nobody standing)
    _figure(z, 0.0, 1.3, 3.0, [r for r in _PERSON if r[3] < 0.9 and r[1] < 0.9 and r[3] + r[1] <= 1.0], fx)
    v, u = np.mgrid[0:h, 0:w].astype(np.float32)
    rays = np.stack([(u - w / 2) / fx, (v - h / 2) / fx, np.ones_like(u)], axis=-1)
    comps = label_components(z < 7.0, z, rays, np.array([0.0, -1.0, 0.0]), 0.0, 1.0 / fx**2)
    shape = PersonShape()
    whole = plausible(comps.stats, shape, False)
    found = standing_person(comps, whole, fx, shape, False)
    order = np.argsort(comps.stats[1:, 14]) + 1  # by the leftmost column (CMIN): person, cupboard, half
    assert comps.n == 3 and whole[order[:2]].all()
    assert list(np.flatnonzero(found)) == [order[0]]


def test_a_person_partly_hidden_behind_a_standing_one_is_found_furniture_is_not():
    from rangetrack.segmentation.components import (PersonShape, behind_person, label_components,  # noqa: PLC0415
                                                    plausible, standing_person)

    h, w, fx = 240, 320, 285.0
    z = np.full((h, w), 8.0, np.float32)
    # behind (5 m), its left side hidden by the one in front: a head and a strip of the body
    # below as narrow as the head (the head test's ratio fails), legs apart
    hidden = [(0.18, 0.24, 0, 0), (0.12, 0.06, 0, 0.24), (0.2, 0.7, 0.0, 0.3), (0.08, 0.8, -0.05, 1.0),
              (0.08, 0.8, 0.09, 1.0)]
    _figure(z, -0.9, 0.55, 5.0, hidden, fx)
    # a box 1.6 m tall behind the one in front, at its other side; the same shape as the hidden
    # one alone, away from anyone
    _figure(z, -0.9, -0.42, 4.0, [(0.3, 1.6, 0, 0)], fx)
    _figure(z, -0.9, -1.6, 5.0, hidden, fx)
    _figure(z, -0.9, 0.0, 3.0, _PERSON, fx)  # in front, drawn over them
    v, u = np.mgrid[0:h, 0:w].astype(np.float32)
    rays = np.stack([(u - w / 2) / fx, (v - h / 2) / fx, np.ones_like(u)], axis=-1)
    comps = label_components(z < 7.0, z, rays, np.array([0.0, -1.0, 0.0]), 0.0, 1.0 / fx**2, jump_base_m=0.3)
    shape = PersonShape()
    whole = plausible(comps.stats, shape, False)
    front = standing_person(comps, whole, fx, shape, False)
    by_depth = {round(float(comps.stats[c, 4]), 1): c for c in range(1, comps.n + 1)}
    assert list(np.flatnonzero(front)) == [by_depth[3.0]]
    rest = whole & ~front
    assert not standing_person(comps, rest, fx, shape, False).any()  # (no head by the ratio)
    found = behind_person(comps, rest | (~whole & (comps.stats[:, 0] > 0)), front, fx, shape, False)
    behind = [c for c in range(1, comps.n + 1) if abs(comps.stats[c, 4] - 5.0) < 0.1]
    touching = max(behind, key=lambda c: comps.stats[c, 2])  # the one at the right, behind the person
    assert len(behind) == 2 and list(np.flatnonzero(found)) == [touching]
