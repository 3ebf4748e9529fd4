"""Multi-person metrics on hand-made cases whose figures are worked out by hand."""

import numpy as np
import pytest

from rangetrack.errors import InputError
from rangetrack.evaluation.people import evaluate_people, ignore_hidden, match_frames, pair_distances

T = 10


def people(t: int = T, xs=(0.0, 1.5)) -> np.ndarray:
    """(t, P, 15, 3) skeletons standing apart along x, walking slowly in z, 3 m away."""
    rng = np.random.default_rng(0)
    body = rng.normal(scale=0.3, size=(15, 3))
    out = np.zeros((t, len(xs), 15, 3))
    for k, x in enumerate(xs):
        out[:, k] = body + np.array([x, 0.0, 3.0]) + np.linspace(0, 0.2, t)[:, None, None] * np.array([0, 0, 1.0])
    return out


def test_perfect_track():
    gt = people()
    r = evaluate_people([5, 9], gt.copy(), [0, 1], gt)
    assert r["mota"] == 1.0 and r["idf1"] == 1.0 and r["idsw"] == 0
    assert r["misses"] == 0 and r["false_positives"] == 0 and r["matches"] == 2 * T
    assert r["accuracy"] == 1.0 and r["motp_m"] == 0.0
    assert r["per_person"][0]["accuracy"] == 1.0 and r["per_person"][1]["frames"] == T
    assert r["id_assignment"] == {0: 5, 1: 9}
    assert r["mostly_tracked"] == 2 and r["mostly_lost"] == 0
    assert r["missed_people"] == 0 and r["false_people"] == 0


def test_track_order_does_not_matter():
    gt = people()
    r = evaluate_people([9, 5], gt[:, ::-1].copy(), [0, 1], gt)
    assert r["mota"] == 1.0 and r["idf1"] == 1.0 and r["id_assignment"] == {0: 5, 1: 9}


def test_new_id_mid_track_is_one_switch():
    """Person 0 followed by track 5, then from frame 6 by a new track 7: exactly one switch."""
    gt = people()
    pred = np.full((T, 3, 15, 3), np.nan)
    pred[:6, 0] = gt[:6, 0]
    pred[6:, 2] = gt[6:, 0]
    pred[:, 1] = gt[:, 1]
    r = evaluate_people([5, 9, 7], pred, [0, 1], gt)
    assert r["idsw"] == 1 and r["per_person"][0]["idsw"] == 1 and r["per_person"][1]["idsw"] == 0
    assert r["misses"] == 0 and r["false_positives"] == 0
    assert r["mota"] == pytest.approx(1 - 1 / 20)
    # IDF1: person 0 is track 5 for 6 of its 10 frames; IDTP = 6 + 10, 4 false and 4 missed
    assert r["idf1"] == pytest.approx(32 / (32 + 4 + 4))
    assert r["accuracy"] == 1.0  # the pose is right throughout: identity is not accuracy


def test_two_tracks_exchanging_people_is_a_switch_each():
    """Tracks 5 and 9 swap people at frame 5: one switch per person, two in all (CLEAR-MOT)."""
    gt = people()
    pred = gt.copy()
    pred[5:] = gt[5:, ::-1]
    r = evaluate_people([5, 9], pred, [0, 1], gt)
    assert r["idsw"] == 2 and r["per_person"][0]["idsw"] == 1 and r["per_person"][1]["idsw"] == 1
    assert r["mota"] == pytest.approx(1 - 2 / 20)
    assert r["idf1"] == pytest.approx(0.5)  # IDTP 5 + 5 of 20 and 20: 2 * 10 / (20 + 20)


def test_missing_person_lowers_mota_by_its_frames():
    gt = people()
    pred = gt.copy()
    pred[2:6, 1] = np.nan  # person 1 not reported for 4 frames
    r = evaluate_people([5, 9], pred, [0, 1], gt)
    assert r["misses"] == 4 and r["false_positives"] == 0 and r["idsw"] == 0
    assert r["mota"] == pytest.approx(1 - 4 / 20)
    assert r["per_person"][1]["accuracy"] == pytest.approx(6 / 10)  # a missed frame is all wrong
    assert r["per_person"][1]["matched_frames"] == 6
    assert r["accuracy"] == pytest.approx(16 / 20)


