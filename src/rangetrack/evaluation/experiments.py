"""The paper's experiments (section 5: Fig. 4, 5 and 6) on a benchmark set, as one report.

:func:`run_experiments` runs every (sequence, configuration) pair as an independent job
(:mod:`.jobs`: local process pool or a Dask cluster), then takes the timings (Fig. 5 left and the
scaling study) in a separate single-threaded pass in this process, and writes ``report.md`` with
its PNG figures (:mod:`.report`) and ``results.json`` with every number.

The accuracy figures are deterministic: the tracker is, the detections of the detector study
are seeded, and every number is computed here from the returned tracks with
:mod:`rangetrack.evaluation.metrics`, the same functions ``rangetrack eval`` uses.
"""

from __future__ import annotations

import itertools
import json
import os
import platform
import sys
import zlib
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from time import perf_counter

import numpy as np
from tqdm import tqdm

from ..camera import Intrinsics
from ..errors import InputError
from ..io import ArraySequence, atomic_path, load_sequence_npz
from ..joints import JOINT_NAMES
from ..tracker import STAGES, Tracker, TrackerConfig, warm_up
from . import metrics
from .jitter import pooled_steadiness
from .metrics import THRESHOLD_M
from .jobs import DetectorSpec, Job, run_jobs
from .report import SWITCHES, write_report


#: Ganapathi et al. 2012, section 5.1, on SMMC-10, and its timings on one 2012 Intel i7 core.
PAPER = {
    "dataset": "SMMC-10 (28 sequences, Mesa SwissRanger time-of-flight, PhaseSpace markers)",
    "accuracy_full": 0.971,
    "error_reduction_vs_ganapathi2010": 0.716,
    "error_reduction_vs_aicp": 0.808,
    "fps_full": 125.0,
    "fps_aicp": 230.0,
    "machine": "one core of a 2012 Intel i7 desktop, C/C++",
    # section 5.2: the average joint prediction precision of the part detectors, as the paper quotes them
    "ap_shotton": 0.948,
    "ap_girshick": 0.961,
}
# What those reductions imply for the baselines' accuracy: err_baseline = err_full / (1 - reduction).
PAPER["implied_accuracy_aicp"] = 1.0 - (1.0 - PAPER["accuracy_full"]) / (1.0 - PAPER["error_reduction_vs_aicp"])
PAPER["implied_accuracy_ganapathi2010"] = 1.0 - (1.0 - PAPER["accuracy_full"]) / (
    1.0 - PAPER["error_reduction_vs_ganapathi2010"]
)


@dataclass(frozen=True)
class Plan:
    """How much of each experiment to run.

    Attributes
    ----------
    max_sequences : int or None, the first sequences of the split only
    frames : int or None, the first frames of each sequence only
    recall, precision : the grid of the detector study
    thresholds_m : distance thresholds of Fig. 4's accuracy curve (metres)
    timing_sequences, timing_frames : the part of the set timed for Fig. 5 left
    timing_repeats : every timed run is repeated this often, each frame's fastest repeat kept
    resolutions : (width, height) of the scaling study, largest first rendered
    scaling_frames : frames of the scaling study's sequence
    points : ``max_points`` values of the scaling study
    seed : seeds the detector study
    """

    max_sequences: int | None = None
    frames: int | None = None
    recall: tuple = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
    precision: tuple = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
    thresholds_m: tuple = tuple(round(0.01 * k, 2) for k in range(2, 21))
    timing_sequences: int | None = None
    timing_frames: int | None = 150
    timing_repeats: int = 3
    resolutions: tuple = ((640, 480), (320, 240), (160, 120))
    scaling_frames: int = 90
    points: tuple = (50, 100, 200, 400, 800, 1600)
    seed: int = 0


FULL_PLAN = Plan()
QUICK_PLAN = Plan(max_sequences=3, frames=50, recall=(0.0, 0.5, 1.0), precision=(0.0, 0.5, 1.0),
                  timing_sequences=1, timing_frames=50, timing_repeats=2,
                  resolutions=((320, 240), (160, 120)), scaling_frames=20, points=(100, 400))  # fmt: skip


