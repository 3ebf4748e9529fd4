"""The tracker's configuration: the user's switches, and the tuned constants of each stage.

:class:`TrackerConfig` holds the switches a user or the paper's ablation sets (the components,
the detector, shape adaptation, acquisition rounds, the points per frame, timing) and, nested,
one frozen dataclass of tuned constants per stage of the tracker (``config.search.iterations``,
``config.shape.min_frames``), each constant documented with the figures that chose it.  Change
them with :meth:`TrackerConfig.with_`, which takes a switch's name, a dotted ``stage.constant``
or, for compatibility, a constant's flat name of earlier versions (:data:`FLAT_NAMES`:
``max_points``, ``shape_min_frames``); reading ``config.shape_min_frames`` works too.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Literal

Variant = Literal["full", "aicp"]
#: The names :meth:`TrackerConfig.preset` takes (``rangetrack live --variant``; ``track`` and
#: ``eval`` take these and ``detector``, the body-part detector alone).
PRESETS: tuple[str, ...] = ("full", "aicp")


@dataclass(frozen=True)
class PreprocessConstants:
    """The frame's preprocessing (:mod:`rangetrack.tracker.preprocess`): foreground points and the
    silhouette's distance transform."""

    min_points: int = 40
    """A frame with fewer foreground pixels than this has no person: the track is lost (not
    tuned)."""
    silhouette_max_width: int = 160
    """The silhouette distance transform is computed at the largest integer downsampling of the
    image that is at most this many pixels wide (pixels; not tuned: a bound on its cost)."""
    dt_factor: int = 1
    """The nearest-pixel distance transform of the silhouette is computed this many times
    coarser than the silhouette test (it is the costly part and only guides points outside).
    On the tuning set 2 was faster but less accurate (0.725 vs 0.790), so the default is 1."""
    dt_margin: int | None = 12
    """The distance transform covers the silhouette's bounding box grown by this many of its
    cells; a model point beyond it moves towards the box's nearest border cell's nearest
    inside pixel (None: the whole image; not tuned: a bound on the transform's cost)."""

@dataclass(frozen=True)
class ObjectiveConstants:
    """The objective G(x, c) of eq. (3): the data and motion terms' weights, the outliers, P(m)."""

    sigma_data: float = 0.02
    """Standard deviation of the ICP likelihood (metres): data weight 1 / (2 sigma_data^2) per
    point.  Large tuning set (7 replicates, baseline 0.870): 0.025 -> 0.867; with the final link
    passes, tune split 0.03 -> 0.909 / 0.914 against 0.915 / 0.922 (``docs/tracker.md``, tried
    and not kept)."""
    sigma_motion: float = 0.15
    """Standard deviation of the smooth-motion prior per joint coordinate between frames
    (metres): prior weight 1 / sigma_motion^2.  Large tuning set (baseline 0.870): 0.2 ->
    0.863; with the final link passes, tune split 0.10 / 0.22 / 0.30 -> 0.910 / 0.915, 0.918 /
    0.924 (large set 0.897 against 0.901), 0.909 / 0.914 against 0.915 / 0.922."""
    outlier_distance: float = 0.10
    """Points farther than this from every capsule surface are dropped as outliers (metres); the
    heavy tail of the likelihood.  At depth z the threshold is this plus
    ``objective.outlier_distance_z2 * z^2``.  Large tuning set (baseline 0.870): 0.12 -> 0.867;
    at 1000 points 0.08 -> 0.876 against 0.893; 0.08 / 0.12 at 400 points: neither better."""
    outlier_distance_z2: float = 0.0
    """Depth-dependent part of the outlier distance (1/metre): range noise grows as z^2.  Large
    tuning set (baseline 0.870): 0.004 -> 0.821."""
    jump_probability: float = 0.002
    """P(m > 0), spread uniformly over the library; P(0) = 1 - jump_probability (tuning set,
    with the settings below: 0.02 -> 0.828 mean accuracy, 0.002 -> 0.828 with fewer false arm
    jumps on the walk, 0.0005 -> 0.820)."""

@dataclass(frozen=True)
class OptimiserConstants:
    """The 3-step loop of section 4.1 (:mod:`rangetrack.tracker.optimiser`): the gradient step and
    the projections of the articulated model, Z-surface and silhouette constraints."""

    step_size: float = 0.7
    """lambda: gradient step, as a fraction of the diagonal Gauss-Newton step per joint.  Tune
    split at 1000 points (baseline 0.908 / 0.914): 0.5 / 0.9 within 0.884-0.914, none clearly
    better."""
    momentum: float = 0.3
    """gamma: momentum of the gradient ascent.  Tune split at 1000 points (baseline 0.908 /
    0.914): 0.1 / 0.5 within 0.884-0.914, none clearly better."""
    relaxation: float = 0.5
    """alpha of the cyclic projection x := alpha x + (1 - alpha) proj(x) (0 = full projection).
    At 1000 points: 15-sequence tune split (mean / pooled) 0.3 -> 0.909 / 0.915, 0.4 -> 0.905 /
    0.915, 0.5 -> 0.908 / 0.914, 0.6 -> 0.913 / 0.916, 0.7 -> 0.887 / 0.897, 0.85 -> 0.900 /
    0.910; large tuning set (7 replicates) 0.4 -> 0.884, 0.5 -> 0.896, 0.6 -> 0.886, 0.7 ->
    0.893, 0.85 -> 0.879; walks across the view 0.7 -> 0.510, 0.5 -> 0.581."""
    final_link_cycles: int = 5
    """After the last iteration, up to this many full (alpha = 0) passes of the link-length
    projection (fewer if every link is within its range), so that the pose returned keeps its
    links within their tolerance: with the relaxed projection alone a third of the returned
    links lay outside it, a hip 40 % off its length.  15-sequence tune split (mean / pooled):
    0 -> 0.908 / 0.914, 1 -> 0.911 / 0.914, 3 -> 0.911 / 0.918, 5 -> 0.915 / 0.922, 8 -> 0.912 /
    0.919, 20 -> 0.905 / 0.911; large tuning set (7 replicates) 0 -> 0.896, 5 -> 0.901, 8 ->
    0.898; walks across the view 0 -> 0.581, 5 -> 0.581, 8 -> 0.562.  Part of the articulated
    model, so aicp has it too (tune split 0.671 / 0.718 -> 0.723 / 0.764)."""
    link_tolerance: float = 0.12
    """epsilon: links may deviate from h times their reference length by this fraction.  Large
    tuning set (baseline 0.870): 0.15 -> 0.857; with the final link passes, tune split 0.09 /
    0.15 -> 0.900 / 0.915, 0.908 / 0.912 against 0.915 / 0.922."""
    radius_scale: float = 0.85
    """The capsules' radii are the reference body's times this (and h).  Large tuning set
    (benchmarks/make_tune_set.py, mean of 3 replicates): 0.78 -> 0.849, 0.80 -> 0.853,
    0.82 -> 0.863, 0.85 -> 0.857, 0.90 -> 0.837, 1.0 -> 0.832 mean accuracy.  0.82 and 0.85 differ
    by less than the replicates' spread; 0.85 is the safer one for subjects bulkier than the
    synthetic bodies (whose limbs are 0.85-1.05 of the reference radii, times a girth of
    0.8-1.2)."""
    collision_radius_factor: float = 0.8
    """Radii used for the self-collision test, as a fraction of the model radii (soft tissue
    deforms; the reference radii are generous).  0.65 / 1.0 at 400 points (large tuning set)
    and 0.9 at 1000 (tune split): none better."""
    zsurface_tolerance: float = 0.02
    """How far a capsule surface may lie in front of the observed depth d before it is pushed
    back, constant part (metres; model error): the tolerance is this plus
    ``optimiser.zsurface_tolerance_z2 * d^2``.  Large tuning set (baseline 0.870): 0.01 / 0.03
    -> 0.870 / 0.854; 0.01 / 0.04 at 400 points, 0.03 at 1000: none better."""
    zsurface_tolerance_z2: float = 0.003
    """Depth-dependent part of the Z-surface tolerance (1/metre): range sensors' noise grows with
    the square of the distance (not tuned on its own)."""
    zsurface_window: int = 1
    """The observed depth of a model point is the nearest foreground depth within this many
    pixels of its pixel (a single noisy or mixed pixel is no evidence of free space).  Large
    tuning set (baseline 0.870): 2 pixels -> 0.864."""
    zsurface_footprint: float = 2.0
    """A model point the Z-surface would push back is left alone when the depth observed at any
    of eight points on the circle of this many times its capsule's radius about it (in the
    image) lies at or in front of the capsule's surface (:func:`._kernels.project_zsurface`):
    the capsule's own pixels are beside it.  0: the axis's pixel alone decides (as before).  A
    forearm pointing at the camera is a blob of a few pixels; a centimetre or two sideways, its
    axis's pixels see the trunk behind it, and each iteration pushed it back along the ray until
    it lay on the trunk (with the true arm as the start, five iterations ended it 0.24 m off on
    the close split's ``desk_desk_work_hips``; without the Z-surface, or with this, 0.04 m).
    Close split, tune part (``benchmarks/bench_closerange.py``), arms only: 0 -> upper body
    0.757, reaching hands 0.559; 2 -> 0.867, 0.787; every capsule: 1 -> 0.829, 0.666, 2 ->
    0.850, 0.697 (the thighs then fold into the visible body: knees out of view placed out
    0.802 -> 0.748 / 0.760, arms only 0.821).  Whole-body tune split 0.921 / 0.924 (mean /
    pooled) -> 0.920 / 0.924 (arms only), 0.918 / 0.924 (every capsule)."""
    zsurface_footprint_arms: bool = True
    zsurface_footprint_cut_only: bool = True
    """``zsurface_footprint`` only on the frames where the person is cut off (the silhouette
    touches the image's top or bottom edge, its outline ends on something nearer, or
    ``upper_body``): close to the camera, where forearms point at it.  On a person seen whole the
    footprint left the arms' capsules, thicker than a mesh body's arms, unpushed in front of
    the surface: mesh tune split (``benchmarks/bench_split.py``, pooled) 0.856 without the
    footprint, 0.845 with it on every frame (``wave`` 0.975 -> 0.947, ``kick`` (ToF) 0.962 ->
    0.932, ``tennis_swing`` 0.799 -> 0.713).  False: on every frame."""
    """``zsurface_footprint`` for the arms' capsules only (upper arms, forearms, palms); False:
    every capsule's."""
    zsurface_max_push: float = 0.15
    """A pixel whose depth lies farther than this behind the model's surface is not trusted to
    show the person (masks spill onto the background at their edges) and does not push (metres).
    Large tuning set, mean of 7 replicates: 0.10 -> 0.858, 0.15 -> 0.870, 0.20 -> 0.863,
    0.30 -> 0.848 mean accuracy; 15-sequence tune split (2 replicates) 0.850 / 0.859 at 0.30 ->
    0.867 / 0.863 at 0.15; walks across the view 0.541 / 0.493 -> 0.519 / 0.532."""
    silhouette_tolerance: float = 2.5
    """Centre-line points this close to the silhouette (full-resolution pixels) count as inside:
    foreground masks are uncertain by a pixel or two at their boundary.  1.5 / 4 at 400 points
    and 4 at 1000 (tune split): none better."""

