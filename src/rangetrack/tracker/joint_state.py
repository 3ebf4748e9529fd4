"""Each joint's state after the frame's fit: tracked (the depth supports it) or inferred.

A joint is *tracked* when its projection lies in the image and, consistently over the last
frames, enough of the measured foreground near it lies at its depth: of the pixels within
``radius_m`` (times the body scale h) of its projection, the fraction that are foreground with a
depth within ``band_m`` of the joint's (:func:`._visibility_kernels.joint_support`). A joint out of
view, behind something nearer (a desk, a monitor, an arm in front of it) or on a limb without
measured pixels has no such support and is *inferred*: its position is the model's prediction.
The confidence is the support's running mean over the frames (rate ``rate``), divided by
``full_support`` and clipped to 0-1; the joint is tracked while the confidence is at least
``min_confidence``, and immediately inferred when it leaves the image. A frame without
foreground (the pose held) marks every joint inferred with confidence 0.

Along a leg the state follows the chain (``chains``, :data:`LEG_STATE_CHAINS`): a knee whose hip
is inferred, and a foot whose knee is inferred, are inferred too, with at most the parent's
confidence. Below an unsupported hip (beyond the image's lower edge, behind a desk) the depth
does not tell which leg a supported disc belongs to: such a "supported" knee or foot is, in
close-range frames, the leg folded into the visible body (close split, from the same tracks:
out of view marked inferred 0.935 -> 0.960 on tune, 0.772 -> 0.859 on test; visible ones
tracked 0.945 -> 0.945, 0.902 -> 0.896). The same rule along the arms (elbow -> hand) costs
too many visible hands (crossed arms, a hand in front of the other elbow: tracked of visible
0.945 -> 0.924 on tune), so it is not used.

Mirrors the ground truth's definition of a visible joint in synthetic close-range scenes
(:func:`rangetrack.synth.closerange.joint_visibility`), on the tracker's own estimate, mask and
measured depth; the constants are set on the close split's tune part.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..joints import JOINT_INDEX, JOINT_INFERRED, JOINT_NOT_TRACKED, JOINT_TRACKED, N_JOINTS
from ._visibility_kernels import joint_support, update_states

#: (parent, child) joint indices, parents first: the child is tracked only while its parent is.
LEG_STATE_CHAINS: tuple[tuple[int, int], ...] = tuple(
    (JOINT_INDEX[f"{s}_{p}"], JOINT_INDEX[f"{s}_{c}"])
    for s in ("left", "right") for p, c in (("hip", "knee"), ("knee", "foot")))  # fmt: skip


@dataclass(frozen=True)
class JointStateSettings:
    """The per-joint state's constants."""

    radius_m: float = 0.04
    """The disc around a joint's projection that is tested (metres at h = 1)."""
    band_m: float = 0.2
    """A foreground pixel supports the joint within this depth of it (metres)."""
    full_support: float = 0.4
    """The supported fraction that gives confidence 1."""
    min_confidence: float = 0.5
    """Tracked at this confidence or more."""
    rate: float = 0.5
    """The running mean's rate per frame (1: this frame only)."""
    chains: tuple[tuple[int, int], ...] = LEG_STATE_CHAINS
    """(parent, child) joint indices, parents first: a child whose parent is inferred is
    inferred, its confidence at most the parent's (``()``: every joint on its own support)."""


class JointStates:
    """The running per-joint state of one tracked person (:meth:`update` once per frame)."""

    def __init__(self, settings: JointStateSettings | None = None):
        self.settings = settings or JointStateSettings()
        self._support = np.empty(N_JOINTS)
        self._in_view = np.empty(N_JOINTS, dtype=np.bool_)
        self._mean = np.zeros(N_JOINTS)
        self._radii = np.empty(N_JOINTS)
        self.reset()

    def reset(self) -> None:
        """Forget the running means (a new person, or a re-acquisition)."""
        self._fresh = True

    def update(self, joints: np.ndarray, scale: float, inside: np.ndarray, depth_mm: np.ndarray,
               intrinsics) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """The states and confidences of the frame's fitted joints.

        Parameters
        ----------
        joints : ndarray (15, 3) float64, camera frame, metres
        scale : float, the body scale h
        inside : ndarray (H, W) uint8, the frame's foreground with depth
        depth_mm : ndarray (H, W) uint16
        intrinsics : Intrinsics

        Returns
        -------
        state : ndarray (15,) uint8, 2 tracked, 1 inferred
        confidence : ndarray (15,) float32, 0-1
        """
        s = self.settings
        j = np.ascontiguousarray(joints[:N_JOINTS], dtype=np.float64)
        self._radii[:] = s.radius_m * (scale if np.isfinite(scale) else 1.0)
        fx, fy, cx, cy = intrinsics
        joint_support(j, self._radii, inside, depth_mm, fx, fy, cx, cy, s.band_m, 5, self._support, self._in_view)
        state = np.empty(N_JOINTS, np.uint8)
        confidence = np.empty(N_JOINTS, np.float32)
        update_states(self._support, self._in_view, self._mean, self._fresh, s.rate, s.full_support,
                      s.min_confidence, state, confidence)
        for parent, child in s.chains:
            if state[parent] != JOINT_TRACKED:
                state[child] = JOINT_INFERRED
                confidence[child] = min(confidence[child], confidence[parent])
        self._fresh = False
        return state, confidence

    def held(self, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States and confidences of a frame without foreground: the held pose is inferred (not
        tracked before any pose), confidence 0; the running means restart."""
        self.reset()
        known = np.isfinite(joints[:N_JOINTS]).all(axis=1)
        state = np.where(known, JOINT_INFERRED, JOINT_NOT_TRACKED).astype(np.uint8)
        return state, np.zeros(N_JOINTS, dtype=np.float32)


__all__ = ["LEG_STATE_CHAINS", "JointStateSettings", "JointStates"]
