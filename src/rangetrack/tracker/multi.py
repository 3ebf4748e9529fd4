"""Several people at once: one tracker state per person, segmentation into people, stable ids."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Iterator

import cv2
import numpy as np

from ..camera import Intrinsics, backproject, project
from ..io import Sequence, Track
from ..joints import JOINT_INDEX as JI
from ..joints import JOINT_INFERRED, JOINT_NOT_TRACKED, N_JOINTS
from ..segmentation.people import PeopleSegmenter, body_distance_m
from .config import TrackerConfig
from .identity import (BodySignature, IdentityConfig, MotionModel, best_match, silhouette_height_m,
                       silhouette_width_m)
from .optimiser import FrameFit, Optimiser
from .preprocess import preprocess
from .tracker import Tracker

#: Another person's pixel occludes this one when nearer than this person's torso by this (metres).
OCCLUDER_MARGIN_M = 0.2
#: Once a person's id is decided, its body signature is measured every this many frames (a
#: median over hundreds of frames needs no more, and each costs a median of the pixels' depths).
SIGNATURE_EVERY = 5
#: A fit whose head is this far (metres) below both feet is refused (:meth:`MultiTracker._inverted`) ...
INVERTED_M = 0.3
#: ... and after this many such frames in a row the person is acquired afresh.
INVERTED_FRAMES = 10
#: A person with fewer pixels than this fraction of the most it showed lately, and someone
#: nearer, is carried by its motion rather than fitted to the few in sight ...
HIDDEN_FRACTION = 0.3
#: ... that most fading by this factor a frame (to half in about 4.6 s at 30 fps: a person
#: walking away shows fewer pixels).
FULL_PX_DECAY = 0.995
#: A frame counts for the velocity unless someone nearer hides the person (as ``_behind``'s)
#: below this fraction of the most pixels it showed lately.
RELIABLE_FRACTION = 0.6
#: The predicted joints' box, grown by this (metres), where the one in front must cover them.
BOX_MARGIN_M = 0.25
#: A person partly hidden when acquired (someone nearer overlapping it, ``CUT_FRACTION``) whose visible part has grown to this
#: many times the pixels it was acquired from (or last tried at) is tried afresh: a fresh
#: acquisition on the frame, kept only when it explains the frame's points better than the
#: carried track (:meth:`MultiTracker._reacquired`).
REACQUIRE_GROWTH = 1.5
#: ... and whose hips' centre lies within this (metres) of the carried track's.
REACQUIRE_SHIFT_M = 0.5
#: Partly hidden when acquired: the nearer people's pixels within the silhouette's box grown by
#: this (pixels) are at least this fraction of the person's pixels (:meth:`MultiTracker._cut_by`);
#: a person entering at the image's edge is not (its silhouette's growth is :meth:`MultiTracker._measure`'s).
CUT_MARGIN_PX = 3
CUT_FRACTION = 0.1
#: A tracked person whose pixels swell to this many times the median of those fitted in its last
#: ``SWELL_FRAMES`` frames, nobody nearer cutting it then and away from the image's sides, has
#: been joined by something else (the
#: uncertain wall behind a person who stood still, bridged by far-range noise): its pixels farther than
#: ``SWELL_BODY_M`` from its predicted body (bones less their radii) are left out of its fit
#: (:meth:`MultiTracker._trimmed`).
SWELL_FACTOR = 1.6
SWELL_FRAMES = 5
SWELL_BODY_M = 0.15


@dataclass(frozen=True)
class PersonPose:
    """One person's estimate for one frame.

    Attributes
    ----------
    id : int, the person's id (stable through occlusions and re-entries; provisional for the
        first ``IdentityConfig.confirm_frames`` frames of a new person, see :mod:`.identity`)
    joints : ndarray (15, 3) float64, canonical joints, camera frame, metres
    scale : float, the body scale h
    lost : bool, hidden: no pixels of the person this frame, the pose is the prediction (NaN
        when the predicted hips are out of the view)
    proposal : int, the winning proposal (:class:`.tracker.Pose`); 0 when lost
    objective : float, G of the winning proposal; NaN when lost
    joint_state : ndarray (15,) uint8 or None, each joint's state (2 tracked, 1 inferred, 0 not
        tracked; :mod:`.joint_state`): a joint behind someone nearer has no support and is
        inferred; every joint of a hidden person's prediction is inferred (not tracked where NaN)
    joint_confidence : ndarray (15,) float32 or None, each joint's confidence in 0-1 (0 when hidden)
    """

    id: int
    joints: np.ndarray
    scale: float
    lost: bool
    proposal: int = 0
    objective: float = float("nan")
    joint_state: np.ndarray | None = None
    joint_confidence: np.ndarray | None = None


class _Person:
    """A tracked person's state."""

    def __init__(self, pid: int, tracker: Tracker, fps: float, identity: IdentityConfig, frame: int):
        self.id = pid
        self.tracker = tracker
        self.motion = MotionModel(fps, identity)
        self.signature = BodySignature()
        self.first_frame = frame
        self.seen = 0  # visible frames
        self.hidden = 0  # frames since last seen
        self.status = "active"  # active, hidden, gone (out of sight too long), merged (found to be another)
        self.confirmed = False
        self.acquired_height = float("nan")  # silhouette height (metres) when the tracker acquired it
        self.last_seen = frame  # the last frame with pixels of the person
        self.last_model: np.ndarray | None = None  # the last visible frame's model joints (J, 3)
        self.inverted = 0  # frames in a row whose fit was refused as upside down
        self.full_px = 0.0  # the most pixels in sight lately (FULL_PX_DECAY)
        self.prior: _Person | None = None  # found again by position: who it was taken for (MultiTracker._found_again)
        self.trial_px = 0.0  # pixels at the last (re-)acquisition or re-acquisition trial; 0: not partly hidden then
        self.recent_px: list[int] = []  # pixels fitted in the last visible frames (after MultiTracker._trimmed)
        self.was_cut = False  # someone nearer cut the last visible frame's silhouette (MultiTracker._cut_by)
        self.at_side = False  # the last visible frame's silhouette touched the image's left or right side


