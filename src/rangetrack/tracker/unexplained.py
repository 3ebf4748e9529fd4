"""Data-driven jump proposals: move a limb onto the largest cluster of unexplained points.

The paper's library of partial poses is fixed; a limb that lags its data by more than the
outlier distance (a leg swinging towards the camera, an arm crossing in front of the body) gets
no pull from its points, which the correspondence step drops as outliers.  This proposal takes
those points, the largest connected cluster of them, and bends the limb nearest to it (two-bone
inverse kinematics, the current bending plane kept) so that its end reaches the cluster's point
farthest from the limb's root; a leg may instead put its knee there (a thigh swinging towards
the camera), whichever placement explains the cluster's and the leg's own points best.  Like
every proposal it is optimised and kept only if its objective G is better.
"""

from __future__ import annotations

import numba
import numpy as np

from ..body._kernels import capsule_signed_distance
from ..body.model import JI

#: Limbs as (root, middle, end) model-joint indices, and the joints that follow the end.
LIMBS: tuple[tuple[tuple[int, int, int], tuple[int, ...]], ...] = tuple(
    ((JI[f"{side}_{a}"], JI[f"{side}_{b}"], JI[f"{side}_{c}"]), extra)
    for side in ("left", "right")
    for (a, b, c), extra in (
        (("shoulder", "elbow", "hand"), ()),
        (("hip", "knee", "foot"), (JI[f"{side}_toe"],)),
    )
)


def unexplained_cluster(points: np.ndarray, corr_cap: np.ndarray, corr_sdf: np.ndarray, distance: float,
                        link_m: float, min_points: int) -> np.ndarray | None:
    """The largest connected cluster of points the pose does not explain.

    Parameters
    ----------
    points : ndarray (N, 3), camera frame, metres
    corr_cap, corr_sdf : ndarray (N,), the correspondences of the pose (-1 = outlier) and the
        points' signed distances to the capsule surfaces (metres)
    distance : float, a point farther than this outside every surface is unexplained (metres)
    link_m : float, points closer than this are connected (metres)
    min_points : int, smaller clusters are ignored

    Returns
    -------
    ndarray (M, 3) or None
    """
    cluster = _largest_cluster(points, corr_cap, corr_sdf, distance, link_m * link_m, min_points)
    return cluster if len(cluster) else None


@numba.njit(cache=True)
def _largest_cluster(points, corr_cap, corr_sdf, distance, link_sq, min_points):
    """:func:`unexplained_cluster` in one pass; (0, 3) for none.  Of equally large clusters, the
    one holding the earliest point wins."""
    p = np.empty((points.shape[0], 3))
    labels = np.empty(points.shape[0], np.int64)
    m = 0
    for i in range(points.shape[0]):
        if corr_cap[i] < 0 or corr_sdf[i] > distance:
            for k in range(3):
                p[m, k] = points[i, k]
            m += 1
    if m < min_points:
        return p[:0]
    _components(p[:m], link_sq, labels[:m])
    counts = np.zeros(m, np.int64)
    for i in range(m):
        counts[labels[i]] += 1
    best = int(np.argmax(counts))
    if counts[best] < min_points:
        return p[:0]
    n = 0
    for i in range(m):  # in place: the write index never passes the read index
        if labels[i] == best:
            for k in range(3):
                p[n, k] = p[i, k]
            n += 1
    return p[:n]


@numba.njit(cache=True)
def _components(p, link_sq, labels):
    """Connected components of the points (an edge between two closer than sqrt(link_sq)) by
    union-find; ``labels`` (N,) gets each point's root, the smallest index in its component.
    Pairs are visited in order of x (a sweep: only points less than the link apart in x can be
    joined), which finds the same edges as all pairs, in O(N log N + edges) rather than O(N^2)."""
    n = p.shape[0]
    order = np.argsort(p[:, 0])
    for i in range(n):
        labels[i] = i
    for ii in range(n):
        i = order[ii]
        for jj in range(ii + 1, n):
            j = order[jj]
            d0 = p[j, 0] - p[i, 0]
            if d0 * d0 >= link_sq:
                break
            d1 = p[i, 1] - p[j, 1]
            d2 = p[i, 2] - p[j, 2]
            if d0 * d0 + d1 * d1 + d2 * d2 < link_sq:
                a = i
                while labels[a] != a:
                    a = labels[a]
                b = j
                while labels[b] != b:
                    b = labels[b]
                if a != b:
                    labels[max(a, b)] = min(a, b)
    for i in range(n):
        a = i
        while labels[a] != a:
            a = labels[a]
        labels[i] = a


