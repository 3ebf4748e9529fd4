"""``rangetrack eval SEQ --json``: track a sequence with ground truth and print the evaluation JSON.

Standard output carries exactly one JSON object (FORMAT.md); progress goes to standard error.
``fps`` counts tracked frames per second of the tracking thread's CPU time (so that other work
on a shared machine does not count), after a warm-up that compiles the kernels, with loading
excluded; ``stage_ms`` comes from a second, instrumented pass (wall clock per stage).
"""

from __future__ import annotations

import dataclasses
import json
import os
from time import thread_time

import numpy as np

from ..errors import InputError
from ..io import collect, open_sequence
from ..io.conventions import CONVENTIONS, get_convention
from ..io.skeleton_csv import load_reference_joints
from ..tracker import STAGES, track_sequence, warm_up
from . import _batch
from ._batch import add_batch_arguments
from ._common import add_intrinsics, declare_io, read_options
from ._help import examples
from ._progress import show_progress
from ._smoothing import add_smoothing_args, smoothing_from_args
from ._tracking import add_people_argument, add_tracker_arguments, config_from_args, detector_from_args, variant_label


def register(sub) -> None:
    p = sub.add_parser("eval", help="track a sequence with ground truth and print accuracy, fps and stage times",
                       epilog=examples("rangetrack eval seq.npz --json", "rangetrack eval seq.npz --variant aicp --no-progress",
                                       "rangetrack eval recording/ --reference kinect_body.csv --from kinect-v2 --json",
                                       "rangetrack eval people.npz --people 2 --json",
                                       "rangetrack eval seq.npz --smooth holt --smooth-params interaction --json",
                                       "rangetrack eval recordings/ --json --jobs 2"))
    p.add_argument("sequence", nargs="+", metavar="IN", help="sequence .npz file (with ground-truth joints) or any "
                   "readable recording; several, glob patterns or folders of recordings: one line each, then the "
                   "pooled figures (docs/batch.md)")
    add_tracker_arguments(p)
    add_people_argument(p)
    add_smoothing_args(p)
    p.add_argument("--reference", metavar="FILE", help="score against these joints instead of the sequence's: "
                   "a track .npz/.csv of ours, or another tracker's skeleton CSV with --from")
    p.add_argument("--from", dest="from_", metavar="CONVENTION",
                   help=f"--reference is in this tracker's convention: {'|'.join(CONVENTIONS)} (docs/conventions.md)")
    p.add_argument("--json", action="store_true", help="print the evaluation JSON of FORMAT.md (the only output)")
    add_batch_arguments(p, tracks=False)
    add_intrinsics(p)
    declare_io(p, reads={"sequence": "SEQUENCE", "reference": "--reference", "detector": "--detector"}, writes={})
    p.set_defaults(func=run)


def single_thread() -> None:
    """Hold OpenCV to one thread (numba kernels are single-threaded already)."""
    import cv2  # noqa: PLC0415

    cv2.setNumThreads(1)


def evaluate_sequence(seq, cfg, progress: bool = False, poses: list | None = None) -> dict:
    """Track ``seq`` (an ArraySequence with joints) and return the evaluation dict (without names)
    and, under ``"track"``, the track; ``poses`` receives the instrumented pass's poses."""
    from ..evaluation.metrics import evaluate  # noqa: PLC0415
    from ..evaluation.visibility import visibility_summary  # noqa: PLC0415

    single_thread()
    first = seq.frame(0)
    mask0 = first.mask if first.mask is not None else np.zeros(first.depth_mm.shape, bool)
    # compile (or load the cached) kernels of the timed and the instrumented pass first
    warm_up(cfg, seq.intrinsics, first.depth_mm, mask0)
    t0 = thread_time()
    track = track_sequence(seq, cfg, progress=progress)
    elapsed = thread_time() - t0
    poses = [] if poses is None else poses
    track_sequence(seq, cfg.with_(timing=True), poses=poses)
    stage_ms = {s: 1000.0 * float(np.mean([p.timings.get(s, 0.0) for p in poses])) for s in STAGES}
    if not cfg.jumps:
        stage_ms.pop("proposals")
    for name in ("zsurface", "silhouette"):
        if not getattr(cfg, name):
            stage_ms.pop(name)
    if not cfg.self_collision:
        stage_ms.pop("collision")
    out = evaluate(track.joints, seq.joints)
    out.update(visibility_summary(track.joints, seq.joints, track.states(), seq.extras.get("joint_visible")))
    out["fps"] = len(seq) / elapsed if elapsed > 0 else float("inf")
    out["stage_ms"] = stage_ms
    out["track"] = track
    return out


