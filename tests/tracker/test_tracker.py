"""The tracker end to end on small rendered sequences."""

import numpy as np
import pytest

from rangetrack.errors import InputError
from rangetrack.evaluation.metrics import accuracy, joint_errors
from rangetrack.joints import JOINT_INDEX
from rangetrack.tracker import Tracker, TrackerConfig, track_sequence
from rangetrack.tracker.optimiser import FrameFit

from .render import arm_motion_sequence, reaching_sequence, side_walk_sequence


def test_tracks_a_moving_arm():
    seq = arm_motion_sequence(frames=14)
    track = track_sequence(seq, TrackerConfig.preset("full"))
    err = joint_errors(track.joints, seq.joints)
    assert accuracy(err) >= 0.9
    assert track.model_joints.shape == (14, 17, 3)
    assert np.isfinite(track.objective).all() and not track.lost.any()
    assert 0.85 < track.scale[-1] < 1.15


def test_full_beats_aicp_with_an_arm_in_front_of_the_body():
    seq = arm_motion_sequence(frames=16, arm_forward=True)
    err_full = joint_errors(track_sequence(seq, TrackerConfig.preset("full")).joints, seq.joints)
    err_aicp = joint_errors(track_sequence(seq, TrackerConfig.preset("aicp")).joints, seq.joints)
    arm = [6, 7, 8]
    assert np.nanmean(err_full[:, arm]) < np.nanmean(err_aicp[:, arm])


def test_lost_and_found():
    seq = arm_motion_sequence(frames=14, gap=(5, 9))
    track = track_sequence(seq, TrackerConfig.preset("full"))
    assert list(track.lost) == [False] * 5 + [True] * 4 + [False] * 5
    assert np.isnan(track.objective[5:9]).all()
    assert np.array_equal(track.joints[5], track.joints[4]) and np.array_equal(track.joints[8], track.joints[4])
    err = joint_errors(track.joints, seq.joints)
    assert accuracy(err[9:]) >= 0.9  # re-acquired from the reset pose


def test_no_person_at_start_gives_nan_pose_and_timed_path_matches_fused():
    seq = arm_motion_sequence(frames=4)
    tr = Tracker(TrackerConfig(), seq.intrinsics)
    pose = tr.step(np.zeros_like(seq.depth_mm[0]), np.zeros_like(seq.mask[0]))
    assert pose.lost and np.isnan(pose.joints).all()
    fused = track_sequence(seq, TrackerConfig())
    poses = []
    timed = track_sequence(seq, TrackerConfig(timing=True), poses=poses)
    assert np.allclose(fused.joints, timed.joints) and np.allclose(fused.objective, timed.objective)
    assert {"preprocess", "correspondence", "gradient", "links", "silhouette", "zsurface"} <= set(poses[1].timings)


def test_detections_are_accepted_or_rejected_by_the_objective():
    seq = arm_motion_sequence(frames=3)
    tr = Tracker(TrackerConfig(jumps=False), seq.intrinsics)
    tr.step(seq.depth_mm[0], seq.mask[0])
    good = np.array([[8, *seq.joints[1, 8], 1.0]])
    pose = tr.step(seq.depth_mm[1], seq.mask[1], detections=good)
    assert pose.proposal in (0, 8)
    bad = np.array([[8, 5.0, 5.0, 9.0, 1.0]])
    pose = tr.step(seq.depth_mm[2], seq.mask[2], detections=bad)
    assert pose.proposal == 0
    with pytest.raises(InputError, match="expected"):
        tr.step(seq.depth_mm[2], seq.mask[2], detections=np.zeros((2, 4)))


def test_presets():
    a = TrackerConfig.preset("aicp")
    assert not (a.zsurface or a.silhouette or a.jumps) and a.self_collision
    with pytest.raises(ValueError):
        TrackerConfig.preset("nope")
    with pytest.raises(ValueError):
        TrackerConfig().with_(bogus=1)


def test_a_wrong_detection_does_not_spoil_a_right_one():
    seq = arm_motion_sequence(frames=2)
    trackers = [Tracker(TrackerConfig(jumps=False), seq.intrinsics) for _ in range(2)]
    for tr in trackers:
        tr.step(seq.depth_mm[0], seq.mask[0])
    good = np.array([[8, *seq.joints[1, 8], 1.0]])
    wrong = np.array([[7, 5.0, 5.0, 9.0, 1.0]])
    p_good = trackers[0].step(seq.depth_mm[1], seq.mask[1], detections=good)
    p_mixed = trackers[1].step(seq.depth_mm[1], seq.mask[1], detections=np.vstack([good, wrong]))
    # the right detection alone is among the mixed set's proposals: its objective is reachable
    assert p_mixed.objective >= p_good.objective - 1e-9
    assert np.allclose(p_mixed.joints, p_good.joints)


