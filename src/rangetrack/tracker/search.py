"""The per-frame search while tracking: the smooth update's candidates, optimised and compared by the objective.

The paper's loop (section 4): the smooth update (m = 0) from the previous pose, then the
candidates of every enabled generator (:data:`rangetrack.tracker.proposals.GENERATORS`), each
optimised for its proposal's budget; the best objective G wins, a feasible pose before any other.
"""

from __future__ import annotations

import math
from time import perf_counter
from typing import NamedTuple

import numpy as np

from ..body import trunk_twist
from ..body.model import hip_extension
from .config import TrackerConfig
from .optimiser import FrameFit
from .proposals import GENERATORS, N_PROPOSALS, Candidate, Generator, ProposalContext, facing_term


class JumpPriors(NamedTuple):
    """The switching variable's log-probabilities (eq. (3)'s log P(m))."""

    log_p0: float  # log P(m = 0) = log(1 - jump_probability)
    log_pm: float  # log P(m) of a library jump: the jump probability spread over the library
    jump_cost: float  # log_p0 - log_pm: a jump's -log P(m), over staying put

    @classmethod
    def of(cls, jump_probability: float) -> "JumpPriors":
        log_p0 = math.log(1.0 - jump_probability)
        log_pm = math.log(jump_probability / N_PROPOSALS)
        return cls(log_p0, log_pm, log_p0 - log_pm)


class Searcher:
    """The search of one configuration: the generators it runs and each proposal number's
    budget, decided once.

    Parameters
    ----------
    config : TrackerConfig
    """

    def __init__(self, config: TrackerConfig):
        self.config = config
        self.priors = JumpPriors.of(config.objective.jump_probability)
        self.generators: tuple[Generator, ...] = tuple(g for g in GENERATORS if g.enabled(config))
        #: (iterations, early-check iteration) of each proposal number
        self.budgets = {m: g.budget(config, m) for g in GENERATORS for m in g.numbers}

    def search(self, fit: FrameFit, prev: np.ndarray, scale: float, ctx: ProposalContext,
               timings: dict) -> tuple[np.ndarray, float, int]:
        """The frame's pose (J, 3), objective G and winning proposal number, from the previous
        pose ``prev`` at scale h: the smooth update, then every generator's candidates (in the
        table's order: some read or update the state they own, ``ctx.state``) and the best of all
        (:func:`best_candidate`); ``timings["proposals"]`` is the time of the candidates, when any.
        On a frame with a facing estimate (``ctx.facing``) every pose's G has its evidence
        (:func:`.proposals.facing_term`)."""
        x, e = fit.optimize(prev, prev, scale, self.config.search.iterations)
        facing = ctx.facing
        bonus = None if facing is None or not self.config.detector.facing_weight else (
            lambda xm: facing_term(facing, self.config.detector.facing_weight, self.config.detector.facing_gain, xm))
        g0 = -e + self.priors.log_p0 + (0.0 if bonus is None else bonus(x))
        tp = perf_counter()
        candidates = []
        for g in self.generators:
            candidates += g.candidates(ctx, x, prev)
        if not candidates:
            return x, g0, 0
        best = best_candidate(fit, self.config, self.budgets, candidates, x, prev, g0, scale, bonus)
        timings["proposals"] = perf_counter() - tp
        return best


def feasible(c: TrackerConfig, x: np.ndarray) -> bool:
    """False for a trunk twisted beyond ``search.twist_cos_min`` (anatomically impossible); always
    True without ``jumps`` (the check chooses between candidates: part of the jumps)."""
    if not c.jumps:
        return True
    e = c.search.hip_extension_max_deg
    if e is not None and hip_extension(x) > e:
        return False
    t = c.search.twist_cos_min
    return t is None or trunk_twist(x) >= t


def best_candidate(fit: FrameFit, c: TrackerConfig, budgets: dict, candidates: list[Candidate], x: np.ndarray,
                   prev: np.ndarray, g0: float, scale: float, bonus=None) -> tuple[np.ndarray, float, int]:
    """The frame's best pose, objective G and proposal number among the smooth update ``x``
    (objective ``g0``, from the previous pose ``prev``; its correspondences the last computed)
    and ``candidates``, each optimised for its proposal's budget (``budgets``: m -> (iterations,
    early-check iteration)), a feasible pose before any other.

    Proposals are optimised on a subsample (at most ``search.proposal_points``), then scored on
    all points; one still far worse than the smooth update after a few iterations is dropped
    there (``search.proposal_abort_margin``).  ``bonus``: None or a callable, pose (J, 3) -> a
    term every candidate's G gains (the facing evidence; ``g0`` has it already)."""
    s = c.search
    fd = fit.fd
    fit = fit.untimed()
    sub_step = max(1, -(-len(fd.points) // s.proposal_points))
    sub = np.ascontiguousarray(fd.points[::sub_step])
    abort = np.inf
    best_x, best_g, best_m, best_ok = x, g0, 0, feasible(c, x)
    if s.proposal_abort_margin is not None:
        # the smooth update's energy on the subsample, from its last correspondences (on all points)
        e0 = fit.energy_from_last(x, prev, sub_step)
        abort = e0 + s.proposal_abort_margin * len(sub)
    for m, start, prior, logp in candidates:
        n_it, check = budgets[m]
        xm, e_sub = fit.optimize(start, prior, scale, n_it, sub, check, abort)
        if not np.isfinite(e_sub):
            continue
        em = fit.energy(xm, prior, scale)
        g = -em + logp + (0.0 if bonus is None else bonus(xm))
        ok = feasible(c, xm)
        if (ok, g) > (best_ok, best_g):
            best_x, best_g, best_m, best_ok = xm, g, m, ok
    return best_x, best_g, best_m
