"""Arm re-acquisition: an arm that has lost its blob in front of the body proposed onto it again.

An arm reaching towards the camera is seen end-on: its forearm and hand are a small blob in
front of the torso.  Once the track has put that arm elsewhere (hanging at the side, folded
back onto the trunk), its points lie farther than the outlier distance from every capsule and
pull nothing; the data-driven limb proposal (:mod:`.unexplained`) bends only the limb nearest
to the frame's largest unexplained cluster, in its current bending plane, towards the
cluster's point farthest from its root.  This proposal looks at each arm on its own:

- the points within the arm's reach of its shoulder, nearer the camera than the shoulder in
  depth by ``proposals.arm_reacquire_ahead``, that no arm's capsules explain (the torso's or a
  thigh's may: a blob in front of the trunk is within their outlier distance; the other arm
  keeps what it holds) and that lie more than two ``objective.sigma_data`` outside their
  capsule's surface (the trunk's own front is fitted by it), their largest connected cluster
  (:func:`.unexplained.unexplained_cluster`);
- the hand put at that blob's point nearest the camera in depth (a reaching hand is the arm's nearest
  part), and at the body-part detector's most confident hand vote within reach on the frames
  it ran (either label: the nearer shoulder takes a vote, so a detector that exchanges left
  and right still helps), unless the hand is there already;
- the elbow by two-bone inverse kinematics, bent downwards and bent outwards (in the body's
  axes), not only in the arm's current plane, which is what was wrong.

Each start is one candidate; the objective accepts or rejects it like any proposal
(:func:`.search.best_candidate`).  An arm already on its blob explains its points, so it has
none and proposes nothing; nor does an arm with nothing in front of its shoulder.
"""

from __future__ import annotations

import numpy as np

from ..body.model import JI, body_frame
from ..joints import JOINT_INDEX
from .unexplained import _two_bone, unexplained_cluster

#: The arms: side, (shoulder, elbow, hand) model joints, their capsules' names.
ARMS: tuple[tuple[str, tuple[int, int, int], tuple[str, str, str]], ...] = tuple(
    (side, (JI[f"{side}_shoulder"], JI[f"{side}_elbow"], JI[f"{side}_hand"]),
     (f"{side}_upper_arm", f"{side}_forearm", f"{side}_palm"))
    for side in ("left", "right")
)  # fmt: skip

#: The detector's hand joints (canonical indices), either label.
_HANDS = (JOINT_INDEX["left_hand"], JOINT_INDEX["right_hand"])

#: How far behind the surface its points lie a hand's joint sits (metres, along the ray).
_INSIDE_M = 0.03


def arm_capsules(cap_names) -> tuple[np.ndarray, np.ndarray]:
    """The capsule indices (3,) of each arm of :data:`ARMS` in a body's ``cap_names``."""
    names = list(cap_names)
    return tuple(np.array([names.index(n) for n in caps]) for _, _, caps in ARMS)


def _bent(x: np.ndarray, s: int, e: int, h: int, target: np.ndarray, bend: np.ndarray) -> np.ndarray:
    """``x`` with the arm (shoulder s, elbow e, hand h) reaching ``target``, its bone lengths
    kept, the elbow bent towards ``bend`` (3,) (a direction)."""
    root = x[s]
    l1 = float(np.linalg.norm(x[e] - root))
    l2 = float(np.linalg.norm(x[h] - x[e]))
    out = x.copy()
    m, end = np.empty(3), np.empty(3)
    _two_bone(root, root + bend, np.ascontiguousarray(target), l1, l2, m, end)
    out[e], out[h] = m, end
    return out


