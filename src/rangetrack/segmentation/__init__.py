"""Segmentation of the person in depth frames when no mask is given.

The paper assumes a foreground mask; this package computes one, frame by frame, beside the
tracker (:class:`Segmenter`) or over a whole sequence (:func:`segment_sequence`).

Method
------
1. **Background depth model** (:mod:`.background`). With frames of the empty scene
   (``--background``), each pixel's background is the median of its measurements and its spread
   their median absolute deviation. Without them it is learnt from the frames themselves: the
   farthest stable depth seen at the pixel, raised at once when a farther surface appears (a
   person who moves reveals what was behind), averaged in slowly when the measurement stays in
   the noise band, and never updated on or next to the person's current mask. A learnt pixel
   is *certain* once it was revealed or stayed unchanged outside the person for
   ``bg_absorb_frames`` frames. Foreground candidates are the measured pixels in front of a certain
   background by more than ``fg_base_m + fg_per_m2 * z^2`` (depth noise grows like ``z^2``), and
   every measured pixel whose background is not yet certain: a person standing still from the
   first frame is then found by the next two steps alone, until the scene around has been learnt.
2. **Floor removal** (:mod:`.floor`). A RANSAC plane fit on back-projected points, restricted to
   near-horizontal planes below the camera (normal within 50 degrees of the camera's up, -y),
   refined by least squares on its inliers and refit every ``floor_refit_frames`` frames with
   the current plane as one of the hypotheses. Points less than a few centimetres above it (a
   band that widens with depth noise along the normal) are dropped.
3. **Connected components** (:mod:`.components`, kernels in :mod:`._kernels`). 4-connected
   components of the candidates, where neighbours are connected only if their depths differ by
   less than ``jump_base_m + jump_per_m * z`` (occluding edges split; OpenCV's labelling has no
   such connectivity, hence a small union-find kernel), with metric statistics per component.
   The person is: with the last pose (``near_joints``), the components its joints project onto
   at a matching depth, plus pieces whose centroid lies near a joint; else the components that
   continue the last mask; else the largest person-sized component (height 0.8-2.2 m, width and
   depth plausible; the image centre breaks near-ties). Walls and other oversized components are
   never chosen. A 3x3 opening removes mixed pixels at edges; a closing fills unmeasured pixels
   inside the person.

All constants are in :class:`SegmenterConfig`; they were tuned on the ``tune/`` half of the
synthetic benchmark set and checked on ``test/`` (``benchmarks/bench_segmentation.py``).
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
