"""The person's own body: bone lengths and limb radii estimated online, stored and reused.

The prototypical body (:mod:`.model`) at one scale h fits nobody exactly: legs against torso,
shoulder width and girth differ between people far more than a scale does.  A
:class:`ShapeEstimator` watches the tracked poses and keeps, per bone (left and right tied,
:data:`LENGTH_GROUPS`), a robust running estimate of its length in metres, and per round limb
(:data:`RADIUS_GROUPS`) of its radius:

- only frames that fit well (few of the points left unexplained) and, per bone, only when it is
  seen well: not pointing along the line of sight (foreshortened: its length is then barely
  measured) and not hidden (points along it land on the person at its capsule's front surface,
  not on something nearer, :func:`._kernels.link_observations`);
- a Huber running mean: each frame's observation (the fitted length; for a radius, sqrt(3) times
  the spread of its points across the limb's image, :func:`._kernels.capsule_spread`) moves the
  estimate by at most ``huber_k`` running standard deviations, with weight 1 / n (at most
  1 / ``window``): it converges like a mean while an occasional bad fit barely moves it;
- its certainty (the standard error sd / sqrt(n)) narrows the link tolerance of the tracker's
  link projection from the configured epsilon down to ``min_tolerance`` (the frame-to-frame
  flexibility of joint centres that stays when the shape is known).

h remains the overall size: bones never observed keep h times the prototype's length.  The
estimate is a :class:`BodyShape`, saved with the track and read back with ``--body``
(:func:`save_shape_json`, :func:`load_shape_json`).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .model import JI, BodyModel

#: Bones whose lengths are estimated, each a tuple of model links (joint names; left and right
#: tied).  The feet and the knee-toe links are not: the toes are barely seen.
LENGTH_GROUPS: tuple[tuple[str, tuple[tuple[str, str], ...]], ...] = (
    ("head_neck", (("head", "neck"),)),
    ("neck_torso", (("neck", "torso"),)),
    ("neck_shoulder", (("neck", "left_shoulder"), ("neck", "right_shoulder"))),
    ("shoulder_width", (("left_shoulder", "right_shoulder"),)),
    ("shoulder_torso", (("left_shoulder", "torso"), ("right_shoulder", "torso"))),
    ("torso_hip", (("torso", "left_hip"), ("torso", "right_hip"))),
    ("hip_width", (("left_hip", "right_hip"),)),
    ("upper_arm", (("left_shoulder", "left_elbow"), ("right_shoulder", "right_elbow"))),
    ("forearm", (("left_elbow", "left_hand"), ("right_elbow", "right_hand"))),
    ("thigh", (("left_hip", "left_knee"), ("right_hip", "right_knee"))),
    ("shank", (("left_knee", "left_foot"), ("right_knee", "right_foot"))),
)
LENGTH_NAMES = tuple(name for name, _ in LENGTH_GROUPS)

#: Round limbs whose radii are estimated: capsule names of :class:`.model.BodyModel`, and the
#: link along each (for whether it is seen).
RADIUS_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("upper_arm", ("left_upper_arm", "right_upper_arm")),
    ("forearm", ("left_forearm", "right_forearm")),
    ("thigh", ("left_thigh", "right_thigh")),
    ("shank", ("left_shank", "right_shank")),
)
RADIUS_NAMES = tuple(name for name, _ in RADIUS_GROUPS)
_CAPSULE_LINK = {
    f"{s}_{c}": (f"{s}_{a}", f"{s}_{b}")
    for s in ("left", "right")
    for c, a, b in (("upper_arm", "shoulder", "elbow"), ("forearm", "elbow", "hand"), ("thigh", "hip", "knee"),
                    ("shank", "knee", "foot"))
}

#: Per bone, the true (anatomical) bone length over the estimate of :class:`ShapeEstimator` (the
#: distance between the capsule model's fitted joint centres, which a shank's fit puts at the
#: foot capsule's centre and a neck-torso fit where the chest capsule sits): the median over
#: the mesh bodies' ``tune/`` split's 15 sequences, whole, with ``shape_adaptation`` at its
#: defaults and the prototype of :data:`rangetrack.body.model.PROTOTYPE_GEOMETRY`
#: (``rangetrack synth --benchmark DIR --body mesh``, then ``benchmarks/calibrate_shape.py
#: DIR/tune``; never a test split).  Learned on people-shaped bodies (MakeHuman's, whose
#: joints are a rig's), not on the primitive ones: their rig's upper arm is 0.146 of the height
#: against the primitive skeleton's 0.186 (``upper_arm`` 0.907 here), its hips wider (0.122 of
#: the height against 0.100: ``hip_width`` 1.172).  The quartiles over the sequences span
#: 2-5 % about each median.
FIT_TO_BONE: dict[str, float] = {
    "head_neck": 1.045, "neck_torso": 1.084, "neck_shoulder": 0.965, "shoulder_width": 0.971,
    "shoulder_torso": 0.966, "torso_hip": 1.067, "hip_width": 1.172, "upper_arm": 0.907, "forearm": 0.991,
    "thigh": 0.957, "shank": 0.923}
#: Per bone, the true bone length over h times the prototype's link length (same runs): a bone
#: never measured is reported as this times h times the prototype's.
PROTOTYPE_TO_BONE: dict[str, float] = {
    "head_neck": 1.172, "neck_torso": 0.986, "neck_shoulder": 0.980, "shoulder_width": 0.975,
    "shoulder_torso": 0.961, "torso_hip": 1.009, "hip_width": 1.103, "upper_arm": 0.825, "forearm": 1.018,
    "thigh": 0.969, "shank": 1.033}
#: Relative spread of a person's bone about h times the prototype's (the prior of
#: :meth:`ShapeEstimator.bone_lengths`), and of the calibration :data:`FIT_TO_BONE` between
#: people (the primitive tune split's quartiles spanned about +-2 %, the mesh one's 2-5 %; not
#: re-tuned).
BONE_PRIOR_SD = 0.05
BONE_CALIBRATION_SD = 0.025

SHAPE_FORMAT = "rangetrack.body_shape"
SHAPE_VERSION = 1


@dataclass(frozen=True)
class BodyShape:
    """A person's estimated body.

    Attributes
    ----------
    lengths_m : dict bone name (:data:`LENGTH_NAMES`) -> metres; bones never observed are absent
    length_sd_m : dict bone name -> metres, the spread of a single frame's fitted length
    length_count : dict bone name -> frames that measured it
    radii_m : dict limb name (:data:`RADIUS_NAMES`) -> metres, the limb's mean radius
    radius_count : dict limb name -> frames that measured it
    scale : float, the body scale h of the track it was measured on
    bones_m : dict bone name -> metres, every bone's true (anatomical) length as estimated
        (:meth:`ShapeEstimator.bone_lengths`: the calibrated estimate, weighed against the
        calibrated prototype by its certainty); empty for a shape read from a file without it
    """

    lengths_m: dict
    length_sd_m: dict
    length_count: dict
    radii_m: dict = field(default_factory=dict)
    radius_count: dict = field(default_factory=dict)
    scale: float = 1.0
    bones_m: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The JSON object of docs/FORMAT.md (``body_shape``)."""
        return {
            "format": SHAPE_FORMAT,
            "version": SHAPE_VERSION,
            "scale": round(float(self.scale), 6),
            "bones": {k: {"length_m": round(float(v), 5), "sd_m": round(float(self.length_sd_m[k]), 5),
                          "frames": int(self.length_count[k])} for k, v in self.lengths_m.items()},
            "radii": {k: {"radius_m": round(float(v), 5), "frames": int(self.radius_count[k])}
                      for k, v in self.radii_m.items()},
            **({"anatomical_m": {k: round(float(v), 5) for k, v in self.bones_m.items()}} if self.bones_m else {}),
        }

    @classmethod
    def from_dict(cls, data, source: str | os.PathLike = "body shape") -> "BodyShape":
        """The shape of a JSON object, or InputError naming ``source``, the field and what was expected."""
        if not isinstance(data, dict) or data.get("format") != SHAPE_FORMAT:
            raise InputError(source, f"'format' is not {SHAPE_FORMAT!r}, expected a body shape "
                             "(written by `rangetrack body`)")
        if data.get("version") != SHAPE_VERSION:
            raise InputError(source, f"'version' is {data.get('version')!r}, expected {SHAPE_VERSION}")
        scale = data.get("scale")
        if not _number(scale) or not 0.2 <= scale <= 3.0:
            raise InputError(source, f"'scale' is {scale!r}, expected a body scale h between 0.2 and 3")
        lengths, sds, counts, radii, rcounts = {}, {}, {}, {}, {}
        for key, names, value_key, lo, hi, out in (("bones", LENGTH_NAMES, "length_m", 0.02, 1.2, lengths),
                                                   ("radii", RADIUS_NAMES, "radius_m", 0.005, 0.3, radii)):
            table = data.get(key, {})
            if not isinstance(table, dict):
                raise InputError(source, f"'{key}' is not an object, expected {{name: {{...}}}}")
            for name, entry in table.items():
                where = f"'{key}.{name}'"
                if name not in names:
                    raise InputError(source, f"{where} is not a known name, expected one of {', '.join(names)}")
                v = entry.get(value_key) if isinstance(entry, dict) else None
                if not _number(v) or not lo <= v <= hi:
                    raise InputError(source, f"{where}.{value_key} is {v!r}, expected metres in [{lo}, {hi}]")
                n = entry.get("frames")
                if not isinstance(n, int) or isinstance(n, bool) or n < 1:
                    raise InputError(source, f"{where}.frames is {n!r}, expected a positive integer")
                out[name] = float(v)
                (counts if key == "bones" else rcounts)[name] = n
                if key == "bones":
                    sd = entry.get("sd_m")
                    if not _number(sd) or not 0.0 <= sd <= 0.5:
                        raise InputError(source, f"{where}.sd_m is {sd!r}, expected metres in [0, 0.5]")
                    sds[name] = float(sd)
        anatomical = data.get("anatomical_m", {})
        if not isinstance(anatomical, dict):
            raise InputError(source, "'anatomical_m' is not an object, expected {bone name: metres}")
        for name, v in anatomical.items():
            if name not in LENGTH_NAMES:
                raise InputError(source, f"'anatomical_m.{name}' is not a known name, expected one of "
                                 f"{', '.join(LENGTH_NAMES)}")
            if not _number(v) or not 0.02 <= v <= 1.2:
                raise InputError(source, f"'anatomical_m.{name}' is {v!r}, expected metres in [0.02, 1.2]")
        return cls(lengths, sds, counts, radii, rcounts, float(scale), {k: float(v) for k, v in anatomical.items()})


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def save_shape_json(shape: BodyShape, path: str | os.PathLike) -> None:
    """Write a shape file atomically (temporary name, then rename)."""
    from ..io.atomic import atomic_path  # noqa: PLC0415 - io imports body

    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(shape.to_dict(), indent=1) + "\n")


