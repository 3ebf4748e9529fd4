"""Per-joint states: the depth's support of each joint, against a brute-force count."""

import numpy as np
import pytest

from rangetrack.camera import Intrinsics
from rangetrack.joints import JOINT_INFERRED, JOINT_NOT_TRACKED, JOINT_TRACKED
from rangetrack.tracker.joint_state import JointStates, JointStateSettings
from rangetrack.tracker._visibility_kernels import joint_support

K = Intrinsics(200.0, 200.0, 79.5, 59.5)


def _scene():
    """A 160x120 frame: a flat person patch at 2 m over the middle, nothing elsewhere."""
    inside = np.zeros((120, 160), np.uint8)
    inside[20:100, 50:110] = 1
    depth = np.where(inside, 2000, 0).astype(np.uint16)
    return inside, depth


def _brute(joint, radius_m, inside, depth, band_m):
    """The fraction of integer pixels within the disc that support the joint (no subsampling)."""
    z = joint[2]
    u = K.fx * joint[0] / z + K.cx
    v = K.fy * joint[1] / z + K.cy
    r = max(1.5, K.fx * radius_m / z)
    vv, uu = np.mgrid[-40:41, -40:41]
    disc = uu ** 2 + vv ** 2 <= r * r
    pu, pv = np.floor(u + uu + 0.5).astype(int), np.floor(v + vv + 0.5).astype(int)
    ok = disc & (pu >= 0) & (pu < 160) & (pv >= 0) & (pv < 120)
    hit = np.zeros_like(disc)
    hit[ok] = (inside[pv[ok], pu[ok]] > 0) & (np.abs(depth[pv[ok], pu[ok]] * 0.001 - z) <= band_m)
    return hit.sum() / disc.sum()


def test_support_against_a_brute_force_count():
    inside, depth = _scene()
    rng = np.random.default_rng(4)
    joints = np.column_stack([rng.uniform(-0.8, 0.8, 15), rng.uniform(-0.6, 0.6, 15), rng.uniform(1.7, 2.4, 15)])
    support, in_view = np.empty(15), np.empty(15, bool)
    # samples finer than a pixel: every pixel of the disc is looked at, as in the brute force
    joint_support(joints, np.full(15, 0.05), inside, depth, *K, 0.2, 1000, support, in_view)
    expect = [_brute(j, 0.05, inside, depth, 0.2) for j in joints]
    np.testing.assert_allclose(support, expect, atol=0.03)


def test_states_seen_hidden_and_out_of_view():
    inside, depth = _scene()
    joints = np.zeros((15, 3))
    joints[:, 2] = 2.05  # in the middle of the patch, 5 cm behind its surface: seen
    joints[1] = (3.0, 0.0, 2.0)  # beyond the image's right edge
    joints[2] = (0.0, 0.0, 2.6)  # behind the patch by 0.6 m: hidden
    joints[3] = (-0.35, 0.0, 2.0)  # left of the patch, in the image, nothing measured there
    js = JointStates(JointStateSettings(rate=0.25))
    state, conf = js.update(joints, 1.0, inside, depth, K)
    assert state[0] == JOINT_TRACKED and conf[0] == pytest.approx(1.0)
    assert (state[1:4] == JOINT_INFERRED).all() and (conf[1:4] == 0.0).all()
    # consistently: a joint seen once after being hidden is not tracked at once
    joints[2, 2] = 2.05
    state, conf = js.update(joints, 1.0, inside, depth, K)
    assert conf[2] == pytest.approx(0.25 / 0.4)  # a quarter of the way to full support
    assert state[2] == JOINT_TRACKED
    state, _ = js.held(joints)
    assert (state == JOINT_INFERRED).all()
    state, _ = js.held(np.full((15, 3), np.nan))
    assert (state == JOINT_NOT_TRACKED).all()


def test_a_leg_below_an_inferred_hip_is_inferred():
    from rangetrack.joints import JOINT_INDEX

    inside, depth = _scene()
    joints = np.zeros((15, 3))
    joints[:, 2] = 2.05  # every joint seen in the middle of the patch
    hip, knee, foot = (JOINT_INDEX[f"left_{n}"] for n in ("hip", "knee", "foot"))
    joints[hip] = (0.0, 3.0, 2.0)  # the left hip beyond the image's lower edge
    state, conf = JointStates().update(joints, 1.0, inside, depth, K)
    # the supported knee and foot below it: the leg folded into the visible body, not seen
    assert state[hip] == state[knee] == state[foot] == JOINT_INFERRED
    assert conf[knee] == conf[foot] == 0.0
    right = [JOINT_INDEX[f"right_{n}"] for n in ("hip", "knee", "foot")]
    assert (state[right] == JOINT_TRACKED).all()
    # each joint on its own support without the chains
    state, _ = JointStates(JointStateSettings(chains=())).update(joints, 1.0, inside, depth, K)
    assert state[hip] == JOINT_INFERRED and state[knee] == state[foot] == JOINT_TRACKED
