"""Surfaces in front of the person: a desk's edge cuts the outline, a floor under the feet does not."""

import numpy as np
import pytest

from rangetrack.camera import Intrinsics
from rangetrack.tracker.occlusion import front_occluder

K = Intrinsics(290.0, 290.0, 159.5, 119.5)


def _person(depth_person_mm=1500):
    mask = np.zeros((240, 320), bool)
    mask[30:160, 110:210] = True  # a trunk and a head, cut below at row 160
    depth = np.full((240, 320), 3500, np.uint16)  # a wall behind
    depth[mask] = depth_person_mm
    return mask, depth


def test_a_desk_in_front_cuts_the_outline():
    mask, depth = _person()
    depth[160:, 60:260] = 1250  # a desk's top, 25 cm nearer, from the outline down
    mask[160, 140:150] = True  # the mask's border spills a pixel onto the desk
    depth[161:163, 120:130] = 0  # and some pixels read nothing
    occ = front_occluder(depth, mask, K.fx)
    assert occ is not None
    assert occ[200, 100] and occ[165, 250] and not occ[100, 150] and not occ[10, 10]
    assert not occ[mask].any()


def test_a_floor_under_the_feet_or_a_hand_on_a_table_does_not():
    mask, depth = _person()
    # a floor continuing from the outline, getting nearer row by row (2 cm a row)
    rows = np.arange(160, 240)
    depth[160:, :] = (1500 - 20 * (rows - 159))[:, None]
    assert front_occluder(depth, mask, K.fx) is None
    mask, depth = _person()
    depth[160:, 150:165] = 1250  # nearer, but only under a 15-pixel stretch: 8 cm
    assert front_occluder(depth, mask, K.fx) is None
    mask, depth = _person()
    mask[30:240] = mask[30:240] | (np.arange(320) >= 110) & (np.arange(320) < 210)  # cut by the image's edge
    depth[mask] = 1500
    assert front_occluder(depth, mask, K.fx) is None


def _pose_cut_at_the_waist():
    """A model pose (17, 3) of a person 1.2 m away, the knees and feet below the image."""
    from rangetrack.body.model import JI  # noqa: PLC0415

    x = np.zeros((17, 3))
    x[:, 2] = 1.2
    for name, (px, py) in {"head": (0, -0.45), "neck": (0, -0.3), "torso": (0, -0.1),
                           "left_shoulder": (0.18, -0.28), "right_shoulder": (-0.18, -0.28),
                           "left_elbow": (0.22, 0.0), "right_elbow": (-0.22, 0.0),
                           "left_hand": (0.2, 0.2), "right_hand": (-0.2, 0.2),
                           "left_hip": (0.1, 0.2), "right_hip": (-0.1, 0.2),
                           "left_knee": (0.1, 0.62), "right_knee": (-0.1, 0.62),
                           "left_foot": (0.1, 1.0), "right_foot": (-0.1, 1.0),
                           "left_toe": (0.1, 1.05), "right_toe": (-0.1, 1.05)}.items():  # fmt: skip
        x[JI[name], :2] = px, py
    return x, JI


def test_a_knee_beyond_the_edge_the_body_reaches_is_hidden():
    from rangetrack.tracker.occlusion import LEG_CHAINS, HiddenLimbs  # noqa: PLC0415

    x, JI = _pose_cut_at_the_waist()
    inside = np.zeros((240, 320), np.uint8)
    inside[30:, 110:210] = 1  # the foreground reaches the image's lower edge
    legs = HiddenLimbs(K, LEG_CHAINS)
    # the hips in view, both knees beyond the lower edge (chains: hips, then knees)
    assert legs.hidden(x, inside, None) == [False, False, True, True]
    # the hips 0.22 m above the edge: the thighs are seen (a walker's knees leaving the image), not blind
    assert legs.blind_legs(x, inside, None) == [False, False]
    x[JI["left_hip"], 1] = x[JI["right_hip"], 1] = 0.4  # the hips 10 cm above the edge: cut off at the hips
    assert legs.blind_legs(x, inside, None) == [True, True]
    inside[200:] = 0  # the person's foreground ends above the edge (stepped back): nothing beyond it
    assert legs.hidden(x, inside, None) == [False] * 4 and legs.blind_legs(x, inside, None) == [False, False]
    # a knee inside the image: hidden only behind a surface in front (a desk)
    x[JI["left_knee"]] = (0.1, 0.3, 1.0)
    occluder = np.zeros((240, 320), np.uint8)
    assert legs.hidden(x, inside, occluder)[2] is False
    occluder[150:, :] = 1
    assert legs.hidden(x, inside, occluder)[2] is True


