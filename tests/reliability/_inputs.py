"""Bad inputs for every reader, built on the spot from one small rendered sequence.

Each builder takes the folder to write into and the good sequence, and returns the path to
give the command line. :data:`SEQUENCE_CASES` is the catalogue of docs/bad_input.md: a case
refused at opening names the expected message; a case refused only when its frames are read
(streamed readers) is ``per_frame`` (``rangetrack info`` reads every frame, so it refuses these too);
a case that is not an error by nature expects exit status 0.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import cv2
import numpy as np

from rangetrack.camera import points_cam_from_depth
from rangetrack.cli import main
from rangetrack.io import load_track_npz, save_sequence_npz, save_track_npz
from rangetrack.io.eval_bin import RECORD_SIZE, write_eval_bin
from rangetrack.io.itop import write_itop
from rangetrack.io.pngdir import save_png_folder

#: OpenNI joint ids of the canonical joints, in canonical order (the EVAL reader's default).
EVAL_IDS = (1, 2, 3, 6, 7, 9, 12, 13, 15, 17, 18, 20, 21, 22, 24)


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """Run ``rangetrack argv`` in this process: (exit status, stdout, stderr).

    An exception escaping :func:`rangetrack.cli.main` (what a user would see as a traceback)
    fails the calling test with that traceback.
    """
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main([os.fspath(a) for a in argv])
    return status, out.getvalue(), err.getvalue()


def snapshot(folder: Path) -> list[str]:
    """Every file under ``folder`` (hidden temporaries included), relative, sorted."""
    return sorted(os.path.relpath(os.path.join(r, f), folder) for r, _, fs in os.walk(folder) for f in fs)


# --------------------------------------------------------------------------- .npz sequences
def _npz(d: Path, good, name: str, **changes) -> Path:
    """The good sequence file with keys replaced (None removes a key)."""
    path = d / "good.npz"
    if not path.exists():
        save_sequence_npz(good, path)
    with np.load(path) as f:
        arrays = dict(f)
    for key, value in changes.items():
        if value is None:
            arrays.pop(key)
        else:
            arrays[key] = value(arrays[key]) if callable(value) else value
    out = d / name
    _savez(out, arrays)
    return out


def _people_joints(good, n: int) -> np.ndarray:
    """``people_joints`` of ``n`` people whose column 0 is the good sequence's person."""
    pj = np.stack([good.joints + 0.6 * k * np.array([1.0, 0.0, 0.0]) for k in range(n)], axis=1)
    return pj.astype(np.float64)