def test_false_track_counts_false_positives():
    gt = people()
    pred = np.full((T, 3, 15, 3), np.nan)
    pred[:, :2] = gt
    pred[3:6, 2] = gt[3:6, 0] + np.array([5.0, 0, 0])  # a ghost 5 m away for 3 frames
    r = evaluate_people([5, 9, 4], pred, [0, 1], gt)
    assert r["false_positives"] == 3 and r["misses"] == 0
    assert r["mota"] == pytest.approx(1 - 3 / 20)
    assert r["false_people"] == 1 and r["pred_detections"] == 23


def test_gate_and_threshold():
    gt = people(xs=(0.0,))
    near = gt + np.array([0.06, 0.0, 0.0])  # 6 cm off: matched, every joint correct
    r = evaluate_people([1], near, [0], gt)
    assert r["matches"] == T and r["accuracy"] == 1.0 and r["motp_m"] == pytest.approx(0.06)
    off = gt + np.array([0.2, 0.0, 0.0])  # 20 cm: matched (gate 0.5 m) but every joint wrong
    r = evaluate_people([1], off, [0], gt)
    assert r["matches"] == T and r["accuracy"] == 0.0 and r["mota"] == 1.0
    far = gt + np.array([0.6, 0.0, 0.0])  # beyond the gate: a miss and a false positive each frame
    r = evaluate_people([1], far, [0], gt)
    assert r["matches"] == 0 and r["misses"] == T and r["false_positives"] == T and r["mota"] == -1.0
    assert r["missed_people"] == 1 and r["mostly_lost"] == 1 and r["idf1"] == 0.0


def test_continuity_keeps_a_valid_match():
    """Two people 0.3 m apart; track 5 stays with person 0 though it comes nearer person 1 in frame 5:
    CLEAR-MOT keeps a correspondence while it is within the gate, so no switch."""
    gt = people(xs=(0.0, 0.3))
    pred = gt.copy()
    pred[5, 0] = gt[5, 0] + np.array([0.2, 0.0, 0.0])  # 0.2 m from person 0, 0.1 m from person 1
    pred[5, 1] = gt[5, 1] + np.array([0.25, 0.0, 0.0])
    match, _ = match_frames(gt, pred)
    assert (match[:, 0] == 0).all() and (match[:, 1] == 1).all()
    assert evaluate_people([5, 9], pred, [0, 1], gt)["idsw"] == 0


def test_reentry_same_and_new_id():
    gt = people()
    gt[3:7, 1] = np.nan  # person 1 leaves the view for 4 frames
    same = gt.copy()
    r = evaluate_people([5, 9], same, [0, 1], gt)
    assert r["reentries"] == 1 and r["reentries_same_id"] == 1 and r["reentry_same_id_rate"] == 1.0
    assert r["gt_detections"] == 16 and r["mota"] == 1.0
    new = np.full((T, 3, 15, 3), np.nan)
    new[:, 0] = gt[:, 0]
    new[:3, 1] = gt[:3, 1]
    new[7:, 2] = gt[7:, 1]  # back under a new id
    r = evaluate_people([5, 9, 12], new, [0, 1], gt)
    assert r["reentries"] == 1 and r["reentries_same_id"] == 0 and r["reentry_same_id_rate"] == 0.0
    assert r["idsw"] == 1
    assert np.isnan(evaluate_people([5, 9], people(), [0, 1], people())["reentry_same_id_rate"])


def test_ignored_frames_neither_missed_nor_false():
    gt = people()
    pred = gt.copy()
    pred[4:7, 1] = np.nan  # hidden: the tracker reports nothing
    ignore = np.zeros((T, 2), bool)
    ignore[4:7, 1] = True
    r = evaluate_people([5, 9], pred, [0, 1], gt, gt_ignore=ignore)
    assert r["misses"] == 0 and r["mota"] == 1.0 and r["gt_detections"] == 17 and r["idf1"] == 1.0
    # a track that does report the hidden person is no false positive either
    r = evaluate_people([5, 9], gt.copy(), [0, 1], gt, gt_ignore=ignore)
    assert r["false_positives"] == 0 and r["mota"] == 1.0 and r["pred_detections"] == 17
    assert r["per_person"][1]["frames"] == 7


def test_pair_distances_leave_out_unknown_joints():
    gt = people(t=1, xs=(0.0,))
    pred = gt + np.array([0.1, 0.0, 0.0])
    pred[0, 0, :5] = np.nan
    gt[0, 0, 5] = np.nan
    d = pair_distances(gt, pred)
    assert d.shape == (1, 1, 1) and d[0, 0, 0] == pytest.approx(0.1)
    assert np.isinf(pair_distances(gt, np.full_like(gt, np.nan))).all()


