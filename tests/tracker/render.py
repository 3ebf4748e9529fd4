"""A tiny exact ray caster of the capsule body, for tests that must not depend on the synth."""

from __future__ import annotations

import numpy as np

from rangetrack.body import default_body_model
from rangetrack.camera import Intrinsics


def _ray_sphere(d, c, r):
    # rays x = s d (d with z = 1, so s is the depth); smallest s with |s d - c| = r
    dd = (d * d).sum(-1)
    dc = d @ c
    disc = dc * dc - dd * (c @ c - r * r)
    s = (dc - np.sqrt(np.maximum(disc, 0.0))) / dd
    return np.where(disc >= 0.0, s, np.inf)


def _ray_cylinder(d, a, b, r):
    axis = b - a
    length = np.linalg.norm(axis)
    if length < 1e-9:
        return np.full(d.shape[0], np.inf)
    w = axis / length
    dp = d - np.outer(d @ w, w)
    ap = -a - (-a @ w) * w
    qa = (dp * dp).sum(-1)
    qb = 2.0 * (dp @ ap)
    qc = ap @ ap - r * r
    disc = qb * qb - 4 * qa * qc
    s = (-qb - np.sqrt(np.maximum(disc, 0.0))) / (2 * np.maximum(qa, 1e-12))
    h = s * (d @ w) - a @ w
    ok = (disc >= 0.0) & (h >= 0.0) & (h <= length)
    return np.where(ok, s, np.inf)


def render_pose(joints: np.ndarray, intrinsics: Intrinsics, shape: tuple[int, int], scale: float = 1.0):
    """Depth (mm, uint16) and mask of the capsule body at ``joints`` (camera frame, metres)."""
    body = default_body_model()
    h, w = shape
    v, u = np.mgrid[0:h, 0:w]
    d = np.stack([(u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy, np.ones_like(u, float)], -1)
    d = d.reshape(-1, 3)
    pa, pb = body.endpoints(joints)
    best = np.full(d.shape[0], np.inf)
    for c in range(len(body.cap_r)):
        r = body.cap_r[c] * scale
        best = np.minimum(best, _ray_sphere(d, pa[c], r))
        best = np.minimum(best, _ray_sphere(d, pb[c], r))
        best = np.minimum(best, _ray_cylinder(d, pa[c], pb[c], r))
    mask = np.isfinite(best).reshape(h, w)
    depth = np.where(mask, np.round(best.reshape(h, w) * 1000.0), 0).astype(np.uint16)
    return depth, mask


def arm_motion_sequence(frames: int = 16, shape=(120, 160), arm_forward: bool = False, gap: tuple[int, int] | None = None):
    """The reset body at 3 m, its right arm swinging (sideways, or forward in front of the chest).

    ``gap`` = (a, b): frames a..b-1 have no foreground (the person left the view).
    Returns an ArraySequence with depth, mask and ground-truth joints.
    """
    from rangetrack.body import MODEL_JOINT_NAMES as MJ

    base = reset_pose_at(default_body_model(), 3.2)
    sh, el, ha = MJ.index("right_shoulder"), MJ.index("right_elbow"), MJ.index("right_hand")
    upper = np.linalg.norm(base[el] - base[sh])
    fore = np.linalg.norm(base[ha] - base[el])
    poses = []
    for t in range(frames):
        x = base.copy()
        a = np.deg2rad(20 + 70 * t / max(frames - 1, 1))
        if arm_forward:
            # upper arm down and forward, forearm across the chest, in front of the body
            s = t / max(frames - 1, 1)
            d1 = np.array([0.0, np.cos(a), -np.sin(a)])
            x[el] = x[sh] + upper * d1
            d2 = (1 - s) * np.array([0.0, 1.0, -0.3]) + s * np.array([0.9, -0.1, -0.35])
            x[ha] = x[el] + fore * d2 / np.linalg.norm(d2)
        else:
            d1 = np.array([-np.sin(a), np.cos(a), 0.0])
            x[el] = x[sh] + upper * d1
            x[ha] = x[el] + fore * d1
        poses.append(x)
    empty = range(*gap) if gap is not None else ()
    return _rendered(poses, shape, "arm", empty)


def _rendered(poses, shape, name: str, empty=()):
    """An ArraySequence of ``poses`` (model joints, each (J, 3)) rendered at ``shape`` by a camera
    of 0.9 times the width's focal length; frames in ``empty`` have no foreground."""
    from rangetrack.io import ArraySequence

    h, w = shape
    intr = Intrinsics(w * 0.9, w * 0.9, w / 2 - 0.5, h / 2 - 0.5)
    depth, masks = [], []
    for t, x in enumerate(poses):
        dm, m = render_pose(x, intr, shape)
        if t in empty:
            dm, m = np.zeros_like(dm), np.zeros_like(m)
        depth.append(dm)
        masks.append(m)
    joints = np.stack([x[:15] for x in poses])
    return ArraySequence(np.stack(depth), intr, mask=np.stack(masks), joints=joints, name=name)


def reset_pose_at(body, z: float):
    from rangetrack.body import reset_pose

    return reset_pose(body, np.array([0.0, 0.05, z]), 1.0)


def side_walk_sequence(frames: int = 40, shape=(120, 160), step: float = 0.025):
    """The reset body at 3.2 m turned side-on (facing the image's right, +x), gliding forwards
    by ``step`` metres a frame: a walker seen from the side, without the leg swing.

    Returns an ArraySequence with depth, mask and ground-truth joints.
    """
    base = reset_pose_at(default_body_model(), 3.2)
    centre = base.mean(axis=0)
    # the reset pose faces the camera (-z); turned a quarter turn about the vertical to face +x
    rot = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    turned = (base - centre) @ rot.T + centre
    poses = [turned + [step * (t - frames / 2), 0.0, 0.0] for t in range(frames)]
    return _rendered(poses, shape, "side_walk")


def reaching_sequence(frames: int = 10, shape=(240, 320), z: float = 1.8, side: str = "right",
                      reach_frames: int = 0):
    """The reset body about ``z`` metres away reaching towards the camera with one arm: the upper
    arm 30 degrees forwards of hanging, the forearm pointing at the camera, the hand some 0.4 m
    in front of the chest (seen end-on: a small blob in front of the trunk).  Over the first
    ``reach_frames`` frames the arm comes up from hanging (0: reaching from the first frame).

    Returns an ArraySequence with depth, mask and ground-truth joints.
    """
    from rangetrack.body import MODEL_JOINT_NAMES as MJ

    base = reset_pose_at(default_body_model(), z)
    sh, el, ha = (MJ.index(f"{side}_{j}") for j in ("shoulder", "elbow", "hand"))
    upper = np.linalg.norm(base[el] - base[sh])
    fore = np.linalg.norm(base[ha] - base[el])
    poses = []
    for t in range(frames):
        s = min(1.0, t / reach_frames) if reach_frames > 0 else 1.0
        x = base.copy()
        a1, a2 = np.deg2rad(30 * s), np.deg2rad(90 * s)
        x[el] = x[sh] + upper * np.array([0.0, np.cos(a1), -np.sin(a1)])
        x[ha] = x[el] + fore * np.array([0.0, np.cos(a2), -np.sin(a2)])
        poses.append(x)
    return _rendered(poses, shape, "reach")