@dataclass(frozen=True)
class Entry:
    """One sequence of the benchmark set (from its manifest, or just a file)."""

    name: str
    path: str
    motion: str = ""
    seed: int | None = None
    sensor: str = ""
    body: str = ""
    """The person's surface as rendered: the manifest's ``body`` ("mesh" or "primitives"; a
    manifest written before it had one is of primitive bodies), "" for a file without manifest."""


# ---------------------------------------------------------------------------------------- data
def load_benchmark(data_dir: str | os.PathLike, split: str = "test") -> list[Entry]:
    """The sequences of one split of a benchmark folder.

    Parameters
    ----------
    data_dir : folder written by ``rangetrack synth --benchmark`` (``manifest.json`` and
        ``tune/``, ``test/``), or any folder with ``<split>/*.npz`` or ``*.npz`` sequence files
    split : "test" or "tune"

    Returns
    -------
    entries : list of Entry, in the manifest's order (else sorted by file name)
    """
    root = Path(data_dir)
    if not root.is_dir():
        raise InputError(str(root), "not a folder, expected a benchmark folder (rangetrack synth --benchmark DIR)")
    manifest = root / "manifest.json"
    if manifest.exists():
        try:
            items = json.loads(manifest.read_text())["sequences"]
        except (ValueError, KeyError, TypeError) as exc:
            raise InputError(str(manifest), f"unreadable ({exc}), expected the manifest of rangetrack synth") from None
        entries = [Entry(e["name"], str(root / e["file"]), e.get("motion", ""), e.get("seed"), e.get("sensor", ""),
                         e.get("body", "primitives"))
                   for e in items if e.get("split") == split]  # fmt: skip
        missing = [e.path for e in entries if not Path(e.path).exists()]
        if missing:
            raise InputError(str(manifest), f"lists {missing[0]}, which does not exist")
    else:
        folder = root / split if (root / split).is_dir() else root
        entries = [Entry(p.stem, str(p)) for p in sorted(folder.glob("*.npz"))]
    if not entries:
        raise InputError(str(root), f"no sequences of split '{split}', expected {root}/{split}/*.npz")
    return entries


# ---------------------------------------------------------------------------------------- configurations
def component_configs(base: TrackerConfig | None = None) -> list[dict]:
    """The sixteen configurations of Fig. 6: every combination of the switches of :data:`SWITCHES`
    on top of the articulated-ICP base (self-collision and link projections always on).

    Returns
    -------
    list of dict with the four booleans and ``config``; all on is the ``full`` preset, all off
    the ``aicp`` preset.
    """
    base = base or TrackerConfig.preset("aicp")
    out = []
    for values in itertools.product((False, True), repeat=len(SWITCHES)):
        flags = dict(zip(SWITCHES, values))
        out.append({**flags, "config": replace(base, **flags)})
    return out


