"""The tracker: a small state machine, one depth frame in, one pose out.

:meth:`Tracker.step` is the paper's loop over the stages, each a module of its own:
:mod:`.preprocess` (the frame's points and silhouette), :mod:`.acquisition` (a new or lost
person), :mod:`.search` (the smooth update, the generators' candidates of :mod:`.proposals`, the
best objective), :mod:`.shape` (the person's own body); all of them optimise with
:mod:`.optimiser`.  The :class:`Tracker` holds what lasts between frames: the pose, h, the
proposals' and the shape's state.
"""

from __future__ import annotations

import functools
import sys
from dataclasses import dataclass, field
from time import perf_counter

import numpy as np

from ..body import default_body_model
from ..body.model import BodyModel, facing_cues
from ..body.shape import BodyShape
from ..camera import Intrinsics
from ..detector import Detector, DetectorModel, load_model
from ..detector.facing import default_facing_path
from ..errors import InputError
from ..io import Sequence, Track
from ..joints import JOINT_INDEX, JOINT_INFERRED, N_JOINTS
from .acquisition import Acquired, acquire
from .config import TrackerConfig
from .describe import describe_pose, describe_tracker
from .inputs import checked_frame, frame_inputs
from .optimiser import FrameFit, Optimiser
from .joint_state import JointStates
from .occlusion import LEG_CAPSULES, LEG_CHAINS, FrontOcclusion, HiddenLimbs, blinded, front_occluder, neutral_legs
from .placement import Placer
from .preprocess import FrameData, preprocess
from .proposals import N_PROPOSALS, Limbs, ProposalContext, ProposalState
from .scale import ScaleLinks, cut_at_image_edge
from .search import Searcher
from .shape import ShapeStage
from .unexplained import limb_to_cluster

STAGES = ("preprocess", "detector", "correspondence", "gradient", "links", "collision", "silhouette", "zsurface",
          "proposals", "shape")


@functools.lru_cache(maxsize=4)
def detector_model(path: str | None) -> DetectorModel:
    """The detector model file at ``path`` (None: the shipped one), read once per process."""
    return load_model(path)


@dataclass
class Pose:
    """The tracker's estimate for one frame.

    Attributes
    ----------
    joints : ndarray (15, 3) float64, canonical joints, camera frame, metres
    model_joints : ndarray (J, 3) float64, the full internal state
        (:data:`rangetrack.body.MODEL_JOINT_NAMES`: the canonical joints and the toe tips)
    scale : float, the body scale h
    proposal : int, the winning proposal (0 smooth motion, 1-6 arm jumps, 7 reset, 8 detections,
        9 the data-driven limb proposal, 10 the legs' or the arms' sides exchanged, 11 the rigid
        reference trunk, 12 the body turned round to face where it walks, 13 a limb moved onto the
        body-part detector's joints, 14 the whole body fitted to them, 15 the body turned round to
        agree with the facing estimate, 16 an arm re-acquired onto a blob in front of it)
    objective : float, G of the winning proposal (log-likelihood, higher is better); NaN if lost
    lost : bool, no foreground: the pose was held from the previous frame
    timings : dict stage -> seconds spent on this frame (all stages when ``config.timing``,
        otherwise ``preprocess`` and ``optimize``; ``shape``, the shape estimate's update, when
        it ran)
    joint_state : ndarray (15,) uint8 or None, each joint's state: 2 tracked (supported by the
        depth), 1 inferred (hidden or out of view, predicted), 0 not tracked
        (:data:`rangetrack.joints.JOINT_TRACKED` ...; :mod:`.joint_state`); None when not computed
    joint_confidence : ndarray (15,) float32 or None, each joint's confidence in 0-1
    """

    joints: np.ndarray
    model_joints: np.ndarray
    scale: float
    proposal: int
    objective: float
    lost: bool
    timings: dict = field(default_factory=dict)
    joint_state: np.ndarray | None = None
    joint_confidence: np.ndarray | None = None

    def __repr__(self) -> str:
        return describe_pose(self)


