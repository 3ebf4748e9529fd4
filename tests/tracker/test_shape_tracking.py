"""The tracker with the person's own body: convergence, lost frames, resets, another person."""

import numpy as np
import pytest

from rangetrack.body.shape import BodyShape, LENGTH_NAMES
from rangetrack.evaluation.shape_metrics import true_bone_lengths
from rangetrack.synth import make_sequence
from rangetrack.synth.body import Build, Subject
from rangetrack.tracker import Tracker, TrackerConfig

from .render import arm_motion_sequence

CFG = TrackerConfig.preset("full").with_(shape_adaptation=True, detections=False)
#: for the short capsule-rendered sequences: bones known after 10 frames
FAST = CFG.with_(shape_min_frames=10, shape_settle_frames=5)


def _track(tracker, seq, frames=None):
    for i, f in enumerate(seq):
        if frames is not None and i >= frames:
            break
        tracker.step(f.depth_mm, f.mask)


@pytest.fixture(scope="module")
def arm_seq():
    return arm_motion_sequence(frames=30)


def test_converges_to_a_non_prototype_subjects_bones(xml_prototype):
    """A rendered subject with long arms and short legs (not the renderer's
    surfaces, not the tracker's capsules): after 2 s the bones the build changed are closer to
    the truth than h times the prototype's (the arms: at most half as far), and within 1.5 cm of
    it.  (With the prototype shaped like people, whose upper arm is 0.173 of the height, this
    subject's, 1.06 x 0.186, lies beyond the link tolerance: held at its end, it is measured in 5
    frames, not 10.)"""
    subject = Subject(height=1.62, girth=1.1, build=Build(leg=0.94, arm=1.06, shoulder=1.12, hip=1.0))
    seq = make_sequence("wave", frames=60, seed=6016, subject=subject, body="primitives")
    tracker = Tracker(CFG, seq.intrinsics)
    _track(tracker, seq)
    truth = true_bone_lengths(seq.joints)
    est = tracker.shape
    proto = dict(zip(LENGTH_NAMES, tracker._shape.estimator.group_ref * tracker.scale))
    for bone in ("upper_arm", "forearm", "thigh"):
        assert est.length_count[bone] >= 10, bone
        err = abs(est.lengths_m[bone] - truth[bone])
        assert err < 0.015, (bone, est.lengths_m[bone], truth[bone])
        if bone != "thigh":  # (the legs' share of the height is the scale's to get right)
            assert err < 0.5 * abs(proto[bone] - truth[bone]), (bone, est.lengths_m[bone], truth[bone], proto[bone])


def test_kept_through_lost_frames_forgotten_by_reset(arm_seq):
    tracker = Tracker(FAST, arm_seq.intrinsics)
    _track(tracker, arm_seq, 25)
    before = tracker.shape
    assert before is not None and max(before.length_count.values()) >= 10
    f = list(arm_seq)[25]
    pose = tracker.step(f.depth_mm, np.zeros_like(f.mask))  # the person gone for a frame
    assert pose.lost and tracker.shape == before
    tracker.step(f.depth_mm, f.mask)  # re-acquired: the same person keeps the shape
    assert tracker.shape == before
    tracker.reset()
    assert tracker.shape is None


def _scaled_shape(shape: BodyShape, factor: float) -> BodyShape:
    return BodyShape({k: v * factor for k, v in shape.lengths_m.items()}, shape.length_sd_m,
                     shape.length_count, shape.radii_m, shape.radius_count, shape.scale)


def test_another_person_forgets_the_shape(arm_seq):
    """A stored shape of a much smaller person fits far worse than the prototype at the first
    acquisition and is dropped; the person's own stored shape is kept."""
    learn = Tracker(FAST, arm_seq.intrinsics)
    _track(learn, arm_seq, 25)
    own = learn.shape
    f = next(iter(arm_seq))
    same = Tracker(FAST, arm_seq.intrinsics, shape=own)
    same.step(f.depth_mm, f.mask)
    assert same.shape is not None and same.shape.lengths_m == pytest.approx(own.lengths_m, abs=0.02)
    other = Tracker(FAST, arm_seq.intrinsics, shape=_scaled_shape(own, 0.7))
    other.step(f.depth_mm, f.mask)
    assert other.shape is None


def test_without_adaptation_nothing_is_estimated(arm_seq):
    tracker = Tracker(CFG.with_(shape_adaptation=False), arm_seq.intrinsics)
    _track(tracker, arm_seq, 15)
    assert tracker.shape is None
    assert tracker._shape.estimator.version == 0


def test_time_of_flight_measures_with_the_relative_outlier_bound():
    """A time-of-flight sequence's flying pixels leave more than shape_max_outliers of the points
    unexplained in every frame: with the bound alone nothing is measured; relative to the
    sequence's own level (shape_outlier_ratio) the bones are, and the true lengths as estimated
    (bone_lengths) are as close to the truth as the calibrated prototype's or closer."""
    seq = make_sequence("wave", frames=60, seed=6026, sensor="tof", resolution=(176, 144), body="primitives")
    truth = np.array([true_bone_lengths(seq.joints)[n] for n in LENGTH_NAMES])
    absolute = Tracker(CFG.with_(shape_outlier_ratio=None), seq.intrinsics)
    _track(absolute, seq)
    assert absolute.shape is None
    relative = Tracker(CFG, seq.intrinsics)
    _track(relative, seq)
    assert relative.shape is not None and len(relative.shape.lengths_m) >= 6
    err = np.abs(relative._shape.estimator.bone_lengths(relative.scale) - truth)
    err_proto = np.abs(absolute._shape.estimator.bone_lengths(absolute.scale) - truth)
    assert np.median(err) <= np.median(err_proto) + 0.005 and np.median(err) < 0.02, (err, err_proto)


def test_released_links_track_as_without_adaptation(arm_seq):
    """shape_release_ratio below 0: every frame frees the next frame's links (the rendered frames
    often fit with no point unexplained, so 0 would not), so the shape, though measured, never
    acts: the poses are those without adaptation (and with the default ratio it does act on this
    sequence)."""
    poses = {}
    for name, cfg in (("off", FAST.with_(shape_adaptation=False)), ("released", FAST.with_(shape_release_ratio=-1.0)),
                      ("default", FAST)):
        tracker = Tracker(cfg, arm_seq.intrinsics)
        poses[name] = np.array([tracker.step(f.depth_mm, f.mask).joints for f in arm_seq])
        if name == "released":
            assert tracker.shape is not None and max(tracker.shape.length_count.values()) >= 10
    np.testing.assert_array_equal(poses["released"], poses["off"])
    assert not np.array_equal(poses["default"], poses["off"])
