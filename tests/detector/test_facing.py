"""The facing estimate: its classes, pooling, the detections' left and right it orients."""

import numpy as np
import pytest

from rangetrack.camera import Intrinsics
from rangetrack.detector import Detector
from rangetrack.detector.facing import (CLASS_NAMES, N_YAW, anchor_pixels, detections_lateral, facing_class,
                                        lateral_axis, oriented_detections, pool_facing, swap_detections)
from rangetrack.detector.forest import Forest
from rangetrack.detector.model import DetectorModel
from rangetrack.errors import InputError
from rangetrack.joints import JOINT_INDEX as J
from rangetrack.joints import JOINT_NAMES

from ._tiny import tiny_model


def _standing(facing_camera: bool = True, inverted: bool = False, z: float = 3.0) -> np.ndarray:
    """Joints (15, 3) of a person 3 m in front of the camera (camera frame, y down)."""
    j = np.zeros((15, 3))
    side = 1.0 if facing_camera else -1.0  # facing the camera, the subject's left is on the image's right
    up = -1.0 if not inverted else 1.0
    if inverted:
        side = -side  # upside down and facing the camera, the left is on the image's left
    for name, (x, y) in {"head": (0, 0.75), "neck": (0, 0.55), "torso": (0, 0.25), "left_shoulder": (0.2, 0.5),
                         "right_shoulder": (-0.2, 0.5), "left_hip": (0.12, 0.0), "right_hip": (-0.12, 0.0),
                         "left_elbow": (0.25, 0.25), "right_elbow": (-0.25, 0.25), "left_hand": (0.25, 0.0),
                         "right_hand": (-0.25, 0.0), "left_knee": (0.12, -0.45), "right_knee": (-0.12, -0.45),
                         "left_foot": (0.12, -0.85), "right_foot": (-0.12, -0.85)}.items():  # fmt: skip
        j[J[name]] = (side * x, up * y, z)
    return j


def test_facing_class_tells_facing_turned_and_inverted():
    a, b, c = facing_class(_standing()), facing_class(_standing(False)), facing_class(_standing(inverted=True))
    assert a < N_YAW and b < N_YAW and c >= N_YAW
    assert (b - a) % N_YAW == N_YAW // 2  # turned round: the lateral axis half a turn about
    assert CLASS_NAMES[c].startswith("inverted")
    lying = _standing()
    lying[:, [1, 2]] = lying[:, [2, 1]]  # the spine along the camera's z
    assert facing_class(lying) == -1


def test_pooled_estimate_points_the_lateral_axis_and_agrees():
    j = _standing()
    p = np.zeros((5, len(CLASS_NAMES)), np.float32)
    p[:, facing_class(j)] = 1.0
    f = pool_facing(p, np.ones(5), j[J["torso"]])
    truth = lateral_axis(j)
    assert f.lateral @ truth / np.linalg.norm(truth) > np.cos(np.radians(16))  # within the bin
    assert f.confidence == pytest.approx(1.0)
    assert f.inverted == 0.0
    assert f.agreement(truth) == pytest.approx(1.0) and f.agreement(-truth) == pytest.approx(0.0)
    flat = pool_facing(np.full((3, len(CLASS_NAMES)), 1.0 / len(CLASS_NAMES), np.float32), np.ones(3), j[J["torso"]])
    assert flat.confidence < 1e-6


def _rows(j: np.ndarray) -> np.ndarray:
    return np.array([[k, *j[k], 0.9] for k in range(15)])


def test_detections_are_exchanged_only_against_a_confident_estimate():
    j = _standing()
    det = _rows(j)
    np.testing.assert_allclose(detections_lateral(det), lateral_axis(j))
    swapped = swap_detections(det)
    assert (np.diff(swapped[:, 0]) >= 0).all()
    np.testing.assert_allclose(swapped[J["left_hand"], 1:4], j[J["right_hand"]])
    np.testing.assert_allclose(swapped[J["head"], 1:4], j[J["head"]])
    p = np.zeros((1, len(CLASS_NAMES)), np.float32)
    p[0, facing_class(_standing(False))] = 1.0  # the estimate: turned away
    turned = pool_facing(p, np.ones(1), j[J["torso"]])
    out, exchanged = oriented_detections(det, turned, 0.5)
    assert exchanged and np.array_equal(out, swapped)
    out, exchanged = oriented_detections(det, turned._replace(confidence=0.2), 0.5)
    assert not exchanged and out is det
    p[0] = 0.0
    p[0, facing_class(j)] = 1.0
    assert not oriented_detections(det, pool_facing(p, np.ones(1), j[J["torso"]]), 0.5)[1]


def test_anchors_lie_at_the_centre():
    rows, cols = np.mgrid[0:100, 40:60]
    px = np.stack([rows.ravel(), cols.ravel()], axis=1)
    a = anchor_pixels(px, np.full(len(px), 2.0), 100.0, radius_m=0.1)  # 5 px
    assert len(a) >= 6 and (np.abs(a - [49.5, 49.5]).max(axis=0) <= 5).all()
    assert len(anchor_pixels(px[:3], np.full(3, 2.0), 100.0)) == 3


def _facing_model(cls: int) -> DetectorModel:
    """A facing model of one leaf: every anchor votes for class ``cls``."""
    probs = np.zeros((1, len(CLASS_NAMES)), np.float32)
    probs[0, cls] = 1.0
    forest = Forest(roots=np.array([0], np.int32), offsets=np.zeros((1, 4), np.float32),
                    thresholds=np.zeros(1, np.float32), left=np.array([-1], np.int32), right=np.array([-1], np.int32),
                    leaf_probs=probs, vote_joint=np.full((1, 1), -1, np.int8), vote_offset=np.zeros((1, 1, 3), np.float32),
                    vote_weight=np.zeros((1, 1), np.float32))  # fmt: skip
    return DetectorModel(forest=forest, part_names=CLASS_NAMES, joint_names=JOINT_NAMES, fx_ref=292.5, background=10.0,
                         vote_lengths=np.full(15, 0.25), bandwidth=0.1, confidence_scale=0.02, meta={"kind": "facing"})  # fmt: skip


def test_detector_runs_the_facing_model_and_refuses_a_part_model_as_one():
    k = Intrinsics(146.25, 146.25, 79.5, 59.5)
    depth = np.zeros((120, 160), np.uint16)
    mask = np.zeros((120, 160), bool)
    depth[30:90, 60:100] = 2000
    mask[30:90, 60:100] = True
    det = Detector(tiny_model(), k, target_pixels=500, facing=_facing_model(facing_class(_standing(False))))
    det.detect(depth, mask)
    assert det.facing is not None and det.facing.confidence > 0.9
    assert det.estimate_facing(depth, mask).probs.argmax() == facing_class(_standing(False))
    assert "facing" in det.timings
    with pytest.raises(InputError, match="facing model"):
        Detector(tiny_model(), k, facing=tiny_model())
    with pytest.raises(InputError, match="facing model"):
        Detector(tiny_model(), k).estimate_facing(depth, mask)
