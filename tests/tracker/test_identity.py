"""Identity rules' parts: the body signature, the motion model, the match."""

from __future__ import annotations

import numpy as np
import pytest

from rangetrack.tracker.identity import (BodySignature, IdentityConfig, MotionModel, best_match, silhouette_height_m,
                                        silhouette_width_m)


class _Absent:
    def __init__(self, heights):
        self.signature = BodySignature()
        for h in heights:
            self.signature.add(h)


def test_signature_is_the_median_height_and_matches_within_tolerance():
    a = _Absent([1.70, 1.72, 1.71, 2.5])
    assert a.signature.vector()[0] == pytest.approx(1.715) and np.isnan(a.signature.vector()[1])
    me = _Absent([1.73, 1.74]).signature
    tall, same = _Absent([1.90]), _Absent([1.70])
    assert best_match(me, [tall, same], (0.04, 0.2)) is same
    assert best_match(me, [tall], (0.04, 0.2)) is None
    assert best_match(BodySignature(), [same], (0.04, 0.2)) is None


def test_the_chest_width_tells_apart_two_people_of_one_height():
    broad, slim, me = BodySignature(), BodySignature(), BodySignature()
    for k in range(5):
        broad.add(1.80 + 0.01 * k, 0.22)
        slim.add(1.81 + 0.01 * k, 0.14)
        me.add(1.82, 0.15 + 0.005 * k)
    assert me.distance(slim) <= 1.0 < me.distance(broad)
    assert best_match(me, [_Holder(broad), _Holder(slim)]) .signature is slim
    # a width known in one of the two only: the height decides
    tall_only = BodySignature()
    tall_only.add(1.82)
    assert me.distance(tall_only) == pytest.approx(0.0)


class _Holder:
    def __init__(self, signature):
        self.signature = signature


def test_a_silhouette_much_shorter_than_the_person_is_left_out_of_the_signature():
    # enter_leave_n3_s3009 from the depth: a walker seen whole 25 frames (1.56 m), then only the
    # segmentation's piece of its upper body as it walks out at the image's side (0.74 m down to
    # 0.22 m, 26 frames): its median must stay the body's, or it comes back a stranger
    whole = [1.54 + 0.005 * (k % 5) for k in range(25)]
    pieces = list(np.linspace(0.74, 0.22, 26))
    cut = IdentityConfig().cut_height_fraction
    sig = BodySignature()
    taken = [sig.add(h, cut_fraction=cut) for h in whole + pieces]
    assert all(taken[:25]) and not any(taken[25:])
    assert sig.vector()[0] == pytest.approx(np.median(whole))
    back = BodySignature()
    for _ in range(10):
        back.add(1.63)
    assert back.distance(sig) <= 1.0  # the same person coming back (4 % taller at the re-entry)
    # without the rule the pieces make the median (what main did): a stranger
    plain = BodySignature()
    for h in whole + pieces:
        plain.add(h)
    assert plain.vector()[0] < 1.0 and back.distance(plain) > 1.0
    # a silhouette can be cut shorter, not taller: a person walking in at the side grows into it
    entering = BodySignature()
    assert all(entering.add(h, cut_fraction=cut) for h in [0.9, 1.2, 1.5, 1.6, 1.6, 1.6])


def test_chest_width_is_the_middle_run_at_the_chest():
    mask = np.zeros((120, 80), bool)
    mask[10:110, 30:50] = True  # a 20-pixel-wide body
    mask[30:50, 20:27] = True  # an arm held apart, left out
    depth = np.full(mask.shape, 3000, np.uint16)
    assert silhouette_width_m(mask, depth, 150.0) == pytest.approx(20 * 3.0 / 150.0 / 2)
    assert np.isnan(silhouette_width_m(np.zeros_like(mask), depth, 150.0))


def test_silhouette_height_refuses_a_cut_off_silhouette():
    mask = np.zeros((100, 80), bool)
    mask[10:60, 20:40] = True
    assert silhouette_height_m(mask, 3.0, 150.0) == pytest.approx(50 * 3.0 / 150.0)
    side = mask.copy()
    side[10:60, 0:20] = True  # at the left border: its height is whole
    assert silhouette_height_m(side, 3.0, 150.0) == pytest.approx(50 * 3.0 / 150.0)
    mask[0:60] = mask[10]
    assert np.isnan(silhouette_height_m(mask, 3.0, 150.0))


def test_motion_model_predicts_at_constant_velocity_and_bounds_the_speed():
    cfg = IdentityConfig(velocity_frames=4, max_speed_m_s=2.0)
    m = MotionModel(30.0, cfg)
    j = np.zeros((15, 3))
    for t in range(6):
        m.add(j + np.array([0.01 * t, 0.0, 3.0]))
    assert m.velocity_m_s() == pytest.approx([0.3, 0.0, 0.0])
    assert m.predict(30)[:, 0] == pytest.approx(0.05 + 0.3)
    fast = MotionModel(30.0, cfg)
    fast.add(j)
    fast.add(j + np.array([1.0, 0.0, 0.0]))
    assert np.linalg.norm(fast.velocity_m_s()) == pytest.approx(2.0)


def test_prediction_moves_along_the_floor_only():
    m = MotionModel(30.0, IdentityConfig(velocity_frames=4))
    j = np.zeros((15, 3))
    for t in range(5):
        m.add(j + np.array([0.01 * t, -0.02 * t, 3.0]))  # across, and (a poor fit) upwards
    up = np.array([0.0, -1.0, 0.0])
    p = m.predict(30, up)
    assert p[:, 0] == pytest.approx(0.04 + 0.3) and p[:, 1] == pytest.approx(-0.08)
    assert m.predict(30)[:, 1] == pytest.approx(-0.08 - 0.6)


def test_a_body_on_its_head_is_refused():
    from rangetrack.camera import Intrinsics  # noqa: PLC0415
    from rangetrack.joints import JOINT_INDEX as JI  # noqa: PLC0415
    from rangetrack.tracker import TrackerConfig  # noqa: PLC0415
    from rangetrack.tracker.multi import MultiTracker  # noqa: PLC0415

    mt = MultiTracker(TrackerConfig.preset("full"), Intrinsics(100.0, 100.0, 40.0, 30.0), (60, 80))
    upright = np.zeros((15, 3))
    upright[:, 2] = 3.0
    upright[JI["head"], 1] = -0.8  # (camera y points down)
    upright[[JI["left_foot"], JI["right_foot"]], 1] = 0.8
    bent = upright.copy()
    bent[JI["head"], 1] = 0.6  # bent down to the floor: the head near the feet, not below them
    flipped = upright.copy()
    flipped[:, 1] *= -1
    assert not mt._inverted(upright) and not mt._inverted(bent) and mt._inverted(flipped)
