"""Multi-person track files: round trip, malformed refused in one line, the exports' person column."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rangetrack.cli import main
from rangetrack.errors import InputError
from rangetrack.io import Track, load_track_npz, save_track_npz, write_track
from rangetrack.io.export_bvh import people_bvh_paths
from rangetrack.io.export_csv import HEADER, load_track_csv
from rangetrack.io.track import track_arrays
from tests.conftest import tiny_sequence


def _people_track(t=5, seed=0) -> Track:
    rng = np.random.default_rng(seed)
    pj = rng.normal(size=(t, 2, 15, 3))
    pj[:2, 1] = np.nan  # person 7 appears at frame 2
    scale = np.where(np.isfinite(pj[..., 0, 0]), 1.0, np.nan)
    obj = rng.normal(size=(t, 2))
    obj[:2, 1] = np.nan
    obj[3, 1] = np.nan  # hidden: predicted joints, no objective
    return Track(joints=pj[:, 0].copy(), scale=scale[:, 0].copy(), proposal=np.zeros(t, np.int16),
                 objective=obj[:, 0].copy(), person_ids=np.array([3, 7], np.int32), people_joints=pj,
                 people_scale=scale, people_objective=obj)


def test_people_track_round_trips(tmp_path):
    tr = _people_track()
    save_track_npz(tr, tmp_path / "t.npz")
    back = load_track_npz(tmp_path / "t.npz")
    assert list(back.person_ids) == [3, 7] and back.person_ids.dtype == np.int32
    np.testing.assert_array_equal(back.people_joints, tr.people_joints)
    np.testing.assert_array_equal(back.people_scale, tr.people_scale)
    np.testing.assert_array_equal(back.people_objective, tr.people_objective)
    np.testing.assert_array_equal(back.joints, tr.people_joints[:, 0])
    assert "2 people" in repr(back)


def test_single_person_track_file_has_no_people_keys():
    tr = _people_track()
    single = Track(tr.joints, tr.scale, tr.proposal, tr.objective)
    assert set(track_arrays(single)) == {"joints", "joint_names", "scale", "proposal", "objective", "format_version"}


@pytest.mark.parametrize("change, message", [
    (lambda a: a.pop("people_scale"), r"has person_ids but no 'people_scale'"),
    (lambda a: a.update(person_ids=np.array([3], np.int32)), r"person_ids has .*, expected \(P,\) with P >= 2"),
    (lambda a: a.update(person_ids=np.array([3, 3], np.int32)), r"person_ids holds repeated ids"),
    (lambda a: a.update(person_ids=np.array([3.0, 7.0])), r"person_ids .*int32"),
    (lambda a: a.update(people_joints=a["people_joints"][:, :, :14]), r"people_joints has .*, expected \(5, 2, 15, 3\)"),
    (lambda a: a.update(people_objective=a["people_objective"][:4]), r"people_objective has .*, expected \(5, 2\)"),
    (lambda a: a["people_joints"].__setitem__((0, 0, 0, 0), np.inf), r"people_joints holds infinite values"),
])
def test_malformed_people_track_is_refused(tmp_path, change, message):
    arrays = track_arrays(_people_track())
    change(arrays)
    path = tmp_path / "track.npz"
    np.savez(path, **arrays)
    with pytest.raises(InputError, match=message):
        load_track_npz(path)


def test_malformed_people_track_exits_2_in_one_line(tmp_path, capsys):
    seq = tiny_sequence(t=5)
    from rangetrack.io import save_sequence_npz

    save_sequence_npz(seq, tmp_path / "seq.npz")
    arrays = track_arrays(_people_track())
    arrays["person_ids"] = np.array([3, 3], np.int32)
    np.savez(tmp_path / "bad.npz", **arrays)
    status = main(["view", str(tmp_path / "seq.npz"), "--track", str(tmp_path / "bad.npz"), "-o", str(tmp_path / "v.png")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and "bad.npz: person_ids holds repeated ids" in err[0]


def test_csv_has_a_person_column_for_people_only(tmp_path):
    tr = _people_track()
    write_track(tr, tmp_path / "p.csv")
    lines = (tmp_path / "p.csv").read_text().splitlines()
    assert lines[0] == "frame,time,person,joint,x,y,z"
    # person 7 has no rows before frame 2; every row names its person
    assert not any(l.startswith(("0,", "1,")) and ",7," in l for l in lines[1:])
    assert len(lines) - 1 == 15 * (5 + 3)
    joints, _ = load_track_csv(tmp_path / "p.csv")
    np.testing.assert_allclose(joints, tr.people_joints[:, 0], atol=1e-6)
    single = Track(tr.joints, tr.scale, tr.proposal, tr.objective)
    write_track(single, tmp_path / "s.csv")
    assert (tmp_path / "s.csv").read_text().splitlines()[0] + "\n" == HEADER


def test_jsonl_lists_the_people_of_each_frame(tmp_path):
    tr = _people_track()
    write_track(tr, tmp_path / "p.jsonl")
    frames = [json.loads(l) for l in (tmp_path / "p.jsonl").read_text().splitlines()]
    assert [[p["person"] for p in f["people"]] for f in frames] == [[3], [3], [3, 7], [3, 7], [3, 7]]
    assert frames[3]["people"][1]["lost"] is True and frames[3]["people"][1]["objective"] is None
    assert frames[2]["people"][1]["joints"]["head"] == pytest.approx(tr.people_joints[2, 1, 0], abs=1e-6)


def test_bvh_writes_one_file_per_person(tmp_path):
    rng = np.random.default_rng(3)
    base = np.array([[0, -0.7, 3], [0, -0.5, 3], [0, -0.2, 3], [-0.2, -0.5, 3], [-0.25, -0.25, 3], [-0.3, 0, 3],
                     [0.2, -0.5, 3], [0.25, -0.25, 3], [0.3, 0, 3], [-0.1, 0, 3], [-0.1, 0.4, 3], [-0.1, 0.8, 3],
                     [0.1, 0, 3], [0.1, 0.4, 3], [0.1, 0.8, 3]], float)
    tr = _people_track()
    tr.people_joints = np.stack([base + rng.normal(scale=0.01, size=(5, 2, 15, 3))[:, k] for k in range(2)], axis=1)
    tr.people_joints[:2, 1] = np.nan
    write_track(tr, tmp_path / "out.bvh")
    paths = people_bvh_paths(tr, tmp_path / "out.bvh")
    assert [p.rsplit("/", 1)[-1] for p in paths] == ["out_p3.bvh", "out_p7.bvh"]
    for p in paths:
        text = open(p).read()
        assert text.startswith("HIERARCHY") and "Frames: 5" in text
    assert not (tmp_path / "out.bvh").exists()


def _with_states(tr: Track) -> Track:
    t, p = tr.people_joints.shape[:2]
    state = np.where(np.isfinite(tr.people_joints).all(axis=-1), 2, 0).astype(np.uint8)
    state[3, 1] = 1  # hidden: the prediction, inferred
    state[4, 0, :3] = 1  # three joints behind someone nearer
    conf = np.where(state == 2, 0.9, np.where(state == 1, 0.0, np.nan)).astype(np.float32)
    tr.people_joint_state, tr.people_joint_confidence = state, conf
    return tr


def test_people_states_round_trip_and_an_older_file_has_none(tmp_path):
    tr = _with_states(_people_track())
    save_track_npz(tr, tmp_path / "t.npz")
    back = load_track_npz(tmp_path / "t.npz")
    np.testing.assert_array_equal(back.people_joint_state, tr.people_joint_state)
    np.testing.assert_array_equal(back.people_joint_confidence, tr.people_joint_confidence)
    assert back.people_joint_state.dtype == np.uint8 and back.people_joint_confidence.dtype == np.float32
    old = _people_track()  # written before the people's states: read as before, without them
    save_track_npz(old, tmp_path / "old.npz")
    assert load_track_npz(tmp_path / "old.npz").people_joint_state is None


@pytest.mark.parametrize("change, message", [
    (lambda a: a.pop("people_joint_confidence"), r"has people_joint_state but no 'people_joint_confidence'"),
    (lambda a: a.update(people_joint_state=a["people_joint_state"][:, :1]),
     r"people_joint_state has .*, expected \(5, 2, 15\)"),
    (lambda a: a["people_joint_state"].__setitem__((0, 0, 0), 5), r"people_joint_state holds 5"),
    (lambda a: a["people_joint_confidence"].__setitem__((0, 0, 0), 1.5), r"people_joint_confidence holds values"),
    (lambda a: [a.pop(k) for k in ("person_ids", "people_joints", "people_scale", "people_objective")],
     r"has people_joint_state but no people_joints"),
])
def test_malformed_people_states_are_refused(tmp_path, change, message):
    arrays = track_arrays(_with_states(_people_track()))
    change(arrays)
    np.savez(tmp_path / "track.npz", **arrays)
    with pytest.raises(InputError, match=message):
        load_track_npz(tmp_path / "track.npz")


def test_csv_and_jsonl_carry_the_people_states(tmp_path):
    tr = _with_states(_people_track())
    write_track(tr, tmp_path / "p.csv")
    lines = (tmp_path / "p.csv").read_text().splitlines()
    assert lines[0] == "frame,time,person,joint,x,y,z,state,confidence"
    row = next(l for l in lines if l.startswith("3,") and ",7," in l).split(",")
    assert row[7:] == ["1", "0.000"]
    joints, _ = load_track_csv(tmp_path / "p.csv")
    np.testing.assert_allclose(joints, tr.people_joints[:, 0], atol=1e-6)
    write_track(tr, tmp_path / "p.jsonl")
    frames = [json.loads(l) for l in (tmp_path / "p.jsonl").read_text().splitlines()]
    assert frames[3]["people"][1]["state"]["head"] == "inferred"
    assert frames[4]["people"][0]["state"]["head"] == "inferred" and frames[4]["people"][0]["state"]["left_hip"] == "tracked"
    assert frames[2]["people"][0]["confidence"]["head"] == pytest.approx(0.9)
