"""Close-range scenes: the cut, the camera's distance, the per-joint truth of what is seen."""

import json

import numpy as np
import pytest

from rangetrack.camera import Intrinsics
from rangetrack.cli import main
from rangetrack.errors import InputError
from rangetrack.io import load_sequence_npz, save_sequence_npz
from rangetrack.joints import JOINT_INDEX
from rangetrack.synth.benchmark import CLOSE_BENCHMARK, CloseItem, write_benchmark
from rangetrack.synth.closerange import CLOSE_MOTIONS, CUTS, SETTINGS, joint_visibility, make_close_sequence


@pytest.fixture(scope="module")
def desk():
    return make_close_sequence("reach", "desk", "hips", frames=40, seed=3, resolution=(160, 120))


def test_cut_at_the_hips_keeps_the_head_and_loses_the_legs(desk):
    in_view = desk.extras["joint_in_view"]
    for name in ("head", "neck", "left_shoulder", "right_shoulder"):
        assert in_view[:, JOINT_INDEX[name]].all(), name
    for name in ("left_knee", "right_knee", "left_foot", "right_foot"):
        assert not in_view[:, JOINT_INDEX[name]].any(), name
    # the truth is kept for every joint, in view or not
    assert np.isfinite(desk.joints).all()
    assert 0.6 <= float(desk.extras["camera_distance"]) <= 2.2


def test_visible_implies_in_view_and_the_hands_reach_towards_the_camera(desk):
    vis, in_view = desk.extras["joint_visible"], desk.extras["joint_in_view"]
    assert not (vis & ~in_view).any()
    assert vis[:, JOINT_INDEX["head"]].mean() > 0.9
    hands = desk.joints[:, [JOINT_INDEX["left_hand"], JOINT_INDEX["right_hand"]], 2]
    torso = desk.joints[:, JOINT_INDEX["torso"], 2]
    assert (torso[:, None] - hands).max() > 0.3  # a hand at least 30 cm in front of the torso


def test_joint_visibility_hand_worked():
    k = Intrinsics(100.0, 100.0, 19.5, 19.5)
    joints = np.zeros((15, 3))
    joints[:, 2] = 1.0
    joints[1] = (0.0, 0.0, -1.0)  # behind the camera
    joints[2] = (1.0, 0.0, 1.0)  # beyond the right edge
    joints[3, 2] = 2.0  # behind a nearer surface
    mask = np.zeros((40, 40), bool)
    mask[10:30, 10:30] = True
    z = np.where(mask, 0.95, np.inf)
    depth = np.where(mask, 950, 0).astype(np.uint16)
    in_view, visible = joint_visibility(joints, mask, z, depth, k)
    assert in_view[0] and not in_view[1] and not in_view[2] and in_view[3]
    assert visible[0] and not visible[3] and not visible[1:3].any()
    _, unmeasured = joint_visibility(joints, mask, z, np.zeros_like(depth), k)
    assert not unmeasured.any()  # no measured depth: nothing seen


def test_every_setting_motion_and_cut_in_both_parts():
    for part in ("tune", "test"):
        items = [i for i in CLOSE_BENCHMARK if i.split == part]
        assert {i.motion for i in items} == set(CLOSE_MOTIONS)
        assert {i.setting for i in items} == set(SETTINGS)
        assert {i.cut for i in items} == set(CUTS)
        assert {i.sensor for i in items} == {"kinect", "tof"}
        assert {tuple(i.resolution) for i in items} >= {(320, 240), (640, 480)}
    assert len({i.seed for i in CLOSE_BENCHMARK}) == len(CLOSE_BENCHMARK)


def test_close_split_written_apart_from_the_others(tmp_path, capsys):
    items = (CloseItem("tune", "face", "sofa", "chest", 7, resolution=(80, 60), frames=3),
             CloseItem("test", "stretch", "standing", "waist", 8, sensor="tof", resolution=(88, 72), frames=2))
    written = write_benchmark(tmp_path, workers=1, close=items, items=(), progress=False)
    assert not (tmp_path / "manifest.json").exists()
    listed = json.loads((tmp_path / "close" / "manifest.json").read_text())["sequences"]
    assert listed == written and [e["split"] for e in listed] == ["tune", "test"]
    seq = load_sequence_npz(tmp_path / listed[1]["file"])
    assert listed[1]["file"].startswith("close/test/") and len(seq) == 2
    assert seq.extras["joint_visible"].shape == (2, 15) and seq.extras["joint_visible"].dtype == bool
    assert 0.0 <= listed[0]["joints_visible"] <= listed[0]["joints_in_view"] <= 1.0
    assert all("body" not in e for e in listed)  # the primitive split's manifest as it was


def test_cli_renders_the_close_split_with_mesh_bodies(tmp_path, monkeypatch):
    from rangetrack.synth import benchmark

    small = (CloseItem("test", "face", "desk", "chest", 9, resolution=(80, 60), frames=2),)
    monkeypatch.setattr(benchmark, "CLOSE_BENCHMARK", small)
    assert main(["synth", "--benchmark", str(tmp_path), "--only", "close", "--body", "mesh", "--quiet"]) == 0
    listed = json.loads((tmp_path / "close" / "manifest.json").read_text())["sequences"]
    assert [e["body"] for e in listed] == ["mesh"]
    assert str(load_sequence_npz(tmp_path / listed[0]["file"]).extras["body"]) == "mesh"


def test_sequence_visibility_keys_validated(tmp_path):
    seq = make_close_sequence("face", "standing", "chest", frames=2, seed=1, resolution=(80, 60))
    seq.extras["joint_visible"] = seq.extras["joint_visible"][:, :4]
    save_sequence_npz(seq, tmp_path / "bad.npz")
    with pytest.raises(InputError, match=r"joint_visible has shape \(2, 4\), expected \(2, 15\) bool"):
        load_sequence_npz(tmp_path / "bad.npz")


