"""The segmenter on a composed scene: floor, wall, an ellipsoid person, box distractors."""

import cv2
import numpy as np
import pytest

from rangetrack.io import ArraySequence
from rangetrack.segmentation import BackgroundModel, Segmenter, mask_iou, segment_sequence

from .scene import BOX, FLOOR, PERSON, Scene, iou, person_ellipsoids, person_joints_world, walking_clip


@pytest.fixture(scope="module")
def pole_scene():
    # a thin pole: a component, but smaller than the person
    return Scene(boxes=[((1.0, 0.0, 3.4), (1.2, 1.3, 3.6))])


@pytest.fixture(scope="module")
def walking(pole_scene):
    return walking_clip(pole_scene, frames=16, seed=1)


def test_walking_person_found_floor_and_pole_excluded(pole_scene, walking):
    depth, ids, _ = walking
    seq = ArraySequence(depth_mm=depth, intrinsics=pole_scene.intrinsics)
    masks = segment_sequence(seq)
    assert masks.shape == depth.shape and masks.dtype == bool
    scores = mask_iou(masks, ids == PERSON)
    assert scores.mean() >= 0.9, scores
    # the floor is removed: no floor pixel in the mask away from the contact line under the
    # feet (where a pixel of floor noise can continue a foot)
    person = (ids == PERSON).astype(np.uint8)
    beside = np.stack([cv2.dilate(p, np.ones((3, 3), np.uint8)) for p in person]).astype(bool)
    assert not (masks & (ids == FLOOR) & ~beside).any()
    assert (masks & (ids == FLOOR)).sum() <= 0.002 * masks.sum()
    assert not (masks & (ids == BOX)).any()


def test_near_joints_excludes_a_larger_person_sized_distractor():
    # a box larger than the person, person-sized (1.9 m tall, 0.6 m wide), far from the pose
    scene = Scene(boxes=[((0.9, 0.0, 3.3), (1.5, 1.9, 3.6))])
    depth, ids, joints = walking_clip(scene, frames=6, seed=2)
    seg = Segmenter(scene.intrinsics, (scene.height, scene.width))
    for t in range(len(depth)):
        mask = seg(depth[t], near_joints=joints[max(t - 1, 0)])
        assert iou(mask, ids[t] == PERSON) >= 0.9
        assert not (mask & (ids[t] == BOX)).any()


def test_person_standing_still_from_the_first_frame(pole_scene):
    rng = np.random.default_rng(3)
    seg = Segmenter(pole_scene.intrinsics, (pole_scene.height, pole_scene.width))
    for _ in range(40):  # past the absorption time: the person must not become background
        depth, ids = pole_scene.render(person_ellipsoids(-0.3, 3.5), rng=rng)
        assert iou(seg(depth), ids == PERSON) >= 0.9


def test_given_background_separates_person_from_box_behind():
    # a box right behind the person: no depth step large enough to split them, so only the
    # background model can
    scene = Scene(boxes=[((-0.6, 0.0, 3.72), (0.6, 1.9, 4.0))])
    rng = np.random.default_rng(4)
    empty = np.stack([scene.render(rng=rng)[0] for _ in range(5)])
    seg = Segmenter(scene.intrinsics, (scene.height, scene.width), background=empty)
    depth, ids = scene.render(person_ellipsoids(0.0, 3.5), rng=rng)
    mask = seg(depth)
    assert iou(mask, ids == PERSON) >= 0.85
    assert (mask & (ids == BOX)).sum() <= 0.01 * (ids == BOX).sum()


def test_background_model_from_frames_is_median_and_spread():
    rng = np.random.default_rng(5)
    frames = rng.integers(1000, 1100, size=(7, 4, 5)).astype(np.uint16)
    frames[:5, 0, 0] = 0  # measured in fewer than half the frames: unknown
    frames[:2, 1, 1] = 0  # dropouts: ignored
    model = BackgroundModel.from_frames(frames, spread_factor=3.0)
    z = frames.astype(float) / 1000
    assert model.bg_m[0, 0] == 0
    np.testing.assert_allclose(model.bg_m[1, 1], np.median(z[2:, 1, 1]), rtol=1e-6)
    np.testing.assert_allclose(model.bg_m[2, 3], np.median(z[:, 2, 3]), rtol=1e-6)
    mad = np.median(np.abs(z[:, 2, 3] - np.median(z[:, 2, 3])))
    np.testing.assert_allclose(model.extra_thr_m[2, 3], 3.0 * 1.4826 * mad, rtol=1e-5)
    assert model.certain.all() and not model.learning


