"""The body placed on target joints."""

from __future__ import annotations

import numpy as np
import pytest

from rangetrack.body import default_body_model
from rangetrack.body.fit import lengthwise_links, pose_from_joints, scale_from_joints
from rangetrack.body.model import JI, RESET_ROTATIONS
from rangetrack.joints import N_JOINTS


def _rotation(rng) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


@pytest.mark.parametrize("seed", range(4))
def test_a_rigidly_moved_reference_is_recovered(seed):
    model = default_body_model()
    rng = np.random.default_rng(seed)
    rot = _rotation(rng)
    truth = model.ref_joints * 1.1 @ rot.T + rng.normal(size=3) + [0.0, 0.0, 3.0]
    x = pose_from_joints(model, truth[:N_JOINTS], 1.1)
    assert np.allclose(x, truth, atol=1e-9)


def test_upside_down_reference_recovered():
    model = default_body_model()
    truth = model.ref_joints @ RESET_ROTATIONS[1].T + [0.0, 0.0, 2.5]
    x = pose_from_joints(model, truth[:N_JOINTS], 1.0)
    assert x[JI["head"], 1] > x[JI["left_foot"], 1]  # camera y down: the head is below the feet
    assert np.allclose(x, truth, atol=1e-9)


def test_bones_point_at_their_targets_with_reference_lengths():
    model = default_body_model()
    truth = model.ref_joints.copy()
    le, lh, ls = JI["left_elbow"], JI["left_hand"], JI["left_shoulder"]
    truth[le] = truth[ls] + [0.0, -0.4, 0.0]  # the arm raised (camera y down), 0.4 m: too long
    truth[lh] = truth[le] + [0.0, -0.3, 0.0]
    x = pose_from_joints(model, truth[:N_JOINTS], 1.0)
    up = (x[le] - x[ls]) / np.linalg.norm(x[le] - x[ls])
    assert up == pytest.approx([0.0, -1.0, 0.0], abs=1e-9)
    assert np.linalg.norm(x[le] - x[ls]) == pytest.approx(np.linalg.norm(model.ref_joints[le] - model.ref_joints[ls]))
    assert x[lh, 1] < x[le, 1]


def test_a_joint_without_target_keeps_the_bend_of_its_bone_above():
    model = default_body_model()
    targets = model.ref_joints[:N_JOINTS].copy()
    targets[JI["left_hand"]] = np.nan  # the hand hidden: it follows its forearm's reference bend
    x = pose_from_joints(model, targets, 1.0)
    assert np.allclose(x[JI["left_hand"]], model.ref_joints[JI["left_hand"]], atol=1e-9)
    # the legs below the image: no targets for knees and feet, the legs hang from the hips
    targets = model.ref_joints[:N_JOINTS].copy()
    for n in ("left_knee", "left_foot", "right_knee", "right_foot"):
        targets[JI[n]] = np.nan
    x = pose_from_joints(model, targets, 1.0)
    assert np.allclose(x, model.ref_joints, atol=1e-9)


def test_too_few_trunk_targets_give_none():
    model = default_body_model()
    targets = np.full((N_JOINTS, 3), np.nan)
    targets[JI["neck"]] = 0.0
    targets[JI["left_hand"]] = 1.0
    assert pose_from_joints(model, targets, 1.0) is None


def test_scale_from_joints_of_a_scaled_reference():
    model = default_body_model()
    targets = model.ref_joints[:N_JOINTS] * 1.15
    targets[JI["left_hand"]] += 0.5  # one wrong detection does not move the median
    assert scale_from_joints(model, targets) == pytest.approx(1.15)
    targets[3:] = np.nan
    assert scale_from_joints(model, targets) is None  # head, neck, torso: too few links


def test_scale_from_joints_along_the_body_ignores_sides_put_together():
    # seen side-on, a detector that cannot tell left from right puts both shoulders (and both
    # hips, elbows, hands ...) about the same place: the widths shrink, the limbs do not
    model = default_body_model()
    targets = model.ref_joints[:N_JOINTS] * 1.15
    for part in ("shoulder", "elbow", "hand", "hip", "knee", "foot"):
        a, b = JI[f"left_{part}"], JI[f"right_{part}"]
        targets[[a, b], 0] = 0.5 * (targets[a, 0] + targets[b, 0])  # seen side-on: the sides one behind the other
    h_all = scale_from_joints(model, targets)
    h_along = scale_from_joints(model, targets, lengthwise=True)
    assert h_all < 1.1  # the widths and the trunk's diagonals pull the median down
    assert abs(h_along - 1.15) < 0.02, (h_all, h_along)
    assert lengthwise_links(model)[[JI["head"] in link and JI["neck"] in link for link in model.links]].all()
    assert not lengthwise_links(model)[[set(link) == {JI["left_hip"], JI["right_hip"]} for link in model.links]].any()