def test_unknown_names_refused():
    with pytest.raises(InputError, match="unknown setting 'kitchen'"):
        make_close_sequence("reach", "kitchen")
    with pytest.raises(InputError, match="unknown cut 'knees'"):
        make_close_sequence("reach", "desk", "knees")
    with pytest.raises(InputError, match="unknown close-range motion 'wave'"):
        make_close_sequence("wave")


def test_cli_only_applies_to_the_benchmark(capsys):
    assert main(["synth", "--motion", "wave", "--only", "close", "-o", "x.npz"]) == 2
    assert "--only: applies to --benchmark DIR only" in capsys.readouterr().err


def test_track_and_eval_report_the_states(tmp_path, capsys):
    # seed 3: seed 2's 160x120 frames sit on a knife edge of the acquisition's scale (the XML's
    # prototype takes h 1.0 there, the prototype shaped like people 0.55, a small body inside the
    # upper body; the close splits swing either way with the body: tune 0.552 -> 0.496, test
    # 0.438 -> 0.473); seed 3 is acquired at h 0.8 by both
    seq = make_close_sequence("gesture", "desk", "waist", frames=6, seed=3, resolution=(160, 120))
    save_sequence_npz(seq, tmp_path / "close.npz")
    assert main(["eval", str(tmp_path / "close.npz"), "--json", "--no-progress"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert 0.0 <= out["accuracy_tracked"] <= 1.0 and 0.0 <= out["accuracy_visible"] <= 1.0
    assert set(out["joint_state"]) == {"tracked_precision", "tracked_recall", "inferred_precision",
                                       "inferred_recall", "pairs"}
    assert out["joint_state"]["pairs"] == 6 * 15
    assert main(["track", str(tmp_path / "close.npz"), "-o", str(tmp_path / "t.npz"), "--no-progress"]) == 0
    from rangetrack.io import load_track_npz

    track = load_track_npz(tmp_path / "t.npz")
    assert track.joint_state.shape == (6, 15) and set(np.unique(track.joint_state)) <= {1, 2}
    legs = [JOINT_INDEX[n] for n in ("left_knee", "right_knee", "left_foot", "right_foot")]
    assert (track.joint_state[:, legs] == 1).all()  # hidden below the desk or beyond the image: inferred


def test_a_side_cut_loses_one_arm_and_clutter_stands_beside_the_person():
    left = make_close_sequence("gesture", "standing", "waist", frames=12, seed=5, resolution=(160, 120), side="left",
                               near_clutter=3)  # fmt: skip
    assert left.name == "close_standing_gesture_waist_left_s5_kinect"
    k, in_view = left.intrinsics, left.extras["joint_in_view"]
    torso = left.joints[:, JOINT_INDEX["torso"]]
    assert (k.fx * torso[:, 0] / torso[:, 2] + k.cx < 0.5 * left.width).all()  # the person on the image's left
    assert in_view[:, JOINT_INDEX["head"]].all()
    arms = [JOINT_INDEX[n] for n in ("left_elbow", "left_hand", "right_elbow", "right_hand")]
    assert (~in_view[:, arms]).any(axis=1).mean() > 0.5  # an arm beyond the side edge in most frames
    plain = make_close_sequence("gesture", "standing", "waist", frames=12, seed=5, resolution=(160, 120), side="left")
    np.testing.assert_array_equal(plain.joints, left.joints)  # the same person and camera
    changed = (plain.depth_mm[0].astype(int) - left.depth_mm[0]) > 50  # something nearer than the wall
    assert changed.sum() > 50 and not (changed & plain.extras["mask_true"][0].astype(bool)).any()
    with pytest.raises(InputError, match="expected left or right"):
        make_close_sequence("gesture", "standing", "waist", frames=2, side="top")


def test_mesh_body_at_a_desk_is_cut_as_the_primitives_and_leaves_them_as_they_were(desk):
    mesh = make_close_sequence("reach", "desk", "hips", frames=3, seed=3, resolution=(160, 120), body="mesh")
    prim = make_close_sequence("reach", "desk", "hips", frames=3, seed=3, resolution=(160, 120), body="primitives")
    assert str(mesh.extras["body"]) == "mesh" and str(prim.extras["body"]) == "primitives"
    # the primitive body draws the same numbers with or without the argument
    same = make_close_sequence("reach", "desk", "hips", frames=40, seed=3, resolution=(160, 120), body="primitives")
    np.testing.assert_array_equal(same.depth_mm, desk.depth_mm)
    np.testing.assert_array_equal(same.joints, desk.joints)
    # the mesh: the same motion (the rig's joints near the skeleton's), the scene cut at the hips
    assert np.abs(mesh.joints - prim.joints).max() < 0.25
    in_view = mesh.extras["joint_in_view"]
    assert in_view[:, [JOINT_INDEX[n] for n in ("head", "neck", "left_shoulder", "right_shoulder")]].all()
    assert not in_view[:, [JOINT_INDEX[n] for n in ("left_knee", "right_knee", "left_foot", "right_foot")]].any()
    assert mesh.extras["joint_visible"][:, JOINT_INDEX["head"]].all()
    # a different surface: the mesh's silhouette is not the primitives'
    assert (mesh.extras["mask_true"] != prim.extras["mask_true"]).sum() > 100
    with pytest.raises(InputError, match="--body"):
        make_close_sequence("reach", "desk", "hips", frames=2, body="robot")
