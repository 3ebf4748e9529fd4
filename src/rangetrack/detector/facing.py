"""Which way the person faces: every body pixel votes for the whole body's left-right axis.

The per-pixel part forest has to learn left from right from local appearance; this one answers
one question for the whole person. Each training pixel is labelled with a *facing class* of its
frame: the azimuth of the body's left-right axis ``lat = (left shoulder + left hip) - (right
shoulder + right hip)`` about the image's vertical, relative to the direction to the camera
(:data:`N_YAW` bins of 30 degrees), and whether the body is upright or upside down (the spine,
neck minus mid-hip, pointing up or down in the image). A forest on the depth-difference features
(:mod:`.features`, with long offsets that reach the feet, the face and the buttocks) classifies
the detector's sampled pixels; their class distributions, pooled over the body, are the
estimate (:class:`Facing`): the lateral axis in the camera frame with a confidence, and the
probability that the body is upside down.

A facing model is a :class:`.model.DetectorModel` whose ``part_names`` are :data:`CLASS_NAMES`
(its leaves hold no votes; ``meta["kind"] == "facing"``), written and read by
:func:`.model.save_model` / :func:`.model.load_model`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..joints import JOINT_INDEX as J

#: Bins of the lateral axis' azimuth (30 degrees each).
N_YAW = 12
#: The facing classes: (upright | inverted) x azimuth bin of the left-right axis, relative to the
#: direction to the camera (0: the subject's left points at the camera).
CLASS_NAMES: tuple[str, ...] = tuple(f"{ud}_lat{30 * b:03d}" for ud in ("upright", "inverted") for b in range(N_YAW))
#: Bin centres, radians.
_CENTRES = np.radians(30.0 * np.arange(N_YAW) + 15.0)
#: Pairs exchanged when the detections' left and right are swapped (joint indices).
LR_PAIRS: tuple[tuple[int, int], ...] = tuple(
    (J[f"left_{p}"], J[f"right_{p}"]) for p in ("shoulder", "elbow", "hand", "hip", "knee", "foot"))  # fmt: skip
_SWAP = np.arange(len(J))
for _a, _b in LR_PAIRS:
    _SWAP[_a], _SWAP[_b] = _b, _a


def default_facing_path():
    """The facing model shipped inside the package (``rangetrack/_data/detector/facing.npz``;
    :func:`.model.load_model` refuses it in one line where none is shipped)."""
    import importlib.resources
    from pathlib import Path

    return Path(str(importlib.resources.files("rangetrack") / "_data/detector/facing.npz"))


#: Anchors lie within this distance of the person's centre (metres on the body), at least
#: :data:`MIN_ANCHORS` of them (the nearest).
ANCHOR_RADIUS_M = 0.1
MIN_ANCHORS = 6


def anchor_pixels(pixels: np.ndarray, depth_m: np.ndarray, fx: float, radius_m: float = ANCHOR_RADIUS_M,
                  min_count: int = MIN_ANCHORS) -> np.ndarray:  # fmt: skip
    """The anchors among a person's pixels: those within ``radius_m`` (at the median depth) of
    their mean in the image, or the ``min_count`` nearest to it. A facing forest classifies
    anchors only, so every one of its probes is laid out from about the same place on the body
    (its centre: the feet, the face, the buttocks at fixed reaches), a whole-body classifier
    rather than a per-pixel one.

    Parameters
    ----------
    pixels : ndarray (N, 2) int, (row, column) on the person
    depth_m : ndarray (N,) float, their depths, metres
    fx : float, the image's focal length, pixels

    Returns
    -------
    ndarray (M, 2) int32, M <= N
    """
    pixels = np.asarray(pixels)
    if len(pixels) == 0:
        return np.empty((0, 2), np.int32)
    centre = pixels.mean(axis=0)
    d2 = ((pixels - centre) ** 2).sum(axis=1)
    r = radius_m * fx / max(float(np.median(depth_m)), 0.1)
    near = d2 <= r * r
    if near.sum() < min_count:
        near = np.zeros(len(pixels), bool)
        near[np.argsort(d2)[:min_count]] = True
    return np.ascontiguousarray(pixels[near], dtype=np.int32)


def is_facing_model(model) -> bool:
    """Whether a :class:`.model.DetectorModel` is a facing model (its parts are :data:`CLASS_NAMES`)."""
    return tuple(model.part_names) == CLASS_NAMES


def _azimuth(v: np.ndarray) -> np.ndarray:
    """Angle about the camera's vertical (y) of vectors (..., 3): atan2(x, z), radians."""
    return np.arctan2(v[..., 0], v[..., 2])