@dataclass(frozen=True)
class AcquisitionConstants:
    """(Re-)acquisition of a new or lost person (:mod:`rangetrack.tracker.acquisition`)."""

    init_iterations: int = 40
    """Iterations when (re-)acquiring the person from the reset pose.  36 / 38 / 40 / 42 / 44
    move the 64 walks across the view between 0.624 and 0.668 and the large set between 0.896
    and 0.910 (``docs/tracker.md``, tuning sets): noise, used as the acquisition's replicates."""
    truncated_scale_factors: tuple = (1.1, 1.2, 1.35, 1.6, 2.0, 2.4)
    """When the silhouette touches the image's top or bottom edge (the person is cut off), h
    from its height is a lower bound: these multiples of it are also tried at acquisition
    (clipped to ``scale.max``).  A person cut off at the waist shows half their height: with
    factors up to 1.35 only, three rendered waving people cut above the hips
    (``tests/tracker/test_detector_acquisition.py``'s crop) were acquired at h = 0.68 with the
    legs folded up into the trunk (upper body 0.22-0.33 of joints within 10 cm after 20
    frames); with 1.6, 2.0 and 2.4 at h = 1.0-1.2, the legs below the image (0.67-1.0)."""
    truncated_scales: tuple | None = (0.9, 1.0, 1.1)
    """A cut-off person's candidate scales h (absolute: 1.52, 1.69 and 1.85 m for the prototype's
    1.686 m; each raised to the silhouette's height, a lower bound), instead of
    ``truncated_scale_factors`` times that height (None).  A person seen from the waist or the
    chest up fits a small body with its legs folded away about as well as the true one, so the
    silhouette's multiples (0.55-1.2 for a silhouette of h 0.5) left h to the objective's choice
    between 0.8 and 1.0, a knife edge that single sequences swung on by 0.2-0.3; among three adult
    sizes the objective mostly picks the nearest.  The detections' h (``detector_scale``) is kept
    within these too for a cut-off person.  Close split's tune part (docs/tracker.md, issue 26),
    None -> (0.9, 1.0, 1.1): the acquired h's median relative error 0.121 -> 0.039, upper body
    within 10 cm 0.757 -> 0.787, reaching hands 0.559 -> 0.626, out of view marked inferred 0.898
    -> 0.936, visible marked tracked 0.899 -> 0.921, knees out of view placed out 0.802 -> 0.780.
    (An earlier session, with the XML's body, measured 0.832 -> 0.823 and kept it off.)  A child
    cut off by the image's edge is acquired at 0.9 at least."""
    min_confidence: float = 0.0
    """At (re-)acquisition, the whole body is fitted (at each candidate scale) to the detections at
    least ``detector.min_confidence`` confident and, as another start, to those at least this
    confident, beside the reset pose's placements; while tracking only the former are used.
    Mid-motion acquisition on the tune split (``benchmarks/bench_acquisition.py --every 20``,
    accuracy over the 30-frame windows), one set of detections at least this confident: 0.6 0.800
    (with or without ``acquisition.detector_scale``), 0.3 0.837 (with), 0.0 0.855 (without) and
    0.866 (with); both sets, 0.6 and 0.0, with: 0.867.  Whole tune sequences 0.929 / 0.930 (mean /
    pooled) against 0.930 / 0.930 at 0.6 alone.  Fitting the detections with left and right
    exchanged as well (a body seen from behind) lowered the windows to 0.848: the objective
    preferred the mirrored fit where it was wrong as often as where it was right."""
    facing_weight: float = 1.0
    """With ``facing``: at (re-)acquisition every start's objective G gains this x half the frame's
    facing estimate's calibrated log-odds for it (:func:`rangetrack.tracker.proposals.facing_term`):
    the capsules fit a body and its mirror image about equally."""
    facing_turn: float = 0.2
    """With ``facing``: at (re-)acquisition a start (the reset pose's placements, the detections'
    fits) whose facing the estimate gives at most this probability (calibrated by
    ``detector.facing_gain``) is tried turned round as well (:func:`rangetrack.body.model.turn_round`)."""
    detector_scale: bool = True
    """At (re-)acquisition, h fitted to the detected joints
    (:func:`rangetrack.body.fit.scale_from_joints`) is a candidate scale also when the person is
    seen whole (always when cut off by the image's edge): a person bending forward, sitting or lying
    is not as tall in the image as upright.  Mid-motion acquisition of ``bend_forward`` (rendered,
    seed 0, from frame 60): 0.21 of joints within 10 cm over 30 frames at the silhouette's h = 0.65,
    1.00 with h = 0.93 from the detections."""
    detector_scale_lengthwise: bool = False
    """With ``detector_scale``, for a person seen whole: h from the detected links along the body
    only (:func:`rangetrack.body.fit.lengthwise_links`: the limbs, head to neck, neck to torso),
    not across it (the shoulders', the hips' widths, the shoulders and hips to the trunk's
    midline).  Side-on or turned away the detector puts the two sides' joints about the same
    place, so the widths shrink and the median fell (test split's cmu_131_03, side-on, turned 75
    degrees from the camera: acquired at h 0.92 rather than the silhouette's 1.03, true 1.13).
    The detections' h against the true one on the tune split and the 4 facing motions (every
    fifth frame, 1062 frames; the confident detections, ``detector.min_confidence``): median
    error 7.6 % -> 4.4 %, within 5 % 0.22 -> 0.58 of the frames (all of them 7.7 % -> 4.1 %
    facing the camera, 9.7 % -> 5.7 % side-on or turned away; the lateral links are short even
    facing it).  Tracking (``docs/tracker.md``): tune split 0.921 / 0.924 -> 0.916 / 0.922
    (mean / pooled; one walk, cmu_131_01_s1011, 0.903 -> 0.825 at h 0.93 rather than 0.98, true
    0.97), mid-motion acquisition (``bench_acquisition.py --every 20``, 190 starts) 0.861 ->
    0.862, test split 0.839 / 0.874 -> 0.876 / 0.887 (cmu_131_03 0.432 -> 0.748), mesh test
    split 0.835 / 0.841 -> 0.801 / 0.820 (cmu_131_02 0.843 -> 0.767): the objective takes the
    less biased h more often, and a few per cent short tracks no better than the silhouette's,
    so off.  Tried: the detections' h a candidate only
    when above the silhouette's (a person seen whole is at least that tall, but with the arms
    raised): mid-motion acquisition 0.851 (a hand stand 0.603 -> 0.494), not kept.  A person cut
    off by the image's edge keeps every link (fewer are seen)."""
    knees: float | None = 0.3
    """At (re-)acquisition, a pose whose knees bend backwards by at least this (the sine of
    :func:`rangetrack.body.model.knee_flexion`) is turned round, if the turned pose, optimised,
    fits better and bends its knees forwards by as much (None: off).  The detector takes a
    person seen from behind for one seen from the front, and a front-back symmetric body fits
    both.  Walks away from the camera (``benchmarks/make_tune_set.py out/walkback --walk-yaws 120
    180 --per-motion 4 --frames 120``, 8 sequences): off 0.698, 0.15 0.731, 0.3 0.731; turning
    round whenever the energy is lower, whatever the knees, 0.777 but mid-motion acquisition on
    the tune split 0.843 (kicks and turns turned the wrong way); with 0.3 that is 0.863 against
    0.867 off, whole tune sequences 0.929 / 0.930 either way.  The same turn proposed while
    tracking (0.15 / 0.3 / 0.5: 0.737 / 0.727 / 0.742 on the walks) did not add beyond noise."""
    round_iterations: int = 10
    """Iterations of each candidate of the acquisition rounds (10 and 20 score the same)."""
    truncated_below: float | None = 0.8
    """A silhouette shorter than this scale h (as if upright and whole) is treated as cut off
    too, and ``truncated_scale_factors`` are tried: a person seated behind a desk, or on a sofa
    behind a table, shows the upper body only, the outline ending above the image's edge.  None:
    only a silhouette touching the image's edge (or, with ``front_occlusion``, a nearer surface).
    Close split's tune part (docs/tracker.md, issue 26): with the other close-range changes,
    upper body 0.765 with it, 0.746 without."""
    truncated_pitches_deg: tuple = (-30.0, -15.0, 15.0, 30.0)
    """When the person is cut off (several candidate scales), the reset pose is also placed
    tipped by these angles about the camera's x axis through the head (degrees; negative: the
    head towards the camera): a camera near a person looks down at them from a monitor or up
    from a table, and the body then leans in the image by as much.  Close tune: upper body
    0.765 -> 0.804 (``desk_face_chest`` 0.59 -> 0.94)."""
    truncated_seated_pitches_deg: tuple = (0.0, -15.0, 15.0)
    """When the person is cut off, the reset pose is also placed seated
    (:func:`rangetrack.body.model.seated`: the thighs towards the camera, the shanks down),
    tipped by each of these angles as in ``truncated_pitches_deg``: a person at a desk or on a
    sofa.  Close tune: upper body 0.804 -> 0.832, knees out of view placed out 0.907 -> 0.878."""

