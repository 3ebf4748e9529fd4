"""The floor: a RANSAC plane fit on back-projected points, and the height of points above it."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Plane(NamedTuple):
    """A plane ``height(p) = normal . p + offset`` in the camera frame.

    Attributes
    ----------
    normal : ndarray (3,) float64, unit, pointing up (away from the floor, towards the camera)
    offset : float, metres; the camera's height above the plane
    inliers : int, points within the inlier distance when it was fitted
    """

    normal: np.ndarray
    offset: float
    inliers: int

    def height_m(self, points_cam: np.ndarray) -> np.ndarray:
        """Signed height above the plane, metres, of ``points_cam (..., 3)`` in the camera frame."""
        return points_cam @ self.normal.astype(points_cam.dtype) + np.asarray(self.offset, points_cam.dtype)


def _planes_from_triplets(p0, p1, p2):
    n = np.cross(p1 - p0, p2 - p0)
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 1e-9
    n = n / np.where(ok, norm, 1.0)[:, None]
    # orient "up": in the camera frame y points down, so up has a negative y component
    flip = n[:, 1] > 0
    n[flip] *= -1
    d = -np.einsum("ij,ij->i", n, p0)
    return n, d, ok


def _refine(points, normal, offset, inlier_m):
    """Least-squares plane through the inliers of ``(normal, offset)``; returns (normal, offset, count).

    Two passes: the second keeps points within three robust sigmas of the first fit, so that
    clutter inside the RANSAC band (a wall's foot, a shoe) does not tilt the plane.
    """
    n, d = normal, offset
    band = inlier_m
    for _ in range(2):
        resid = points @ n + d
        inl = np.abs(resid) < band
        if inl.sum() < 3:
            break
        q = points[inl]
        centre = q.mean(axis=0)
        _, _, vt = np.linalg.svd(q - centre, full_matrices=False)
        n = vt[2] if vt[2][1] <= 0 else -vt[2]
        d = -float(n @ centre)
        resid = q @ n + d
        sigma = 1.4826 * np.median(np.abs(resid - np.median(resid)))
        band = min(inlier_m, max(3.0 * sigma, 1e-3))
    count = int((np.abs(points @ n + d) < inlier_m).sum())
    return n, d, count


def fit_floor_plane(
    points_cam: np.ndarray,
    rng: np.random.Generator,
    iterations: int = 128,
    inlier_m: float = 0.03,
    max_tilt_deg: float = 50.0,
    min_camera_height_m: float = 0.2,
    min_inlier_fraction: float = 0.05,
    prior: Plane | None = None,
    seed_mask: np.ndarray | None = None,
) -> Plane | None:
    """RANSAC (MSAC) fit of the floor: the near-horizontal plane below the camera that explains most points.

    Parameters
    ----------
    points_cam : ndarray (N, 3) float, camera frame, metres (valid measurements only)
    rng : numpy Generator
    iterations : int, random triplets tried
    inlier_m : float, inlier distance, metres
    max_tilt_deg : float
        Largest angle between the plane's normal and the camera's up (-y): walls (normal along
        z or x) and steep surfaces are never the floor, whatever the camera's tilt.
    min_camera_height_m : float
        The camera must be at least this far above the plane (excludes ceilings and table tops
        at the camera's height).
    min_inlier_fraction : float
        Below this fraction of inliers no floor is reported (the floor is not in view).
    prior : Plane or None
        The current floor, tried as one more hypothesis so a refit never makes it worse.
    seed_mask : ndarray (N,) bool or None
        The points hypotheses are drawn from (all when None); every hypothesis is scored on all
        points. When the floor fills only the bottom rows of the image, three random points
        rarely all lie on it: drawing from the bottom rows finds it.

    Returns
    -------
    Plane or None
    """
    pts = np.ascontiguousarray(points_cam, dtype=np.float64)
    n_pts = len(pts)
    if n_pts < 50:
        return None
    pool = np.flatnonzero(seed_mask) if seed_mask is not None else np.arange(n_pts)
    if len(pool) < 3:
        pool = np.arange(n_pts)
    idx = pool[rng.integers(0, len(pool), size=(iterations, 3))]
    normals, offsets, ok = _planes_from_triplets(pts[idx[:, 0]], pts[idx[:, 1]], pts[idx[:, 2]])
    ok &= -normals[:, 1] >= np.cos(np.radians(max_tilt_deg))
    ok &= offsets >= min_camera_height_m
    if prior is not None:
        normals = np.vstack([normals, prior.normal[None]])
        offsets = np.append(offsets, prior.offset)
        ok = np.append(ok, True)
    if not ok.any():
        return None
    normals, offsets = normals[ok], offsets[ok]
    resid = np.abs(pts @ normals.T + offsets)
    counts = (resid < inlier_m).sum(axis=0)
    # MSAC: score inliers by their residual, so that of two planes through the floor band the
    # one through its middle wins (a grazing floor constrains the tilt weakly)
    cost = np.minimum(resid, inlier_m).__pow__(2).sum(axis=0)
    best = int(np.argmin(cost))
    if counts[best] < min_inlier_fraction * n_pts:
        return None
    n, d, count = _refine(pts, normals[best], float(offsets[best]), inlier_m)
    if -n[1] < np.cos(np.radians(max_tilt_deg)) or d < min_camera_height_m or count < counts[best]:
        n, d, count = normals[best], float(offsets[best]), int(counts[best])
    return Plane(np.asarray(n, np.float64), float(d), int(count))
