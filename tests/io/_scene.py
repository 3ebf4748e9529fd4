"""Small synthetic scenes for the reader and writer tests: analytic depth, true mask, rigid joints.

Kept independent of ``rangetrack.synth`` so these format tests are fast and exact: depth is an
analytic render of a back wall and a moving ellipsoid "body", the joints come from an
articulated skeleton with constant link lengths (so a BVH can reproduce them exactly).
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.spatial.transform import Rotation

from rangetrack.camera import Intrinsics
from rangetrack.io import ArraySequence
from rangetrack.joints import JOINT_INDEX


def rigid_joints(t: int = 40, seed: int = 0, distance_m: float = 3.0) -> np.ndarray:
    """Canonical joints (t, 15, 3), camera frame, metres, of a skeleton with constant link lengths.

    The skeleton is built differently from the BVH exporter's (its own rotations per body part,
    offsets off the axes), facing the camera at ``distance_m``.
    """
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 3.0, t)[:, None]

    def rot(scale):
        w = rng.normal(size=3) * scale
        return Rotation.from_rotvec(np.sin(2.0 * s + rng.uniform(0, 2 * np.pi, 3)) * w)

    # body frame: x = subject's left, y up, z = the subject's forward
    root = np.stack([0.1 * np.sin(s[:, 0]), 1.0 + 0.05 * np.cos(s[:, 0]), np.zeros(t)], axis=1)
    pelvis = rot(0.6)
    p = {}
    p["left_hip"] = root + pelvis.apply([0.11, -0.04, 0.02])
    p["right_hip"] = root + pelvis.apply([-0.11, -0.04, 0.02])
    mid = 0.5 * (p["left_hip"] + p["right_hip"])
    spine = pelvis * rot(0.5)
    p["torso"] = mid + spine.apply([0.01, 0.25, -0.02])
    chest = spine * rot(0.5)
    p["neck"] = p["torso"] + chest.apply([0.0, 0.27, 0.03])
    p["head"] = p["neck"] + (chest * rot(0.7)).apply([0.0, 0.2, 0.02])
    for side, sx in (("left", 1.0), ("right", -1.0)):
        p[f"{side}_shoulder"] = p["neck"] + chest.apply([sx * 0.18, -0.04, 0.0])
        upper = chest * rot(1.5)
        p[f"{side}_elbow"] = p[f"{side}_shoulder"] + upper.apply([sx * 0.28, -0.02, 0.0])
        p[f"{side}_hand"] = p[f"{side}_elbow"] + (upper * rot(1.2)).apply([sx * 0.25, 0.0, 0.01])
        thigh = pelvis * rot(1.0)
        p[f"{side}_knee"] = p[f"{side}_hip"] + thigh.apply([0.0, -0.42, 0.01])
        p[f"{side}_foot"] = p[f"{side}_knee"] + (thigh * rot(1.0)).apply([0.0, -0.40, -0.02])
    body = np.zeros((t, 15, 3))
    for name, i in JOINT_INDEX.items():
        body[:, i] = p[name]
    # facing the camera: body forward = -z camera, body up = -y camera, body left = +x camera
    cam = body * np.array([1.0, -1.0, -1.0])
    cam[..., 1] += 1.2
    cam[..., 2] += distance_m
    return cam


def scene_sequence(t: int = 4, h: int = 48, w: int = 64, seed: int = 0) -> ArraySequence:
    """A sequence with depth (wall at 4.5 m, an ellipsoid body near 3 m), true mask and joints."""
    k = Intrinsics(w * 0.9, w * 0.9, (w - 1) / 2 + 1.3, (h - 1) / 2 - 0.7)
    joints = rigid_joints(t, seed)
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u)], axis=-1)
    depth = np.zeros((t, h, w), np.uint16)
    mask = np.zeros((t, h, w), bool)
    radii = np.array([0.3, 0.8, 0.25])
    for i in range(t):
        c = joints[i, JOINT_INDEX["torso"]]
        # ray-ellipsoid intersection of rays z * rays with (p - c) / radii
        a = np.sum((rays / radii) ** 2, axis=-1)
        b = -2 * np.sum(rays * c / radii**2, axis=-1)
        cc = np.sum((c / radii) ** 2) - 1.0
        disc = b * b - 4 * a * cc
        hit = disc > 0
        z_body = np.where(hit, (-b - np.sqrt(np.where(hit, disc, 0))) / (2 * a), np.inf)
        z = np.minimum(z_body, 4.5)
        depth[i] = np.rint(z * 1000).astype(np.uint16)
        mask[i] = hit
    depth[:, :2, :3] = 0  # a few missing pixels, as sensors have
    return ArraySequence(depth_mm=depth, intrinsics=k, mask=mask, joints=joints, fps=25.0, name="scene")


@functools.lru_cache(maxsize=None)
def rendered_sequence(motion: str = "wave", frames: int = 3, width: int = 320, height: int = 240,
                      seed: int = 5) -> ArraySequence:
    """A sequence rendered by ``rangetrack.synth`` (Kinect-like noise, holes, imperfect mask), cached."""
    from rangetrack.synth import make_sequence

    return make_sequence(motion, frames=frames, seed=seed, resolution=(width, height))