#: :data:`LIMBS` as an array: rows (root, middle, end, follower or -1).
_LIMB_TABLE = np.array([(r, m, e, extra[0] if extra else -1) for (r, m, e), extra in LIMBS], np.int64)


@numba.njit(cache=True)
def _centre(cluster):
    c = np.zeros(3)
    for i in range(cluster.shape[0]):
        for k in range(3):
            c[k] += cluster[i, k]
    return c / max(cluster.shape[0], 1)


@numba.njit(cache=True)
def _limb_distances(x, centre, table, out):
    """Distance of ``centre`` to the nearer segment of each limb of ``table``, into ``out``."""
    for k in range(table.shape[0]):
        r, m, e = table[k, 0], table[k, 1], table[k, 2]
        d1 = capsule_signed_distance(centre, x[r], x[m], 0.0)[0]
        d2 = capsule_signed_distance(centre, x[m], x[e], 0.0)[0]
        out[k] = min(d1, d2)


def limbs_by_distance(x: np.ndarray, cluster: np.ndarray) -> list[int]:
    """Indices into :data:`LIMBS`, nearest limb (either of its two segments) to the cluster's
    centre first."""
    d = np.empty(len(_LIMB_TABLE))
    _limb_distances(np.ascontiguousarray(x), _centre(np.ascontiguousarray(cluster)), _LIMB_TABLE, d)
    return [int(k) for k in np.argsort(d, kind="stable")]


@numba.njit(cache=True)
def _norm(v):
    return np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@numba.njit(cache=True)
def _farthest_within(cluster, root, reach):
    """The point of ``cluster`` farthest from ``root`` but within ``reach``, moved 3 cm further
    along its ray (a joint sits inside the limb, behind the surface its points lie on); when
    all lie beyond reach, the point ``reach`` from the root towards the cluster's centre."""
    best = -1.0
    target = np.zeros(3)
    for i in range(cluster.shape[0]):
        di = _norm(cluster[i] - root)
        if di <= reach and di > best:
            best = di
            target[:] = cluster[i]
    if best < 0.0:
        centre = _centre(cluster)
        target = root + (centre - root) * (reach / max(_norm(centre - root), 1e-9))
    return target + 0.03 * target / max(_norm(target), 1e-9)


@numba.njit(cache=True)
def _two_bone(root, mid, target, l1, l2, out_m, out_e):
    """Two-bone inverse kinematics: ``out_e`` at ``target`` (clamped to the reachable range),
    ``out_m`` in the plane of ``mid``'s offset from the root-target line."""
    u = target - root
    d = _norm(u)
    d = min(max(d, abs(l1 - l2) + 1e-3, 1e-3), l1 + l2 - 1e-3)
    u = u / max(_norm(u), 1e-9)
    w = mid - root
    bend = w - (w[0] * u[0] + w[1] * u[1] + w[2] * u[2]) * u
    if _norm(bend) < 1e-6:  # straight limb: any plane through it (the axis least along u)
        k = 0
        for q in range(1, 3):
            if abs(u[q]) < abs(u[k]):
                k = q
        ax = np.zeros(3)
        ax[k] = 1.0
        bend = np.cross(u, ax)
    bend = bend / _norm(bend)
    a = (l1 * l1 - l2 * l2 + d * d) / (2 * d)
    h = np.sqrt(max(l1 * l1 - a * a, 0.0))
    out_m[:] = root + a * u + h * bend
    out_e[:] = root + d * u


@numba.njit(cache=True)
def _limb_misfit(points, root, mid, end, r1, r2, tau):
    """Sum over ``points`` of the squared distance (at most ``tau``) to the surface of the nearer
    of the limb's two capsules (root-mid radius r1, mid-end r2): how badly a placement of the
    limb explains them."""
    s = 0.0
    for i in range(points.shape[0]):
        d1 = abs(capsule_signed_distance(points[i], root, mid, r1)[0])
        d2 = abs(capsule_signed_distance(points[i], mid, end, r2)[0])
        d = min(d1, d2, tau)
        s += d * d
    return s