@dataclass(frozen=True)
class SearchConstants:
    """The per-frame search while tracking (:mod:`rangetrack.tracker.search`): the smooth update's
    and the proposals' budgets, their early check, the feasibility preference."""

    iterations: int = 10
    """Iterations of the 3-step loop per frame for m = 0.  At 400 points 8 or 13: none better;
    at 1000 points 12 -> tune 0.899 / 0.913 but large set 0.891 against 0.893, and with the
    final link passes 0.901 / 0.907 against 0.915 / 0.922."""
    proposal_points: int = 300
    """Proposals are optimised on every n-th point, n the smallest making them at most this
    many (they are scored on all points).  At 1000 points, large tuning set (7 replicates) and
    tune split: 200 -> 0.878, 0.893 / 0.899; 300 -> 0.893, 0.887 / 0.897; 400 -> 0.888,
    0.893 / 0.901; full / aicp speed 0.67, 0.66, 0.60.  Scoring them on these points too (the
    data term scaled to all) was worse: tune split 0.879 / 0.887 at 200, 0.882 / 0.895 at 400."""
    proposal_iterations: int = 5
    """Iterations for the scheduled jump proposal (started from the m = 0 result with the jump
    applied).  8 at 400 points (large tuning set): not better."""
    proposal_check_iteration: int = 3
    """A jump proposal whose energy (on its points) after this many iterations exceeds the
    smooth update's by more than ``search.proposal_abort_margin`` per point is dropped there (-1:
    never).  On the 15-sequence tuning split, after 3 of their 5 iterations 70% of the arm and
    limb proposals were more than 0.1 per point worse, and 1 of the 140 that won was among them
    (after 2 iterations: 74%, and 4 of the winners).  Large tuning set, mean of 7 replicates:
    0.849 (after 2: 0.847) against 0.853 without the check; 320x240 ``full``: 424 -> 462-495
    fps (benchmarks/bench_tracker.py).  A check at or past the proposal's last iteration never
    happens."""
    reset_iterations: int = 20
    """Iterations for the reset proposal (m = 7), which starts far from the current pose (it is
    scheduled one frame in seven; tuning set with 2 reset orientations: 12 -> 0.831,
    20 -> 0.837, 25 -> 0.827 mean accuracy)."""
    reset_check_iteration: int = 10
    """The same check for the reset proposal, after this many of its iterations (it starts far
    from the data and closes in slowly: after 10 iterations 90% of the resets were more than
    0.1 per point worse, and 1 of the 13 that won).  After 6 / 8: tune split 0.902 / 0.917 and
    0.912 / 0.921 against 0.916 / 0.925."""
    proposal_abort_margin: float | None = 0.1
    """Energy margin per point of the early rejection above (w_data = 1250 / m^2: 0.1 is the
    energy of a point 9 mm off its capsule); None: every proposal runs all its iterations (and
    the ``search.twist_cos_min`` preference is unbounded)."""
    hip_extension_max_deg: float | None = 60.0
    """With ``jumps``: a pose whose thigh points more than this many degrees behind the trunk
    (:func:`rangetrack.body.model.hip_extension`; a person's reaches 20-30, the whole-body tune
    split's truth 22) is infeasible, as a twisted one is (``twist_cos_min``): a body cut off by
    the image's edge or hidden below a desk fits as well with its legs folded up behind the
    visible trunk.  At 45 the tune split's time-of-flight hand stand lost 0.08 (0.793 -> 0.715);
    at 60 nothing, and the close tune part scores the same as at 45.  None: no limit."""
    twist_cos_min: float | None = 0.0
    """With ``jumps``, beyond the paper: the pelvis may turn at most this far from the chest (cosine
    of the angle about the spine between the hips' and the shoulders' left-right lines; 0: 90
    degrees, beyond a person's reach; the benchmark's ground truth never goes below 0.55).  A
    twisted candidate wins a frame, or an acquisition, only if every candidate is twisted: seen
    side-on, a track whose legs have exchanged sides fits as well as the right one.  Walks across
    the view (``benchmarks/make_tune_set.py out/tune_yaw --per-motion 3 --walk-yaws -90 -60 60 90``,
    12 sequences, 2 replicates): 0.517, 0.485 -> 0.541, 0.493 mean accuracy; large tuning set, 7
    replicates: 0.849 -> 0.848 (no change).  A twisted smooth update loses to any untwisted proposal
    that has passed its early check (``search.proposal_abort_margin``): that check is what bounds
    how much worse a replacement may fit (both figures were measured with it on).  None: no check."""