def open_for_eval(path: str, need_joints: bool = True, read: dict | None = None):
    """The recording at ``path``, read whole (``read``: keyword arguments of
    :func:`rangetrack.io.open_sequence`, :func:`._common.read_options`); InputError without frames
    or (``need_joints``) ground truth."""
    seq = open_sequence(path, **(read or {}))
    if need_joints and not seq.has_joints:
        raise InputError(path, "joints missing, expected ground-truth joints to evaluate against")
    seq = collect(seq)
    if len(seq) == 0:
        raise InputError(path, "depth has no frames, expected at least one")
    return seq


def steadiness_figures(result: dict, truth: np.ndarray, smoothing, fps: float, tracked: bool = True) -> dict:
    """The evaluation's jitter and lag (:func:`rangetrack.evaluation.jitter.steadiness`) of
    ``result["track"]``, smoothed first when ``smoothing`` is on: ``result`` then takes the
    smoothed track and its accuracy figures, and the raw track's figures go under ``raw``.

    ``tracked``: the track's lost frames (NaN objective) are frames without a pose (False for the
    per-frame detector, whose objective is always NaN)."""
    from ..evaluation.jitter import steadiness  # noqa: PLC0415
    from ..evaluation.metrics import evaluate  # noqa: PLC0415
    from ..filters import smooth_track  # noqa: PLC0415

    raw = result["track"]
    lost = raw.lost if tracked else None
    out = {}
    if smoothing.enabled:
        raw_steady = steadiness(raw.joints, truth, lost)
        out["smoothing"] = smoothing.to_dict(fps)
        out["raw"] = {"accuracy": result["accuracy"], "mean_error_m": result["mean_error_m"],
                      "jitter": {k: v for k, v in raw_steady["jitter"].items() if k != "per_joint"},
                      "lag_frames": raw_steady["lag_frames"]}
        track = smooth_track(raw, smoothing, fps)
        result.update(evaluate(track.joints, truth))
        result["track"] = track
    out.update(steadiness(result["track"].joints, truth, lost))
    return _finite_or_null(out)


def evaluate_recording(seq, name: str, variant: str, cfg, smoothing, detector=None, progress: bool = False):
    """Evaluate one recording (an ArraySequence with ground truth) as ``rangetrack eval`` does.

    Parameters
    ----------
    seq : ArraySequence, its ``joints`` the truth to score against
    name, variant : the summary's ``sequence`` and ``variant``
    cfg : TrackerConfig
    smoothing : Smoothing, ``--smooth``
    detector : Detector or None, the body-part detector alone, frame by frame (``--variant detector``)
    progress : bool

    Returns
    -------
    summary : dict, the evaluation JSON of FORMAT.md
    result : dict, :func:`evaluate_sequence`'s (the detector's) figures and, under ``"track"``,
        the track scored (the smoothed one with ``--smooth``)
    """
    if detector is not None:
        from ..evaluation.per_frame import evaluate_detector  # noqa: PLC0415

        result = evaluate_detector(seq, detector, progress=progress)
    else:
        result = evaluate_sequence(seq, cfg, progress=progress)
    steady = steadiness_figures(result, seq.joints, smoothing, seq.fps or 30.0, tracked=detector is None)
    keys = ("frames", "accuracy", "per_joint", "mean_error_m", "fps", "stage_ms")
    states = {k: result[k] for k in ("accuracy_tracked", "accuracy_visible", "joint_state") if k in result}
    return {"sequence": name, "variant": variant, **{k: result[k] for k in keys}, **steady, **states}, result


