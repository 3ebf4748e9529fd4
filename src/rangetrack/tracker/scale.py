"""The body scale h: its candidates at acquisition, from the silhouette, and its slow update while tracking."""

from __future__ import annotations

import numpy as np

from ..body.model import BodyModel
from .config import ScaleConstants
from .placement import FrameStats
from .preprocess import FrameData


def cut_at_image_edge(fd: FrameData) -> bool:
    """Whether the frame's foreground touches the image's top or bottom edge (within a pixel):
    the person is cut off there."""
    r0, r1 = fd.rows
    return r0 <= 1 or r1 >= fd.inside.shape[0] - 2


def silhouette_scales(fd: FrameData, stats: FrameStats, fy: float, body_height: float, sc: ScaleConstants,
                      truncated_factors: tuple, cut: bool = False, truncated_below: float | None = None,
                      truncated_scales: tuple | None = None) -> list[float]:
    """Candidates for h (:func:`acquisition_scales`'s, without whether the person is cut off)."""
    return acquisition_scales(fd, stats, fy, body_height, sc, truncated_factors, cut, truncated_below,
                              truncated_scales)[0]


def acquisition_scales(fd: FrameData, stats: FrameStats, fy: float, body_height: float, sc: ScaleConstants,
                       truncated_factors: tuple, cut: bool = False, truncated_below: float | None = None,
                       truncated_scales: tuple | None = None) -> tuple[list[float], bool]:
    """Candidates for h, and whether the person is cut off.

    h is the silhouette's metric height over the reference body's ``body_height`` (metres;
    ``fy`` the focal length in pixels); when the silhouette touches the image's top or bottom
    edge, or ``cut`` (its outline ends on something nearer: a desk), or it is shorter than
    ``truncated_below`` (a person seated behind a table), the person is cut off and that height
    is only a lower bound, so ``truncated_factors`` times it are candidates too (the objective
    decides).  With ``truncated_scales`` (absolute values of h), a cut-off person's candidates
    are these instead, each raised to that lower bound: the visible part fits a small body with
    its hidden legs folded up about as well as the true one, so the silhouette's multiples leave
    h to chance.  Within ``sc.min`` .. ``sc.max``, sorted.

    Returns
    -------
    scales : list of float
    cut_off : bool
    """
    z = stats.median_z
    top, bottom = stats.rows
    height_m = (bottom - top + 1) * z / fy
    h = float(np.clip(height_m / body_height, sc.min, sc.max))
    short = truncated_below is not None and h < truncated_below
    if not cut_at_image_edge(fd) and not cut and not short:
        return [h], False
    if truncated_scales is not None:
        return sorted({float(np.clip(max(s, h), sc.min, sc.max)) for s in truncated_scales}), True
    return sorted({float(np.clip(h * f, sc.min, sc.max)) for f in truncated_factors} | {h}), True


class ScaleLinks:
    """The links whose fitted lengths measure h (``body.scale_links``: the trunk's; limbs stretch
    to reach stray points)."""

    def __init__(self, body: BodyModel):
        sel = body.scale_links
        self.ia, self.ib, self.ref = body.links[sel, 0], body.links[sel, 1], body.link_len[sel]

    def updated(self, x: np.ndarray, scale: float, scale0: float, sc: ScaleConstants) -> float:
        """h after the frame's pose ``x`` (J, 3): a slow update (``sc.rate``) of ``scale`` towards
        the median ratio of the fitted to the reference lengths, within ``sc.drift`` of the
        acquisition's ``scale0`` and the bounds; ``scale`` itself when the rate is 0."""
        if sc.rate == 0.0:
            return scale  # h stays at its acquisition estimate (and within its bounds)
        d = x[self.ia] - x[self.ib]
        ratio = float(np.median(np.sqrt((d * d).sum(axis=1)) / self.ref))
        s = scale + sc.rate * (ratio - scale)
        lo = max(sc.min, scale0 * (1.0 - sc.drift))
        hi = min(sc.max, scale0 * (1.0 + sc.drift))
        return min(max(s, lo), hi)
