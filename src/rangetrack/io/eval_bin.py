"""The paper's EVAL data set (Ganapathi et al. 2012): ``seq_*.bin`` files of fixed frame records.

Each record is 930,704 bytes, little-endian::

    int32    magic
    int32    frame number
    float32  point image (240, 320, 3), metres, in the data set's own axes
    int32    marker count (<= 32)
    32 x     (char[256] name, float32[3] position)       motion-capture markers
    int32    joint count (<= 32)
    32 x     (int32 id, float32[3] position)              joints

4 + 4 + 240*320*3*4 + 4 + 32*(256+12) + 4 + 32*16 = 930,704.

The point image is converted to depth (z, millimetres) plus pinhole intrinsics fitted to the
valid pixels. The data set's axes are not documented, so the reader finds them from the data:
the channel whose values keep one sign is the depth (its sign makes depth positive), and of
the other two, the one whose ratio to depth correlates with the column is x, the one that
correlates with the row is y, each signed so that it grows with the column / row as OpenCV's
x and y do. Markers and joints get the same mapping.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Iterator, Literal

import numpy as np

from ..camera import Intrinsics
from ..errors import InputError
from ..joints import JOINT_INDEX, N_JOINTS
from ._depth import depth_mm_from_m
from .atomic import atomic_path
from .sequence import Frame, Sequence

log = logging.getLogger(__name__)

HEIGHT, WIDTH = 240, 320
MAX_MARKERS = MAX_JOINTS = 32

RECORD_DTYPE = np.dtype(
    [
        ("magic", "<i4"),
        ("frame", "<i4"),
        ("points", "<f4", (HEIGHT, WIDTH, 3)),
        ("n_markers", "<i4"),
        ("markers", [("name", "S256"), ("pos", "<f4", (3,))], (MAX_MARKERS,)),
        ("n_joints", "<i4"),
        ("joints", [("id", "<i4"), ("pos", "<f4", (3,))], (MAX_JOINTS,)),
    ]
)
RECORD_SIZE = 4 + 4 + HEIGHT * WIDTH * 3 * 4 + 4 + MAX_MARKERS * (256 + 12) + 4 + MAX_JOINTS * 16
assert RECORD_DTYPE.itemsize == RECORD_SIZE == 930_704

#: Joint ids of the records -> canonical joint. ASSUMPTION, not verified against the real data
#: (no public description of the ids was found): OpenNI's ``XnSkeletonJoint`` numbering, whose
#: 15 tracked joints are exactly the canonical set. Pass ``joint_ids=`` to override.
OPENNI_JOINT_IDS: dict[int, str] = {
    1: "head", 2: "neck", 3: "torso",
    6: "left_shoulder", 7: "left_elbow", 9: "left_hand",
    12: "right_shoulder", 13: "right_elbow", 15: "right_hand",
    17: "left_hip", 18: "left_knee", 20: "left_foot",
    21: "right_hip", 22: "right_knee", 24: "right_foot",
}  # fmt: skip

#: Marker names (upper case, subject prefix ``Name:`` removed) -> canonical joint. Several
#: markers of one joint are averaged. Vicon Plug-in Gait names plus the canonical names
#: themselves. Skin markers sit a few centimetres off the joint centres.
MARKER_NAMES: dict[str, str] = {
    **{n.upper(): n for n in JOINT_INDEX},
    "LFHD": "head", "RFHD": "head", "LBHD": "head", "RBHD": "head",
    "C7": "neck", "CLAV": "neck",
    "STRN": "torso", "T10": "torso",
    "LSHO": "left_shoulder", "LELB": "left_elbow", "LWRA": "left_hand", "LWRB": "left_hand",
    "RSHO": "right_shoulder", "RELB": "right_elbow", "RWRA": "right_hand", "RWRB": "right_hand",
    "LASI": "left_hip", "LPSI": "left_hip", "LKNE": "left_knee", "LANK": "left_foot",
    "RASI": "right_hip", "RPSI": "right_hip", "RKNE": "right_knee", "RANK": "right_foot",
}  # fmt: skip

#: Pixels pooled from the first frames for the axis and intrinsics fit.
FIT_FRAMES = 10
#: A pinhole camera reprojects its own point image to a small fraction of a pixel (float32
#: rounding); more than this means the model does not fit, and is logged as a warning.
MAX_GOOD_RESIDUAL_PX = 0.5
MIN_FIT_PIXELS = 50


class AxisFit:
    """The data's axes and the pinhole model fitted to its point image.

    Attributes
    ----------
    cam_from_data : ndarray (3, 3) float64
        Signed permutation: ``points_cam = points_data @ cam_from_data.T``.
    intrinsics : Intrinsics
    residual_px : float
        RMS of the fit's reprojection residual over both axes, pixels.
    correlation : float
        The smaller of |corr(x/z, u)| and |corr(y/z, v)|; 1 for an exact pinhole.
    """

    def __init__(self, cam_from_data, intrinsics, residual_px, correlation):
        self.cam_from_data = cam_from_data
        self.intrinsics = intrinsics
        self.residual_px = residual_px
        self.correlation = correlation

    def describe(self) -> str:
        """``x = -data[1], y = -data[0], z = -data[2]`` style text."""
        parts = []
        for axis, row in zip("xyz", self.cam_from_data):
            k = int(np.flatnonzero(row)[0])
            parts.append(f"{axis} = {'-' if row[k] < 0 else ''}data[{k}]")
        return ", ".join(parts)


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    sa, sb = a.std(), b.std()
    if sa == 0 or sb == 0:
        return 0.0
    return float(np.mean((a - a.mean()) * (b - b.mean())) / (sa * sb))


def fit_axes(points: np.ndarray, u: np.ndarray, v: np.ndarray, source: str = "points") -> AxisFit:
    """Find which data channel is x, y, z (with signs) and fit the pinhole intrinsics.

    Parameters
    ----------
    points : ndarray (N, 3) float64, valid points in the data's axes (any unit)
    u, v : ndarray (N,) float64, their pixel column and row
    source : named in errors

    Returns
    -------
    AxisFit
    """
    if len(points) < MIN_FIT_PIXELS or np.ptp(u) == 0 or np.ptp(v) == 0:
        raise InputError(
            source, f"has {len(points)} valid points in its first frames, expected at least "
            f"{MIN_FIT_PIXELS} spread over rows and columns to fit the camera"
        )
    best = None
    for d in range(3):
        sign_z = 1.0 if np.median(points[:, d]) > 0 else -1.0
        z = sign_z * points[:, d]
        # depth keeps one sign over the whole image; a lateral axis changes sign at the centre
        if np.mean(z > 0) < 0.99:
            continue
        a, b = [i for i in range(3) if i != d]
        ra, rb = points[:, a] / z, points[:, b] / z
        straight = min(abs(_corr(ra, u)), abs(_corr(rb, v)))
        swapped = min(abs(_corr(rb, u)), abs(_corr(ra, v)))
        ix, iy, score = (a, b, straight) if straight >= swapped else (b, a, swapped)
        if best is None or score > best[0]:
            best = (score, d, sign_z, ix, iy)
    if best is None:
        raise InputError(source, "point image has no channel of one sign, expected one that is depth")
    score, d, sign_z, ix, iy = best
    z = sign_z * points[:, d]
    m = np.zeros((3, 3))
    m[2, d] = sign_z
    fit = []
    for row, (i, pix) in enumerate(((ix, u), (iy, v))):
        r = points[:, i] / z
        sign = 1.0 if _corr(r, pix) >= 0 else -1.0
        m[row, i] = sign
        # least squares pix = f * (sign * r) + c
        design = np.stack([sign * r, np.ones_like(r)], axis=1)
        (f, c), *_ = np.linalg.lstsq(design, pix, rcond=None)
        fit.append((f, c, pix - design @ np.array([f, c])))
    (fx, cx, res_u), (fy, cy, res_v) = fit
    residual = float(np.sqrt(np.mean(np.concatenate([res_u, res_v]) ** 2)))
    return AxisFit(m, Intrinsics(float(fx), float(fy), float(cx), float(cy)), residual, float(score))


def _marker_key(raw: bytes) -> str:
    name = raw.split(b"\0", 1)[0].decode("latin-1").strip()
    return name.rsplit(":", 1)[-1].strip().upper()


class EvalSequence(Sequence):
    """One ``seq_*.bin`` file of the EVAL data set, read one record at a time.

    Parameters
    ----------
    path : the ``.bin`` file
    joints_from : ``"auto"`` (joint records where their ids map, else markers), ``"joints"``
        or ``"markers"``: which records give ``Frame.joints_gt``.
    joint_ids : dict int -> canonical name, optional
        Overrides :data:`OPENNI_JOINT_IDS`.
    fps : float
        The recording's frame rate (the paper: approximately 30). Frame times are the records'
        frame numbers, counted from the first record's, over ``fps``.

    Attributes
    ----------
    fit : AxisFit
        The axis mapping and the fitted camera.
    fit_residual_px : float
        RMS reprojection residual of the intrinsics fit, pixels.
    joint_scale : float
        Factor taking the joint/marker positions to metres (1, or 0.001 when they are found to
        be in millimetres by comparison with the point image's depth).
    """

    height = HEIGHT
    width = WIDTH
    has_mask = False

    def __init__(
        self,
        path: str | os.PathLike,
        joints_from: Literal["auto", "joints", "markers"] = "auto",
        joint_ids: dict[int, str] | None = None,
        fps: float = 30.0,
    ):
        self.path = os.fspath(path)
        self.name = Path(self.path).stem
        self.fps = float(fps)
        if joints_from not in ("auto", "joints", "markers"):
            raise ValueError(f"joints_from must be 'auto', 'joints' or 'markers', not {joints_from!r}")
        self.joint_ids = dict(OPENNI_JOINT_IDS if joint_ids is None else joint_ids)
        try:
            size = os.path.getsize(self.path)
        except OSError as exc:
            raise InputError(self.path, f"cannot be read: {exc.strerror or exc}") from None
        if size == 0 or size % RECORD_SIZE:
            raise InputError(
                self.path,
                f"size {size} bytes is not a multiple of the {RECORD_SIZE}-byte EVAL frame record "
                "(truncated or not an EVAL file)",
            )
        self._n = size // RECORD_SIZE
        first = self._records(0, min(self._n, FIT_FRAMES))
        self.magic = int(first[0]["magic"])
        for i, rec in enumerate(first):
            self._check(rec, i)
        self.fit = self._fit(first)
        self.fit_residual_px = self.fit.residual_px
        self.intrinsics = self.fit.intrinsics
        has_ids = any(
            int(j) in self.joint_ids for rec in first for j in rec["joints"]["id"][: rec["n_joints"]]
        )
        has_names = any(
            _marker_key(m) in MARKER_NAMES for rec in first for m in rec["markers"]["name"][: rec["n_markers"]]
        )
        self.joints_from = ("joints" if has_ids else "markers") if joints_from == "auto" else joints_from
        self.has_joints = has_ids if self.joints_from == "joints" else has_names
        self.joint_scale = self._joint_unit(first)
        self._frame0 = int(first[0]["frame"])
        level = logging.WARNING if self.fit_residual_px > MAX_GOOD_RESIDUAL_PX else logging.INFO
        log.log(
            level, "%s: %d frames; axes %s; fitted fx=%.2f fy=%.2f cx=%.2f cy=%.2f, RMS residual %.4f px",
            self.name, self._n, self.fit.describe(), *self.intrinsics, self.fit_residual_px,
        )

    @property
    def reader_info(self) -> dict:
        """What the reader found in the file, for reports (``rangetrack info``-style)."""
        return {
            "axes": self.fit.describe(),
            "fit_residual_px": self.fit_residual_px,
            "fit_correlation": self.fit.correlation,
            "joints_from": self.joints_from,
            "joint_scale": self.joint_scale,
            "magic": self.magic,
        }

    def __len__(self) -> int:
        return self._n

    def _records(self, start: int, stop: int) -> np.ndarray:
        with open(self.path, "rb") as fh:
            fh.seek(start * RECORD_SIZE)
            buf = fh.read((stop - start) * RECORD_SIZE)
        if len(buf) != (stop - start) * RECORD_SIZE:
            raise InputError(self.path, f"ended inside record {start + len(buf) // RECORD_SIZE} (truncated)")
        return np.frombuffer(buf, dtype=RECORD_DTYPE)

    def _check(self, rec, index: int) -> None:
        if int(rec["magic"]) != self.magic:
            raise InputError(
                self.path,
                f"record {index} has magic {int(rec['magic'])}, expected {self.magic} like record 0 "
                "(misaligned or corrupt file)",
            )
        for key, limit in (("n_markers", MAX_MARKERS), ("n_joints", MAX_JOINTS)):
            n = int(rec[key])
            if not 0 <= n <= limit:
                raise InputError(self.path, f"record {index} has {key} = {n}, expected 0..{limit}")

    @staticmethod
    def _valid(points: np.ndarray) -> np.ndarray:
        return np.all(np.isfinite(points), axis=-1) & np.any(points != 0, axis=-1)

    def _fit(self, records) -> AxisFit:
        pts, us, vs = [], [], []
        for rec in records:
            p = rec["points"].astype(np.float64)
            valid = self._valid(p)
            v, u = np.nonzero(valid)
            pts.append(p[v, u])
            us.append(u)
            vs.append(v)
        return fit_axes(np.concatenate(pts), np.concatenate(us).astype(np.float64),
                        np.concatenate(vs).astype(np.float64), self.path)

    def _joint_unit(self, records) -> float:
        """1 if joint/marker positions are in metres like the points, 0.001 if in millimetres."""
        z_pts, z_joints = [], []
        for rec in records:
            p = rec["points"].astype(np.float64)
            z_pts.append(np.abs(p[self._valid(p)] @ self.fit.cam_from_data[2]))
            for key in ("markers", "joints"):
                pos = rec[key]["pos"][: rec["n_markers" if key == "markers" else "n_joints"]].astype(np.float64)
                pos = pos[np.all(np.isfinite(pos), axis=1) & np.any(pos != 0, axis=1)]
                z_joints.append(np.abs(pos @ self.fit.cam_from_data[2]))
        z_pts, z_joints = np.concatenate(z_pts), np.concatenate(z_joints)
        if not len(z_joints):
            return 1.0
        ratio = np.median(z_joints) / np.median(z_pts)
        return 0.001 if ratio > 30 else 1.0

    def _joints(self, rec) -> np.ndarray:
        out = np.full((N_JOINTS, 3), np.nan)
        sums = np.zeros((N_JOINTS, 3))
        counts = np.zeros(N_JOINTS)
        if self.joints_from == "joints":
            items = ((self.joint_ids.get(int(i)), pos) for i, pos in rec["joints"][: rec["n_joints"]])
        else:
            items = ((MARKER_NAMES.get(_marker_key(n)), pos) for n, pos in rec["markers"][: rec["n_markers"]])
        for name, pos in items:
            pos = np.asarray(pos, dtype=np.float64)
            if name is None or not np.all(np.isfinite(pos)) or not np.any(pos):
                continue
            k = JOINT_INDEX[name]
            sums[k] += pos
            counts[k] += 1
        seen = counts > 0
        out[seen] = (sums[seen] / counts[seen, None]) @ self.fit.cam_from_data.T * self.joint_scale
        return out

    def __iter__(self) -> Iterator[Frame]:
        chunk = 16
        for start in range(0, self._n, chunk):
            for k, rec in enumerate(self._records(start, min(self._n, start + chunk))):
                t = start + k
                self._check(rec, t)
                p = rec["points"].astype(np.float64)
                # NaN/inf pixels are invalid and dropped by the where; their product would warn
                with np.errstate(invalid="ignore"):
                    z = np.where(self._valid(p), p @ self.fit.cam_from_data[2], 0.0)
                if z.min() < 0:
                    # a pixel behind the camera breaks the fitted axes: refuse, never flip silently
                    raise InputError(self.path, f"record {t} has points with negative depth under the fitted axes")
                depth, _ = depth_mm_from_m(z, self.path, f"record {t} points")
                joints = self._joints(rec) if self.has_joints else None
                # the record's own frame number keeps the timing right across dropped frames
                stamp = (int(rec["frame"]) - self._frame0) / self.fps
                yield Frame(index=t, depth_mm=depth, mask=None, joints_gt=joints, timestamp_s=stamp)


def open_eval_bin(path: str | os.PathLike, **kwargs) -> EvalSequence:
    """Open an EVAL ``seq_*.bin`` file (see :class:`EvalSequence` for the options)."""
    return EvalSequence(path, **kwargs)


def write_eval_bin(path: str | os.PathLike, points_data: np.ndarray, markers=None, joints=None, magic: int = 1,
                   frame_numbers=None) -> None:
    """Write frame records in the EVAL layout (for tests and tools).

    Parameters
    ----------
    points_data : ndarray (T, 240, 320, 3) float, point image in the file's own axes, metres
    markers : list (per frame) of lists of (name str, (3,) position), optional
    joints : list (per frame) of lists of (id int, (3,) position), optional
    magic : int written in every record
    frame_numbers : (T,) int, default 0..T-1
    """
    t = len(points_data)
    recs = np.zeros(t, dtype=RECORD_DTYPE)
    recs["magic"] = magic
    recs["frame"] = np.arange(t) if frame_numbers is None else frame_numbers
    recs["points"] = points_data
    for i in range(t):
        for key, items in (("markers", markers), ("joints", joints)):
            rows = [] if items is None else items[i]
            recs[f"n_{key}"][i] = len(rows)
            for k, (label, pos) in enumerate(rows):
                recs[key][i, k] = (label.encode() if isinstance(label, str) else label, pos)
    with atomic_path(path) as tmp:
        recs.tofile(tmp)


def accepts(path: str) -> bool:
    """EVAL files are ``.bin`` files (named ``seq_*.bin`` in the data set)."""
    return path.lower().endswith(".bin") and os.path.isfile(path)