@dataclass(frozen=True)
class ProposalConstants:
    """The generators of proposals beyond the paper's library (:mod:`rangetrack.tracker.proposals`)."""

    reset_orientations: int = 2
    """In how many orientations the reset proposal is tried (each one a candidate, every time
    the reset is scheduled): 1 = upright only; 2 adds upside down with the back to the camera
    (a handstand); 3 adds upside down facing it (a cartwheel).  Tuning set (upside-down resets
    with the arms past the head, 20 reset iterations): 1 -> 0.809, 2 -> 0.837, 3 -> 0.822 mean
    accuracy; cycling through 2 orientations, one per reset, instead: 0.828."""
    unexplained_distance: float = 0.08
    """A point farther than this outside every capsule surface is unexplained (metres), for the
    limb proposal (tuning set, 15 sequences: 0.05 -> 0.844, 0.08 -> 0.856, 0.10 -> 0.840 mean
    accuracy; without limb proposals 0.817)."""
    unexplained_link: float = 0.06
    """Unexplained points closer than this belong to one cluster (metres; not tuned on its own)."""
    unexplained_min_fraction: float = 0.006
    """Clusters holding fewer than this fraction of the frame's points propose nothing (a
    fraction, not a count: a person far away gives fewer points, and a hand fewer still).
    Before, a fixed 8 points: a hand 4.5 m away gave 6.  Large tuning set (7 replicates)
    8 points -> 0.901, 6 points -> 0.899, fraction 0.004 -> 0.904, 0.006 -> 0.908; walks
    across the view 0.581, 0.602, 0.603, 0.604; 15-sequence tune split (mean / pooled) 0.915 /
    0.922, 0.918 / 0.926, 0.903 / 0.911, 0.916 / 0.925 (0.008: 0.914 / 0.922)."""
    unexplained_min_points: int = 3
    """... and never fewer points than this."""
    limb_candidates: int = 1
    """How many limbs, nearest to the cluster first, are each bent into it as a proposal.  2:
    15-sequence set 0.846 against 0.856; at the final configuration tune split 0.904 / 0.910
    against 0.916 / 0.925, walks across the view 0.579 against 0.740."""
    limb_placements: bool = True
    """For a leg, the limb proposal compares three placements into the cluster: its end into it
    (two-bone inverse kinematics, the current bending plane), or its knee into it with the shank
    keeping its direction or continuing the thigh; it starts from the one that explains the
    cluster's points and the leg's own best
    (:func:`rangetrack.tracker.unexplained.limb_to_cluster`).  A thigh swinging towards the camera
    leaves its knee's points unexplained, and the end placement put the foot there. 5 replicates
    (``acquisition.init_iterations`` 36-44), off -> on: tune split 0.916 -> 0.922 (its walks towards
    the camera 0.819 / 0.826 -> 0.899 / 0.916, a kick 0.975 -> 0.919), large tuning set 0.906 ->
    0.905, 64 walks across the view 0.647 -> 0.654, tip_over 0.776 -> 0.777; mid-motion acquisition
    windows unchanged.  Of the three, the end and the straight knee only: walks 0.642, large set
    0.900; the straight knee only: 0.626, 0.904; for the arms as well: tune split 0.908 (tennis
    swings 0.924 / 0.878 -> 0.834 / 0.759).  Off: the end into the cluster only."""
    arm_reacquire_ahead: float | None = 0.15
    """Arm re-acquisition (part of ``jumps``; None: off; :mod:`rangetrack.tracker.arm_reacquisition`):
    the points within an arm's reach at least this much nearer the camera than its shoulder
    (z, metres) that no arm explains and that lie more than two ``objective.sigma_data`` outside
    their capsule are its blob; the arm is proposed again with its hand at the blob's point
    nearest the camera and at the detector's hand vote, its elbow bent down and out.  Tune
    parts, off -> 0.15 (with ``optimiser.zsurface_footprint``): close split upper body 0.867 ->
    0.881, reaching hands 0.787 -> 0.803 (``desk_cross_arms_chest`` 0.510 -> 0.652, the others
    within 0.02 or better); whole-body tune split 0.920 / 0.924 -> 0.926 / 0.931 (mean /
    pooled).  Without the two-sigma bound the trunk's own front was a blob on most frames (close
    tune 0.882 / 0.790, but 320x240 ``full`` at 0.79 of the speed, and crossed arms took each
    other's hands: ``sofa_cross_arms_hips`` 0.708); 0.25 on the camera's distance rather than
    the depth: close tune 0.860."""
    relabel_cue: float | None = -0.3
    """Relabelling proposal (part of ``jumps``; None: off).  Feet point forwards, and a front-back
    symmetric body fits the points as well with the legs' (or the arms') left and right
    exchanged: seen side-on, a track settles with its hips facing backwards and stays so.  The
    running mean of :func:`rangetrack.body.model.toe_facing` (the feet's direction against the
    hips' and the shoulders' facing) is kept while the body is upright; when it falls below
    this, the pose with that half's sides exchanged is a proposal, scored without the jump
    penalty (the capsules are the same in space: the feet decide the labels, the objective
    only rejects a relabelling that fits worse).  Walks across the view: off -> 0.604, -0.2 ->
    0.747, -0.3 -> 0.740, -0.4 -> 0.715; large tuning set (7 replicates) 0.908 at all three;
    tune split and tip_over set unchanged."""
    relabel_rate: float = 0.2
    """Per-frame rate of the running mean of the feet's facing cue (0.1 -> 0.694 and 0.3 ->
    0.747 on the walks across the view, at cue -0.3)."""
    relabel_upright: float = 0.7
    """The cue is kept only while the spine is within acos(this) of the image's up direction
    (otherwise the running mean restarts): feet point where a person walks, not in a hand
    stand, where the feet are pointed (a relabelling there took the ToF hand stand of the tune
    split from 0.782 to 0.716)."""
    walk_distance: float | None = 0.3
    """Walking-direction proposal (part of ``jumps``, with ``proposals.relabel_cue``; None: off).
    People walk forwards, and a front-back symmetric body fits a walker turned round (left and right
    exchanged) as well as the right way: when the hips' centre has moved more than this (metres,
    across the spine) over the last ``proposals.walk_frames`` frames and the body, upright
    (``proposals.relabel_upright``), faces against that motion (cosine below
    ``proposals.relabel_cue``), the pose turned round (:func:`rangetrack.body.model.turn_round`) is
    a proposal, without the jump penalty.  A person walking backwards is turned round wrongly.  On
    the tracks of the 64 walks across the view, the cue over 15 frames picked out 307 frames, every
    one of them tracked turned round (311 of the 761 such frames had moved 0.3 m); on the large
    tuning set, the tune split and tip_over, none (0.5 m or 0.3 m over 30 frames: none either; 0.2 m
    over 15 frames: 25 false cues, 0.25 m over 10 or 12 frames: 12 and 8, all as a hand stand begins
    and the hips swing backwards). 5 replicates, 64 walks: 0.672 -> 0.729 (0.4 m over 30 frames) ->
    0.735 (0.3 m over 15: a walker acquired turned round is turned sooner); large set (0.913), tune
    split (0.928) and tip_over (0.774) unchanged at both."""
    walk_frames: int = 15
    """Frames over which the walking direction is measured (chosen with
    ``proposals.walk_distance``: 0.3 m over 15 frames, see there)."""
    walk_iterations: int = 10
    """Iterations of the walking-direction proposal, without the early check (turned round, it
    fits about as well as the pose until its toes and the trunk's small front-back offsets have
    settled): 64 walks across the view, single runs, 5 -> 0.722, 10 -> 0.735, 20 -> 0.735."""
    trunk_refit: float | None = 0.04
    """Trunk proposal (part of ``jumps``): when the pose's trunk joints (neck, torso, shoulders,
    hips) lie more than this times h (metres at h = 1, root-mean-square) from the reference trunk
    fitted rigidly to them, the pose with that rigid reference trunk (limbs and head moved with
    their roots, :func:`rangetrack.body.model.rigid_trunk`) is a proposal.  The link tolerance lets
    a trunk deform, and a deformed one can settle in a local minimum no proposal of the library
    leads out of (a far, tall subject's left shoulder squeezed into the chest, its upper arm upside
    down, for a whole walk). 5 replicates (``acquisition.init_iterations`` 36-44), none / 0.03
    (single run) / 0.04 / 0.05 / 0.07: large tuning set 0.905 / 0.910 / 0.915 / 0.913 / 0.910, 64
    walks across the view 0.654 / - / 0.676 / 0.672 / 0.671; checked on the tune split 0.922 / 0.917
    / 0.928 / 0.930 / 0.925 and tip_over 0.777 / - / 0.774 / 0.771 / 0.779.  None: off."""
    trunk_refit_wait: int = 2
    """After a trunk proposal that lost, the next one comes no sooner than this many frames later,
    for speed: a subject whose proportions differ from the reference body's keeps a deformed
    trunk (with no wait the proposal was tried on 69 % of the ToF tennis swing's frames of the
    test split and won 2; `full` / `aicp` 0.59 -> 0.53 at 320x240).  5 replicates, wait 0 / 2 /
    4 / 8: large tuning set 0.915 / 0.913 / 0.908 / 0.907, 64 walks 0.676 / 0.672 / 0.664 /
    0.660, tune split 0.928 / 0.928 / 0.928 / 0.927, tip_over 0.774 / 0.774 / 0.781 / 0.780."""
    mirror_cue: float = 2.0
    """With ``facing``: the mirror proposal (the pose turned round) comes when the facing
    estimates' accumulated log-odds that the track faces the wrong way exceed this
    (minus :func:`rangetrack.tracker.proposals.facing_logit`, summed over the detector's frames
    with ``mirror_decay``)."""
    mirror_decay: float = 0.7
    """With ``facing``: each detector frame keeps this share of the mirror cue before adding its
    own evidence (a leaky sum: a few frames of agreeing estimates outweigh one wrong one)."""

