"""Plots for reports and experiments (matplotlib, Agg canvas, PNG written atomically).

Figures are built on :class:`matplotlib.figure.Figure` directly rather than through pyplot, so
no global state or display backend is touched and plotting is safe from any thread.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..io import atomic_path
from ..joints import JOINT_NAMES, N_JOINTS

#: The paper's accuracy threshold: a joint is correct within 10 cm of the truth.
THRESHOLD_M = 0.10
_DPI = 120


def new_figure(width_in: float, height_in: float) -> Figure:
    """A matplotlib Figure of that size (inches) on an Agg canvas, without pyplot's global state."""
    fig = Figure(figsize=(width_in, height_in), dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_png(fig: Figure, path: str | os.PathLike) -> Path:
    """Write ``fig`` as a PNG to ``path`` (a temporary name, then renamed); returns the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return path


def plot_error_over_time(
    errors_m: np.ndarray,
    path: str | os.PathLike,
    title: str = "",
    *,
    fps: float | None = None,
    threshold_m: float = THRESHOLD_M,
    labels=None,
) -> Path:
    """Per-frame error against time.

    Parameters
    ----------
    errors_m : ndarray (T,) float, or (K, T) for K curves; metres, NaN where unknown (gaps)
    path : str or PathLike, the PNG to write
    title : str
    fps : float or None
        With it the axis is in seconds, else in frames.
    threshold_m : float
        Drawn as a dashed line (the accuracy threshold).
    labels : sequence of K str or None
        Legend of the curves.

    Returns
    -------
    path : Path
    """
    errors = np.atleast_2d(np.asarray(errors_m, dtype=np.float64))
    t = np.arange(errors.shape[1], dtype=np.float64)
    if fps:
        t = t / fps
    fig = new_figure(8.0, 3.2)
    ax = fig.add_subplot()
    for k, curve in enumerate(errors):
        label = None if labels is None else labels[k]
        mean = np.nanmean(curve) if np.any(np.isfinite(curve)) else np.nan
        if label is not None and np.isfinite(mean):
            label = f"{label} (mean {100 * mean:.1f} cm)"
        ax.plot(t, 100 * curve, lw=1.2, label=label)
    ax.axhline(100 * threshold_m, color="0.4", ls="--", lw=1, label=f"{100 * threshold_m:.0f} cm threshold")
    ax.set_xlabel("time (s)" if fps else "frame")
    ax.set_ylabel("error (cm)")
    ax.set_ylim(bottom=0)
    ax.set_xlim(t[0], t[-1] if len(t) > 1 else t[0] + 1)
    ax.grid(alpha=0.3)
    # Legend above the axes, beside a left-aligned title: never over the curves.
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=3, fontsize=8, frameon=False)
    if title:
        ax.set_title(title, loc="left")
    return save_png(fig, path)


def plot_per_joint_accuracy(
    accuracies: dict[str, np.ndarray], path: str | os.PathLike, title: str = "Accuracy per joint"
) -> Path:
    """Grouped bars: the accuracy of each joint, one bar per variant.

    Parameters
    ----------
    accuracies : dict variant -> ndarray (15,) float in [0, 1]
        Fraction of frames where the joint is within the threshold, in canonical joint order.
    path : str or PathLike, the PNG to write
    title : str

    Returns
    -------
    path : Path
    """
    names = list(accuracies)
    values = [np.asarray(accuracies[n], dtype=np.float64) for n in names]
    for name, v in zip(names, values):
        if v.shape != (N_JOINTS,):
            raise ValueError(f"accuracies[{name!r}] has shape {v.shape}, expected ({N_JOINTS},)")
    fig = new_figure(10.0, 3.8)
    ax = fig.add_subplot()
    x = np.arange(N_JOINTS)
    width = 0.8 / max(len(names), 1)
    for k, (name, v) in enumerate(zip(names, values)):
        ax.bar(x + (k - (len(names) - 1) / 2) * width, v, width, label=f"{name} (mean {np.nanmean(v):.3f})")
    ax.set_xticks(x, [n.replace("_", " ") for n in JOINT_NAMES], rotation=40, ha="right")
    ax.set_ylabel("accuracy")
    # Head room above 1 for the legend, so it never hides a bar.
    ax.set_ylim(0, 1.13)
    ax.set_yticks(np.linspace(0, 1, 6))
    ax.grid(axis="y", alpha=0.3)
    ax.legend(loc="upper center", ncols=min(len(names), 4), fontsize=8, frameon=False)
    if title:
        ax.set_title(title)
    return save_png(fig, path)


def plot_accuracy_vs_threshold(
    curves: dict[str, tuple[np.ndarray, np.ndarray]],
    path: str | os.PathLike,
    title: str = "Accuracy against distance threshold",
    *,
    mark_m: float = THRESHOLD_M,
) -> Path:
    """Accuracy as a function of the distance threshold, one line per variant.

    Parameters
    ----------
    curves : dict variant -> (thresholds (N,) float metres, accuracy (N,) float in [0, 1])
    path : str or PathLike, the PNG to write
    title : str
    mark_m : float
        A threshold marked with a vertical line (the paper's 10 cm).

    Returns
    -------
    path : Path
    """
    fig = new_figure(6.0, 4.0)
    ax = fig.add_subplot()
    for name, (thresholds, acc) in curves.items():
        thresholds = np.asarray(thresholds, dtype=np.float64)
        acc = np.asarray(acc, dtype=np.float64)
        if thresholds.shape != acc.shape or thresholds.ndim != 1:
            raise ValueError(f"curves[{name!r}]: thresholds {thresholds.shape} and accuracy {acc.shape} differ")
        ax.plot(100 * thresholds, acc, lw=1.6, label=name)
    ax.axvline(100 * mark_m, color="0.4", ls="--", lw=1)
    ax.set_xlabel("distance threshold (cm)")
    ax.set_ylabel("accuracy")
    ax.set_ylim(0, 1.0)
    ax.set_xlim(left=0)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=9)
    if title:
        ax.set_title(title)
    return save_png(fig, path)