class Tracker:
    """Ray-constrained articulated ICP (Ganapathi et al. 2012, sections 3-4).

    Parameters
    ----------
    config : TrackerConfig
    intrinsics : Intrinsics of the depth images
    body : BodyModel, default the prototypical body of :func:`rangetrack.body.default_body_model`
    shape : BodyShape, optional, a stored estimate of the person's body to start from (used with
        ``config.shape_adaptation``; forgotten by :meth:`reset`, or when the prototype fits the
        person far better)

    Examples
    --------
    >>> tracker = Tracker(TrackerConfig.preset("full"), intrinsics)  # doctest: +SKIP
    >>> pose = tracker.step(depth_mm, mask)                            # doctest: +SKIP
    """

    def __init__(self, config: TrackerConfig, intrinsics: Intrinsics, body: BodyModel | None = None,
                 shape: BodyShape | None = None):
        self.config = config
        self.intrinsics = Intrinsics(*intrinsics)
        self.body = body or default_body_model()
        # the stages, fixed by the configuration and the body
        self._optimiser = Optimiser(self.body, config, self.intrinsics)
        self._placer = Placer(self.body, self.intrinsics)
        self._limbs = Limbs(self.body, self._optimiser.radii)
        self._searcher = Searcher(config)
        self._scale_links = ScaleLinks(self.body)
        facing = detector_model(config.facing_model or str(default_facing_path())) if config.facing else None
        self._detector = (Detector(detector_model(config.detector_model), self.intrinsics,
                                   target_pixels=config.detector.pixels, facing=facing,
                                   facing_confidence=config.detector.facing_confidence)
                          if config.detections else None)  # fmt: skip
        self._shape = ShapeStage(self.body, config, self._optimiser, self.intrinsics)
        self._joint_states = JointStates()
        self._front = FrontOcclusion()
        self._cut_in_front = False  # the frame's lower outline ends on something nearer (config.front_occlusion)
        self._blind_legs = HiddenLimbs(self.intrinsics, LEG_CHAINS) if config.blind_hidden_legs else None
        names = list(self.body.cap_names)
        self._leg_capsules = [[names.index(n) for n in caps] for caps in LEG_CAPSULES]
        # config.upper_body: both legs' capsules blind on every frame, their joints inferred
        self._legs_always_blind = np.array(sorted({c for cs in self._leg_capsules for c in cs}))
        self._leg_joints = np.array([JOINT_INDEX[f"{s}_{p}"] for s in ("left", "right") for p in ("knee", "foot")])
        self.reset()
        if shape is not None:
            self._shape.load(shape)

    def __repr__(self) -> str:
        return describe_tracker(self)

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget the person: the next frame with foreground re-initialises from the reset pose."""
        self._x: np.ndarray | None = None  # (J, 3) the last frame's pose
        self._scale: float | None = None  # h
        self._scale0 = 1.0  # h at the last acquisition
        self._lost = True
        self._frame = 0
        self._proposals = ProposalState(self.config.proposals.walk_frames)
        self._shape.reset()
        self._joint_states.reset()
        self._front.reset()

    @property
    def shape(self) -> BodyShape | None:
        """The estimate of the person's body so far (None before any bone was measured, or
        without ``config.shape_adaptation``)."""
        return self._shape.shape()

    @property
    def scale(self) -> float | None:
        return self._scale

    # ------------------------------------------------------------------ the step
    def step(self, depth_mm: np.ndarray, mask: np.ndarray | None = None, detections=None, occluder=None) -> Pose:
        """Track one frame.

        Parameters
        ----------
        depth_mm : ndarray (H, W) uint16, depth in millimetres, 0 = no measurement (depth that
            looks like metres or 0.1 mm units is refused, :mod:`.inputs`)
        mask : ndarray (H, W) bool, True on the person; None: segmented from the depth by the
            tracker itself (as :func:`track_sequence` does)
        detections : array-like (n, 5) or None
            Body-part detections, rows (joint index, x, y, z, confidence), camera frame,
            metres.  Each detection moves its joint (and the joints below it in the chain) and
            is evaluated as a proposal of its own, and all of them together as one more, with
            log P(m) = log(jump_probability * mean confidence); the objective accepts or rejects
            each.
        occluder : ndarray (H, W) bool or None
            Pixels covered by something nearer than this person (another person in front): not
            free space for it, so the silhouette constraint lets the body be hidden there
            (:func:`.preprocess.preprocess`).  None: the single-person tracker, unchanged.

        Returns
        -------
        Pose

        Notes
        -----
        The paper's loop: preprocess the frame; acquire the person if new or lost
        (:func:`.acquisition.acquire`), else search from the previous pose (the smooth update
        m = 0, the candidates of every enabled generator of
        :data:`rangetrack.tracker.proposals.GENERATORS`, the best objective:
        :meth:`.search.Searcher.search`); then the proposals' state, h and the shape stage
        take the frame's winner.
        """
        c = self.config
        timings: dict = {}
        t0 = perf_counter()
        depth_mm, mask = checked_frame(*frame_inputs(self, depth_mm, mask))  # units, intrinsics, mask (.inputs)
        self._cut_in_front = False
        if occluder is None and c.front_occlusion:
            occluder = self._front(depth_mm, mask, self.intrinsics.fx, now=self._x is None or self._lost)
            self._cut_in_front = occluder is not None
        elif occluder is not None and c.front_occlusion and (self._x is None or self._lost):
            # someone nearer (several people): acquired as cut off when the outline ends on them
            self._cut_in_front = front_occluder(depth_mm, mask, self.intrinsics.fx, self._front.settings) is not None
        p = c.preprocess
        fd = preprocess(depth_mm, mask, self.intrinsics, c.max_points, p.silhouette_max_width, c.silhouette,
                        p.dt_factor, p.dt_margin, occluder)
        t1 = perf_counter()
        timings["preprocess"] = t1 - t0
        if c.optimiser.zsurface_footprint_cut_only:
            self._optimiser.footprint_on = self._cut_in_front or c.upper_body or cut_at_image_edge(fd)
        self._frame += 1
        if fd.n_foreground < p.min_points:
            return self._held(timings)
        acquiring = self._x is None or self._lost
        own = self._detect(depth_mm, mask, acquiring, timings)
        t1 += timings.get("detector", 0.0)  # (the optimisation's time is counted from here)
        stage = timings if c.timing else None
        if acquiring:
            x, g, m, h = self._acquire(fd, own, stage)
            self._scale = self._scale0 = h
            self._lost = False
            self._proposals.restart()
        else:
            # (another person in front, the caller's occluder, hides a leg for a moment: it stays fitted)
            hides = occluder if self._cut_in_front else None
            fit = FrameFit(self._optimiser, fd, self._tracking_geometry(fd, hides), stage)
            x, g, m = self._searcher.search(fit, self._x, self._scale, self._context(fit, detections, own), timings)
        self._x = x
        self._proposals.after_frame(c, x, m)
        self._scale = self._scale_links.updated(x, self._scale, self._scale0, c.scale)
        if not c.timing:
            timings["optimize"] = perf_counter() - t1 - timings.get("proposals", 0.0)
        self._shape.after_frame(x, m, acquiring, fd, self._scale, timings)
        if acquiring:
            self._joint_states.reset()
        state, confidence = self._joint_states.update(x, self._scale, fd.inside, fd.depth_mm, self.intrinsics)
        if c.upper_body:  # (the legs are never seen: predicted, whatever the depth near them)
            state[self._leg_joints] = JOINT_INFERRED
            confidence[self._leg_joints] = 0.0
            if c.upper_body_neutral_legs:  # (reported hung from the hips; the fit keeps its own)
                x = neutral_legs(x, self.body.ref_joints)
        return Pose(x[:N_JOINTS].copy(), x.copy(), self._scale, m, float(g), False, timings, state, confidence)

    def _facing(self, own: np.ndarray | None):
        """The detector's facing estimate of the frame, on the frames it ran with a facing model
        and when at least ``detector.facing_confidence`` confident; None otherwise."""
        if own is None or self._detector is None or self._detector.facing is None:
            return None
        f = self._detector.facing
        return f if f.confidence >= self.config.detector.facing_confidence else None

    def _tracking_geometry(self, fd: FrameData, occluder: np.ndarray | None):
        """The body's geometry (scale -> :class:`.optimiser.Geometry`) for tracking the frame: the
        shape stage's, with ``blind_hidden_legs`` the capsules of a leg of the last pose that is
        hidden in this frame (beyond the image's edge, or on ``occluder``, the surfaces in front
        of :mod:`.occlusion`; :meth:`.occlusion.HiddenLimbs.blind_legs`) made blind
        (:func:`.occlusion.blinded`): they take no points, so the hidden leg is held by the motion
        prior and the links, not pulled into the visible body."""
        geometry = self._shape.geometry
        if self.config.upper_body:
            return _blind_geometry(geometry, self._legs_always_blind)
        if self._blind_legs is None:
            return geometry
        return self._blinded_for(geometry, self._x, fd, occluder)

    def _blinded_for(self, geometry, x: np.ndarray, fd: FrameData, occluder: np.ndarray | None):
        """``geometry`` with the capsules of the legs of ``x`` hidden in the frame blind."""
        blind = self._blind_legs.blind_legs(x, fd.inside, occluder)
        caps = sorted({c for b, cs in zip(blind, self._leg_capsules) if b for c in cs})
        if not caps:
            return geometry
        return _blind_geometry(geometry, np.array(caps))

    def _acquire(self, fd: FrameData, own: np.ndarray | None, stage: dict | None) -> Acquired:
        """:func:`.acquisition.acquire` on the frame with the shape stage's geometry (with a known
        shape, the prototype's too: :meth:`.shape.ShapeStage.acquire`)."""
        facing = self._facing(own)
        c = self.config

        def with_geometry(geometry) -> Acquired:
            if c.upper_body:
                geometry = _blind_geometry(geometry, self._legs_always_blind)
            fit = FrameFit(self._optimiser, fd, geometry, stage)
            return acquire(fit, c, self.body, self._placer, own, self._searcher.priors, self._limbs,
                           self._cut_in_front or c.upper_body, facing)

        return self._shape.acquire(with_geometry, len(fd.points))

    def _held(self, timings: dict) -> Pose:
        """A frame without the person: lost, the pose held from the previous frame (NaN before any)."""
        self._lost = True
        held = self._x if self._x is not None else np.full((self.body.n_joints, 3), np.nan)
        state, confidence = self._joint_states.held(held)
        return Pose(held[:N_JOINTS].copy(), held.copy(), self._scale or float("nan"), 0, float("nan"), True, timings,
                    state, confidence)

    def _detect(self, depth_mm: np.ndarray, mask: np.ndarray, acquiring: bool, timings: dict) -> np.ndarray | None:
        """The body-part detector's detections (n, 5) of the frame, on the frames it runs (every
        ``detector.every``-th and at (re-)acquisition); None on the others or without it."""
        c = self.config
        if self._detector is None or not (acquiring or self._frame % c.detector.every == 0):
            return None
        td = perf_counter()
        own = self._detector.detect(depth_mm, mask)
        # at (re-)acquisition there is no track to protect: less confident detections are
        # starts too (the objective against the reset pose's fits decides)
        floor = c.acquisition.min_confidence if acquiring else c.detector.min_confidence
        own = own[own[:, 4] >= floor]
        timings["detector"] = perf_counter() - td
        return own

    def _context(self, fit: FrameFit, detections, own: np.ndarray | None) -> ProposalContext:
        """What the generators see of the frame (:class:`.proposals.ProposalContext`)."""
        priors = self._searcher.priors
        scale = self._scale
        return ProposalContext(self.config, self.body, fit, scale, self._frame, priors.log_p0, priors.log_pm,
                               lambda orientation: self._placer.reset_on(fit.fd, scale, orientation), self._limbs,
                               detections, own, self._proposals, self._facing(own))