@dataclass(frozen=True)
class DetectorConstants:
    """The body-part detector's runs and detections (section 4.3; :mod:`rangetrack.detector`)."""

    every: int = 5
    """While tracking, the detector runs on every this-many-th frame (it always runs at
    (re-)acquisition): 2.2-2.7 ms per run at 320x240 (``benchmarks/bench_detector.py``) is most
    of a frame's budget.  Tune split (mean / pooled), confidence 0.3 and distance 0.15: a first
    3,000-frame model every frame (refit 6) 0.903 / 0.902, every third frame 0.914 / 0.916; a
    30,000-frame model every third frame 0.924 / 0.929; the shipped 45,000-frame model,
    confidence 0.6 and distance 0.3, every third frame (1000 pixels) 0.926 / 0.929, every fifth
    (600 pixels) 0.930 / 0.930; without the detector 0.928 / 0.931.  ``full`` at 320x240
    (``benchmarks/bench_tracker.py``, one quiet run each): 319 fps every third frame, 398 every
    fifth with 600 pixels."""
    pixels: int = 400
    """About this many of the person's pixels are classified per run of the detector (a regular
    grid).  Tune split, every 10th frame, an early 30,000-frame model: 500 / 1000 / 2000 pixels
    -> mean AP at 10 cm 0.418 / 0.429 / 0.427 (``benchmarks/bench_detector.py
    --target-pixels``); the shipped model: 600 pixels 0.005 below 1000, in about 1.5 ms a run
    instead of 2.2; 300 / 400 / 600 pixels 0.757 / 0.758 / 0.758, and with the tracker (after
    the acquisition from every detection) 400 pixels against 600: whole tune sequences 0.930 /
    0.930 against 0.929 / 0.930, mid-motion acquisition 0.861 against 0.863; the forest's time
    goes with the pixels."""
    min_confidence: float = 0.6
    """Detections less confident than this are not used (confidence in (0, 1)).  Tune split,
    every third frame: 0.3 (distance 0.15) -> 0.924 / 0.929, 0.6 (distance 0.3) -> 0.929 /
    0.932."""
    distance: float = 0.3
    """While tracking, a detection farther than this from the smooth update's joint makes a
    proposal (metres); nearer ones agree with the track and add nothing.  Tune split, every
    third frame: 0.15 (confidence 0.3) -> 0.924 / 0.929, 0.3 (confidence 0.6) -> 0.929 / 0.932."""
    refit: int = 6
    """While tracking, when at least this many joints' detections disagree with the smooth update
    (``detector.distance``), the whole body fitted to the detections is a proposal too (tune
    split: 6 and never the same, 0.929 / 0.932)."""
    track_sides: bool = True
    """While tracking, the detections' left and right are advisory: each limb's pair of chains
    (the shoulders, elbows and hands; the hips, knees and feet) is assigned to the track's sides
    by its own smooth update, the assignment (as labelled or exchanged) whose joints lie nearer
    to the track's (:func:`rangetrack.tracker.proposals.sides_by_track`), so no detector proposal
    turns a track round.  The shipped detector labels every body as if it faced the camera, its
    left and right mirrored on a person who turns away; the front-back symmetric capsules fit the
    mirror image as well as the truth, and the whole body fitted to mirrored detections turned
    well-fitting tracks round (``docs/detector.md``).  At (re-)acquisition there is no track: the
    labels count as given.  False: the labels as given while tracking too (before session 13).
    Tune split: no change (0.921 / 0.924; while tracking the detector's limb proposals won 2 of
    its 4106 frames, its whole-body fit none); the 4 facing motions of the tune split (primitive
    bodies, rendered at main): 0.704 -> 0.801, the walk away from the camera 0.544 -> 0.935
    (mirrored frames 0.54 -> 0)."""
    side_swap_cost: float | None = 10.0
    """With ``track_sides``: where the detections as labelled exchange some limbs' sides against
    the track's (:func:`rangetrack.tracker.proposals.sides_by_track`) and at least ``refit`` of
    them disagree with it, the whole body fitted to them as labelled is a proposal too, its
    log P(m) lower by this: a track takes the detector's sides only where it fits the depth far
    worse than they do (None: never; a lost track, re-acquired, takes them as given).  Not tuned:
    0 and 10 measured alike.  Tune split, the test split and the tune split's 4 facing motions:
    identical to None per sequence (0.921 / 0.924, 0.839 / 0.874, 0.801); the test split without
    the jumps (Fig. 6's ablation, where no other proposal turns a mirrored track back) 0.782 /
    0.808 -> 0.812 / 0.823 (labels as given 0.821 / 0.833)."""
    facing_confidence: float = 0.0
    """With ``facing``: the facing estimate counts from this confidence on (the resultant length
    of its pooled azimuth distribution, :class:`rangetrack.detector.facing.Facing`); a less
    confident one neither orients the detections nor weighs in the objective."""
    facing_gain: float = 9.0
    """With ``facing``: the facing estimate's log-odds that a pose faces the right way rather than
    its mirror image are this times the logit of the pooled probability that its left-right axis
    lies within 90 degrees of the estimate's (:func:`rangetrack.tracker.proposals.facing_logit`):
    the pooled distribution of the anchors' broad leaves is under-confident.  Calibrated on the
    tune split (mesh bodies, the 19 sequences with the 4 facing ones, every fifth frame with the
    body upright or upside down, 1049 frames, the estimate on the right side in 0.722 of them):
    the maximum-likelihood gain 8.9."""
    facing_weight: float = 0.0
    """With ``facing``: the facing estimate's weight in the objective G of the frames it is made
    on, while tracking: every candidate (the smooth update too) gains ``facing_weight`` x half
    its calibrated log-odds (``facing_gain``), so a pose turned round competes with its mirror
    image on the estimate, not on the front-back symmetric capsules alone.  0: the estimate
    counts only through the mirror proposal's accumulated evidence (``proposals.mirror_cue``)."""

@dataclass(frozen=True)
class ScaleConstants:
    """The body scale h (:mod:`rangetrack.tracker.scale`)."""

    min: float = 0.5
    """Lower bound of the body scale h (reference height 1.70 m; not tuned: a child of 0.85 m)."""
    max: float = 1.25
    """Upper bound of the body scale h (not tuned: 2.1 m)."""
    rate: float = 0.0
    """Per-frame rate of the slow update of h towards the scale of the fitted trunk links.  h is
    estimated from the silhouette's metric height whenever the person is (re-)acquired; on the
    tuning set the slow update made h drift (rate 0.01: accuracy 0.767 vs 0.779 without), so it
    is off by default."""
    drift: float = 0.1
    """h stays within this fraction of its first estimate (from the silhouette's height): the
    fitted lengths alone would let h run away when the model stretches to explain stray points."""

