import numpy as np
import pytest

from rangetrack.body.model import body_frame
from rangetrack.evaluation.joint_bias import (CLASSES, along_bone, bias_table, body_axes, body_frame_errors,
                                              frame_classes)
from rangetrack.joints import JOINT_INDEX as JI
from rangetrack.joints import N_JOINTS


def _truth(n=40, seed=0):
    """A standing skeleton (camera frame: x the subject's left, y down, z away), turned about the
    vertical by a different yaw each frame and moved a little."""
    from rangetrack.body.model import default_body_model

    ref = default_body_model().ref_joints[:N_JOINTS]
    rng = np.random.default_rng(seed)
    out = []
    for yaw in np.linspace(0, 2 * np.pi, n, endpoint=False):
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        out.append(ref @ rot.T + np.array([0, 0, 2.5]) + 0.05 * rng.normal(size=3))
    return np.array(out)


def test_body_axes_match_body_frame():
    gt = _truth()
    axes = body_axes(gt)
    for t in range(0, len(gt), 7):
        np.testing.assert_allclose(axes[t], body_frame(gt[t]), atol=1e-12)


def test_a_constant_offset_in_the_body_frame_is_found_as_the_bias():
    gt = _truth()
    axes = body_axes(gt)
    offset = np.zeros((N_JOINTS, 3))
    offset[JI["left_hip"]] = [0.03, -0.02, 0.01]  # out (left), down, forward
    offset[JI["right_hip"]] = [-0.03, -0.02, 0.01]  # out (right), down, forward
    est = gt + np.einsum("jd,tdk->tjk", offset, axes)  # body axes -> camera frame
    table = bias_table([("a", est, gt)])
    for name in ("left_hip", "right_hip"):
        np.testing.assert_allclose(table["joints"][name]["bias_cm"], [3.0, -2.0, 1.0], atol=1e-6)
        assert table["joints"][name]["scatter_cm"] < 1e-6
    np.testing.assert_allclose(table["joints"]["head"]["bias_cm"], [0, 0, 0], atol=1e-9)
    e = body_frame_errors(est, gt)
    np.testing.assert_allclose(e[:, JI["right_hip"]], np.tile([0.03, -0.02, 0.01], (len(gt), 1)), atol=1e-12)
    assert table["classes"]["ok"] == 1.0


def test_scatter_about_the_bias_and_the_unbiased_accuracy():
    gt = _truth(200)
    rng = np.random.default_rng(1)
    est = gt.copy()
    est[:, JI["torso"]] += 0.12 * body_axes(gt)[:, 2]  # 12 cm forward: always wrong
    est[:, JI["head"]] += rng.normal(scale=0.02, size=(len(gt), 3))
    table = bias_table([("a", est, gt)])
    t = table["joints"]["torso"]
    assert t["accuracy"] == 0.0 and t["accuracy_unbiased"] == 1.0
    np.testing.assert_allclose(t["bias_cm"], [0, 0, 12.0], atol=1e-6)
    h = table["joints"]["head"]
    assert 2.5 < h["scatter_cm"] < 4.5  # sqrt(3) x 2 cm
    assert h["bias_norm_cm"] < 1.0


def test_along_bone_is_positive_for_a_bone_too_long():
    gt = _truth()
    est = gt.copy()
    d = gt[:, JI["left_elbow"]] - gt[:, JI["left_shoulder"]]
    est[:, JI["left_elbow"]] += 0.05 * d / np.linalg.norm(d, axis=-1, keepdims=True)
    np.testing.assert_allclose(along_bone(est, gt)[:, JI["left_elbow"]], 0.05, atol=1e-12)
    np.testing.assert_allclose(along_bone(est, gt)[:, JI["right_elbow"]], 0.0, atol=1e-12)


def test_frame_classes():
    gt = _truth(4)
    est = gt.copy()
    # frame 1: the legs mirrored
    for p in ("hip", "knee", "foot"):
        est[1, [JI[f"left_{p}"], JI[f"right_{p}"]]] = gt[1, [JI[f"right_{p}"], JI[f"left_{p}"]]]
    est[1] += 0.0
    # the mirror matters only when the legs are far apart: spread them
    gt[1, [JI["left_knee"], JI["left_foot"]]] += [0.3, 0, 0]
    est[1, [JI["right_knee"], JI["right_foot"]]] += [0.3, 0, 0]
    est[2] += [0.5, 0, 0]  # frame 2 somewhere else
    est[3, JI["head"]] = np.nan  # frame 3 lost
    cls = frame_classes(est, gt)
    assert [CLASSES[c] for c in cls] == ["ok", "mirrored", "failed", "lost"]
    table = bias_table([("a", est, gt)])
    assert table["classes"] == pytest.approx({"ok": 0.25, "mirrored": 0.25, "failed": 0.25, "lost": 0.25})
    assert sum(table["miss_share"].values()) == pytest.approx(1.0)
    assert table["miss_share"]["ok"] == 0.0
