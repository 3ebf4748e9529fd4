"""Pictures: depth colour maps, overlays, side views, panels, videos, plots, the rerun live view.

Images are RGB ``uint8`` arrays (H, W, 3). Nothing here is imported by the tracker; matplotlib
is only loaded for :mod:`~rangetrack.viz.plots` and the colour map's lookup table, rerun only by
:mod:`~rangetrack.viz.rerun_view`.
"""

from .colors import EST_COLOUR, GT_COLOUR, depth_range_mm, depth_to_rgb
from .overlay import draw_mask_outline, draw_skeleton
from .panel import mean_joint_error_m, render_panel
from .sideview import SideViewFraming, render_side_view
from .video import write_view

__all__ = [
    "EST_COLOUR",
    "GT_COLOUR",
    "SideViewFraming",
    "depth_range_mm",
    "depth_to_rgb",
    "draw_mask_outline",
    "draw_skeleton",
    "mean_joint_error_m",
    "render_panel",
    "render_side_view",
    "write_view",
]
