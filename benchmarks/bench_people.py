"""The multi-person split: identity, per-person accuracy against the same motion alone, speed.

Usage: ``python benchmarks/bench_people.py [SET_DIR] [--oracle] [--frames N] [--only TEXT]
[--max-people N|auto] [--min-visible 0.25] [--alone-segment] [--segment] [--visible-px 800]
[--stages] [--cpu] [--no-alone] [--json OUT]``

``SET_DIR`` is a folder written by ``rangetrack synth --benchmark`` (default out/bench): every
sequence of ``SET_DIR/people`` is tracked with ``rangetrack.tracker.multi.track_people`` and
scored with :func:`rangetrack.evaluation.people.evaluate_people` (MOTA, IDF1, identity switches,
misses, false positives, re-entries with the same id); each of its people is also tracked alone
(``SET_DIR/people_alone/<name>_p<id>.npz``: the same camera, scene, subject and motion, nobody
else) by the single-person tracker, and the person's accuracy among the others is divided by
their accuracy alone, over the same frames. The issue's figures: that ratio at least 0.95 for
every person, no identity switch on ``crossing`` and ``passing_behind``, 90 % of re-entries
with the same id, 200 fps with two people at 320x240 (issue 27).

Person-frames where a person is mostly hidden by another (under ``--min-visible`` of their
pixels in sight, from the sequence's ``people_visible_px`` / ``people_unoccluded_px``) or barely
in view (fewer pixels than ``--min-px-fraction`` of the image) are left out of the scores
(neither missed nor false, not in the accuracy): no tracker sees a person who is not in the
image. Identity switches across those frames still count.

``--oracle`` scores the ground truth itself as the prediction (under other ids), a check of the
split and of the scoring: it must give MOTA 1, IDF1 1, no switch, every re-entry kept and every
ratio 1. Also printed: each person's accuracy over the frames where at least ``--visible-px`` of
its pixels are in sight (the issue's figure for a walker behind someone: 0.85), and the people's
per-joint states (``people_joint_state``) against each person's visible joints
(:func:`rangetrack.evaluation.people.people_joint_visibility`). ``--stages`` times the
multi-person tracker stage by stage (ms a frame: the segmentation's steps, the trackers', the
body signature, the rest), best with ``--no-alone`` (the people alone not tracked: no ratios).
Without ``rangetrack.tracker.multi`` (before the multi-person tracker is merged) the
script says so and stops, unless ``--oracle``. Timings are wall-clock (``--cpu``: the
process's CPU time) on one thread, after a warm-up of five frames (numba compilation) that is not timed.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

RATIO_GOAL = 0.95
REENTRY_GOAL = 0.90
VISIBLE_GOAL = 0.85
FPS_GOAL = 200.0


def _entries(root: Path) -> list[dict]:
    manifest = root / "people" / "manifest.json"
    if manifest.exists():
        return json.loads(manifest.read_text())["sequences"]
    out = []
    for path in sorted((root / "people").glob("*.npz")):
        alone = sorted((root / "people_alone").glob(f"{path.stem}_p*.npz"))
        out.append({"name": path.stem, "file": f"people/{path.name}", "scenario": path.stem.split("_n")[0][7:],
                    "alone": [f"people_alone/{a.name}" for a in alone]})  # fmt: skip
    return out


def _multi_tracker():
    """``track_people`` of the multi-person tracker, or None when it is not there."""
    try:
        from rangetrack.tracker.multi import track_people  # noqa: PLC0415
    except ImportError:
        return None
    return track_people


def _pred_arrays(track) -> tuple[np.ndarray, np.ndarray]:
    """(ids (Q,), joints (T, Q, 15, 3)) of a track, single- or multi-person."""
    if getattr(track, "person_ids", None) is not None:
        return np.asarray(track.person_ids), np.asarray(track.people_joints, dtype=np.float64)
    return np.array([0]), np.asarray(track.joints, dtype=np.float64)[:, None]


def _pred_states(track) -> np.ndarray | None:
    """(T, Q, 15) the track's per-joint states (None without them)."""
    if getattr(track, "person_ids", None) is not None:
        return getattr(track, "people_joint_state", None)
    return None if getattr(track, "joint_state", None) is None else np.asarray(track.joint_state)[:, None]