def test_all_zero_frame_gives_empty_mask_and_recovers(pole_scene, walking):
    depth, ids, _ = walking
    seg = Segmenter(pole_scene.intrinsics, (pole_scene.height, pole_scene.width))
    seg(depth[0])
    empty = seg(np.zeros_like(depth[1]))
    assert empty.shape == depth[1].shape and not empty.any()
    assert iou(seg(depth[2]), ids[2] == PERSON) >= 0.9


def test_refuses_wrong_shapes(pole_scene):
    seg = Segmenter(pole_scene.intrinsics, (pole_scene.height, pole_scene.width))
    with pytest.raises(ValueError, match=r"depth_mm has shape \(10, 10\), expected \(120, 160\)"):
        seg(np.zeros((10, 10), np.uint16))
    with pytest.raises(ValueError, match="depth_mm has dtype float32, expected uint16"):
        seg(np.zeros((120, 160), np.float32))
    with pytest.raises(ValueError, match=r"background has shape \(2, 5, 5\), expected \(K, 120, 160\)"):
        Segmenter(pole_scene.intrinsics, (120, 160), background=np.zeros((2, 5, 5), np.uint16))


def test_joints_helper_projects_onto_person(pole_scene):
    # guards the scene helper the near-joints test relies on
    from rangetrack.camera import project

    depth, ids = pole_scene.render(person_ellipsoids(0.0, 3.5), noise=0.0, dropout=0.0)
    uv = np.round(project(pole_scene.cam_from_world(person_joints_world(0.0, 3.5)), pole_scene.intrinsics)).astype(int)
    on_person = ids[uv[:, 1], uv[:, 0]] == PERSON
    assert on_person[[0, 1, 2, 9, 12]].all()


def test_segment_sequence_takes_background_frames_or_a_sequence():
    scene = Scene(boxes=[((-0.6, 0.0, 3.72), (0.6, 1.9, 4.0))])
    rng = np.random.default_rng(9)
    empty = np.stack([scene.render(rng=rng)[0] for _ in range(3)])
    depth, ids = scene.render(person_ellipsoids(0.0, 3.5), rng=rng)
    seq = ArraySequence(depth_mm=depth[None], intrinsics=scene.intrinsics)
    from_array = segment_sequence(seq, background=empty)
    from_seq = segment_sequence(seq, background=ArraySequence(depth_mm=empty, intrinsics=scene.intrinsics))
    np.testing.assert_array_equal(from_array, from_seq)
    assert iou(from_array[0], ids == PERSON) >= 0.85