# ---------------------------------------------------------------------------------------- numbers
def _pooled(tracks: list[np.ndarray], truths: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    return np.concatenate(tracks), np.concatenate(truths)


def summarize(est: np.ndarray, gt: np.ndarray, thresholds_m=None) -> dict:
    """The accuracy figures of one track (or of several, concatenated along time).

    Parameters
    ----------
    est, gt : ndarray (T, 15, 3) float64, estimated and true joints, metres (gt NaN where unknown)
    thresholds_m : sequence of float or None, thresholds for the accuracy curve

    Returns
    -------
    dict with ``accuracy``, ``per_joint`` (joint -> accuracy), ``mean_error_m`` and, with
    thresholds, ``accuracy_vs_threshold`` (list, one per threshold)
    """
    err = metrics.joint_errors(est, gt)
    per_joint = metrics.per_joint_accuracy(err, THRESHOLD_M)
    out = {
        "accuracy": metrics.accuracy(err, THRESHOLD_M),
        "per_joint": {name: per_joint[name] for name in JOINT_NAMES},
        "mean_error_m": metrics.mean_error(err),
    }
    if thresholds_m is not None:
        out["accuracy_vs_threshold"] = [float(a) for a in metrics.accuracy_curve(err, thresholds_m)[1]]
    return out


def loss_episodes(frame_error_m: np.ndarray, threshold_m: float = THRESHOLD_M) -> list[dict]:
    """Where the track is lost and how fast it comes back.

    Parameters
    ----------
    frame_error_m : ndarray (T,) float, mean joint error per frame (metres; NaN without truth,
        which counts as on track; +inf without an estimate)
    threshold_m : float, a frame is off when its error exceeds this

    Returns
    -------
    episodes : list of dict ``start`` (first off frame), ``end`` (first frame back below the
        threshold, or T), ``frames`` (end - start), ``recovered`` (bool)
    """
    err = np.asarray(frame_error_m, dtype=float)
    off = ~np.isnan(err) & (err > threshold_m)
    episodes = []
    t, n = 0, len(off)
    while t < n:
        if not off[t]:
            t += 1
            continue
        start = t
        while t < n and off[t]:
            t += 1
        episodes.append({"start": start, "end": t, "frames": t - start, "recovered": bool(t < n)})
    return episodes


# ---------------------------------------------------------------------------------------- timing
def _time_track(seq: ArraySequence, config: TrackerConfig, repeats: int = 1) -> tuple[np.ndarray, dict, np.ndarray]:
    """Step through ``seq`` ``repeats`` times; keep each frame's fastest repeat.

    The tracker is deterministic, so every repeat does the same work on a frame; the fastest of
    them is the frame's cost without the pre-emptions of a shared machine.

    Returns
    -------
    seconds : ndarray (T,) float, spent in ``Tracker.step`` on each frame (fastest repeat)
    stages : dict stage -> seconds summed over the frames (each frame's fastest repeat)
    joints : ndarray (T, 15, 3), the track (as :func:`rangetrack.tracker.track_sequence` gives it)
    """
    best = np.full(len(seq), np.inf)
    best_stages: list[dict] = [{} for _ in range(len(seq))]
    joints = []
    for _ in range(repeats):
        tracker = Tracker(config, seq.intrinsics)
        joints = []
        for t in range(len(seq)):
            t0 = perf_counter()
            pose = tracker.step(seq.depth_mm[t], seq.mask[t])
            dt = perf_counter() - t0
            joints.append(pose.joints)
            if dt < best[t]:
                best[t], best_stages[t] = dt, pose.timings
    stages: dict[str, float] = {}
    for st in best_stages:
        for k, v in st.items():
            stages[k] = stages.get(k, 0.0) + v
    return best, stages, np.asarray(joints)


def _warm_up(seq: ArraySequence, config: TrackerConfig) -> None:
    # Compiled kernels load from numba's cache on first call: keep that out of the timings.
    warm_up(config, seq.intrinsics, seq.depth_mm[0], seq.mask[0])


class _OneThread:
    """OpenCV on one thread for the timing pass (the tracker's own kernels are single-threaded)."""

    def __enter__(self):
        import cv2  # noqa: PLC0415 - the tracker imports it anyway

        self._cv2, self._n = cv2, cv2.getNumThreads()
        cv2.setNumThreads(1)
        return self

    def __exit__(self, *exc):
        self._cv2.setNumThreads(self._n)


def timing_pass(seqs: list[ArraySequence], variants: dict[str, TrackerConfig], repeats: int = 3,
                progress: bool = True) -> dict:  # fmt: skip
    """Fig. 5 left: milliseconds per frame of each stage and frames per second, one thread.

    Each variant runs over ``seqs`` with per-stage timing (``config.timing``) for the stage
    times, and untimed (the fused kernel) for frames per second; each ``repeats`` times, keeping
    each frame's fastest repeat.
    """
    from tqdm import tqdm  # noqa: PLC0415

    stage_ms, fps = {}, {}
    with _OneThread():
        for name, config in tqdm(variants.items(), desc="timing pass", unit="variant", file=sys.stderr,
                                 disable=not progress):  # fmt: skip
            _warm_up(seqs[0], config)
            sec, frames = 0.0, 0
            stages: dict[str, float] = {}
            for seq in seqs:
                _, st, _ = _time_track(seq, replace(config, timing=True), repeats)
                for k, v in st.items():
                    stages[k] = stages.get(k, 0.0) + v
                dt, _, _ = _time_track(seq, config, repeats)
                sec, frames = sec + float(dt.sum()), frames + len(seq)
            stage_ms[name] = {k: 1e3 * stages.get(k, 0.0) / frames for k in STAGES}
            fps[name] = frames / sec
    return {"stage_ms": stage_ms, "fps": fps, "frames": frames, "repeats": repeats, "cpu": _cpu_name(),
            "threads": 1}


def _code_version() -> str:
    """The package version and, in a git checkout, the commit (with ``+dirty`` for local changes)."""
    import subprocess  # noqa: PLC0415

    from .. import __version__  # noqa: PLC0415

    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "describe", "--always", "--dirty=+dirty"], cwd=here, capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return __version__
    return f"{__version__} ({commit})" if commit else __version__


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def subsample(seq: ArraySequence, factor: int) -> ArraySequence:
    """Nearest-neighbour subsampling of depth, mask and truth-preserving intrinsics.

    Pixel (u, v) of the result is pixel (factor u + o, factor v + o) of ``seq`` with o =
    factor // 2, so the intrinsics become fx / factor and (cx - o) / factor exactly.
    """
    if factor == 1:
        return seq
    o = factor // 2
    k = seq.intrinsics
    return ArraySequence(
        depth_mm=np.ascontiguousarray(seq.depth_mm[:, o::factor, o::factor]),
        intrinsics=Intrinsics(k.fx / factor, k.fy / factor, (k.cx - o) / factor, (k.cy - o) / factor),
        mask=None if seq.mask is None else np.ascontiguousarray(seq.mask[:, o::factor, o::factor]),
        joints=seq.joints,
        fps=seq.fps,
        name=f"{seq.name}_{seq.width // factor}x{seq.height // factor}",
    )