#: The stages timed with ``--stages`` (``(class path, method)``, each's time includes those below it).
STAGES = (
    ("rangetrack.tracker.multi:MultiTracker", "step", "frame"),
    ("rangetrack.segmentation.people:PeopleSegmenter", "__call__", "segmentation"),
    ("rangetrack.segmentation.people:PeopleSegmenter", "split", "segmentation (given mask)"),
    ("rangetrack.segmentation.segmenter:Segmenter", "_analyse", "  scene steps"),
    ("rangetrack.segmentation.people:PeopleSegmenter", "_owners", "  owners"),
    ("rangetrack.segmentation.segmenter:Segmenter", "_grow", "    growing"),
    ("rangetrack.segmentation.people:PeopleSegmenter", "_label_pixels", "  labels"),
    ("rangetrack.segmentation.people:PeopleSegmenter", "_clean", "  cleaning"),
    ("rangetrack.segmentation.segmenter:Segmenter", "_learn", "  background"),
    ("rangetrack.tracker.tracker:Tracker", "step", "trackers"),
    ("rangetrack.tracker.tracker:Tracker", "_detect", "  detector"),
    ("rangetrack.tracker.preprocess:", "preprocess", "  preprocess"),
    ("rangetrack.tracker.search:Searcher", "search", "  search"),
    ("rangetrack.tracker.multi:MultiTracker", "_measure", "body signature"),
)