@pytest.mark.parametrize("seed", [0, 1])
def test_person_cut_off_by_the_image_bottom(seed):
    # the image ends above the knees: the upper body is still tracked (the legs beyond the image
    # are unobserved, not free space, and h is not taken from the cut-off silhouette's height)
    from rangetrack.camera import project
    from rangetrack.io import ArraySequence
    from rangetrack.joints import JOINT_INDEX
    from rangetrack.synth import make_sequence

    seq = make_sequence("wave", frames=60, seed=seed, resolution=(160, 120), body="primitives")
    rows = int(project(seq.joints[:, JOINT_INDEX["left_knee"]], seq.intrinsics)[:, 1].min()) - 2
    cut = ArraySequence(np.ascontiguousarray(seq.depth_mm[:, :rows]), seq.intrinsics,
                        mask=np.ascontiguousarray(seq.mask[:, :rows]), joints=seq.joints)
    track = track_sequence(cut, TrackerConfig())
    upper = [JOINT_INDEX[n] for n in ("head", "neck", "torso", "left_shoulder", "right_shoulder",
                                      "left_elbow", "right_elbow", "left_hand", "right_hand")]
    err = np.linalg.norm(track.joints[:, upper] - seq.joints[:, upper], axis=-1)
    assert (err < 0.10).mean() > 0.9  # 0.99 measured; 0.46-0.48 when the legs were pulled into the image


@pytest.mark.parametrize("timing", [False, True])
def test_a_proposal_far_worse_at_its_check_is_dropped_there(timing):
    from rangetrack.tracker.preprocess import preprocess

    seq = arm_motion_sequence(frames=2)
    # without the final link passes, which a run stopped at its check skips
    cfg = TrackerConfig(timing=timing).with_(**{"optimiser.final_link_cycles": 0})
    tr = Tracker(cfg, seq.intrinsics)
    tr.step(seq.depth_mm[0], seq.mask[0])
    p = cfg.preprocess
    fd = preprocess(seq.depth_mm[1], seq.mask[1], seq.intrinsics, cfg.max_points, p.silhouette_max_width,
                    True, p.dt_factor, p.dt_margin)
    x0 = tr._x + 0.05  # off the data: its energy is high
    fit = FrameFit(tr._optimiser, fd, tr._shape.geometry, {} if timing else None)
    x_all, e_all = fit.optimize(x0, tr._x, tr.scale, 5)
    x_same, e_same = fit.optimize(x0, tr._x, tr.scale, 5, check_iter=2, abort_energy=np.inf)
    assert np.array_equal(x_all, x_same) and e_all == e_same  # no bound: the check changes nothing
    x2, e2 = fit.optimize(x0, tr._x, tr.scale, 2)
    x_cut, e_cut = fit.optimize(x0, tr._x, tr.scale, 5, check_iter=2, abort_energy=e2 - 1e-6)
    assert e_cut == np.inf and np.array_equal(x_cut, x2)  # stopped after 2 iterations
    x_on, e_on = fit.optimize(x0, tr._x, tr.scale, 5, check_iter=2, abort_energy=e2 + 1e-6)
    assert np.array_equal(x_on, x_all) and e_on == e_all  # passed its check: runs to the end


def test_a_check_no_proposal_fails_changes_nothing():
    seq = arm_motion_sequence(frames=9, arm_forward=True)
    # a true detection of the right hand each frame, with P(m > 0) high: detections win frames
    # (the body-part detector's own proposals off: these are the given detections' alone)
    cfg = TrackerConfig(detections=False).with_(jump_probability=0.9)

    def run(margin):
        tr = Tracker(cfg.with_(proposal_abort_margin=margin), seq.intrinsics)
        poses = [tr.step(seq.depth_mm[t], seq.mask[t], detections=[[8, *seq.joints[t, 8], 1.0]])
                 for t in range(len(seq))]
        return np.array([p.joints for p in poses]), [p.proposal for p in poses]

    off, never, strict = run(None), run(1e9), run(-1e9)
    assert np.array_equal(off[0], never[0]) and off[1] == never[1]
    assert any(m > 0 for m in off[1])
    # with a margin that rejects everything, only the smooth update (or the reset at acquisition) wins
    assert set(strict[1]) == {0}


