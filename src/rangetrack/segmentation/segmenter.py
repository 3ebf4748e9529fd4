"""The per-frame segmenter (a small state machine) and the streaming helper over a sequence."""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import cv2
import numpy as np
from tqdm import tqdm

from ..camera import Intrinsics, project
from ..io import Sequence
from .background import BackgroundModel
from .components import (
    CX,
    CY,
    CZ,
    ZMAX,
    ZMIN,
    PersonShape,
    joint_votes,
    label_components,
    oversized,
    pick_largest,
    plausible,
)
from .floor import Plane, fit_floor_plane

_CROSS3 = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


@dataclass
class SegmenterConfig:
    """Constants of the segmenter (tuned on the synthetic ``tune/`` set, see the benchmark)."""

    fg_base_m: float = 0.05
    """Foreground threshold at zero depth: a pixel is foreground this far in front of the background."""
    fg_per_m2: float = 0.01
    """Growth of the foreground threshold with the square of the depth (depth noise grows so)."""
    bg_spread_factor: float = 4.0
    """With given background frames, the threshold is at least this many robust sigmas of the pixel."""
    bg_alpha: float = 0.05
    """Weight of a new measurement when averaging a stable background pixel."""
    bg_absorb_frames: int = 30
    """Frames a pixel must stay unchanged outside the person before it counts as background."""
    floor_inlier_m: float = 0.03
    """RANSAC inlier distance of the floor fit."""
    floor_remove_m: float = 0.03
    """Points up to this height above the floor are floor."""
    floor_remove_per_m2: float = 0.004
    """Growth of the floor band with depth squared (times the ray's cosine to the normal)."""
    floor_refit_frames: int = 30
    """Frames between floor refits (the current plane competes with the new hypotheses)."""
    floor_iterations: int = 128
    """RANSAC hypotheses per fit."""
    floor_sample_points: int = 4000
    """Points drawn from the frame for a floor fit."""
    jump_base_m: float = 0.06
    """Neighbouring pixels whose depths differ by this (plus ``jump_per_m * z``) are not connected."""
    jump_per_m: float = 0.02
    """Growth of the discontinuity threshold with depth (grazing surfaces step more per pixel)."""
    joint_radius_m: float = 0.06
    """A joint looks for components within this radius (metres at its depth) of its projection."""
    joint_max_dz_m: float = 0.3
    """... at depths within this of the joint's."""
    attach_m: float = 0.3
    """Smaller pieces whose centroid is this near a joint of the given pose join the person."""
    keep_overlap: float = 0.5
    """Without a pose, pieces with this fraction of their pixels in the last mask join the person."""
    piece_dz_m: float = 0.3
    """... and whose depth range is within this of the main piece's."""
    lost_overlap: float = 0.2
    """Below this overlap of the best piece with the last mask, the person is searched afresh."""
    freeze_dilate_px: int = 3
    """The background never learns within this many pixels of the person."""
    min_valid_fraction: float = 0.001
    """Frames with fewer measured pixels than this fraction give an empty mask."""
    shape: PersonShape = field(default_factory=PersonShape)
    """What a whole person may look like."""
    seed: int = 0
    """Seed of the RANSAC sampler."""


