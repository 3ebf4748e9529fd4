"""Several people tracked: ids through passing behind and re-entry, the single-person path unchanged."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rangetrack.joints import JOINT_INDEX
from rangetrack.synth import make_sequence
from rangetrack.tracker import Tracker, TrackerConfig, track_sequence
from rangetrack.tracker.multi import MultiTracker, track_people
from rangetrack.tracker.preprocess import occluder_lowres, preprocess
from tests.people_scenes import ids_per_person, people_scene, swap_scene

CFG = TrackerConfig.preset("full").with_(detections=False)


def _track(seq, max_people=2):
    """Track from the union of the people's masks (a foreground, split into people by the tracker)."""
    poses = []
    track = track_people(_foreground(seq), CFG, max_people, poses=poses)
    return track, poses


def _foreground(seq):
    """``seq`` with one foreground mask holding every person, no per-person masks."""
    return dataclasses.replace(seq, mask=seq.people_mask != 0, people_mask=None)


def test_a_person_passing_behind_another_keeps_their_id():
    seq = people_scene("passing_behind", 2)
    assert seq.extras["people_visible_px"][:, 1].min() < 0.2 * seq.extras["people_visible_px"][:, 1].max()
    track, poses = _track(seq)
    ids = ids_per_person(seq, track)
    assert all(len(s) == 1 for s in ids), ids
    assert ids[0] != ids[1]


def test_a_person_leaving_and_coming_back_gets_the_same_id():
    seq = people_scene("enter_leave", 0)
    visible = seq.extras["people_visible_px"][:, 1]
    gone = np.flatnonzero(visible == 0)
    assert len(gone) > 30 and (visible[gone[-1] + 1:] > 150).any()  # out of view for a second, then back
    track, poses = _track(seq)
    ids = ids_per_person(seq, track)
    assert all(len(s) == 1 for s in ids), ids
    assert ids[0] != ids[1]
    # the returning person was seen (tracked) after the re-entry, under the id from before
    c = list(track.person_ids).index(next(iter(ids[1])))
    assert np.isfinite(track.people_objective[gone[-1] + 1:, c]).sum() > 10
    assert set(track.person_ids) == ids[0] | ids[1]


@pytest.mark.parametrize("gap", [40, 75])
@pytest.mark.parametrize("max_people", [2, None])
def test_people_of_one_height_who_come_back_swapped_keep_their_ids(gap, max_people):
    # out of view 40 frames (hidden, claimed back by their predictions in each other's places)
    # or 75 (gone, new people matched by signature): the chest's width tells them apart
    seq = swap_scene(gap)
    h = seq.people_joints[0, :, 0, 1] - seq.people_joints[0, :, -1, 1]
    assert abs(h[0] - h[1]) < 0.03 * abs(h[1])  # one height
    track, _ = _track(seq, max_people)
    ids = ids_per_person(seq, track)
    assert all(len(s) == 1 for s in ids) and ids[0] != ids[1], ids
    back = seq.extras["people_visible_px"][45 + gap:]
    assert (back > 150).all()  # both seen again, in each other's places


def test_a_person_mostly_hidden_behind_another_is_carried_and_marked_inferred():
    seq = people_scene("passing_behind", 2)
    track, _ = _track(seq)
    ids = ids_per_person(seq, track)
    assert all(len(s) == 1 for s in ids) and ids[0] != ids[1], ids
    c = list(track.person_ids).index(next(iter(ids[1])))
    vis, full = seq.extras["people_visible_px"][:, 1], seq.extras["people_unoccluded_px"][:, 1]
    hidden = (full > 0) & (vis < 0.2 * full)
    assert hidden.sum() > 5
    state = track.people_joint_state[:, c]
    tracked = np.isfinite(track.people_joints[:, c]).all(axis=(1, 2))
    # behind the one in front most joints are inferred; in sight most are tracked
    assert (state[hidden & tracked] == 1).mean() > 0.8
    seen = (vis > 0.8 * full) & tracked
    assert (state[seen] == 2).mean() > 0.5
    assert track.people_joint_confidence.shape == track.people_joint_state.shape


