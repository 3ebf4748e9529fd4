"""A small stick-figure sequence made on the spot: a person of capsules in front of a wall."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from rangetrack.camera import kinect_v1_intrinsics
from rangetrack.io import ArraySequence
from rangetrack.joints import BONES, JOINT_INDEX

#: A standing pose, camera frame, metres (subject faces the camera: their left is image right).
STANDING = {
    "head": (0.0, -0.75, 3.0), "neck": (0.0, -0.52, 3.0), "torso": (0.0, -0.2, 3.0),
    "left_shoulder": (0.19, -0.48, 3.0), "left_elbow": (0.24, -0.2, 3.0), "left_hand": (0.26, 0.05, 2.95),
    "right_shoulder": (-0.19, -0.48, 3.0), "right_elbow": (-0.24, -0.2, 3.0), "right_hand": (-0.26, 0.05, 2.95),
    "left_hip": (0.1, 0.1, 3.0), "left_knee": (0.11, 0.5, 3.0), "left_foot": (0.12, 0.92, 3.05),
    "right_hip": (-0.1, 0.1, 3.0), "right_knee": (-0.11, 0.5, 3.0), "right_foot": (-0.12, 0.92, 3.05),
}


def stick_figure_sequence(t: int = 6, width: int = 160, height: int = 120) -> ArraySequence:
    """A person of thick limbs waving the right arm, 0.35 m in front of a wall at 3.35 m."""
    k = kinect_v1_intrinsics(width, height)
    joints = np.empty((t, 15, 3))
    depth = np.full((t, height, width), 3350, dtype=np.uint16)
    mask = np.zeros((t, height, width), dtype=bool)
    for i in range(t):
        pose = np.array([STANDING[n] for n in sorted(STANDING, key=JOINT_INDEX.get)])
        angle = np.pi * (0.2 + 0.6 * i / max(t - 1, 1))
        shoulder = pose[JOINT_INDEX["right_shoulder"]]
        pose[JOINT_INDEX["right_elbow"]] = shoulder + 0.28 * np.array([-np.sin(angle), np.cos(angle), -0.2])
        pose[JOINT_INDEX["right_hand"]] = pose[JOINT_INDEX["right_elbow"]] + 0.26 * np.array([-np.sin(angle), -0.3, -0.6])
        joints[i] = pose
        layer = np.zeros((height, width), np.uint16)
        for a, b in BONES:
            uv = [(k.fx * p[0] / p[2] + k.cx, k.fy * p[1] / p[2] + k.cy) for p in (pose[a], pose[b])]
            z_mm = 1000 * 0.5 * (pose[a, 2] + pose[b, 2])
            radius = 0.06 if b in (JOINT_INDEX["torso"],) else 0.045
            px = max(1, int(round(2 * radius * k.fx / (z_mm / 1000))))
            cv2.line(layer, tuple(int(round(c)) for c in uv[0]), tuple(int(round(c)) for c in uv[1]), int(z_mm), px)
        torso_px = [(k.fx * p[0] / p[2] + k.cx, k.fy * p[1] / p[2] + k.cy) for p in pose[[3, 6, 12, 9]]]
        cv2.fillPoly(layer, [np.round(np.array(torso_px)).astype(np.int32)], 3000)
        mask[i] = layer > 0
        depth[i][mask[i]] = layer[mask[i]]
        depth[i, :, :3] = 0  # a band with no measurement, as a structured-light sensor leaves
    return ArraySequence(depth_mm=depth, intrinsics=k, mask=mask, joints=joints, fps=30.0, name="stick")


@pytest.fixture
def stick() -> ArraySequence:
    return stick_figure_sequence()
