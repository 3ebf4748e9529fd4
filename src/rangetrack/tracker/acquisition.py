"""(Re-)acquisition: the person found anew, in a new track or after a lost one.

The starts (the reset pose's placements on the data, the whole body fitted to each set of
detections), each at each candidate scale h, are optimised and compared by the objective (a
feasible pose before any other); the winner may be turned round by its knees and refined by
rounds of the jump library (:func:`acquire`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..body.fit import pose_from_joints, scale_from_joints
from ..body.model import BodyModel, knee_flexion, turn_round
from .config import AcquisitionConstants, DetectorConstants, TrackerConfig
from .optimiser import FrameFit
from .placement import Placer
from .proposals import (N_PROPOSALS, REFIT_PROPOSAL, Limbs, arm_start, detection_targets, facing_logit, facing_term,
                        limb_starts)
from .scale import acquisition_scales
from .search import JumpPriors, feasible


class Acquired(NamedTuple):
    """An acquisition's result."""

    x: np.ndarray  # (J, 3) float64, the pose, camera frame, metres
    g: float  # its objective G
    m: int  # the proposal number of its start: 0 the reset pose, REFIT_PROPOSAL the detections' fit
    h: float  # the body scale h it was acquired at


def detection_sets(own: np.ndarray | None, d: DetectorConstants, a: AcquisitionConstants) -> list[np.ndarray]:
    """The frame's detections (n, 5) whose fits start an acquisition: those at least
    ``d.min_confidence`` confident, and all at least ``a.min_confidence`` (when that keeps
    more); none without detections."""
    if own is None or not len(own):
        return []
    sets = []
    confident = own[own[:, 4] >= d.min_confidence]
    if len(confident):
        sets.append(confident)
    if a.min_confidence < d.min_confidence and len(own) > len(confident):
        sets.append(own)
    return sets


def acquire(fit: FrameFit, c: TrackerConfig, body: BodyModel, placer: Placer, own_detections: np.ndarray | None,
            priors: JumpPriors, limbs: Limbs, cut: bool = False, facing=None) -> Acquired:
    """The best pose, objective, proposal number and scale h over the reset pose's placements
    and the detections' poses (``own_detections`` (n, 5), the detector's of the frame, or
    None), at each candidate scale; then :func:`facing_by_knees` and, with ``jumps`` and
    ``acquisition_rounds``, :func:`refine`.  ``cut``: the person's outline ends on something
    nearer (:func:`.occlusion.front_occluder`), so the body is cut off there.  A person cut off
    (several candidate scales) is also placed tipped (``acquisition.truncated_pitches_deg``) and
    seated (``acquisition.truncated_seated_pitches_deg``).  ``facing``: the frame's facing estimate
    (:class:`rangetrack.detector.facing.Facing`, with ``facing``) or None; with it every start's G
    has its evidence (:func:`.proposals.facing_term`), a start whose facing the estimate gives at
    most ``acquisition.facing_turn`` (calibrated, :func:`.proposals.facing_logit`) is tried turned
    round as well, and the reset pose upside down as well where the estimate says so (more
    likely than not)."""
    a = c.acquisition
    gain = c.detector.facing_gain
    turn_below = math.log(a.facing_turn / (1.0 - a.facing_turn))

    def oriented(x0: np.ndarray) -> list[np.ndarray]:
        if facing is None or not facing_logit(facing, gain, x0) <= turn_below:
            return [x0]
        return [x0, turn_round(x0)]

    def bonus(x: np.ndarray) -> float:
        return facing_term(facing, a.facing_weight, gain, x)

    fd = fit.fd
    # h from the silhouette's metric height (the person may have changed); several placements
    # of the reset pose (top at the silhouette's top or centroid at the points' centroid;
    # nearer or farther: data only pull what lies within the outlier distance), for each
    # candidate scale; keep the best (a feasible pose, i.e. one with an untwisted trunk, before
    # any other)
    best_x, best_g, best_m, best_h, best_ok = None, -np.inf, 0, 1.0, False
    scales0, cut_off = acquisition_scales(fd, placer.stats(fd), placer.intrinsics.fy, body.height, c.scale,
                                          a.truncated_scale_factors, cut, a.truncated_below, a.truncated_scales)
    placements = ((True, 0.0, 0.0, False), (True, -0.08, 0.0, False), (True, 0.08, 0.0, False),
                  (False, 0.0, 0.0, False))
    if cut_off:
        # cut off: near the camera, which may look down or up at the person, who may be seated
        placements += tuple((True, 0.0, p, False) for p in a.truncated_pitches_deg)
        placements += tuple((True, 0.0, p, True) for p in a.truncated_seated_pitches_deg)
    orientations = (0, 1) if facing is not None and facing.inverted > 0.5 else (0,)
    for h in scales0:
        for top, dz, pitch, sit in placements:
            for orientation in orientations:
                if orientation and (pitch or sit):
                    continue
                x0s = oriented(placer.reset_on(fd, h, orientation, top=top, dz=dz * h, pitch_deg=pitch, sit=sit))
                for x0 in x0s:
                    x, e = fit.optimize(x0, x0, h, a.init_iterations)
                    ok = feasible(c, x)
                    g = -e + priors.log_p0 + bonus(x)
                    if (ok, g) > (best_ok, best_g):
                        best_x, best_g, best_h, best_ok = x, g, h, ok
    for det in detection_sets(own_detections, c.detector, a):
        # the whole body fitted to the detected joints, at each candidate scale
        targets = detection_targets(det)
        scales = scales0
        # the silhouette's height measures h only for an upright person seen whole
        # (seen whole, by the links along the body: side-on the detector puts both sides together)
        h_det = (scale_from_joints(body, targets) if cut_off else
                 scale_from_joints(body, targets, lengthwise=a.detector_scale_lengthwise) if a.detector_scale else None)
        if h_det is not None:
            # a person cut off by the image's edge (several scales: the silhouette's height is a
            # lower bound) may be larger still, and one bending, sitting or lying is not as tall
            # in the image as upright
            lo, hi = c.scale.min, c.scale.max
            if cut_off and a.truncated_scales is not None:
                # an adult's size among the absolute candidates: the detections of a body cut at
                # the chest or folded at a desk measure its few visible links short
                lo, hi = min(scales0), max(scales0)
            scales = sorted(set(scales) | {float(np.clip(h_det, lo, hi))})
        # a jump away from the reset pose: log P(m) = log(jump_probability * mean confidence)
        log_pm = math.log(c.objective.jump_probability * float(np.clip(det[:, 4].mean(), 1e-6, 1.0)))
        for h in scales:
            x0 = pose_from_joints(body, targets, h)
            if x0 is None:
                break
            for x0 in oriented(x0):
                x, e = fit.optimize(x0, x0, h, a.init_iterations)
                ok = feasible(c, x)
                g = -e + log_pm + bonus(x)
                if (ok, g) > (best_ok, best_g):
                    best_x, best_g, best_m, best_h, best_ok = x, g, REFIT_PROPOSAL, h, ok
    if a.knees is not None and best_x is not None:
        best_x, best_g = facing_by_knees(fit, c, best_x, best_g, best_h, facing)
    if c.jumps and c.acquisition_rounds > 0:
        best_x, best_g = refine(fit, c, body, limbs, priors, best_x, best_h)
    return Acquired(best_x, best_g, best_m, best_h)


