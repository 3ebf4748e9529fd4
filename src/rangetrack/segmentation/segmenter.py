"""The per-frame segmenter (a small state machine) and the streaming helper over a sequence."""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from typing import NamedTuple

import cv2
import numpy as np
from tqdm import tqdm

from ..camera import Intrinsics, project
from ..io import Sequence
from . import _kernels
from .background import BackgroundModel
from .components import (
    CX,
    CY,
    AREA,
    CMAX,
    CMIN,
    CZ,
    RMAX,
    Components,
    RMIN,
    PersonShape,
    joint_votes,
    label_components,
    oversized,
    pick_largest,
    plausible,
)
from .floor import Plane, fit_floor_plane

_SQUARE3 = np.ones((3, 3), np.uint8)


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
    foot_min_m: float = 0.015
    """Pixels of the floor band higher than this above the floor may be a foot ..."""
    weak_fg_factor: float = 0.3
    """Pixels in front of a certain background by this fraction of the threshold may join too (1: none)."""
    foot_reach_m: float = 0.25
    """... when depth-continuous with the person within this distance (in pixels at its depth)."""
    floor_refit_frames: int = 30
    """Frames between floor refits (the current plane competes with the new hypotheses)."""
    floor_iterations: int = 128
    """RANSAC hypotheses per fit."""
    floor_sample_points: int = 4000
    """Points drawn from the frame for a floor fit."""
    floor_seed_rows: float = 0.3
    """Floor hypotheses are drawn from this lowest fraction of those points (by image row)."""
    jump_base_m: float = 0.06
    """Neighbouring pixels whose depths differ by this (plus the two terms below) are not connected."""
    jump_per_m: float = 0.02
    """Growth of the discontinuity threshold with depth (grazing surfaces step more per pixel)."""
    jump_per_m2: float = 0.005
    """Growth with depth squared (noise and quantisation of the depth)."""
    edge_factor: float = 0.4
    """Mixed pixels are this many discontinuity thresholds from both the nearest and the farthest
    depth of their 3x3 window."""
    joint_radius_m: float = 0.06
    """A joint looks for components within this radius (metres at its depth) of its projection."""
    joint_max_dz_m: float = 0.3
    """... at depths within this of the joint's."""
    attach_m: float = 0.3
    """Smaller pieces whose centroid is this near a joint of the given pose join the person."""
    keep_overlap: float = 0.5
    """Without a pose, pieces with this fraction of their pixels in the last mask join the person."""
    piece_dz_m: float = 0.5
    """... and whose mean depth is at most this behind the person's (also for touching pieces)."""
    piece_front_m: float = 1.0
    """... and at most this in front of it."""
    grow_rounds: int = 3
    """Rounds of adding pieces that touch the person at its depth (a forearm in front of the body, then the hand)."""
    grow_gap_m: float = 0.06
    """... or that are within this distance of it (dropouts along depth edges, the gap at a
    shoulder), measured in pixels at the person's depth."""
    edge_rounds: int = 2
    """Mixed pixels join the mask where they continue it without a depth jump, this many pixels deep."""
    fill_rounds: int = 1
    """Rounds of giving undecided (unmeasured or mixed) pixels to the mask by a vote of their 3x3 window."""
    fill_ratio: float = 1.0
    """An undecided pixel joins when the mask's pixels around it exceed this times the others."""
    fill_open_weight: float = 0.25
    """... where each undecided pixel of the window counts as this much of an other one."""
    mover_fraction: float = 0.1
    """A component with this fraction of its pixels in front of a certain background has moved
    into view: such person-sized components are preferred to static ones."""
    static_fraction: float = 0.01
    """The tracked component counts as static below this fraction (then a mover replaces it)."""
    lost_overlap: float = 0.2
    """Below this overlap of the continuing pieces with the last mask, the person is searched afresh."""
    freeze_dilate_px: int = 3
    """The background never learns within this many pixels of the person."""
    near_margin_m: float = 0.3
    """... and never absorbs unchanged pixels within this margin around the person's bounding box ..."""
    near_dz_m: float = 0.8
    """... that are within this of the person's median depth."""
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


