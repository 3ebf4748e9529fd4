"""Segmentation of the person in depth frames when no mask is given.

The paper assumes a foreground mask; this package computes one, frame by frame, beside the
tracker (:class:`Segmenter`) or over a whole sequence (:func:`segment_sequence`).

Method
------
1. **Background depth model** (:mod:`.background`). With frames of the empty scene
   (``--background``), each pixel's background is the median of its measurements and its spread
   their median absolute deviation; every pixel is *certain*. Without them it is learnt from the
   frames themselves: the first measurement, raised at once when a farther surface appears (a
   person who moves reveals what was behind), averaged in slowly while the measurement stays in
   the noise band, and never updated on or next to the person's current mask. A learnt pixel
   becomes certain once something was revealed there, or once it stayed unchanged for
   ``bg_absorb_frames`` frames away from the person (outside its bounding box widened by
   ``near_margin_m`` at its depth, and outside every person-sized component: a person standing
   still elsewhere is never absorbed). Foreground candidates are the measured pixels in front of
   a certain background by more than ``fg_base_m + fg_per_m2 * z^2`` (depth noise grows like
   ``z^2``), and every measured pixel whose background is not yet certain: a person standing
   still from the first frame is found by the next steps alone until the scene has been learnt.
   Pixels in front of a certain background are also *evidence* that a component moved into view.
2. **Floor removal** (:mod:`.floor`). A RANSAC fit scored by MSAC on back-projected points,
   restricted to near-horizontal planes below the camera (normal within 50 degrees of the
   camera's up, -y, camera at least 0.2 m above it), refined by two passes of least squares and
   refit every ``floor_refit_frames`` frames with the current plane as one more hypothesis.
   Points less than ``floor_remove_m`` above it (a band that widens with depth noise along the
   normal) are dropped; those of the band higher than ``foot_min_m`` are given back where they
   continue the person's mask (the feet), at most ``foot_reach_m`` from it.
3. **Connected components** (:mod:`.components`, kernels in :mod:`._kernels`). Mixed ("flying")
   pixels, clearly between the nearest and farthest depth of their 3x3 window, are left out so
   they cannot chain the person to the wall. The rest are labelled in 4-connected components
   whose neighbours differ in depth by less than ``jump_base_m + jump_per_m z + jump_per_m2 z^2``
   (OpenCV's labelling has no such connectivity, hence a small union-find kernel), with metric
   statistics per component. The person is: with the last pose (``near_joints``), the
   components its joints project onto at a matching depth, plus pieces whose centroid lies near a
   joint; else the pieces at the person's depth that continue the last mask (unless they are
   static while a person-sized component is seen moving elsewhere); else the largest
   person-sized component (height 0.8-2.2 m, plausible width and depth, not box-like: at most
   60 % of its height x width rectangle; preferring movers; the image centre breaks near-ties).
   Walls and other oversized components are never chosen. Pieces touching the person (within
   ``grow_gap_m``) at its depth or in front of it join it: a forearm split off by its depth step.
4. **Cleaning**. Mixed pixels join where they continue the mask without a depth jump; then
   every pixel without a decision (unmeasured, or mixed) joins when, in its 3x3 window, the
   mask's pixels outnumber the other measured ones: depth cameras lose pixels along edges and in
   specks, and the person's own are part of its silhouette.

All constants are in :class:`SegmenterConfig`; they were tuned on the ``tune/`` split of the
synthetic benchmark set (and a second set rendered with other seeds), and reported on
``test/`` with ``benchmarks/bench_segmentation.py``.
"""

from .background import BackgroundModel
from .floor import Plane, fit_floor_plane
from .quality import mask_iou
from .segmenter import Segmenter, SegmenterConfig, segment_sequence

__all__ = [
    "BackgroundModel",
    "Plane",
    "Segmenter",
    "SegmenterConfig",
    "fit_floor_plane",
    "mask_iou",
    "segment_sequence",
]
