"""Per-joint states and confidences in the track formats (FORMAT.md), and files without them."""

import json

import numpy as np
import pytest

from rangetrack.errors import InputError
from rangetrack.io import Track, load_track_npz, save_track_npz, write_track
from rangetrack.io.conventions import K4A, KINECT_V1
from rangetrack.io.skeleton_csv import load_skeleton_csv, save_skeleton_csv
from rangetrack.io.track import track_arrays
from rangetrack.joints import JOINT_INDEX, JOINT_INFERRED, JOINT_TRACKED


def _track(t=3, states=True, seed=0):
    rng = np.random.default_rng(seed)
    state = np.full((t, 15), JOINT_TRACKED, np.uint8)
    state[:, JOINT_INDEX["left_knee"]] = JOINT_INFERRED
    conf = np.where(state == JOINT_TRACKED, 0.9, 0.25).astype(np.float32)
    objective = np.zeros(t)
    objective[1] = np.nan  # a lost frame
    return Track.from_frames(rng.normal(size=(t, 15, 3)), np.ones(t), np.zeros(t), objective,
                             joint_state=state if states else None, joint_confidence=conf if states else None)


def test_npz_round_trip_keeps_states(tmp_path):
    tr = _track()
    save_track_npz(tr, tmp_path / "t.npz")
    back = load_track_npz(tmp_path / "t.npz")
    np.testing.assert_array_equal(back.joint_state, tr.joint_state)
    np.testing.assert_array_equal(back.joint_confidence, tr.joint_confidence)
    assert back.joint_state.dtype == np.uint8 and back.joint_confidence.dtype == np.float32


def test_a_file_without_states_loads_as_tracked_with_unknown_confidence(tmp_path):
    tr = _track(states=False)
    tr.joints[2, 4] = np.nan
    save_track_npz(tr, tmp_path / "t.npz")
    with np.load(tmp_path / "t.npz") as data:
        assert "joint_state" not in data and "joint_confidence" not in data
    back = load_track_npz(tmp_path / "t.npz")
    assert back.joint_state is None
    states = back.states()
    assert (states[0] == JOINT_TRACKED).all()
    assert (states[1] == JOINT_INFERRED).all()  # the lost frame: the pose held
    assert states[2, 4] == 0 and (np.delete(states[2], 4) == JOINT_TRACKED).all()
    assert np.isnan(back.confidences()).all()


@pytest.mark.parametrize("change, message", [
    (lambda a: a.pop("joint_confidence"), r"has joint_state but no 'joint_confidence'"),
    (lambda a: a.update(joint_state=a["joint_state"][:, :3]), r"joint_state has shape \(3, 3\), expected \(3, 15\)"),
    (lambda a: a.update(joint_state=np.full((3, 15), 5, np.uint8)), r"joint_state holds 5, expected 0"),
    (lambda a: a.update(joint_state=a["joint_state"].astype(np.float32)), r"joint_state has dtype float32"),
    (lambda a: a.update(joint_confidence=np.full((3, 15), 1.5, np.float32)), r"joint_confidence holds values outside 0-1"),
])  # fmt: skip
def test_malformed_states_refused(tmp_path, change, message):
    arrays = track_arrays(_track())
    change(arrays)
    np.savez(tmp_path / "t.npz", **arrays)
    with pytest.raises(InputError, match=message):
        load_track_npz(tmp_path / "t.npz")


def test_csv_and_jsonl_carry_states(tmp_path):
    tr = _track()
    write_track(tr, tmp_path / "t.csv")
    write_track(tr, tmp_path / "t.jsonl")
    lines = (tmp_path / "t.csv").read_text().splitlines()
    assert lines[0] == "frame,time,joint,x,y,z,state,confidence"
    knee = [ln for ln in lines if ",left_knee," in ln][0].split(",")
    assert knee[6:] == ["1", "0.250"]
    frame = json.loads((tmp_path / "t.jsonl").read_text().splitlines()[0])
    assert frame["state"]["left_knee"] == "inferred" and frame["state"]["head"] == "tracked"
    assert frame["confidence"]["head"] == pytest.approx(0.9)
    write_track(_track(states=False), tmp_path / "old.csv")  # without states: the layout as before
    assert (tmp_path / "old.csv").read_text().splitlines()[0] == "frame,time,joint,x,y,z"
    write_track(_track(states=False), tmp_path / "old.jsonl")
    assert "state" not in json.loads((tmp_path / "old.jsonl").read_text().splitlines()[0])


