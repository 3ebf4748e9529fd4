"""The optimiser: the 3-step loop of section 4.1 (correspondences, gradient step, projections) on one frame.

:class:`Optimiser` holds the body's arrays in the form the kernels take and their work buffers;
it knows nothing of the track.  :class:`FrameFit` binds it to one frame's data, to the body's
geometry at a scale (the shape stage's :meth:`~rangetrack.tracker.shape.ShapeStage.geometry`)
and to the frame's timings: the callable every stage optimises with.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from time import perf_counter
from typing import Callable, NamedTuple

import numpy as np

from ..body.model import BodyModel
from ..camera import Intrinsics
from . import _kernels as K
from .config import TrackerConfig
from .preprocess import FrameData


class Geometry(NamedTuple):
    """The body's geometry at a scale h, as the projections take it."""

    target: np.ndarray  # (L,) float64, each link's target length, metres
    eps: np.ndarray  # (L,) float64, each link's tolerance, a fraction of its target
    radii: np.ndarray  # (C,) float64, each capsule's radius, metres


class Optimiser:
    """The 3-step loop of the ray-constrained articulated ICP for a body and a configuration.

    Parameters
    ----------
    body : BodyModel
    config : TrackerConfig (the objective's and the optimiser's constants, the constraints' switches)
    intrinsics : Intrinsics of the depth images

    Attributes
    ----------
    radii : ndarray (C,), the capsules' radii at h = 1 (the body's times ``optimiser.radius_scale``)
    link_eps : ndarray (L,), the links' tolerances (the body's times ``optimiser.link_tolerance``)
    w_data, w_prior : float, the data term's and the motion prior's weights
    work : tuple of arrays, the kernels' work buffers; after any energy or optimisation on all of a
        frame's points, ``work[2]`` and ``work[4]`` hold each point's capsule (-1: outlier) and
        signed distance for the last pose (:meth:`correspondences`)
    """

    def __init__(self, body: BodyModel, config: TrackerConfig, intrinsics: Intrinsics):
        self.config = config
        self.intrinsics = Intrinsics(*intrinsics)
        b = body
        o = config.optimiser
        self.cap_idx = np.ascontiguousarray(b.cap_idx)
        self.cap_w = np.ascontiguousarray(b.cap_w)
        self.radii = np.ascontiguousarray(b.cap_r * o.radius_scale)
        self.links = np.ascontiguousarray(b.links)
        self.link_eps = np.ascontiguousarray(b.link_tol * o.link_tolerance)
        self.pairs = np.ascontiguousarray(b.collision_pairs)
        self.samp_cap = np.ascontiguousarray(b.samples_cap)
        n_samp = len(b.samples_t)
        self.sidx = np.zeros((n_samp, 6), np.int64)
        self.scoef = np.zeros((n_samp, 6))
        self.sn = np.zeros(n_samp, np.int64)
        K.sample_coefs(self.cap_idx, self.cap_w, self.samp_cap, np.ascontiguousarray(b.samples_t),
                       self.sidx, self.scoef, self.sn)
        self.work = K.make_work(b.n_joints, len(b.cap_r), max(1, config.max_points))
        arms = [k for k, n in enumerate(b.cap_names) if n.endswith(("_upper_arm", "_forearm", "_palm"))]
        self.z_footprint = np.zeros(len(b.cap_r))
        self.z_footprint[arms if o.zsurface_footprint_arms else slice(None)] = o.zsurface_footprint
        self._no_footprint = np.zeros(len(b.cap_r))
        self.footprint_on = True
        """Whether this frame's Z-surface looks across the capsules' discs (``z_footprint``); the
        tracker sets it per frame (``optimiser.zsurface_footprint_cut_only``)."""
        self.w_data = 1.0 / (2.0 * config.objective.sigma_data ** 2)
        self.w_prior = 1.0 / config.objective.sigma_motion ** 2

    @property
    def _footprint(self) -> np.ndarray:
        """The capsules' Z-surface footprints (``z_footprint``) on a frame ``footprint_on``, else 0."""
        return self.z_footprint if self.footprint_on else self._no_footprint

    def energy(self, x: np.ndarray, x_prior: np.ndarray, points: np.ndarray, radii: np.ndarray) -> float:
        """E = -G (without log P(m)) of ``x`` on ``points`` (N, 3), the motion prior measured from
        ``x_prior`` (``x`` itself: the data term alone); leaves ``x``'s correspondences in the
        work arrays."""
        ob = self.config.objective
        return K.energy(x, np.ascontiguousarray(x_prior), points, self.cap_idx, self.cap_w, radii,
                        ob.outlier_distance, ob.outlier_distance_z2, self.w_data, self.w_prior, self.work)

    def energy_from_last(self, x: np.ndarray, x_prior: np.ndarray, points: np.ndarray, step: int = 1) -> float:
        """:meth:`energy` of ``x`` on ``points[::step]``, from the correspondences last computed for
        ``x`` on all of ``points`` (an optimisation on them leaves its pose's in the work arrays):
        the same value, without another pass over the capsules."""
        ob = self.config.objective
        return K.subsample_energy(x, x_prior, points, self.work[2], self.work[4], step, ob.outlier_distance,
                                  ob.outlier_distance_z2, self.w_data, self.w_prior)

    def correspondences(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The last pose's correspondences on the first ``n`` points: each point's capsule (n,)
        int64 (-1: outlier) and signed distance to its surface (n,) float64, metres."""
        return self.work[2][:n], self.work[4][:n]

    def optimize(self, x0: np.ndarray, x_prior: np.ndarray, fd: FrameData, geometry: Geometry, n_iter: int,
                 timings: dict | None = None, points: np.ndarray | None = None, check_iter: int = -1,
                 abort_energy: float = np.inf) -> tuple[np.ndarray, float]:
        """Run the 3-step loop from ``x0`` on ``points`` (default all of the frame's); return the
        pose and its energy (-G without log P(m)) on those points.  If the energy after
        ``check_iter`` iterations exceeds ``abort_energy``, stop there and return inf.  With
        ``timings`` (a dict), the stages run as separate kernel calls, each timed into it."""
        c = self.config
        o = c.optimiser
        ob = c.objective
        pts = fd.points if points is None else points
        z_rad = max(1, int(round(o.zsurface_window * fd.inside.shape[1] / 320.0)))
        k = self.intrinsics
        target, eps, radii = geometry
        coll = np.maximum(radii, 0.0) * o.collision_radius_factor  # (a blind capsule's centre line: .occlusion.blinded)
        x = np.array(x0, dtype=np.float64)
        xp = np.ascontiguousarray(x_prior, dtype=np.float64)
        if timings is None:
            e = K.optimize(
                x, xp, pts, self.cap_idx, self.cap_w, radii, coll, self.links, target,
                eps, self.pairs, self.sidx, self.scoef, self.sn, self.samp_cap, fd.inside_ds, fd.labels_ds, fd.table_ds,
                fd.ds, fd.dt_factor, fd.inside, fd.depth_mm, z_rad, k.fx, k.fy, k.cx, k.cy, n_iter, o.step_size, o.momentum,
                o.relaxation, ob.outlier_distance, ob.outlier_distance_z2, self.w_data, self.w_prior, o.zsurface_tolerance,
                o.zsurface_tolerance_z2, o.zsurface_max_push, o.silhouette_tolerance / fd.ds,
                True, c.self_collision, c.silhouette, c.zsurface, self.work, check_iter, abort_energy, o.final_link_cycles,
                self._footprint,
            )
            return x, float(e)
        return x, self._optimize_timed(x, xp, fd, pts, radii, coll, target, eps, n_iter, z_rad, timings, check_iter,
                                       abort_energy)

    def _optimize_timed(self, x, xp, fd, pts, radii, coll, target, eps, n_iter, z_rad, timings, check_iter,
                        abort_energy) -> float:
        """The same loop as :func:`_kernels.optimize`, stage by stage, timing each stage."""
        c = self.config
        o = c.optimiser
        ob = c.objective
        k = self.intrinsics
        a, b, cc, ct, cs, grad, hdiag, x_prev, vel, ti, tc, p0, p1, p2, p3 = self.work
        x_prev[:] = x

        def tick(name, t0):
            t1 = perf_counter()
            timings[name] = timings.get(name, 0.0) + (t1 - t0)
            return t1

        t = perf_counter()
        for it in range(n_iter):
            K.endpoints(x, self.cap_idx, self.cap_w, a, b)
            e = K.correspond(pts, a, b, radii, ob.outlier_distance, ob.outlier_distance_z2, cc, ct, cs)
            t = tick("correspondence", t)
            if it == check_iter and self.w_data * e + self.w_prior * K.prior_energy(x, xp) > abort_energy:
                return np.inf
            K.gradient(pts, a, b, self.cap_idx, self.cap_w, cc, ct, cs, x, xp, self.w_data, self.w_prior,
                       grad, hdiag, ti, tc)
            K.momentum_step(x, x_prev, grad, hdiag, o.step_size, o.momentum, vel)
            t = tick("gradient", t)
            K.project_links(x, self.links, target, eps, o.relaxation)
            t = tick("links", t)
            if c.self_collision:
                K.project_collisions(x, self.cap_idx, self.cap_w, coll, self.pairs, o.relaxation, ti, tc, a, b)
                t = tick("collision", t)
            if c.silhouette:
                K.project_silhouette(x, self.sidx, self.scoef, self.sn, fd.inside_ds, fd.labels_ds, fd.table_ds,
                                     fd.ds, fd.dt_factor, k.fx, k.fy, k.cx, k.cy, o.silhouette_tolerance / fd.ds,
                                     o.relaxation, p0)
                t = tick("silhouette", t)
            if c.zsurface:
                K.project_zsurface(x, self.sidx, self.scoef, self.sn, self.samp_cap, radii, fd.inside,
                                   fd.depth_mm, z_rad, k.fx, k.fy, k.cx, k.cy, o.zsurface_tolerance,
                                   o.zsurface_tolerance_z2, o.zsurface_max_push, o.relaxation, p0,
                                   self._footprint)
                t = tick("zsurface", t)
        for _ in range(o.final_link_cycles):
            if K.project_links(x, self.links, target, eps, 0.0) == 0:
                break
        K.endpoints(x, self.cap_idx, self.cap_w, a, b)
        e = K.correspond(pts, a, b, radii, ob.outlier_distance, ob.outlier_distance_z2, cc, ct, cs)
        tick("correspondence", t)
        return float(self.w_data * e + self.w_prior * K.prior_energy(x, xp))


@dataclass(frozen=True)
class FrameFit:
    """The optimiser bound to one frame: what the acquisition and the search optimise with.

    Attributes
    ----------
    optimiser : Optimiser
    fd : FrameData, the frame
    geometry : (scale) -> Geometry, the body's geometry at a scale h (the shape stage's)
    timings : dict or None, the frame's per-stage timings (``config.timing``), None: the fused loop
    """

    optimiser: Optimiser
    fd: FrameData
    geometry: Callable[[float], Geometry]
    timings: dict | None = None

    def optimize(self, x0: np.ndarray, x_prior: np.ndarray, scale: float, n_iter: int,
                 points: np.ndarray | None = None, check_iter: int = -1,
                 abort_energy: float = np.inf) -> tuple[np.ndarray, float]:
        """:meth:`Optimiser.optimize` on the frame at scale h = ``scale``: (pose, energy)."""
        return self.optimiser.optimize(x0, x_prior, self.fd, self.geometry(scale), n_iter, self.timings, points,
                                       check_iter, abort_energy)

    def energy(self, x: np.ndarray, x_prior: np.ndarray, scale: float) -> float:
        """:meth:`Optimiser.energy` on all of the frame's points, the capsules at scale h."""
        return self.optimiser.energy(x, x_prior, self.fd.points, self.geometry(scale).radii)

    def energy_from_last(self, x: np.ndarray, x_prior: np.ndarray, step: int = 1) -> float:
        """:meth:`Optimiser.energy_from_last` on the frame's points."""
        return self.optimiser.energy_from_last(x, x_prior, self.fd.points, step)

    def correspondences(self) -> tuple[np.ndarray, np.ndarray]:
        """The last pose's correspondences on all of the frame's points (:meth:`Optimiser.correspondences`)."""
        return self.optimiser.correspondences(len(self.fd.points))

    def untimed(self) -> "FrameFit":
        """The same, always the fused loop (the proposals are not timed by stage)."""
        return self if self.timings is None else replace(self, timings=None)
