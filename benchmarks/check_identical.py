"""Proof that a change of the tracker's code left its tracks bit-identical.

Usage::

    python benchmarks/check_identical.py --save REF.npz [--parts tune test people shape extras segment
        people_depth] [--only TEXT]
    python benchmarks/check_identical.py --check REF.npz [REF2.npz ...] [--only TEXT]

``--save`` tracks every sequence of the selected parts and stores everything that must not
change; run it at the old code.  ``--check`` tracks again, at the new code, every sequence the
reference files hold (or those matching ``--only``) and compares each stored array with
``np.array_equal`` (NaN equal to NaN: a lost frame's objective), one line per sequence; the exit
status is 1 on any difference (or a sequence missing from the data), 0 when every array is
identical.

The parts (each sequence is tracked by a fresh tracker, ``full`` preset unless said):

- ``tune``, ``test``: every sequence of ``SET_DIR/tune`` and ``SET_DIR/test``
  (``rangetrack synth --benchmark``, default out/bench) by :func:`track_sequence`;
- ``people``: every sequence of ``SET_DIR/people`` by the multi-person tracker
  (:func:`rangetrack.tracker.multi.track_people`, ``--max-people auto``);
- ``shape``: every sequence of ``--shape-set`` (``benchmarks/make_shape_set.py``) with
  ``shape_adaptation=True``;
- ``segment``: every sequence of ``tune`` and ``test`` without its mask, segmented by the
  single-person segmenter (:func:`track_sequence`'s);
- ``people_depth``: every sequence of ``people`` without its masks, the people segmented from
  the depth alone (``--max-people auto``, as ``bench_people.py --segment``);
- ``extras``: the code paths the default configuration does not take, on the first frames of a
  few sequences: ``aicp``, shape adaptation with the limbs' radii, acquisition rounds (``rangetrack
  live``'s), the stage-by-stage optimisation of ``timing=True``, and detections given to
  :meth:`Tracker.step` (the ground truth's, perturbed).

Stored per sequence: per frame the canonical joints, model joints, scale h, winning proposal,
objective and lost flag (from every :class:`Pose`), the estimated body shape at the end (its
arrays), and for the multi-person tracker every array of its track (ids, people's joints,
scales, objectives) and each frame's list of person poses (ids, joints, lost, proposals,
objectives).
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

PARTS = ("tune", "test", "people", "shape", "extras", "segment", "people_depth")
#: ``--save``'s parts unless told (the segmentation's two are asked for by name).
DEFAULT_PARTS = PARTS[:5]
#: (name, preset, changes, split, sequence, frames, with detections) of the extras part.
EXTRAS = (
    ("aicp", "aicp", {}, "tune", "wave_s1002_kinect", 120, False),
    ("aicp", "aicp", {}, "test", "tennis_swing_s2008_tof", 120, False),
    ("radii", "full", {"shape_adaptation": True, "shape_radii": True}, "tune", "wave_s1002_kinect", 200, False),
    ("radii", "full", {"shape_adaptation": True, "shape_radii": True}, "test", "kick_s2007_kinect", 200, False),
    ("rounds", "full", {"acquisition_rounds": 2}, "tune", "kick_s1007_tof", 80, False),
    ("rounds", "full", {"acquisition_rounds": 2}, "test", "cartwheel_s2006_kinect", 80, False),
    ("timing", "full", {"timing": True}, "tune", "hand_stand_s1005_kinect", 60, False),
    ("timing", "aicp", {"timing": True}, "test", "sit_floor_s2005_kinect", 60, False),
    ("detections", "full", {}, "tune", "arms_cross_s1003_kinect", 60, True),
)


def _config(preset: str, changes: dict):
    from rangetrack.tracker import TrackerConfig  # noqa: PLC0415

    cfg = TrackerConfig.preset(preset)
    return cfg.with_(**changes) if changes else cfg


def _pose_arrays(poses: list) -> dict[str, np.ndarray]:
    return {
        "joints": np.stack([p.joints for p in poses]),
        "model_joints": np.stack([p.model_joints for p in poses]),
        "scale": np.array([p.scale for p in poses], dtype=np.float64),
        "proposal": np.array([p.proposal for p in poses], dtype=np.int64),
        "objective": np.array([p.objective for p in poses], dtype=np.float64),
        "lost": np.array([p.lost for p in poses], dtype=bool),
    }


def _shape_arrays(shape: dict | None) -> dict[str, np.ndarray]:
    """The values of a body shape's dict (``BodyShape.to_dict``) as arrays, flattened by key."""
    out = {}
    if shape is None:
        return out

    def walk(prefix, value):
        if isinstance(value, dict):
            for k in sorted(value):
                walk(f"{prefix}.{k}", value[k])
        elif isinstance(value, (list, tuple, int, float, np.ndarray, np.generic)) and not isinstance(value, bool):
            try:
                out[prefix] = np.asarray(value, dtype=np.float64)
            except (TypeError, ValueError):
                out[prefix] = np.array(repr(value))
        else:
            out[prefix] = np.array(repr(value))

    walk("shape", shape)
    return out


