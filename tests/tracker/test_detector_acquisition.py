"""Acquisition with the body-part detector: mid-motion, upside down, cut off at the waist."""

from __future__ import annotations

import numpy as np
import pytest

from rangetrack.camera import Intrinsics
from rangetrack.evaluation.metrics import joint_errors
from rangetrack.joints import JOINT_INDEX
from rangetrack.synth import make_sequence
from rangetrack.tracker import Tracker, TrackerConfig


def _track(seq, start: int, frames: int, config: TrackerConfig):
    tracker = Tracker(config, seq.intrinsics)
    joints, proposals = [], []
    for t in range(start, start + frames):
        pose = tracker.step(seq.depth_mm[t], seq.mask[t])
        joints.append(pose.joints)
        proposals.append(pose.proposal)
    return np.asarray(joints), proposals


def _frame_accuracy(est, gt):
    return (joint_errors(est, gt) <= 0.1).mean(axis=1)


@pytest.fixture(scope="module")
def turned_wave():
    # waving, turned 120 degrees: the person shows the camera mostly the back, an arm raised
    return make_sequence("wave", frames=70, seed=11, yaw_deg=120.0, body="primitives")


@pytest.mark.xfail(strict=True, reason="issues 16, 25: the shipped detector takes a body seen from behind for one "
                   "seen from the front: the whole body fitted to its detections wins the acquisition with left and "
                   "right exchanged, 0.20 of joints within 10 cm. With TrackerConfig.facing and the facing model of "
                   "docs/detector.md (not shipped: no better on the mesh test split or the facing check set) 0.953 "
                   "(a mesh body 0.933)")
def test_mid_motion_turned_away_is_acquired_within_five_frames(turned_wave):
    seq = turned_wave
    start = 50
    hand = JOINT_INDEX["right_hand"], JOINT_INDEX["left_hand"]
    assert (seq.joints[start, hand, 1] < seq.joints[start, JOINT_INDEX["head"], 1]).any()  # an arm up
    est, _ = _track(seq, start, 15, TrackerConfig.preset("full"))
    acc = _frame_accuracy(est, seq.joints[start:start + 15])
    assert acc[5:].mean() >= 0.8, acc


@pytest.fixture(scope="module")
def hand_stand():
    return make_sequence("hand_stand", frames=150, seed=12, body="primitives")


@pytest.mark.xfail(strict=True, reason="issues 16, 25: the shipped detector's proposals of an upside-down body do "
                   "not fit better than the reset's; 0.15 of joints within 10 cm. With TrackerConfig.facing and the "
                   "facing model of docs/detector.md (not shipped) 0.96: the reset pose is tried upside down where "
                   "the estimate says so (a mesh body 0.35)")
def test_upside_down_body_is_acquired(hand_stand):
    seq = hand_stand
    head, feet = JOINT_INDEX["head"], [JOINT_INDEX["left_foot"], JOINT_INDEX["right_foot"]]
    # camera y points down: upside down, the head is below (larger y than) the feet
    inverted = np.flatnonzero(seq.joints[:, head, 1] > seq.joints[:, feet, 1].max(axis=1) + 0.5)
    assert len(inverted) > 10
    start = int(inverted[len(inverted) // 2]) - 5
    est, _ = _track(seq, start, 10, TrackerConfig.preset("full"))
    acc = _frame_accuracy(est, seq.joints[start:start + 10])
    assert acc[5:].mean() >= 0.8, acc
    assert (est[5:, head, 1] > est[5:, feet, 1].max(axis=1)).all()  # the track is upside down too


def test_body_cut_off_at_the_waist_keeps_its_legs_below_the_image():
    seq = make_sequence("wave", frames=20, seed=13, body="primitives")
    k = seq.intrinsics
    hips = [JOINT_INDEX["left_hip"], JOINT_INDEX["right_hip"]]
    knees = [JOINT_INDEX["left_knee"], JOINT_INDEX["right_knee"]]
    p = seq.joints[0, hips]
    rows = int(np.floor((k.fy * p[:, 1] / p[:, 2] + k.cy).min())) - 6  # the image ends above the hips
    depth = np.ascontiguousarray(seq.depth_mm[:, :rows])
    mask = np.ascontiguousarray(seq.mask[:, :rows])
    tracker = Tracker(TrackerConfig.preset("full"), Intrinsics(*k))
    for t in range(len(seq)):
        pose = tracker.step(depth[t], mask[t])
    j = pose.joints
    v = k.fy * j[:, 1] / j[:, 2] + k.cy
    assert (v[hips] > rows - 1).all() and (v[knees] > rows - 1).all(), v
    # the legs continue downwards from the hips, not folded up into the chest
    assert (j[knees, 1] > j[hips, 1] + 0.2).all()