def _blind_geometry(geometry, capsules: np.ndarray):
    """``geometry`` (scale -> Geometry) with ``capsules`` blind (:func:`.occlusion.blinded`),
    each scale's made once."""
    made: dict = {}

    def blind(scale: float):
        if scale not in made:
            base = geometry(scale)
            made[scale] = base._replace(radii=blinded(base.radii, capsules))
        return made[scale]

    return blind


def warm_up(config: TrackerConfig, intrinsics: Intrinsics, depth_mm: np.ndarray, mask: np.ndarray) -> None:
    """Compile (or load from numba's cache) every kernel both paths of the tracker call: the
    fused loop and, with ``config.timing``, the stage-by-stage one; for keeping JIT time out of
    measurements.

    Parameters
    ----------
    config : TrackerConfig, the configuration to be timed
    intrinsics : Intrinsics
    depth_mm : ndarray (H, W) uint16, a frame of the data; mask : ndarray (H, W) bool
    """
    for cfg in (config, config.with_(timing=True)):
        tracker = Tracker(cfg, intrinsics)
        tracker.step(depth_mm, mask)  # acquisition
        tracker.step(depth_mm, mask)  # tracking, with proposals
    if tracker._x is not None:
        # kernels that only run once a cluster turns up (the limb proposal's), a proposal passes
        # its check (the energy on all points) or the body is upright (the feet's facing cue)
        x = tracker._x
        limb_to_cluster(x, x[:8].copy())
        facing_cues(x)  # (its running mean is kept only while the body is upright)
        opt = tracker._optimiser
        opt.energy(x, x.copy(), np.ascontiguousarray(x[:8]), opt.radii)