@dataclass(frozen=True)
class ShapeConstants:
    """The person's own body, with ``shape_adaptation`` (:mod:`rangetrack.tracker.shape`)."""

    radii: bool = False
    """With ``shape_adaptation``: the upper arms', forearms', thighs' and shanks' capsule radii from
    the spread of their points across the limb's image (sqrt(3) times its standard deviation, times
    ``optimiser.radius_scale``).  Tune split with adaptation (``docs/tracker.md``, the
    shape-adaptation tables): on -> 0.926 against 0.928 (the first settings)."""
    min_frames: int = 30
    """A bone (limb) measured in fewer frames keeps the prototype's length (radius) and tolerance.
    Tune split with adaptation (``docs/tracker.md``, the shape-adaptation tables): 15 -> 0.927
    against 0.927 (tennis_swing_s1006 0.908 -> 0.874); 10 (with ``shape.prior_sd``) -> 0.921 against
    0.921."""
    prior_sd: float | None = 0.05
    """With ``shape_adaptation``: the links' targets are the estimate weighed by inverse variance
    against h times the prototype's length, whose relative spread this is (the estimate's: its
    standard error), so that a bone may act after fewer frames (``shape.min_frames``); None: the
    estimate itself.  Tune split with adaptation (``docs/tracker.md``, the shape-adaptation tables):
    0.05 -> 0.931 / 0.930 against 0.929 without the prior; 0.03 (at 10 frames) -> 0.925,
    hand_stand_s1005 0.786."""
    act_margin: float | None = None
    """With ``shape_adaptation``: a bone's estimate acts on its links only when it differs by more
    than this fraction from what a person of the prototype's proportions measures (h times the
    prototype's length times ``PROTOTYPE_TO_BONE / FIT_TO_BONE`` of :mod:`rangetrack.body.shape`): a
    person the prototype fits is tracked as without adaptation.  None: every bone measured in
    ``shape.min_frames`` frames acts.  Tune split with adaptation (``docs/tracker.md``, the
    shape-adaptation tables): 0.05 / 0.03 -> 0.928 / 0.923 against 0.929."""
    min_tolerance: float = 0.08
    """The link tolerance of a bone whose length is known exactly (fraction of its length): the
    frame-to-frame play of fitted joint centres.  Tune split with adaptation (``docs/tracker.md``,
    the shape-adaptation tables): 0.05 -> 0.920-0.923, 0.10 -> 0.917-0.924, 0.12 -> 0.918-0.929,
    against 0.927-0.929 at 0.08."""
    max_deviation: float | None = None
    """An estimated bone length stays within (1 +/- this) h times the prototype's (None: the
    ``optimiser.link_tolerance``, the range the prototype's links allow; not tuned)."""
    bones: tuple | None = None
    """The bones (names of :data:`rangetrack.body.shape.LENGTH_NAMES`) whose estimates the link
    projection uses; None: all.  Tune split with adaptation (``docs/tracker.md``, the
    shape-adaptation tables): limbs and widths only -> 0.925, limbs and hips only -> 0.927, all
    0.928-0.929."""
    skip_pinned: bool = True
    """A link the projection holds at an end of its tolerance measures nothing: the fit would have
    it longer (shorter) still, often for the capsules' geometry rather than the bone's (a shank
    stretched to put the foot capsule on the foot), and the estimate would follow the range's end
    outwards.  Tune split with adaptation (``docs/tracker.md``, the shape-adaptation tables):
    without it 0.923, with it 0.920 (tolerance 0.05, 10 frames, settle 5); 0.927 with it at the
    defaults' 0.08, 30 frames and settle 15: kept for the reason above, not for a figure."""
    max_outliers: float = 0.05
    """A frame whose pose leaves more than this fraction of its points outside the outlier distance
    measures nothing (but see ``shape.outlier_ratio``).  Tune split with adaptation
    (``docs/tracker.md``, the shape-adaptation tables): 0.1 -> 0.927, 0.05 -> 0.928; with
    ``shape.release_ratio`` 1.5, 0.04 -> 0.928 against 0.929."""
    outlier_ratio: float | None = 1.25
    """The outlier bound relative to the sensor's own level: a frame also measures when its outlier
    fraction is at most this times the running lower quartile of the fractions since the person was
    acquired (a time-of-flight camera's flying pixels leave 8-19 % of the points unexplained by any
    pose, the structured-light one's 3-5 %).  None: ``shape.max_outliers`` alone.  Tune split with
    adaptation (``docs/tracker.md``, the shape-adaptation tables): 1.25 -> 0.927 against 0.928
    alone; with ``shape.release_ratio`` 1.5, 0.929 against 0.928 alone."""
    outlier_step: int = 3
    """With ``shape_adaptation`` (without ``shape.radii``): a frame's outlier fraction is measured
    on every this-many-th of its points (the correspondence pass is most of the adaptation's cost).
    Tune split with adaptation (``docs/tracker.md``, the shape-adaptation tables): 1 -> 0.931, 2 ->
    0.911, 3 -> 0.921 (pooled 0.930, -, 0.920); the adaptation's cost ratio 0.912 on all points,
    0.958 on every 3rd (``benchmarks/bench_shape_cost.py``)."""
    release_ratio: float | None = 1.5
    """With ``shape_adaptation``: a frame whose outlier fraction exceeds this times the measuring
    bound (``shape.max_outliers``, ``shape.outlier_ratio``), or won by a reset, has the next frame's
    links free again (the prototype's targets and ``optimiser.link_tolerance``): a track in trouble
    (a fast inversion) recovers better with flexible links.  None: always held.  Tune split with
    adaptation (``docs/tracker.md``, the shape-adaptation tables): 1.0 / 1.25 / 1.5 / 2.0 -> 0.924 /
    0.922 / 0.929 / 0.928."""
    max_ray_cos: float = 0.6
    """A bone is foreshortened, and not measured, when the cosine between it and the line of
    sight exceeds this (0.6: within 53 degrees of the line of sight; not tuned)."""
    min_seen: float = 0.6
    """A bone is measured only if at least this fraction of 5 points along it land on the person's
    pixels with a depth within ``shape.occlusion_distance`` of its capsule's front (not tuned)."""
    occlusion_distance: float = 0.06
    """How far the observed depth may lie from a bone's capsule front and still show it (metres);
    nearer is something in front (hidden), farther no surface there (not tuned)."""
    radius_points: int = 8
    """A limb's radius is measured only from at least this many of the frame's points (not tuned)."""
    settle_frames: int = 15
    """After an acquisition, this many frames measure nothing (the pose is still settling).  Tune
    split with adaptation (``docs/tracker.md``, the shape-adaptation tables): 8 -> 0.924 against
    0.927."""
    forget_margin: float = 0.1
    """At re-acquisition with a known shape, the prototype is acquired too; when it fits better by
    more than this much energy per point (0.1: every point about 9 mm closer), the person is
    taken for another one and the shape forgotten (not tuned)."""


#: The stages' constants: the field of :class:`TrackerConfig` holding each and its class.
STAGE_CONSTANTS: dict[str, type] = {
    "preprocess": PreprocessConstants,
    "objective": ObjectiveConstants,
    "optimiser": OptimiserConstants,
    "acquisition": AcquisitionConstants,
    "search": SearchConstants,
    "proposals": ProposalConstants,
    "detector": DetectorConstants,
    "scale": ScaleConstants,
    "shape": ShapeConstants,
}

