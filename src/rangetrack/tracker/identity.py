"""Who is who: people's ids kept through occlusions, crossings and leaving the view.

Each tracked person carries a motion model (the velocity of the hips, for predicting where a
hidden person is) and a body signature (its height and chest width, for recognising a person
who comes back).  The rules (:class:`IdentityConfig`):

- a person whose pixels vanish (passing behind another, leaving the view) stays *hidden* up to
  ``hidden_max_s``: its pose is predicted by its velocity, and the segmentation looks for it
  there (by its joints at their depth, so that two people crossing at different depths keep
  their own pixels);
- after that it is *gone*: no longer predicted, but remembered by its body signature;
- a new person who turns up near where a hidden one is predicted (``reappear_m``) is that one;
- any other new person gets a provisional id; once it has been seen ``confirm_frames`` frames
  (``min_signature_frames`` of them whole, within the image), its signature is compared with
  those of the people not in view (hidden or gone), each frame for ``decide_frames`` more while
  it matches none; the closest within ``shape_tolerance`` gives it their id (retroactively: the
  track file shows one id), else the provisional id stays;
- a hidden person found again by position after ``verify_hidden_frames`` out of sight is
  checked the same way: when its signature since then matches another absent person's (or
  another person found again so) and not its own from before, the ids follow the signatures
  (for the frames since it was found again).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..joints import JOINT_INDEX as JI
from ._identity_kernels import chest_half_width

_HIPS = (JI["left_hip"], JI["right_hip"])


@dataclass(frozen=True)
class IdentityConfig:
    """Constants of the identity rules (see the module's docstring)."""

    hidden_max_s: float = 2.0
    """A person out of sight this long (seconds) is no longer predicted: gone."""
    reappear_m: float = 0.8
    """A new person whose centroid is this near (metres, in 3-D) a hidden person's predicted
    hips is that person."""
    confirm_frames: int = 15
    """Frames a new person is seen before its body signature is compared with the absent people's."""
    decide_frames: int = 75
    """... and compared again each frame for this many more while it matches nobody (its
    signature firms up); then its id is its own."""
    shape_tolerance: float = 0.07
    """Largest relative difference of the heights of two signatures (:class:`BodySignature`) of one person."""
    width_tolerance: float = 0.18
    """Largest relative difference of the chest widths of two signatures of one person."""
    verify_hidden_frames: int = 15
    """A person found again by position (near its prediction, or the absent one when
    ``max_people`` are known) after being out of sight this many frames or more is checked by
    its body signature once it has one: people who came back in each other's places (two
    standing people who swapped while out of view) are given each other's ids."""
    reacquire_growth: float = 1.15
    """A person whose whole silhouette is this much taller than the one it was acquired from
    (walking in at the image's edge) is acquired afresh."""
    min_signature_frames: int = 5
    """Frames of a whole silhouette needed before a signature is compared."""
    cut_height_fraction: float = 0.85
    """A silhouette shorter than this fraction of the person's median height so far is taken
    for part of the body (the segmentation's piece of a person it lost track of, a person half
    out of the image's side, someone bending): its frame is left out of the signature.  Within
    one appearance of a walker the height varies by up to 5 %."""
    velocity_frames: int = 10
    """The velocity is the hips' mean motion over this many of the last visible frames."""
    max_speed_m_s: float = 2.5
    """Velocity bound of the prediction (metres per second)."""


class BodySignature:
    """A person's body as the depth camera sees it: the standing height and the chest's width,
    the medians over the frames of a whole silhouette (not touching the image's top or bottom).

    The tracker's scale h is fixed when the person is acquired (``scale_rate`` 0), and a person
    walking in at the image's edge is acquired from part of the body: h and the bone lengths
    (h times the reference's) then tell nothing of the body.  The whole silhouette does, from the
    measured depth of its pixels (a poor fit must not change it):

    - its metric height (1.5-1.95 m for the synthetic subjects), whose median over a person's
      frames varies by up to 5 % between two appearances of the same walker at 160x120 (gait, a
      pixel is 1.7 % of the height): ``IdentityConfig.shape_tolerance`` 0.07;
    - the half-width of its chest (:func:`silhouette_width_m`: the body's girth and shoulders,
      and how it faces the camera), which tells apart two people of one height and different
      build; its median varies by up to 15 % between the two halves of a walker's frames on the
      people split (standing people 1-5 %), between people 0.10-0.22 m:
      ``IdentityConfig.width_tolerance`` 0.18.
    """

    def __init__(self):
        self._heights: list[float] = []
        self._widths: list[float] = []

    def add(self, height_m: float, width_m: float = float("nan"), cut_fraction: float = 0.0) -> bool:
        """One frame's silhouette height and chest half-width (metres; NaN: not measured) of a
        silhouette within the image; left out when shorter than ``cut_fraction`` of the median
        height so far (part of the body: ``IdentityConfig.cut_height_fraction``; a silhouette can
        be cut shorter, not taller).  Returns whether the frame was taken."""
        if not (np.isfinite(height_m) and height_m > 0):
            return False
        if cut_fraction > 0 and self._heights and height_m < cut_fraction * float(np.median(self._heights)):
            return False
        self._heights.append(float(height_m))
        if np.isfinite(width_m) and width_m > 0:
            self._widths.append(float(width_m))
        return True

    def __len__(self) -> int:
        return len(self._heights)

    def vector(self) -> np.ndarray | None:
        """(height, chest half-width) in metres, the medians over the frames seen (the width NaN
        before any); None before any height."""
        if not self._heights:
            return None
        return np.array([np.median(self._heights), np.median(self._widths) if self._widths else np.nan])

    def distance(self, other: "BodySignature", tolerances: tuple[float, float] = (0.07, 0.18)) -> float:
        """The largest relative difference of the two signatures' components, each divided by its
        tolerance (``tolerances``: height's, width's): at most 1 for one person (inf if one is
        empty; a width not known in both is left out)."""
        a, b = self.vector(), other.vector()
        if a is None or b is None:
            return float("inf")
        rel = np.abs(a - b) / np.maximum(np.abs(b), 1e-9) / np.asarray(tolerances, np.float64)
        return float(np.nanmax(rel))

    def merge(self, other: "BodySignature") -> None:
        """Take in the frames of ``other`` (the same person seen again)."""
        self._heights += other._heights
        self._widths += other._widths


def silhouette_width_m(mask: np.ndarray, depth_mm: np.ndarray, fx: float, band: tuple[float, float] = (0.18, 0.32),
                       box: tuple[int, int, int, int] | None = None, border_px: int = 2) -> float:  # fmt: skip
    """The half-width of a silhouette's chest: over the rows of ``band`` (fractions of its height
    from the top: below the head and the neck, above the elbows of hanging arms), the median of
    each row's run of pixels holding the row's middle pixel (an arm held apart is left out), in
    metres at the run's median measured depth.  NaN when no row has such a run, or when the
    silhouette is within ``border_px`` of the image's left or right side.

    Parameters
    ----------
    mask : ndarray (H, W) bool, the person's pixels (a whole silhouette)
    depth_mm : ndarray (H, W) uint16
    fx : float, focal length in pixels
    band : (top, bottom) fractions of the silhouette's rows
    box : (x, y, w, h) the mask's bounding box, if known
    """
    x, y, w, h = cv2.boundingRect(np.ascontiguousarray(mask, dtype=np.uint8)) if box is None else box
    if w == 0 or h < 10 or x < border_px or x + w > mask.shape[1] - border_px:
        return float("nan")  # (cut by the image's side: part of the chest may be out of it)
    r0, r1 = y + int(band[0] * h), min(y + int(np.ceil(band[1] * h)) + 1, y + h)
    return float(chest_half_width(np.ascontiguousarray(mask, dtype=np.bool_), np.ascontiguousarray(depth_mm, np.uint16),
                                  int(x), int(y), int(w), int(r0), int(r1), float(fx)))


def silhouette_height_m(mask: np.ndarray, z_m: float, fy: float, border_px: int = 1) -> float:
    """The metric height of a silhouette (rows spanned times depth over fy); NaN when it touches
    the image's top or bottom (its height cut off) or is empty.  A silhouette cut by the left or
    right border keeps its height (someone standing at the side of the view).

    Parameters
    ----------
    mask : ndarray (H, W) bool or uint8
    z_m : float, the person's depth, metres
    fy : float, focal length in pixels
    border_px : int, a silhouette this near an edge counts as touching it
    """
    x, y, w, h = cv2.boundingRect(np.ascontiguousarray(mask, dtype=np.uint8))
    hh, ww = mask.shape
    if w == 0 or y < border_px or y + h > hh - border_px:
        return float("nan")
    return h * z_m / fy


class MotionModel:
    """The hips' recent positions and the constant-velocity prediction of a hidden person."""

    def __init__(self, fps: float, config: IdentityConfig):
        self.fps = float(fps)
        self.config = config
        self._hips: list[np.ndarray] = []
        self._frames: list[int] = []  # the count of add() at each of _hips
        self._n = 0
        self.last_joints: np.ndarray | None = None

    def add(self, joints: np.ndarray, reliable: bool = True) -> None:
        """A visible frame's joints (15, 3), camera frame, metres.  ``reliable`` False: a frame
        whose fit may lag the person (mostly hidden behind someone): the pose is the last one,
        but the velocity is measured on the reliable frames only."""
        hips = 0.5 * (joints[_HIPS[0]] + joints[_HIPS[1]])
        if not np.isfinite(hips).all():
            return
        self._n += 1
        if reliable or not self._hips:
            keep = self.config.velocity_frames + 1
            self._hips = (self._hips + [hips])[-keep:]
            self._frames = (self._frames + [self._n])[-keep:]
        self.last_joints = joints.copy()

    def velocity_m_s(self) -> np.ndarray:
        """(3,) metres per second, camera frame (zero before two frames)."""
        if len(self._hips) < 2:
            return np.zeros(3)
        v = (self._hips[-1] - self._hips[0]) * self.fps / max(self._frames[-1] - self._frames[0], 1)
        speed = float(np.linalg.norm(v))
        if speed > self.config.max_speed_m_s:
            v *= self.config.max_speed_m_s / speed
        return v

    def predict(self, frames_hidden: int, up: np.ndarray | None = None) -> np.ndarray | None:
        """The joints (15, 3) ``frames_hidden`` frames after the last visible one (None before
        any); ``up`` (3,) unit, the world's up in the camera frame: the motion along it is left
        out (people walk on the floor; the hips' height in a poor fit is noise)."""
        if self.last_joints is None:
            return None
        v = self.velocity_m_s()
        if up is not None:
            v = v - float(v @ up) * up
        return self.last_joints + v * (frames_hidden / self.fps)

    def hips(self) -> np.ndarray | None:
        """(3,) the last visible hips centre."""
        return self._hips[-1] if self._hips else None


def best_match(signature: BodySignature, candidates: list, tolerances: tuple[float, float] = (0.07, 0.18),
               key=lambda c: c.signature):  # fmt: skip
    """The candidate nearest ``signature`` (:meth:`BodySignature.distance` at ``tolerances``) among
    those within them (distance at most 1), or None; ``key`` gives a candidate's signature."""
    best, best_d = None, 1.0
    for cand in candidates:
        d = signature.distance(key(cand), tolerances)
        if d <= best_d:
            best, best_d = cand, d
    return best