def _segmenter_for(sequence: Sequence):
    try:
        from ..segmentation import Segmenter  # noqa: PLC0415 - optional, built by another part
    except ImportError:
        raise InputError(sequence.name, "mask missing and automatic segmentation unavailable") from None
    return Segmenter(sequence.intrinsics, (sequence.height, sequence.width))


def track_sequence(sequence: Sequence, config: TrackerConfig, progress: bool = False,
                   tracker: Tracker | None = None, poses: list | None = None) -> Track:
    """Track a whole sequence.

    Parameters
    ----------
    sequence : Sequence (frames without a mask are segmented automatically, if available)
    config : TrackerConfig
    progress : bool, show a progress bar on stderr
    tracker : Tracker, optional, an existing tracker to use (it is not reset)
    poses : list, optional, receives every :class:`Pose` (with its timings)

    Returns
    -------
    Track
    """
    from tqdm import tqdm  # noqa: PLC0415 - only for the progress bar

    tracker = tracker or Tracker(config, sequence.intrinsics)
    seg = None
    joints, model, scale, prop, obj, state, conf = [], [], [], [], [], [], []
    frames = tqdm(sequence, total=len(sequence), desc=f"track {sequence.name}", unit="frame",
                  file=sys.stderr, disable=not progress, leave=False)
    last = None
    for frame in frames:
        mask = frame.mask
        if mask is None:
            if seg is None:
                seg = _segmenter_for(sequence)
            mask = seg(frame.depth_mm, near_joints=last)
        pose = tracker.step(frame.depth_mm, mask)
        if not pose.lost:
            last = pose.joints
        joints.append(pose.joints)
        model.append(pose.model_joints)
        scale.append(pose.scale)
        prop.append(pose.proposal)
        obj.append(pose.objective)
        if pose.joint_state is not None:
            state.append(pose.joint_state)
            conf.append(pose.joint_confidence)
        if poses is not None:
            poses.append(pose)
    shape = tracker.shape
    states = len(state) == len(joints) and len(joints) > 0
    return Track.from_frames(joints, scale, prop, obj, model_joints=model,
                             body_shape=None if shape is None else shape.to_dict(),
                             joint_state=state if states else None, joint_confidence=conf if states else None)
