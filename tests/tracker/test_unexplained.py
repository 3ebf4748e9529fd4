import numpy as np

from rangetrack.body import default_body_model, reset_pose
from rangetrack.body.model import JI
from rangetrack.tracker.unexplained import LEG_CAPSULES, limb_to_cluster, unexplained_cluster


def test_cluster_is_the_largest_connected_group_of_unexplained_points():
    rng = np.random.default_rng(0)
    big = rng.normal(size=(30, 3)) * 0.01 + [0.5, 0.0, 2.0]
    small = rng.normal(size=(10, 3)) * 0.01 + [-0.5, 0.0, 2.0]
    explained = rng.normal(size=(50, 3)) * 0.01 + [0.0, 0.5, 2.0]
    pts = np.concatenate([big, small, explained])
    cap = np.r_[np.full(40, -1), np.zeros(50, int)]
    sdf = np.r_[np.full(40, 0.2), np.full(50, 0.01)]
    cl = unexplained_cluster(pts, cap, sdf, 0.08, 0.06, 8)
    assert cl is not None and len(cl) == 30
    assert np.allclose(cl.mean(axis=0), big.mean(axis=0))
    # nothing unexplained, or too few points: no proposal
    assert unexplained_cluster(pts[40:], cap[40:], sdf[40:], 0.08, 0.06, 8) is None
    assert unexplained_cluster(pts, cap, sdf, 0.08, 0.06, 31) is None


def test_limb_reaches_into_the_cluster_and_keeps_its_link_lengths():
    body = default_body_model()
    x = reset_pose(body, np.array([0.0, 0.0, 2.5]), 1.0)
    sh, el, ha = JI["left_shoulder"], JI["left_elbow"], JI["left_hand"]
    # points of an arm raised sideways, beyond the hanging model arm
    reach = np.linalg.norm(x[el] - x[sh]) + np.linalg.norm(x[ha] - x[el])
    direction = np.array([1.0, -1.0, 0.0]) / np.sqrt(2.0)
    if x[sh, 0] < x[JI["right_shoulder"], 0]:
        direction[0] = -direction[0]
    t = np.linspace(0.3, 0.95, 20)[:, None]
    cluster = x[sh] + t * reach * direction
    start, moved = limb_to_cluster(x, cluster)
    assert moved == (el, ha)
    for a, b in ((sh, el), (el, ha)):
        assert np.isclose(np.linalg.norm(start[a] - start[b]), np.linalg.norm(x[a] - x[b]))
    assert np.linalg.norm(start[ha] - cluster[-1]) < 0.05
    untouched = [j for j in range(len(x)) if j not in moved]
    assert np.array_equal(start[untouched], x[untouched])


def _leg_raised_forward():
    """A reset pose, and the points of its left thigh raised forward (towards the camera) to
    the horizontal, the shank hanging from the raised knee: (x, thigh points, shank points,
    true knee, true foot)."""
    body = default_body_model()
    x = reset_pose(body, np.array([0.0, 0.0, 2.5]), 1.0)
    hp, kn, ft = JI["left_hip"], JI["left_knee"], JI["left_foot"]
    l1, l2 = np.linalg.norm(x[kn] - x[hp]), np.linalg.norm(x[ft] - x[kn])
    knee = x[hp] + l1 * np.array([0.0, 0.0, -1.0])  # camera frame: -z is towards the camera
    foot = knee + l2 * np.array([0.0, 1.0, 0.0])  # y points down
    t = np.linspace(0.35, 1.0, 15)[:, None]
    thigh = x[hp] + t * (knee - x[hp]) + [0.0, -0.07, 0.0]  # its upper surface
    shank = knee + t * (foot - knee) + [0.0, 0.0, -0.05]  # its front surface
    return x, thigh, shank, knee, foot


def test_leg_placements_put_the_knee_into_a_raised_thigh():
    x, thigh, shank, knee, foot = _leg_raised_forward()
    hp, kn, ft = JI["left_hip"], JI["left_knee"], JI["left_foot"]
    legs = [k for k in LEG_CAPSULES]
    left_leg = min(legs)  # LIMBS: left arm, left leg, right arm, right leg
    radii = (0.066, 0.043)
    # only the thigh is unexplained (the hanging model shank still explains the shank's points):
    # the end-into-the-cluster placement puts the foot into the thigh, the knee nowhere near
    end_only, _ = limb_to_cluster(x, thigh, limb=left_leg)
    assert np.linalg.norm(end_only[kn] - knee) > 0.3
    start, moved = limb_to_cluster(x, thigh, limb=left_leg, own=shank, radii=radii, tau=0.1)
    assert moved == (kn, ft, JI["left_toe"])
    # (the knee lands at the thigh's farthest surface point, 7 cm above its axis)
    assert np.linalg.norm(start[kn] - knee) < 0.1
    assert np.linalg.norm(start[ft] - foot) < 0.1
    for a, b in ((hp, kn), (kn, ft)):
        assert np.isclose(np.linalg.norm(start[a] - start[b]), np.linalg.norm(x[a] - x[b]))
    # a leg kicked forward straight (a cluster along the whole leg, the leg still hanging): the
    # placements are compared and the foot still reaches the cluster's end
    leg = np.linalg.norm(x[kn] - x[hp]) + np.linalg.norm(x[ft] - x[kn])
    straight = x[hp] + np.linspace(0.2, 1.0, 20)[:, None] * (0.98 * leg) * np.array([0.0, 0.5, -0.866])
    hanging = x[hp] + np.linspace(0.1, 0.9, 10)[:, None] * (x[ft] - x[hp])  # the leg's own points now
    kicked, _ = limb_to_cluster(x, straight, limb=left_leg, own=hanging, radii=radii)
    assert np.linalg.norm(kicked[ft] - straight[-1]) < 0.06
