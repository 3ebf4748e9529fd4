"""The body scale h at acquisition: a person seen whole measures it, a cut-off one is given adult sizes."""

from __future__ import annotations

import numpy as np
import pytest

from rangetrack.body import default_body_model
from rangetrack.joints import JOINT_INDEX
from rangetrack.synth import make_sequence
from rangetrack.synth.body import Subject
from rangetrack.tracker import TrackerConfig
from rangetrack.tracker.placement import frame_stats
from rangetrack.tracker.preprocess import preprocess
from rangetrack.tracker.scale import acquisition_scales


@pytest.fixture(scope="module")
def standing():
    return make_sequence("wave", frames=1, seed=1, resolution=(160, 120), subject=Subject(height=1.85))


def _scales(seq, rows: int | None, config: TrackerConfig):
    depth = np.ascontiguousarray(seq.depth_mm[0, :rows])
    mask = np.ascontiguousarray(seq.mask[0, :rows])
    p = config.preprocess
    fd = preprocess(depth, mask, seq.intrinsics, config.max_points, p.silhouette_max_width, True, p.dt_factor,
                    p.dt_margin)  # fmt: skip
    a = config.acquisition
    return acquisition_scales(fd, frame_stats(fd), seq.intrinsics.fy, default_body_model().height, config.scale,
                              a.truncated_scale_factors, False, a.truncated_below, a.truncated_scales)  # fmt: skip


def test_a_person_seen_whole_measures_h_from_the_silhouette(standing):
    scales, cut_off = _scales(standing, None, TrackerConfig())
    assert not cut_off and len(scales) == 1
    assert abs(scales[0] * default_body_model().height / 1.85 - 1.0) < 0.1


def test_a_person_cut_at_the_waist_gets_adult_sizes_not_multiples_of_the_silhouette(standing):
    k = standing.intrinsics
    hips = standing.joints[0, [JOINT_INDEX["left_hip"], JOINT_INDEX["right_hip"]]]
    rows = int(np.floor((k.fy * hips[:, 1] / hips[:, 2] + k.cy).min())) - 3  # the image ends above the hips
    scales, cut_off = _scales(standing, rows, TrackerConfig())
    assert cut_off
    assert scales == [0.9, 1.0, 1.1]  # the silhouette's h (about half) is below them all
    # the silhouette's multiples instead: a small body among them, the legs folded up fit as well
    old, _ = _scales(standing, rows, TrackerConfig().with_(**{"acquisition.truncated_scales": None}))
    assert min(old) < 0.6 and len(old) == 7
    # the lower bound still holds: a silhouette measuring more than a candidate raises it
    high = TrackerConfig().with_(**{"acquisition.truncated_scales": (0.2, 1.0)})
    raised, _ = _scales(standing, rows, high)
    assert raised[0] > 0.3 and raised[-1] == 1.0
