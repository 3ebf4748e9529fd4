"""The body-part detector at run time: classify a subsample of the person's pixels, vote, mean shift."""

from __future__ import annotations

import time
from typing import Literal

import numpy as np

from ..camera import Intrinsics
from ..errors import InputError
from ..joints import JOINT_NAMES
from . import _kernels, labels
from .features import probe_image
from .facing import Facing, anchor_pixels, is_facing_model, oriented_detections, pool_facing
from .forest import forest_leaves, pack_nodes, part_probs
from .model import DetectorModel
from .parts import part_modes
from .votes import cast_votes, pack_votes, vote_modes


class Detector:
    """Per-frame joint proposals from one depth image (Shotton et al. 2011, Girshick et al. 2011).

    Parameters
    ----------
    model : DetectorModel, e.g. ``load_model(None)`` for the shipped one
    intrinsics : Intrinsics of the depth images
    target_pixels : int, at most about this many foreground pixels are classified per frame, at
        least about half as many (a regular grid, its strides chosen per frame)
    max_modes : int, proposals per joint at most
    min_weight : float, votes of smaller leaf weight are not cast
    max_votes, n_seeds, iterations : int, the mean shift's effort per joint (see
        :func:`.votes.vote_modes`)
    method : "votes" (Girshick et al.'s offset votes, the default: measured better, and it places
        hidden joints) or "parts" (Shotton et al.'s part densities, :mod:`.parts`; needs the
        parts of :mod:`.labels`)
    facing : DetectorModel or None, a facing model (:mod:`.facing`): its estimate of the frame is
        kept in :attr:`facing`, and the detections' left and right are exchanged where they
        point against a confident one (``facing_confidence``)
    facing_confidence : float, the estimate's confidence from which it orients the detections

    Attributes
    ----------
    timings : dict, seconds of the last call per stage: ``trees`` (probe image, sampling,
        features and forest), ``votes``, ``mean_shift``, ``facing``
    facing : Facing or None, the facing estimate of the last call (None without a facing model)
    swapped : bool, whether the last call's detections had their left and right exchanged
    """

    def __init__(self, model: DetectorModel, intrinsics: Intrinsics, target_pixels: int = 1000, max_modes: int = 2,
                 min_weight: float = 0.0, method: Literal["votes", "parts"] = "votes", max_votes: int = 150,
                 n_seeds: int = 3, iterations: int = 4, facing: DetectorModel | None = None,
                 facing_confidence: float = 0.0):  # fmt: skip
        if tuple(model.joint_names) != JOINT_NAMES:
            raise InputError("detector model", f"joints {model.joint_names}, expected {JOINT_NAMES}")
        self.model = model
        self.intrinsics = Intrinsics(*(float(v) for v in intrinsics))
        self.target_pixels = int(target_pixels)
        self.max_modes = int(max_modes)
        self.min_weight = float(min_weight)
        if method not in ("votes", "parts"):
            raise InputError("method", f"'{method}', expected votes or parts")
        if method == "parts" and tuple(model.part_names) != labels.PART_NAMES:
            raise InputError("detector model", "parts other than those of rangetrack.detector.labels, expected "
                             "them for method parts")  # fmt: skip
        self.method = method
        self._shift = dict(max_votes=int(max_votes), n_seeds=int(n_seeds), iterations=int(iterations))
        self._scale = self.intrinsics.fx / model.fx_ref
        self._nodes = pack_nodes(model.forest)
        self._votes = pack_votes(model.forest)
        if facing is not None and not is_facing_model(facing):
            raise InputError("facing model", "parts other than rangetrack.detector.facing.CLASS_NAMES, expected a "
                             "facing model (train-detector --facing)")  # fmt: skip
        if facing is not None and (facing.fx_ref, facing.background) != (model.fx_ref, model.background):
            raise InputError("facing model", f"fx_ref {facing.fx_ref} and background {facing.background}, expected "
                             f"the detector's ({model.fx_ref}, {model.background})")  # fmt: skip
        self.facing_model = facing
        self._facing_nodes = None if facing is None else pack_nodes(facing.forest)
        self.facing_confidence = float(facing_confidence)
        self.facing: Facing | None = None
        self.swapped = False
        self.timings: dict = {}

    def _sample(self, depth_mm, mask) -> tuple[np.ndarray, np.ndarray, int]:
        """The probe image, the sampled pixels and the pixels each stands for (grid cell size)."""
        if depth_mm.ndim != 2 or mask.shape != depth_mm.shape:
            raise InputError("depth_mm", f"shape {depth_mm.shape} and mask {mask.shape}, expected the same (H, W)")
        img = probe_image(depth_mm, mask, self.model.background)
        # room for a shape aligned with the grid, which holds more than n / (rows x columns)
        out = np.empty((self.target_pixels + depth_mm.shape[0] + depth_mm.shape[1], 2), dtype=np.int32)
        k, sr, sc = _kernels.grid_sample(img, np.float32(self.model.background), self.target_pixels, out)
        return img, out[:k], sr * sc

    def classify(self, depth_mm: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Part distributions of the sampled foreground pixels.

        Parameters
        ----------
        depth_mm : ndarray (H, W) uint16, millimetres, 0 = no reading
        mask : ndarray (H, W) bool, the person

        Returns
        -------
        pixels : ndarray (N, 2) int32, (row, column) of the classified pixels
        probs : ndarray (N, P) float32, distribution over :attr:`DetectorModel.part_names`
        """
        img, pixels, _ = self._sample(np.asarray(depth_mm), np.asarray(mask))
        leaves = forest_leaves(self.model.forest, img, pixels, self._scale, self.model.background, self._nodes)
        return pixels, part_probs(self.model.forest, leaves)

    def detect(self, depth_mm: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Joint proposals of one frame.

        Parameters
        ----------
        depth_mm : ndarray (H, W) uint16, millimetres, 0 = no reading
        mask : ndarray (H, W) bool, the person

        Returns
        -------
        detections : ndarray (n, 5) float64, rows (joint index, x, y, z, confidence in (0, 1)),
            camera frame, metres; up to ``max_modes`` rows per joint, joint by joint, each joint's
            most confident first, in the format of :meth:`rangetrack.tracker.Tracker.step`'s ``detections``
        """
        t0 = time.perf_counter()
        img, pixels, cell = self._sample(np.asarray(depth_mm), np.asarray(mask))
        m = self.model
        leaves = forest_leaves(m.forest, img, pixels, self._scale, m.background, self._nodes)
        t1 = time.perf_counter()
        k = self.intrinsics
        z = img[pixels[:, 0], pixels[:, 1]].astype(np.float64)
        points = np.empty((len(pixels), 3))
        points[:, 0] = (pixels[:, 1] - k.cx) * z / k.fx
        points[:, 1] = (pixels[:, 0] - k.cy) * z / k.fy
        points[:, 2] = z
        area = (cell / (k.fx * k.fy)) * z * z
        if self.method == "parts":
            probs = part_probs(m.forest, leaves)
            t2 = time.perf_counter()
            out = part_modes(points, area, probs, labels.ADJACENT, m.bandwidth, self.max_modes, **self._shift)
        else:
            xyz, w, start = cast_votes(m.forest, points, area, leaves, len(m.joint_names), self.min_weight, self._votes)
            t2 = time.perf_counter()
            out = vote_modes(xyz, w, start, m.bandwidth, self.max_modes, **self._shift)
        out[:, 4] = out[:, 4] / (out[:, 4] + m.confidence_scale)
        t3 = time.perf_counter()
        self.timings = {"trees": t1 - t0, "votes": t2 - t1, "mean_shift": t3 - t2}
        self.swapped = False
        if self.facing_model is not None:
            self.facing = self._facing(img, pixels, points, area)
            if len(out):
                out, self.swapped = oriented_detections(out, self.facing, self.facing_confidence)
            self.timings["facing"] = time.perf_counter() - t3
        return out

    def _facing(self, img: np.ndarray, pixels: np.ndarray, points: np.ndarray, area: np.ndarray) -> Facing:
        """The facing estimate from the sampled pixels' anchors (:func:`.facing.anchor_pixels`)."""
        f = self.facing_model
        z = img[pixels[:, 0], pixels[:, 1]] if len(pixels) else np.ones(0, np.float32)
        px = anchor_pixels(pixels, z, self.intrinsics.fx)
        leaves = forest_leaves(f.forest, img, px, self._scale, f.background, self._facing_nodes)
        probs = part_probs(f.forest, leaves)
        centre = points.mean(axis=0) if len(points) else np.array([0.0, 0.0, 1.0])
        return pool_facing(probs, np.ones(len(px)), centre)

    def estimate_facing(self, depth_mm: np.ndarray, mask: np.ndarray) -> Facing:
        """The facing estimate of one frame alone (needs a facing model)."""
        if self.facing_model is None:
            raise InputError("facing model", "none given, expected Detector(..., facing=load_model(path))")
        img, pixels, cell = self._sample(np.asarray(depth_mm), np.asarray(mask))
        k = self.intrinsics
        z = img[pixels[:, 0], pixels[:, 1]].astype(np.float64)
        points = np.stack([(pixels[:, 1] - k.cx) * z / k.fx, (pixels[:, 0] - k.cy) * z / k.fy, z], axis=1)
        return self._facing(img, pixels, points, (cell / (k.fx * k.fy)) * z * z)