def load_shape_json(path: str | os.PathLike) -> BodyShape:
    """Read and validate a shape file, or InputError in one line."""
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except OSError as exc:
        raise InputError(path, f"cannot read the body shape ({exc.strerror or exc})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(path, f"not JSON ({exc}), expected a body shape written by `rangetrack body`") from None
    return BodyShape.from_dict(data, path)


class ShapeEstimator:
    """The running estimate of a person's :class:`BodyShape` (see the module docstring).

    Parameters
    ----------
    body : BodyModel, the prototype (its links and capsules)
    huber_k : float, an observation moves the estimate by at most this many running standard
        deviations
    window : int, the weight of a new observation is 1 / min(n + 1, window)
    min_count : int, a bone measured in fewer frames keeps the configured link tolerance
    min_tolerance : float, the link tolerance of a bone known exactly (fraction of its length)
    certainty_k : float, the tolerance is ``min_tolerance`` plus this many standard errors of
        the estimate (relative), at most the configured tolerance
    prior_sd : float or None, see :attr:`prior_sd`
    act_margin : float or None, see :attr:`act_margin`
    tolerance : float, the configured link tolerance epsilon: an estimate stays within
        (1 +/- epsilon) h times the prototype's length, the range the prototype's links allow
        (a bone whose fit sits at the end of that range, pulled there by the capsules' geometry,
        would otherwise creep on with its range)
    """

    def __init__(self, body: BodyModel, huber_k: float = 2.0, window: int = 300, min_count: int = 10,
                 min_tolerance: float = 0.05, certainty_k: float = 3.0, tolerance: float = 0.12,
                 bones: tuple | None = None, prior_sd: float | None = None, act_margin: float | None = None):
        self.body = body
        #: a bone's estimate acts on the links only when it differs from what a person of the
        #: prototype's proportions would measure by more than this fraction (None: always)
        self.act_margin = act_margin
        self._expect = np.array([PROTOTYPE_TO_BONE[n] / FIT_TO_BONE[n] for n in LENGTH_NAMES])
        #: relative spread of a bone about h x the prototype's: the links' targets are the
        #: estimate weighed against it by certainty (None: the estimate itself)
        self.prior_sd = prior_sd
        #: (G,) bool, the bones whose estimates :meth:`link_arrays` uses (``bones`` names; None: all)
        self.applied = np.array([bones is None or name in bones for name in LENGTH_NAMES])
        self.tolerance = tolerance
        self.huber_k = huber_k
        self.window = window
        self.min_count = min_count
        self.min_tolerance = min_tolerance
        self.certainty_k = certainty_k
        pairs = {(int(min(a, b)), int(max(a, b))): k for k, (a, b) in enumerate(body.links)}
        self.link_group = np.full(len(body.links), -1, np.int64)
        for g, (_, links) in enumerate(LENGTH_GROUPS):
            for a, b in links:
                self.link_group[pairs[(min(JI[a], JI[b]), max(JI[a], JI[b]))]] = g
        n_groups = len(LENGTH_GROUPS)
        sel = self.link_group >= 0
        #: the prototype's length of each group (mean of its links), at h = 1
        self.group_ref = np.bincount(self.link_group[sel], body.link_len[sel], n_groups) / np.bincount(
            self.link_group[sel], minlength=n_groups)
        self.cap_group = np.full(len(body.cap_r), -1, np.int64)
        self.cap_link = np.full(len(body.cap_r), -1, np.int64)
        for g, (_, caps) in enumerate(RADIUS_GROUPS):
            for c in caps:
                ci = body.cap_names.index(c)
                self.cap_group[ci] = g
                a, b = _CAPSULE_LINK[c]
                self.cap_link[ci] = pairs[(min(JI[a], JI[b]), max(JI[a], JI[b]))]
        self.reset()

    def reset(self) -> None:
        """Forget the person."""
        g, r = len(LENGTH_GROUPS), len(RADIUS_GROUPS)
        self.est = np.zeros(g)
        self.sd = np.zeros(g)
        self.n = np.zeros(g)
        self.r_est = np.zeros(r)
        self.r_sd = np.zeros(r)
        self.r_n = np.zeros(r)
        self.scale = 1.0
        self.version = 0  # bumped by every change (the tracker caches its arrays by it)

    @property
    def known(self) -> bool:
        """Whether any bone has been measured in at least ``min_count`` frames."""
        return bool((self.n >= self.min_count).any())

    def load(self, shape: BodyShape) -> None:
        """Start from a stored shape (its counts, capped at ``window``, as its weight)."""
        self.reset()
        for g, name in enumerate(LENGTH_NAMES):
            if name in shape.lengths_m:
                self.est[g] = shape.lengths_m[name]
                self.sd[g] = max(shape.length_sd_m[name], 0.002)
                self.n[g] = min(shape.length_count[name], self.window)
        for g, name in enumerate(RADIUS_NAMES):
            if name in shape.radii_m:
                self.r_est[g] = shape.radii_m[name]
                self.r_sd[g] = 0.1 * shape.radii_m[name]
                self.r_n[g] = min(shape.radius_count[name], self.window)
        self.scale = shape.scale
        self.version += 1

    def shape(self) -> BodyShape | None:
        """The current estimate, or None before any bone was measured."""
        if not self.n.any():
            return None
        lg = [g for g in range(len(LENGTH_NAMES)) if self.n[g] > 0]
        rg = [g for g in range(len(RADIUS_NAMES)) if self.r_n[g] > 0]
        return BodyShape(
            lengths_m={LENGTH_NAMES[g]: float(self.est[g]) for g in lg},
            length_sd_m={LENGTH_NAMES[g]: float(self.sd[g]) for g in lg},
            length_count={LENGTH_NAMES[g]: int(self.n[g]) for g in lg},
            radii_m={RADIUS_NAMES[g]: float(self.r_est[g]) for g in rg},
            radius_count={RADIUS_NAMES[g]: int(self.r_n[g]) for g in rg},
            scale=float(self.scale),
            bones_m=dict(zip(LENGTH_NAMES, self.bone_lengths(self.scale).tolist())),
        )

    def bone_lengths(self, scale: float) -> np.ndarray:
        """Every bone's true (anatomical, the ground truth's joints) length (G,) in metres, at h
        ``scale``.

        The estimate times :data:`FIT_TO_BONE` (relative variance: the running spread over the
        frames, sd^2 / n, plus :data:`BONE_CALIBRATION_SD`^2) weighed by inverse variance
        against h times the prototype's length times :data:`PROTOTYPE_TO_BONE` (relative
        variance :data:`BONE_PRIOR_SD`^2): an unmeasured bone gets the latter, a bone measured
        in many frames mostly its estimate.
        """
        fit_k = np.array([FIT_TO_BONE[n] for n in LENGTH_NAMES])
        proto_k = np.array([PROTOTYPE_TO_BONE[n] for n in LENGTH_NAMES])
        prior = scale * self.group_ref * proto_k
        seen = self.n > 0
        if not seen.any():
            return prior
        est = np.where(seen, self.est, 1.0) * fit_k
        rel_var = np.where(seen, (self.sd / np.where(seen, self.est, 1.0)) ** 2 / np.maximum(self.n, 1.0), np.inf)
        v_est = rel_var + BONE_CALIBRATION_SD ** 2
        w = np.where(seen, BONE_PRIOR_SD ** 2 / (BONE_PRIOR_SD ** 2 + v_est), 0.0)
        return w * est + (1.0 - w) * prior

    @staticmethod
    def _huber(est, sd, n, obs, ok, prior, k, window, sd_floor):
        """One Huber step of the running estimates ``est``/``sd``/``n`` (G,) by ``obs`` where ``ok``;
        a first observation starts from ``prior`` with a spread of a tenth of it."""
        new = ok & (n == 0)
        est[new] = prior[new]
        sd[new] = 0.1 * prior[new]
        r = obs - est
        c = k * sd
        rc = np.where(ok, np.clip(r, -c, c), 0.0)
        n += ok
        rate = np.where(ok, 1.0 / np.minimum(n + 1.0, window), 0.0)
        est += rate * rc
        sd[:] = np.maximum(np.sqrt(sd * sd + rate * (rc * rc - sd * sd)), sd_floor)

    def observe(self, scale: float, length: np.ndarray, link_ok: np.ndarray,
                radius: np.ndarray | None = None, cap_ok: np.ndarray | None = None) -> None:
        """Update by one frame's fitted pose.

        Parameters
        ----------
        scale : float, the tracker's h
        length : ndarray (L,), the pose's link lengths, metres
        link_ok : ndarray (L,) bool, links seen well in a frame that fits well
        radius : ndarray (C,), each capsule's measured radius (metres), optional
        cap_ok : ndarray (C,) bool, capsules measured well
        """
        g_count = len(LENGTH_GROUPS)
        sel = link_ok & (self.link_group >= 0)
        cnt = np.bincount(self.link_group[sel], minlength=g_count)
        if cnt.any():
            # each link as a multiple of its group's prototype length, averaged over left and right
            rel = length[sel] / self.body.link_len[sel] * self.group_ref[self.link_group[sel]]
            obs = np.bincount(self.link_group[sel], rel, g_count) / np.maximum(cnt, 1)
            self._huber(self.est, self.sd, self.n, obs, cnt > 0, scale * self.group_ref, self.huber_k,
                        self.window, 0.003)
            np.clip(self.est, scale * self.group_ref * (1.0 - self.tolerance),
                    scale * self.group_ref * (1.0 + self.tolerance), out=self.est)
            self.version += 1
        if radius is not None and cap_ok is not None:
            r_count = len(RADIUS_GROUPS)
            sel = cap_ok & (self.cap_group >= 0)
            cnt = np.bincount(self.cap_group[sel], minlength=r_count)
            if cnt.any():
                obs = np.bincount(self.cap_group[sel], radius[sel], r_count) / np.maximum(cnt, 1)
                prior = np.zeros(r_count)
                np.maximum.at(prior, self.cap_group[self.cap_group >= 0], self.body.cap_r[self.cap_group >= 0] * scale)
                self._huber(self.r_est, self.r_sd, self.r_n, obs, cnt > 0, prior, self.huber_k, self.window, 0.002)
                self.version += 1
        self.scale = scale

    def link_arrays(self, scale: float, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
        """The link projection's target lengths (L,) in metres and tolerances (L,) (fractions).

        A bone measured in ``min_count`` frames or more gets its estimate (each link in the
        prototype's proportion within its group) and ``min_tolerance`` plus ``certainty_k``
        relative standard errors, at most the configured ``tolerance`` times the link's
        factor; any other link h times the prototype's length and the configured tolerance.
        """
        b = self.body
        target = b.link_len * scale
        eps = b.link_tol * tolerance
        g = self.link_group
        use = (g >= 0) & (self.n[np.maximum(g, 0)] >= self.min_count) & self.applied[np.maximum(g, 0)]
        if self.act_margin is not None:
            # only bones the prototype is wrong about: the estimate against what a person of the
            # prototype's proportions would measure (h x prototype x PROTOTYPE_TO_BONE / FIT_TO_BONE)
            gg = np.maximum(g, 0)
            expect = scale * self.group_ref[gg] * self._expect[gg]
            use &= np.abs(self.est[gg] / expect - 1.0) > self.act_margin
        if use.any():
            gi = g[use]
            se = self.sd[gi] / np.sqrt(self.n[gi]) / np.maximum(self.est[gi], 1e-6)
            est = self.est[gi]
            if self.prior_sd is not None:
                # weighed against h x the prototype's by certainty (inverse variances)
                w = self.prior_sd ** 2 / (self.prior_sd ** 2 + se * se)
                est = w * est + (1.0 - w) * scale * self.group_ref[gi]
            target[use] = est * b.link_len[use] / self.group_ref[gi]
            eps[use] = np.minimum(eps[use], self.min_tolerance + self.certainty_k * se)
        return target, eps

    def radii(self, base: np.ndarray, radius_scale: float) -> np.ndarray:
        """Capsule radii (C,) in metres: ``base`` (the prototype's at the tracker's h and
        ``radius_scale``) with the measured limbs' radii times ``radius_scale`` in place."""
        out = base.copy()
        g = self.cap_group
        use = (g >= 0) & (self.r_n[np.maximum(g, 0)] >= self.min_count)
        out[use] = self.r_est[g[use]] * radius_scale
        return out
