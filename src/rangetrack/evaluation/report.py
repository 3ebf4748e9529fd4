"""The experiments' report: figures (PNG) and ``report.md`` from the results dictionary.

Everything here reads the results of :func:`rangetrack.evaluation.experiments.run_experiments`
(the same dictionary that is written to ``results.json``) and computes nothing new, so the
report can always be redrawn from ``results.json`` alone (:func:`write_report`).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..io import atomic_path
from ..joints import JOINT_NAMES
from ..viz.plots import new_figure, plot_accuracy_vs_threshold, plot_error_over_time, plot_per_joint_accuracy, save_png

SWITCHES = ("zsurface", "silhouette", "jumps", "detections")
SWITCH_LABELS = {"zsurface": "Z-surface", "silhouette": "Silhouette", "jumps": "Jumps", "detections": "Detector"}


# ---------------------------------------------------------------------------------------- plots
def plot_stage_times(stage_ms: dict[str, dict[str, float]], path: str | os.PathLike) -> Path:
    """Horizontal stacked bars: milliseconds per frame spent in each stage, one bar per variant.

    Parameters
    ----------
    stage_ms : dict variant -> dict stage -> ms per frame
    path : the PNG to write
    """
    variants = list(stage_ms)
    stages = [s for s in next(iter(stage_ms.values()))]
    fig = new_figure(8.0, 1.2 + 0.6 * len(variants))
    ax = fig.add_subplot()
    left = np.zeros(len(variants))
    colours = [f"C{k}" for k in range(len(stages))]
    for stage, colour in zip(stages, colours):
        widths = np.array([stage_ms[v].get(stage, 0.0) for v in variants])
        ax.barh(variants, widths, left=left, color=colour, label=stage, height=0.6)
        left += widths
    for k, total in enumerate(left):
        ax.text(total, k, f" {total:.2f} ms", va="center", fontsize=8)
    ax.set_xlabel("time per frame (ms, one thread)")
    ax.set_xlim(0, 1.2 * max(float(left.max()), 1e-3))
    ax.invert_yaxis()
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=4, fontsize=8, frameon=False)
    return save_png(fig, path)


def plot_detector_study(study: dict, path: str | os.PathLike) -> Path:
    """Fig. 5 right: tracking accuracy against detector precision, one curve per recall level.

    Parameters
    ----------
    study : dict with ``recall`` (R,), ``precision`` (P,), ``accuracy`` (R, P) and ``sequence``
    path : the PNG to write
    """
    recall = np.asarray(study["recall"], dtype=float)
    precision = np.asarray(study["precision"], dtype=float)
    acc = np.asarray(study["accuracy"], dtype=float)
    fig = new_figure(6.0, 4.0)
    ax = fig.add_subplot()
    for k, r in enumerate(recall):
        ax.plot(precision, acc[k], marker="o", ms=3, lw=1.4, label=f"recall {r:.1f}")
    ax.set_xlabel("detector precision")
    ax.set_ylabel("tracking accuracy (10 cm)")
    ax.set_xlim(-0.02, 1.02)
    ax.set_ylim(0, 1.0)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8, ncols=2)
    real = study.get("real_detector")
    if real is not None:
        ax.scatter([real["precision"]], [real["accuracy"]], marker="*", s=160, color="k", zorder=5,
                   label=f"real detector (recall {real['recall']:.2f})")
        ax.legend(loc="lower right", fontsize=8, ncols=2)
    ax.set_title(study["sequence"], loc="left", fontsize=9)
    return save_png(fig, path)


def plot_components(combos: list[dict], path: str | os.PathLike) -> Path:
    """Fig. 6: accuracy per configuration (bars) above the configuration matrix (dots).

    Parameters
    ----------
    combos : list of dict with the booleans of :data:`SWITCHES` and ``accuracy``
    path : the PNG to write
    """
    n = len(combos)
    fig = new_figure(7.0, 4.2)
    grid = fig.add_gridspec(2, 1, height_ratios=(3.0, 1.0))
    ax = fig.add_subplot(grid[0])
    mx = fig.add_subplot(grid[1], sharex=ax)
    x = np.arange(n)
    acc = np.array([c["accuracy"] for c in combos])
    ax.bar(x, acc, width=0.7, color="C0")
    for k, a in enumerate(acc):
        ax.text(k, a + 0.01, f"{a:.3f}", ha="center", va="bottom", fontsize=8)
    ax.set_ylim(0, 1.08)
    ax.set_ylabel("accuracy (10 cm)")
    ax.grid(axis="y", alpha=0.3)
    ax.tick_params(labelbottom=False)
    for row, name in enumerate(SWITCHES):
        on = np.array([bool(c[name]) for c in combos])
        mx.scatter(x[on], np.full(on.sum(), row), s=60, color="0.15")
        mx.scatter(x[~on], np.full((~on).sum(), row), s=60, facecolors="none", edgecolors="0.5")
    mx.set_yticks(range(len(SWITCHES)), [SWITCH_LABELS[s] for s in SWITCHES])
    mx.set_ylim(len(SWITCHES) - 0.5, -0.5)
    mx.set_xticks(x, [""] * n)
    mx.set_xlim(-0.6, n - 0.4)
    for side in ("top", "right", "bottom"):
        mx.spines[side].set_visible(False)
    mx.tick_params(length=0)
    return save_png(fig, path)


def plot_scaling(scaling: dict, path: str | os.PathLike) -> Path:
    """Frames per second against image resolution (left) and sampled points (right).

    Parameters
    ----------
    scaling : dict with ``resolution`` (list of dict width, height, fps) and ``points``
        (list of dict max_points, fps, accuracy)
    path : the PNG to write
    """
    fig = new_figure(9.0, 3.4)
    left, right = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    res = scaling["resolution"]
    labels = [f"{r['width']}x{r['height']}" for r in res]
    left.bar(labels, [r["fps"] for r in res], color="C0", width=0.6)
    for k, r in enumerate(res):
        left.text(k, r["fps"], f"{r['fps']:.0f}", ha="center", va="bottom", fontsize=8)
    left.set_xlabel("resolution")
    left.set_ylabel("frames per second (one thread)")
    left.grid(axis="y", alpha=0.3)
    pts = scaling["points"]
    n = [p["max_points"] for p in pts]
    right.plot(n, [p["fps"] for p in pts], marker="o", color="C0", label="fps")
    right.set_xscale("log", base=2)
    right.set_xticks(n, [str(v) for v in n])
    right.minorticks_off()
    right.set_xlabel("sampled points per frame (max_points)")
    right.set_ylabel("frames per second", color="C0")
    acc_ax = right.twinx()
    acc_ax.plot(n, [p["accuracy"] for p in pts], marker="s", color="C1", label="accuracy")
    acc_ax.set_ylim(0, 1.0)
    acc_ax.set_ylabel("accuracy (10 cm)", color="C1")
    right.grid(alpha=0.3)
    return save_png(fig, path)


# ---------------------------------------------------------------------------------------- markdown
def _bodies(seqs: list[dict]) -> str:
    """", mesh bodies" (or primitive, or both counted) from the sequences' ``body`` (results.json
    written before it had one, and sets of plain files, say nothing)."""
    bodies = [s.get("body") for s in seqs if s.get("body")]
    if not bodies:
        return ""
    names = {"mesh": "mesh", "primitives": "primitive"}
    counts = {b: bodies.count(b) for b in dict.fromkeys(bodies)}
    if len(counts) == 1:
        return f", {names.get(bodies[0], bodies[0])} bodies"
    return ", " + ", ".join(f"{n} {names.get(b, b)}" for b, n in counts.items()) + " bodies"


def _f(v, digits: int = 3) -> str:
    return "n/a" if v is None or not np.isfinite(v) else f"{v:.{digits}f}"


def _pct(v) -> str:
    return "n/a" if v is None or not np.isfinite(v) else f"{100 * v:.1f}%"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines


#: The headline's columns, by variant name.
_HEAD = ("full", "no_detector", "aicp", "detector")


def _steadiness_rows(head: dict) -> list[list[str]]:
    """The headline's jitter and lag rows (results written before they were measured have none)."""
    st = head.get("steadiness")
    if not st:
        return []

    def row(label, key, digits):
        return [label] + [_f(st[v][key], digits) if v in st else "-" for v in _HEAD]

    return [row("jitter: median 2nd difference (mm)", "median_mm", 1),
            row("jitter: 95th percentile (mm)", "p95_mm", 1),
            row("ground truth over the same frames: median / 95th percentile (mm)", "truth_median_mm", 1)[:1]
            + [f"{_f(st[v]['truth_median_mm'], 1)} / {_f(st[v]['truth_p95_mm'], 1)}" if v in st else "-"
               for v in _HEAD],
            row("lag against the truth (frames)", "lag_frames", 2)]


