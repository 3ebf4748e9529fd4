"""Segmentation into people: every person separated from the scene and from each other.

The single-person :class:`~rangetrack.segmentation.Segmenter` chooses one person among the depth
components of a frame; this module keeps them all.  Its steps:

1. **Scene** (shared with the single-person segmenter): background model, floor removal, mixed
   pixels left out, 4-connected components split at depth discontinuities.  A person in front of
   another is a separate component: the depth step at its outline cuts it from the one behind.
2. **Each predicted person's components** (the previous frame's tracks, moved by their velocity:
   :class:`~rangetrack.tracker.identity.Identities`): those its joints project onto at a matching
   depth (the single-person segmenter's joint votes), then the pieces touching them at their depth
   (a forearm cut off by its depth step).
3. **Touching or overlapping people** (one component claimed by several predictions: two people
   shaking hands, an arm across the other's body at the same depth): each pixel of such a
   component goes to the nearest predicted body, the distance of its 3-D point to the body's
   bones less the bone's radius.
4. **New people**: unclaimed person-sized components (as the single-person segmenter's test:
   height 0.8-2.2 m, plausible width and depth, not box-like), the largest first, those seen moving
   before static ones; from the depth, only components seen moving into view (person-sized
   furniture never is) or, in the first frame, those standing there, at least 1.3 m tall and
   with a head
   (:func:`~rangetrack.segmentation.components.standing_person`): every person standing in the
   first frame is found in that frame.  Without any such component, and nobody tracked, the
   largest (one for any number of people, else up to the number asked).
5. **Cleaning** per person as the single-person segmenter (mixed and unmeasured pixels, feet
   cut by the floor band), a pixel given to at most one person.

The output is a label image, 0 = no person, ``k + 1`` = the ``k``-th person: the predictions in
the order given, then the new people.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..camera import Intrinsics, project
from ..joints import JOINT_INDEX as JI
from . import _kernels
from .components import (AREA, CMAX, CMIN, CX, CY, CZ, RMAX, RMIN, behind_person, label_components, oversized,
                         plausible, standing_person)
from .segmenter import Segmenter, SegmenterConfig

#: Bones of the 15 canonical joints (joint index pairs) and their radii (metres) for the
#: pixel-to-body distance of touching people.
BONES = np.array([
    (JI["head"], JI["neck"]), (JI["neck"], JI["torso"]), (JI["neck"], JI["left_shoulder"]),
    (JI["neck"], JI["right_shoulder"]), (JI["torso"], JI["left_hip"]), (JI["torso"], JI["right_hip"]),
    (JI["left_hip"], JI["right_hip"]), (JI["left_shoulder"], JI["left_elbow"]),
    (JI["left_elbow"], JI["left_hand"]), (JI["right_shoulder"], JI["right_elbow"]),
    (JI["right_elbow"], JI["right_hand"]), (JI["left_hip"], JI["left_knee"]), (JI["left_knee"], JI["left_foot"]),
    (JI["right_hip"], JI["right_knee"]), (JI["right_knee"], JI["right_foot"]),
], np.int64)  # fmt: skip
BONE_RADII_M = np.array([0.10, 0.15, 0.08, 0.08, 0.14, 0.14, 0.12, 0.05, 0.04, 0.05, 0.04, 0.08, 0.06, 0.08, 0.06])


@dataclass
class PeopleConfig:
    """Constants of the segmentation into people (on top of :class:`SegmenterConfig`)."""

    max_new: int = 6
    """At most this many new people a frame."""
    small_area_m2: float = 0.05
    """Pieces no joint lies on join the nearest predicted body when their centroid is within
    ``attach_m`` of its joints (hands, feet cut off); with a background, only pieces smaller than
    this (square metres facing the camera)."""
    partial_area_m2: float = 0.04
    """In a given foreground of a known number of people (:meth:`PeopleSegmenter.split`'s
    ``partial``), an unclaimed piece this large (square metres facing the camera) is a new person
    even if it is not a whole person's shape."""
    contest_votes: int = 2
    """A component is split pixel by pixel between bodies when the second of them has this many
    joints on it ..."""
    contest_ratio: float = 0.2
    """... and at least this fraction of the first one's."""