def lateral_axis(joints_cam: np.ndarray) -> np.ndarray:
    """The body's left-right axis (..., 3) of joints (..., 15, 3): (left shoulder + left hip) -
    (right shoulder + right hip)."""
    j = np.asarray(joints_cam, dtype=np.float64)
    return j[..., J["left_shoulder"], :] + j[..., J["left_hip"], :] - j[..., J["right_shoulder"], :] - j[..., J["right_hip"], :]


def facing_class(joints_cam: np.ndarray, min_horizontal: float = 0.5, min_vertical: float = 0.34) -> int:
    """The facing class (index into :data:`CLASS_NAMES`) of a frame's true joints, -1 where it is
    ill-defined: the lateral axis within 30 degrees of the image's vertical (a body lying on its
    side: less than ``min_horizontal`` of it horizontal) or the spine within 20 degrees of
    horizontal (lying: neither upright nor upside down, ``min_vertical``).

    Parameters
    ----------
    joints_cam : ndarray (15, 3), camera frame (y down), metres
    """
    j = np.asarray(joints_cam, dtype=np.float64)
    lat = lateral_axis(j)
    up = j[J["neck"]] - 0.5 * (j[J["left_hip"]] + j[J["right_hip"]])
    n_lat, n_up = np.linalg.norm(lat), np.linalg.norm(up)
    if n_lat < 1e-9 or n_up < 1e-9 or np.hypot(lat[0], lat[2]) < min_horizontal * n_lat:
        return -1
    if abs(up[1]) < min_vertical * n_up:
        return -1
    rel = (_azimuth(lat) - _azimuth(-j[J["torso"]])) % (2.0 * np.pi)
    b = int(rel // np.radians(30.0)) % N_YAW
    return b + (N_YAW if up[1] > 0.0 else 0)  # camera y points down: the neck below the hips


class Facing(NamedTuple):
    """A frame's facing estimate.

    Attributes
    ----------
    probs : ndarray (24,) float64, the pooled distribution over :data:`CLASS_NAMES`
    lateral : ndarray (3,) float64, the subject's left-right axis (its left), camera frame, unit,
        in the plane of the camera's x and z axes
    confidence : float in [0, 1], the resultant length of the pooled azimuth distribution (1: all
        the mass in one bin, 0: none preferred)
    inverted : float in [0, 1], the probability that the body is upside down
    view : float, radians, the azimuth (about the camera's y) of the direction from the person to
        the camera, which the classes are relative to
    """

    probs: np.ndarray
    lateral: np.ndarray
    confidence: float
    inverted: float
    view: float

    def agreement(self, lateral_cam: np.ndarray) -> float:
        """The pooled probability that the body's left-right axis lies within 90 degrees of
        ``lateral_cam`` (3,) (camera frame; its x and z count)."""
        p_az = self.probs[:N_YAW] + self.probs[N_YAW:]
        a = float(_azimuth(np.asarray(lateral_cam, np.float64))) - self.view
        return float(p_az[np.cos(_CENTRES - a) > 0.0].sum())


def pool_facing(probs: np.ndarray, weight: np.ndarray, centroid_cam: np.ndarray) -> Facing:
    """The estimate from the classified pixels' class distributions.

    Parameters
    ----------
    probs : ndarray (N, 24) float32, per-pixel distributions over :data:`CLASS_NAMES`
    weight : ndarray (N,) float, each pixel's weight (its surface area)
    centroid_cam : ndarray (3,), the person's centre, camera frame, metres (the direction to the
        camera the classes are relative to)
    """
    w = np.asarray(weight, np.float64)
    p = (np.asarray(probs, np.float64) * w[:, None]).sum(axis=0)
    p = p / max(float(p.sum()), 1e-12)
    p_az = p[:N_YAW] + p[N_YAW:]
    s, c = p_az @ np.sin(_CENTRES), p_az @ np.cos(_CENTRES)
    view = float(_azimuth(-np.asarray(centroid_cam, np.float64)))
    a = np.arctan2(s, c) + view
    lateral = np.array([np.sin(a), 0.0, np.cos(a)])
    return Facing(p, lateral, float(np.hypot(s, c)), float(p[N_YAW:].sum()), view)


def detections_lateral(det: np.ndarray) -> np.ndarray | None:
    """The left-right axis (3,) of detections (n, 5) (each joint's first row: the most confident),
    from the shoulders and hips detected on both sides; None without such a pair."""
    top: dict[int, np.ndarray] = {}
    for row in det:
        top.setdefault(int(row[0]), row[1:4])
    lat = np.zeros(3)
    found = False
    for a, b in ((J["left_shoulder"], J["right_shoulder"]), (J["left_hip"], J["right_hip"])):
        if a in top and b in top:
            lat += top[a] - top[b]
            found = True
    return lat if found else None


def swap_detections(det: np.ndarray) -> np.ndarray:
    """A copy of detections (n, 5) with left and right exchanged (the joint indices of
    :data:`LR_PAIRS`), each joint's rows still together, in joint order."""
    out = det.copy()
    out[:, 0] = _SWAP[det[:, 0].astype(np.int64)]
    order = np.argsort(out[:, 0], kind="stable")
    return out[order]


def oriented_detections(det: np.ndarray, facing: Facing, min_confidence: float) -> tuple[np.ndarray, bool]:
    """Detections (n, 5) with left and right exchanged when their left-right axis (the shoulders'
    and the hips', :func:`detections_lateral`) points against the facing estimate's (a confident
    one: ``facing.confidence >= min_confidence``); the detections and whether they were
    exchanged.  (Orienting the arms by the shoulders and the legs by the hips apart measured
    worse: ``bench_facing.py`` min over the yaw bins 0.47 against 0.55, upside down 0.40 against
    0.51.)"""
    lat = detections_lateral(det)
    if lat is None or facing.confidence < min_confidence:
        return det, False
    if facing.agreement(lat) < 0.5:
        return swap_detections(det), True
    return det, False


@dataclass(frozen=True)
class FacingTrainConfig:
    """How a facing model is trained (:func:`facing_pixel_set`, :func:`fit_facing`).

    Attributes
    ----------
    trees : int, trees of the forest, each fitted on a bootstrap sample of every frame's anchors
    depth : int, maximum tree depth
    min_samples_leaf : int, anchors per leaf at least
    features : int, candidate features (random offset pairs, one pool for every tree)
    max_features : int, features tried at each split
    anchors : int, anchors sampled per frame at most
    kind : "extra" (random thresholds) or "random" (the best thresholds)
    reach_m : float, metres on the body: half of the offsets within this half side, the rest
        within a third of it (from the body's centre: the head, the feet)
    unary_fraction : float, share of features with v = 0
    """

    trees: int = 8
    depth: int = 18
    min_samples_leaf: int = 5
    features: int = 1200
    max_features: int = 60
    anchors: int = 12
    kind: str = "extra"
    reach_m: float = 1.1
    unary_fraction: float = 0.5


def _train_config(cfg: FacingTrainConfig):
    from .train import TrainConfig

    return TrainConfig(trees=1, per_part=cfg.anchors, reach_m=cfg.reach_m, unary_fraction=cfg.unary_fraction,
                       away_weight=1.0, k_votes=1)  # fmt: skip


def facing_frames(frames):
    """Training frames relabelled for the facing model: the anchors (:func:`anchor_pixels` of the
    person's pixels with a reading) carry the frame's :func:`facing_class`, every other pixel
    none (255), and so do all pixels of a frame whose class is ill-defined."""
    from dataclasses import replace

    for fr in frames:
        c = facing_class(fr.joints_cam)
        parts = np.full(fr.parts.shape, 255, np.uint8)
        rows, cols = np.nonzero(fr.mask & (fr.depth_mm > 0))
        if c >= 0 and len(rows):
            px = np.stack([rows, cols], axis=1)
            a = anchor_pixels(px, fr.depth_mm[rows, cols] / 1000.0, fr.intrinsics.fx)
            parts[a[:, 0], a[:, 1]] = c
        yield replace(fr, parts=parts)


def facing_chunk(chunk: int, sizes, seed: int, body: str = "mesh"):
    """:func:`.train.dataset_chunk` relabelled by :func:`facing_frames` (picklable, for workers)."""
    from .train import dataset_chunk

    return facing_frames(dataset_chunk(chunk, sizes, seed, body))


def facing_pixel_set(n_frames: int, seed: int, cfg: FacingTrainConfig = FacingTrainConfig(), workers: int = 2,
                     body: str = "mesh", on_chunk=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """The anchors' features and classes of ``n_frames`` training frames (:func:`.dataset.training_frames`
    of ``body``, seed ``seed``), rendered in chunks of about 250 frames by ``workers`` processes
    (0: in this one); ``on_chunk`` is given each chunk's number of frames.

    Returns
    -------
    pool : ndarray (F, 4) float32, the features' offsets, pixel·metres at the default fx_ref
    features : ndarray (N, F) float32, metres
    labels : ndarray (N,) uint8, facing classes
    """
    import functools
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from .features import random_offsets
    from .train import _chunk_set, _Inline

    tc = _train_config(cfg)
    pool_ss, chunk_ss = np.random.SeedSequence(int(seed)).spawn(2)
    pool = random_offsets(cfg.features, np.random.default_rng(pool_ss), cfg.reach_m, tc.fx_ref, cfg.unary_fraction)
    n_chunks = max(1, round(n_frames / 250))
    sizes = tuple(n_frames // n_chunks + (c < n_frames % n_chunks) for c in range(n_chunks))
    frames = functools.partial(facing_chunk, sizes=sizes, seed=seed, body=body)
    seeds = chunk_ss.spawn(n_chunks)
    # forkserver, not fork: a forked child of a process that ran OpenCV's threads can hang
    ex = (ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("forkserver")) if workers > 0
          else _Inline())  # fmt: skip
    feats, labels = [], []
    with ex:
        futures = [ex.submit(_chunk_set, frames, c, pool, tc, len(CLASS_NAMES), seeds[c]) for c in range(n_chunks)]
        for f in futures:
            data, count = f.result()
            feats.append(data.features)
            labels.append(data.labels)
            if on_chunk:
                on_chunk(count)
    return pool, np.concatenate(feats), np.concatenate(labels)


def fit_facing(pool: np.ndarray, features: np.ndarray, labels: np.ndarray, cfg: FacingTrainConfig = FacingTrainConfig(),
               seed: int = 0, meta: dict | None = None):  # fmt: skip
    """A facing model (:class:`.model.DetectorModel`, ``meta["kind"] == "facing"``) fitted with
    scikit-learn on anchors' ``features`` (N, F) and ``labels`` (N,) of the offsets ``pool`` (F, 4)."""
    import datetime
    from dataclasses import asdict

    from sklearn.ensemble import ExtraTreesClassifier, RandomForestClassifier

    from ..joints import JOINT_NAMES
    from .forest import forest_from_sklearn
    from .model import DetectorModel

    tc = _train_config(cfg)
    cls = {"extra": ExtraTreesClassifier, "random": RandomForestClassifier}[cfg.kind]
    est = cls(n_estimators=cfg.trees, max_depth=cfg.depth, min_samples_leaf=cfg.min_samples_leaf,
              max_features=cfg.max_features, bootstrap=True, random_state=int(seed), n_jobs=1).fit(features, labels)  # fmt: skip
    forest = forest_from_sklearn(est.estimators_, [pool] * cfg.trees, len(CLASS_NAMES), 1)
    info = dict(asdict(cfg), seed=int(seed), anchors_total=int(len(labels)), anchor_radius_m=ANCHOR_RADIUS_M,
                min_anchors=MIN_ANCHORS, date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                **(meta or {}))  # fmt: skip
    info["forest_kind"], info["kind"] = cfg.kind, "facing"
    return DetectorModel(forest=forest, part_names=CLASS_NAMES, joint_names=JOINT_NAMES, fx_ref=tc.fx_ref,
                         background=tc.background, vote_lengths=np.full(len(JOINT_NAMES), tc.vote_length_m),
                         bandwidth=tc.bandwidth, confidence_scale=tc.confidence_scale, meta=info)  # fmt: skip