def facing_by_knees(fit: FrameFit, c: TrackerConfig, x: np.ndarray, g: float, scale: float,
                    facing=None) -> tuple[np.ndarray, float]:  # fmt: skip
    """The acquired pose ``x`` (objective ``g``) or, if its knees bend backwards, the pose
    turned round (:func:`rangetrack.body.model.turn_round`: the same capsules, the other
    labels), when that, optimised, fits better and bends its knees forwards (both by at least
    ``acquisition.knees``, :func:`rangetrack.body.model.knee_flexion`).  A front-back
    symmetric body fits both facings about equally; the knees tell them apart.  With a facing
    estimate (``facing``) its evidence counts in the comparison too."""
    knees = c.acquisition.knees
    if knee_flexion(x) > -knees:
        return x, g
    xt0 = turn_round(x)
    xt, et = fit.optimize(xt0, xt0, scale, c.acquisition.init_iterations)
    e = fit.energy(x, x, scale)
    w, k = c.acquisition.facing_weight, c.detector.facing_gain
    gain = e - et + facing_term(facing, w, k, xt) - facing_term(facing, w, k, x)
    if gain > 0.0 and knee_flexion(xt) >= knees and feasible(c, xt):
        return xt, g + gain
    return x, g


def refine(fit: FrameFit, c: TrackerConfig, body: BodyModel, limbs: Limbs, priors: JumpPriors, x: np.ndarray,
           scale: float) -> tuple[np.ndarray, float]:
    """Greedy rounds (``acquisition_rounds``) of the jump library on an acquired pose ``x``.

    In each round the pose itself, each arm configuration of the library and the limb proposal
    (for the largest cluster the pose leaves unexplained) are optimised
    ``acquisition.round_iterations`` from their own starts, and the one that fits the points
    best becomes the pose (the data term on all points, plus a jump's -log P(m) for the
    proposals: at acquisition there is no previous pose).  A round the pose itself wins ends
    them.  Returns the pose and its objective G (that data term's negative plus log P(m))."""
    n_iter = c.acquisition.round_iterations
    points = fit.fd.points
    for _ in range(c.acquisition_rounds):
        starts = [arm_start(body, m, x, scale) for m in range(1, N_PROPOSALS)]
        if c.limb_proposals:
            fit.energy(x, x, scale)  # the cluster is the one x leaves unexplained
            corr_cap, corr_sdf = fit.correspondences()
            starts += [start for start, _ in limb_starts(x, points, corr_cap, corr_sdf, scale, limbs, c.proposals,
                                                         c.objective.outlier_distance)]
        # the pose itself gets as many more iterations as each proposal (a fair comparison)
        x, _ = fit.optimize(x, x, scale, n_iter)
        e_best, won = fit.energy_from_last(x, x), False
        for start in starts:
            xm, _ = fit.optimize(start, start, scale, n_iter)
            em = fit.energy_from_last(xm, xm) + priors.jump_cost
            if em < e_best and feasible(c, xm):
                x, e_best, won = xm, em, True
        if not won:
            break
    return x, -e_best + priors.log_p0
