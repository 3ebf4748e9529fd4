"""The ITOP data set (Haque et al. 2016): ``ITOP_<view>_<split>_depth_map.h5`` and ``..._labels.h5``.

* depth file: ``data`` (N, 240, 320) float, metres, 0 = no measurement.
* labels file (optional, found by replacing ``depth_map`` with ``labels`` in the name):
  ``real_world_coordinates`` (N, 15, 3) metres, ``is_valid`` (N,), and, when present,
  ``segmentation`` (N, 240, 320) int, body-part label per pixel, -1 = not the person (used as
  the mask).

ITOP's pixel-to-world relation is ``x = (u - 160) z 0.0035``, ``y = (120 - v) z 0.0035``: x
right, y *up*. In our y-down camera frame that is a pinhole with ``fx = fy = 1/0.0035``,
``cx = 160``, ``cy = 120``, and the joints' y negated.

Non-finite depth pixels become 0 (no measurement); their running count is kept in
``nonfinite_pixels`` and a warning is logged once per sequence. Invalid frames (``is_valid`` 0)
get NaN joints, so evaluation leaves them out.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Iterator

import numpy as np

from ..camera import Intrinsics
from ..errors import InputError
from ..joints import JOINT_INDEX, N_JOINTS
from ._depth import depth_mm_from_m
from .atomic import atomic_path
from .sequence import Frame, Sequence

log = logging.getLogger(__name__)

PIXEL_SCALE = 0.0035
INTRINSICS = Intrinsics(1.0 / PIXEL_SCALE, 1.0 / PIXEL_SCALE, 160.0, 120.0)
ITOP_FPS = 30.0

#: ITOP's joint order (index in the labels file), as public ITOP readers list it; "R"/"L" taken
#: as the subject's own right and left.
ITOP_JOINTS: tuple[str, ...] = (
    "head", "neck", "right_shoulder", "left_shoulder", "right_elbow", "left_elbow",
    "right_hand", "left_hand", "torso", "right_hip", "left_hip", "right_knee", "left_knee",
    "right_foot", "left_foot",
)  # fmt: skip
#: canonical index -> ITOP index
CANONICAL_FROM_ITOP = np.array([ITOP_JOINTS.index(n) for n in JOINT_INDEX])


def _h5py():
    import h5py  # a core dependency; imported here so the package imports fast

    return h5py


def labels_path_for(depth_path: str | os.PathLike) -> Path:
    """The labels file beside an ITOP depth file (``..._depth_map.h5`` -> ``..._labels.h5``)."""
    p = Path(depth_path)
    return p.with_name(p.name.replace("depth_map", "labels"))


class ItopSequence(Sequence):
    """An ITOP depth file (and its labels file, if beside it), read one frame at a time.

    Parameters
    ----------
    path : the ``*_depth_map.h5`` file
    labels : the labels file; default :func:`labels_path_for`, used when it exists
    """

    intrinsics = INTRINSICS
    fps = ITOP_FPS

    def __init__(self, path: str | os.PathLike, labels: str | os.PathLike | None = None):
        h5py = _h5py()
        self.path = os.fspath(path)
        self.name = Path(self.path).stem.replace("_depth_map", "")
        self.nonfinite_pixels = 0
        self._warned = False
        self._depth = self._open(self.path, h5py)
        if "data" not in self._depth:
            raise InputError(self.path, "missing dataset 'data', expected an ITOP depth file with (N, 240, 320) depth in metres")
        data = self._depth["data"]
        if data.ndim != 3 or data.dtype.kind != "f":
            raise InputError(self.path, f"data has shape {data.shape} dtype {data.dtype}, expected (N, H, W) float metres")
        self._n, self.height, self.width = (int(s) for s in data.shape)
        if (self.width, self.height) != (320, 240):
            # ITOP's pixel relation is for 320x240; a 4:3 resize of it keeps the same camera
            if self.width * 3 != self.height * 4:
                raise InputError(self.path, f"data has {self.width}x{self.height} frames, expected 320x240 (ITOP's "
                                 "camera) or a 4:3 resize of it")
            self.intrinsics = INTRINSICS.scaled(self.width / 320.0)

        self._labels = None
        label_path = labels_path_for(self.path) if labels is None else Path(labels)
        if labels is not None or (label_path != Path(self.path) and label_path.is_file()):
            self.labels_path = os.fspath(label_path)
            self._labels = self._open(self.labels_path, h5py)
            self._check_labels()

    @staticmethod
    def _open(path, h5py):
        if not os.path.isfile(path):
            raise InputError(path, "file not found")
        try:
            return h5py.File(path, "r")
        except OSError as exc:
            raise InputError(path, f"is not a readable HDF5 file: {exc}") from None

    def _check_labels(self) -> None:
        lab, src, n = self._labels, self.labels_path, self._n
        for key in ("real_world_coordinates", "is_valid"):
            if key not in lab:
                raise InputError(src, f"missing dataset '{key}'")
        if lab["real_world_coordinates"].shape != (n, N_JOINTS, 3):
            raise InputError(
                src, f"real_world_coordinates has shape {lab['real_world_coordinates'].shape}, expected ({n}, 15, 3)"
            )
        if lab["is_valid"].shape != (n,):
            raise InputError(src, f"is_valid has shape {lab['is_valid'].shape}, expected ({n},)")
        if "segmentation" in lab and lab["segmentation"].shape != (n, self.height, self.width):
            raise InputError(
                src, f"segmentation has shape {lab['segmentation'].shape}, expected ({n}, {self.height}, {self.width})"
            )

    has_joints = property(lambda self: self._labels is not None)
    has_mask = property(lambda self: self._labels is not None and "segmentation" in self._labels)

    def __len__(self) -> int:
        return self._n

    def _frame_joints(self, t: int) -> np.ndarray:
        if not self._labels["is_valid"][t]:
            return np.full((N_JOINTS, 3), np.nan)
        j = np.asarray(self._labels["real_world_coordinates"][t], dtype=np.float64)[CANONICAL_FROM_ITOP]
        j[:, 1] *= -1.0  # ITOP's y is up, ours down
        return j

    def __iter__(self) -> Iterator[Frame]:
        data = self._depth["data"]
        for t in range(self._n):
            depth, bad = depth_mm_from_m(data[t], self.path, f"data[{t}]")
            if bad:
                self.nonfinite_pixels += bad
                if not self._warned:
                    log.warning("%s: frame %d has %d NaN/inf depth pixels, read as no measurement", self.name, t, bad)
                    self._warned = True
            mask = None
            if self.has_mask:
                mask = np.asarray(self._labels["segmentation"][t]) >= 0
                if mask.all():  # no person's silhouette (see sequence_npz)
                    raise InputError(self.labels_path, f"segmentation[{t}] labels every pixel as the person, expected -1 on the background")
            joints = self._frame_joints(t) if self.has_joints else None
            yield Frame(index=t, depth_mm=depth, mask=mask, joints_gt=joints, timestamp_s=t / self.fps)

    def close(self) -> None:
        """Close the HDF5 files."""
        self._depth.close()
        if self._labels is not None:
            self._labels.close()


def open_itop(path: str | os.PathLike, labels: str | os.PathLike | None = None) -> ItopSequence:
    """Open an ITOP ``*_depth_map.h5`` file (with its labels file when beside it)."""
    return ItopSequence(path, labels)


def write_itop(depth_path, depth_m: np.ndarray, joints_cam=None, is_valid=None, segmentation=None,
               dtype=np.float32) -> None:
    """Write ITOP-layout files from arrays in our conventions (for tests and tools).

    Parameters
    ----------
    depth_path : the ``*_depth_map.h5`` file; labels go to :func:`labels_path_for`
    depth_m : ndarray (N, H, W) float, metres
    joints_cam : ndarray (N, 15, 3) float, canonical order, our y-down camera frame, metres
    is_valid : ndarray (N,) bool, default all valid
    segmentation : ndarray (N, H, W) int, -1 = background
    dtype : float dtype of ``data`` (the published files use float16: about 2 mm steps at 3 m)
    """
    h5py = _h5py()
    n = len(depth_m)
    with atomic_path(depth_path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.create_dataset("data", data=np.asarray(depth_m, dtype=dtype), chunks=(1,) + depth_m.shape[1:])
            f.create_dataset("id", data=np.array([f"{i:05d}".encode() for i in range(n)]))
    if joints_cam is None:
        return
    itop = np.empty((n, N_JOINTS, 3), dtype=np.float32)
    for i, name in enumerate(ITOP_JOINTS):
        itop[:, i] = joints_cam[:, JOINT_INDEX[name]]
    itop[..., 1] *= -1.0
    with atomic_path(labels_path_for(depth_path)) as tmp:
        with h5py.File(tmp, "w") as f:
            f.create_dataset("real_world_coordinates", data=itop)
            f.create_dataset("is_valid", data=np.ones(n, np.uint8) if is_valid is None else np.asarray(is_valid, np.uint8))
            if segmentation is not None:
                f.create_dataset("segmentation", data=np.asarray(segmentation, np.int8))


def accepts(path: str) -> bool:
    """ITOP depth files are HDF5 (``.h5``) files."""
    return path.lower().endswith((".h5", ".hdf5")) and os.path.isfile(path)