#: The flat names of the constants in earlier versions (``TrackerConfig.shape_min_frames``), each
#: mapped to its stage and its name there (``("shape", "min_frames")``).
FLAT_NAMES: dict[str, tuple[str, str]] = {
    "min_points": ("preprocess", "min_points"),
    "silhouette_max_width": ("preprocess", "silhouette_max_width"),
    "silhouette_dt_factor": ("preprocess", "dt_factor"),
    "silhouette_dt_margin": ("preprocess", "dt_margin"),
    "sigma_data": ("objective", "sigma_data"),
    "sigma_motion": ("objective", "sigma_motion"),
    "outlier_distance": ("objective", "outlier_distance"),
    "outlier_distance_z2": ("objective", "outlier_distance_z2"),
    "jump_probability": ("objective", "jump_probability"),
    "step_size": ("optimiser", "step_size"),
    "momentum": ("optimiser", "momentum"),
    "relaxation": ("optimiser", "relaxation"),
    "final_link_cycles": ("optimiser", "final_link_cycles"),
    "link_tolerance": ("optimiser", "link_tolerance"),
    "radius_scale": ("optimiser", "radius_scale"),
    "collision_radius_factor": ("optimiser", "collision_radius_factor"),
    "zsurface_tolerance": ("optimiser", "zsurface_tolerance"),
    "zsurface_tolerance_z2": ("optimiser", "zsurface_tolerance_z2"),
    "zsurface_window": ("optimiser", "zsurface_window"),
    "zsurface_footprint": ("optimiser", "zsurface_footprint"),
    "zsurface_footprint_arms": ("optimiser", "zsurface_footprint_arms"),
    "zsurface_footprint_cut_only": ("optimiser", "zsurface_footprint_cut_only"),
    "zsurface_max_push": ("optimiser", "zsurface_max_push"),
    "silhouette_tolerance": ("optimiser", "silhouette_tolerance"),
    "init_iterations": ("acquisition", "init_iterations"),
    "truncated_scale_factors": ("acquisition", "truncated_scale_factors"),
    "acquisition_min_confidence": ("acquisition", "min_confidence"),
    "acquisition_detector_scale": ("acquisition", "detector_scale"),
    "acquisition_detector_scale_lengthwise": ("acquisition", "detector_scale_lengthwise"),
    "acquisition_knees": ("acquisition", "knees"),
    "acquisition_facing_weight": ("acquisition", "facing_weight"),
    "acquisition_facing_turn": ("acquisition", "facing_turn"),
    "acquisition_iterations": ("acquisition", "round_iterations"),
    "iterations": ("search", "iterations"),
    "proposal_points": ("search", "proposal_points"),
    "proposal_iterations": ("search", "proposal_iterations"),
    "proposal_check_iteration": ("search", "proposal_check_iteration"),
    "reset_iterations": ("search", "reset_iterations"),
    "reset_check_iteration": ("search", "reset_check_iteration"),
    "proposal_abort_margin": ("search", "proposal_abort_margin"),
    "twist_cos_min": ("search", "twist_cos_min"),
    "hip_extension_max_deg": ("search", "hip_extension_max_deg"),
    "truncated_below": ("acquisition", "truncated_below"),
    "truncated_pitches_deg": ("acquisition", "truncated_pitches_deg"),
    "truncated_seated_pitches_deg": ("acquisition", "truncated_seated_pitches_deg"),
    "truncated_scales": ("acquisition", "truncated_scales"),
    "reset_orientations": ("proposals", "reset_orientations"),
    "unexplained_distance": ("proposals", "unexplained_distance"),
    "unexplained_link": ("proposals", "unexplained_link"),
    "unexplained_min_fraction": ("proposals", "unexplained_min_fraction"),
    "unexplained_min_points": ("proposals", "unexplained_min_points"),
    "limb_candidates": ("proposals", "limb_candidates"),
    "arm_reacquire_ahead": ("proposals", "arm_reacquire_ahead"),
    "limb_placements": ("proposals", "limb_placements"),
    "relabel_cue": ("proposals", "relabel_cue"),
    "relabel_rate": ("proposals", "relabel_rate"),
    "relabel_upright": ("proposals", "relabel_upright"),
    "walk_distance": ("proposals", "walk_distance"),
    "walk_frames": ("proposals", "walk_frames"),
    "walk_iterations": ("proposals", "walk_iterations"),
    "trunk_refit": ("proposals", "trunk_refit"),
    "trunk_refit_wait": ("proposals", "trunk_refit_wait"),
    "mirror_cue": ("proposals", "mirror_cue"),
    "mirror_decay": ("proposals", "mirror_decay"),
    "detector_every": ("detector", "every"),
    "detector_pixels": ("detector", "pixels"),
    "detection_min_confidence": ("detector", "min_confidence"),
    "detection_distance": ("detector", "distance"),
    "detection_refit": ("detector", "refit"),
    "detection_track_sides": ("detector", "track_sides"),
    "detection_side_swap_cost": ("detector", "side_swap_cost"),
    "facing_confidence": ("detector", "facing_confidence"),
    "facing_weight": ("detector", "facing_weight"),
    "facing_gain": ("detector", "facing_gain"),
    "scale_min": ("scale", "min"),
    "scale_max": ("scale", "max"),
    "scale_rate": ("scale", "rate"),
    "scale_drift": ("scale", "drift"),
    "shape_radii": ("shape", "radii"),
    "shape_min_frames": ("shape", "min_frames"),
    "shape_prior_sd": ("shape", "prior_sd"),
    "shape_act_margin": ("shape", "act_margin"),
    "shape_min_tolerance": ("shape", "min_tolerance"),
    "shape_max_deviation": ("shape", "max_deviation"),
    "shape_bones": ("shape", "bones"),
    "shape_skip_pinned": ("shape", "skip_pinned"),
    "shape_max_outliers": ("shape", "max_outliers"),
    "shape_outlier_ratio": ("shape", "outlier_ratio"),
    "shape_outlier_step": ("shape", "outlier_step"),
    "shape_release_ratio": ("shape", "release_ratio"),
    "shape_max_ray_cos": ("shape", "max_ray_cos"),
    "shape_min_seen": ("shape", "min_seen"),
    "shape_occlusion_distance": ("shape", "occlusion_distance"),
    "shape_radius_points": ("shape", "radius_points"),
    "shape_settle_frames": ("shape", "settle_frames"),
    "shape_forget_margin": ("shape", "forget_margin"),
}