def _scaling_source(entries: list[Entry], plan: Plan) -> tuple[ArraySequence, str, list[tuple[int, int]]]:
    """The sequence of the scaling study at its largest resolution, its description, the resolutions."""
    rendered = [e for e in entries if e.motion and e.seed is not None and e.sensor == "kinect"]
    if rendered:
        from ..synth import make_sequence  # noqa: PLC0415 - only when the set was rendered by rangetrack.synth

        e = rendered[0]
        top = plan.resolutions[0]
        seq = make_sequence(e.motion, frames=plan.scaling_frames, seed=e.seed, sensor="kinect", resolution=top,
                            body=e.body)  # fmt: skip
        seq.name = e.name
        desc = f"`{e.motion}` (seed {e.seed}, {e.body} body) rendered at {top[0]}x{top[1]}, {len(seq)} frames"
        return seq, desc, list(plan.resolutions)
    # A set of plain files: subsample the first one from its own resolution.
    seq = load_sequence_npz(entries[0].path)
    seq = seq.subsequence(0, min(len(seq), plan.scaling_frames))
    res = [(seq.width // f, seq.height // f) for f in (1, 2, 4)]
    return seq, f"`{entries[0].name}` at {seq.width}x{seq.height}, {len(seq)} frames", res


def scaling_pass(entries: list[Entry], plan: Plan, progress: bool = True) -> dict:
    """Frames per second against resolution and against ``max_points``, one thread, full tracker."""
    from tqdm import tqdm  # noqa: PLC0415

    source, desc, resolutions = _scaling_source(entries, plan)
    full = TrackerConfig.preset("full")
    out = {"source": desc, "resolution": [], "points": []}
    runs = [("resolution", r, full) for r in resolutions]
    mid = min(resolutions, key=lambda r: abs(r[0] - 320))
    runs += [("points", mid, replace(full, max_points=n)) for n in plan.points]
    out["points_resolution"] = f"{mid[0]}x{mid[1]}"
    with _OneThread():
        _warm_up(source, full)
        for kind, (w, _h), config in tqdm(runs, desc="scaling pass", unit="run", file=sys.stderr,
                                          disable=not progress):  # fmt: skip
            factor = source.width // w
            seq = subsample(source, factor)
            dt, _, joints = _time_track(seq, config, plan.timing_repeats)
            acc = metrics.accuracy(metrics.joint_errors(joints, seq.joints), THRESHOLD_M)
            row = {"fps": len(seq) / float(dt.sum()), "accuracy": acc}
            if kind == "resolution":
                out["resolution"].append({"width": seq.width, "height": seq.height, **row})
            else:
                out["points"].append({"max_points": config.max_points, **row})
    return out


# ---------------------------------------------------------------------------------------- the run
def detector_pass(entries: list[Entry], seqs: dict, config: TrackerConfig, progress: bool = True) -> dict:
    """The body-part detector alone on every sequence, in this process, one thread.

    Returns
    -------
    dict with, pooled over the sequences, ``average_precision`` (every joint with known truth) and
    ``average_precision_visible`` (only the joints the camera sees,
    :func:`.detection_metrics.joint_visibility`) as :func:`.detection_metrics.joint_average_precision`
    gives them; ``accuracy`` and ``mean_error_m`` of the per-frame baseline (each joint's most
    confident detection); ``fps`` and ``stage_ms`` of the detector; ``per_sequence``: name ->
    mean AP, baseline accuracy, and ``recall`` / ``precision`` of the detections the tracker uses
    (each joint's most confident one at ``config.detection_min_confidence`` or more, right within
    the threshold)
    """
    from ..detector import Detector  # noqa: PLC0415
    from ..tracker.tracker import detector_model  # noqa: PLC0415
    from .detection_metrics import joint_average_precision, joint_visibility  # noqa: PLC0415
    from .per_frame import detect_sequence, detections_track  # noqa: PLC0415

    model = detector_model(config.detector_model)
    all_det, all_gt, all_vis, est, per_seq, steady_rows = [], [], [], [], {}, []
    elapsed, frames = 0.0, 0
    stage: dict = {}
    for e in tqdm(entries, desc="detector alone", unit="seq", file=sys.stderr, disable=not progress, leave=False):
        seq = seqs[e.name]
        detector = Detector(model, seq.intrinsics)
        first = seq.frame(0)
        detector.detect(first.depth_mm, first.mask)  # compile (or load) the kernels first
        dets, timing = detect_sequence(seq, detector)
        used = [d[d[:, 4] >= config.detection_min_confidence] for d in dets]
        score = joint_average_precision(used, seq.joints)
        joints = detections_track(used).joints
        per_seq[e.name] = {"average_precision": joint_average_precision(dets, seq.joints)["mean"],
                           "accuracy": metrics.accuracy(metrics.joint_errors(joints, seq.joints)),
                           "recall": score["recall"], "precision": score["precision"]}  # fmt: skip
        all_det += dets
        steady_rows.append((detections_track(dets).joints, seq.joints, None))
        all_gt.append(seq.joints)
        all_vis.append(joint_visibility(seq.joints, seq.depth_mm, seq.intrinsics))
        est.append(detections_track(dets).joints)
        elapsed += len(seq) / timing["fps"]
        frames += len(seq)
        for k, v in timing["stage_ms"].items():
            stage[k] = stage.get(k, 0.0) + v * len(seq)
    gt = np.concatenate(all_gt)
    s = summarize(np.concatenate(est), gt)
    return {
        "average_precision": joint_average_precision(all_det, gt),
        "average_precision_visible": joint_average_precision(all_det, gt, visible=np.concatenate(all_vis)),
        "accuracy": s["accuracy"],
        "per_joint": s["per_joint"],
        "mean_error_m": s["mean_error_m"],
        "fps": frames / elapsed if elapsed > 0 else float("inf"),
        "stage_ms": {k: v / frames for k, v in stage.items()},
        "model": model.meta,
        "per_sequence": per_seq,
        "steadiness": pooled_steadiness(steady_rows),
    }


def run_experiments(data_dir: str | os.PathLike, out_dir: str | os.PathLike, split: str = "test",
                    quick: bool = False, n_jobs: int | None = None, dask_address: str | None = None,
                    progress: bool = True, command: str | None = None, plan: Plan | None = None) -> dict:  # fmt: skip
    """Run the paper's experiments on one split of a benchmark and write the report.

    Parameters
    ----------
    data_dir : benchmark folder (see :func:`load_benchmark`)
    out_dir : folder for ``report.md``, its PNGs and ``results.json`` (created)
    split : "test" (default) or "tune"
    quick : bool, the reduced :data:`QUICK_PLAN` (for tests) instead of :data:`FULL_PLAN`
    n_jobs : int or None, local worker processes (default all cores)
    dask_address : str or None, run the tracking jobs on this ``dask.distributed`` scheduler
    progress : bool, progress bars on stderr
    command : str or None, the command line recorded in the report
    plan : Plan or None, overrides ``quick``

    Returns
    -------
    results : dict, as written to ``results.json``
    """
    if split not in ("test", "tune"):
        raise InputError("--split", f"'{split}', expected test or tune")
    plan = plan or (QUICK_PLAN if quick else FULL_PLAN)
    entries = load_benchmark(data_dir, split)[: plan.max_sequences]
    seqs = {e.name: load_sequence_npz(e.path) for e in entries}
    for e in entries:
        s = seqs[e.name]
        if s.joints is None or s.mask is None:
            raise InputError(e.path, "field joints or mask missing, expected a benchmark sequence with both")
        if plan.frames is not None and plan.frames < len(s):
            seqs[e.name] = s.subsequence(0, plan.frames)
    truths = {name: s.joints for name, s in seqs.items()}

    # Phase 1: Fig. 4 and Fig. 6, every sequence with every distinct configuration.
    full = TrackerConfig.preset("full")
    variants = {"full": full, "no_detector": full.with_(detections=False), "aicp": TrackerConfig.preset("aicp")}
    combos = component_configs()
    # the person's own body: the full tracker with and without shape adaptation
    shape_pair = {flag: full.with_(shape_adaptation=flag) for flag in (False, True)}
    configs = list(dict.fromkeys([*variants.values(), *(c["config"] for c in combos), *shape_pair.values()]))
    jobs = [Job(e.path, cfg, plan.frames) for e in entries for cfg in configs]
    done = run_jobs(jobs, n_jobs, dask_address, progress, desc="tracking (Fig. 4, 6)")
    track = {(j.path, j.config): r.joints for j, r in zip(jobs, done)}
    lost = {(j.path, j.config): r.lost for j, r in zip(jobs, done)}

    def joints_of(config):
        return [track[(e.path, config)] for e in entries]

    fig4 = {"accuracy": {}, "per_joint": {}, "mean_error_m": {}, "accuracy_vs_threshold": {}}
    fig4["accuracy_vs_threshold"]["thresholds_m"] = list(plan.thresholds_m)
    for name, cfg in variants.items():
        s = summarize(*_pooled(joints_of(cfg), list(truths.values())), plan.thresholds_m)
        fig4["accuracy"][name] = s["accuracy"]
        fig4["per_joint"][name] = s["per_joint"]
        fig4["mean_error_m"][name] = s["mean_error_m"]
        fig4["accuracy_vs_threshold"][name] = s["accuracy_vs_threshold"]
    # jitter and lag of each variant (rangetrack.evaluation.jitter), pooled over the sequences
    steadiness = {name: pooled_steadiness([(track[(e.path, cfg)], truths[e.name], lost[(e.path, cfg)])
                                           for e in entries]) for name, cfg in variants.items()}

    fig6 = {"combinations": []}
    for c in combos:
        s = summarize(*_pooled(joints_of(c["config"]), list(truths.values())))
        fig6["combinations"].append({k: c[k] for k in SWITCHES} | {"accuracy": s["accuracy"],
                                                                  "mean_error_m": s["mean_error_m"]})

    fig6["shape_adaptation"] = []
    for flag, cfg in shape_pair.items():
        s = summarize(*_pooled(joints_of(cfg), list(truths.values())))
        per_seq = {e.name: metrics.accuracy(metrics.joint_errors(track[(e.path, cfg)], truths[e.name]), THRESHOLD_M)
                   for e in entries}
        fig6["shape_adaptation"].append({"shape_adaptation": flag, "accuracy": s["accuracy"],
                                         "mean_error_m": s["mean_error_m"], "per_sequence": per_seq})

    per_sequence = []
    for e in entries:
        gt = truths[e.name]
        row = {"name": e.name, "motion": e.motion or "-", "sensor": e.sensor or "-", "frames": len(gt),
               "fps": float(seqs[e.name].fps), "frame_error_m": {}}  # fmt: skip
        for name, cfg in variants.items():
            est = track[(e.path, cfg)]
            s = summarize(est, gt)
            joint_err = metrics.joint_errors(est, gt)
            err = metrics.per_frame_error(joint_err)
            # A frame with truth but no estimate (person not found yet) is off, not unknown.
            err[np.isnan(err) & ~np.isnan(joint_err).all(axis=1)] = np.inf
            row["frame_error_m"][name] = [None if not np.isfinite(v) else round(float(v), 6) for v in err]
            eps = loss_episodes(err)
            row[name] = {"accuracy": s["accuracy"], "mean_error_m": s["mean_error_m"], "episodes": eps,
                         "frames_off": int(sum(x["frames"] for x in eps))}  # fmt: skip
        per_sequence.append(row)

    # Phase 2: Fig. 5 right on the sequence the full tracker finds hardest.
    hardest = min(per_sequence, key=lambda r: r["full"]["accuracy"])
    h_entry = next(e for e in entries if e.name == hardest["name"])
    seed = (plan.seed * 1_000_003 + zlib.crc32(h_entry.name.encode())) % (2**32)
    # the paper's study: the tracker without the real detector, fed simulated detections
    no_det = variants["no_detector"]
    det_jobs = [Job(h_entry.path, no_det, plan.frames, DetectorSpec(r, p, seed))
                for r in plan.recall if r > 0 for p in plan.precision]  # fmt: skip
    det_done = run_jobs(det_jobs, n_jobs, dask_address, progress, desc="detector study (Fig. 5)")
    det_acc = {(j.detector.recall, j.detector.precision): r.joints for j, r in zip(det_jobs, det_done)}
    gt = truths[h_entry.name]
    grid = []
    for r in plan.recall:
        # Recall 0 detects nothing: the run is the full tracker's own, whatever the precision.
        grid.append([hardest["no_detector"]["accuracy"] if r == 0 else
                     metrics.accuracy(metrics.joint_errors(det_acc[(r, p)], gt), THRESHOLD_M)
                     for p in plan.precision])  # fmt: skip
    fig5_detectors = {"sequence": h_entry.name, "why": "lowest full-tracker accuracy of the set", "seed": seed,
                      "recall": list(plan.recall), "precision": list(plan.precision), "accuracy": grid,
                      "no_detections": hardest["no_detector"]["accuracy"]}  # fmt: skip

    # The real detector: alone, frame by frame, on every sequence (section 5.2), and its point
    # on the grid above (its recall and precision on the hardest sequence, and full's accuracy there).
    detector_alone = detector_pass(entries, seqs, full, progress)
    real = detector_alone["per_sequence"][h_entry.name]
    fig5_detectors["real_detector"] = {"recall": real["recall"], "precision": real["precision"],
                                       "accuracy": hardest["full"]["accuracy"]}  # fmt: skip

    # Timing, after every accuracy job, in this process alone.
    timed = entries[: plan.timing_sequences]
    timing_seqs = [seqs[e.name].subsequence(0, min(len(seqs[e.name]), plan.timing_frames or len(seqs[e.name])))
                   for e in timed]  # fmt: skip
    fig5_timing = timing_pass(timing_seqs, variants, plan.timing_repeats, progress)
    fig5_timing["sequences"] = [e.name for e in timed]
    scaling = scaling_pass(entries, plan, progress)

    acc = fig4["accuracy"]
    err_full, err_aicp = 1.0 - acc["full"], 1.0 - acc["aicp"]
    fig4["accuracy"]["detector"] = detector_alone["accuracy"]
    fig4["mean_error_m"]["detector"] = detector_alone["mean_error_m"]
    results = {
        "generator": "rangetrack experiments",
        "command": command or f"rangetrack experiments --data {data_dir} --out {out_dir} --split {split}"
        + (" --quick" if quick else ""),
        "data": str(data_dir),
        "code": _code_version(),
        "split": split,
        "quick": bool(quick),
        "plan": asdict(plan),
        "threshold_m": THRESHOLD_M,
        "configs": {name: asdict(cfg) for name, cfg in variants.items()},
        "sequences": [{"name": e.name, "motion": e.motion, "sensor": e.sensor, "seed": e.seed, "body": e.body,
                       "frames": len(truths[e.name])} for e in entries],  # fmt: skip
        "headline": {
            "accuracy": dict(acc),
            "mean_error_m": dict(fig4["mean_error_m"]),
            "error_reduction_vs_aicp": (err_aicp - err_full) / err_aicp if err_aicp > 0 else float("nan"),
            "fps": dict(fig5_timing["fps"]) | {"detector": detector_alone["fps"]},
            "steadiness": steadiness | {"detector": detector_alone["steadiness"]},
        },
        "fig4": fig4,
        "fig5_timing": fig5_timing,
        "fig5_detectors": fig5_detectors,
        "fig6": fig6,
        "detector": detector_alone,
        "per_sequence": per_sequence,
        "scaling": scaling,
        "paper": PAPER,
    }
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_report(results, out)
    with atomic_path(out / "results.json") as tmp:
        tmp.write_text(json.dumps(results, indent=1, allow_nan=True) + "\n")
    return results
