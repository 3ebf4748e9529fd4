"""The tracker never returns NaN or infinite joints (property-based, hypothesis).

Before the first frame with a person the pose is NaN by design (there is nothing to hold: see
``Tracker.step``); from then on every pose, lost or not, is finite, whatever the frames hold.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rangetrack.synth import make_sequence
from rangetrack.synth.body import Subject
from rangetrack.tracker import Tracker, TrackerConfig, track_sequence

H, W = 60, 80
SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def garbage_frame(rng: np.random.Generator, kind: int) -> tuple[np.ndarray, np.ndarray]:
    """A frame no camera should give: (depth_mm (H, W) uint16, mask (H, W) bool)."""
    if kind == 0:  # uniform noise over the whole uint16 range, random mask density
        return rng.integers(0, 65536, (H, W), dtype=np.uint16), rng.random((H, W)) < rng.random()
    if kind == 1:  # a constant wall, everything masked
        return np.full((H, W), rng.integers(1, 65536), np.uint16), np.ones((H, W), bool)
    if kind == 2:  # depth of 1-2 mm (at the lens)
        return rng.integers(0, 3, (H, W), dtype=np.uint16), rng.random((H, W)) < 0.5
    if kind == 3:  # a single bright row, masked
        d = np.zeros((H, W), np.uint16)
        d[rng.integers(0, H)] = 65535
        return d, d > 0
    if kind == 4:  # just enough scattered points to count as a person (min_points), far apart
        d = np.zeros((H, W), np.uint16)
        idx = rng.choice(H * W, size=TrackerConfig().min_points, replace=False)
        d.flat[idx] = rng.integers(200, 20000, idx.size)
        return d, d > 0
    if kind == 5:  # masked pixels without depth, depth elsewhere
        m = rng.random((H, W)) < 0.5
        return np.where(m, 0, rng.integers(500, 5000, (H, W))).astype(np.uint16), m
    return np.zeros((H, W), np.uint16), np.zeros((H, W), bool)  # nothing at all


def assert_pose_finite(pose, seen: bool) -> None:
    if seen or not pose.lost:
        assert np.isfinite(pose.joints).all() and np.isfinite(pose.model_joints).all()
        assert np.isfinite(pose.scale) and pose.scale > 0
    if not pose.lost:
        assert np.isfinite(pose.objective)


@pytest.fixture(scope="module")
def wave():
    return make_sequence("wave", frames=12, seed=2, resolution=(W, H))


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), kinds=st.lists(st.integers(0, 6), min_size=1, max_size=6))
def test_random_frames_from_scratch(seed, kinds, wave):
    rng = np.random.default_rng(seed)
    tracker = Tracker(TrackerConfig(), wave.intrinsics)
    seen = False
    for kind in kinds:
        pose = tracker.step(*garbage_frame(rng, kind))
        seen |= not pose.lost
        assert_pose_finite(pose, seen)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1),
       inserts=st.lists(st.tuples(st.integers(0, 11), st.integers(0, 6)), min_size=1, max_size=4),
       variant=st.sampled_from(["full", "aicp"]))
def test_garbage_frames_inside_a_good_sequence(seed, inserts, variant, wave):
    rng = np.random.default_rng(seed)
    garbage = {t: kind for t, kind in inserts}
    tracker = Tracker(TrackerConfig.preset(variant), wave.intrinsics)
    seen = False
    for t in range(len(wave)):
        depth, mask = garbage_frame(rng, garbage[t]) if t in garbage else (wave.depth_mm[t], wave.mask[t])
        pose = tracker.step(depth, mask)
        seen |= not pose.lost
        assert_pose_finite(pose, seen)
    assert seen


@settings(max_examples=6, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(height=st.floats(0.95, 2.15), seed=st.integers(0, 1000),
       motion=st.sampled_from(["wave", "arms_cross", "kick", "bend_forward"]))
def test_extreme_subject_heights(height, seed, motion, monkeypatch):
    # make_sequence draws a random adult (1.5-1.95 m); fix the subject to reach a child or a very
    # tall person (the thinner build of a child below 1.3 m)
    subject = Subject(height=height, girth=0.75 if height < 1.3 else 1.0)
    monkeypatch.setattr(Subject, "random", classmethod(lambda cls, rng: subject))
    seq = make_sequence(motion, frames=10, seed=seed, resolution=(W, H))
    assert float(seq.extras["subject_height"]) == height
    track = track_sequence(seq, TrackerConfig())
    found = np.flatnonzero(~track.lost)
    assert found.size
    assert np.isfinite(track.joints[found[0]:]).all() and np.isfinite(track.scale[found[0]:]).all()


@pytest.mark.parametrize("depth, mask, pattern", [
    (np.full((H, W), np.nan), np.ones((H, W), bool), "NaN, infinite or out-of-range"),
    (np.full((H, W), np.inf), np.ones((H, W), bool), "NaN, infinite or out-of-range"),
    (np.full((H, W), -1.0), np.ones((H, W), bool), "NaN, infinite or out-of-range"),
    (np.zeros((H, W), np.uint16), np.ones((H, W - 1), bool), r"mask: shape \(60, 79\), expected \(60, 80\)"),
    (np.zeros((2, H, W), np.uint16), np.ones((2, H, W), bool), r"depth_mm: shape \(2, 60, 80\), expected \(H, W\)"),
])
def test_step_refuses_non_finite_or_misshapen_frames(depth, mask, pattern, wave):
    from rangetrack.errors import InputError

    tracker = Tracker(TrackerConfig(), wave.intrinsics)
    with pytest.raises(InputError, match=pattern):
        tracker.step(depth, mask)


def test_float_depth_in_range_is_tracked_like_uint16(wave):
    a = Tracker(TrackerConfig(), wave.intrinsics).step(wave.depth_mm[0], wave.mask[0])
    b = Tracker(TrackerConfig(), wave.intrinsics).step(wave.depth_mm[0].astype(np.float32), wave.mask[0])
    assert np.array_equal(a.joints, b.joints)