def _same_track(a, b):
    assert b.person_ids is None
    for key in ("model_joints", "joints", "scale", "proposal"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    assert np.array_equal(a.objective, b.objective, equal_nan=True)


def test_one_person_at_most_is_exactly_the_single_person_track():
    seq = make_sequence("wave", frames=24, seed=3, resolution=(160, 120))
    seq.mask[10:14] = False  # the person lost for a few frames: held, as the single-person tracker does
    single = track_sequence(seq, CFG)
    assert single.lost[10:14].all()
    _same_track(single, track_people(seq, CFG, 1))
    # without a mask: the single-person segmenter's, as track_sequence's
    bare = dataclasses.replace(seq, mask=None)
    _same_track(track_sequence(bare, CFG), track_people(bare, CFG, 1))


def test_a_foreground_mask_of_two_people_is_split_into_them():
    seq = people_scene("side_by_side", 0, frames=30)
    union = _foreground(seq)
    for max_people in (2, None):
        track = track_people(union, CFG, max_people)
        assert track.person_ids is not None and len(track.person_ids) == 2
        ids = ids_per_person(union, track)
        assert all(len(s) == 1 for s in ids) and ids[0] != ids[1], ids
        assert all(np.isfinite(track.people_objective[-10:]).all(axis=0))


def test_per_person_masks_are_the_people_not_split():
    seq = people_scene("enter_leave", 0)
    track = track_people(seq, CFG, 2)
    # the labels are the people: the file's ids, one per person, the same after the re-entry
    assert sorted(track.person_ids) == sorted(seq.person_ids)
    ids = ids_per_person(seq, track)
    assert [s for s in ids] == [{int(i)} for i in seq.person_ids], ids


def test_no_occluder_is_the_single_person_step_bit_for_bit():
    seq = make_sequence("wave", frames=6, seed=4, resolution=(160, 120))
    a, b = Tracker(CFG, seq.intrinsics), Tracker(CFG, seq.intrinsics)
    zero = np.zeros((seq.height, seq.width), bool)
    for f in seq:
        pa = a.step(f.depth_mm, f.mask)
        pb = b.step(f.depth_mm, f.mask, occluder=zero)
        assert np.array_equal(pa.model_joints, pb.model_joints) and pa.objective == pb.objective


def test_occluder_is_not_free_space_but_not_foreground():
    seq = make_sequence("wave", frames=1, seed=4, resolution=(160, 120))
    f = seq.frame(0)
    occ = np.zeros(f.mask.shape, bool)
    occ[10:30, 5:25] = True
    plain = preprocess(f.depth_mm, f.mask, seq.intrinsics, 400, 80, True)
    with_occ = preprocess(f.depth_mm, f.mask, seq.intrinsics, 400, 80, True, occluder=occ)
    assert np.array_equal(plain.points, with_occ.points) and np.array_equal(plain.inside, with_occ.inside)
    ds = plain.ds
    cells = occluder_lowres(occ, ds).astype(bool)
    assert with_occ.inside_ds[cells].all()
    assert np.array_equal(with_occ.inside_ds[~cells], plain.inside_ds[~cells])


def test_people_are_yielded_with_ids_each_frame():
    seq = people_scene("side_by_side", 0, frames=30)
    mt = MultiTracker(CFG, seq.intrinsics, (seq.height, seq.width), seq.fps, max_people=2)
    frames = list(mt.iterate(seq))
    assert len(frames) == 30
    assert [p.id for p in frames[-1]] == [0, 1]
    for c, p in enumerate(sorted(frames[-1], key=lambda p: np.linalg.norm(p.joints[0] - seq.people_joints[29, 0]))):
        assert p.joints.shape == (15, 3) and not p.lost
    err = [min(np.mean(np.linalg.norm(p.joints - seq.people_joints[29, c], axis=1)) for p in frames[-1]) for c in range(2)]
    assert max(err) < 0.12


def test_a_person_found_again_without_motion_is_not_taken_for_hidden():
    # (a per-person mask's person back after being gone has a fresh motion model: nothing to
    # predict it by yet, so it is fitted, not carried)
    seq = make_sequence("wave", frames=1, seed=4, resolution=(160, 120))
    mt = MultiTracker(CFG, seq.intrinsics, (seq.height, seq.width), seq.fps, max_people=2)
    mt.step(seq.depth_mm[0], people_mask=seq.mask[0].astype(np.uint8))
    p = mt.people[0]
    p.motion = type(p.motion)(seq.fps, mt.identity)
    p.full_px = 1e6
    occ = np.ones((seq.height, seq.width), bool)
    assert p.last_model is not None and not mt._behind(p, 10, occ)


def test_joints_on_a_nearer_persons_pixels_are_inferred():
    seq = make_sequence("wave", frames=1, seed=4, resolution=(160, 120))
    mt = MultiTracker(CFG, seq.intrinsics, (seq.height, seq.width), seq.fps, max_people=2)
    joints = seq.joints[0].astype(np.float64)
    k = seq.intrinsics
    u = np.floor(k.fx * joints[:, 0] / joints[:, 2] + k.cx + 0.5).astype(int)
    v = np.floor(k.fy * joints[:, 1] / joints[:, 2] + k.cy + 0.5).astype(int)
    hidden = np.zeros(15, bool)
    hidden[[3, 4, 5]] = True
    occluder = np.zeros((seq.height, seq.width), bool)
    occluder[v[hidden], u[hidden]] = True
    state, confidence = np.full(15, 2, np.uint8), np.ones(15, np.float32)
    near = np.full((seq.height, seq.width), int(1000 * joints[:, 2].min() - 500), np.uint16)
    s, c = mt._behind_occluder(joints, state, confidence, occluder, near)
    assert (s[hidden] == 1).all() and (s[~hidden] == 2).all()
    assert (c[hidden] == 0).all() and (c[~hidden] == 1).all()
    assert (state == 2).all()  # (the tracker's own arrays are left alone)
    # the same pixels measured behind the joints hide nothing
    far = np.full((seq.height, seq.width), int(1000 * joints[:, 2].max() + 500), np.uint16)
    s, _ = mt._behind_occluder(joints, state, confidence, occluder, far)
    assert (s == 2).all()


def test_a_reacquisition_trial_is_kept_only_when_it_fits_the_same_person_better():
    seq = people_scene("passing_behind", 2)
    mt = MultiTracker(CFG, seq.intrinsics, (seq.height, seq.width), seq.fps, max_people=2)
    t = int(np.argmax(seq.extras["people_visible_px"][:, 1]))
    mask = seq.people_mask[t] == 2
    depth = np.ascontiguousarray(seq.depth_mm[t])
    good = Tracker(CFG, seq.intrinsics).step(depth, mask)
    p = mt._new_person(mask, depth, [])
    # carried at the right place, but crouched to 0.8 of the body: the fresh acquisition is kept
    small = dataclasses.replace(good, joints=good.joints.copy(), model_joints=good.model_joints.copy())
    hips = good.joints[[JOINT_INDEX["left_hip"], JOINT_INDEX["right_hip"]]].mean(axis=0)
    small.model_joints[:] = hips + 0.8 * (good.model_joints - hips)
    small.joints[:] = small.model_joints[:15]
    out = mt._reacquired(p, small, depth, mask, None)
    assert out is not small and mt._reacquisitions == 1
    # carried 1 m away: a fresh acquisition there is another place, not a better fit: refused
    away = dataclasses.replace(good, joints=good.joints + [1.0, 0.0, 0.0], model_joints=good.model_joints + [1.0, 0.0, 0.0])
    tracker = p.tracker
    assert mt._reacquired(p, away, depth, mask, None) is away
    assert p.tracker is tracker and mt._reacquisitions == 1


def test_a_person_cut_by_someone_nearer_is_told_from_one_at_the_edge():
    mask = np.zeros((120, 160), bool)
    mask[40:100, 0:20] = True
    occluder = np.zeros_like(mask)
    assert not MultiTracker._cut_by(mask, None, int(mask.sum()))
    occluder[40:100, 100:130] = True  # someone nearer, elsewhere
    assert not MultiTracker._cut_by(mask, occluder, int(mask.sum()))
    occluder[40:100, 20:30] = True  # beside it, hiding the rest
    assert MultiTracker._cut_by(mask, occluder, int(mask.sum()))


def _swollen_scene():
    """``side_by_side`` (60 frames) whose second person is joined from frame 20 on by a patch of
    'wall' beside it, 0.1 m behind at its edge, 0.5 m further on (far-range noise bridging a
    person to the wall behind, as in ``crossing_n3_s3004_tof``): one foreground with both."""
    seq = people_scene("side_by_side", 1, frames=60)
    depth, fg = seq.depth_mm.copy(), seq.people_mask != 0
    for t in range(20, len(seq)):
        me = seq.people_mask[t] == 2
        rows, cols = np.nonzero(me)
        z = int(np.median(depth[t][me]))
        c0 = cols.max() - 2
        assert c0 + 25 < seq.width - 5  # (away from the image's side)
        patch = np.zeros_like(me)
        patch[rows.min() + 5:rows.max() - 10, c0:c0 + 25] = True
        patch &= ~fg[t]
        ramp = z + 100 + 100 * np.clip(np.arange(seq.width) - c0, 0, 4)
        depth[t][patch] = np.broadcast_to(ramp, me.shape)[patch]
        fg[t] |= patch
    return seq, dataclasses.replace(seq, depth_mm=depth, mask=fg, people_mask=None)


def test_a_person_joined_by_the_wall_behind_is_fitted_to_its_own_pixels():
    seq, joined = _swollen_scene()
    assert (joined.mask[30] & (seq.people_mask[30] == 0)).sum() > (seq.people_mask[30] == 2).sum()  # more than doubled
    track = track_people(joined, CFG, 2)
    # the worst frame's mean joint error of the track nearest the person, frames 20-45
    err = min(np.linalg.norm(track.people_joints[20:46, c] - seq.people_joints[20:46, 1], axis=-1).mean(axis=-1).max()
              for c in range(len(track.person_ids)))
    # fitted to the patch it was 0.86-0.95 m off by frame 25; trimmed to its body it stays on the person
    assert err < 0.1, err


def test_a_swollen_silhouette_is_trimmed_to_the_predicted_body():
    seq, joined = _swollen_scene()
    mt = MultiTracker(CFG, seq.intrinsics, (seq.height, seq.width), seq.fps, max_people=2)
    for t in range(21):
        mt.step(joined.depth_mm[t], joined.mask[t])
    assert mt._trims == 1
    p = next(q for q in mt.people if np.linalg.norm(q.motion.last_joints - seq.people_joints[20, 1], axis=1).mean() < 0.1)
    mask = joined.mask[21] & (seq.people_mask[21] != 1)
    out, n = mt._trimmed(p, mask, np.ascontiguousarray(joined.depth_mm[21]))
    own = seq.people_mask[21] == 2
    assert n == out.sum() and (out & own).sum() > 0.9 * own.sum() and (out & ~own).sum() < 0.1 * (mask & ~own).sum()
    # a person walking in at the image's side grows fast: not trimmed
    side = np.zeros_like(mask)
    side[20:80, 0:10] = True
    assert mt._inside(mask) and not mt._inside(side)


def test_a_person_who_left_at_the_image_side_has_no_pose_while_away():
    seq = people_scene("enter_leave", 0)
    visible = seq.extras["people_visible_px"][:, 1]
    away = np.flatnonzero(visible == 0)
    track, _ = _track(seq)
    ids = ids_per_person(seq, track)
    assert all(len(s) == 1 for s in ids) and ids[0] != ids[1], ids
    c = list(track.person_ids).index(next(iter(ids[1])))
    # out of the view, not a prediction inside it (each such frame a false person); the person
    # who stayed is tracked throughout
    assert not np.isfinite(track.people_joints[away, c]).any()
    assert (track.people_joint_state[away, c] == 0).all()
    stay = list(track.person_ids).index(next(iter(ids[0])))
    assert np.isfinite(track.people_joints[away, stay]).all()
