"""The close-range figures of the tracker on the close split (issue 26), per sequence and pooled.

Usage: ``python benchmarks/bench_closerange.py [SET_DIR] [--split close/test] [--preset full]
[--set field=value ...] [--body field=value ...|xml] [--jobs 2] [--json OUT.json] [--tracks DIR | --from-tracks DIR]``

Every sequence of ``SET_DIR/SPLIT`` (``rangetrack synth --benchmark DIR --only close`` writes
``close/tune`` and ``close/test``) is tracked whole; printed per sequence and pooled over the
split's (frame, joint) pairs:

- ``upper``: head, neck, torso, shoulders, elbows and hands within 10 cm (all of them, in view
  or not), per group, and over the visible ones only (``upper_visible``);
- ``reach``: hands at least 15 cm nearer the camera than the torso: within 10 cm, and the
  estimate's hand nearer than the estimate's torso;
- ``inferred|out``: joints out of view that the track marks inferred; ``tracked|visible``:
  visible joints marked tracked (``Track.states()``: a track without states is all tracked);
- ``knee out``: knees out of view whose estimate projects out of the image too;
- ``all``, ``tracked``: every joint, and the joints the track marks tracked, within 10 cm;
- ``h_ratio``: the scale h acquired on the first frame over the true one (the subject's height
  over the prototype's at h = 1); pooled, the median ratio and the median of |ratio - 1|.

With ``--per-joint``, also per joint over the split: the (frame) pairs out of view and those of
them marked tracked, the visible pairs and those of them marked inferred (where the states fail).

Tune on ``close/tune`` only; ``close/test`` is for reporting.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import glob  # noqa: E402
import json  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402
from _fields import parse_body, parse_set, use_prototype  # noqa: E402  (benchmarks/_fields.py, beside this script)

GROUPS = {"head": ("head",), "neck": ("neck",), "torso": ("torso",),
          "shoulders": ("left_shoulder", "right_shoulder"), "elbows": ("left_elbow", "right_elbow"),
          "hands": ("left_hand", "right_hand")}  # fmt: skip


def _run(args: tuple[str, str, dict, str | None, str | None, dict]) -> dict:
    """Track one sequence; the arrays the figures need (the track written to ``tracks`` if given),
    with the prototype of ``--body`` (``use_prototype``)."""
    path, preset, changes, tracks, given, body = args
    os.nice(10)
    use_prototype(body)
    from rangetrack.io import load_sequence_npz, load_track_npz, save_track_npz  # noqa: PLC0415
    from rangetrack.tracker import TrackerConfig, track_sequence  # noqa: PLC0415

    seq = load_sequence_npz(path)
    if given:
        track = load_track_npz(os.path.join(given, os.path.basename(path)))
    else:
        track = track_sequence(seq, TrackerConfig.preset(preset).with_(**changes))
    if tracks:
        save_track_npz(track, os.path.join(tracks, os.path.basename(path)))
    from rangetrack.body import default_body_model  # noqa: PLC0415

    # the acquired scale h over the true one (the subject's height over the prototype's at h = 1)
    h_ratio = float(track.scale[0]) * default_body_model().height / float(seq.extras["subject_height"])
    return {"name": os.path.basename(path)[:-4], "estimate": track.joints, "truth": seq.joints, "h_ratio": h_ratio,
            "state": track.states(), "in_view": seq.extras["joint_in_view"], "visible": seq.extras["joint_visible"],
            "intrinsics": tuple(seq.intrinsics), "size": (seq.width, seq.height)}  # fmt: skip


def figures(runs: list[dict]) -> dict:
    """The figures of the module docstring over ``runs`` (one or several sequences), NaN where none."""
    from rangetrack.camera import Intrinsics  # noqa: PLC0415
    from rangetrack.evaluation.metrics import accuracy, joint_errors  # noqa: PLC0415
    from rangetrack.evaluation.visibility import UPPER_BODY, placed_out_of_view, reaching_hands  # noqa: PLC0415
    from rangetrack.joints import JOINT_INDEX, JOINT_INFERRED, JOINT_TRACKED  # noqa: PLC0415

    err = np.concatenate([joint_errors(r["estimate"], r["truth"]) for r in runs])
    state = np.concatenate([r["state"] for r in runs])
    in_view = np.concatenate([r["in_view"] for r in runs])
    visible = np.concatenate([r["visible"] for r in runs])
    upper = [JOINT_INDEX[n] for n in UPPER_BODY]
    knees = [JOINT_INDEX["left_knee"], JOINT_INDEX["right_knee"]]
    reach = [reaching_hands(r["estimate"], r["truth"]) for r in runs]
    n_reach = sum(x["pairs"] for x in reach)
    knee_pairs = [int(np.count_nonzero(~r["in_view"][:, knees])) for r in runs]
    knee_out = [placed_out_of_view(r["estimate"][:, knees], r["in_view"][:, knees], Intrinsics(*r["intrinsics"]),
                                   *r["size"]) for r in runs]  # fmt: skip

    def pooled(values, weights):
        w = np.array(weights, dtype=float)
        v = np.array(values, dtype=float)
        keep = w > 0
        return float(np.sum(v[keep] * w[keep]) / w[keep].sum()) if keep.any() else float("nan")

    def frac(hit, of):
        return float(np.count_nonzero(hit & of) / np.count_nonzero(of)) if of.any() else float("nan")

    out = {
        "all": accuracy(err),
        "tracked": accuracy(np.where(state == JOINT_TRACKED, err, np.nan)),
        "upper": accuracy(err[:, upper]),
        "upper_visible": accuracy(np.where(visible, err, np.nan)[:, upper]),
        **{f"upper_{g}": accuracy(err[:, [JOINT_INDEX[n] for n in names]]) for g, names in GROUPS.items()},
        "reach_pairs": n_reach,
        "reach": pooled([x["accuracy"] for x in reach], [x["pairs"] for x in reach]),
        "reach_in_front": pooled([x["in_front"] for x in reach], [x["pairs"] for x in reach]),
        "inferred_of_out": frac(state == JOINT_INFERRED, ~in_view),
        "tracked_of_visible": frac(state == JOINT_TRACKED, visible),
        "tracked_precision": frac(visible, state == JOINT_TRACKED),
        "knee_out_pairs": sum(knee_pairs),
        "knee_out": pooled(knee_out, knee_pairs),
        # the acquired h's relative error (first frame), the median over the sequences
        "h_err": float(np.median([abs(r["h_ratio"] - 1.0) for r in runs])) if "h_ratio" in runs[0] else float("nan"),
        "h_ratio": float(np.median([r["h_ratio"] for r in runs])) if "h_ratio" in runs[0] else float("nan"),
    }
    return out


def _print_per_joint(runs: list[dict]) -> None:
    """Per joint: out of view, of them marked tracked; visible, of them marked inferred."""
    from rangetrack.joints import JOINT_NAMES, JOINT_TRACKED  # noqa: PLC0415

    state = np.concatenate([r["state"] for r in runs])
    in_view = np.concatenate([r["in_view"] for r in runs])
    visible = np.concatenate([r["visible"] for r in runs])
    tracked = state == JOINT_TRACKED
    print(f"{'joint':16s} {'out':>6s} {'tracked':>8s} {'visible':>8s} {'inferred':>8s}")
    for j, name in enumerate(JOINT_NAMES):
        out, vis = ~in_view[:, j], visible[:, j]
        print(f"{name:16s} {np.count_nonzero(out):6d} {np.count_nonzero(out & tracked[:, j]):8d} "
              f"{np.count_nonzero(vis):8d} {np.count_nonzero(vis & ~tracked[:, j]):8d}")


COLUMNS = ("all", "tracked", "upper", "upper_visible", "upper_hands", "reach", "reach_in_front", "inferred_of_out",
           "tracked_of_visible", "tracked_precision", "knee_out", "h_ratio")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("set_dir", nargs="?", default="out/bench")
    ap.add_argument("--split", default="close/tune")
    ap.add_argument("--preset", default="full")
    ap.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE")
    ap.add_argument("--body", nargs="*", default=[], metavar="FIELD=VALUE",
                    help="the prototype's geometry (BodyGeometry fields of PROTOTYPE_GEOMETRY), or xml: the XML's body")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", metavar="OUT.json", help="also write the figures here")
    ap.add_argument("--tracks", metavar="DIR", help="also write each sequence's track into DIR (same file names)")
    ap.add_argument("--per-joint", action="store_true", help="also the states' misses per joint")
    ap.add_argument("--from-tracks", metavar="DIR", help="score the tracks in DIR (as --tracks writes them) instead of tracking")
    args = ap.parse_args()
    changes = parse_set(args.set)
    files = sorted(glob.glob(os.path.join(args.set_dir, args.split, "*.npz")))
    if not files:
        raise SystemExit(f"no sequences in {os.path.join(args.set_dir, args.split)}")
    with ProcessPoolExecutor(args.jobs) as pool:
        if args.tracks:
            os.makedirs(args.tracks, exist_ok=True)
        runs = list(pool.map(_run, [(f, args.preset, changes, args.tracks, args.from_tracks, parse_body(args.body)) for f in files]))
    print(f"{'sequence':48s} " + " ".join(f"{c[:8]:>8s}" for c in COLUMNS))
    per = {}
    for r in runs:
        per[r["name"]] = f = figures([r])
        print(f"{r['name']:48s} " + " ".join(f"{f[c]:8.3f}" for c in COLUMNS))
    pooled = figures(runs)
    print(f"{'# pooled ' + args.split:48s} " + " ".join(f"{pooled[c]:8.3f}" for c in COLUMNS))
    print(f"# {args.split} {args.preset} {changes} body {parse_body(args.body)}: upper body {pooled['upper']:.3f} (visible ones "
          f"{pooled['upper_visible']:.3f}; "
          + ", ".join(f"{g} {pooled['upper_' + g]:.3f}" for g in GROUPS)
          + f"); reaching hands {pooled['reach']:.3f} within 10 cm, {pooled['reach_in_front']:.3f} in front of the torso "
          f"({pooled['reach_pairs']} pairs); out of view marked inferred {pooled['inferred_of_out']:.3f}, visible marked "
          f"tracked {pooled['tracked_of_visible']:.3f}; knees out of view placed out {pooled['knee_out']:.3f} "
          f"({pooled['knee_out_pairs']} pairs); all joints {pooled['all']:.3f}, tracked joints {pooled['tracked']:.3f}; "
          f"acquired h over the true one: median {pooled['h_ratio']:.3f}, median error {pooled['h_err']:.3f}")
    if args.per_joint:
        _print_per_joint(runs)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"split": args.split, "preset": args.preset, "changes": {k: repr(v) for k, v in changes.items()},
                       "pooled": pooled, "sequences": per}, fh, indent=1)  # fmt: skip


if __name__ == "__main__":
    main()