@pytest.mark.parametrize("given_background", [False, True])
def test_scene_kernel_is_the_numpy_steps_bit_for_bit(pole_scene, walking, given_background):
    """:func:`_kernels.scene_pixels` (the fused per-pixel steps of ``Segmenter._analyse``) gives
    exactly the NumPy steps' arrays (``Segmenter._scene_numpy``), frame after frame of a learnt
    background (uncertain, then certain pixels), with the floor known and without one, on noisy
    depth with dropouts and mixed pixels."""
    from rangetrack.segmentation import _kernels

    depth, _, _ = walking
    background = pole_scene.render(rng=np.random.default_rng(5))[0][None] if given_background else None
    rng = np.random.default_rng(3)
    with_floor = Segmenter(pole_scene.intrinsics, depth.shape[1:], background)
    no_floor = Segmenter(pole_scene.intrinsics, depth.shape[1:], background)
    no_floor._update_floor = lambda z, valid: None  # (never a floor)
    for t, frame in enumerate(depth):
        frame = frame.copy()
        # mixed pixels and speckle: random depths between the near and far surfaces, dropouts
        pick = rng.random(frame.shape) < 0.02
        frame[pick] = rng.integers(0, 6000, int(pick.sum()), dtype=np.uint16)
        for seg in (with_floor, no_floor):
            z = frame.astype(np.float32) * np.float32(1e-3)
            valid = z > 0
            z_k, valid_k, far_k = np.empty_like(z), np.empty_like(valid), np.empty_like(z)
            assert _kernels.depth_to_metres(frame, z_k, valid_k, far_k) == valid.sum()
            assert np.array_equal(z_k, z) and np.array_equal(valid_k, valid)
            assert np.array_equal(far_k, np.where(valid, z, np.float32(1e3)))
            scene = seg._analyse(frame)  # (the kernel's arrays; the floor fitted as it would be)
            assert (seg.floor is not None) == (seg is with_floor)
            want = seg._scene_numpy(z, valid)
            got = (scene.thr, scene.candidate, None, scene.weak, scene.band, scene.edge, None)
            for name, a, b in zip(("thr", "candidate", "evidence", "weak", "band", "edge", "input"), want, got):
                if b is not None:
                    assert a.dtype == b.dtype and np.array_equal(a, b), (t, seg is with_floor, name)
            moved = np.bincount(scene.comps.labels[want[2]], minlength=scene.comps.n + 1)
            assert np.array_equal(moved / np.maximum(scene.comps.stats[:, 0], 1.0), scene.moved)
            assert np.array_equal(scene.comps.labels > 0, want[6]), t
            assert want[1].any() and want[5].any() and (want[3].any() or seg is no_floor)
            seg.frames_seen -= 1
            seg(frame)  # (the background learns)
    assert with_floor.background.certain.any()


@pytest.mark.parametrize("ratio, weight, rounds", [(1.0, 0.25, 1), (1.3, 0.25, 2), (0.7, 0.4, 1), (1.0, 0.1, 0)])
def test_fill_kernel_is_the_numpy_vote_bit_for_bit(pole_scene, ratio, weight, rounds):
    """:func:`_kernels.fill_undecided` (the undecided pixels' 3x3 vote of ``Segmenter._clean``)
    gives exactly the NumPy and OpenCV vote (``Segmenter._fill_numpy``: ``cv2.boxFilter``'s
    border), on whole images, crops (views) and images one pixel wide or high."""
    from dataclasses import replace

    from rangetrack.segmentation import SegmenterConfig, _kernels

    seg = Segmenter(pole_scene.intrinsics, (120, 160),
                    config=replace(SegmenterConfig(), fill_ratio=ratio, fill_open_weight=weight, fill_rounds=rounds))
    rng = np.random.default_rng(int(ratio * 10 + rounds))
    won = 0
    for shape in ((120, 160), (1, 9), (9, 1), (2, 2), (37, 23)):
        for p_mask in (0.1, 0.5):
            blobs = cv2.dilate((rng.random(shape) < p_mask * 0.1).astype(np.uint8), np.ones((5, 5), np.uint8))
            mask = blobs.astype(bool) & (rng.random(shape) < 0.9)
            valid = rng.random(shape) < 0.7
            edge = valid & (rng.random(shape) < 0.3)
            floor = rng.random(shape) < 0.2
            want = seg._fill_numpy(mask, valid, edge, floor)
            got = _kernels.fill_undecided(mask, valid, edge, floor, np.float32(ratio), np.float32(weight), rounds)
            assert got.dtype == bool and np.array_equal(got, want), (shape, p_mask)
            won += int((got & ~mask).sum())
            if shape[0] > 4 and shape[1] > 4:
                box = (slice(1, shape[0] - 2), slice(2, shape[1] - 1))
                want = seg._fill_numpy(mask[box], valid[box], edge[box], floor[box])
                got = _kernels.fill_undecided(mask[box], valid[box], edge[box], floor[box], np.float32(ratio),
                                              np.float32(weight), rounds)
                assert np.array_equal(got, want), (shape, "crop")
    assert (won > 0) == (rounds > 0)  # (the vote gives pixels to the mask)
