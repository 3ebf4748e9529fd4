"""Synthetic sequences end to end: API, ground truth against the rendered images, motions."""

import numpy as np
import pytest

from rangetrack.camera import project
from rangetrack.joints import BONES, JOINT_INDEX, N_JOINTS
from rangetrack.synth import list_motions, make_sequence
from rangetrack.synth.benchmark import BENCHMARK
from rangetrack.synth.motions import PROCEDURAL
from rangetrack.synth.skeleton import NEUTRAL, PARAM_INDEX, POINT_INDEX, support_heights


@pytest.fixture(scope="module")
def wave():
    return make_sequence("wave", frames=6, seed=3, sensor="kinect", resolution=(160, 120), body="primitives")


def test_api_shapes_and_types(wave):
    t = len(wave)
    assert t == 6 and (wave.height, wave.width) == (120, 160)
    assert wave.depth_mm.dtype == np.uint16 and wave.depth_mm.shape == (t, 120, 160)
    assert wave.mask.dtype == bool and wave.mask.shape == (t, 120, 160)
    assert wave.joints.dtype == np.float64 and wave.joints.shape == (t, N_JOINTS, 3)
    assert wave.fps == 30.0
    mt = wave.extras["mask_true"]
    assert mt.dtype == np.uint8 and mt.shape == (t, 120, 160)
    # The default mask is imperfect but close to the true one.
    inter = (wave.mask & (mt > 0)).sum()
    union = (wave.mask | (mt > 0)).sum()
    assert 0.65 < inter / union < 0.98
    # Depth behind the person is real (floor, wall): most pixels measured, in 0.5-8 m.
    valid = wave.depth_mm > 0
    assert valid.mean() > 0.85
    assert 500 <= wave.depth_mm[valid].min() and wave.depth_mm.max() <= 8000


def test_seed_decides_everything():
    a = make_sequence("kick", frames=2, seed=7, resolution=(160, 120))
    b = make_sequence("kick", frames=2, seed=7, resolution=(160, 120))
    c = make_sequence("kick", frames=2, seed=8, resolution=(160, 120))
    assert np.array_equal(a.depth_mm, b.depth_mm) and np.array_equal(a.joints, b.joints)
    assert not np.array_equal(a.joints, c.joints)


def _check_joints_visible_or_occluded(seq, check_depth):
    """Each GT joint projects into the true mask (3x3 neighbourhood) or behind a closer surface.

    With ``check_depth`` the body's measured depth there must also be in front of the joint (not
    for ToF, whose flying pixels on a thin limb read depths between it and the background).
    """
    mt = seq.extras["mask_true"] > 0
    uv = np.round(project(seq.joints, seq.intrinsics)).astype(int)
    checked = 0
    for t in range(len(seq)):
        for j in range(N_JOINTS):
            u, v = uv[t, j]
            if not (1 <= u < seq.width - 1 and 1 <= v < seq.height - 1):
                continue
            checked += 1
            z = seq.joints[t, j, 2]
            d = seq.depth_mm[t, v - 1 : v + 2, u - 1 : u + 2] / 1000.0
            m = mt[t, v - 1 : v + 2, u - 1 : u + 2]
            if m.any():
                # Inside the body: its measured surface there is in front of the joint.
                body = d[m & (d > 0)]
                assert not check_depth or body.size == 0 or body.min() < z + 0.05, (t, j)
            else:
                assert (d > 0).any() and d[d > 0].max() < z - 0.05, (t, j)  # hidden by the scene
    assert checked > 0.9 * len(seq) * N_JOINTS


@pytest.mark.parametrize("motion, sensor", [("hand_stand", "kinect"), ("cartwheel", "tof"), ("cmu_131_01", "kinect")])
def test_ground_truth_joints_in_mask_or_occluded(motion, sensor):
    res = (160, 120) if sensor == "kinect" else None
    seq = make_sequence(motion, frames=40, seed=11, sensor=sensor, resolution=res, body="primitives")
    _check_joints_visible_or_occluded(seq, check_depth=sensor == "kinect")


def test_sequence_starts_facing_the_camera_near_reset(wave):
    j = wave.joints[0]
    ls, rs = j[JOINT_INDEX["left_shoulder"]], j[JOINT_INDEX["right_shoulder"]]
    assert ls[0] - rs[0] > 0.25  # subject's left on the image's right
    assert abs(ls[2] - rs[2]) < 0.1  # shoulders square to the camera
    assert 2.0 <= j[JOINT_INDEX["torso"], 2] <= 6.0
    head, foot = j[JOINT_INDEX["head"]], j[JOINT_INDEX["left_foot"]]
    assert foot[1] - head[1] > 1.2  # upright (image y down)


