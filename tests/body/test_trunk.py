import numpy as np

from rangetrack.body import default_body_model, reset_pose
from rangetrack.body.model import JI, TRUNK_JOINTS, rigid_trunk


def _turned(x, deg, about):
    a = np.radians(deg)
    rot = np.array([[np.cos(a), 0.0, np.sin(a)], [0.0, 1.0, 0.0], [-np.sin(a), 0.0, np.cos(a)]])
    return (x - about) @ rot.T + about


def test_a_reference_trunk_anywhere_is_left_as_it_is():
    body = default_body_model()
    x = _turned(reset_pose(body, np.array([0.3, -0.1, 3.0]), 1.1), 35.0, np.array([0.3, -0.1, 3.0]))
    out, rms = rigid_trunk(x, body.ref_joints * 1.1)
    assert rms < 1e-9
    assert np.allclose(out, x, atol=1e-9)


def test_a_squeezed_shoulder_is_put_back_and_its_arm_follows():
    body = default_body_model()
    x = reset_pose(body, np.array([0.0, 0.0, 3.0]), 1.0)
    ls, le, lh = JI["left_shoulder"], JI["left_elbow"], JI["left_hand"]
    bad = x.copy()
    inward = -np.sign(x[ls, 0] - x[JI["right_shoulder"], 0])  # along camera x, towards the other shoulder
    drop = 0.12 * np.array([0.6 * inward, 1.0, 0.0])  # camera y points down
    bad[[ls, le, lh]] += drop  # the shoulder pushed down and in, its arm with it
    out, rms = rigid_trunk(bad, body.ref_joints)
    assert rms > 0.03
    # the trunk's shape is the reference's again (the other trunk joints barely move)
    assert np.linalg.norm(out[ls] - x[ls]) < 0.35 * np.linalg.norm(drop)
    for i in TRUNK_JOINTS:
        for j in TRUNK_JOINTS:
            assert np.isclose(np.linalg.norm(out[i] - out[j]), np.linalg.norm(x[i] - x[j]))
    # limbs move rigidly with their roots: their link lengths and directions are kept
    for a, b in ((ls, le), (le, lh), (JI["left_hip"], JI["left_knee"]), (JI["neck"], JI["head"])):
        assert np.allclose(out[b] - out[a], bad[b] - bad[a])