def arm_reacquisition_starts(x: np.ndarray, points: np.ndarray, corr_cap: np.ndarray, corr_sdf: np.ndarray,
                             arm_caps: tuple[np.ndarray, np.ndarray], detections: np.ndarray | None,
                             ahead_m: float, fitted_m: float, link_m: float, min_points: int,
                             reach_margin: float = 1.1) -> list[tuple[np.ndarray, tuple[int, int]]]:
    """The arm re-acquisition starts for pose ``x`` (J, 3) given its correspondences.

    Parameters
    ----------
    x : ndarray (J, 3), model joints, camera frame, metres (the smooth update)
    points : ndarray (N, 3), the frame's points
    corr_cap, corr_sdf : ndarray (N,), each point's capsule for ``x`` (-1: outlier) and signed
        distance to its surface (metres)
    arm_caps : the capsule indices of each arm of :data:`ARMS` (:func:`arm_capsules`)
    detections : ndarray (n, 5) or None, the body-part detector's (joint, x, y, z, confidence)
    ahead_m : float, an arm's blob is made of the points within its reach at least this much
        nearer the camera than its shoulder in depth (z, metres) that no arm's capsules explain
        and that lie farther than ``fitted_m`` outside their capsule's surface (a point on the
        trunk's own front is fitted by it)
    link_m, min_points : points closer than ``link_m`` are one blob; a blob of fewer than
        ``min_points`` proposes nothing (:func:`.unexplained.unexplained_cluster`)
    reach_margin : float, the arm reaches this many times its two bones' length

    Returns
    -------
    list of (start (J, 3), moved joints (elbow, hand))
    """
    out = []
    if len(points) == 0:
        return out
    hands = None
    if detections is not None and len(detections):
        hands = detections[np.isin(detections[:, 0].astype(int), _HANDS)]
    # the points nearer than either shoulder by ahead_m, first (on most frames there are few)
    ahead = np.flatnonzero(points[:, 2] <= max(x[s, 2] for _, (s, _, _), _ in ARMS) - ahead_m)
    cap = corr_cap[ahead]
    # (the other arm keeps the blob it holds; the trunk's own front is no blob)
    on_arm = (cap[:, None] == np.concatenate(arm_caps)[None, :]).any(axis=1)  # (np.isin: 10 times slower here)
    free = (cap < 0) | ((corr_sdf[ahead] > fitted_m) & ~on_arm)
    pts = points[ahead[free]]
    if len(pts) < min_points and hands is None:
        return out
    axes = body_frame(x)  # rows: left, up, forward
    shoulders = [x[s] for _, (s, _, _), _ in ARMS]
    for k, (side, (s, e, h), _) in enumerate(ARMS):
        reach = reach_margin * (np.linalg.norm(x[e] - x[s]) + np.linalg.norm(x[h] - x[e]))
        targets = []  # (hand target, elbow bends)
        outward = axes[0] if side == "left" else -axes[0]
        blob = (pts[:, 2] <= x[s, 2] - ahead_m) & (np.sum((pts - x[s]) ** 2, axis=1) <= reach * reach)
        if np.count_nonzero(blob) >= min_points:
            own = np.full(np.count_nonzero(blob), -1, np.int64)  # (every point of the blob counts)
            cluster = unexplained_cluster(np.ascontiguousarray(pts[blob]), own, np.zeros(len(own)), 0.0, link_m,
                                          min_points)
            if cluster is not None:
                p = cluster[int(np.argmin(cluster[:, 2]))]
                targets.append((p + _INSIDE_M * p / max(float(np.linalg.norm(p)), 1e-9), (-axes[1], outward)))
        if hands is not None and len(hands):
            other = shoulders[1 - k]
            for row in hands[np.argsort(-hands[:, 4])]:
                p = row[1:4]
                d = np.sum((p - x[s]) ** 2)
                if d <= reach * reach and d <= np.sum((p - other) ** 2) and np.sum((p - x[h]) ** 2) > 0.01:
                    targets.append((p, (-axes[1],)))
                    break
        for t, bends in targets:
            for bend in bends:
                out.append((_bent(x, s, e, h, t, bend), (e, h)))
    return out