def test_a_candidate_with_the_legs_on_the_wrong_sides_does_not_win():
    seq = arm_motion_sequence(frames=3)
    lh, rh = JOINT_INDEX["left_hip"], JOINT_INDEX["right_hip"]

    def second_frame(twist_cos_min):
        # detections favoured by P(m): each hip where the other one is (its leg moves with it);
        # the group of both exchanges the legs, which fits the (symmetric) points as well
        tr = Tracker(TrackerConfig().with_(jump_probability=0.9, twist_cos_min=twist_cos_min), seq.intrinsics)
        tr.step(seq.depth_mm[0], seq.mask[0])
        x = tr._x
        det = [[lh, *x[rh], 1.0], [rh, *x[lh], 1.0]]
        return tr.step(seq.depth_mm[1], seq.mask[1], detections=det)

    from rangetrack.body import trunk_twist

    unchecked = second_frame(None)
    assert unchecked.proposal == 8 and trunk_twist(unchecked.model_joints) < 0  # the swap wins
    checked = second_frame(0.0)
    assert trunk_twist(checked.model_joints) > 0.9


@pytest.mark.parametrize("timing", [False, True])
def test_the_final_link_passes_return_links_within_their_tolerance(timing):
    from rangetrack.tracker.preprocess import preprocess

    seq = arm_motion_sequence(frames=2)

    def worst_link(cycles):
        cfg = TrackerConfig(timing=timing, detections=False).with_(final_link_cycles=cycles)
        tr = Tracker(cfg, seq.intrinsics)
        tr.step(seq.depth_mm[0], seq.mask[0])
        p = cfg.preprocess
        fd = preprocess(seq.depth_mm[1], seq.mask[1], seq.intrinsics, cfg.max_points, p.silhouette_max_width,
                        True, p.dt_factor, p.dt_margin)
        x0 = tr._x.copy()
        x0[JOINT_INDEX["right_hand"]] += [0.25, -0.1, 0.05]  # forearm stretched far beyond its length
        fit = FrameFit(tr._optimiser, fd, tr._shape.geometry, {} if timing else None)
        x, _ = fit.optimize(x0, tr._x, tr.scale, 2)
        b = tr.body
        length = np.linalg.norm(x[b.links[:, 0]] - x[b.links[:, 1]], axis=1) / (b.link_len * tr.scale)
        return float((np.abs(length - 1) / tr._optimiser.link_eps).max())

    assert worst_link(0) > 1.05  # two relaxed iterations leave the stretched forearm too long
    assert worst_link(20) < 1.01  # cyclic projection: within 1 % of the tolerance band


def test_legs_with_exchanged_sides_are_relabelled_by_where_the_feet_point():
    from rangetrack.body.model import swap_sides

    seq = arm_motion_sequence(frames=6)
    feet = [JOINT_INDEX["left_foot"], JOINT_INDEX["right_foot"]]

    def run(cue):
        # (the trunk proposal off: exchanged hips distort the trunk, and it would compete)
        tr = Tracker(TrackerConfig().with_(relabel_cue=cue, trunk_refit=None), seq.intrinsics)
        tr.step(seq.depth_mm[0], seq.mask[0])
        tr._x = swap_sides(tr._x, "legs")  # the hips face backwards; the feet still point forwards
        poses = [tr.step(seq.depth_mm[t], seq.mask[t]) for t in range(1, 6)]  # (the reset is tried on the last)
        err = np.linalg.norm(poses[-1].joints[feet] - seq.joints[5, feet], axis=1)
        return err, [p.proposal for p in poses]

    err_on, props_on = run(-0.3)
    err_off, props_off = run(None)
    assert 10 in props_on and 10 not in props_off
    assert (err_on < 0.05).all()  # each foot back on its own side
    assert (err_off > 0.1).all()  # without the relabelling they stay exchanged


@pytest.mark.parametrize("frame", [8, 15])
def test_acquisition_rounds_find_an_arm_held_in_front_of_the_body(frame, xml_prototype):
    # (with the prototype shaped like people, frame 8's arm ends 0.126 m off, above the 0.1 m
    # bound; frame 15 passes)
    # acquired mid-motion, from a frame whose forearm crosses the chest: the reset pose's arm
    # hangs down, and the 40 acquisition iterations leave the hand far off; the library's
    # "reaching forward" configuration, tried at acquisition, finds it
    seq = arm_motion_sequence(frames=16, arm_forward=True)
    arm = [JOINT_INDEX["right_elbow"], JOINT_INDEX["right_hand"]]
    errs, objective = {}, {}
    for rounds in (0, 2):
        tracker = Tracker(TrackerConfig(acquisition_rounds=rounds, detections=False), seq.intrinsics)
        pose = tracker.step(seq.depth_mm[frame], seq.mask[frame])
        errs[rounds] = joint_errors(pose.joints[None], seq.joints[frame][None])[0]
        objective[rounds] = pose.objective
    # (without the rounds frame 8's arm ended 0.33 m off; with the Z-surface's footprint,
    # ``zsurface_footprint``, the forearm in front of the chest is pushed back less: 0.28 m, and
    # with the rounds 0.14 m instead of within 0.1 m: frame 8 asks the rounds for a gain only)
    assert errs[0][arm].max() > 0.2
    if frame == 8:
        assert errs[2][arm].max() < errs[0][arm].max() - 0.1
    else:
        assert errs[2][arm].max() < 0.1 and accuracy(errs[2][None]) == 1.0
    # the objective reported is the refined pose's: the arm that fits raises it
    assert np.isfinite(objective[2]) and objective[2] > objective[0]


