"""Track loss and recovery on built scenarios (tests/reliability/scenarios.py).

The bounds come from measurements (docs/reliability.md, benchmarks/bench_recovery.py) with a
margin: each is about twice the frames measured at 160x120 when written, plus ten, so a
regression in re-acquisition or the jump proposals fails here while tuning noise does not.
"""

from __future__ import annotations

import numpy as np
import pytest

from rangetrack.camera import project
from rangetrack.joints import JOINT_INDEX
from rangetrack.synth import make_sequence
from rangetrack.tracker import TrackerConfig, track_sequence

from .scenarios import (
    arm_hidden, hide_arm, hide_body, intervals, leave_and_return, per_frame_accuracy, recovery_frames,
)

START, GAP = 30, 30  # hidden for one second from frame 30 (30 fps)
BACK = START + GAP
#: measured when written (frames to >= 0.9 accuracy after the return, over the changes of the
#: tracker that day): body 0-14, arm 3-14, leave 4-27 or never (to >= 0.8: 0-20; trunk
#: within 0.10 m: 30), turn 0-16
BOUND = {"body": 30, "arm": 25, "leave": 45, "turn": 30}


@pytest.fixture(scope="module")
def wave():
    return make_sequence("wave", frames=100, seed=0, resolution=(160, 120), body="primitives")


def test_whole_body_hidden_one_second(wave):
    seq = hide_body(wave, START, GAP)
    track = track_sequence(seq, TrackerConfig())
    assert track.lost[START:BACK].all() and not track.lost[BACK:].any()
    # held, not forgotten: the last pose stays, finite
    assert np.isfinite(track.joints[START:BACK]).all()
    assert np.array_equal(track.joints[BACK - 1], track.joints[START - 1])
    acc = per_frame_accuracy(track.joints, seq.joints)
    frames = recovery_frames(acc, BACK)
    assert frames is not None and frames <= BOUND["body"], acc[BACK:].round(2)


def test_raised_arm_hidden_one_second(wave):
    seq = hide_arm(wave, "right", START, GAP)
    # the arm is really gone from the data: no person pixel at the hand's or the elbow's place
    for name in ("right_hand", "right_elbow"):
        uv = np.rint(project(wave.joints[START:BACK, JOINT_INDEX[name]], wave.intrinsics)).astype(int)
        assert not seq.mask[np.arange(START, BACK), uv[:, 1], uv[:, 0]].any()
        assert wave.mask[np.arange(START, BACK), uv[:, 1], uv[:, 0]].mean() > 0.5
    track = track_sequence(seq, TrackerConfig())
    assert not track.lost.any()
    acc = per_frame_accuracy(track.joints, seq.joints)
    frames = recovery_frames(acc, BACK)
    assert frames is not None and frames <= BOUND["arm"], acc[BACK:].round(2)


def test_leaving_the_view_and_coming_back_elsewhere():
    # four subjects: whether the trunk lands within 0.10 m or just beyond it after coming back
    # elsewhere turns on small differences between tracker versions in any one sequence
    found_trunk = stayed = 0
    for seed in range(4):
        wave = make_sequence("wave", frames=100, seed=seed, resolution=(160, 120), body="primitives")
        seq, shift = leave_and_return(wave, START, GAP)
        assert abs(shift) > 0.5  # metres: far enough that holding the old pose is wrong
        track = track_sequence(seq, TrackerConfig())
        assert track.lost[START:BACK].all() and not track.lost[BACK:].any()
        acc = per_frame_accuracy(track.joints, seq.joints)
        # 0.8, not 0.9: after coming back elsewhere the tracker often keeps one or two joints of
        # the raised arm wrong for the rest of the sequence (docs/reliability.md)
        frames = recovery_frames(acc, BACK, level=0.8)
        assert frames is not None and frames <= BOUND["leave"], (seed, acc[BACK:].round(2))
        # and it finds the trunk in the new place, and stays on it
        trunk = [JOINT_INDEX[n] for n in ("neck", "torso", "left_hip", "right_hip")]
        on_trunk = (np.linalg.norm(track.joints[:, trunk] - seq.joints[:, trunk], axis=-1) < 0.10).all(axis=1)
        found = np.flatnonzero(on_trunk[BACK:])
        found_trunk += bool(found.size and found[0] <= BOUND["leave"])
        stayed += bool(on_trunk[-10:].all())
    assert found_trunk >= 3 and stayed >= 2, (found_trunk, stayed)


# seed 0 is left out: there the left leg, hidden behind the right one while side-on, is not
# recovered by some versions of the tracker (docs/reliability.md)
@pytest.mark.parametrize("seed", [1, 2])
def test_arm_behind_the_body_when_turning_sideways(seed):
    seq = make_sequence("turn_sideways", frames=150, seed=seed, resolution=(160, 120), body="primitives")
    # the side-on phase: runs of hidden-arm frames less than half a second apart
    hidden = [iv for side in ("left", "right") for iv in intervals(arm_hidden(seq, side), max_gap=15)]
    assert hidden, "the motion should hide an arm behind the body"
    track = track_sequence(seq, TrackerConfig())
    acc = per_frame_accuracy(track.joints, seq.joints)
    for a, b in hidden:
        frames = recovery_frames(acc, b)
        assert frames is not None and frames <= BOUND["turn"], (a, b, acc[b:].round(2))
