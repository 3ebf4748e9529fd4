"""The detector's left and right are advisory while tracking: the track's own pose assigns them."""

import numpy as np
import pytest

from rangetrack.body import default_body_model
from rangetrack.body.model import turn_round
from rangetrack.detector.facing import lateral_axis
from rangetrack.evaluation.metrics import joint_errors
from rangetrack.joints import JOINT_INDEX as J
from rangetrack.joints import JOINT_NAMES, N_JOINTS
from rangetrack.synth import make_sequence
from rangetrack.tracker import Tracker, TrackerConfig
from rangetrack.tracker.proposals import REFIT_PROPOSAL, detector_candidates, sides_by_track


def _pose() -> np.ndarray:
    """The reference body 3 m in front of the camera, turned away from it (its back to the camera)."""
    body = default_body_model()
    x = turn_round(body.ref_joints.copy())
    x[:, 2] += 3.0
    return x


def _mirrored_detections(x: np.ndarray, shift: float = 0.0) -> np.ndarray:
    """What the shipped detector reports of a body seen from behind: every joint found, its left
    and right exchanged (it labels every body as if it faced the camera), optionally all moved
    ``shift`` metres sideways."""
    rows = []
    for name in JOINT_NAMES:
        seen = name.replace("left_", "@").replace("right_", "left_").replace("@", "right_")
        rows.append([J[name], *(x[J[seen]] + [shift, 0.0, 0.0]), 0.9])
    return np.array(rows)


def test_mirrored_labels_are_assigned_to_the_track_sides():
    x = _pose()
    det = _mirrored_detections(x)
    out = sides_by_track(det, x, 0.3)
    assert len(out) == N_JOINTS and (np.diff(out[:, 0]) > 0).all()  # still one row per joint, in joint order
    np.testing.assert_allclose(out[:, 1:4], x[out[:, 0].astype(int)])  # each on its own joint of the track
    # labels that agree with the track stay as they are; so does an arm whose sides no distance tells
    own = det.copy()
    own[:, 0] = np.arange(N_JOINTS)
    own[:, 1:4] = x[:N_JOINTS]
    np.testing.assert_array_equal(sides_by_track(own, x, 0.3), own)
    both = own.copy()
    for part in ("shoulder", "elbow", "hand"):
        pair = [J[f"left_{part}"], J[f"right_{part}"]]
        both[pair, 1:4] = 0.5 * (x[pair[0]] + x[pair[1]])  # each pair at its midpoint
    np.testing.assert_array_equal(sides_by_track(both, x, 0.3), both)


def test_one_limb_on_the_wrong_side_is_still_proposed_where_it_was_detected():
    x = _pose()
    det = np.array([[J[n], *x[J[n]], 0.9] for n in JOINT_NAMES])
    hand = J["left_hand"]
    det[hand, 1:4] = x[hand] + [0.0, -0.45, 0.0]  # the left hand raised, the track's left hand left behind
    out = sides_by_track(det, x, 0.3)
    np.testing.assert_array_equal(out, det)  # the shoulders and elbows decide the arms' sides
    starts = [cand.start for cand in detector_candidates(x, x, det, default_body_model(), 1.0, TrackerConfig())]
    assert any(np.allclose(s[hand], det[hand, 1:4]) for s in starts)


def test_no_detector_proposal_turns_a_turned_away_track_round():
    # the mirrored detections lie 0.35 m off the track: every joint disagrees, so the whole body
    # fitted to them is proposed too (detector.refit)
    x = _pose()
    det = _mirrored_detections(x, shift=0.35)
    body = default_body_model()
    lat = lateral_axis(x[:N_JOINTS])
    for track_sides, turned in ((True, False), (False, True)):
        cfg = TrackerConfig().with_(**{"detector.track_sides": track_sides, "detector.side_swap_cost": None})
        cands = detector_candidates(x, x, det, body, 1.0, cfg)
        assert any(c.m == REFIT_PROPOSAL for c in cands)
        facing = [float(lateral_axis(c.start[:N_JOINTS]) @ lat) < 0.0 for c in cands if c.m == REFIT_PROPOSAL]
        assert all(f == turned for f in facing), (track_sides, facing)  # (the labels as given turn it round)
    # by default the labels as given are proposed as well, but at a cost: only a track that fits
    # far worse than they do is turned round
    cfg = TrackerConfig()
    refits = [c for c in detector_candidates(x, x, det, body, 1.0, cfg) if c.m == REFIT_PROPOSAL]
    turned = [float(lateral_axis(c.start[:N_JOINTS]) @ lat) < 0.0 for c in refits]
    assert sorted(turned) == [False, True]
    own, swapped = (refits[turned.index(k)].log_pm for k in (False, True))
    assert own - swapped == pytest.approx(cfg.detector.side_swap_cost)


def _mirrored_share(est: np.ndarray, gt: np.ndarray) -> float:
    """The share of frames whose track faces the wrong way: its left-right axis more than 90
    degrees from the true one's in the camera's x-z plane (``benchmarks/bench_facing_track.py``)."""
    xz = np.array([1.0, 0.0, 1.0])
    return float((np.sum(lateral_axis(est) * xz * lateral_axis(gt), axis=1) < 0).mean())


def test_a_person_walking_away_is_not_turned_round_by_the_detector():
    # turns round, walks away from the camera, turns again and walks back: upright throughout.
    # With the detector's labels as given (main before session 13) the whole body fitted to them
    # turned the track round at frame 49 and again at 104, and it stayed mirrored to frame 249
    # (0.54 of the frames); the walking-direction proposal cannot help a body walking straight away
    seq = make_sequence("walk_away", frames=300, seed=1020)
    tracker = Tracker(TrackerConfig.preset("full"), seq.intrinsics)
    est = np.array([tracker.step(seq.depth_mm[t], seq.mask[t]).joints for t in range(len(seq))])
    assert _mirrored_share(est, seq.joints) <= 0.05
    assert (joint_errors(est, seq.joints) <= 0.1).mean() >= 0.85
