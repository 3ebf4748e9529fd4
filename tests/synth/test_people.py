"""Synthetic sequences of several people: one ray cast, exact labels, per-person ground truth."""

import numpy as np
import pytest

from rangetrack.errors import InputError
from rangetrack.io import load_sequence_npz, save_sequence_npz
from rangetrack.synth import make_sequence
from rangetrack.synth.people import SCENARIOS, plan_people, render_alone, render_people

SMALL = (96, 72)


@pytest.fixture(scope="module")
def crossing():
    plan = plan_people("crossing", 3, frames=40, seed=4, resolution=SMALL, body="primitives")
    return plan, render_people(plan)


def test_layout(crossing):
    plan, seq = crossing
    assert seq.n_people == 3 and len(seq) == 40
    np.testing.assert_array_equal(seq.person_ids, [0, 1, 2])
    assert seq.people_joints.shape == (40, 3, 15, 3) and seq.people_mask.shape == (40, 72, 96)
    assert set(np.unique(seq.people_mask)) <= {0, 1, 2, 3}
    # the single-person keys are person 0
    np.testing.assert_array_equal(seq.joints, seq.people_joints[:, 0])
    np.testing.assert_array_equal(seq.extras["mask_true"], seq.people_mask == 1)
    assert seq.mask.dtype == bool and (seq.mask & (seq.people_mask == 1)).sum() > 0.6 * (seq.people_mask == 1).sum()
    vis = seq.extras["people_visible_px"]
    np.testing.assert_array_equal(vis[:, 1], (seq.people_mask == 2).reshape(40, -1).sum(axis=1))
    assert (vis <= seq.extras["people_unoccluded_px"]).all()
    assert [str(m) for m in seq.extras["people_motion"]] == [p.motion for p in plan.people]


def test_labels_are_the_nearest_person(crossing):
    """Where a person's pixel is labelled, the measured depth is that person's surface, not one behind."""
    plan, seq = crossing
    for t in (0, 20, 39):
        for k in range(3):
            px = (seq.people_mask[t] == k + 1) & (seq.depth_mm[t] > 0)
            if px.sum() < 20:
                continue
            z_mm = np.median(seq.depth_mm[t][px])
            pelvis_z_mm = 1000 * seq.people_joints[t, k, 2, 2]  # torso joint
            assert abs(z_mm - pelvis_z_mm) < 350, (t, k, z_mm, pelvis_z_mm)


def test_people_differ(crossing):
    plan, _ = crossing
    heights = {round(p.subject.height, 4) for p in plan.people}
    assert len(heights) == 3
    assert plan.people[0].role == plan.people[1].role == "walk" and plan.people[2].role == "stand"


def test_crossing_passes_in_front(crossing):
    """The two walkers' order in depth stays the same while their image columns swap."""
    _, seq = crossing
    z = seq.people_joints[:, :2, 2, 2]
    assert (z[:, 0] < z[:, 1]).all()  # person 0 is always nearer
    u = seq.people_joints[:, :2, 2, 0] / z
    assert np.sign(u[0, 0] - u[0, 1]) != np.sign(u[-1, 0] - u[-1, 1])


def test_alone_is_the_same_person(crossing):
    plan, seq = crossing
    alone = render_alone(plan, 1)
    assert alone.n_people == 1 and not alone.is_multi_person and alone.name == f"{plan.name}_p1"
    np.testing.assert_array_equal(alone.joints, seq.people_joints[:, 1])
    # where nobody hides person 1, the alone mask is the label's pixels exactly
    t = int(np.argmax(seq.extras["people_visible_px"][:, 1] == seq.extras["people_unoccluded_px"][:, 1]))
    np.testing.assert_array_equal(alone.extras["mask_true"][t].astype(bool), seq.people_mask[t] == 2)
    np.testing.assert_array_equal(alone.extras["mask_true"].reshape(40, -1).sum(axis=1),
                                  seq.extras["people_unoccluded_px"][:, 1])  # fmt: skip


def test_passing_behind_is_hidden():
    plan = plan_people("passing_behind", 2, frames=240, seed=2, resolution=SMALL, body="primitives")
    seq = render_people(plan)
    vis, un = seq.extras["people_visible_px"][:, 1], seq.extras["people_unoccluded_px"][:, 1]
    frac = vis / np.maximum(un, 1)
    assert frac.min() < 0.35  # mostly hidden behind person 0 for a while
    assert frac[:10].min() > 0.8 and frac[-10:].min() > 0.8  # and (nearly) in the clear before and after
    assert (seq.people_joints[:, 1, 2, 2] > seq.people_joints[:, 0, 2, 2] + 1.2).all()


def test_enter_leave_reenters():
    plan = plan_people("enter_leave", 2, frames=240, seed=1, resolution=SMALL, body="primitives")
    seq = render_people(plan)
    absent = np.isnan(seq.people_joints[:, 1, 0, 0])
    assert not np.isnan(seq.people_joints[:, 0]).any()
    assert absent.any() and not absent[0] and not absent[-1]
    run = np.flatnonzero(absent)
    assert (np.diff(run) == 1).all(), "one absence, one re-entry"
    assert 15 <= run.size <= 150
    assert (seq.people_mask[absent] != 2).all()
    assert (seq.extras["people_unoccluded_px"][absent, 1] == 0).all()


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_each_scenario_renders_and_round_trips(scenario, tmp_path):
    plan = plan_people(scenario, 2, frames=160, seed=7, resolution=(64, 48), sensor="tof")
    seq = render_people(plan)
    path = tmp_path / "p.npz"
    save_sequence_npz(seq, path)
    back = load_sequence_npz(path)
    np.testing.assert_array_equal(back.people_mask, seq.people_mask)
    np.testing.assert_array_equal(back.people_joints, seq.people_joints)
    assert (seq.extras["people_visible_px"].max(axis=0) > 0).all()


def test_seeded():
    a = render_people(plan_people("side_by_side", 2, frames=3, seed=9, resolution=SMALL))
    b = render_people(plan_people("side_by_side", 2, frames=3, seed=9, resolution=SMALL))
    np.testing.assert_array_equal(a.depth_mm, b.depth_mm)
    np.testing.assert_array_equal(a.people_mask, b.people_mask)


def test_single_person_synth_unchanged():
    """Adding the people module draws nothing from make_sequence's stream."""
    seq = make_sequence("wave", frames=2, seed=0, resolution=SMALL)
    assert seq.person_ids is None and seq.n_people == 1


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(scenario="dance"), r"--scenario: unknown scenario 'dance', expected one of side_by_side"),
        (dict(n_people=5), r"--people: 5, expected 2 to 4 people"),
        (dict(n_people=1), r"--people: 1, expected 2 to 4 people"),
        (dict(scenario="enter_leave", frames=100), r"--frames: 100, expected at least 150 frames"),
        (dict(motions=["wave"]), r"--motion: 1 motions for 2 people"),
        (dict(scenario="crossing", motions=["wave", "cmu_131_01"]), r"person 0 walks in this scenario"),
        (dict(motions=["wave", "cmu_131_01"]), r"person 1 stands in this scenario"),
        (dict(motions=["wave", "moonwalk"]), r"unknown motion 'moonwalk' for person 1"),
    ],
)
def test_refused(kwargs, message):
    with pytest.raises(InputError, match=message):
        plan_people(**{"frames": 10, **kwargs})