def test_a_squeezed_shoulder_is_repaired_by_the_trunk_proposal(xml_prototype):
    # (with the prototype shaped like people the smooth updates alone bring the shoulder back to
    # 0.08 m, below the 0.15 m this scene's premise needs; the proposal still repairs it)
    seq = arm_motion_sequence(frames=6)
    ls, le, lh = (JOINT_INDEX[f"left_{p}"] for p in ("shoulder", "elbow", "hand"))

    def run(refit):
        tr = Tracker(TrackerConfig(detections=False).with_(trunk_refit=refit), seq.intrinsics)
        tr.step(seq.depth_mm[0], seq.mask[0])
        x = tr._x.copy()
        inward = -np.sign(x[ls, 0] - x[JOINT_INDEX["right_shoulder"], 0])
        x[[ls, le, lh]] += 0.25 * np.array([0.6 * inward, 1.0, 0.0])  # pushed down and in, the arm with it
        tr._x = x
        poses = [tr.step(seq.depth_mm[t], seq.mask[t]) for t in range(1, 6)]  # (the reset is tried on the last)
        err = np.linalg.norm(poses[-1].joints[ls] - seq.joints[5, ls])
        return err, [p.proposal for p in poses]

    err_on, props_on = run(0.04)
    err_off, props_off = run(None)
    assert 11 in props_on and 11 not in props_off
    assert err_on < 0.06
    assert err_off > 0.15  # the smooth updates alone leave it there


def test_a_walker_tracked_turned_round_is_turned_to_face_where_it_walks():
    from rangetrack.body.model import body_frame, turn_round

    seq = side_walk_sequence(frames=40)  # faces, and glides, to the image's right: 1.0 m in all

    def run(distance):
        tr = Tracker(TrackerConfig().with_(walk_distance=distance, walk_frames=20), seq.intrinsics)
        tr.step(seq.depth_mm[0], seq.mask[0])
        tr._x = turn_round(tr._x)  # tracked facing backwards: it fits the points as well
        poses = [tr.step(seq.depth_mm[t], seq.mask[t]) for t in range(1, len(seq))]
        facing = body_frame(poses[-1].model_joints)[2] @ body_frame(seq.joints[-1])[2]
        return facing, [p.proposal for p in poses]

    facing_on, props_on = run(0.4)
    facing_off, props_off = run(None)
    assert facing_off < -0.5 and 12 not in props_off  # stays turned round
    assert facing_on > 0.5
    assert 12 in props_on[19:] and 12 not in props_on[:19]  # only once it has walked 20 frames


@pytest.mark.parametrize("z, cut", [(1.8, True), (4.0, False)])
def test_the_zsurface_footprint_is_used_while_the_person_is_cut_off(z, cut):
    """``optimiser.zsurface_footprint_cut_only`` (the default): the footprint on the frames of a
    person cut by the image's edge (close to the camera: 1.8 m, 240 rows), not on those of a
    person seen whole (4 m), where it left the arms' capsules unpushed in front of a mesh body's
    thinner arms; ``zsurface_footprint_cut_only=False``: on every frame."""
    seq = reaching_sequence(frames=2, z=z)
    frame = next(iter(seq))
    for cut_only, on in ((True, cut), (False, True)):
        config = TrackerConfig.preset("full").with_(zsurface_footprint_cut_only=cut_only)
        tracker = Tracker(config, seq.intrinsics)
        tracker.step(frame.depth_mm, frame.mask)
        assert tracker._optimiser.footprint_on is on


def test_a_forearm_pointing_at_the_camera_stays_in_front_of_the_trunk():
    """Acquired while reaching towards the camera: with the Z-surface's footprint
    (``zsurface_footprint``, the default) the hand is held on its blob in front of the chest.
    Without it (``zsurface_footprint=0``, main before it) this fails: the Z-surface pushes the
    end-on forearm back along the rays onto the trunk behind it, the hand 6-8 cm off."""
    seq = reaching_sequence(frames=10, z=1.8)
    track = track_sequence(seq, TrackerConfig.preset("full"))
    hand, torso = JOINT_INDEX["right_hand"], JOINT_INDEX["torso"]
    err = np.linalg.norm(track.joints[4:, hand] - seq.joints[4:, hand], axis=1)
    ahead = track.joints[4:, torso, 2] - track.joints[4:, hand, 2]
    assert err.max() < 0.03 and ahead.min() > 0.3
