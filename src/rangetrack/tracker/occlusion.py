"""Surfaces in front of the person: what hides the body is unknown, not free space.

A person seated at a desk, behind a table or a counter shows the upper body only, its outline
ending on the desk's edge instead of the image's.  Two things follow, both only in a frame whose
outline is cut so (:func:`front_occluder`; otherwise nothing changes):

- the silhouette's height measures only part of the body, so acquisition tries larger scales,
  as for a person cut off by the image's edge (``TrackerConfig.truncated_scale_factors``);
- the pixels of whatever is nearer than the person (the desk, a monitor, clutter) are no
  evidence of free space: they join the free-space silhouette (the ``occluder`` of
  :func:`.preprocess.preprocess`), so the silhouette constraint does not pull the hidden legs
  up into the visible body.

And a leg out of view stays out of view (:class:`HiddenLimbs`, :func:`blinded`;
``TrackerConfig.blind_hidden_legs``): the data have nothing to say of a knee beyond the image's
edge or behind a desk, so the fit has no reason to move it, but it does: the thigh's capsule,
reaching into the image at the hip, takes points of the belly, the lap or a hand, and over some
frames the leg folds up into the visible body.  While the knee is hidden the leg's capsules take
no points; the motion prior, the links and the silhouette hold the leg.
"""


from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..body._kernels import body_axes
from ..body.model import JI as MJ
from ._visibility_kernels import lay_out_bones, occluded_below


@dataclass(frozen=True)
class OcclusionSettings:
    """When the person's lower outline counts as cut by something in front."""

    margin_m: float = 0.15
    """The surface below the outline is at least this much nearer than the person."""
    reach: float = 0.0125
    """Rows below the outline that are looked at, as a fraction of the image's width (4 px at 320)."""
    every: int = 4
    """While the outline is not cut, it is checked on every this-many-th frame."""
    min_width_m: float = 0.2
    """The outline is cut when a stretch this wide (metres, at the person's depth) is: a
    trunk's width behind a desk's edge, not a hand or a foot on the floor in front of it."""
    hip_near_edge_m: float = 0.15
    """A leg whose knee is hidden is blind (:meth:`HiddenLimbs.blind_legs`) only when its hip is
    hidden too or within this much (metres at the hip's depth) of the image's lower edge: a person
    cut off at the hips, not one walking close to the camera whose knees and feet leave the
    image while the thighs are in view (whole-body test split, ``cmu_131_02``: with any hidden
    knee blind 0.876 -> 0.801, with the thigh kept 0.849)."""


class FrontOcclusion:
    """:func:`front_occluder` on a tracked person's frames, at a cadence: on every frame while the
    outline is cut (and at every acquisition), else on every ``settings.every``-th frame (a desk
    does not come and go; the check reads the whole image)."""

    def __init__(self, settings: OcclusionSettings | None = None):
        self.settings = settings or OcclusionSettings()
        self.reset()

    def reset(self) -> None:
        self._wait = 0

    def __call__(self, depth_mm: np.ndarray, mask: np.ndarray, fx: float, now: bool = False) -> np.ndarray | None:
        """The frame's occluder (:func:`front_occluder`), or None when the outline is not cut or
        the frame is not checked; ``now``: check whatever the cadence."""
        if self._wait > 0 and not now:
            self._wait -= 1
            return None
        occluder = front_occluder(depth_mm, mask, fx, self.settings)
        self._wait = 0 if occluder is not None else self.settings.every - 1
        return occluder


def front_occluder(depth_mm: np.ndarray, mask: np.ndarray, fx: float,
                   settings: OcclusionSettings | None = None) -> np.ndarray | None:  # fmt: skip
    """The pixels in front of the person, when its lower outline is cut by them; else None.

    Parameters
    ----------
    depth_mm : ndarray (H, W) uint16
    mask : ndarray (H, W) bool, the person
    fx : float, the focal length in pixels

    Returns
    -------
    occluder : ndarray (H, W) uint8 (1: nearer than the person where its outline is cut) or None
    """
    s = settings or OcclusionSettings()
    occluder = np.empty(mask.shape, np.uint8)
    reach = max(2, int(round(s.reach * mask.shape[1])))
    if occluded_below(mask, depth_mm, 1000.0 * s.margin_m, reach, float(fx), s.min_width_m, occluder) < s.min_width_m:
        return None
    return occluder


#: The legs' chains: (the joint tested, its parent, the joints below it): the hips', then the knees'.
LEG_CHAINS = tuple((MJ[f"{s}_{j}"], MJ[f"{s}_{p}"], tuple(MJ[f"{s}_{b}"] for b in below))
                   for j, p, below in (("hip", "hip", ("knee", "foot", "toe")), ("knee", "hip", ("foot", "toe")))
                   for s in ("left", "right"))  # fmt: skip

#: Each leg's capsules (left, right): all of them see no data while the leg is blind (:meth:`HiddenLimbs.blind_legs`).
LEG_CAPSULES = tuple(tuple(f"{s}_{c}" for c in ("thigh", "shank", "foot")) for s in ("left", "right"))

#: The radius given to a capsule that sees no data: no point is nearer to its surface than to
#: another's (:func:`._kernels.correspond` skips it), the z-surface constraint does not push it,
#: and in collisions it counts as its centre line (the optimiser clips its radius at 0).
BLIND_RADIUS = -1.0e3