def _detections(seq, t: int, rng: np.random.Generator) -> np.ndarray:
    """Detections for frame ``t``: a few ground-truth joints moved by up to 0.4 m, confidences in (0.3, 1)."""
    joints = seq.joints[t]
    pick = rng.choice(len(joints), size=3, replace=False)
    rows = np.zeros((3, 5))
    rows[:, 0] = pick
    rows[:, 1:4] = joints[pick] + rng.uniform(-0.4, 0.4, (3, 3))
    rows[:, 4] = rng.uniform(0.3, 1.0, 3)
    return rows


def _track_single(seq, cfg, with_detections: bool = False) -> dict[str, np.ndarray]:
    from rangetrack.tracker import Tracker, track_sequence  # noqa: PLC0415

    poses: list = []
    if not with_detections:
        track = track_sequence(seq, cfg, poses=poses)
        out = _pose_arrays(poses)
        out.update(_shape_arrays(track.body_shape))
        return out
    tracker = Tracker(cfg, seq.intrinsics)
    rng = np.random.default_rng(7)
    for t, frame in enumerate(seq):
        det = _detections(seq, t, rng) if t % 3 == 1 else None
        poses.append(tracker.step(frame.depth_mm, frame.mask, detections=det))
    out = _pose_arrays(poses)
    out.update(_shape_arrays(None if tracker.shape is None else tracker.shape.to_dict()))
    return out


def _without_masks(seq):
    """``seq`` without its masks (the segmentation from the depth alone)."""
    import dataclasses  # noqa: PLC0415

    return dataclasses.replace(seq, mask=None, people_mask=None)


def _track_people(seq, cfg) -> dict[str, np.ndarray]:
    from rangetrack.tracker.multi import track_people  # noqa: PLC0415

    frames: list = []
    track = track_people(seq, cfg, None, poses=frames)
    out = {}
    for key in ("joints", "scale", "proposal", "objective", "model_joints", "person_ids", "people_joints",
                "people_scale", "people_objective"):
        value = getattr(track, key)
        if value is not None:
            out[f"track.{key}"] = np.asarray(value)
    rows = [(t, p.id, p.lost, p.proposal, p.objective, p.scale) for t, ps in enumerate(frames) for p in ps]
    out["poses.meta"] = np.array(rows, dtype=np.float64).reshape(-1, 6)
    joints = [p.joints for ps in frames for p in ps]
    out["poses.joints"] = np.stack(joints) if joints else np.zeros((0, 15, 3))
    return out