def body_distance_m(points: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """Distance of points to a body: to the nearest bone (segment between two joints) less its
    radius (the NumPy reference of the kernel :func:`._kernels.nearest_body`).

    Parameters
    ----------
    points : ndarray (N, 3) float, camera frame, metres
    joints : ndarray (15, 3) float, camera frame, metres (NaN rows: those bones are left out)

    Returns
    -------
    ndarray (N,) float64, metres (inf when no bone is known)
    """
    a = joints[BONES[:, 0]]
    b = joints[BONES[:, 1]]
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    if not ok.any():
        return np.full(len(points), np.inf)
    a, b, r = a[ok], b[ok], BONE_RADII_M[ok]
    ab = b - a
    len2 = np.maximum((ab * ab).sum(axis=1), 1e-12)
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip((ap * ab[None]).sum(axis=2) / len2, 0.0, 1.0)
    d = ap - t[..., None] * ab[None]
    return (np.sqrt((d * d).sum(axis=2)) - r[None]).min(axis=1)


class PeopleSegmenter:
    """Segment several people in depth frames, one frame at a time.

    Parameters
    ----------
    intrinsics : Intrinsics
    image_shape : (H, W)
    background : ndarray (K, H, W) uint16 or None, frames of the empty scene (see :class:`Segmenter`)
    config : SegmenterConfig or None, the single-person segmenter's constants (shared steps)
    people : PeopleConfig or None

    Notes
    -----
    Call it on consecutive frames of one camera with the predicted poses of the people tracked
    so far (:meth:`__call__`), or split a given foreground mask (:meth:`split`).
    """

    def __init__(self, intrinsics: Intrinsics, image_shape: tuple[int, int], background: np.ndarray | None = None,
                 config: SegmenterConfig | None = None, people: PeopleConfig | None = None):
        self.single = Segmenter(intrinsics, image_shape, background, config)
        self.people = people or PeopleConfig()
        self.intrinsics = self.single.intrinsics
        self.shape = self.single.shape

    def __call__(self, depth_mm: np.ndarray, predicted=(), max_new: int | None = None) -> np.ndarray:
        """Segment one frame into people.

        Parameters
        ----------
        depth_mm : ndarray (H, W) uint16, millimetres, 0 = no measurement
        predicted : sequence of ndarray (15, 3) float or None
            Each tracked person's predicted joints (camera frame, metres; None or NaN: unknown).
        max_new : int or None, at most this many new people (default ``PeopleConfig.max_new``)

        Returns
        -------
        labels : ndarray (H, W) uint8, 0 = no person, k + 1 = ``predicted[k]`` for
            k < len(predicted), then the new people
        """
        seg = self.single
        scene = seg._analyse(depth_mm)
        if scene is None:
            seg.last_mask = None
            return np.zeros(self.shape, np.uint8)
        cfg = seg.config
        floor_known = seg.floor is not None
        whole = plausible(scene.comps.stats, cfg.shape, floor_known)
        movers = scene.moved >= cfg.mover_fraction
        # a new person is one seen moving into view (in front of a certain background), or, in
        # the first frame, one standing there, tall and with a head; person-sized furniture is
        # neither (in later frames, pieces of the scene merged by the background model's
        # learning look so: 1-2 false people a sequence on the people split when allowed for 30 frames)
        person_like = movers.copy()
        if seg.frames_seen <= 1:
            standing = standing_person(scene.comps, whole & ~movers, self.intrinsics.fx, cfg.shape, floor_known)
            # and those standing partly hidden behind one of them (their head test's ratio is
            # left out: the body below is cut by the one in front)
            standing |= behind_person(scene.comps, whole & ~movers & ~standing, standing, self.intrinsics.fx,
                                      cfg.shape, floor_known)
            person_like |= standing
        if any(j is not None for j in predicted) or (whole & person_like).any():
            whole = whole & person_like
        else:
            # nobody yet, nothing person-like: the largest person-sized components, as the
            # single-person segmenter's first choice (one with any number of people)
            max_new = 1 if max_new is None or max_new >= self.people.max_new else max_new
        owner = self._owners(scene.comps, scene.z, scene.too_big, whole, movers, predicted, max_new)
        labels = self._label_pixels(scene.comps, scene.z, owner, predicted)
        labels = self._clean(labels, scene)
        union = labels > 0
        if (union & scene.valid).any():
            seg._person_z = float(np.median(scene.z[union & scene.valid]))
        if seg.background.learning:
            seg._learn(scene.z, scene.thr, union, _kernels.lut_labels(scene.comps.labels, whole))
        seg.last_mask = union if union.any() else None
        return labels

    def split(self, foreground: np.ndarray, depth_mm: np.ndarray, predicted=(), max_new: int | None = None,
              partial: bool = False) -> np.ndarray:
        """Split a given foreground mask into people (steps 2-4; no background, floor or cleaning).

        Parameters
        ----------
        foreground : ndarray (H, W) bool, every person's pixels
        depth_mm : ndarray (H, W) uint16
        predicted, max_new : as :meth:`__call__`
        partial : bool
            Any unclaimed piece of ``PeopleConfig.partial_area_m2`` or more is a new person, not
            only a whole person's shape: for a known number of people (``max_new`` then bounds
            them), where someone entering at the edge or seen past a nearer person is found
            sooner; with any number of people, limbs cut off would become false people.

        Returns
        -------
        labels : ndarray (H, W) uint8, as :meth:`__call__` (pixels without depth are 0)
        """
        seg = self.single
        cfg = seg.config
        labels = np.zeros(self.shape, np.uint8)
        cand = np.asarray(foreground, bool) & (np.asarray(depth_mm) > 0)
        rows, cols = np.flatnonzero(cand.any(axis=1)), np.flatnonzero(cand.any(axis=0))
        if not len(rows):
            return labels
        # the foreground's bounding box: the person covers a small part of the image
        r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
        cand = cand[r0:r1, c0:c1]
        z = np.asarray(depth_mm)[r0:r1, c0:c1].astype(np.float32) * np.float32(1e-3)
        rays = seg._rays[r0:r1, c0:c1]
        comps = label_components(cand, z, rays, np.array([0.0, -1.0, 0.0]), 0.0, seg._area_per_z2,
                                 jump_base_m=cfg.jump_base_m, jump_per_m=cfg.jump_per_m, jump_per_m2=cfg.jump_per_m2)
        too_big = oversized(comps.stats, cfg.shape, False)
        too_big[0] = True
        whole = plausible(comps.stats, cfg.shape, False)
        owner = self._owners(comps, z, too_big, whole, np.zeros(comps.n + 1, bool), predicted, max_new, grow=False,
                             origin=(r0, c0), partial=partial)
        labels[r0:r1, c0:c1] = self._label_pixels(comps, z, owner, predicted, rays)
        return labels

    # -- steps ---------------------------------------------------------------------------------
    def _owners(self, comps, z, too_big, whole, movers, predicted, max_new, grow: bool = True,
                origin: tuple[int, int] = (0, 0), partial: bool = False) -> np.ndarray:
        """Each component's person: (n + 1,) int64, -1 none, -2 contested (split by pixel), else
        the slot (predictions first, then the new people).  ``grow``: add the pieces touching a
        person at its depth (with a background: a given foreground needs no growing); ``origin``
        (row, column) of ``comps.labels``'s first pixel in the image."""
        seg = self.single
        cfg = seg.config
        pc = self.people
        n = comps.n
        stats = comps.stats
        centroids = stats[:, [CX, CY, CZ]]
        votes = np.zeros((len(predicted), n + 1), np.int64)
        near = np.full((len(predicted), n + 1), np.inf)
        for k, joints in enumerate(predicted):
            if joints is None:
                continue
            j = np.asarray(joints, np.float64)
            j = j[np.isfinite(j).all(axis=1) & (j[:, 2] > 0)]
            if not len(j):
                continue
            uv = project(j, self.intrinsics) - np.array([origin[1], origin[0]], np.float64)
            radius = int(np.ceil(cfg.joint_radius_m * self.intrinsics.fx / max(float(j[:, 2].mean()), 0.3)))
            votes[k] = _kernels.component_votes(comps.labels, z, np.ascontiguousarray(uv, np.float64),
                                                np.ascontiguousarray(j[:, 2]), n, max(radius, 1), cfg.joint_max_dz_m)
            near[k] = np.linalg.norm(centroids[:, None, :] - j[None, :, :], axis=2).min(axis=1)
        votes[:, too_big] = 0
        owner = np.full(n + 1, -1, np.int64)
        if len(predicted):
            order = np.sort(votes, axis=0)
            best, second = order[-1], order[-2] if len(predicted) > 1 else np.zeros(n + 1, np.int64)
            owner[best > 0] = np.argmax(votes, axis=0)[best > 0]
            # several bodies on one component (people touching at one depth): split pixel by pixel;
            # a stray joint or two of another body on a component leave it to the majority
            contested = (second >= pc.contest_votes) & (second >= pc.contest_ratio * best)
            owner[contested] = -2
            # pieces near a body's joints that no joint lies on (a hand cut off by a depth step)
            loose = (owner == -1) & ~too_big
            if grow:
                loose &= stats[:, AREA] < pc.small_area_m2
            nearest = np.argmin(near, axis=0)
            close = near[nearest, np.arange(n + 1)] < cfg.attach_m
            owner[loose & close] = nearest[loose & close]
            if grow:
                for k in range(len(predicted)):
                    if (owner == k).any():
                        grown = seg._grow(comps, np.flatnonzero(owner == k), too_big)
                        owner[grown[owner[grown] == -1]] = k
        owner[0] = -1
        # new people: unclaimed person-sized components, movers first, the largest first
        limit = pc.max_new if max_new is None else max_new
        new = whole.copy()
        if partial:
            # a person entering at the image's edge or seen past someone in front is not a whole
            # person's shape
            new |= ~too_big & (stats[:, AREA] >= pc.partial_area_m2)
            new[0] = False
        free = np.flatnonzero(new & (owner == -1))
        if limit > 0 and len(free):
            order = free[np.lexsort((-stats[free, AREA], ~movers[free]))]
            slot = len(predicted)
            for c in order[:limit]:
                if owner[c] != -1:
                    continue  # grown into by an earlier new person
                grown = seg._grow(comps, np.array([c]), too_big) if grow else self._beside(comps, c, too_big)
                grown = grown[owner[grown] == -1]
                owner[grown] = slot
                slot += 1
        return owner

    def _beside(self, comps, c: int, too_big: np.ndarray) -> np.ndarray:
        """Component ``c`` and the pieces beside it: within ``attach_m`` of its pixel box (at its
        depth) and of its mean depth (a new person's arm or legs cut off by someone in front)."""
        cfg = self.single.config
        st = comps.stats
        z = max(float(st[c, CZ]), 0.3)
        m = cfg.attach_m * self.intrinsics.fx / z
        near = ((st[:, RMAX] >= st[c, RMIN] - m) & (st[:, RMIN] <= st[c, RMAX] + m)
                & (st[:, CMAX] >= st[c, CMIN] - m) & (st[:, CMIN] <= st[c, CMAX] + m)
                & (np.abs(st[:, CZ] - z) < cfg.attach_m) & ~too_big)
        near[0] = False
        near[c] = True
        return np.flatnonzero(near)

    def _label_pixels(self, comps, z, owner, predicted, rays=None) -> np.ndarray:
        """The label image of the components' owners; the contested components split pixel by
        pixel to the nearest of the predicted bodies (``rays``: the pixels' rays, default the image's)."""
        lut = np.where(owner >= 0, owner + 1, 0).astype(np.uint8)
        labels = _kernels.lut_labels(comps.labels, lut)
        contested = np.flatnonzero(owner == -2)
        if not len(contested):
            return labels
        is_contested = np.zeros(comps.n + 1, bool)
        is_contested[contested] = True
        rows, cols = np.nonzero(_kernels.lut_labels(comps.labels, is_contested))
        rays = self.single._rays if rays is None else rays
        pts = (rays[rows, cols] * z[rows, cols, None]).astype(np.float64)
        bodies = [k for k, j in enumerate(predicted) if j is not None]
        joints = np.stack([np.asarray(predicted[k], np.float64) for k in bodies])
        a = np.ascontiguousarray(joints[:, BONES[:, 0]])
        b = np.ascontiguousarray(joints[:, BONES[:, 1]])
        nearest = _kernels.nearest_body(np.ascontiguousarray(pts), a, b, BONE_RADII_M)
        labels[rows, cols] = np.asarray(bodies, np.uint8)[nearest] + 1
        return labels

    def _clean(self, labels: np.ndarray, scene) -> np.ndarray:
        """Each person's mask cleaned as the single-person segmenter's; a pixel added by the
        cleaning goes to the first person that claims it."""
        seg = self.single
        cfg = seg.config
        # the cleaning adds pixels at most this far (4-neighbour steps, then the fill's window)
        # from the person's: it runs on the person's box grown by that, the same as on the image
        reach = cfg.edge_rounds + (seg._pixels_at_person(cfg.foot_reach_m) if cfg.foot_reach_m > 0 else 0)
        margin = reach + cfg.fill_rounds + 2
        h, w = labels.shape
        out = labels.copy()
        for k in np.unique(labels[labels > 0]):
            mine = labels == k
            x, y, bw, bh = cv2.boundingRect(mine.view(np.uint8))
            box = (slice(max(y - margin, 0), min(y + bh + margin, h)), slice(max(x - margin, 0), min(x + bw + margin, w)))
            m = seg._clean(mine[box], np.ascontiguousarray(scene.z[box]), scene.valid[box], scene.edge[box], scene.candidate[box],
                           scene.band[box], scene.weak[box])
            sub = out[box]
            sub[m & (sub == 0)] = k
        return out