@dataclass(frozen=True)
class TrackerConfig:
    """Parameters of the ray-constrained articulated ICP tracker (section 4 of the paper).

    Use :meth:`preset` for the two variants of the paper and :meth:`with_` to change fields:
    the switches below by name, the stages' tuned constants by ``"stage.name"`` (or their flat
    names of earlier versions, :data:`FLAT_NAMES`).
    """

    # --- the user's switches (the ablation of section 5.3, the detector, the body's shape) ---
    zsurface: bool = True
    """Z-surface constraint: model points inside the silhouette may not lie in front of the
    observed depth (free space)."""
    silhouette: bool = True
    """Silhouette constraint: model centre-line points must project inside the foreground."""
    front_occlusion: bool = True
    """When the person's lower outline ends on something nearer (a desk, a table, a counter:
    :func:`rangetrack.tracker.occlusion.front_occluder`), treat the body as cut off there, as by
    the image's edge: larger scales are tried at acquisition, and the nearer surfaces' pixels are
    no evidence of free space for the silhouette constraint.  A frame whose outline is not cut
    so is tracked as without it.  Close tune: upper body 0.746 -> 0.765, knees out of view
    placed out 0.815 -> 0.853."""
    blind_hidden_legs: bool = True
    """While tracking, the capsules of a leg whose knee (foot) in the last pose is hidden in the
    frame (beyond the image's edge where the person's foreground reaches it, or on a surface in
    front with ``front_occlusion``: :class:`rangetrack.tracker.occlusion.HiddenLimbs`) see no data
    (:func:`rangetrack.tracker.occlusion.blinded`): the hidden leg is held by the motion prior,
    the links and the silhouette, and the visible body's points go to the visible body.  A leg
    whose knee alone is hidden is blind only while its hip is within 0.15 m of the image's lower
    edge (``OcclusionSettings.hip_near_edge_m``): a walker's knees leave the image with the thighs
    in view.  Close split, tune (test): upper body within 10 cm 0.832 -> 0.822 (0.671 -> 0.680),
    knees out of view placed out 0.851 -> 0.907 (0.676 -> 0.674), joints out of view marked
    inferred 0.926 -> 0.935 (0.762 -> 0.772), visible ones tracked 0.937 -> 0.945 (0.908 ->
    0.902); the whole-body test split 0.859 / 0.877 (mean / pooled) unchanged.  Any hidden knee
    blinding its leg: close tune 0.821, test 0.729 (``sofa_stretch_hips`` 0.38 -> 0.85), but the
    whole-body test 0.850 / 0.867 (``cmu_131_02`` 0.876 -> 0.801)."""
    upper_body: bool = False
    """The upper-body (seated) mode, for a user who knows the legs are never seen (a desk, a sofa,
    a camera on a robot at chest height), like the Kinect SDK's seated mode: the person is always
    acquired as cut off (``acquisition.truncated_*``), both legs' capsules see no data on any
    frame (as ``blind_hidden_legs`` does for a hidden leg) and the knees and feet are always marked
    inferred, confidence 0.  Off: the automatic behaviour, which needs no flag.  Close split, tune
    (test), against the automatic: upper body within 10 cm 0.822 -> 0.828 (0.680 -> 0.774),
    reaching hands 0.675 -> 0.733 (0.488 -> 0.516), joints out of view marked inferred 0.935 ->
    0.956 (0.772 -> 0.883), visible ones tracked 0.945 -> 0.933 (0.902 -> 0.898), knees out of
    view placed out 0.907 -> 0.997 (0.674 -> 0.894); the varied close-range set's tune part
    (Kinect v2, side cuts, clutter; ``benchmarks/make_close_varied.py``) 0.569 -> 0.629."""
    upper_body_neutral_legs: bool = True
    """In the upper-body mode, the pose reported for each frame has both legs below the hips laid
    out as in the standing reference relative to the trunk, each bone keeping its length
    (:func:`rangetrack.tracker.occlusion.neutral_legs`): the fit's blind legs drift, folded up
    behind the torso into the image. The fit itself keeps its own legs (they steer the trunk
    through the links; overwriting them in the tracked state too cost the upper body on the
    close split's tune part 0.828 -> 0.815, the varied set's test part 0.623 -> 0.568)."""
    jumps: bool = True
    """Jump proposals: evaluate one partial pose from the library each frame besides m = 0."""
    self_collision: bool = True
    """Capsules sharing no joint may not intersect."""
    limb_proposals: bool = True
    """With ``jumps``: also a data-driven jump proposal (beyond the paper's library): each frame,
    the limb nearest to the largest cluster of unexplained points is bent to reach into it
    (:mod:`rangetrack.tracker.unexplained`), kept if the objective improves."""
    max_points: int = 1000
    """Upper bound on the foreground points used per frame (grid subsampling, deterministic).  With
    ``search.proposal_points`` 300, large tuning set (mean of 7 replicates, max_points +-30) and
    15-sequence tune split (mean / pooled): 400 -> 0.868, 0.866 / 0.874 (200 proposal points); 800
    -> 0.882, 0.896 / 0.909; 1000 -> 0.893, 0.887 / 0.897; 1200 -> 0.893, 0.894 / 0.906.  The time
    per frame grows with it, ``full``'s and ``aicp``'s alike (320x240: 612 -> 425 fps)."""
    detections: bool = True
    """Joint proposals of the body-part detector (:mod:`rangetrack.detector`, beyond the
    paper's simulated detectors): at (re-)acquisition the whole body fitted to the detected
    joints is a starting pose (:func:`rangetrack.body.fit.pose_from_joints`), and while tracking
    the detections that disagree with the smooth update are proposals
    (``detector.distance``)."""
    detector_model: str | None = None
    """Path of the detector's model file; None: the model shipped with rangetrack."""
    facing: bool = False
    """With ``detections``: the facing model (:mod:`rangetrack.detector.facing`: which way the
    whole person faces, from every sampled pixel's vote) runs with the detector; the detections'
    left and right are exchanged where they point against its confident estimate, every
    candidate's objective weighs the estimate (``detector.facing_weight``), and where the
    estimate confidently disagrees with the smooth update, the pose turned round
    (:func:`rangetrack.body.model.turn_round`) is a proposal of its own (the mirror proposal).
    Off by default."""
    facing_model: str | None = None
    """Path of the facing model file (``rangetrack train-detector --facing``); None: the one
    shipped with rangetrack."""
    acquisition_rounds: int = 0
    """Rounds of the jump library at (re-)acquisition (part of ``jumps``; 0: off): in each, the
    acquired pose, each arm configuration of the library and the limb proposal are optimised
    ``acquisition.round_iterations`` more, the best fit on all points (a proposal paying a jump's
    -log P(m)) becoming the pose; a round the pose itself wins ends them.  A person caught
    mid-motion is seldom in the reset pose: with 2 rounds, a tracker started at every 20th (40th)
    frame of the tune split (large tuning set) scores 0.707 -> 0.780 (0.695 -> 0.768) on its first
    frame and 0.788 -> 0.812 (0.784 -> 0.802) over its first 30
    (``benchmarks/bench_acquisition.py``), and after the person was hidden for a second the median
    recovery takes 0.5 frames instead of 25.5 (``benchmarks/bench_recovery.py``).  Off by default.
    Whole sequences, which start in a rest pose, gain nothing: with the acquisition perturbed
    (``acquisition.init_iterations`` 36-44, 5 replicates) the large tuning set, the tune split and
    tip_over score 0.906 / 0.905, 0.916 / 0.915 and 0.776 / 0.777 without / with, and 64 walks
    across the view 0.647 / 0.633.  It costs about 27 ms per acquisition, which lowers the speed
    benchmark's ``full`` / ``aicp`` ratio (4 acquisitions in 472 frames) from 0.63 to 0.56.  Worth
    it where people come and go: ``rangetrack live`` uses 2."""
    shape_adaptation: bool = False
    """Estimate the person's bone lengths (and, with ``shape.radii``, limb radii) while tracking
    (:class:`rangetrack.body.shape.ShapeEstimator`): the link projection then holds each bone
    measured in ``shape.min_frames`` frames near its estimate, within a tolerance narrowing from
    ``optimiser.link_tolerance`` to ``shape.min_tolerance`` as the estimate becomes certain.  The
    shape survives a lost frame and a reset proposal; :meth:`Tracker.reset` forgets it, and so does
    a re-acquisition that the prototype fits far better (``shape.forget_margin``)."""
    timing: bool = False
    """Measure every stage (slower: the stages run as separate kernel calls)."""

    # --- the tuned constants, one frozen dataclass per stage ---
    preprocess: PreprocessConstants = field(default_factory=PreprocessConstants)
    objective: ObjectiveConstants = field(default_factory=ObjectiveConstants)
    optimiser: OptimiserConstants = field(default_factory=OptimiserConstants)
    acquisition: AcquisitionConstants = field(default_factory=AcquisitionConstants)
    search: SearchConstants = field(default_factory=SearchConstants)
    proposals: ProposalConstants = field(default_factory=ProposalConstants)
    detector: DetectorConstants = field(default_factory=DetectorConstants)
    scale: ScaleConstants = field(default_factory=ScaleConstants)
    shape: ShapeConstants = field(default_factory=ShapeConstants)

    @classmethod
    def preset(cls, name: Variant) -> "TrackerConfig":
        """``"full"``: everything on; ``"aicp"``: the paper's articulated-ICP baseline (free-space
        constraints, i.e. Z-surface and silhouette, jump proposals and detections off). The set
        is :data:`PRESETS`; the command line's ``--variant`` takes these and ``detector``, which
        is no tracker configuration but the body-part detector alone, frame by frame
        (:func:`rangetrack.evaluation.per_frame.detect_sequence`)."""
        if name == "full":
            return cls()
        if name == "aicp":
            return cls(zsurface=False, silhouette=False, jumps=False, detections=False)
        if name == "detector":
            raise ValueError("'detector' is not a tracker configuration but the body-part detector alone, frame "
                             "by frame (rangetrack.evaluation.per_frame.detect_sequence); presets: 'full', 'aicp'")
        raise ValueError(f"unknown tracker variant {name!r}, expected 'full' or 'aicp'")

    def with_(self, **changes) -> "TrackerConfig":
        """A copy with some fields changed.

        Keys are the switches' names (``jumps``), a stage's constant as ``"stage.name"``
        (``**{"search.iterations": 12}``) or its flat name of earlier versions
        (``reset_iterations=25``, :data:`FLAT_NAMES`); ValueError for any other key.
        """
        top = {f.name for f in fields(self)}
        direct: dict = {}
        staged: dict[str, dict] = {}
        for key, value in changes.items():
            if key in top and key not in STAGE_CONSTANTS:
                direct[key] = value
                continue
            stage, name = _constant(key)
            staged.setdefault(stage, {})[name] = value
        for stage, values in staged.items():
            direct[stage] = replace(direct.get(stage, getattr(self, stage)), **values)
        return replace(self, **direct)

    def __getattr__(self, name: str):
        # (called only for names that are not fields: the flat names of earlier versions)
        if name in FLAT_NAMES:
            stage, leaf = FLAT_NAMES[name]
            return getattr(getattr(self, stage), leaf)
        raise AttributeError(f"TrackerConfig has no field {name!r}")


def _constant(key: str) -> tuple[str, str]:
    """(stage, name) of a constant given as ``"stage.name"`` or by its flat name, or ValueError."""
    if key in FLAT_NAMES:
        return FLAT_NAMES[key]
    stage, dot, name = key.partition(".")
    if dot and stage in STAGE_CONSTANTS and name in {f.name for f in fields(STAGE_CONSTANTS[stage])}:
        return stage, name
    homes = [f"{s}.{f.name}" for s, c in STAGE_CONSTANTS.items() for f in fields(c) if f.name == (name or stage)]
    hint = f" (did you mean {' or '.join(homes)}?)" if homes else ""
    raise ValueError(f"TrackerConfig has no field {key!r}{hint}")