def _jobs(parts, set_dir: Path, shape_set: Path):
    """(key, load, track) for every sequence of ``parts``: ``track(seq)`` -> dict of arrays."""
    from rangetrack.io import load_sequence_npz  # noqa: PLC0415

    jobs = []
    for part in parts:
        if part in ("tune", "test"):
            cfg = _config("full", {})
            for path in sorted((set_dir / part).glob("*.npz")):
                jobs.append((f"{part}/{path.stem}", path, None, lambda s, c=cfg: _track_single(s, c)))
        elif part == "people":
            cfg = _config("full", {})
            for path in sorted((set_dir / "people").glob("*.npz")):
                jobs.append((f"people/{path.stem}", path, None, lambda s, c=cfg: _track_people(s, c)))
        elif part == "segment":
            cfg = _config("full", {})
            for split in ("tune", "test"):
                for path in sorted((set_dir / split).glob("*.npz")):
                    jobs.append((f"segment/{split}/{path.stem}", path, None,
                                 lambda s, c=cfg: _track_single(_without_masks(s), c)))
        elif part == "people_depth":
            cfg = _config("full", {})
            for path in sorted((set_dir / "people").glob("*.npz")):
                jobs.append((f"people_depth/{path.stem}", path, None,
                             lambda s, c=cfg: _track_people(_without_masks(s), c)))
        elif part == "shape":
            cfg = _config("full", {"shape_adaptation": True})
            paths = sorted(shape_set.glob("*/*.npz"))
            if not paths:
                raise SystemExit(f"{shape_set}: no sequences, expected benchmarks/make_shape_set.py {shape_set}")
            for path in paths:
                jobs.append((f"shape/{path.parent.name}/{path.stem}", path, None,
                             lambda s, c=cfg: _track_single(s, c)))
        elif part == "extras":
            for name, preset, changes, split, stem, frames, det in EXTRAS:
                cfg = _config(preset, changes)
                jobs.append((f"extras/{name}/{stem}", set_dir / split / f"{stem}.npz", frames,
                             lambda s, c=cfg, d=det: _track_single(s, c, d)))
    return jobs, load_sequence_npz


def _equal(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind == "f":
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--save", metavar="REF.npz", help="track and store the reference")
    mode.add_argument("--check", metavar="REF.npz", nargs="+", help="track and compare with the reference(s)")
    ap.add_argument("--parts", nargs="+", choices=PARTS, default=list(DEFAULT_PARTS),
                    help=f"with --save (default {' '.join(DEFAULT_PARTS)})")
    ap.add_argument("--set-dir", default="out/bench")
    ap.add_argument("--shape-set", default="out/shape_set")
    ap.add_argument("--only", metavar="TEXT", help="only sequences whose key contains TEXT")
    args = ap.parse_args()

    set_dir, shape_set = Path(args.set_dir), Path(args.shape_set)
    if args.save:
        jobs, load = _jobs(args.parts, set_dir, shape_set)
        ref = None
    else:
        ref = {}
        for path in args.check:
            with np.load(path) as z:
                ref.update({k: z[k] for k in z.files})
        keys = sorted({k.split("|")[0] for k in ref})
        parts = sorted({k.split("/")[0] for k in keys}, key=PARTS.index)
        jobs, load = _jobs(parts, set_dir, shape_set)
        jobs = [j for j in jobs if j[0] in keys]
        missing = set(keys) - {j[0] for j in jobs}
        if missing:
            print(f"in the reference but not in the data: {sorted(missing)}")
            return 1
    if args.only:
        jobs = [j for j in jobs if args.only in j[0]]
    out: dict[str, np.ndarray] = {}
    n_diff = n_arrays = n_frames = 0
    t_start = time.perf_counter()
    for key, path, frames, track in jobs:
        seq = load(path)
        if frames is not None:
            seq = seq.subsequence(0, min(frames, len(seq)))
        t0 = time.perf_counter()
        arrays = track(seq)
        dt = time.perf_counter() - t0
        n_frames += len(seq)
        if ref is None:
            out.update({f"{key}|{name}": a for name, a in arrays.items()})
            print(f"{key:64s} {len(seq):4d} frames {len(arrays):2d} arrays saved  {dt:6.1f} s", flush=True)
            continue
        want = {k.split("|", 1)[1]: v for k, v in ref.items() if k.split("|")[0] == key}
        bad = sorted(name for name in set(want) | set(arrays)
                     if name not in want or name not in arrays or not _equal(want[name], arrays[name]))
        n_arrays += len(want)
        n_diff += bool(bad)
        verdict = "identical" if not bad else "DIFFERENT: " + ", ".join(bad)
        print(f"{key:64s} {len(seq):4d} frames {len(want):2d} arrays {verdict}  {dt:6.1f} s", flush=True)
    total = time.perf_counter() - t_start
    if ref is None:
        np.savez_compressed(args.save, **out)
        print(f"saved {len(jobs)} sequences, {n_frames} frames, {len(out)} arrays to {args.save} in {total:.0f} s")
        return 0
    print(f"{len(jobs)} sequences, {n_frames} frames, {n_arrays} arrays compared: "
          f"{'all identical' if n_diff == 0 else f'{n_diff} sequences DIFFERENT'} ({total:.0f} s)")
    return 1 if n_diff else 0


if __name__ == "__main__":
    sys.exit(main())