def test_ignore_hidden():
    vis = np.array([[100, 10], [0, 0], [30, 400]])
    un = np.array([[100, 100], [0, 50], [100, 400]])
    np.testing.assert_array_equal(ignore_hidden(vis, un), [[False, True], [False, True], [False, False]])
    np.testing.assert_array_equal(ignore_hidden(vis, un, min_px=50), [[False, True], [False, True], [True, False]])


def test_bad_shapes():
    gt = people()
    with pytest.raises(InputError, match="expected \\(T, 2, 15, 3\\)"):
        evaluate_people([1, 2], gt[:, :1], [0, 1], gt)
    with pytest.raises(InputError, match="5 frames, expected 10"):
        evaluate_people([1, 2], gt[:5], [0, 1], gt)
    with pytest.raises(InputError, match="repeat"):
        evaluate_people([1, 1], gt, [0, 1], gt)


def test_flicker_at_the_edge_is_no_reentry():
    """A hand seen for two frames while the person is away (ignored) neither re-enters nor ends the absence."""
    gt = people()
    gt[3:8, 1] = np.nan
    gt[5, 1] = people()[5, 1]  # present in frame 5 only, a few pixels: ignored
    ignore = np.zeros((T, 2), bool)
    ignore[5, 1] = True
    pred = gt.copy()
    pred[5, 1] = np.nan
    r = evaluate_people([5, 9], pred, [0, 1], gt, gt_ignore=ignore)
    assert r["reentries"] == 1 and r["reentries_same_id"] == 1 and r["misses"] == 0
    r = evaluate_people([5, 9], pred, [0, 1], gt)  # not ignored: frame 5 is a re-entry, missed
    assert r["reentries"] == 2 and r["reentries_same_id"] == 1 and r["misses"] == 1


def test_per_joint_states_are_scored_per_person_over_the_matched_tracks():
    gt = people()
    pred = gt[:, ::-1].copy()  # track columns in the other order
    pred[:, 0, :5] += 0.5  # person 1's first five joints off (track column 0 is person 1)
    states = np.full(pred.shape[:3], 2, np.uint8)
    states[:, 0, :5] = 1  # ... and marked inferred by the track
    visible = np.ones(gt.shape[:3], bool)
    visible[:, 1, :5] = False  # truly hidden
    visible[:, 0, 14] = False  # one of person 0's joints hidden, marked tracked
    r = evaluate_people([9, 5], pred, [0, 1], gt, pred_states=states, gt_visible=visible)
    p0, p1 = r["per_person"][0], r["per_person"][1]
    assert p1["accuracy"] == pytest.approx(10 / 15) and p1["accuracy_tracked"] == 1.0
    assert p1["accuracy_visible"] == 1.0
    assert p1["joint_state"]["inferred_precision"] == 1.0 and p1["joint_state"]["inferred_recall"] == 1.0
    assert p0["joint_state"]["tracked_precision"] == pytest.approx(14 / 15)
    assert p0["joint_state"]["pairs"] == 15 * T
    assert r["joint_state"]["pairs"] == 30 * T and r["accuracy_tracked"] == 1.0
    # without states: no state keys
    assert "joint_state" not in evaluate_people([9, 5], pred, [0, 1], gt)
    with pytest.raises(InputError, match="pred_states"):
        evaluate_people([9, 5], pred, [0, 1], gt, pred_states=states[:, :1])


def test_people_joint_visibility_is_seen_on_the_persons_own_pixels():
    from rangetrack.camera import Intrinsics  # noqa: PLC0415
    from rangetrack.evaluation.people import people_joint_visibility  # noqa: PLC0415

    k = Intrinsics(100.0, 100.0, 40.0, 30.0)
    joints = np.zeros((1, 2, 15, 3))
    joints[0, :, :, 2] = 3.0
    joints[0, 1, :, 0] = 0.9  # person 1 at u = 70
    mask = np.zeros((1, 60, 80), np.uint8)
    depth = np.zeros((1, 60, 80), np.uint16)
    mask[0, 20:40, 30:50], depth[0, 20:40, 30:50] = 1, 3000  # person 0 around its joints
    mask[0, 20:40, 60:80], depth[0, 20:40, 60:80] = 2, 2000  # person 1 seen, but a metre nearer
    vis = people_joint_visibility(joints, mask, depth, k)
    assert vis.shape == (1, 2, 15) and vis[0, 0].all() and not vis[0, 1].any()