def blinded(radii: np.ndarray, capsules: np.ndarray) -> np.ndarray:
    """The capsule radii ``radii`` (C,) with ``capsules`` (indices) blind (:data:`BLIND_RADIUS`)."""
    out = radii.copy()
    out[capsules] = BLIND_RADIUS
    return out


class HiddenLimbs:
    """Which limbs of a pose are hidden in a frame: the chain's tested joint projects beyond the
    image's edge, on a side the person's foreground touches (the body goes on beyond it), or
    onto a surface in front of the person (:func:`front_occluder`).  Nothing in the frame
    measures such a limb; the tracker then makes its capsules blind (:func:`blinded`,
    ``TrackerConfig.blind_hidden_legs``) until that place is in view again (the person steps
    back, or stands up into view).

    Parameters
    ----------
    intrinsics : Intrinsics
    chains : tuple of (tested joint, parent joint, joints below), model joint indices
        (:data:`LEG_CHAINS`)
    """

    def __init__(self, intrinsics, chains: tuple, settings: OcclusionSettings | None = None):
        self.intrinsics = intrinsics
        self.chains = chains
        self.settings = settings or OcclusionSettings()

    def _hidden(self, p: np.ndarray, inside: np.ndarray, occluder: np.ndarray | None) -> bool:
        """Whether the point ``p`` (3,) (camera frame, metres) is hidden in the frame."""
        if not p[2] > 0.05:
            return False
        fx, fy, cx, cy = self.intrinsics
        height, width = inside.shape
        u, v = int(np.floor(fx * p[0] / p[2] + cx)), int(np.floor(fy * p[1] / p[2] + cy))
        if 0 <= u < width and 0 <= v < height:
            return occluder is not None and bool(occluder[v, u])
        # beyond an edge: hidden if the person's foreground reaches that edge
        if v >= height:
            edge = inside[-2:]
        elif v < 0:
            edge = inside[:2]
        elif u < 0:
            edge = inside[:, :2]
        else:
            edge = inside[:, -2:]
        return bool(edge.any())

    def hidden(self, x: np.ndarray, inside: np.ndarray, occluder: np.ndarray | None) -> list[bool]:
        """Whether each chain's tested joint of the pose ``x`` (J, 3) is hidden in the frame
        (foreground ``inside`` (H, W) uint8, the frame's ``occluder`` (H, W) or None)."""
        return [self._hidden(x[joint], inside, occluder) for joint, _, _ in self.chains]


    def blind_legs(self, x: np.ndarray, inside: np.ndarray, occluder: np.ndarray | None) -> list[bool]:
        """Whether each leg (left, right) of ``x`` (J, 3) is blind in the frame: its hip hidden, or
        its knee hidden and its hip within ``settings.hip_near_edge_m`` of the image's lower edge
        (the chains must be :data:`LEG_CHAINS`)."""
        hidden = self.hidden(x, inside, occluder)
        fy, cy = self.intrinsics[1], self.intrinsics[3]
        out = []
        for side in (0, 1):
            hip = x[self.chains[side][0]]
            near = hip[2] > 0.05 and inside.shape[0] - (fy * hip[1] / hip[2] + cy) < fy * self.settings.hip_near_edge_m / hip[2]
            out.append(hidden[side] or (hidden[2 + side] and bool(near)))
        return out


#: Each leg's bones (parent, child), hip first: the order :func:`neutral_legs` lays them out in.
LEG_BONES = tuple((MJ[f"{s}_{p}"], MJ[f"{s}_{c}"]) for s in ("left", "right")
                  for p, c in (("hip", "knee"), ("knee", "foot"), ("foot", "toe")))  # fmt: skip
_LEG_BONES = np.array(LEG_BONES, dtype=np.int64)


def _axes(x: np.ndarray) -> np.ndarray:
    """The body's (left, up, forward) unit axes (rows, (3, 3)) of the model joints ``x``."""
    out = np.empty((3, 3))
    body_axes(x, MJ["left_shoulder"], MJ["right_shoulder"], MJ["left_hip"],
              MJ["right_hip"], MJ["neck"], out)  # fmt: skip
    return out


def neutral_legs(x: np.ndarray, ref_joints: np.ndarray) -> np.ndarray:
    """``x`` (J, 3) with both legs below the hips laid out as in the reference ``ref_joints``
    (J, 3; the model's standing reset pose) relative to the trunk of ``x``, each bone keeping
    its length in ``x``: the prediction of legs that nothing measures (the upper-body mode).

    Blind legs see no data; left to the motion prior and the links they drift anywhere the
    silhouette allows, folded up behind the torso and into the image (the varied close-range
    set's test part, upper-body mode, on a sofa: knees out of view placed out 0.007 and 0.000)."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    ref = np.ascontiguousarray(ref_joints, dtype=np.float64)
    rot = _axes(x).T @ _axes(ref)  # reference body frame -> this pose's
    out = np.empty_like(x)
    lay_out_bones(x, ref, rot, _LEG_BONES, out)
    return out


__all__ = ["BLIND_RADIUS", "LEG_BONES", "LEG_CAPSULES", "LEG_CHAINS", "FrontOcclusion", "HiddenLimbs", "OcclusionSettings",
           "neutral_legs",
           "blinded", "front_occluder"]
