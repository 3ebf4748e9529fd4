import csv
import json

import numpy as np
import pytest
from bvh import Bvh

from rangetrack.errors import InputError
from rangetrack.io import Track, write_track
from rangetrack.io.export_bvh import BVH_FROM_CAM
from rangetrack.io.export_csv import load_track_csv
from rangetrack.joints import JOINT_NAMES
from tests.io._scene import rigid_joints, scene_sequence


def _track(joints):
    t = len(joints)
    objective = np.linspace(1.0, 2.0, t)
    objective[1] = np.nan
    return Track(joints=joints, scale=np.full(t, 1.05), proposal=(np.arange(t) % 3).astype(np.int16),
                 objective=objective)


def test_csv_rows_and_times(tmp_path):
    j = rigid_joints(4)
    j[2, 5] = np.nan
    write_track(_track(j), tmp_path / "t.csv")
    with open(tmp_path / "t.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["frame", "time", "joint", "x", "y", "z"]
    assert len(rows) == 1 + 4 * 15
    assert rows[1][:3] == ["0", "0.000000", "head"] and rows[16][:3] == ["1", "0.033333", "head"]
    back, times = load_track_csv(tmp_path / "t.csv")
    np.testing.assert_allclose(back, j, atol=1e-6)  # NaN where NaN
    # times from the sequence when given (25 fps here)
    seq = scene_sequence(t=4)
    write_track(_track(j), tmp_path / "s.csv", sequence=seq)
    np.testing.assert_allclose(load_track_csv(tmp_path / "s.csv")[1], np.arange(4) / 25.0)


def test_jsonl_objects(tmp_path):
    j = rigid_joints(3)
    write_track(_track(j), tmp_path / "t.jsonl")
    lines = (tmp_path / "t.jsonl").read_text().splitlines()
    assert len(lines) == 3
    objs = [json.loads(line) for line in lines]
    assert set(objs[0]) == {"frame", "time", "joints", "scale", "proposal", "objective"}
    assert list(objs[0]["joints"]) == list(JOINT_NAMES)
    assert objs[1]["objective"] is None and objs[2]["objective"] == 2.0 and objs[2]["proposal"] == 2
    np.testing.assert_allclose(objs[2]["joints"]["left_elbow"], j[2, 4], atol=1e-6)
    assert "NaN" not in (tmp_path / "t.jsonl").read_text()




def _fk_with_bvh_package(path):
    """Joint positions (T, J, 3) by the `bvh` package's parse and a forward kinematics of our own."""
    with open(path) as fh:
        mocap = Bvh(fh.read())
    names = mocap.get_joints_names()
    out = {n: np.zeros((mocap.nframes, 3)) for n in names}
    for t in range(mocap.nframes):
        glob = {}
        for n in names:  # parents come before children in file order
            chans = mocap.joint_channels(n)
            vals = mocap.frame_joint_channels(t, n, chans)
            rot = np.eye(3)
            pos = None
            for ch, v in zip(chans, vals):
                if ch.endswith("rotation"):
                    a = np.radians(v)
                    c, s = np.cos(a), np.sin(a)
                    m = {"X": [[1, 0, 0], [0, c, -s], [0, s, c]], "Y": [[c, 0, s], [0, 1, 0], [-s, 0, c]],
                         "Z": [[c, -s, 0], [s, c, 0], [0, 0, 1]]}[ch[0]]
                    rot = rot @ np.array(m)
            if "Xposition" in chans:
                pos = np.array([vals[chans.index(f"{a}position")] for a in "XYZ"])
            parent = mocap.joint_parent(n)
            offset = np.array(mocap.joint_offset(n))
            if parent is None:
                glob[n] = rot
                out[n][t] = pos + offset
            else:
                glob[n] = glob[parent.name] @ rot
                out[n][t] = out[parent.name][t] + glob[parent.name] @ offset
    return mocap, out


def test_bvh_round_trip_within_1mm_on_a_rigid_skeleton(tmp_path):
    j = rigid_joints(30, seed=3)
    write_track(_track(j), tmp_path / "t.bvh", sequence=scene_sequence(t=1))
    mocap, pos = _fk_with_bvh_package(tmp_path / "t.bvh")
    assert mocap.nframes == 30 and mocap.frame_time == pytest.approx(1 / 25.0)
    assert set(JOINT_NAMES) <= set(mocap.get_joints_names())
    assert len(mocap.joint_channels("pelvis")) == 6 and len(mocap.joint_channels("left_elbow")) == 3
    for i, name in enumerate(JOINT_NAMES):
        back_cam = pos[name] @ BVH_FROM_CAM  # BVH frame -> camera frame (its own inverse)
        err = np.linalg.norm(back_cam - j[:, i], axis=1).max()
        assert err < 1e-3, (name, err)


def test_bvh_varying_lengths_report_their_deviation(tmp_path):
    from rangetrack.io.export_bvh import save_track_bvh

    j = rigid_joints(20, seed=4)
    stretch = 1 + 0.05 * np.sin(np.arange(20))[:, None]  # forearm length changes by up to 5 %
    j[:, 5] = j[:, 4] + (j[:, 5] - j[:, 4]) * stretch
    dev = save_track_bvh(_track(j), tmp_path / "v.bvh")
    forearm = np.linalg.norm(j[:, 5] - j[:, 4], axis=1)
    assert dev == pytest.approx(np.abs(forearm - np.median(forearm)).max(), rel=1e-3)
    _, pos = _fk_with_bvh_package(tmp_path / "v.bvh")
    err = np.linalg.norm(pos["left_hand"] @ BVH_FROM_CAM - j[:, 5], axis=1).max()
    assert err == pytest.approx(dev, abs=1e-4)


def test_bvh_holds_rotations_over_nan_frames_and_refuses_a_joint_never_seen(tmp_path):
    j = rigid_joints(5)
    j[2, 7] = np.nan  # right elbow unknown in frame 2
    write_track(_track(j), tmp_path / "n.bvh")
    mocap, pos = _fk_with_bvh_package(tmp_path / "n.bvh")
    # the bones through the elbow keep frame 1's local rotation ...
    for name in ("right_shoulder", "right_elbow"):
        chans = mocap.joint_channels(name)
        assert mocap.frame_joint_channels(2, name, chans) == mocap.frame_joint_channels(1, name, chans)
    # ... everything else is still where it was observed
    for i, name in enumerate(JOINT_NAMES):
        if name not in ("right_elbow", "right_hand"):
            assert np.linalg.norm(pos[name][2] @ BVH_FROM_CAM - j[2, i]) < 1e-3, name
    j[:, 0] = np.nan
    with pytest.raises(InputError, match=r"joint head has no finite position in any frame"):
        write_track(_track(j), tmp_path / "m.bvh")
    assert not (tmp_path / "m.bvh").exists()


def test_unknown_extension_lists_writers(tmp_path):
    with pytest.raises(InputError, match=r"expected one of \.bvh, \.csv, \.jsonl, \.npz"):
        write_track(_track(rigid_joints(2)), tmp_path / "t.txt")


@pytest.mark.parametrize("motion", ["wave", "cartwheel", "hand_stand"])
def test_bvh_round_trip_on_rendered_ground_truth(tmp_path, motion):
    from tests.io._scene import rendered_sequence

    seq = rendered_sequence(motion, frames=40, width=80, height=60)
    write_track(_track(seq.joints), tmp_path / "g.bvh", sequence=seq)
    mocap, pos = _fk_with_bvh_package(tmp_path / "g.bvh")
    assert mocap.frame_time == pytest.approx(1 / seq.fps)
    err = max(np.linalg.norm(pos[n] @ BVH_FROM_CAM - seq.joints[:, i], axis=1).max() for i, n in enumerate(JOINT_NAMES))
    assert err < 1e-3