def _combo_label(c: dict) -> str:
    on = [SWITCH_LABELS[s] for s in SWITCHES if c[s]]
    return " + ".join(on) if on else "base ICP"


def _shape_section(fig6: dict) -> list[str]:
    """The ablation of the person's own body (shape adaptation), when the results hold it."""
    rows = fig6.get("shape_adaptation")
    if not rows:
        return []
    off, on = (next(r for r in rows if r["shape_adaptation"] is flag) for flag in (False, True))
    worst = min(off["per_sequence"], key=lambda n: on["per_sequence"][n] - off["per_sequence"][n])
    return [
        "The full tracker with and without the online estimate of the person's bone lengths "
        "(`shape_adaptation`, `--no-shape-adaptation`; docs/tracker.md):",
        "",
        *_table(["configuration", "accuracy", "mean error (cm)"],
                [[f"full, shape adaptation {'on' if r['shape_adaptation'] else 'off'}", _f(r["accuracy"]),
                  _f(100 * r["mean_error_m"], 1)] for r in (off, on)]),
        "",
        f"Largest loss from adaptation on one sequence: `{worst}`, {_f(off['per_sequence'][worst])} -> "
        f"{_f(on['per_sequence'][worst])}.",
        "",
    ]


def write_report(results: dict, out_dir: str | os.PathLike) -> Path:
    """Draw the figures and write ``report.md`` into ``out_dir``.

    Parameters
    ----------
    results : dict, as written to ``results.json``
    out_dir : folder (created)

    Returns
    -------
    path : Path of report.md
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig4, det, fig6 = results["fig4"], results["fig5_detectors"], results["fig6"]
    timing, scaling, paper = results["fig5_timing"], results["scaling"], results["paper"]
    thr_cm = 100 * results["threshold_m"]

    plot_per_joint_accuracy({v: np.array([fig4["per_joint"][v][j] for j in JOINT_NAMES]) for v in fig4["per_joint"]},
                            out / "fig4_per_joint.png", title=f"Accuracy per joint within {thr_cm:.0f} cm")  # fmt: skip
    thr = np.asarray(fig4["accuracy_vs_threshold"]["thresholds_m"])
    plot_accuracy_vs_threshold({v: (thr, np.asarray(fig4["accuracy_vs_threshold"][v])) for v in fig4["per_joint"]},
                               out / "fig4_threshold.png")  # fmt: skip
    plot_stage_times(timing["stage_ms"], out / "fig5_stages.png")
    plot_detector_study(det, out / "fig5_detectors.png")
    plot_components(fig6["combinations"], out / "fig6_components.png")
    plot_scaling(scaling, out / "scaling.png")
    for s in results["per_sequence"]:
        variants = [v for v in ("full", "aicp") if v in s["frame_error_m"]]
        plot_error_over_time(np.array([s["frame_error_m"][v] for v in variants], dtype=float),
                             out / f"seq_{s['name']}.png", title=s["name"], fps=s.get("fps"),
                             threshold_m=results["threshold_m"], labels=variants)  # fmt: skip

    seqs = results["sequences"]
    head = results["headline"]
    md = [
        "# rangetrack experiments: the paper's Fig. 4, 5 and 6 on the synthetic benchmark",
        "",
        f"Command: `{results['command']}` (rangetrack {results['code']})",
        "",
        f"Data: `{results['data']}`, split `{results['split']}`: {len(seqs)} sequences, "
        f"{sum(s['frames'] for s in seqs)} frames{_bodies(seqs)}"
        f"{' (quick: a reduced run)' if results['quick'] else ''}. "
        f"Accuracy is the fraction of (frame, joint) pairs within {thr_cm:.0f} cm of the ground truth, "
        "pooled over all frames of all sequences; frames or joints without ground truth are left out. "
        "Accuracy figures are deterministic (seeded); timings are of this machine "
        f"({timing['cpu']}, one thread) and vary from run to run.",
        "",
        "## Headline",
        "",
        *_table(["", "full", "full without the detector", "aicp (articulated ICP)", "detector alone (per frame)"], [
            [f"accuracy ({thr_cm:.0f} cm)"] + [_f(head["accuracy"].get(v)) for v in _HEAD],
            ["mean joint error (cm)"] + [_f(100 * head["mean_error_m"][v], 1) if v in head["mean_error_m"] else "-"
                                         for v in _HEAD],
            ["frames per second, one thread"] + [_f(head["fps"].get(v), 0) for v in _HEAD],
            *_steadiness_rows(head),
        ]),  # fmt: skip
        "",
        f"Error reduction of full over aicp: {_pct(head['error_reduction_vs_aicp'])} "
        "(error = 1 - accuracy, as in the paper). Jitter is the size of a joint's second difference "
        "|x(t+1) - 2x(t) + x(t-1)| over frames tracked in a row, lag the time shift that best aligns "
        "the track with the truth (docs/evaluation.md). *Detector alone* is the body-part detector without "
        "tracking: each frame's most confident detection of each joint. The paper's own figures, from "
        "another data set, are in the last section.",
        "",
        "## Fig. 4: accuracy per joint, full against articulated ICP",
        "",
        "![per-joint accuracy](fig4_per_joint.png)",
        "",
        *_table(["joint", "full", "aicp"],
                [[j.replace("_", " "), _f(fig4["per_joint"]["full"][j]), _f(fig4["per_joint"]["aicp"][j])]
                 for j in JOINT_NAMES] + [["**all**", f"**{_f(fig4['accuracy']['full'])}**",
                                           f"**{_f(fig4['accuracy']['aicp'])}**"]]),  # fmt: skip
        "",
        "### Fig. 4: accuracy against the distance threshold",
        "",
        "![accuracy vs threshold](fig4_threshold.png)",
        "",
        *_table(["threshold (cm)"] + [f"{100 * t:.0f}" for t in thr[::2]],
                [[v] + [_f(a) for a in fig4["accuracy_vs_threshold"][v][::2]] for v in fig4["per_joint"]]),
        "",
        "## Fig. 5 (left): run time per stage, one thread",
        "",
        f"Measured in a separate single-threaded pass after the accuracy jobs, on {timing['frames']} frames "
        f"({', '.join(timing['sequences'])}); stage times from a run with per-stage timing (the stages run "
        "as separate kernel calls), frames per second from an untimed run (load and JIT warm-up excluded); "
        f"each run {timing['repeats']} times, keeping each frame's fastest repeat (the tracker is deterministic, "
        "so the repeats differ only by the machine's other load). "
        "`proposals` is the jump proposal's whole optimisation; the projections are `links`, `collision`, "
        "`silhouette`, `zsurface`.",
        "",
        "![stage times](fig5_stages.png)",
        "",
        *_table(["stage (ms/frame)"] + list(timing["stage_ms"]),
                [[s] + [_f(timing["stage_ms"][v][s], 3) for v in timing["stage_ms"]]
                 for s in next(iter(timing["stage_ms"].values()))]
                + [["**total (timed run)**"] + [f"**{_f(sum(timing['stage_ms'][v].values()), 3)}**"
                                                for v in timing["stage_ms"]],
                   ["**frames per second (untimed)**"] + [f"**{_f(timing['fps'][v], 0)}**" for v in timing["fps"]]]),
        "",
        "## Fig. 5 (right): body-part detectors of varying quality",
        "",
        f"On the hardest sequence, `{det['sequence']}` ({det['why']}). Detections are sampled from the "
        "ground-truth joints: each joint of each frame is detected with probability *recall*; a detection "
        "is correct with probability *precision*, otherwise it lies at the true position of another, "
        "randomly chosen joint of that frame. Each detection of a frame is a jump proposal of its own "
        "(a partial-pose update of its joint and the joints below it), and all of them together one more "
        f"(`Tracker.step(..., detections=...)`); the objective accepts or rejects each. Seed {det['seed']}; "
        "recall 0 is the tracker without detections.",
        "",
        "![detector study](fig5_detectors.png)",
        "",
        *_table(["recall \\ precision"] + [f"{p:.1f}" for p in det["precision"]],
                [[f"{r:.1f}"] + [_f(a) for a in row] for r, row in zip(det["recall"], det["accuracy"])]),
        "",
        *_detector_section(results, thr_cm),
        "## Fig. 6: model components",
        "",
        f"All {len(fig6['combinations'])} combinations of the Z-surface constraint, the silhouette constraint, "
        "jump proposals and the body-part detector's proposals on top of the base articulated ICP (link-length "
        "and self-collision projections always on); accuracy pooled over the sequences. Filled dots below a bar "
        "mark the components switched on.",
        "",
        "![model components](fig6_components.png)",
        "",
        *_table(["configuration"] + [SWITCH_LABELS[s] for s in SWITCHES] + ["accuracy", "mean error (cm)"],
                [[_combo_label(c)] + ["x" if c[s] else "" for s in SWITCHES]
                 + [_f(c["accuracy"]), _f(100 * c["mean_error_m"], 1)] for c in fig6["combinations"]]),
        "",
        *_shape_section(fig6),
        "## Per sequence: accuracy, mean error, losing and recovering the track",
        "",
        f"A frame is *off* when its mean joint error exceeds {thr_cm:.0f} cm. An episode runs from the first "
        "off frame to the first frame back below the threshold; *recovery* is its length in frames "
        "(open if the sequence ends first).",
        "",
        *_table(["sequence", "motion", "sensor", "frames", "acc full", "acc without detector", "acc aicp",
                 "err full (cm)", "err aicp (cm)", "episodes (full)", "frames off (full)", "longest recovery (full)"],
                [[s["name"], s["motion"], s["sensor"], str(s["frames"]), _f(s["full"]["accuracy"]),
                  _f(s["no_detector"]["accuracy"]) if "no_detector" in s else "-",
                  _f(s["aicp"]["accuracy"]), _f(100 * s["full"]["mean_error_m"], 1),
                  _f(100 * s["aicp"]["mean_error_m"], 1), str(len(s["full"]["episodes"])),
                  str(s["full"]["frames_off"]), _recovery(s["full"]["episodes"])]
                 for s in results["per_sequence"]]),  # fmt: skip
        "",
    ]
    for s in results["per_sequence"]:
        md += [f"![{s['name']}](seq_{s['name']}.png)", ""]
    md += [
        "## Scaling: frames per second against resolution and sampled points",
        "",
        f"Single-threaded, full tracker, on {scaling['source']} (timed as in Fig. 5 left). Resolutions are nearest-neighbour "
        "subsamplings of one rendering (intrinsics rescaled exactly); the point budget is the "
        "`max_points` parameter at "
        f"{scaling['points_resolution']}. Accuracy is given beside the speed (deterministic).",
        "",
        "![scaling](scaling.png)",
        "",
        *_table(["resolution", "fps", "accuracy"],
                [[f"{r['width']}x{r['height']}", _f(r["fps"], 0), _f(r["accuracy"])] for r in scaling["resolution"]]),
        "",
        *_table(["max_points", "fps", "accuracy"],
                [[str(p["max_points"]), _f(p["fps"], 0), _f(p["accuracy"])] for p in scaling["points"]]),
        "",
        "## The paper's published figures (reference only: another data set, another machine)",
        "",
        "These are Ganapathi et al. 2012's numbers on the real SMMC-10 recordings (Mesa SwissRanger "
        "time-of-flight camera, marker-based ground truth) and its timings on a 2012 Intel i7 core. Our "
        "numbers come from the synthetic benchmark above and this machine; the two columns are not the "
        "same experiment and are never averaged or compared as equals.",
        "",
        *_table(["figure", "paper (SMMC-10, 2012 i7)", "ours (synthetic benchmark, this machine)"], [
            ["accuracy, full tracker (10 cm)", _f(paper["accuracy_full"]), _f(head["accuracy"]["full"])],
            ["error reduction vs articulated ICP", _pct(paper["error_reduction_vs_aicp"]),
             _pct(head["error_reduction_vs_aicp"])],
            ["error reduction vs Ganapathi et al. 2010", _pct(paper["error_reduction_vs_ganapathi2010"]),
             "not reproduced (no implementation of that tracker)"],
            ["frames per second, full", _f(paper["fps_full"], 0), _f(head["fps"]["full"], 0)],
            ["frames per second, articulated ICP", _f(paper["fps_aicp"], 0), _f(head["fps"]["aicp"], 0)],
        ]),  # fmt: skip
        "",
        "Implied by the paper (its error reductions applied to its 0.971): articulated ICP "
        f"{_f(paper['implied_accuracy_aicp'])}, Ganapathi et al. 2010 {_f(paper['implied_accuracy_ganapathi2010'])} "
        "on SMMC-10. Section 5.3 reports on EVAL that each component adds accuracy, Z-surface the most, "
        "then silhouette, then jumps (Fig. 6); section 5.4 that detector precision as low as 0.2 still helps "
        "on SMMC-10 sequence 27 (Fig. 5 right).",
        "",
    ]
    path = out / "report.md"
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(md))
    return path


def _detector_section(results: dict, thr_cm: float) -> list[str]:
    """Section 5.2 of the paper, "Comparison to real part detectors", with our detector."""
    det = results.get("detector")
    if det is None:
        return []
    ap, vis = det["average_precision"], det["average_precision_visible"]
    head, paper = results["headline"], results["paper"]
    meta = det.get("model", {})
    return [
        "## Comparison to real part detectors (section 5.2)",
        "",
        "The body-part detector (`rangetrack.detector`: a randomised decision forest over depth-difference "
        "features, Shotton et al. 2011, with per-leaf joint votes and mean shift, Girshick et al. 2011; "
        f"trained on {meta.get('frames', '?')} rendered frames of motions and random poses that exclude the "
        "test split's own motions) alone, frame by frame. Average precision at "
        f"{thr_cm:.0f} cm per joint (Shotton's metric: detections ranked by confidence, the first right one of "
        "a joint in a frame a true positive), pooled over all frames, either counting every joint "
        "(hidden ones as misses) or only those the camera sees (as Shotton's figures do). As in the paper, "
        "the tracker's output counts as detections at confidence 1: its score is its accuracy.",
        "",
        *_table(["", "mean AP / accuracy"], [
            ["detector, mean AP, every joint", _f(ap["mean"])],
            ["detector, mean AP, visible joints", _f(vis["mean"])],
            ["detector alone as a tracker (most confident detection per joint), accuracy", _f(det["accuracy"])],
            ["full tracker with the detector, accuracy", _f(head["accuracy"]["full"])],
            ["paper: Shotton et al. 2011 (SMMC-10, visible joints)", _f(paper["ap_shotton"])],
            ["paper: Girshick et al. 2011 (SMMC-10)", _f(paper["ap_girshick"])],
            ["paper: its tracker (SMMC-10)", _f(paper["accuracy_full"])],
        ]),  # fmt: skip
        "",
        *_table(["joint", "AP every joint", "AP visible joints"],
                [[j.replace("_", " "), _f(ap["per_joint"][j]), _f(vis["per_joint"][j])] for j in JOINT_NAMES]),
        "",
        f"Detector speed, one thread: {_f(det['fps'], 0)} frames per second ("
        + ", ".join(f"{k} {_f(v, 2)} ms" for k, v in det["stage_ms"].items()) + " per frame).",
        "",
    ]


def _recovery(episodes: list[dict]) -> str:
    if not episodes:
        return "-"
    closed = [e["frames"] for e in episodes if e["recovered"]]
    longest = max(closed) if closed else None
    text = f"{longest} frames" if longest is not None else ""
    if not episodes[-1]["recovered"]:
        text = (text + ", " if text else "") + "last open"
    return text
