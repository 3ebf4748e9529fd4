"""The tracker's proposals (the switching variable m of sections 3.3 and 4, and beyond), one generator per kind.

Each frame, after the smooth update ``x`` (m = 0) from the previous pose ``prev``, every
generator of :data:`GENERATORS` that its configuration enables (:attr:`Generator.enabled`,
decided once per tracker) proposes its candidates for the frame, in the table's order; each
candidate is then optimised for its generator's budget of iterations from its start, with the
motion prior measured from its prior, and scored by G plus its log P(m).  A generator that
does not fire on a frame proposes nothing.

A generator sees the frame through a :class:`ProposalContext` (the frame's data and scale, the
optimiser's correspondences of the smooth update, the reset pose's placement, the frame's
detections) and owns its state in :class:`ProposalState`, which lasts between frames: the
schedule reads the frame count, the relabelling restarts the feet's facing cue of each half it
proposes to relabel, the walking direction reads the hips' history, the trunk proposal counts
down its wait.  :meth:`ProposalState.after_frame` updates that state with the frame's winner.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np

from ..body import arm_proposal
from ..body.fit import pose_from_joints
from ..body.model import JI, LIMB_CHILDREN, RESET_ROTATIONS, BodyModel, body_frame, facing_cues, rigid_trunk
from ..body.model import swap_sides, turn_round
from ..detector.facing import lateral_axis
from ..errors import InputError
from ..joints import JOINT_INDEX, N_JOINTS
from .config import ProposalConstants, TrackerConfig
from .arm_reacquisition import arm_capsules, arm_reacquisition_starts
from .optimiser import FrameFit
from .unexplained import LEG_CAPSULES, limb_to_cluster, limbs_by_distance, unexplained_cluster

#: Jump library: m = 1..6 move one arm (left 1-3, right 4-6) to a configuration of
#: :data:`rangetrack.body.ARM_CONFIGURATIONS`; m = 7 resets the whole body onto the data (upright
#: or upside down, each orientation a candidate: :data:`rangetrack.body.model.RESET_ROTATIONS`).
N_PROPOSALS = 7
#: Proposal number of the reset (the last of the library).
RESET_PROPOSAL = N_PROPOSALS
#: Proposal number of a body-part detection update.
DETECTION_PROPOSAL = 8
#: Proposal number of the data-driven limb proposal (:mod:`rangetrack.tracker.unexplained`).
LIMB_PROPOSAL = 9
#: Proposal number of relabelling the legs or the arms (left and right exchanged) when the feet
#: point backwards (:func:`rangetrack.body.model.toe_facing`).
RELABEL_PROPOSAL = 10
#: Proposal number of the rigid reference trunk (:func:`rangetrack.body.model.rigid_trunk`).
TRUNK_PROPOSAL = 11
#: Proposal number of the pose turned round to face where it walks
#: (:func:`rangetrack.body.model.turn_round`).
WALK_PROPOSAL = 12
#: Proposal number of the body-part detector's limb proposals (:mod:`rangetrack.detector`): a
#: limb (or the head) moved onto its detected joints.
DETECTOR_PROPOSAL = 13
#: Proposal number of the whole body fitted to the detector's joints.
REFIT_PROPOSAL = 14
#: Proposal number of the pose turned round (:func:`rangetrack.body.model.turn_round`) where the
#: facing estimate (:mod:`rangetrack.detector.facing`) confidently disagrees with the smooth update.
MIRROR_PROPOSAL = 15
#: Proposal number of an arm re-acquired (:mod:`rangetrack.tracker.arm_reacquisition`).
ARM_REACQUIRE_PROPOSAL = 16

#: The chains a detector proposal moves as one: a limb's joints, root first, or the head.
DETECTOR_GROUPS: tuple[tuple[int, ...], ...] = tuple(
    tuple(JOINT_INDEX[n] for n in names) for names in (
        ("head",),
        ("left_shoulder", "left_elbow", "left_hand"), ("right_shoulder", "right_elbow", "right_hand"),
        ("left_hip", "left_knee", "left_foot"), ("right_hip", "right_knee", "right_foot"),
    )
)  # fmt: skip

#: The joints an arm proposal moves, and its shoulder, by proposal number.
_ARM_JOINTS = {m: (JOINT_INDEX[f"{side}_elbow"], JOINT_INDEX[f"{side}_hand"])
               for m, side in zip(range(1, 7), ["left"] * 3 + ["right"] * 3)}
_SHOULDER = {m: JOINT_INDEX[f"{side}_shoulder"] for m, side in zip(range(1, 7), ["left"] * 3 + ["right"] * 3)}


class Candidate(NamedTuple):
    """One proposal of a frame, to be optimised and scored."""

    m: int  # proposal number (:class:`rangetrack.tracker.Pose` ``proposal``)
    start: np.ndarray  # (J, 3) float64, camera frame, metres: where the optimisation starts
    prior: np.ndarray  # (J, 3) float64: x_prior, the motion prior's centre (the start: no prior)
    log_pm: float  # log P(m)


@dataclass
class ProposalState:
    """What the generators remember between frames (a tracker's, forgotten by its reset).

    Attributes
    ----------
    toe_cue : ndarray (2,), running means of :func:`rangetrack.body.model.toe_facing`: hips,
        shoulders (the relabelling's cue)
    trunk_wait : int, frames until the next trunk proposal may come
    hips : deque of ndarray (3,), the hips' centres of the last ``proposals.walk_frames`` frames
        (the walking direction's)
    mirror_cue : float, the facing estimate's accumulated log-odds that the track faces the wrong
        way (the mirror proposal's cue)
    """

    walk_frames: int
    toe_cue: np.ndarray = field(default_factory=lambda: np.zeros(2))
    mirror_cue: float = 0.0
    trunk_wait: int = 0
    hips: collections.deque = field(init=False)

    def __post_init__(self):
        self.hips = collections.deque(maxlen=max(1, self.walk_frames))

    def restart(self) -> None:
        """A new track (an acquisition): no hips' history, no facing cue."""
        self.hips.clear()
        self.toe_cue[:] = 0.0
        self.mirror_cue = 0.0

    def after_frame(self, c: TrackerConfig, x: np.ndarray, m: int) -> None:
        """The frame's pose ``x`` (J, 3), won by proposal ``m``: a trunk proposal that won may come
        again at once; the hips' history; with the relabelling, the feet's facing cue: running
        means kept while the body is upright, restarted otherwise, and after a relabelling, a
        turn or a reset (new labels)."""
        if m == TRUNK_PROPOSAL:
            self.trunk_wait = 0
        if m in (MIRROR_PROPOSAL, WALK_PROPOSAL, RELABEL_PROPOSAL, RESET_PROPOSAL, REFIT_PROPOSAL):
            self.mirror_cue = 0.0  # new labels: the evidence was against the old ones
        self.hips.append(hips_centre(x))
        p = c.proposals
        if c.jumps and p.relabel_cue is not None:
            cues = facing_cues(x)
            if m in (RELABEL_PROPOSAL, WALK_PROPOSAL, RESET_PROPOSAL, MIRROR_PROPOSAL) or not cues[2] > p.relabel_upright:
                self.toe_cue[:] = 0.0
            else:
                self.toe_cue += p.relabel_rate * (cues[:2] - self.toe_cue)


class Limbs:
    """The legs' capsules and the capsules' radii at h = 1, for the limb proposal's placements."""

    def __init__(self, body: BodyModel, radii: np.ndarray):
        self.leg_caps = {k: np.array([body.cap_names.index(n) for n in names]) for k, names in LEG_CAPSULES.items()}
        self.arm_caps = arm_capsules(body.cap_names)
        self.radii = radii


@dataclass(frozen=True)
class ProposalContext:
    """What a generator sees of the frame.

    Attributes
    ----------
    config : TrackerConfig
    body : BodyModel
    fit : FrameFit, the frame; its :meth:`~FrameFit.correspondences` are the smooth update's
        while the generators run
    scale : float, the track's h
    frame : int, the frame count since the tracker's reset (the library's schedule)
    log_p0, log_pm : float, log P(m = 0) and log P(m) of a library jump
    reset_on : (orientation) -> ndarray (J, 3), the reset pose on the frame's data at h
    limbs : Limbs
    detections : array-like (n, 5) or None, the detections given to ``Tracker.step``
    own_detections : ndarray (n, 5) or None, the body-part detector's, on the frames it ran
    state : ProposalState, the generators' own state (they update it)
    facing : Facing or None, the facing estimate (:mod:`rangetrack.detector.facing`) on the frames
        the detector ran with ``facing``, when at least ``detector.facing_confidence`` confident
    """

    config: TrackerConfig
    body: BodyModel
    fit: FrameFit
    scale: float
    frame: int
    log_p0: float
    log_pm: float
    reset_on: Callable[[int], np.ndarray]
    limbs: Limbs
    detections: object
    own_detections: np.ndarray | None
    state: ProposalState
    facing: object = None


class Generator(NamedTuple):
    """One kind of proposal: an entry of :data:`GENERATORS`.

    Attributes
    ----------
    name : str
    numbers : tuple of int, the proposal numbers m its candidates carry
    enabled : (config) -> bool, whether a tracker of that configuration runs it (decided once)
    candidates : (context, x, prev) -> list of Candidate, its candidates for the frame of the
        :class:`ProposalContext` given the smooth update ``x`` and the previous pose ``prev``
        (J, 3); empty when it does not fire
    budget : (config, m) -> (iterations, early-check iteration) of its proposal number m, -1: no
        early check
    """

    name: str
    numbers: tuple[int, ...]
    enabled: Callable[[TrackerConfig], bool]
    candidates: Callable[[ProposalContext, np.ndarray, np.ndarray], list[Candidate]]
    budget: Callable[[TrackerConfig, int], tuple[int, int]]


def hips_centre(x: np.ndarray) -> np.ndarray:
    """The midpoint (3,) of the hips of model joints ``x`` (J, 3)."""
    return 0.5 * (x[JI["left_hip"]] + x[JI["right_hip"]])


def arm_start(body: BodyModel, m: int, x: np.ndarray, scale: float) -> np.ndarray:
    """The pose ``x`` with the arm of library proposal ``m`` (1-6) moved to its configuration."""
    side = "left" if m <= 3 else "right"
    return arm_proposal(x, body, scale, side, (m - 1) % 3)


def limb_starts(x: np.ndarray, points: np.ndarray, corr_cap: np.ndarray, corr_sdf: np.ndarray, scale: float,
                limbs: Limbs, p: ProposalConstants, outlier_distance: float) -> list[tuple[np.ndarray, tuple]]:
    """The limb proposals for pose ``x`` given its correspondences on ``points`` (N, 3): each
    point's capsule ``corr_cap`` (N,) and signed distance ``corr_sdf`` (N,): the
    ``p.limb_candidates`` limbs nearest to the largest cluster of unexplained points, each bent
    into it; none when every cluster is small.  Pairs (start, indices of the joints moved)."""
    n = len(points)
    min_pts = max(p.unexplained_min_points, round(p.unexplained_min_fraction * n))
    cluster = unexplained_cluster(points, corr_cap, corr_sdf, p.unexplained_distance, p.unexplained_link, min_pts)
    if cluster is None:
        return []
    out = []
    for k in limbs_by_distance(x, cluster)[: p.limb_candidates]:
        if p.limb_placements and k in limbs.leg_caps:
            caps = limbs.leg_caps[k]
            own = points[np.isin(corr_cap, caps)]
            r = limbs.radii[caps[:2]] * scale
            out.append(limb_to_cluster(x, cluster, k, own, (r[0], r[1]), outlier_distance))
        else:
            out.append(limb_to_cluster(x, cluster, limb=k))
    return out


def as_detections(detections) -> np.ndarray:
    """``detections`` as an (n, 5) float64 array of rows (joint, x, y, z, confidence), or InputError."""
    d = np.asarray(detections, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] != 5:
        raise InputError("detections", f"shape {d.shape}, expected (n, 5) rows of (joint, x, y, z, confidence)")
    if d.size and ((d[:, 0] < 0).any() or (d[:, 0] >= N_JOINTS).any() or not np.isfinite(d).all()):
        raise InputError("detections", f"joint index outside 0..{N_JOINTS - 1} or non-finite values")
    return d


def apply_detections(x: np.ndarray, det: np.ndarray) -> np.ndarray:
    """A copy of ``x`` (J, 3) with each detected joint of ``det`` (n, 5) moved onto its
    detection, the toes with their foot."""
    out = x.copy()
    names = list(JOINT_INDEX)
    for row in det:
        j = int(row[0])
        delta = row[1:4] - out[j]
        out[j] += delta
        for child in LIMB_CHILDREN.get(names[j], ()):
            out[JI[child]] += delta  # model joints: the toes move with their foot
    return out


def detection_candidates(x: np.ndarray, prev: np.ndarray, det: np.ndarray, jump_probability: float) -> list[Candidate]:
    """Each detection of ``det`` (n, 5) is its own partial pose update (one wrong detection must
    not spoil the right ones), and all of them together is one more; log P(m) =
    log(jump_probability * mean confidence)."""
    groups = [det[k:k + 1] for k in range(len(det))]
    if len(det) > 1:
        groups.append(det)
    p = jump_probability
    out = []
    for g in groups:
        conf = float(np.clip(g[:, 4].mean(), 1e-6, 1.0))
        out.append(Candidate(DETECTION_PROPOSAL, apply_detections(x, g), apply_detections(prev, g),
                             math.log(p * conf)))
    return out


# ------------------------------------------------------------------ the generators
def _limb(ctx: ProposalContext, x: np.ndarray, prev: np.ndarray) -> list[Candidate]:
    """Every frame with a large enough cluster of unexplained points; x_prior: the previous pose
    with the moved joints at the start's."""
    out = []
    corr_cap, corr_sdf = ctx.fit.correspondences()
    for start, moved in limb_starts(x, ctx.fit.fd.points, corr_cap, corr_sdf, ctx.scale, ctx.limbs,
                                    ctx.config.proposals, ctx.config.objective.outlier_distance):
        prior = prev.copy()
        for j in moved:
            prior[j] = start[j]
        out.append(Candidate(LIMB_PROPOSAL, start, prior, ctx.log_pm))
    return out


def _scheduled(frame: int) -> int:
    """The library's proposal number scheduled for a frame (1-7)."""
    return 1 + (frame % N_PROPOSALS)


def _arm(ctx: ProposalContext, x: np.ndarray, prev: np.ndarray) -> list[Candidate]:
    """Six frames of seven, m = 1 + frame mod 7; x_prior: the same arm configuration applied to
    the previous pose."""
    m = _scheduled(ctx.frame)
    if m == RESET_PROPOSAL:
        return []
    start = arm_start(ctx.body, m, x, ctx.scale)
    prior = prev.copy()
    s = _SHOULDER[m]
    for j in _ARM_JOINTS[m]:
        prior[j] = start[j] - start[s] + prev[s]
    return [Candidate(m, start, prior, ctx.log_pm)]


def _reset(ctx: ProposalContext, x: np.ndarray, prev: np.ndarray) -> list[Candidate]:
    """The seventh frame of seven, one candidate per orientation; no motion prior."""
    if _scheduled(ctx.frame) != RESET_PROPOSAL:
        return []
    out = []
    for orientation in range(min(ctx.config.proposals.reset_orientations, len(RESET_ROTATIONS))):
        start = ctx.reset_on(orientation)
        out.append(Candidate(RESET_PROPOSAL, start, start, ctx.log_pm))
    return out


def _relabel(ctx: ProposalContext, x: np.ndarray, prev: np.ndarray) -> list[Candidate]:
    """Where the feet have pointed backwards for a while (the running mean of the hips' or the
    shoulders' facing cue below ``proposals.relabel_cue``), that half's left and right
    exchanged; the capsules are the same in space, so no jump penalty.  Side effect: each half
    proposed restarts its cue (won or lost)."""
    out = []
    cue = ctx.state.toe_cue
    for k, part in enumerate(("legs", "arms")):
        if cue[k] < ctx.config.proposals.relabel_cue:
            out.append(Candidate(RELABEL_PROPOSAL, swap_sides(x, part), swap_sides(prev, part), ctx.log_p0))
            cue[k] = 0.0
    return out


def _walk(ctx: ProposalContext, x: np.ndarray, prev: np.ndarray) -> list[Candidate]:
    """When the hips' centre has moved more than ``proposals.walk_distance`` across the spine over
    the last ``proposals.walk_frames`` frames (the state's hips history) against the upright
    body's facing, the pose turned round; no jump penalty."""
    c = ctx.config.proposals
    hips = ctx.state.hips
    if len(hips) < hips.maxlen:
        return []
    moved = hips_centre(x) - hips[0]
    if moved @ moved <= c.walk_distance ** 2:  # (across the spine it is no longer)
        return []
    axes = body_frame(x)  # rows: left, up, forward
    moved -= (moved @ axes[1]) * axes[1]
    dist = float(np.linalg.norm(moved))
    if dist <= c.walk_distance or moved @ axes[2] >= c.relabel_cue * dist:
        return []
    if not facing_cues(x)[2] > c.relabel_upright:
        return []
    return [Candidate(WALK_PROPOSAL, turn_round(x), turn_round(prev), ctx.log_p0)]


def _trunk(ctx: ProposalContext, x: np.ndarray, prev: np.ndarray) -> list[Candidate]:
    """When the trunk lies more than ``proposals.trunk_refit`` h (rms) from the rigidly fitted
    reference trunk, and no trunk proposal came in the last ``proposals.trunk_refit_wait``
    frames (or the last one won), the pose with that reference trunk; a structural repair like
    the reset: no motion prior.  Side effect: counts the wait down, and restarts it when it
    proposes."""
    state = ctx.state
    state.trunk_wait -= 1
    if state.trunk_wait > 0:
        return []
    start, rms = rigid_trunk(x, ctx.body.ref_joints * ctx.scale)
    if rms <= ctx.config.proposals.trunk_refit * ctx.scale:
        return []
    state.trunk_wait = ctx.config.proposals.trunk_refit_wait  # (0 again if it wins: ProposalState.after_frame)
    return [Candidate(TRUNK_PROPOSAL, start, start, ctx.log_pm)]


def _detections(ctx: ProposalContext, x: np.ndarray, prev: np.ndarray) -> list[Candidate]:
    """Frames given detections (``Tracker.step(..., detections=)``): :func:`detection_candidates`."""
    if ctx.detections is None:
        return []
    return detection_candidates(x, prev, as_detections(ctx.detections), ctx.config.objective.jump_probability)


def top_detections(det: np.ndarray) -> np.ndarray:
    """The most confident row of each joint detected in ``det`` (n, 5), by joint index."""
    if len(det) == 0:
        return det
    order = np.lexsort((-det[:, 4], det[:, 0]))
    d = det[order]
    first = np.ones(len(d), bool)
    first[1:] = d[1:, 0] != d[:-1, 0]
    return d[first]


def detection_targets(det: np.ndarray) -> np.ndarray:
    """Target joints (15, 3) from detections (n, 5): each joint's most confident one, NaN where
    none."""
    targets = np.full((N_JOINTS, 3), np.nan)
    top = top_detections(det)
    targets[top[:, 0].astype(int)] = top[:, 1:4]
    return targets


#: The chains whose left and right :func:`sides_by_track` assigns together: (left joints, right
#: joints) of the arms and of the legs, root first.
SIDE_CHAINS: tuple[tuple[tuple[int, ...], tuple[int, ...]], ...] = tuple(
    (tuple(JOINT_INDEX[f"left_{n}"] for n in names), tuple(JOINT_INDEX[f"right_{n}"] for n in names))
    for names in (("shoulder", "elbow", "hand"), ("hip", "knee", "foot"))
)  # fmt: skip
_SIDE_SWAP = np.arange(N_JOINTS)
for _left, _right in SIDE_CHAINS:
    _SIDE_SWAP[list(_left)], _SIDE_SWAP[list(_right)] = _right, _left


def sides_by_track(det: np.ndarray, x: np.ndarray, cap: float) -> np.ndarray:
    """Detections ``det`` (n, 5) with the left and right of each pair of chains of
    :data:`SIDE_CHAINS` (the arms, the legs) assigned by the pose ``x`` (J, 3) rather than by
    their labels: exchanged where that puts them nearer to ``x``'s joints, each row's squared
    distance to the joint it would move capped at ``cap`` squared (metres; a detection that far
    disagrees with either side alike), after ``x`` is moved by the detections' median offset from
    it (a track that lags behind a fast motion still tells its sides); as labelled when neither is
    nearer.  The detector's left and right are advisory: it labels a person seen from behind as
    one facing the camera, and the track's own continuity knows better which side is which."""
    if len(det) == 0:
        return det
    j = det[:, 0].astype(np.int64)
    xt = x[:N_JOINTS] + np.median(det[:, 1:4] - x[j], axis=0)
    out = det
    cap2 = cap * cap
    for left, right in SIDE_CHAINS:
        rows = np.flatnonzero(np.isin(j, left + right))
        if len(rows) == 0:
            continue
        own = np.minimum(np.sum((det[rows, 1:4] - xt[j[rows]]) ** 2, axis=1), cap2)
        other = np.minimum(np.sum((det[rows, 1:4] - xt[_SIDE_SWAP[j[rows]]]) ** 2, axis=1), cap2)
        if other.sum() < own.sum():
            if out is det:
                out = det.copy()
            out[rows, 0] = _SIDE_SWAP[j[rows]]
    if out is det:
        return det
    return out[np.argsort(out[:, 0], kind="stable")]


def detector_candidates(x: np.ndarray, prev: np.ndarray, det: np.ndarray, body: BodyModel, scale: float,
                        c: TrackerConfig) -> list[Candidate]:
    """The detector's proposals for the smooth update ``x`` (previous pose ``prev``) from the
    frame's detections ``det`` (n, 5): only the most confident detection of each joint, its
    left and right assigned by ``x`` (:func:`sides_by_track`, with ``detector.track_sides``), and
    only those farther than ``detector.distance`` from ``x``'s joint (the others agree with the
    track and add nothing).  Each chain of :data:`DETECTOR_GROUPS` with such detections moves
    onto them (root first, the joints below following), x_prior the previous pose moved the
    same way; when ``detector.refit`` or more joints disagree, the whole body fitted to every
    detected joint (:func:`rangetrack.body.fit.pose_from_joints`) is one more, without a motion
    prior (a structural jump, like the reset: a body that turned round or went upside down).
    Where the labels as given exchange some limbs' sides against the track's and ``refit`` or
    more of them disagree with it, the whole body fitted to them as labelled is one more, its
    log P(m) lower by ``detector.side_swap_cost`` (None: not proposed): a track turns round by
    the detector's labels only where it fits the depth far worse than they do.
    log P(m) = log(jump_probability * mean confidence)."""
    d = c.detector
    jump_probability = c.objective.jump_probability
    top = top_detections(det)
    if len(top) == 0:
        return []
    labelled = top
    if d.track_sides:
        top = sides_by_track(top, x, d.distance)
    j = top[:, 0].astype(int)
    off = np.sum((top[:, 1:4] - x[j]) ** 2, axis=1) > d.distance ** 2
    if not off.any():
        return []
    far = {int(k) for k in j[off]}
    out = []
    for group in DETECTOR_GROUPS:
        rows = top[np.isin(j, group) & off]
        if len(rows) == 0:
            continue
        conf = float(np.clip(rows[:, 4].mean(), 1e-6, 1.0))
        out.append(Candidate(DETECTOR_PROPOSAL, apply_detections(x, rows), apply_detections(prev, rows),
                             math.log(jump_probability * conf)))

    def refit(rows: np.ndarray, cost: float = 0.0) -> None:
        # the whole body fitted to the detections ``rows`` (no motion prior), log P(m) less ``cost``
        start = pose_from_joints(body, detection_targets(rows), scale)
        if start is not None:
            conf = float(np.clip(rows[:, 4].mean(), 1e-6, 1.0))
            out.append(Candidate(REFIT_PROPOSAL, start, start, math.log(jump_probability * conf) - cost))

    if len(far) >= d.refit:
        refit(top)
    if top is not labelled and d.side_swap_cost is not None:
        # the labels as given exchange some limbs' sides: only a track that fits far worse takes them
        lj = labelled[:, 0].astype(int)
        if np.count_nonzero(np.sum((labelled[:, 1:4] - x[lj]) ** 2, axis=1) > d.distance ** 2) >= d.refit:
            refit(labelled, d.side_swap_cost)
    return out


def _detector(ctx: ProposalContext, x: np.ndarray, prev: np.ndarray) -> list[Candidate]:
    """Frames the detector ran on (every ``detector.every``-th): :func:`detector_candidates`."""
    if ctx.own_detections is None:
        return []
    return detector_candidates(x, prev, ctx.own_detections, ctx.body, ctx.scale, ctx.config)


def facing_logit(facing, gain: float, x: np.ndarray) -> float:
    """The facing estimate's calibrated log-odds that pose ``x`` (J, 3) faces the right way rather
    than its mirror image: ``gain`` x logit P(x's left-right axis within 90 degrees of the
    estimate's), that probability clipped to [1e-3, 1 - 1e-3]; 0 without an estimate or unless x
    is upright (its spine within 45 degrees of the image's up: lying, the estimate's classes are
    ill-defined, and upside down it is right in too few frames, ``docs/detector.md``)."""
    if facing is None:
        return 0.0
    j = x[:N_JOINTS]
    up = j[JOINT_INDEX["neck"]] - 0.5 * (j[JOINT_INDEX["left_hip"]] + j[JOINT_INDEX["right_hip"]])
    if -up[1] < 0.7071 * max(float(np.linalg.norm(up)), 1e-9):  # camera y points down
        return 0.0
    a = min(max(facing.agreement(lateral_axis(j)), 1e-3), 1.0 - 1e-3)
    return gain * math.log(a / (1.0 - a))


def facing_term(facing, weight: float, gain: float, x: np.ndarray) -> float:
    """The facing evidence in pose ``x``'s objective: ``weight`` x half its :func:`facing_logit`
    (so a pose and its mirror image differ by ``weight`` x the log-odds)."""
    return 0.5 * weight * facing_logit(facing, gain, x) if weight else 0.0


def _mirror(ctx: ProposalContext, x: np.ndarray, prev: np.ndarray) -> list[Candidate]:
    """The mirror proposal: on frames with a facing estimate the state's cue (a leaky sum of the
    estimate's log-odds that the smooth update faces the wrong way, minus its
    :func:`facing_logit`; rate ``proposals.mirror_decay``) takes the
    frame's evidence; when it exceeds ``proposals.mirror_cue``, the smooth update turned round
    (:func:`rangetrack.body.model.turn_round`; x_prior the previous pose turned round), its
    log P(m) log P(m = 0) plus the cue (the same capsules in space, the other labels: the facing
    evidence decides between them, the objective against anything else).  Side effect: a
    proposal halves the cue (a win restarts it, :meth:`ProposalState.after_frame`)."""
    p = ctx.config.proposals
    st = ctx.state
    if ctx.facing is not None:
        st.mirror_cue = p.mirror_decay * st.mirror_cue - facing_logit(ctx.facing, ctx.config.detector.facing_gain, x)
    if st.mirror_cue <= p.mirror_cue:
        return []
    cue = st.mirror_cue
    st.mirror_cue *= 0.5
    return [Candidate(MIRROR_PROPOSAL, turn_round(x), turn_round(prev), ctx.log_p0 + cue)]


def _arm_reacquire(ctx: ProposalContext, x: np.ndarray, prev: np.ndarray) -> list[Candidate]:
    """Each arm with a blob in front of its shoulder that it does not explain:
    :func:`.arm_reacquisition.arm_reacquisition_starts`; x_prior the previous pose with the moved
    joints at the start's."""
    p = ctx.config.proposals
    corr_cap, corr_sdf = ctx.fit.correspondences()
    min_pts = max(p.unexplained_min_points, round(p.unexplained_min_fraction * len(corr_cap)))
    out = []
    for start, moved in arm_reacquisition_starts(x, ctx.fit.fd.points, corr_cap, corr_sdf, ctx.limbs.arm_caps,
                                                 ctx.own_detections, p.arm_reacquire_ahead,
                                                 2.0 * ctx.config.objective.sigma_data, p.unexplained_link, min_pts):
        prior = prev.copy()
        prior[list(moved)] = start[list(moved)]
        out.append(Candidate(ARM_REACQUIRE_PROPOSAL, start, prior, ctx.log_pm))
    return out


def _proposal_budget(c: TrackerConfig, m: int) -> tuple[int, int]:
    return c.search.proposal_iterations, c.search.proposal_check_iteration


def _reset_budget(c: TrackerConfig, m: int) -> tuple[int, int]:
    return c.search.reset_iterations, c.search.reset_check_iteration


#: Every kind of proposal, in the order a frame's candidates are built and compared (the first
#: of equal objectives wins).
GENERATORS = (
    Generator("limb", (LIMB_PROPOSAL,), lambda c: c.jumps and c.limb_proposals, _limb, _proposal_budget),
    Generator("arm re-acquisition", (ARM_REACQUIRE_PROPOSAL,),
              lambda c: c.jumps and c.proposals.arm_reacquire_ahead is not None, _arm_reacquire, _proposal_budget),
    Generator("arm library", tuple(range(1, N_PROPOSALS)), lambda c: c.jumps, _arm, _proposal_budget),
    # it starts far from the data and closes in slowly
    Generator("reset", (RESET_PROPOSAL,), lambda c: c.jumps, _reset, _reset_budget),
    Generator("relabel", (RELABEL_PROPOSAL,), lambda c: c.jumps and c.proposals.relabel_cue is not None, _relabel,
              _proposal_budget),
    # turned round, it fits as well as the pose until it settles: no early check
    Generator("walk", (WALK_PROPOSAL,),
              lambda c: c.jumps and c.proposals.relabel_cue is not None and c.proposals.walk_distance is not None,
              _walk, lambda c, m: (c.proposals.walk_iterations, -1)),
    Generator("trunk", (TRUNK_PROPOSAL,), lambda c: c.jumps and c.proposals.trunk_refit is not None, _trunk,
              _proposal_budget),
    Generator("detections", (DETECTION_PROPOSAL,), lambda c: True, _detections, _proposal_budget),
    # the whole-body refit starts far from the data, like the reset
    Generator("detector", (DETECTOR_PROPOSAL, REFIT_PROPOSAL), lambda c: c.detections, _detector,
              lambda c, m: _reset_budget(c, m) if m == REFIT_PROPOSAL else _proposal_budget(c, m)),
    # turned round, like the walk's: no early check
    Generator("mirror", (MIRROR_PROPOSAL,), lambda c: c.detections and c.facing, _mirror,
              lambda c, m: (c.proposals.walk_iterations, -1)),
)