@pytest.mark.parametrize("name", sorted(PROCEDURAL))
def test_procedural_motion_is_smooth_grounded_and_starts_neutral(name):
    m = PROCEDURAL[name]
    rng = np.random.default_rng(0)
    params = m.params(240, 30.0, np.random.default_rng(0))
    for k, v in NEUTRAL.items():
        assert params[0, PARAM_INDEX[k]] == pytest.approx(v)
    pts = m.points(240, 30.0, rng, 1.8)
    # On the floor every frame, never below it.
    assert support_heights(pts, 1.8) == pytest.approx(np.zeros(240), abs=1e-9)
    # A rigid skeleton: bone lengths do not change (the torso point is a midpoint, not a joint).
    for a, b in BONES:
        if JOINT_INDEX["torso"] in (a, b):
            continue
        length = np.linalg.norm(pts[:, a] - pts[:, b], axis=1)
        assert length.std() < 1e-9, (name, a, b)
    # Smooth and humanly fast (a forehand wrist reaches ~15 m/s): under 18 m/s, and it moves.
    speed = np.linalg.norm(np.diff(pts[:, :N_JOINTS], axis=0), axis=-1) * 30.0
    assert speed.max() < 18.0
    assert np.ptp(pts[:, :N_JOINTS], axis=0).max() > 0.3


def test_motion_list_and_benchmark_composition():
    names = list_motions()
    assert set(PROCEDURAL) <= set(names)
    assert {"hand_stand", "cartwheel", "kick", "sit_floor", "tennis_swing", "turn_sideways",
            "arms_cross", "bend_forward", "wave", "tip_over", "pirouette", "walk_away", "turn_around",
            "back_roll"} == set(PROCEDURAL)  # fmt: skip
    assert len(BENCHMARK) >= 12
    # tip_over is for tuning sets of its own (benchmarks/make_tune_set.py --motions), outside the benchmark
    assert set(PROCEDURAL) - {"tip_over"} <= {b.motion for b in BENCHMARK}
    assert {"cmu_131_01", "cmu_131_02", "cmu_131_03"} <= {b.motion for b in BENCHMARK}
    for split in ("tune", "test"):
        assert sum(b.sensor == "tof" for b in BENCHMARK if b.split == split) >= 1
    for split in ("tune", "test"):
        motions = [b.motion for b in BENCHMARK if b.split == split]
        hard = [m for m in motions if m in PROCEDURAL and PROCEDURAL[m].difficulty == "hard"]
        easy = [m for m in motions if m.startswith("cmu_") or PROCEDURAL[m].difficulty == "easy"]
        assert len(hard) >= 3 and len(easy) >= 2
    assert len({b.name for b in BENCHMARK}) == len(BENCHMARK)


def test_subject_scale_follows_height():
    heights = []
    spans = []
    for seed in range(4):
        seq = make_sequence("wave", frames=1, seed=seed, resolution=(160, 120), body="primitives")
        j = seq.joints[0]
        heights.append(float(seq.extras["subject_height"]))
        spans.append(np.linalg.norm(j[JOINT_INDEX["head"]] - 0.5 * (j[JOINT_INDEX["left_foot"]] + j[JOINT_INDEX["right_foot"]])))
    assert all(1.5 <= h <= 1.95 for h in heights)
    ratio = np.array(spans) / np.array(heights)
    assert ratio.std() < 0.01 and 0.8 < ratio.mean() < 0.9


def test_points_are_the_canonical_definition():
    pts = PROCEDURAL["kick"].points(30, 30.0, np.random.default_rng(1), 1.7)
    P = POINT_INDEX
    assert pts[:, P["torso"]] == pytest.approx(0.5 * (pts[:, P["neck"]] + pts[:, P["pelvis"]]))
    assert pts[:, P["pelvis"]] == pytest.approx(0.5 * (pts[:, P["left_hip"]] + pts[:, P["right_hip"]]))


def test_yaw_turns_the_subject_side_on():
    side = make_sequence("wave", frames=2, seed=3, sensor="kinect", resolution=(160, 120), yaw_deg=90.0,
                         body="primitives")
    j = side.joints[0]
    ls, rs = j[JOINT_INDEX["left_shoulder"]], j[JOINT_INDEX["right_shoulder"]]
    assert abs(ls[2] - rs[2]) > 0.25 and abs(ls[0] - rs[0]) < 0.15  # shoulders along the view
    item = BENCHMARK[0]
    assert "yaw" not in item.name and type(item)(item.split, item.motion, item.seed, yaw_deg=-60).name.endswith(
        "_yaw-60_kinect")