def test_a_blind_capsule_takes_no_points_and_pushes_nothing():
    from rangetrack.body import default_body_model  # noqa: PLC0415
    from rangetrack.tracker import _kernels as Kn  # noqa: PLC0415
    from rangetrack.tracker.occlusion import blinded  # noqa: PLC0415

    body = default_body_model()
    x = body.ref_joints.copy()
    x[:, 2] += 2.0
    a, b = body.endpoints(x)
    thigh = body.cap_names.index("left_thigh")
    pts = np.ascontiguousarray(0.5 * (a[thigh] + b[thigh]) + np.array([[0.0, 0.0, -0.075], [0.0, 0.02, -0.07]]))
    n = len(pts)
    cap, t, sdf = np.empty(n, np.int64), np.empty(n), np.empty(n)
    radii = body.cap_r.copy()
    Kn.correspond(pts, a, b, radii, 0.1, 0.0, cap, t, sdf)
    assert (cap == thigh).all()  # points on the thigh's surface are the thigh's
    blind = blinded(radii, np.array([thigh]))
    assert blind[thigh] < 0 and (np.delete(blind, thigh) == np.delete(radii, thigh)).all()
    Kn.correspond(pts, a, b, blind, 1.0, 0.0, cap, t, sdf)
    assert (cap != thigh).all()  # blind: the nearest other capsule takes them (or none)


def test_upper_body_mode_and_hidden_legs_keep_the_knees_out_of_view():
    from rangetrack.synth.closerange import make_close_sequence  # noqa: PLC0415
    from rangetrack.joints import JOINT_INDEX, JOINT_INFERRED  # noqa: PLC0415
    from rangetrack.tracker import TrackerConfig, track_sequence  # noqa: PLC0415

    seq = make_close_sequence("desk_work", "desk", "waist", frames=25, seed=11, resolution=(160, 120))
    knees = [JOINT_INDEX["left_knee"], JOINT_INDEX["right_knee"]]
    assert not seq.extras["joint_in_view"][:, knees].any()
    k = seq.intrinsics
    for changes in ({}, {"upper_body": True}):
        track = track_sequence(seq, TrackerConfig.preset("full").with_(**changes))
        j = track.joints[:, knees]
        v = k.fy * j[..., 1] / j[..., 2] + k.cy
        u = k.fx * j[..., 0] / j[..., 2] + k.cx
        inside = (u >= 0) & (u < seq.width) & (v >= 0) & (v < seq.height)
        assert inside.mean() < 0.2, changes  # the knees stay beyond the image's edge (or nearly)
        if changes:
            legs = knees + [JOINT_INDEX["left_foot"], JOINT_INDEX["right_foot"]]
            assert (track.joint_state[:, legs] == JOINT_INFERRED).all()
            assert (track.joint_confidence[:, legs] == 0).all()


def test_neutral_legs_hang_from_the_hips_of_a_leaning_trunk():
    from rangetrack.body import default_body_model
    from rangetrack.body.model import JI
    from rangetrack.tracker.occlusion import LEG_BONES, neutral_legs

    ref = default_body_model().ref_joints
    # the reference leaned back by 30 degrees about the left-right axis, shifted; legs folded up
    a = np.deg2rad(30.0)
    rot = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(a), -np.sin(a)], [0.0, np.sin(a), np.cos(a)]])
    x = ref @ rot.T + np.array([0.1, -0.2, 2.0])
    folded = x.copy()
    for side in ("left", "right"):
        hip, knee, foot, toe = (JI[f"{side}_{n}"] for n in ("hip", "knee", "foot", "toe"))
        folded[[knee, foot, toe]] = folded[hip] + (folded[hip] - x[[knee, foot, toe]]) * 0.9
    out = neutral_legs(folded, ref)
    legs = [c for _, c in LEG_BONES]
    trunk = [j for j in range(len(ref)) if j not in legs]
    np.testing.assert_array_equal(out[trunk], folded[trunk])  # the trunk and the arms untouched
    for parent, child in LEG_BONES:  # each bone keeps its length, along the leaned reference's
        length = np.linalg.norm(folded[child] - folded[parent])
        assert np.linalg.norm(out[child] - out[parent]) == pytest.approx(length)
        want = (x[child] - x[parent]) / np.linalg.norm(x[child] - x[parent])
        np.testing.assert_allclose((out[child] - out[parent]) / length, want, atol=1e-9)