def _savez(path: Path, arrays: dict) -> None:
    # np.savez pickles object arrays silently: the way a stranger's file would carry code
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def _truncate(path: Path, out: Path) -> Path:
    data = path.read_bytes()
    out.write_bytes(data[: len(data) // 2])
    return out


def npz_truncated(d, good):
    save_sequence_npz(good, d / "full.npz")
    return _truncate(d / "full.npz", d / "seq.npz")


def npz_missing(d, good):
    return d / "seq.npz"


def _flip_k(k):
    return np.array([k[0], -k[1], k[2], k[3]])


# --------------------------------------------------------------------------- PNG folders
def _png(d: Path, good, change: Callable[[Path], None]) -> Path:
    folder = d / "rec"
    save_png_folder(good, folder)
    change(folder)
    return folder


def _frame(folder: Path) -> Path:
    return folder / "000002.png"


def _png_truncated(folder):
    data = _frame(folder).read_bytes()
    _frame(folder).write_bytes(data[: len(data) // 2])


def _png_mask(folder, mask):
    cv2.imwrite(str(folder / "mask" / "000002.png"), mask)


def _png_intrinsics(folder, **values):
    path = folder / "intrinsics.json"
    k = json.loads(path.read_text())
    k.update(values)
    path.write_text(json.dumps(k))


# --------------------------------------------------------------------------- ITOP .h5
def _itop(d: Path, good, depth=None, joints="good", segmentation=None, dtype=np.float32) -> Path:
    path = d / "rec_depth_map.h5"
    depth_m = good.depth_mm.astype(np.float64) / 1000.0 if depth is None else depth
    seg = np.where(good.mask, 0, -1) if segmentation is None else segmentation
    write_itop(path, depth_m, good.joints if isinstance(joints, str) else joints, segmentation=seg, dtype=dtype)
    return path


def _itop_nonfinite(good):
    d = good.depth_mm.astype(np.float64) / 1000.0
    d[:, :5, :5] = np.nan
    d[:, -5:, -5:] = np.inf
    return d


def _itop_labels(d, good, **datasets):
    """The good ITOP files with datasets of the labels file replaced."""
    import h5py

    path = _itop(d, good)
    with h5py.File(d / "rec_labels.h5", "r+") as f:
        for key, value in datasets.items():
            del f[key]
            f.create_dataset(key, data=value)
    return path


def _itop_labels_truncated(d, good):
    path = _itop(d, good)
    labels = d / "rec_labels.h5"
    _truncate(labels, d / "cut.h5")
    os.replace(d / "cut.h5", labels)
    return path


# --------------------------------------------------------------------------- EVAL .bin
def _eval_points(good320) -> np.ndarray:
    """The point image of each frame in the data's own axes (here: the camera's)."""
    return np.stack(
        [points_cam_from_depth(z.astype(np.float64) / 1000.0, good320.intrinsics) for z in good320.depth_mm]
    ).astype(np.float32)


def _eval(d: Path, good320, points=None) -> Path:
    pts = _eval_points(good320) if points is None else points
    joints = [[(i, good320.joints[t, k]) for k, i in enumerate(EVAL_IDS)] for t in range(len(good320))]
    path = d / "seq_rec.bin"
    write_eval_bin(path, pts, joints=joints)
    return path


def _eval_nonfinite(good320):
    p = _eval_points(good320)
    p[:, :8, :8] = np.nan
    p[:, -8:, -8:] = np.inf
    return p


def _eval_truncated(d, good320):
    path = _eval(d, good320)
    data = path.read_bytes()
    path.write_bytes(data[: RECORD_SIZE + RECORD_SIZE // 3])
    return path


def _eval_bad_magic(d, good320):
    path = _eval(d, good320)
    data = bytearray(path.read_bytes())
    data[RECORD_SIZE : RECORD_SIZE + 4] = (7).to_bytes(4, "little")
    path.write_bytes(bytes(data))
    return path


# --------------------------------------------------------------------------- the catalogue
@dataclass(frozen=True)
class Case:
    """One bad input.

    Attributes
    ----------
    id : str, test id and catalogue row
    reader : which reader it hits
    build : (folder, good sequence) -> path, or (folder, good, good320) -> path when ``eval320``
    message : regex the one stderr line must match (None: the case is accepted, exit 0)
    per_frame : the defect is in a frame, found when frames are read
    eval320 : built from the 320x240 sequence (EVAL records have a fixed size)
    lost : for an accepted case, the frames ``rangetrack track`` must mark lost (None: none)
    """

    id: str
    reader: str
    build: Callable
    message: str | None
    per_frame: bool = False
    eval320: bool = False
    lost: tuple[int, ...] | None = None


SEQUENCE_CASES: tuple[Case, ...] = (
    # .npz sequence
    Case("npz-missing", "npz", npz_missing, r"seq\.npz: file not found"),
    Case("npz-truncated", "npz", npz_truncated, r"seq\.npz: is not a valid \.npz archive \(truncated"),
    Case("npz-depth-dtype", "npz", lambda d, g: _npz(d, g, "seq.npz", depth=lambda a: a.astype(np.float32)),
         r"seq\.npz: depth has dtype float32, expected uint16"),
    Case("npz-depth-shape", "npz", lambda d, g: _npz(d, g, "seq.npz", depth=lambda a: a[0]),
         r"seq\.npz: depth has shape \(60, 80\), expected \(T, H, W\)"),
    Case("npz-mask-dtype", "npz", lambda d, g: _npz(d, g, "seq.npz", mask=lambda a: a.astype(np.float32)),
         r"seq\.npz: mask has dtype float32, expected uint8 or bool"),
    Case("npz-mask-size", "npz", lambda d, g: _npz(d, g, "seq.npz", mask=lambda a: a[:, :-1]),
         r"seq\.npz: mask has shape \(6, 59, 80\), expected \(6, 60, 80\) like depth"),
    Case("npz-joints-shape", "npz", lambda d, g: _npz(d, g, "seq.npz", joints=lambda a: a[:, :14]),
         r"seq\.npz: joints has shape \(6, 14, 3\), expected \(6, 15, 3\)"),
    Case("npz-joints-inf", "npz", lambda d, g: _npz(d, g, "seq.npz", joints=lambda a: a + np.inf),
         r"seq\.npz: joints holds infinite values, expected finite metres or NaN"),
    Case("npz-intrinsics-nan", "npz", lambda d, g: _npz(d, g, "seq.npz", intrinsics=lambda a: a * np.nan),
         r"seq\.npz: intrinsics holds NaN or infinite values, expected finite numbers"),
    Case("npz-intrinsics-zero", "npz", lambda d, g: _npz(d, g, "seq.npz", intrinsics=lambda a: a * 0),
         r"seq\.npz: intrinsics has fx=0, fy=0, expected positive focal lengths"),
    Case("npz-intrinsics-negative", "npz", lambda d, g: _npz(d, g, "seq.npz", intrinsics=_flip_k),
         r"seq\.npz: intrinsics has fx=[\d.]+, fy=-[\d.]+, expected positive focal lengths"),
    Case("npz-joint-names", "npz", lambda d, g: _npz(d, g, "seq.npz", joint_names=lambda a: a[::-1]),
         r"seq\.npz: joint_names\[0\] is 'right_foot', expected 'head'"),
    Case("npz-joint-names-missing", "npz", lambda d, g: _npz(d, g, "seq.npz", joint_names=None),
         r"seq\.npz: missing key 'joint_names', required with 'joints'"),
    Case("npz-pickled-object", "npz",
         lambda d, g: _npz(d, g, "seq.npz", depth=np.array([{"code": "os.system"}], dtype=object)),
         r"seq\.npz: depth holds pickled Python objects, refused \(data arrays only\)"),
    Case("npz-mask-all-one", "npz", lambda d, g: _npz(d, g, "seq.npz", mask=lambda a: np.ones_like(a)),
         r"seq\.npz: mask\[0\] covers every pixel, expected the person's pixels only"),
    Case("npz-depth-all-zero", "npz", lambda d, g: _npz(d, g, "seq.npz", depth=lambda a: np.zeros_like(a)), None,
         lost=tuple(range(6))),
    Case("npz-mask-all-zero", "npz", lambda d, g: _npz(d, g, "seq.npz", mask=lambda a: np.zeros_like(a)), None,
         lost=tuple(range(6))),
    # .npz sequence of several people (the optional keys of FORMAT.md, "Several people")
    Case("npz-people-ids-missing", "npz", lambda d, g: _npz(d, g, "seq.npz", people_joints=_people_joints(g, 2)),
         r"seq\.npz: missing key 'person_ids', required with 'people_joints' \(one id per person column\)"),
    Case("npz-people-ids-repeated", "npz",
         lambda d, g: _npz(d, g, "seq.npz", person_ids=np.array([3, 3], np.int32), people_joints=_people_joints(g, 2)),
         r"seq\.npz: person_ids holds 3 twice, expected distinct ids"),
    Case("npz-people-joints-shape", "npz",
         lambda d, g: _npz(d, g, "seq.npz", person_ids=np.array([0, 1, 2], np.int32), people_joints=_people_joints(g, 2)),
         r"seq\.npz: people_joints has shape \(6, 2, 15, 3\), expected \(6, 3, 15, 3\)"),
    Case("npz-people-mask-label", "npz",
         lambda d, g: _npz(d, g, "seq.npz", person_ids=np.array([0, 1], np.int32), people_joints=_people_joints(g, 2),
                           people_mask=np.full(np.shape(g.depth_mm), 3, np.uint8)),
         r"seq\.npz: people_mask holds label 3, expected 0 \(no person\) to 2"),
    # PNG folder
    Case("png-missing", "png", lambda d, g: d / "rec", r"rec: file not found"),
    Case("png-intrinsics-missing", "png", lambda d, g: _png(d, g, lambda f: (f / "intrinsics.json").unlink()),
         r"no intrinsics\.json in .*, expected \{\"fx\".* or --intrinsics fx,fy,cx,cy \(docs/your_camera\.md\)"),
    Case("png-intrinsics-zero", "png", lambda d, g: _png(d, g, lambda f: _png_intrinsics(f, fx=0.0)),
         r"intrinsics\.json: fx=0, fy=[\d.]+, expected positive focal lengths"),
    Case("png-intrinsics-negative", "png", lambda d, g: _png(d, g, lambda f: _png_intrinsics(f, fy=-70.0)),
         r"intrinsics\.json: fx=[\d.]+, fy=-70, expected positive focal lengths"),
    Case("png-intrinsics-nan", "png", lambda d, g: _png(d, g, lambda f: _png_intrinsics(f, cx=float("nan"))),
         r"intrinsics\.json: (cx is nan, expected a finite number|is not valid JSON)"),
    Case("png-truncated-frame", "png", lambda d, g: _png(d, g, _png_truncated),
         r"000002\.png: cannot be read as a PNG image", per_frame=True),
    Case("png-depth-8bit", "png",
         lambda d, g: _png(d, g, lambda f: cv2.imwrite(str(_frame(f)), np.zeros((60, 80), np.uint8))),
         r"000002\.png: is a 8-bit uint8 image, expected 16-bit depth in millimetres", per_frame=True),
    Case("png-depth-3-channels", "png",
         lambda d, g: _png(d, g, lambda f: cv2.imwrite(str(_frame(f)), np.zeros((60, 80, 3), np.uint16))),
         r"000002\.png: has 3 channels, expected a single-channel image", per_frame=True),
    Case("png-depth-size", "png",
         lambda d, g: _png(d, g, lambda f: cv2.imwrite(str(_frame(f)), np.zeros((61, 80), np.uint16))),
         r"000002\.png: has shape \(61, 80\), expected \(60, 80\) like the first frame", per_frame=True),
    Case("png-mask-size", "png", lambda d, g: _png(d, g, lambda f: _png_mask(f, np.zeros((59, 80), np.uint8))),
         r"000002\.png: has shape \(59, 80\), expected \(60, 80\) like the depth", per_frame=True),
    Case("png-mask-all-one", "png", lambda d, g: _png(d, g, lambda f: _png_mask(f, np.full((60, 80), 255, np.uint8))),
         r"000002\.png: covers every pixel, expected the person's pixels only", per_frame=True),
    Case("png-joints-shape", "png", lambda d, g: _png(d, g, lambda f: np.save(f / "joints.npy", np.zeros((6, 14, 3)))),
         r"joints\.npy: has shape \(6, 14, 3\), expected \(6, 15, 3\) metres"),
    Case("png-joints-pickled", "png",
         lambda d, g: _png(d, g, lambda f: np.save(f / "joints.npy", np.array([{}] * 6, object), allow_pickle=True)),
         r"joints\.npy: cannot be read as a \.npy array"),
    Case("png-mask-all-zero", "png", lambda d, g: _png(d, g, lambda f: _png_mask(f, np.zeros((60, 80), np.uint8))),
         None, lost=(2,)),
    # ITOP .h5
    Case("itop-missing", "itop", lambda d, g: d / "rec_depth_map.h5", r"rec_depth_map\.h5: file not found"),
    Case("itop-truncated", "itop", lambda d, g: _truncate(_itop(d, g), d / "cut_depth_map.h5"),
         r"cut_depth_map\.h5: is not a readable HDF5 file"),
    Case("itop-labels-truncated", "itop", _itop_labels_truncated, r"rec_labels\.h5: is not a readable HDF5 file"),
    Case("itop-depth-dtype", "itop", lambda d, g: _itop(d, g, depth=g.depth_mm.astype(np.int32), dtype=np.int32),
         r"rec_depth_map\.h5: data has shape \(6, 60, 80\) dtype int32, expected \(N, H, W\) float metres"),
    Case("itop-depth-shape", "itop", lambda d, g: _itop(d, g, depth=g.depth_mm[:, 0] / 1000.0),
         r"rec_depth_map\.h5: data has shape \(6, 80\) dtype float32, expected \(N, H, W\) float metres"),
    Case("itop-size", "itop", lambda d, g: _itop(d, g, depth=g.depth_mm[:, :, :-10] / 1000.0, joints=None,
                                                 segmentation=np.where(g.mask, 0, -1)[:, :, :-10]),
         r"rec_depth_map\.h5: data has 70x60 frames, expected 320x240 \(ITOP's camera\) or a 4:3 resize of it"),
    Case("itop-mask-size", "itop",
         lambda d, g: _itop(d, g, segmentation=np.where(g.mask, 0, -1)[:, :-1]),
         r"rec_labels\.h5: segmentation has shape \(6, 59, 80\), expected \(6, 60, 80\)"),
    Case("itop-joints-shape", "itop", lambda d, g: _itop_labels(d, g, real_world_coordinates=np.zeros((6, 14, 3))),
         r"rec_labels\.h5: real_world_coordinates has shape \(6, 14, 3\), expected \(6, 15, 3\)"),
    Case("itop-depth-negative", "itop", lambda d, g: _itop(d, g, depth=-(g.depth_mm / 1000.0)),
         r"rec_depth_map\.h5: data\[0\] holds negative depth -[\d.]+ m, expected metres >= 0", per_frame=True),
    Case("itop-depth-millimetres", "itop", lambda d, g: _itop(d, g, depth=g.depth_mm * 100.0),
         r"rec_depth_map\.h5: data\[0\] holds depth [\d.e+]+ m, expected at most 65\.535 m", per_frame=True),
    Case("itop-mask-all-one", "itop", lambda d, g: _itop(d, g, segmentation=np.zeros(g.depth_mm.shape, np.int8)),
         r"rec_labels\.h5: segmentation\[0\] labels every pixel as the person, expected -1", per_frame=True),
    Case("itop-depth-nan-inf", "itop", lambda d, g: _itop(d, g, depth=_itop_nonfinite(g)), None),
    Case("itop-depth-all-nan", "itop", lambda d, g: _itop(d, g, depth=np.full(g.depth_mm.shape, np.nan)), None,
         lost=tuple(range(6))),
    Case("itop-mask-all-zero", "itop", lambda d, g: _itop(d, g, segmentation=-np.ones(g.depth_mm.shape, np.int8)),
         None, lost=tuple(range(6))),
    # EVAL .bin
    Case("eval-missing", "eval", lambda d, g, g320: d / "seq_rec.bin", r"seq_rec\.bin: file not found", eval320=True),
    Case("eval-truncated", "eval", lambda d, g, g320: _eval_truncated(d, g320),
         r"seq_rec\.bin: size \d+ bytes is not a multiple of the 930704-byte EVAL frame record", eval320=True),
    Case("eval-misaligned", "eval", lambda d, g, g320: _eval_bad_magic(d, g320),
         r"seq_rec\.bin: record 1 has magic 7, expected 1 like record 0", eval320=True),
    Case("eval-points-all-nan", "eval",
         lambda d, g, g320: _eval(d, g320, np.full(_eval_points(g320).shape, np.nan, np.float32)),
         r"seq_rec\.bin: has 0 valid points in its first frames, expected at least 50", eval320=True),
    Case("eval-points-all-zero", "eval", lambda d, g, g320: _eval(d, g320, np.zeros_like(_eval_points(g320))),
         r"seq_rec\.bin: has 0 valid points in its first frames, expected at least 50", eval320=True),
    Case("eval-points-nan-inf", "eval", lambda d, g, g320: _eval(d, g320, _eval_nonfinite(g320)), None,
         eval320=True),
    # camera recordings: the library is an optional extra
    Case("bag-missing", "camera", lambda d, g: d / "rec.bag", r"rec\.bag: file not found"),
    Case("bag-garbage", "camera", lambda d, g: (d / "rec.bag").write_bytes(b"\0" * 100) and d / "rec.bag",
         r"(needs the 'realsense' extra|rec\.bag: cannot be played)"),
    Case("mkv-garbage", "camera", lambda d, g: (d / "rec.mkv").write_bytes(b"\0" * 100) and d / "rec.mkv",
         r"rec\.mkv: is not a Matroska file \(no EBML header\)"),
    Case("mkv-no-calibration", "camera", lambda d, g: _mkv(d, g, calibration=False),
         r"rec\.mkv: has no calibration attachment \(attachments: none\), expected calibration\.json"),
    Case("mkv-no-depth", "camera", lambda d, g: _mkv(d, g, depth_track=False),
         r"rec\.mkv: has no DEPTH track \(tracks: COLOR, IR\), expected an Azure Kinect/Orbbec recording"),
    Case("mkv-passive-ir", "camera", lambda d, g: _mkv(d, g, mode="PASSIVE_IR"),
         r"rec\.mkv: depth mode PASSIVE_IR records no depth"),
)


def _mkv(d: Path, good, calibration: bool = True, depth_track: bool = True, mode: str = "NFOV_2X2BINNED") -> Path:
    """The good sequence's depth as an Azure Kinect recording (k4a_write), resized to the mode's size."""
    from rangetrack.io.k4a_mkv import DEPTH_MODES
    from rangetrack.io.k4a_write import k4a_calibration_json, write_k4a_mkv

    w, h = DEPTH_MODES["NFOV_2X2BINNED" if mode == "PASSIVE_IR" else mode][2]
    depth = np.stack([cv2.resize(f, (w, h), interpolation=cv2.INTER_NEAREST) for f in good.depth_mm[:2]])
    return write_k4a_mkv(d / "rec.mkv", depth, mode=mode, depth_track=depth_track,
                         calibration_json=k4a_calibration_json() if calibration else None)  # fmt: skip


# --------------------------------------------------------------------------- track files
def _track(d: Path, track_path: Path, name: str, **changes) -> Path:
    with np.load(track_path) as f:
        arrays = dict(f)
    for key, value in changes.items():
        arrays[key] = value(arrays[key]) if callable(value) else value
    out = d / name
    _savez(out, arrays)
    return out


TRACK_CASES: tuple[tuple[str, Callable, str], ...] = (
    ("track-missing", lambda d, t: d / "t.npz", r"t\.npz: file not found"),
    ("track-truncated", lambda d, t: _truncate(t, d / "t.npz"), r"t\.npz: is not a valid \.npz archive"),
    ("track-joints-dtype", lambda d, t: _track(d, t, "t.npz", joints=lambda a: a.astype(np.int32)),
     r"t\.npz: joints has dtype int32, expected float64"),
    ("track-joints-shape", lambda d, t: _track(d, t, "t.npz", joints=lambda a: a[:, :3]),
     r"t\.npz: joints has shape \(6, 3, 3\), expected \(T, 15, 3\)"),
    ("track-joints-inf", lambda d, t: _track(d, t, "t.npz", joints=lambda a: a + np.inf),
     r"t\.npz: joints holds infinite values, expected finite metres"),
    ("track-joint-names", lambda d, t: _track(d, t, "t.npz", joint_names=lambda a: a[::-1]),
     r"t\.npz: joint_names\[0\] is 'right_foot', expected 'head'"),
    ("track-pickled-object", lambda d, t: _track(d, t, "t.npz", objective=np.array([None], object)),
     r"t\.npz: objective holds pickled Python objects, refused"),
    ("track-format-version", lambda d, t: _track(d, t, "t.npz", format_version=np.int64(2)),
     r"t\.npz: format_version is .*, expected 1"),
    ("track-length", lambda d, t: _track_short(d, t), r"t\.npz: track has 3 frames, expected 6 like the sequence"),
    ("track-state-value", lambda d, t: _track(d, t, "t.npz", joint_state=lambda a: np.full_like(a, 5)),
     r"t\.npz: joint_state holds 5, expected 0 \(not tracked\), 1 \(inferred\) or 2 \(tracked\)"),
    ("track-state-dtype", lambda d, t: _track(d, t, "t.npz", joint_state=lambda a: a.astype(np.float32)),
     r"t\.npz: joint_state has dtype float32, expected uint8"),
    ("track-state-shape", lambda d, t: _track(d, t, "t.npz", joint_state=lambda a: a[:, :14]),
     r"t\.npz: joint_state has .*\(6, 14\).*, expected \(6, 15\)"),
    ("track-state-alone", lambda d, t: _track_without(d, t, "joint_confidence"),
     r"t\.npz: has joint_state but no 'joint_confidence', expected both of joint_state, joint_confidence"),
    ("track-confidence-range", lambda d, t: _track(d, t, "t.npz", joint_confidence=lambda a: np.full_like(a, 1.5)),
     r"t\.npz: joint_confidence holds values outside 0-1, expected a confidence in 0-1"),
)


def _track_without(d: Path, track_path: Path, key: str) -> Path:
    with np.load(track_path) as f:
        arrays = {k: v for k, v in f.items() if k != key}
    _savez(d / "t.npz", arrays)
    return d / "t.npz"


def _track_short(d: Path, track_path: Path) -> Path:
    tr = load_track_npz(track_path)
    tr.joints, tr.scale, tr.proposal, tr.objective = tr.joints[:3], tr.scale[:3], tr.proposal[:3], tr.objective[:3]
    if tr.joint_state is not None:  # a whole 3-frame track, its per-joint states too
        tr.joint_state, tr.joint_confidence = tr.joint_state[:3], tr.joint_confidence[:3]
    tr.model_joints = None
    save_track_npz(tr, d / "t.npz")
    return d / "t.npz"