class MultiTracker:
    """Track several people: segmentation into people, one :class:`Tracker` per person, ids.

    Parameters
    ----------
    config : TrackerConfig, every person's tracker's
    intrinsics : Intrinsics
    image_shape : (H, W)
    fps : float, frame rate (for the prediction of hidden people)
    max_people : int or None, at most this many people at once (None: ``auto``, any number)
    identity : IdentityConfig or None
    background : ndarray (K, H, W) uint16 or None, frames of the empty scene for the segmentation

    Examples
    --------
    >>> mt = MultiTracker(TrackerConfig.preset("full"), seq.intrinsics, (seq.height, seq.width), max_people=2)  # doctest: +SKIP
    >>> for poses in mt.iterate(seq):                                                                             # doctest: +SKIP
    ...     print([(p.id, p.joints[0]) for p in poses])
    """

    def __init__(self, config: TrackerConfig, intrinsics: Intrinsics, image_shape: tuple[int, int], fps: float = 30.0,
                 max_people: int | None = None, identity: IdentityConfig | None = None,
                 background: np.ndarray | None = None):
        self.config = config
        self.intrinsics = Intrinsics(*intrinsics)
        self.shape = (int(image_shape[0]), int(image_shape[1]))
        self.fps = float(fps)
        self.max_people = max_people
        self.identity = identity or IdentityConfig()
        self.segmenter = PeopleSegmenter(self.intrinsics, self.shape, background)
        self.people: list[_Person] = []
        self._next_id = 0
        self._frame = 0
        self._empty = np.zeros(self.shape, bool)
        self._given: dict[int, _Person] = {}  # the people of given per-person masks, by id
        self._single_segmenter = None  # (max_people 1 without a mask: the single-person segmenter)
        self._single_last: np.ndarray | None = None
        self._judge: Optimiser | None = None  # scores re-acquisition trials (_reacquired)
        self._reacquisitions = 0  # re-acquisition trials kept
        self._trims = 0  # frames of a person's swollen pixels trimmed to its body (_trimmed)
        # per frame: (person, joints, scale, proposal, objective, lost, model joints, joint state, confidence)
        self.records: list[list[tuple]] = []

    # ------------------------------------------------------------------ the frame
    def _live(self) -> list[_Person]:
        return [p for p in self.people if p.status in ("active", "hidden")]

    def _predicted(self, p: _Person) -> np.ndarray | None:
        return p.motion.predict(self._frame - p.last_seen, self._up())

    def step(self, depth_mm: np.ndarray, foreground: np.ndarray | None = None, one_person: bool = False,
             people_mask: np.ndarray | None = None, person_ids=None) -> list[PersonPose]:
        """Track one frame.

        Parameters
        ----------
        depth_mm : ndarray (H, W) uint16, millimetres, 0 = no measurement
        foreground : ndarray (H, W) bool or None
            A foreground mask that may hold several people (a sequence's ``mask``), split into
            people here; None: segmented from the depth
            (:class:`~rangetrack.segmentation.people.PeopleSegmenter`).
        one_person : bool
            The foreground is one person's mask: it is not split, and its one person (id 0) is
            exactly the single-person tracker, lost frames included (what ``max_people`` 1 does
            with a sequence's ``mask``, :meth:`iterate`).
        people_mask : ndarray (H, W) uint8 or None
            Per-person masks (0 = no person, k + 1 = person k): not split, each label is one
            person, the same person whenever it is seen (its id ``person_ids[k]``, default k).
            Takes the place of ``foreground``.
        person_ids : sequence of int or None, the ids of ``people_mask``'s labels

        Returns
        -------
        list of PersonPose, one per person in view or hidden (predicted), ordered by id
        """
        depth_mm = np.ascontiguousarray(depth_mm, dtype=np.uint16)
        if one_person and people_mask is None:
            return self._step_one(depth_mm, foreground)
        live = self._live()
        if people_mask is not None:
            labels, slots, counts = self._given_people(np.asarray(people_mask), person_ids, live)
            return self._track_slots(depth_mm, labels, slots, counts, carry=False)
        predicted = [self._predicted(p) for p in live]
        n_active = sum(p.status == "active" for p in live)
        if self.max_people is None:
            max_new = self.segmenter.people.max_new
        else:
            max_new = max(0, self.max_people - n_active)
        if foreground is None:
            labels = self.segmenter(depth_mm, predicted, max_new)
        else:
            labels = self.segmenter.split(np.asarray(foreground) != 0, depth_mm, predicted, max_new,
                                          partial=self.max_people is not None)
        # (OpenCV's histogram: a tenth of NumPy's bincount)
        hist = cv2.calcHist([np.ascontiguousarray(labels, np.uint8)], [0], None, [256], [0, 256]).ravel()
        n_labels = int(np.flatnonzero(hist)[-1]) if hist.any() else 0
        counts = hist[:max(n_labels, len(live)) + 1].astype(np.int64)
        slots: list[_Person | None] = list(live) + [None] * max(0, n_labels - len(live))
        for k, p in enumerate(live):
            if p.status == "hidden" and counts[k + 1] > 0:
                slots[k] = self._found_again(p, fresh=False)  # claimed at its prediction: checked if long away
        # the people without pixels this frame (hidden, or lost by the segmentation just now)
        unseen = [p for k, p in enumerate(live) if counts[k + 1] == 0 and p.motion.last_joints is not None]
        for k in range(len(live), n_labels):
            p = self._new_person(labels == k + 1, depth_mm, unseen)
            for q in (p, p.prior):
                if q is not None and q in unseen:
                    unseen.remove(q)
                    slots[slots.index(q)] = None  # a hidden person found again away from its prediction
            slots[k] = p
        return self._track_slots(depth_mm, labels, slots, counts)

    def _given_people(self, people_mask: np.ndarray, person_ids, live: list) -> tuple[np.ndarray, list]:
        """Per-person masks' labels as the slots of :meth:`_track_slots`: each label is one person
        (created when first seen, found again whenever its label is seen again, whatever the
        prediction says), at most ``max_people`` of them active at once (the lowest labels).

        Returns (labels (H, W) uint8, k + 1 = ``slots[k]``; slots, the live people first; each
        label's pixel count (len(slots) + 1,))."""
        people_mask = np.ascontiguousarray(people_mask, dtype=np.uint8)
        # (OpenCV's histogram and look-up table: a tenth of NumPy's bincount and fancy indexing)
        counts = cv2.calcHist([people_mask], [0], None, [256], [0, 256]).ravel()
        slots: list[_Person | None] = list(live)
        lut = np.zeros(256, np.uint8)
        n_active = 0
        for label in np.flatnonzero(counts[1:]) + 1:
            if self.max_people is not None and n_active >= self.max_people:
                break
            key = int(person_ids[label - 1]) if person_ids is not None else int(label - 1)
            p = self._given.get(key)
            if p is None:
                p = _Person(key, Tracker(self.config, self.intrinsics), self.fps, self.identity, self._frame)
                p.confirmed = True  # (the mask says who it is: no body signature needed)
                self._given[key] = p
                self.people.append(p)
            elif p.status == "gone":
                p.status, p.hidden = "hidden", 0
                p.motion = MotionModel(self.fps, self.identity)  # (its old velocity says nothing now)
            if p not in slots:
                slots.append(p)
            lut[label] = slots.index(p) + 1
            n_active += 1
        slot_counts = np.zeros(len(slots) + 1, np.int64)
        np.add.at(slot_counts, lut[:len(counts)], counts.astype(np.int64))
        return cv2.LUT(people_mask, lut), slots, slot_counts

    def _track_slots(self, depth_mm: np.ndarray, labels: np.ndarray, slots: list,
                     counts: np.ndarray | None = None, carry: bool = True) -> list[PersonPose]:
        """Each slot's person tracked on its pixels (``labels == k + 1``), hidden without any;
        ``carry``: a person mostly hidden behind someone nearer is carried by its motion
        (:meth:`_behind`; not with per-person masks, whose few pixels are surely the person's:
        fitted to them, the walker behind of ``passing_behind_n2`` stays within 0.5 m, carried it
        drifts out (MOTA 0.989 against 0.946), while from the depth alone carrying it gives 1.000
        against 0.897)."""
        if counts is None:
            counts = np.bincount(labels.ravel(), minlength=len(slots) + 1)
        present = [k for k in range(len(slots)) if slots[k] is not None and counts[k + 1] > 0]
        z_mm = {k: self._depth_mm(slots[k], labels, k, depth_mm) for k in present} if len(present) > 1 else {}
        records = []
        for k, p in enumerate(slots):
            if p is None or p.status not in ("active", "hidden"):
                continue
            if k in present:
                # only someone nearer can hide part of this person (None: exactly no occluder)
                nearer = any(z_mm[j] < z_mm[k] for j in present if j != k)
                occluder = self._occluder(labels, k, depth_mm, z_mm[k]) if nearer else None
                if carry and occluder is not None and self._behind(p, counts[k + 1], occluder):
                    # mostly hidden behind someone nearer: the few pixels in sight would drag
                    # the whole body into them; carried by its own motion until it comes out
                    self._carry(p, records, refit=False)
                    continue
                mask = labels == k + 1
                n_px = int(counts[k + 1])
                if (carry and not p.tracker._lost and len(p.recent_px) == SWELL_FRAMES and not p.was_cut
                        and n_px > SWELL_FACTOR * sorted(p.recent_px)[SWELL_FRAMES // 2] and self._inside(mask)):
                    mask, n_px = self._trimmed(p, mask, depth_mm)
                    trimmed = True
                else:
                    trimmed = False
                acquiring = p.tracker._lost
                pose = p.tracker.step(depth_mm, mask, occluder=occluder)
                if (not pose.lost and not acquiring and p.last_model is not None and p.motion.last_joints is not None
                        and self._inverted(pose.joints)):
                    # turned upside down (the head below the feet): a partly hidden person's fit
                    # gone wrong, the part in sight fitted by the body the other way up; the
                    # person is carried by their own motion instead, and acquired afresh if it
                    # lasts (no one stands on their head)
                    p.inverted += 1
                    self._carry(p, records)
                    continue
                p.inverted = 0
                if not pose.lost and acquiring:
                    # acquired with someone nearer: maybe from the part in sight, tried again as it grows
                    p.trial_px = float(n_px) if self._cut_by(mask, occluder, n_px) else 0.0
                elif (not pose.lost and p.trial_px > 0 and n_px >= REACQUIRE_GROWTH * p.trial_px):
                    pose = self._reacquired(p, pose, depth_mm, mask, occluder)
                    p.trial_px = float(n_px)
                if not pose.lost:
                    # the most pixels the person showed lately (a slowly fading maximum)
                    p.full_px = max(p.full_px * FULL_PX_DECAY, float(n_px))
                    if not trimmed:  # (the reference stays the person's own while it is swollen)
                        p.recent_px = (p.recent_px + [n_px])[-SWELL_FRAMES:]
                    p.was_cut = self._cut_by(mask, occluder, n_px)
                    p.at_side = not self._inside(mask)
                    p.status, p.hidden, p.last_seen = "active", 0, self._frame
                    p.seen += 1
                    # (the velocity from the frames it is well in sight: a fit to part of the
                    # body lags as it goes behind someone)
                    p.motion.add(pose.joints, reliable=occluder is None
                                 or not self._behind(p, n_px, occluder, RELIABLE_FRACTION))
                    self._measure(p, mask, depth_mm, acquiring, occluder)
                    p.last_model = pose.model_joints
                    state, confidence = pose.joint_state, pose.joint_confidence
                    if occluder is not None and state is not None:
                        state, confidence = self._behind_occluder(pose.joints, state, confidence, occluder, depth_mm)
                    records.append((p, pose.joints, pose.scale, pose.proposal, pose.objective, False, pose.model_joints,
                                    state, confidence))
                    continue
            self._hide(p, records)
        self._confirm()
        self.records.append(records)
        self._frame += 1
        return [PersonPose(p.id, j, s, lost, m, g, st, cf)
                for p, j, s, m, g, lost, _, st, cf in sorted(records, key=lambda r: r[0].id)]

    def _step_one(self, depth_mm: np.ndarray, mask: np.ndarray | None) -> list[PersonPose]:
        """One person at most (``max_people`` 1): its one person (id 0) is the single-person
        tracker on the mask (None: on the single-person segmenter's), lost frames holding the
        last pose as that tracker does: the track is :func:`~rangetrack.tracker.track_sequence`'s,
        byte for byte."""
        if not self.people:
            self.people.append(_Person(0, Tracker(self.config, self.intrinsics), self.fps, self.identity, self._frame))
            self._next_id = 1
        p = self.people[0]
        if mask is None:
            # no mask: the single-person segmenter, as track_sequence's
            if self._single_segmenter is None:
                from ..segmentation import Segmenter  # noqa: PLC0415

                self._single_segmenter = Segmenter(self.intrinsics, self.shape)
            mask = self._single_segmenter(depth_mm, near_joints=self._single_last)
        pose = p.tracker.step(depth_mm, mask)
        if not pose.lost:
            self._single_last = pose.joints
        if not pose.lost:
            p.status, p.hidden, p.last_seen = "active", 0, self._frame
            p.seen += 1
            p.motion.add(pose.joints)
        self.records.append([(p, pose.joints, pose.scale, pose.proposal, pose.objective, pose.lost, pose.model_joints,
                              pose.joint_state, pose.joint_confidence)])
        self._frame += 1
        return [PersonPose(0, pose.joints, pose.scale, pose.lost, pose.proposal, pose.objective, pose.joint_state,
                           pose.joint_confidence)]

    def _measure(self, p: _Person, mask: np.ndarray, depth_mm: np.ndarray, acquired: bool,
                 occluder: np.ndarray | None) -> None:
        """The body signature's frame, and a fresh acquisition when the whole silhouette turns out
        much taller than the one the tracker was acquired from (a person walking in at the edge,
        or from behind another).  A silhouette whose top or bottom someone nearer may hide is not
        measured."""
        if p.confirmed and not acquired and p.seen % SIGNATURE_EVERY:
            return
        d = depth_mm[mask]
        d = d[d > 0]
        # the measured depth, not the pose's: a poor fit must not change the person's height
        height = silhouette_height_m(mask, float(np.median(d)) * 1e-3, self.intrinsics.fy) if len(d) else float("nan")
        if acquired:
            p.acquired_height = height
        if not np.isfinite(height):
            return
        if occluder is not None:
            # someone nearer just above the silhouette's top or below its bottom may cut its height
            x, y, w, h = cv2.boundingRect(mask.view(np.uint8))
            m = 3  # pixels
            cols = slice(max(x - m, 0), x + w + m)
            if occluder[max(y - m, 0):y + m + 1, cols].any() or occluder[max(y + h - 1 - m, 0):y + h + m, cols].any():
                return
        p.signature.add(height, silhouette_width_m(mask, depth_mm, self.intrinsics.fx),
                        self.identity.cut_height_fraction)
        if not (height < self.identity.reacquire_growth * p.acquired_height):
            p.tracker = Tracker(self.config, self.intrinsics)
            p.acquired_height = height

    def _inside(self, mask: np.ndarray) -> bool:
        """Whether a silhouette is away from the image's left and right sides (a person walking in
        there grows fast)."""
        m = CUT_MARGIN_PX + 1  # (two strips: a tenth of cv2.boundingRect's time on the image)
        return not (mask[:, :m].any() or mask[:, -m:].any())

    def _trimmed(self, p: _Person, mask: np.ndarray, depth_mm: np.ndarray) -> tuple[np.ndarray, int]:
        """A person's pixels that swelled (``SWELL_FACTOR``) kept within ``SWELL_BODY_M`` of its
        predicted body (the distance of each pixel's 3-D point to the nearest bone less its
        radius, :func:`~rangetrack.segmentation.people.body_distance_m`); the mask as it is when
        there is no prediction or nothing would be left.  Returns (mask, its pixel count)."""
        joints = p.motion.predict(self._frame - p.last_seen, self._up())
        rows, cols = np.nonzero(mask & (depth_mm > 0))
        if joints is None or not np.isfinite(joints).all() or not len(rows):
            return mask, int(np.count_nonzero(mask))
        pts = backproject(cols, rows, depth_mm[rows, cols].astype(np.float64) * 1e-3, self.intrinsics)
        near = body_distance_m(pts, joints) < SWELL_BODY_M
        if not near.any():
            return mask, int(np.count_nonzero(mask))
        out = np.zeros_like(mask)
        out[rows[near], cols[near]] = True
        self._trims += 1
        return out, int(near.sum())

    @staticmethod
    def _cut_by(mask: np.ndarray, occluder: np.ndarray | None, n_px: int) -> bool:
        """Whether someone nearer overlaps the person's silhouette's box (grown by
        ``CUT_MARGIN_PX``) with at least ``CUT_FRACTION`` of the person's pixel count: the person
        is seen in part, the rest possibly behind them."""
        if occluder is None:
            return False
        x, y, w, h = cv2.boundingRect(mask.view(np.uint8))
        m = CUT_MARGIN_PX
        box = occluder[max(y - m, 0):y + h + m, max(x - m, 0):x + w + m]
        return int(np.count_nonzero(box)) >= CUT_FRACTION * n_px

    def _behind_occluder(self, joints: np.ndarray, state: np.ndarray, confidence: np.ndarray, occluder: np.ndarray,
                         depth_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The joint states of a person someone is nearer than: a joint (15, 3) that projects onto
        the nearer person's pixels (``occluder``), measured nearer than the joint by
        ``OCCLUDER_MARGIN_M``, is hidden behind them: inferred, confidence 0 (the tracker's own
        states count support on the person's pixels only, which a fit drags near a hidden joint)."""
        k = self.intrinsics
        z = joints[:, 2]
        ok = np.isfinite(joints).all(axis=1) & (z > 0.1)
        at = joints.copy()
        at[:, 2] = np.where(ok, z, 1.0)  # (the rows not ok are left out below)
        u, v = np.floor(project(at, k) + 0.5).T
        h, w = self.shape
        ok &= (u >= 0) & (u < w) & (v >= 0) & (v < h)
        if not ok.any():
            return state, confidence
        ui, vi = u[ok].astype(np.intp), v[ok].astype(np.intp)
        d = depth_mm[vi, ui].astype(np.float64)
        hidden = np.zeros(len(joints), bool)
        hidden[ok] = occluder[vi, ui] & (d > 0) & (d < (z[ok] - OCCLUDER_MARGIN_M) * 1000.0)
        if not hidden.any():
            return state, confidence
        state, confidence = state.copy(), confidence.copy()
        state[hidden] = JOINT_INFERRED
        confidence[hidden] = 0.0
        return state, confidence

    def _reacquired(self, p: _Person, pose, depth_mm: np.ndarray, mask: np.ndarray, occluder: np.ndarray | None):
        """A person acquired partly hidden whose visible part has grown (``REACQUIRE_GROWTH``): a
        fresh acquisition on this frame is proposed, and kept (the person's tracker from here) only
        when it is the right way up, its hips within ``REACQUIRE_SHIFT_M`` of the carried track's
        (the same person, better fitted, not the wall behind) and its data energy on the frame's points (the model's
        distances to them, the motion prior left out) is lower than the carried track's;
        otherwise the carried track goes on. Returns the frame's pose."""
        fresh = Tracker(self.config, self.intrinsics)
        cand = fresh.step(depth_mm, mask, occluder=occluder)
        if cand.lost or self._inverted(cand.joints):
            return pose
        hips = [JI["left_hip"], JI["right_hip"]]
        if np.linalg.norm(cand.joints[hips].mean(axis=0) - pose.joints[hips].mean(axis=0)) > REACQUIRE_SHIFT_M:
            return pose  # (a better pose of the person, not another place: the wall behind, a neighbour)
        c = self.config
        pp = c.preprocess
        fd = preprocess(depth_mm, mask, self.intrinsics, c.max_points, pp.silhouette_max_width, c.silhouette,
                        pp.dt_factor, pp.dt_margin, occluder)
        if self._judge is None:
            self._judge = Optimiser(fresh.body, c, self.intrinsics)
        geometry = fresh._shape.geometry
        e_old = FrameFit(self._judge, fd, geometry).energy(pose.model_joints, pose.model_joints, pose.scale)
        e_new = FrameFit(self._judge, fd, geometry).energy(cand.model_joints, cand.model_joints, cand.scale)
        if not e_new < e_old:
            return pose
        p.tracker = fresh
        self._reacquisitions += 1
        return cand

    def _up(self) -> np.ndarray:
        """(3,) the world's up in the camera frame: the floor's normal when the segmentation knows
        the floor, else the camera's -y (a level camera)."""
        floor = self.segmenter.single.floor
        return np.asarray(floor.normal, np.float64) if floor is not None else np.array([0.0, -1.0, 0.0])

    def _inverted(self, joints: np.ndarray) -> bool:
        """Whether ``joints`` (15, 3) stand on their head: the head lower than both feet by
        ``INVERTED_M``."""
        h = joints @ self._up()
        feet = min(h[JI["left_foot"]], h[JI["right_foot"]])
        return bool(h[JI["head"]] < feet - INVERTED_M)

    def _behind(self, p: _Person, n_px: int, occluder: np.ndarray, fraction: float = HIDDEN_FRACTION) -> bool:
        """Whether a tracked person shows under ``fraction`` of the most pixels it showed lately
        because someone nearer hides the rest: the occluder covers at least half the missing
        pixels within the box of its predicted joints (grown by ``BOX_MARGIN_M``).  A person
        leaving the image at its edge, or turning side-on, has no such cover."""
        if p.tracker._lost or p.last_model is None or p.full_px <= 0 or n_px >= fraction * p.full_px:
            return False
        joints = p.motion.predict(self._frame - p.last_seen, self._up())
        if joints is None:
            return False  # (no motion since it was found again)
        z = joints[:, 2]
        if not (np.isfinite(joints).all() and (z > 0.1).all()):
            return False
        k = self.intrinsics
        u, v = project(joints, k).T
        m = BOX_MARGIN_M * k.fx / float(z.mean())
        h, w = self.shape
        r0, r1 = int(max(v.min() - m, 0)), int(min(v.max() + m + 1, h))
        c0, c1 = int(max(u.min() - m, 0)), int(min(u.max() + m + 1, w))
        if r0 >= r1 or c0 >= c1:
            return False
        cover = int(np.count_nonzero(occluder[r0:r1, c0:c1]))
        return cover >= 0.5 * (p.full_px - n_px)

    def _carry(self, p: _Person, records: list, refit: bool = True) -> None:
        """A person in sight but not fitted (upside down, :meth:`_inverted`, or mostly hidden
        behind someone nearer): the pose of its last good frame moved by its motion, every
        joint inferred; the tracker goes on from it, or (``refit``, upside down) is acquired
        afresh after ``INVERTED_FRAMES`` such frames."""
        frames = self._frame - p.last_seen
        joints = p.motion.predict(frames, self._up())
        model = p.last_model + (joints[0] - p.motion.last_joints[0])
        if refit and p.inverted >= INVERTED_FRAMES:
            p.tracker = Tracker(self.config, self.intrinsics)
            p.inverted = 0
        else:
            p.tracker._x = model.copy()
        state = np.full(N_JOINTS, JOINT_INFERRED, np.uint8)
        records.append((p, joints, p.tracker._scale or float("nan"), 0, float("nan"), True, model, state,
                        np.zeros(N_JOINTS, np.float32)))

    def _hide(self, p: _Person, records: list) -> None:
        """A person without pixels this frame: hidden (predicted), or gone after ``hidden_max_s``."""
        if p.status == "active":
            p.tracker.step(np.zeros(self.shape, np.uint16), self._empty)  # the tracker re-acquires when seen again
        p.status = "hidden"
        p.hidden += 1
        if p.hidden > self.identity.hidden_max_s * self.fps or p.motion.last_joints is None:
            p.status = "gone"
            return
        joints = p.motion.predict(self._frame - p.last_seen, self._up())
        model = p.last_model + (joints[0] - p.motion.last_joints[0])  # (the prediction is a shift)
        if p.at_side or not self._in_view(joints):
            # out of the view (gone at the image's side, or predicted outside it): no pose
            joints, model = np.full_like(joints, np.nan), np.full_like(model, np.nan)
        # the prediction is inferred throughout (not tracked where there is none), confidence 0
        known = np.isfinite(joints).all(axis=1)
        state = np.where(known, JOINT_INFERRED, JOINT_NOT_TRACKED).astype(np.uint8)
        records.append((p, joints, p.tracker._scale or float("nan"), 0, float("nan"), True, model, state,
                        np.zeros(N_JOINTS, np.float32)))

    def _in_view(self, joints: np.ndarray) -> bool:
        """Whether the hips' centre of ``joints`` (15, 3) projects into the image."""
        c = np.nanmean(joints[[JI["left_hip"], JI["right_hip"]]], axis=0)
        if not np.isfinite(c).all() or c[2] <= 0:
            return False
        u, v = project(c, self.intrinsics)
        return 0 <= u < self.shape[1] and 0 <= v < self.shape[0]

    @staticmethod
    def _depth_mm(p: _Person, labels: np.ndarray, k: int, depth_mm: np.ndarray) -> float:
        """A person's (slot ``k``'s) depth, millimetres: its last pose's mean joint depth, else
        its pixels' median."""
        last = p.motion.last_joints
        if last is not None and np.isfinite(last[:, 2]).all():
            return float(last[:, 2].mean()) * 1000.0
        d = depth_mm[labels == k + 1]
        d = d[d > 0]
        return float(np.median(d)) if len(d) else 0.0

    @staticmethod
    def _occluder(labels: np.ndarray, k: int, depth_mm: np.ndarray, z_mm: float) -> np.ndarray:
        """Pixels of the other people nearer than this person (at ``z_mm``) by ``OCCLUDER_MARGIN_M``."""
        limit = z_mm - OCCLUDER_MARGIN_M * 1000.0  # depth_mm < limit: at most ceil(limit) - 1 (integers)
        top = int(np.ceil(limit)) - 1
        if top < 1:
            return np.zeros(labels.shape, bool)
        near = cv2.inRange(depth_mm, 1, min(top, 65535)).view(bool)  # (one pass, a fifth of NumPy's two)
        return near & (labels != 0) & (labels != k + 1)

    def _new_person(self, mask: np.ndarray, depth_mm: np.ndarray, hidden: list) -> _Person:
        """A person the segmentation found without a prediction: a hidden one reappearing (near its
        predicted position, or the only one it can be when ``max_people`` are known); with
        ``max_people`` people seen already, the absent one seen last (hidden or gone: a person
        coming back, whatever the body signature says); else a new person.
        ``hidden``: the hidden people without pixels this frame."""
        rows, cols = np.nonzero(mask & (depth_mm > 0))
        if len(rows) and hidden:
            z = depth_mm[rows, cols].astype(np.float64) * 1e-3
            centre = np.median(backproject(cols, rows, z, self.intrinsics), axis=0)
            dist = [np.linalg.norm(self._predicted(p).mean(axis=0) - centre) for p in hidden]
            i = int(np.argmin(dist))
            at_limit = self.max_people is not None and len(self._live()) >= self.max_people
            if dist[i] < self.identity.reappear_m or at_limit:
                return self._found_again(hidden[i], fresh=False)
        if self.max_people is not None and len({q.id for q in self.people if q.status != "merged"}) >= self.max_people:
            # everyone there is has been seen: this is one of the absent, the one seen last
            absent = [q for q in self.people if q.status == "gone" or q in hidden]
            if absent:
                return self._found_again(max(absent, key=lambda q: q.last_seen), fresh=True)
        p = _Person(self._next_id, Tracker(self.config, self.intrinsics), self.fps, self.identity, self._frame)
        self._next_id += 1
        self.people.append(p)
        return p

    def _found_again(self, q: _Person, fresh: bool) -> _Person:
        """An absent person ``q`` taken to be back (by position, or as the one seen last when
        ``max_people`` are known; ``fresh``: its motion and tracker start anew).  After
        ``verify_hidden_frames`` or more out of sight, with a body signature to check against,
        the frames from here are a new part (a :class:`_Person` of its own, under ``q``'s id)
        whose signature :meth:`_confirm` checks against ``q``'s: people who came back in each
        other's places get each other's ids."""
        if self._frame - q.last_seen < self.identity.verify_hidden_frames or not len(q.signature):
            if fresh:
                q.motion = MotionModel(self.fps, self.identity)  # (its old velocity says nothing now)
                q.tracker = Tracker(self.config, self.intrinsics)
                q.status, q.hidden = "hidden", 0
            return q
        part = _Person(q.id, Tracker(self.config, self.intrinsics), self.fps, self.identity, self._frame)
        part.prior = q
        q.status = "merged"
        self.people.append(part)
        return part

    def _confirm(self) -> None:
        """New people seen ``confirm_frames`` frames: the id of an absent person whose body
        matches; people found again by position (:meth:`_found_again`): the id their body says."""
        tol = (self.identity.shape_tolerance, self.identity.width_tolerance)
        for p in self.people:
            if (p.confirmed or p.status != "active" or p.seen < self.identity.confirm_frames
                    or len(p.signature) < self.identity.min_signature_frames):
                continue
            absent = [q for q in self.people if q is not p and q.status in ("hidden", "gone")
                      and len(q.signature) >= self.identity.min_signature_frames]
            if p.prior is not None:
                self._verify(p, absent, tol)
                continue
            match = best_match(p.signature, absent, tol)
            # the signature firms up as the person is seen: no match yet is final only later
            p.confirmed = match is not None or p.seen >= self.identity.confirm_frames + self.identity.decide_frames
            if match is not None:
                p.id = match.id
                p.signature.merge(match.signature)
                match.status = "merged"

    def _verify(self, p: _Person, absent: list, tol: tuple[float, float]) -> None:
        """A person found again by position (``p.prior``: who it was taken for): kept when its
        signature since matches the prior's; given the id of an absent person, or exchanged with
        another person found again, whose signature matches where the prior's does not."""
        own = p.signature.distance(p.prior.signature, tol)
        others = [o for o in self.people if o is not p and o.prior is not None and not o.confirmed
                  and o.status == "active"]  # fmt: skip
        cands = [(q, None) for q in absent] + [(o.prior, o) for o in others]
        best = best_match(p.signature, cands, tol, key=lambda c: c[0].signature)
        if own > 1.0 and best is not None and p.signature.distance(best[0].signature, tol) < own:
            q, holder = best
            if holder is None:
                # an absent person's: the prior is absent again (remembered by its signature)
                p.prior.status = "gone"
                q.status = "merged"
                p.id, p.prior = q.id, q
            else:
                # the two came back in each other's places
                p.id, holder.id = holder.id, p.id
                p.prior, holder.prior = holder.prior, p.prior
        elif own > 1.0 and p.seen < self.identity.confirm_frames + self.identity.decide_frames:
            return  # (the signature firms up as the person is seen)
        p.confirmed = True
        p.signature.merge(p.prior.signature)

    # ------------------------------------------------------------------ sequences
    def iterate(self, sequence: Sequence, progress: bool = False) -> Iterator[list[PersonPose]]:
        """Track a sequence frame by frame: yields each frame's list of :class:`PersonPose`.

        ``max_people`` 1 is the single-person tracker (on the frames' ``mask``, else on the
        single-person segmenter's), byte for byte.  Otherwise the frames' ``people_mask`` gives
        each person's pixels (not split, the ids the sequence's ``person_ids``); a ``mask`` is a
        foreground that may hold several people, split into them here; without either, the
        people are segmented from the depth.
        """
        from tqdm import tqdm  # noqa: PLC0415 - only for the progress bar

        frames = tqdm(sequence, total=len(sequence), desc=f"track {sequence.name}", unit="frame", file=sys.stderr,
                      disable=not progress, leave=False)
        ids = getattr(sequence, "person_ids", None)
        for frame in frames:
            pm = getattr(frame, "people_mask", None)
            if self.max_people == 1:
                yield self._step_one(frame.depth_mm, frame.mask)  # the single-person tracker
            elif pm is not None:
                yield self.step(frame.depth_mm, people_mask=pm, person_ids=ids)
            else:
                yield self.step(frame.depth_mm, frame.mask)

    def track(self) -> Track:
        """The track of the frames so far: one person's is a single-person track; several add the
        per-person arrays (:func:`people_track`)."""
        return people_track(self.records)


def people_track(records: list[list[tuple]]) -> Track:
    """Stack the per-frame records of :class:`MultiTracker` into a track.

    Columns are the final ids in order of first appearance; the first person's also fill the
    single-person arrays (``model_joints``, ``joint_state`` and ``joint_confidence`` too).  A
    person's joints are NaN where it is not tracked (before it is seen, once gone, while its
    prediction is out of the view) and its objective NaN where it is lost (hidden: the joints
    are the prediction, every joint inferred).  With one person only, the single-person track
    (no per-person arrays).
    """
    ids: list[int] = []
    for frame in records:
        for p, *_ in frame:
            if p.id not in ids:
                ids.append(p.id)
    t, n = len(records), max(len(ids), 1)
    col = {pid: i for i, pid in enumerate(ids)}
    joints = np.full((t, n, N_JOINTS, 3), np.nan)
    scale = np.full((t, n), np.nan)
    proposal = np.zeros((t, n), np.int16)
    objective = np.full((t, n), np.nan)
    state = np.full((t, n, N_JOINTS), JOINT_NOT_TRACKED, np.uint8)
    confidence = np.full((t, n, N_JOINTS), np.nan, np.float32)
    states = all(r[7] is not None for frame in records for r in frame)
    n_model = next((len(r[6]) for frame in records for r in frame if r[6] is not None), N_JOINTS)
    model0 = np.full((t, n_model, 3), np.nan)  # the first person's, for the single-person keys
    for f, frame in enumerate(records):
        for p, j, s, m, g, lost, mj, st, cf in frame:
            c = col[p.id]
            joints[f, c], scale[f, c], proposal[f, c], objective[f, c] = j, s, m, g
            if states:
                state[f, c], confidence[f, c] = st, cf
            if c == 0 and mj is not None:
                model0[f] = mj
    if not states:
        state = confidence = None
    track = Track.from_frames(joints[:, 0], scale[:, 0], proposal[:, 0], objective[:, 0], model_joints=model0,
                              joint_state=None if state is None else state[:, 0],
                              joint_confidence=None if state is None else confidence[:, 0])
    if len(ids) > 1:
        track.person_ids = np.asarray(ids, np.int32)
        track.people_joints = joints
        track.people_scale = scale
        track.people_objective = objective
        if state is not None:
            track.people_joint_state = state
            track.people_joint_confidence = confidence
    return track


def track_people(sequence: Sequence, config: TrackerConfig, max_people: int | None, progress: bool = False,
                 poses: list | None = None, identity: IdentityConfig | None = None) -> Track:
    """Track every person of a sequence (:class:`MultiTracker`).

    Parameters
    ----------
    sequence : Sequence
    config : TrackerConfig
    max_people : int or None (``auto``)
    progress : bool, show a progress bar on stderr
    poses : list, optional, receives each frame's list of :class:`PersonPose`
    identity : IdentityConfig or None

    Returns
    -------
    Track (see :func:`people_track`)
    """
    mt = MultiTracker(config, sequence.intrinsics, (sequence.height, sequence.width), sequence.fps or 30.0,
                      max_people, identity)
    for frame_poses in mt.iterate(sequence, progress):
        if poses is not None:
            poses.append(frame_poses)
    return mt.track()