class _FrameScene(NamedTuple):
    """One frame as :meth:`Segmenter._analyse` leaves it for choosing people (pixel arrays (H, W))."""

    z: np.ndarray  # float32 metres
    valid: np.ndarray  # bool, measured
    thr: np.ndarray  # float32 metres, foreground threshold
    candidate: np.ndarray  # bool, foreground candidates (floor band removed)
    weak: np.ndarray  # bool, pixels that may join a mask where they continue it
    band: np.ndarray  # bool, the floor band
    edge: np.ndarray  # bool, mixed pixels
    comps: Components
    too_big: np.ndarray  # (n + 1,) bool
    moved: np.ndarray  # (n + 1,) float, fraction of each component in front of a certain background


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
        self._floor_cache = None  # (plane, per-pixel height per metre of depth, band growth with z^2)
        self.last_mask: np.ndarray | None = None
        self._person_z = 0.0  # median depth of the last person, metres (0 before one was found)
        self.frames_seen = 0

    # -- steps ---------------------------------------------------------------------------------
    def _update_floor(self, z: np.ndarray, valid: np.ndarray) -> None:
        cfg = self.config
        idx = np.flatnonzero(valid)
        if len(idx) > cfg.floor_sample_points:
            idx = self._rng.choice(idx, cfg.floor_sample_points, replace=False)
        pts = self._rays.reshape(-1, 3)[idx] * z.reshape(-1)[idx, None]
        rows = idx // self.shape[1]
        plane = fit_floor_plane(
            pts,
            self._rng,
            iterations=cfg.floor_iterations,
            inlier_m=cfg.floor_inlier_m,
            prior=self.floor,
            # the floor is at the bottom of the image of a camera standing in the room
            seed_mask=rows >= np.quantile(rows, 1.0 - cfg.floor_seed_rows) if len(rows) else None,
        )
        if plane is not None:
            self.floor = plane

    def _floor_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(H, W) float32 each, for the current floor: every pixel's height above the floor per
        metre of depth (less the offset), and the floor band's growth with depth squared."""
        cfg = self.config
        plane = self.floor
        if self._floor_cache is None or self._floor_cache[0] is not plane:
            normal = plane.normal.astype(np.float32)
            self._floor_cache = (
                plane,
                # height above the floor per metre of depth, less the offset
                np.ascontiguousarray(self._rays @ normal),
                # depth noise acts along the ray: only its component along the normal blurs the floor
                np.ascontiguousarray(cfg.floor_remove_per_m2 * np.abs(self._ray_unit @ normal)),
            )
        return self._floor_cache[1], self._floor_cache[2]

    def _floor_band(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixels on (or below) the floor, (H, W) bool, and every pixel's height above it (metres)."""
        per_z, growth = self._floor_arrays()
        height = z * per_z + np.float32(self.floor.offset)
        return height < self.config.floor_remove_m + growth * z * z, height

    def _scene_numpy(self, z: np.ndarray, valid: np.ndarray) -> tuple:
        """The NumPy reference of :func:`._kernels.scene_pixels` (after the floor's update):
        (thr, candidate, evidence, weak, band, edge, the components' input), (H, W) each."""
        cfg = self.config
        thr = self.background.threshold_m(z)
        candidate, evidence = self.background.candidates(z, thr)
        weak = self.background.weak_candidates(z, thr, cfg.weak_fg_factor)
        band = np.zeros(self.shape, bool)
        if self.floor is not None:
            band, height = self._floor_band(z)
            on_floor = band & (height <= cfg.foot_min_m)
            weak = ((candidate & band) | weak) & ~on_floor
            candidate &= ~band
        edge = self._edge_pixels(z, valid)
        return thr, candidate, evidence, weak, band, edge, candidate & ~edge

    def _choose(self, comps, z, near_joints, too_big, moved) -> np.ndarray:
        """Indices of the components that make up the person (possibly empty).

        ``moved`` is the fraction of each component's pixels in front of a certain background:
        evidence that it moved into view, which a static object never gains.
        """
        cfg = self.config
        stats = comps.stats
        centroids = stats[:, [CX, CY, CZ]]
        whole = plausible(stats, cfg.shape, self.floor is not None)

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

        if self.last_mask is not None:
            overlap = np.bincount(comps.labels[self.last_mask], minlength=comps.n + 1).astype(np.float64)
            # a piece continues the person only at the person's depth: where the person was, a
            # background revealed behind it (or seen through a gap between the limbs) overlaps
            # the last mask too
            overlap[too_big | ~self._at_depth(stats, self._person_z)] = 0
            best = int(np.argmax(overlap))
            frac = overlap / np.maximum(stats[:, 0], 1.0)
            chosen = frac >= cfg.keep_overlap
            chosen[best] = True
            chosen &= overlap > 0
            # a static object taken for the person at the start is dropped as soon as something
            # person-sized is seen moving elsewhere
            moved_here = float(np.average(moved[chosen], weights=overlap[chosen])) if chosen.any() else 0.0
            mover = whole & (moved >= cfg.mover_fraction) & (overlap == 0)
            if overlap[chosen].sum() >= cfg.lost_overlap * self.last_mask.sum() and not (
                moved_here < cfg.static_fraction and mover.any()
            ):
                return np.flatnonzero(chosen)

        movers = whole & (moved >= cfg.mover_fraction)
        best = pick_largest(stats, movers if movers.any() else whole, self.shape[1])
        return np.array([best]) if best else np.array([], np.int64)

    def _at_depth(self, stats: np.ndarray, z_ref: float) -> np.ndarray:
        """Pieces whose mean depth is at most ``piece_dz_m`` behind ``z_ref`` and at most
        ``piece_front_m`` in front of it (a hand reaching towards the camera). (n + 1,) bool.

        The mean, not the nearest or farthest pixel: mixed pixels at an edge take any depth
        between the person and the background.
        """
        cfg = self.config
        return (stats[:, CZ] < z_ref + cfg.piece_dz_m) & (stats[:, CZ] > z_ref - cfg.piece_front_m)

    def _grow(self, comps, chosen: np.ndarray, too_big: np.ndarray) -> np.ndarray:
        """Add the pieces touching the person at its depth or in front of it.

        A limb in front of the body is split from it by the depth step at its outline, and a
        background piece seen between the limbs touches it too: only the first lies within the
        person's depth range (or nearer the camera).
        """
        cfg = self.config
        stats = comps.stats
        lut = np.zeros(comps.n + 1, bool)
        lut[chosen] = True
        # the depth of the pieces chosen so far, fixed before growing: measured from the grown
        # set it would creep away through the noise specks of a far wall
        z_ref = float(np.average(stats[chosen, CZ], weights=stats[chosen, AREA] + 1e-12))
        at_depth = self._at_depth(stats, z_ref)
        gap = max(int(np.ceil(cfg.grow_gap_m * self.intrinsics.fx / z_ref)), 1)
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * gap + 1, 2 * gap + 1))
        h, w = self.shape
        addable = ~too_big & at_depth
        addable[0] = False
        for _ in range(cfg.grow_rounds):
            # only the chosen pieces' bounding box, widened by the gap, can hold touching pieces
            r0 = max(int(stats[lut, RMIN].min()) - gap, 0)
            r1 = min(int(stats[lut, RMAX].max()) + gap + 1, h)
            c0 = max(int(stats[lut, CMIN].min()) - gap, 0)
            c1 = min(int(stats[lut, CMAX].max()) + gap + 1, w)
            # (no piece that could join reaches into the box: nothing to grow, the dilation skipped)
            if not (addable & ~lut & (stats[:, RMAX] >= r0) & (stats[:, RMIN] < r1) & (stats[:, CMAX] >= c0)
                    & (stats[:, CMIN] < c1)).any():  # fmt: skip
                break
            labels = comps.labels[r0:r1, c0:c1]
            ring = cv2.dilate(_kernels.lut_labels(labels, lut).view(np.uint8), kernel).view(bool)
            touching = np.zeros(comps.n + 1, bool)
            touching[labels[ring]] = True
            new = touching & ~lut & ~too_big & at_depth
            new[0] = False
            if not new.any():
                break
            lut |= new
        return np.flatnonzero(lut)

    def _analyse(self, depth_mm: np.ndarray) -> "_FrameScene | None":
        """The frame's candidates and depth components, before any person is chosen (None: too
        few measured pixels); updates the floor."""
        depth = np.ascontiguousarray(_check_depth(depth_mm, self.shape))
        cfg = self.config
        self.frames_seen += 1
        z = np.empty(self.shape, np.float32)
        valid = np.empty(self.shape, bool)
        z_or_far = np.empty(self.shape, np.float32)
        n_valid = _kernels.depth_to_metres(depth, z, valid, z_or_far)
        if n_valid < max(cfg.min_valid_fraction * z.size, 10):
            return None

        if self.floor is None or (self.frames_seen - 1) % cfg.floor_refit_frames == 0:
            self._update_floor(z, valid)

        # the background's threshold and candidates, the floor band and the mixed pixels: one
        # pass of a kernel after OpenCV's 3x3 minimum and maximum, bit for bit the NumPy steps
        # of _scene_numpy (tested), a sixth of their time
        bg = self.background
        f32 = np.float32
        if self.floor is not None:
            per_z, growth = self._floor_arrays()
            offset = f32(self.floor.offset)
            up, up_offset = self.floor.normal, self.floor.offset
        else:
            per_z = growth = np.zeros((1, 1), np.float32)
            offset = f32(0.0)
            up, up_offset = np.array([0.0, -1.0, 0.0]), 0.0
        z_near = cv2.erode(z_or_far, _SQUARE3)
        z_far = cv2.dilate(z, _SQUARE3)
        thr = np.empty(self.shape, np.float32)
        candidate, evidence, weak, band, edge, comp_in = (np.empty(self.shape, bool) for _ in range(6))
        _kernels.scene_pixels(z, valid, z_near, z_far, bg.bg_m, bg.certain, bg.extra_thr_m, f32(bg.base_m),
                              f32(bg.per_m2), f32(cfg.weak_fg_factor), self.floor is not None, per_z, growth, offset,
                              f32(cfg.floor_remove_m), f32(cfg.foot_min_m), f32(cfg.edge_factor),
                              f32(cfg.jump_base_m), f32(cfg.jump_per_m), f32(cfg.jump_per_m2),
                              thr, candidate, evidence, weak, band, edge, comp_in)
        comps = label_components(
            comp_in, z, self._rays, up, up_offset, self._area_per_z2,
            jump_base_m=cfg.jump_base_m, jump_per_m=cfg.jump_per_m, jump_per_m2=cfg.jump_per_m2,
        )  # fmt: skip
        too_big = oversized(comps.stats, cfg.shape, self.floor is not None)
        too_big[0] = True
        moved = np.bincount(comps.labels[evidence], minlength=comps.n + 1) / np.maximum(comps.stats[:, 0], 1.0)
        return _FrameScene(z, valid, thr, candidate, weak, band, edge, comps, too_big, moved)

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
        scene = self._analyse(depth_mm)
        if scene is None:
            self.last_mask = None
            return np.zeros(self.shape, bool)
        cfg = self.config
        z, valid, comps, too_big = scene.z, scene.valid, scene.comps, scene.too_big
        moved, edge, candidate, band, weak, thr = scene.moved, scene.edge, scene.candidate, scene.band, scene.weak, scene.thr
        chosen = self._choose(comps, z, near_joints, too_big, moved)
        if len(chosen):
            chosen = self._grow(comps, chosen, too_big)
            lut = np.zeros(comps.n + 1, bool)
            lut[chosen] = True
            mask = self._clean(_kernels.lut_labels(comps.labels, lut), z, valid, edge, candidate, band, weak)
        else:
            mask = np.zeros(self.shape, bool)

        if (mask & valid).any():
            self._person_z = float(np.median(z[mask & valid]))
        if self.background.learning:
            whole = plausible(comps.stats, cfg.shape, self.floor is not None)
            self._learn(z, thr, mask, _kernels.lut_labels(comps.labels, whole))
        self.last_mask = mask if mask.any() else None
        return mask

    def _pixels_at_person(self, metres: float) -> int:
        """``metres`` in pixels at the depth of the last person (3 m before one was found)."""
        z = self._person_z if self._person_z > 0 else 3.0
        return max(int(np.ceil(metres * self.intrinsics.fx / z)), 1)

    def _edge_pixels(self, z: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """Mixed pixels: measured, and clearly between the nearest and farthest depth of their 3x3 window.

        Mixed ("flying") pixels of time-of-flight cameras take any depth between the two
        surfaces of an edge and can chain a person to the wall behind; leaving them out of the
        components cuts such bridges. A pixel of either surface is close to one end of its
        window's depth range, so thin limbs stay. The pixels left out are given back to the
        side they continue when the mask is cleaned.
        """
        cfg = self.config
        z_near = cv2.erode(np.where(valid, z, np.float32(1e3)), _SQUARE3)
        z_far = cv2.dilate(z, _SQUARE3)
        lim = cfg.edge_factor * (cfg.jump_base_m + (cfg.jump_per_m + cfg.jump_per_m2 * z) * z)
        return valid & (z - z_near > lim) & (z_far - z > lim)

    def _learn(self, z: np.ndarray, thr: np.ndarray, mask: np.ndarray, protect: np.ndarray) -> None:
        """Update the learnt background around the person's ``mask``.

        ``protect`` (the person-sized components) is never absorbed by staying unchanged: a
        person standing still away from the current mask must stay a candidate.
        """
        cfg = self.config
        frozen = mask
        near = protect.copy()
        if mask.any():
            if cfg.freeze_dilate_px > 0:
                k = 2 * cfg.freeze_dilate_px + 1
                frozen = cv2.dilate(mask.view(np.uint8), np.ones((k, k), np.uint8)).view(bool)
            rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
            margin = self._pixels_at_person(cfg.near_margin_m)
            box = (
                slice(max(rows[0] - margin, 0), rows[-1] + margin + 1),
                slice(max(cols[0] - margin, 0), cols[-1] + margin + 1),
            )
            # a missed limb is at the person's depth; the wall behind it is not
            near[box] |= np.abs(z[box] - self._person_z) < cfg.near_dz_m
        self.background.learn(z, frozen, near, thr)

    def _clean(self, mask, z, valid, edge, candidate, floor, weak) -> np.ndarray:
        """Give the pixels left out of the components a side.

        Mixed pixels (candidates only) join the mask where they continue it without a depth
        jump, at most ``edge_rounds`` pixels deep; so do the ``weak`` pixels, at most
        ``foot_reach_m`` from the mask: those of the floor band that stand clearly above the
        floor (the feet, which the band cuts) and those a little in front of a certain
        background (a hand on the floor). Depth cameras also lose pixels along
        edges and in specks, and the person's own are part of its silhouette: an unmeasured or
        remaining mixed pixel joins the mask when, in the 3x3 window around it, the mask's
        pixels outnumber the other measured ones by ``fill_ratio``: inside the outline they do,
        just outside it they do not.
        """
        cfg = self.config
        m = mask.copy()
        jump = (cfg.jump_base_m, cfg.jump_per_m, cfg.jump_per_m2)
        _kernels.grow_region(m, edge & candidate, z, *jump, cfg.edge_rounds)
        if cfg.foot_reach_m > 0:
            _kernels.grow_region(m, weak, z, *jump, self._pixels_at_person(cfg.foot_reach_m))
        # the floor band is decided (floor) even where it is mixed: a floor seen at a grazing
        # angle steps in depth from row to row; the vote of the undecided pixels in one kernel,
        # bit for bit _fill_numpy's (tested)
        return _kernels.fill_undecided(m, valid, edge, floor, np.float32(cfg.fill_ratio),
                                       np.float32(cfg.fill_open_weight), cfg.fill_rounds)

    def _fill_numpy(self, m: np.ndarray, valid: np.ndarray, edge: np.ndarray, floor: np.ndarray) -> np.ndarray:
        """The NumPy and OpenCV reference of :func:`._kernels.fill_undecided` (the last step of
        :meth:`_clean`)."""
        cfg = self.config
        decided = valid & ~(edge & ~m & ~floor)
        other = (decided & ~m).astype(np.float32)
        for _ in range(cfg.fill_rounds):
            open_ = (~decided & ~m).astype(np.float32)
            person = cv2.boxFilter(m.astype(np.float32), -1, (3, 3), normalize=False)
            rest = cv2.boxFilter(other, -1, (3, 3), normalize=False)
            # undecided neighbours count against too: against a background out of range
            # (nothing measured) the mask must not swell into the void
            rest += cfg.fill_open_weight * cv2.boxFilter(open_, -1, (3, 3), normalize=False)
            m = m | (~decided & (person > cfg.fill_ratio * rest))
        return m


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
