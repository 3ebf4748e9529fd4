"""The arm re-acquisition proposal: an arm that lost its blob in front of the trunk proposed onto it."""

import numpy as np

from rangetrack.body import default_body_model, reset_pose
from rangetrack.body.model import JI
from rangetrack.joints import JOINT_INDEX
from rangetrack.tracker import TrackerConfig
from rangetrack.tracker.arm_reacquisition import arm_capsules, arm_reacquisition_starts
from rangetrack.tracker.search import Searcher

BODY = default_body_model()
CAPS = arm_capsules(BODY.cap_names)
CHEST = list(BODY.cap_names).index("chest")


def _scene(arm_explains: bool = False):
    """The reset pose 1.5 m away, arms hanging; the trunk's front explained by the chest, and a
    blob of a hand 0.45 m in front of the left shoulder that the track's hanging arm does not
    explain (its points the chest's outliers, -1) or, with ``arm_explains``, does."""
    x = reset_pose(BODY, np.array([0.0, 0.0, 1.5]), 1.0)
    rng = np.random.default_rng(3)
    front = x[JI["left_shoulder"], 2] - 0.1  # (the trunk's front, a little nearer than its shoulders)
    trunk = np.c_[rng.uniform(-0.15, 0.15, 200), rng.uniform(-0.5, 0.0, 200), np.full(200, front)]
    hand = x[JI["left_shoulder"]] + [0.0, 0.2, -0.45] + rng.normal(size=(25, 3)) * 0.015
    points = np.concatenate([trunk, hand])
    corr = np.r_[np.full(200, CHEST), np.full(25, CAPS[0][1] if arm_explains else -1)]
    return x, points, corr, hand


def _starts(x, points, corr, detections=None):
    return arm_reacquisition_starts(x, points, corr, np.zeros(len(corr)), CAPS, detections, 0.15, 0.04, 0.06, 5)


def test_an_arm_that_lost_its_blob_is_proposed_onto_it_with_its_bones_kept():
    x, points, corr, hand = _scene()
    starts = _starts(x, points, corr)
    sh, el, ha = JI["left_shoulder"], JI["left_elbow"], JI["left_hand"]
    left = [s for s, moved in starts if moved == (el, ha)]
    assert len(left) == 2  # the elbow bent down, and out
    nearest = hand[np.argmin(hand[:, 2])]
    for s in left:
        assert np.linalg.norm(s[ha] - nearest) < 0.05
        for a, b in ((sh, el), (el, ha)):
            assert np.isclose(np.linalg.norm(s[a] - s[b]), np.linalg.norm(x[a] - x[b]))
        others = [j for j in range(len(x)) if j not in (el, ha)]
        assert np.array_equal(s[others], x[others])
    assert left[0][el, 1] > left[1][el, 1]  # (camera y down: the first elbow lower)


def test_an_arm_that_explains_the_blob_or_nothing_in_front_proposes_nothing():
    x, points, corr, _ = _scene(arm_explains=True)
    assert _starts(x, points, corr) == []
    x, points, corr, _ = _scene()
    assert _starts(x, points[:200], corr[:200]) == []  # (the trunk alone: nothing in front)


def test_a_hand_vote_goes_to_the_nearer_shoulder_whatever_its_label():
    x, points, corr, hand = _scene(arm_explains=True)
    vote = hand.mean(axis=0)
    det = np.array([[JOINT_INDEX["right_hand"], *vote, 0.8]])
    starts = _starts(x, points, corr, det)
    assert len(starts) == 1
    start, moved = starts[0]
    assert moved == (JI["left_elbow"], JI["left_hand"]) and np.linalg.norm(start[JI["left_hand"]] - vote) < 0.03


def test_the_generator_runs_unless_switched_off():
    names = lambda c: [g.name for g in Searcher(c).generators]  # noqa: E731
    assert "arm re-acquisition" in names(TrackerConfig.preset("full"))
    assert "arm re-acquisition" not in names(TrackerConfig.preset("full").with_(arm_reacquire_ahead=None))
    assert "arm re-acquisition" not in names(TrackerConfig.preset("aicp"))
