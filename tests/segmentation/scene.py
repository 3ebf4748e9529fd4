"""A composed test scene, rendered analytically: floor, back wall, an ellipsoid "person", boxes.

World frame: x right, y up, z forward, metres; floor y = 0, wall z = ``wall_z``. The camera is
at ``(0, camera_height, 0)`` pitched down by ``tilt_deg``.
"""

from __future__ import annotations

import numpy as np

from rangetrack.camera import Intrinsics, kinect_v1_intrinsics

FLOOR, WALL, PERSON, BOX = 1, 2, 3, 4


def person_ellipsoids(x0: float, z0: float, arm_swing: float = 0.0):
    """(centre (3,), radii (3,)) of the parts of a 1.75 m "person" standing at (x0, 0, z0)."""
    s, c = np.sin(arm_swing), np.cos(arm_swing)
    return [
        ((x0, 1.12, z0), (0.18, 0.32, 0.12)),  # torso
        ((x0, 1.56, z0), (0.10, 0.13, 0.10)),  # head
        ((x0 - 0.10, 0.43, z0), (0.08, 0.44, 0.08)),  # legs, touching the floor
        ((x0 + 0.10, 0.43, z0), (0.08, 0.44, 0.08)),
        ((x0 - 0.23, 1.15 - 0.28 * c, z0 - 0.28 * s), (0.06, 0.32, 0.06)),  # arms
        ((x0 + 0.23, 1.15 - 0.28 * c, z0 + 0.28 * s), (0.06, 0.32, 0.06)),
    ]


def person_joints_world(x0: float, z0: float) -> np.ndarray:
    """Rough canonical joints (15, 3) of the person, world frame."""
    j = np.array(
        [
            [0, 1.60, 0], [0, 1.42, 0], [0, 1.12, 0],
            [0.2, 1.40, 0], [0.27, 1.10, 0], [0.27, 0.85, 0],
            [-0.2, 1.40, 0], [-0.27, 1.10, 0], [-0.27, 0.85, 0],
            [0.1, 0.85, 0], [0.1, 0.45, 0], [0.1, 0.05, 0],
            [-0.1, 0.85, 0], [-0.1, 0.45, 0], [-0.1, 0.05, 0],
        ],
        dtype=np.float64,
    )
    return j + np.array([x0, 0.0, z0])


class Scene:
    """Camera and static geometry of the composed scene."""

    def __init__(self, width=160, height=120, camera_height=1.2, tilt_deg=5.0, wall_z=5.5, boxes=()):
        self.width, self.height = width, height
        self.intrinsics: Intrinsics = kinect_v1_intrinsics(width, height)
        self.origin = np.array([0.0, camera_height, 0.0])
        t = np.radians(tilt_deg)
        # rows: camera axes (x right, y down, z forward) in world coordinates, pitched down
        self.cam_axes = np.array([[1, 0, 0], [0, -np.cos(t), -np.sin(t)], [0, -np.sin(t), np.cos(t)]], float)
        self.wall_z = wall_z
        self.boxes = list(boxes)  # (min corner (3,), max corner (3,)) world
        k = self.intrinsics
        v, u = np.mgrid[0:height, 0:width].astype(np.float64)
        d_cam = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u)], axis=-1)
        self.dirs = d_cam @ self.cam_axes  # world directions with unit camera-z component

    def cam_from_world(self, p_world: np.ndarray) -> np.ndarray:
        return (np.asarray(p_world) - self.origin) @ self.cam_axes.T

    def render(self, ellipsoids=(), noise=0.0015, dropout=0.005, rng=None):
        """Depth (H, W) uint16 mm and the id of the surface hit at each pixel (H, W) int."""
        o, d = self.origin, self.dirs
        best = np.full(d.shape[:2], np.inf)
        ids = np.zeros(d.shape[:2], int)

        def take(s, ident):
            s = np.where(np.isfinite(s) & (s > 0), s, np.inf)
            closer = s < best
            best[closer] = s[closer]
            ids[closer] = ident

        with np.errstate(divide="ignore", invalid="ignore"):
            take(np.where(d[..., 1] < 0, -o[1] / d[..., 1], np.inf), FLOOR)
            take(np.where(d[..., 2] > 0, (self.wall_z - o[2]) / d[..., 2], np.inf), WALL)
            for lo, hi in self.boxes:
                lo, hi = np.asarray(lo, float), np.asarray(hi, float)
                t1, t2 = (lo - o) / d, (hi - o) / d
                tn = np.minimum(t1, t2).max(axis=-1)
                tf = np.maximum(t1, t2).min(axis=-1)
                take(np.where((tn <= tf) & (tf > 0), tn, np.inf), BOX)
            for centre, radii in ellipsoids:
                c, r = np.asarray(centre, float), np.asarray(radii, float)
                oc, dd = (o - c) / r, d / r
                a = (dd * dd).sum(-1)
                b = 2 * (oc * dd).sum(-1)
                cc = (oc * oc).sum() - 1
                disc = b * b - 4 * a * cc
                take(np.where(disc >= 0, (-b - np.sqrt(disc)) / (2 * a), np.inf), PERSON)
        z = np.where(np.isfinite(best), best, 0.0)  # s is the camera z (unit z component)
        rng = rng if rng is not None else np.random.default_rng(0)
        z = z + rng.normal(size=z.shape) * noise * z * z
        z[rng.random(z.shape) < dropout] = 0
        z[z > 8.0] = 0
        return np.round(z * 1000).clip(0, 65535).astype(np.uint16), ids


def walking_clip(scene: Scene, frames: int = 12, seed: int = 0, x_start=-0.6, step=0.05, z0=3.5):
    """Frames of the person walking sideways with swinging arms: (depth (T,H,W), ids (T,H,W), joints_cam (T,15,3))."""
    rng = np.random.default_rng(seed)
    depth, ids, joints = [], [], []
    for t in range(frames):
        x0 = x_start + step * t
        d, i = scene.render(person_ellipsoids(x0, z0, arm_swing=0.4 * np.sin(t / 3)), rng=rng)
        depth.append(d)
        ids.append(i)
        joints.append(scene.cam_from_world(person_joints_world(x0, z0)))
    return np.stack(depth), np.stack(ids), np.stack(joints)


def iou(a: np.ndarray, b: np.ndarray) -> float:
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else 1.0