def run(args) -> int:
    if args.from_ and not args.reference:
        raise InputError("--from", "only used with --reference FILE")
    if _batch.wanted(args.sequence):
        return _batch.run_eval(args, config_from_args(args), variant_label(args))
    args.sequence = args.sequence[0]
    smoothing = smoothing_from_args(args)
    convention = get_convention(args.from_, "--from") if args.from_ else None
    seq = open_for_eval(args.sequence, need_joints=not args.reference, read=read_options(args))
    if args.reference:
        reference, _ = load_reference_joints(args.reference, convention)
        if len(reference) != len(seq):
            raise InputError(args.reference, f"has {len(reference)} frames, expected {len(seq)} like the sequence")
        seq = dataclasses.replace(seq, joints=reference)
    cfg = config_from_args(args)
    if args.people != 1:
        return _run_people(args, seq, cfg, smoothing)
    detector = None
    if args.variant == "detector":
        if smoothing.enabled:
            raise InputError("--smooth", "not used with --variant detector (frames detected one by one, not a track)")
        detector = detector_from_args(args, seq.intrinsics)
    name = seq.name or os.path.splitext(os.path.basename(args.sequence))[0]
    summary, _ = evaluate_recording(seq, name, variant_label(args), cfg, smoothing, detector, show_progress(args))
    print_summary(summary, args.json)
    return 0


def print_summary(summary: dict, as_json: bool) -> None:
    """The evaluation on standard output: the JSON object in one line (``--json``) or sentences."""
    if as_json:
        print(json.dumps(_finite_or_null(summary), allow_nan=False), flush=True)
        return
    states = ""
    if "accuracy_tracked" in summary:
        states = f", over the tracked joints {summary['accuracy_tracked']:.3f}"
    if "joint_state" in summary:
        js = summary["joint_state"]
        states += (f"; states against visibility: tracked precision {js['tracked_precision']:.3f} recall "
                   f"{js['tracked_recall']:.3f}, inferred precision {js['inferred_precision']:.3f} recall "
                   f"{js['inferred_recall']:.3f}")  # fmt: skip
    jit = summary["jitter"]
    smoothing = summary.get("smoothing")
    smoothed = f", smoothed {smoothing['method']} {smoothing['preset'] or 'custom'}" if smoothing else ""
    print(f"{summary['sequence']} [{summary['variant']}{smoothed}]: accuracy {summary['accuracy']:.3f}{states}, "
          f"mean error {summary['mean_error_m'] * 100:.1f} cm, {summary['fps']:.0f} fps over {summary['frames']} frames")
    print(f"  jitter (2nd difference): median {mm_text(jit['median_mm'])}, 95th percentile {mm_text(jit['p95_mm'])} "
          f"(truth {mm_text(jit['truth_median_mm'])}, {mm_text(jit['truth_p95_mm'])}); lag {frames_text(summary['lag_frames'])}")
    if smoothing:
        raw = summary["raw"]
        print(f"  raw (before smoothing): accuracy {raw['accuracy']:.3f}, jitter median {mm_text(raw['jitter']['median_mm'])}, "
              f"95th percentile {mm_text(raw['jitter']['p95_mm'])}; lag {frames_text(raw['lag_frames'])}", flush=True)


def mm_text(v) -> str:
    return "n/a" if v is None else f"{v:.1f} mm"


def frames_text(v) -> str:
    return "n/a" if v is None else f"{v:.2f} frames"


