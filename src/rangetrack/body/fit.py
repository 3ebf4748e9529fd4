"""The whole body placed on a set of target joints (body-part detections), for acquisition.

The reference body is moved rigidly onto the targets of its trunk (Kabsch, the trunk keeps the
reference's shape); then each limb, root to tip, points its bones at their targets with the
reference's bone lengths. A joint without a target keeps the reference's bend relative to the
bone above it (a hanging forearm follows its upper arm), so every model joint gets a place, the
toes included, and the pose satisfies the link lengths before any optimisation.
"""

from __future__ import annotations

import numpy as np

from ..joints import N_JOINTS
from ._kernels import rigid_fit
from .model import JI, MODEL_JOINT_NAMES, TRUNK_JOINTS, BodyModel

#: Joints fitted rigidly: the trunk and the head (the head makes a trunk seen from the side, whose
#: shoulders and hips nearly coincide in depth, well posed).
_RIGID = np.array(sorted(set(TRUNK_JOINTS) | {JI["head"]}), dtype=np.int64)

#: Bones (parent, child), each parent placed before its children.
_CHAIN: tuple[tuple[int, int], ...] = tuple(
    (JI[a], JI[b]) for side in ("left", "right") for a, b in (
        (f"{side}_shoulder", f"{side}_elbow"), (f"{side}_elbow", f"{side}_hand"),
        (f"{side}_hip", f"{side}_knee"), (f"{side}_knee", f"{side}_foot"), (f"{side}_foot", f"{side}_toe"),
    )
)  # fmt: skip


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation (3, 3) taking the direction of ``a`` to that of ``b``."""
    a = a / max(np.linalg.norm(a), 1e-12)
    b = b / max(np.linalg.norm(b), 1e-12)
    v = np.cross(a, b)
    c = float(a @ b)
    if c < -1.0 + 1e-9:  # opposite: a half turn about any axis normal to a
        axis = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return 2.0 * np.outer(axis, axis) - np.eye(3)
    vx = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def pose_from_joints(model: BodyModel, targets: np.ndarray, scale: float, min_trunk: int = 3) -> np.ndarray | None:
    """The model pose that best meets target joints, with the reference's shape.

    Parameters
    ----------
    model : BodyModel
    targets : ndarray (15, 3) float64, canonical joints, camera frame, metres; NaN rows have no
        target
    scale : float, the body scale h
    min_trunk : int, how many trunk and head joints (of neck, torso, shoulders, hips, head) need a
        target for the trunk's placement

    Returns
    -------
    ndarray (J, 3) float64 model joints, camera frame, metres, or None when too few trunk
    joints have a target
    """
    tgt = np.full((model.n_joints, 3), np.nan)
    tgt[:N_JOINTS] = np.asarray(targets, dtype=np.float64)[:N_JOINTS]
    known = np.isfinite(tgt).all(axis=1)
    idx = _RIGID[known[_RIGID]]
    if len(idx) < max(3, min_trunk):
        return None
    ref = np.ascontiguousarray(model.ref_joints * scale)
    filled = np.where(known[:, None], tgt, 0.0)
    fit = np.empty((len(idx), 3))
    rigid_fit(np.ascontiguousarray(filled), ref, idx, fit)
    # the rigid motion itself, from the reference's fitted joints (Kabsch fits points, not frames)
    src = ref[idx] - ref[idx].mean(axis=0)
    dst = fit - fit.mean(axis=0)
    u, _, vt = np.linalg.svd(src.T @ dst)
    rot = vt.T @ u.T
    if np.linalg.det(rot) < 0.0:
        vt[-1] *= -1.0
        rot = vt.T @ u.T
    x = (ref - ref[idx].mean(axis=0)) @ rot.T + fit.mean(axis=0)
    turn = {}  # joint -> rotation of the bone that ends there, from the moved reference's
    for parent, child in _CHAIN:
        bone_ref = (ref[child] - ref[parent]) @ rot.T
        d = tgt[child] - x[parent]
        if known[child] and d @ d > 1e-12:
            turn[child] = _rotation_between(bone_ref, d)
        else:
            turn[child] = turn.get(parent, np.eye(3))  # the bend of the reference, kept
        x[child] = x[parent] + bone_ref @ turn[child].T
    return x


def lengthwise_links(model: BodyModel) -> np.ndarray:
    """(L,) bool: the model's links along the body (within one side's limb, or both ends on the
    midline: head to neck, neck to torso), not across it (shoulder to shoulder, hip to hip, the
    shoulders and hips to the neck and torso).  A detector that cannot tell left from right
    seen side-on puts both sides' joints about the same place, so across the body its distances
    shrink."""
    names = MODEL_JOINT_NAMES

    def side(j: int) -> str:
        n = names[j]
        return "left" if n.startswith("left_") else ("right" if n.startswith("right_") else "mid")

    return np.array([side(int(a)) == side(int(b)) for a, b in model.links], dtype=bool)


def scale_from_joints(model: BodyModel, targets: np.ndarray, min_links: int = 3,
                      lengthwise: bool = False) -> float | None:  # fmt: skip
    """The body scale h that the target joints' distances suggest: the median, over the model's
    links whose two joints both have a target, of the targets' distance over the reference
    length (the median keeps a wrong detection or two from moving it).

    Parameters
    ----------
    model : BodyModel
    targets : ndarray (15, 3) float64, camera frame, metres; NaN rows have no target
    min_links : int, fewer links with both ends known give None
    lengthwise : bool, only the links along the body (:func:`lengthwise_links`)

    Returns
    -------
    float or None
    """
    tgt = np.full((model.n_joints, 3), np.nan)
    tgt[:N_JOINTS] = np.asarray(targets, dtype=np.float64)[:N_JOINTS]
    a, b = model.links[:, 0], model.links[:, 1]
    d = np.linalg.norm(tgt[a] - tgt[b], axis=1)
    ok = np.isfinite(d) & (model.link_len > 0.05)
    if lengthwise:
        ok &= lengthwise_links(model)
    if ok.sum() < min_links:
        return None
    return float(np.median(d[ok] / model.link_len[ok]))