def _check_depth(depth_mm: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    depth = np.asarray(depth_mm)
    if depth.shape != shape:
        raise ValueError(f"depth_mm has shape {depth.shape}, expected {shape}")
    if depth.dtype.kind not in "ui":
        raise ValueError(f"depth_mm has dtype {depth.dtype}, expected uint16 millimetres")
    return depth


class Segmenter:
    """Segment the person in depth frames, one frame at a time.

    Parameters
    ----------
    intrinsics : Intrinsics
    image_shape : (H, W)
    background : ndarray (K, H, W) uint16 or None
        Depth frames of the empty scene, millimetres. Without them the background is learnt from
        the frames being segmented.
    config : SegmenterConfig or None

    Notes
    -----
    State kept between calls: the background model, the floor plane, the last mask. Call it on
    consecutive frames of one camera; make a new one for another recording.
    """

    def __init__(
        self,
        intrinsics: Intrinsics,
        image_shape: tuple[int, int],
        background: np.ndarray | None = None,
        config: SegmenterConfig | None = None,
    ):
        self.intrinsics = Intrinsics(*intrinsics)
        self.shape = (int(image_shape[0]), int(image_shape[1]))
        self.config = config or SegmenterConfig()
        cfg = self.config
        h, w = self.shape
        bg_kwargs = dict(
            base_m=cfg.fg_base_m,
            per_m2=cfg.fg_per_m2,
            spread_factor=cfg.bg_spread_factor,
            alpha=cfg.bg_alpha,
            absorb_frames=cfg.bg_absorb_frames,
        )
        if background is not None:
            bg = np.asarray(background)
            if bg.ndim == 2:
                bg = bg[None]
            if bg.ndim != 3 or bg.shape[1:] != self.shape or len(bg) == 0:
                raise ValueError(f"background has shape {bg.shape}, expected (K, {h}, {w})")
            self.background = BackgroundModel.from_frames(bg, **bg_kwargs)
        else:
            self.background = BackgroundModel(self.shape, **bg_kwargs)
        k = self.intrinsics
        v, u = np.mgrid[0:h, 0:w].astype(np.float32)
        self._rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u)], axis=-1).astype(np.float32)
        self._ray_unit = self._rays / np.linalg.norm(self._rays, axis=-1, keepdims=True)
        self._area_per_z2 = 1.0 / (k.fx * k.fy)
        self._rng = np.random.default_rng(cfg.seed)
        self.floor: Plane | None = None
        self.last_mask: np.ndarray | None = None
        self.frames_seen = 0

    # -- steps ---------------------------------------------------------------------------------
    def _update_floor(self, points: np.ndarray, valid: np.ndarray) -> None:
        cfg = self.config
        pts = points[valid]
        if len(pts) > cfg.floor_sample_points:
            pts = pts[self._rng.choice(len(pts), cfg.floor_sample_points, replace=False)]
        plane = fit_floor_plane(
            pts,
            self._rng,
            iterations=cfg.floor_iterations,
            inlier_m=cfg.floor_inlier_m,
            prior=self.floor,
        )
        if plane is not None:
            self.floor = plane

    def _floor_band(self, points: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Pixels on (or below) the floor, (H, W) bool."""
        cfg = self.config
        plane = self.floor
        height = plane.height_m(points)
        # depth noise acts along the ray: only its component along the normal blurs the floor
        cos = np.abs(self._ray_unit @ plane.normal.astype(np.float32))
        return height < cfg.floor_remove_m + cfg.floor_remove_per_m2 * z * z * cos

    def _choose(self, comps, z, near_joints) -> np.ndarray:
        """Indices of the components that make up the person (possibly empty)."""
        cfg = self.config
        stats = comps.stats
        floor_known = self.floor is not None
        too_big = oversized(stats, cfg.shape, floor_known)
        too_big[0] = True
        centroids = stats[:, [CX, CY, CZ]]

        if near_joints is not None:
            joints = np.asarray(near_joints, np.float64)
            good = np.isfinite(joints).all(axis=1) & (joints[:, 2] > 0)
            if good.any():
                j = joints[good]
                uv = project(j, self.intrinsics)
                radius = int(np.ceil(cfg.joint_radius_m * self.intrinsics.fx / max(float(np.median(j[:, 2])), 0.3)))
                votes = joint_votes(comps.labels, z, uv, j[:, 2], comps.n, max(radius, 1), cfg.joint_max_dz_m)
                votes[too_big] = 0
                if votes.max() > 0:
                    dist = np.linalg.norm(centroids[:, None, :] - j[None, :, :], axis=2).min(axis=1)
                    chosen = (votes > 0) | (dist < cfg.attach_m)
                    chosen &= ~too_big
                    return np.flatnonzero(chosen)

        if self.last_mask is not None and self.last_mask.any():
            overlap = np.bincount(comps.labels[self.last_mask], minlength=comps.n + 1).astype(np.float64)
            overlap[too_big] = 0
            best = int(np.argmax(overlap))
            if overlap[best] >= cfg.lost_overlap * self.last_mask.sum():
                frac = overlap / np.maximum(stats[:, 0], 1.0)
                # a piece continues the person only at the person's depth: background seen
                # through a gap between the limbs also lies inside the last mask
                near_depth = (stats[:, ZMIN] < stats[best, ZMAX] + cfg.piece_dz_m) & (
                    stats[:, ZMAX] > stats[best, ZMIN] - cfg.piece_dz_m
                )
                chosen = (frac >= cfg.keep_overlap) & near_depth & ~too_big
                chosen[best] = True
                return np.flatnonzero(chosen)

        best = pick_largest(stats, plausible(stats, cfg.shape, floor_known), self.shape[1])
        return np.array([best]) if best else np.array([], np.int64)

    # -- the frame -----------------------------------------------------------------------------
    def __call__(self, depth_mm: np.ndarray, near_joints: np.ndarray | None = None) -> np.ndarray:
        """Segment one frame.

        Parameters
        ----------
        depth_mm : ndarray (H, W) uint16, millimetres, 0 = no measurement
        near_joints : ndarray (15, 3) float or None
            The last pose (camera frame, metres; NaN rows ignored): the person is the component
            it lies on. Without it, the component that continues the last mask, or else the
            largest person-sized one.

        Returns
        -------
        mask : ndarray (H, W) bool, True on the person
        """
        depth = _check_depth(depth_mm, self.shape)
        cfg = self.config
        self.frames_seen += 1
        z = depth.astype(np.float32) * np.float32(1e-3)
        valid = z > 0
        if valid.sum() < max(cfg.min_valid_fraction * z.size, 10):
            self.last_mask = None
            return np.zeros(self.shape, bool)
        points = self._rays * z[..., None]

        if self.floor is None or (self.frames_seen - 1) % cfg.floor_refit_frames == 0:
            self._update_floor(points, valid)

        thr = self.background.threshold_m(z)
        candidate = self.background.candidates(z, thr)
        if self.floor is not None:
            candidate &= ~self._floor_band(points, z)
            up, up_offset = self.floor.normal, self.floor.offset
        else:
            up, up_offset = np.array([0.0, -1.0, 0.0]), 0.0

        comps = label_components(
            candidate, z, points, up, up_offset, self._area_per_z2, jump_base_m=cfg.jump_base_m, jump_per_m=cfg.jump_per_m
        )
        chosen = self._choose(comps, z, near_joints)
        if len(chosen):
            lut = np.zeros(comps.n + 1, bool)
            lut[chosen] = True
            mask = lut[comps.labels]
            mask = self._clean(mask, valid)
        else:
            mask = np.zeros(self.shape, bool)

        if self.background.learning:
            frozen = mask
            if cfg.freeze_dilate_px > 0 and mask.any():
                k = 2 * cfg.freeze_dilate_px + 1
                frozen = cv2.dilate(mask.view(np.uint8), np.ones((k, k), np.uint8)).view(bool)
            self.background.learn(z, frozen, thr)
        self.last_mask = mask if mask.any() else None
        return mask

    def _clean(self, mask: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """Open (drop one-pixel spurs: mixed pixels at edges), then close over unmeasured pixels."""
        m = mask.view(np.uint8)
        opened = cv2.morphologyEx(m, cv2.MORPH_OPEN, _CROSS3)
        closed = cv2.morphologyEx(opened, cv2.MORPH_CLOSE, _CROSS3)
        # closing may only add pixels without a measurement (dropouts inside the person): it
        # must not bridge onto measured background
        return opened.view(bool) | (closed.view(bool) & ~valid)


def _background_frames(background) -> np.ndarray | None:
    if background is None:
        return None
    if isinstance(background, Sequence):
        return np.stack([f.depth_mm for f in background])
    return np.asarray(background)


def segment_sequence(sequence: Sequence, background=None, progress: bool = False, config: SegmenterConfig | None = None) -> np.ndarray:
    """Segment every frame of a sequence, streaming (one :class:`Segmenter` over the frames).

    Parameters
    ----------
    sequence : Sequence
    background : ndarray (K, H, W) uint16, Sequence, or None
        Frames of the empty scene (millimetres); without them the background is learnt.
    progress : bool
        Show a progress bar on stderr.
    config : SegmenterConfig or None

    Returns
    -------
    masks : ndarray (T, H, W) bool
    """
    seg = Segmenter(sequence.intrinsics, (sequence.height, sequence.width), _background_frames(background), config)
    masks = [seg(frame.depth_mm) for frame in iterate_with_progress(sequence, progress)]
    if not masks:
        return np.zeros((0, sequence.height, sequence.width), bool)
    return np.stack(masks)


def iterate_with_progress(sequence: Sequence, progress: bool):
    """The frames of ``sequence``, with a tqdm bar on stderr when ``progress``."""
    try:
        total = len(sequence)
    except (TypeError, NotImplementedError):
        total = None
    return tqdm(sequence, total=total, disable=not progress, desc="segment", unit="frame", file=sys.stderr)