def test_convert_maps_our_states_onto_theirs(tmp_path):
    tr = _track()
    path = tmp_path / "k4a.csv"
    save_skeleton_csv(tr.joints, np.arange(3) / 30.0, path, K4A, tr.lost, tr.joint_state, tr.joint_confidence)
    rows = [ln.split(",") for ln in path.read_text().splitlines()]
    assert rows[0] == ["frame", "time", "joint", "x", "y", "z", "state", "confidence"]
    by = {(int(r[0]), r[2]): r for r in rows[1:]}
    assert by[(0, "KNEE_LEFT")][6:] == ["1", "0.250"]  # inferred: LOW
    assert by[(0, "KNEE_RIGHT")][6:] == ["2", "0.900"]  # tracked: MEDIUM, the SDK's highest
    assert by[(0, "PELVIS")][6] == "1" and by[(0, "HANDTIP_LEFT")][6:] == ["0", ""]
    assert by[(1, "KNEE_RIGHT")][6] == "1"  # a lost frame stays inferred
    # reading back with tracked joints only drops the inferred knee
    back, _ = load_skeleton_csv(path, K4A, min_state=2)
    assert np.isnan(back[0, JOINT_INDEX["left_knee"]]).all() and np.isfinite(back[0, JOINT_INDEX["right_knee"]]).all()
    # without our states, the direct joints are tracked, as before
    save_skeleton_csv(tr.joints, np.arange(3) / 30.0, tmp_path / "v1.csv", KINECT_V1)
    v1 = [ln.split(",") for ln in (tmp_path / "v1.csv").read_text().splitlines()]
    assert len(v1[0]) == 7 and [r[6] for r in v1 if r[0] == "0" and r[2] == "KNEE_LEFT"] == ["2"]


@pytest.mark.parametrize("ext", [".csv", ".jsonl"])
def test_text_tracks_read_their_states_back(tmp_path, ext):
    from rangetrack.io.track_files import load_track  # noqa: PLC0415

    tr = _track()
    write_track(tr, tmp_path / f"t{ext}")
    back = load_track(tmp_path / f"t{ext}")
    np.testing.assert_array_equal(back.joint_state, tr.joint_state)
    np.testing.assert_allclose(back.joint_confidence, tr.joint_confidence, atol=5e-4)
    write_track(_track(states=False), tmp_path / f"plain{ext}")
    assert load_track(tmp_path / f"plain{ext}").joint_state is None


@pytest.mark.parametrize("edit, message", [
    (lambda line: line.replace(",2,0.900", ",7,0.900", 1), r"row 2: state is '7', expected 0 \(not tracked\)"),
    (lambda line: line.replace(",2,0.900", ",2,1.900", 1), r"row 2: confidence is '1.900', expected a confidence in 0-1"),
    (lambda line: line.replace(",2,0.900", ",x,0.900", 1), r"row 2: state is 'x', expected 0"),
])  # fmt: skip
def test_a_bad_state_in_a_csv_track_is_refused(tmp_path, edit, message):
    from rangetrack.io.track_files import load_track  # noqa: PLC0415

    write_track(_track(), tmp_path / "t.csv")
    lines = (tmp_path / "t.csv").read_text().splitlines(keepends=True)
    lines[1] = edit(lines[1])
    (tmp_path / "t.csv").write_text("".join(lines))
    with pytest.raises(InputError, match=message):
        load_track(tmp_path / "t.csv")


@pytest.mark.parametrize("edit, message", [
    (lambda o: o["state"].update(head="seen"), r"line 1: state of head is 'seen', expected 0 \(not tracked\)"),
    (lambda o: o["confidence"].update(head=-0.5), r"line 1: confidence of head is -0.5, expected a confidence in 0-1"),
    (lambda o: o.pop("confidence"), r"line 1: state and confidence are dict and NoneType, expected both objects"),
    (lambda o: o["state"].update(nose="tracked"), r"line 1: state of joint 'nose', expected one of the 15"),
])  # fmt: skip
def test_a_bad_state_in_a_jsonl_track_is_refused(tmp_path, edit, message):
    from rangetrack.io.track_files import load_track  # noqa: PLC0415

    write_track(_track(), tmp_path / "t.jsonl")
    lines = (tmp_path / "t.jsonl").read_text().splitlines()
    obj = json.loads(lines[0])
    edit(obj)
    lines[0] = json.dumps(obj)
    (tmp_path / "t.jsonl").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=message):
        load_track(tmp_path / "t.jsonl")