def _time_stages(totals: dict, clock=time.perf_counter) -> None:
    """Wrap the functions of :data:`STAGES` so that each call adds its time by ``clock`` (wall
    clock, or with ``--cpu`` the process's CPU time) to ``totals[label]`` (seconds); for ``--stages``."""
    import functools  # noqa: PLC0415
    import importlib  # noqa: PLC0415

    for path, name, label in STAGES:
        mod_name, cls_name = path.split(":")
        mod = importlib.import_module(mod_name)
        owner = getattr(mod, cls_name) if cls_name else mod
        fn = getattr(owner, name)
        totals.setdefault(label, 0.0)

        def wrapped(*a, _fn=fn, _label=label, **k):
            t0 = clock()
            try:
                return _fn(*a, **k)
            finally:
                totals[_label] += clock() - t0

        functools.update_wrapper(wrapped, fn)
        setattr(owner, name, wrapped)
        if not cls_name:
            # callers that imported the function by name
            import rangetrack.tracker.tracker as tracker_mod  # noqa: PLC0415

            if getattr(tracker_mod, name, None) is fn:
                setattr(tracker_mod, name, wrapped)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("set_dir", nargs="?", default="out/bench")
    ap.add_argument("--oracle", action="store_true", help="score the ground truth as the prediction")
    ap.add_argument("--frames", type=int, default=None, help="first N frames of each sequence")
    ap.add_argument("--only", default=None, help="sequences whose name contains TEXT")
    ap.add_argument("--max-people", default="auto", help="the multi-person tracker's --people (default auto)")
    ap.add_argument("--min-visible", type=float, default=0.25, help="leave out person-frames with less of the "
                    "person in sight (default 0.25)")  # fmt: skip
    ap.add_argument("--segment", action="store_true", help="track the multi-person sequences without their masks: "
                    "the people segmented from the depth alone")
    ap.add_argument("--min-px-fraction", type=float, default=0.001, help="and person-frames with fewer pixels "
                    "in sight than this fraction of the image (default 0.001: 77 at 320x240)")  # fmt: skip
    ap.add_argument("--alone-segment", action="store_true", help="track the alone sequences without their "
                    "mask (segmented like the multi-person tracker must)")  # fmt: skip
    ap.add_argument("--visible-px", type=int, default=800, help="also each person's accuracy over the frames "
                    "with at least this many of its pixels in sight (default 800: the walker behind's figure)")
    ap.add_argument("--stages", action="store_true", help="time the multi-person tracker stage by stage (ms a "
                    "frame; the timers add a little overhead)")
    ap.add_argument("--cpu", action="store_true", help="time by the process's CPU time, not the wall clock "
                    "(fps and --stages: a loaded machine's waiting is not counted)")
    ap.add_argument("--no-alone", action="store_true", help="skip tracking each person alone (no ratios)")
    ap.add_argument("--preset", default="full")
    ap.add_argument("--json", default=None, metavar="OUT", help="also write every figure to OUT (JSON)")
    ap.add_argument("--body", nargs="*", default=[], metavar="FIELD=VALUE",
                    help="the prototype's geometry (BodyGeometry fields of PROTOTYPE_GEOMETRY), or xml: the XML's body")
    args = ap.parse_args()
    if args.body:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from _fields import parse_body, use_prototype  # noqa: PLC0415  (benchmarks/_fields.py)

        use_prototype(parse_body(args.body))

    from rangetrack.evaluation.metrics import joint_errors  # noqa: PLC0415
    from rangetrack.evaluation.people import evaluate_people, ignore_hidden  # noqa: PLC0415

    try:  # (an older checkout has no per-person states: scored without them)
        from rangetrack.evaluation.people import people_joint_visibility  # noqa: PLC0415
    except ImportError:
        people_joint_visibility = None
    from rangetrack.io import load_sequence_npz  # noqa: PLC0415
    from rangetrack.tracker import TrackerConfig, track_sequence  # noqa: PLC0415

    root = Path(args.set_dir)
    entries = [e for e in _entries(root) if args.only is None or args.only in e["name"]]
    if not entries:
        print(f"{root}/people: no multi-person sequences, expected `rangetrack synth --benchmark {root}`")
        return 2
    track_people = None if args.oracle else _multi_tracker()
    if track_people is None and not args.oracle:
        print("rangetrack.tracker.multi.track_people not found: the multi-person tracker is not in this "
              "checkout yet; nothing to score (run with --oracle to check the split and the scoring)")  # fmt: skip
        return 0
    cfg = TrackerConfig.preset(args.preset)
    stage_times: dict = {}
    n_tracked = 0
    max_people = None if args.max_people == "auto" else int(args.max_people)
    results = []
    warmed = False
    stage_s = {"load": 0.0, "track": 0.0, "track_alone": 0.0, "evaluate": 0.0}
    clock = time.process_time if args.cpu else time.perf_counter
    print(f"{'sequence':44s} {'P':>2s} {'MOTA':>6s} {'IDF1':>6s} {'IDSW':>4s} {'miss':>5s} {'FP':>5s} "
          f"{'re-entry':>8s} {'fps':>6s}   per person: accuracy among others / alone = ratio")  # fmt: skip
    for e in entries:
        t0 = time.perf_counter()
        seq = load_sequence_npz(root / e["file"])
        if args.frames:
            seq = seq.subsequence(0, min(args.frames, len(seq)))
        stage_s["load"] += time.perf_counter() - t0
        if not args.oracle and not warmed:
            # compile the kernels (numba) outside the timing: a few frames of the first sequence
            track_people(seq.subsequence(0, min(5, len(seq))), cfg, max_people)
            warmed = True
            if args.stages:
                _time_stages(stage_times, clock)
        t0 = clock()
        if args.oracle:
            pred_ids, pred = seq.person_ids + 100, seq.people_joints.copy()
        else:
            run = dataclasses.replace(seq, mask=None, people_mask=None) if args.segment else seq
            track = track_people(run, cfg, max_people)
            pred_ids, pred = _pred_arrays(track)
        track_s = clock() - t0
        stage_s["track"] += track_s
        n_tracked += len(seq)
        t0 = time.perf_counter()
        ignore = ignore_hidden(seq.extras["people_visible_px"], seq.extras["people_unoccluded_px"], args.min_visible,
                               min_px=int(args.min_px_fraction * seq.width * seq.height))  # fmt: skip
        states = None if args.oracle or people_joint_visibility is None else _pred_states(track)
        if states is not None:
            visible = people_joint_visibility(seq.people_joints, seq.people_mask, seq.depth_mm, seq.intrinsics)
            r = evaluate_people(pred_ids, pred, seq.person_ids, seq.people_joints, gt_ignore=ignore,
                                pred_states=states, gt_visible=visible)
        else:
            r = evaluate_people(pred_ids, pred, seq.person_ids, seq.people_joints, gt_ignore=ignore)
        # each person's accuracy where at least --visible-px of its pixels are in sight (the walker behind)
        few = seq.extras["people_visible_px"] < args.visible_px
        r_vis = evaluate_people(pred_ids, pred, seq.person_ids, seq.people_joints, gt_ignore=ignore | few)
        stage_s["evaluate"] += time.perf_counter() - t0
        counted = np.isfinite(seq.people_joints).all(axis=-1).any(axis=-1) & ~ignore
        people = []
        for k, pid in enumerate(seq.person_ids):
            t0 = time.perf_counter()
            acc_alone = float("nan")
            if not args.no_alone:  # (--no-alone: the alone files need not exist)
                alone = load_sequence_npz(root / "people_alone" / f"{e['name']}_p{pid}.npz")
                if args.frames:
                    alone = alone.subsequence(0, min(args.frames, len(alone)))
                if args.oracle:
                    alone_joints = alone.joints
                else:
                    if args.alone_segment:
                        alone.mask = None
                    alone_joints = track_sequence(alone, cfg).joints
                err = joint_errors(alone_joints, alone.joints)[counted[:, k]]
                known = ~np.isnan(err)
                acc_alone = float(np.mean(err[known] <= 0.10)) if known.any() else float("nan")
            stage_s["track_alone"] += time.perf_counter() - t0
            acc = r["per_person"][int(pid)]["accuracy"]
            pp = r["per_person"][int(pid)]
            people.append({"id": int(pid), "motion": str(seq.extras["people_motion"][k]), "accuracy": acc,
                           "accuracy_alone": acc_alone, "ratio": acc / acc_alone if acc_alone > 0 else float("nan"),
                           "frames": pp["frames"], "accuracy_visible_px": r_vis["per_person"][int(pid)]["accuracy"],
                           "frames_visible_px": r_vis["per_person"][int(pid)]["frames"],
                           "hidden_frames": int(np.sum(counted[:, k] & few[:, k])),
                           **{key: pp[key] for key in ("accuracy_tracked", "accuracy_visible", "joint_state")
                              if key in pp}})  # fmt: skip
        fps = len(seq) / track_s if track_s > 0 and not args.oracle else float("nan")
        rate = r["reentry_same_id_rate"]
        re_text = f"{r['reentries_same_id']}/{r['reentries']}" if r["reentries"] else "-"
        per = "  ".join(f"{p['id']}:{p['accuracy']:.3f}/{p['accuracy_alone']:.3f}={p['ratio']:.2f}" for p in people)
        print(f"{e['name']:44s} {seq.n_people:2d} {r['mota']:6.3f} {r['idf1']:6.3f} {r['idsw']:4d} {r['misses']:5d} "
              f"{r['false_positives']:5d} {re_text:>8s} {fps:6.1f}   {per}")  # fmt: skip
        results.append({"name": e["name"], "scenario": e.get("scenario", ""), "n_people": seq.n_people,
                        "frames": len(seq), "resolution": [seq.width, seq.height], "fps": fps,
                        "reentry_same_id_rate": rate, "people": people,
                        **{k: v for k, v in r.items() if k not in ("per_person", "id_assignment")}})  # fmt: skip

    ratios = np.array([p["ratio"] for res in results for p in res["people"]], dtype=np.float64)
    idsw_hard = sum(res["idsw"] for res in results if res["scenario"] in ("crossing", "passing_behind"))
    reentries = sum(res["reentries"] for res in results)
    kept = sum(res["reentries_same_id"] for res in results)
    two = [res["fps"] for res in results if res["n_people"] == 2 and res["resolution"] == [320, 240]]
    gt_total = sum(res["gt_detections"] for res in results)
    errors = sum(res["misses"] + res["false_positives"] + res["idsw"] for res in results)
    print()
    print(f"pooled MOTA {1 - errors / gt_total:.3f} over {gt_total} person-frames; identity switches "
          f"{sum(res['idsw'] for res in results)} (crossing + passing_behind: {idsw_hard}, goal 0)")  # fmt: skip
    print(f"re-entries with the same id: {kept}/{reentries}" + (f" = {kept / reentries:.2f} (goal {REENTRY_GOAL})"
                                                                 if reentries else ""))  # fmt: skip
    if np.isfinite(ratios).any():
        print(f"accuracy among others / alone: min {np.nanmin(ratios):.3f}, median {np.nanmedian(ratios):.3f}; "
              f"{int(np.sum(ratios >= RATIO_GOAL))}/{ratios.size} people at least {RATIO_GOAL}")  # fmt: skip
    vis_acc = [(res["name"], p["id"], p["accuracy_visible_px"]) for res in results for p in res["people"]
               if p["frames_visible_px"] > 0]
    if vis_acc:
        low = [f"{n.replace('people_', '')}:{i} {a:.3f}" for n, i, a in vis_acc if not a >= VISIBLE_GOAL]
        print(f"accuracy where >= {args.visible_px} px in sight: min {min(a for *_, a in vis_acc):.3f}; "
              f"{sum(a >= VISIBLE_GOAL for *_, a in vis_acc)}/{len(vis_acc)} people at least {VISIBLE_GOAL}"
              + (f" (below: {', '.join(low)})" if low else ""))  # fmt: skip
    st = [p for res in results for p in res["people"] if "joint_state" in p]
    if st:
        pairs = np.array([p["joint_state"]["pairs"] for p in st], np.float64)

        def pooled(key, sub=None):
            v = np.array([p[key] if sub is None else p[key][sub] for p in st], np.float64)
            ok = np.isfinite(v) & (pairs > 0)
            return float(np.sum(v[ok] * pairs[ok]) / np.sum(pairs[ok])) if ok.any() else float("nan")

        print(f"per-joint states (people's, matched frames; weighted by pairs): accuracy tracked "
              f"{pooled('accuracy_tracked'):.3f}, visible {pooled('accuracy_visible'):.3f}; tracked precision "
              f"{pooled('joint_state', 'tracked_precision'):.3f}, recall {pooled('joint_state', 'tracked_recall'):.3f}; "
              f"inferred precision {pooled('joint_state', 'inferred_precision'):.3f}, recall "
              f"{pooled('joint_state', 'inferred_recall'):.3f}")  # fmt: skip
    if two and not args.oracle:
        print(f"speed with 2 people at 320x240: {np.mean(two):.1f} fps (goal {FPS_GOAL}; one thread, "
              f"{'CPU time' if args.cpu else 'wall clock'})")
    if args.stages and n_tracked:
        # (the single-person tracks of the people alone are timed too: only the multi-person
        # tracker's frames are, through MultiTracker.step's share of the trackers' time)
        print(f"stages of the multi-person tracker, ms a frame over {n_tracked} frames "
              f"({'CPU time' if args.cpu else 'wall clock'}, nested "
              "stages indented; --no-alone to leave out the alone tracks' share of the trackers):")
        for _, _, label in STAGES:
            if stage_times.get(label):
                print(f"  {label:28s} {1e3 * stage_times[label] / n_tracked:7.3f}")
        frame = stage_times.get("frame", 0.0)
        seg = stage_times.get("segmentation", 0.0) + stage_times.get("segmentation (given mask)", 0.0)
        other = frame - seg - stage_times.get("trackers", 0.0) if args.no_alone else float("nan")
        print(f"  {'bookkeeping (the rest)':28s} {1e3 * other / n_tracked:7.3f}")
    total = sum(stage_s.values())
    print("stages (s): " + ", ".join(f"{k} {v:.1f}" for k, v in stage_s.items()) + f"; total {total:.1f}")
    if args.json:
        Path(args.json).write_text(json.dumps({"oracle": args.oracle, "stage_s": stage_s, "sequences": results},
                                              indent=1, default=float) + "\n")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