@numba.njit(cache=True)
def _bend_limb(x, cluster, own, r, m, e, follower, r1, r2, tau, out):
    """Move the limb (root r, middle m, end e) into ``cluster`` (M, 3): ``out`` (J, 3) := ``x``
    with m, e (and ``follower`` if >= 0) moved (:func:`limb_to_cluster`).

    Placements: (0) the end at the cluster's farthest reachable point, by two-bone inverse
    kinematics bent in the current plane; (1) the middle joint at the cluster's farthest point
    within the first bone's reach, the second bone keeping its direction; (2) the same middle
    joint, the second bone continuing the first.  With ``own`` (K, 3) points (the limb's points
    now), the placement that explains them and the cluster best (:func:`_limb_misfit`) wins;
    with none, placement 0."""
    out[:] = x
    root = x[r].copy()
    l1 = _norm(x[m] - root)
    l2 = _norm(x[e] - x[m])
    cand_m = np.empty((3, 3))
    cand_e = np.empty((3, 3))
    _two_bone(root, x[m], _farthest_within(cluster, root, l1 + l2), l1, l2, cand_m[0], cand_e[0])
    best = 0
    if own.shape[0] > 0:
        mid = _farthest_within(cluster, root, l1)
        mid = root + (mid - root) * (l1 / max(_norm(mid - root), 1e-9))
        cand_m[1] = mid
        cand_e[1] = mid + (x[e] - x[m])
        cand_m[2] = mid
        cand_e[2] = mid + (mid - root) * (l2 / l1)
        pts = np.concatenate((cluster, own))
        best_s = np.inf
        for k in range(3):
            s = _limb_misfit(pts, root, cand_m[k], cand_e[k], r1, r2, tau)
            if s < best_s:
                best, best_s = k, s
    out[m] = cand_m[best]
    out[e] = cand_e[best]
    if follower >= 0:
        out[follower] = x[follower] + (out[e] - x[e])


#: The legs of :data:`LIMBS` (index -> the names of their thigh, shank and foot capsules,
#: :attr:`rangetrack.body.BodyModel.cap_names`): the limbs whose proposal compares placements.
#: (Comparing them for the arms too cost the tennis swings 0.05-0.12 of their accuracy.)
LEG_CAPSULES: dict[int, tuple[str, str, str]] = {
    k: tuple(f"{side}_{c}" for c in ("thigh", "shank", "foot"))
    for k, ((r, _, _), _) in enumerate(LIMBS)
    for side in ("left", "right")
    if r == JI[f"{side}_hip"]
}


def limb_to_cluster(x: np.ndarray, cluster: np.ndarray, limb: int | None = None, own: np.ndarray | None = None,
                    radii: tuple[float, float] = (0.0, 0.0), tau: float = 0.1) -> tuple[np.ndarray, tuple]:
    """Bend the limb nearest to ``cluster`` (or limb number ``limb``) so that it reaches into it.

    Parameters
    ----------
    x : ndarray (J, 3), model joints, camera frame, metres
    cluster : ndarray (M, 3), unexplained points
    limb : int or None, index into :data:`LIMBS`; None: the limb nearest to the cluster's centre
    own : ndarray (K, 3) or None, the points the limb explains now.  Given, three placements are
        compared (the end into the cluster; the middle joint into it, the second bone keeping
        its direction or continuing the first) by how well they explain these points and the
        cluster's; None: the end into the cluster.
    radii : (float, float), the two bones' capsule radii for that comparison (metres)
    tau : float, a point's misfit is capped at this distance (metres)

    Returns
    -------
    start : ndarray (J, 3), the pose with the limb moved
    joints : tuple of int, the moved joints (middle, end and the end's followers)
    """
    x = np.ascontiguousarray(x, dtype=np.float64)
    cluster = np.ascontiguousarray(cluster, dtype=np.float64)
    own = np.zeros((0, 3)) if own is None else np.ascontiguousarray(own, dtype=np.float64)
    k = limbs_by_distance(x, cluster)[0] if limb is None else limb
    (r, m, e), extra = LIMBS[k]
    out = np.empty_like(x)
    _bend_limb(x, cluster, own, r, m, e, int(_LIMB_TABLE[k, 3]), float(radii[0]), float(radii[1]), float(tau), out)
    return out, (m, e) + tuple(extra)