def evaluate_people_sequence(seq, cfg, max_people: int | None, progress: bool = False, smoothing=None) -> dict:
    """Track every person of ``seq`` (an ArraySequence with ground truth) and score it with
    :func:`rangetrack.evaluation.people.evaluate_people`; adds ``fps`` (frames per second of the
    tracking thread's CPU time, after a warm-up pass on the first frames) and ``track``.

    The ground truth is the sequence's people (a single-person file: its one person, id 0);
    person-frames mostly hidden by someone else (under a quarter of the person's pixels in
    sight, from a synthetic sequence's ``people_visible_px`` / ``people_unoccluded_px``) are
    left out (:func:`~rangetrack.evaluation.people.ignore_hidden`).  ``smoothing``
    (:class:`rangetrack.filters.Smoothing` or None) filters the track before it is scored.
    """
    from ..evaluation.people import evaluate_people, ignore_hidden  # noqa: PLC0415
    from ..tracker.multi import track_people  # noqa: PLC0415

    single_thread()
    track_people(seq.subsequence(0, min(len(seq), 5)), cfg, max_people)  # compile or load the kernels
    t0 = thread_time()
    track = track_people(seq, cfg, max_people, progress=progress)
    elapsed = thread_time() - t0
    if smoothing is not None:
        from ..filters import smooth_track  # noqa: PLC0415

        track = smooth_track(track, smoothing, seq.fps or 30.0)
    if seq.person_ids is not None:
        gt_ids, gt = seq.person_ids, seq.people_joints
    else:
        gt_ids, gt = np.array([0]), seq.joints[:, None]
    if track.person_ids is not None:
        pred_ids, pred = track.person_ids, track.people_joints
    else:
        pred_ids, pred = np.array([0]), track.joints[:, None]
    ignore = None
    ex = seq.extras
    if "people_visible_px" in ex and "people_unoccluded_px" in ex:
        ignore = ignore_hidden(ex["people_visible_px"], ex["people_unoccluded_px"])
    states = visible = None
    if track.person_ids is not None and track.people_joint_state is not None:
        states = track.people_joint_state
    elif track.person_ids is None and track.joint_state is not None:
        states = track.joint_state[:, None]
    if states is not None and seq.person_ids is not None and seq.people_mask is not None:
        from ..evaluation.people import people_joint_visibility  # noqa: PLC0415

        visible = people_joint_visibility(gt, seq.people_mask, seq.depth_mm, seq.intrinsics)
    out = evaluate_people(pred_ids, pred, gt_ids, gt, gt_ignore=ignore, pred_states=states, gt_visible=visible)
    out["fps"] = len(seq) / elapsed if elapsed > 0 else float("inf")
    out["track"] = track
    return out


def _run_people(args, seq, cfg, smoothing) -> int:
    """``eval --people N|auto``: per-person accuracy, MOTA, IDF1, identity switches, fps."""
    if args.variant == "detector":
        raise InputError("--people", "the detector variant tracks one person, expected --people 1 with it")
    result = evaluate_people_sequence(seq, cfg, args.people, progress=show_progress(args), smoothing=smoothing)
    result.pop("track")
    summary = {
        "sequence": seq.name or os.path.splitext(os.path.basename(args.sequence))[0],
        "variant": variant_label(args),
        "people": "auto" if args.people is None else args.people,
        "frames": len(seq),
        **{k: v for k, v in result.items() if k not in ("id_assignment", "per_person")},
        "id_assignment": {str(k): v for k, v in result["id_assignment"].items()},
        "per_person": {str(k): v for k, v in result["per_person"].items()},
    }
    if smoothing.enabled:
        summary["smoothing"] = smoothing.to_dict(seq.fps or 30.0)
    if args.json:
        print(json.dumps(_finite_or_null(summary), allow_nan=False))
        return 0
    per = ", ".join(f"{pid} {v['accuracy']:.3f}" for pid, v in summary["per_person"].items())
    reent = (f", re-entries with the same id {summary['reentries_same_id']}/{summary['reentries']}"
             if summary["reentries"] else "")
    print(f"{summary['sequence']} [{summary['variant']}, people {summary['people']}]: accuracy {summary['accuracy']:.3f} "
          f"(per person: {per}), MOTA {summary['mota']:.3f}, IDF1 {summary['idf1']:.3f}, {summary['idsw']} identity "
          f"switches, {summary['misses']} missed and {summary['false_positives']} false person-frames{reent}, "
          f"{summary['fps']:.0f} fps over {summary['frames']} frames")
    return 0


def _finite_or_null(obj):
    """``obj`` with every NaN or infinite float replaced by None (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {k: _finite_or_null(v) for k, v in obj.items()}
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj
