import numpy as np

from rangetrack.body import default_body_model, reset_pose
from rangetrack.body.model import JI
from rangetrack.tracker.unexplained import limb_to_cluster, unexplained_cluster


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
