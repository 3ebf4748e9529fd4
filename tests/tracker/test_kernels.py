"""The tracker's kernels: gradient vs finite differences, each projection's constraint."""

import numpy as np
import pytest

from rangetrack.body import default_body_model, reset_pose
from rangetrack.body._kernels import capsule_capsule_distance
from rangetrack.body.model import JI
from rangetrack.camera import Intrinsics
from rangetrack.tracker import _kernels as K
from rangetrack.tracker.preprocess import nearest_inside, silhouette_lowres

from .render import render_pose

BODY = default_body_model()
KI = Intrinsics(240.0, 240.0, 79.5, 59.5)
SHAPE = (120, 160)


def _arrays():
    return (np.ascontiguousarray(BODY.cap_idx), np.ascontiguousarray(BODY.cap_w), np.zeros(6, np.int64), np.zeros(6))


def _pose(scale=1.0):
    return reset_pose(BODY, np.array([0.0, 0.0, 4.0]), scale)


def _energy(x, pts, xp, w_data, w_prior, tau, corr):
    """Data energy with the correspondences (capsule, t) held fixed, in plain NumPy."""
    pa, pb = BODY.endpoints(x)
    cap, t = corr
    e = w_prior * ((x - xp) ** 2).sum()
    for i in range(len(pts)):
        if cap[i] < 0:
            continue
        q = pa[cap[i]] + t[i] * (pb[cap[i]] - pa[cap[i]])
        e += w_data * (np.linalg.norm(pts[i] - q) - BODY.cap_r[cap[i]]) ** 2
    return e


def test_gradient_matches_finite_differences():
    rng = np.random.default_rng(0)
    cap_idx, cap_w, ti, tc = _arrays()
    x = _pose()
    xp = x + rng.normal(scale=0.02, size=x.shape)
    pa, pb = BODY.endpoints(x)
    pts = (0.5 * (pa + pb))[rng.integers(0, len(pa), 60)] + rng.normal(scale=0.08, size=(60, 3))
    n = len(pts)
    cc, ct, cs = np.zeros(n, np.int64), np.zeros(n), np.zeros(n)
    K.correspond(pts, pa, pb, BODY.cap_r, 1.0, 0.0, cc, ct, cs)
    grad, h = np.zeros_like(x), np.zeros(len(x))
    K.gradient(pts, pa, pb, cap_idx, cap_w, cc, ct, cs, x, xp, 10.0, 3.0, grad, h, ti, tc)
    num = np.zeros_like(x)
    for j in range(x.shape[0]):
        for d in range(3):
            e = np.zeros_like(x)
            e[j, d] = 1e-6
            num[j, d] = (_energy(x + e, pts, xp, 10.0, 3.0, 1.0, (cc, ct)) - _energy(x - e, pts, xp, 10.0, 3.0, 1.0, (cc, ct))) / 2e-6
    assert np.allclose(grad, num, rtol=1e-4, atol=1e-5)
    # the diagonal majorises the curvature: a full step never increases a quadratic
    assert (h > 0).all()


def test_correspondences_are_the_closest_surface_and_drop_outliers():
    rng = np.random.default_rng(1)
    x = _pose()
    pa, pb = BODY.endpoints(x)
    pts = x[rng.integers(0, len(x), 40)] + rng.normal(scale=0.1, size=(40, 3))
    pts[0] = [5.0, 5.0, 5.0]
    n = len(pts)
    cc, ct, cs = np.zeros(n, np.int64), np.zeros(n), np.zeros(n)
    K.correspond(pts, pa, pb, BODY.cap_r, 0.3, 0.0, cc, ct, cs)
    assert cc[0] == -1
    for i in range(1, n):
        t = np.linspace(0, 1, 500)[:, None]
        d = [np.min(np.linalg.norm(pa[c] + t * (pb[c] - pa[c]) - pts[i], axis=1)) - BODY.cap_r[c] for c in range(len(pa))]
        if abs(min(d)) < 0.3:
            assert cs[i] == pytest.approx(min(d), abs=1e-3)



@pytest.mark.parametrize("step", [1, 3, 7])
def test_subsample_energy_is_the_energy_on_the_subsample(step):
    rng = np.random.default_rng(2)
    cap_idx, cap_w, _, _ = _arrays()
    x = _pose()
    xp = x + rng.normal(scale=0.02, size=x.shape)
    pts = x[rng.integers(0, len(x), 200)] + rng.normal(scale=0.12, size=(200, 3))  # some beyond tau
    work = K.make_work(len(x), len(BODY.cap_r), len(pts))
    K.energy(x, xp, pts, cap_idx, cap_w, BODY.cap_r, 0.1, 0.003, 10.0, 3.0, work)
    assert (work[2] < 0).any() and (work[2] >= 0).any()
    e_sub = K.subsample_energy(x, xp, pts, work[2], work[4], step, 0.1, 0.003, 10.0, 3.0)
    sub = np.ascontiguousarray(pts[::step])
    assert e_sub == K.energy(x, xp, sub, cap_idx, cap_w, BODY.cap_r, 0.1, 0.003, 10.0, 3.0, work)  # bit for bit

def test_link_projection_satisfies_and_leaves_feasible_alone():
    rng = np.random.default_rng(2)
    x = _pose()
    target = BODY.link_len.copy()
    eps = np.full(len(target), 0.05)
    before = x.copy()
    assert K.project_links(x, BODY.links, target * np.linalg.norm(x[BODY.links[:, 0]] - x[BODY.links[:, 1]], axis=1) / target, eps, 0.0) == 0
    assert np.array_equal(x, before)
    y = x + rng.normal(scale=0.1, size=x.shape)
    for _ in range(200):
        K.project_links(y, BODY.links, target, eps, 0.0)
    length = np.linalg.norm(y[BODY.links[:, 0]] - y[BODY.links[:, 1]], axis=1)
    assert np.all(length <= target * 1.05 + 1e-6) and np.all(length >= target * 0.95 - 1e-6)
    # a single link is met in one step
    z = x.copy()
    one = BODY.links[:1]
    K.project_links(z, one, np.array([0.5]), np.array([0.0]), 0.0)
    assert np.linalg.norm(z[one[0, 0]] - z[one[0, 1]]) == pytest.approx(0.5)


def test_collision_projection_separates_and_leaves_separate_alone():
    cap_idx, cap_w, ti, tc = _arrays()
    x = _pose()
    a, b = np.zeros((len(BODY.cap_r), 3)), np.zeros((len(BODY.cap_r), 3))
    before = x.copy()
    assert K.project_collisions(x, cap_idx, cap_w, BODY.cap_r, BODY.collision_pairs, 0.0, ti, tc, a, b) == 0
    assert np.array_equal(x, before)
    # fold the left forearm into the chest
    names = BODY.cap_names
    chest, fore = names.index("chest"), names.index("left_forearm")
    from rangetrack.body import MODEL_JOINT_NAMES as MJ
    x[MJ.index("left_elbow")] = x[MJ.index("torso")] + [0.05, -0.1, 0.0]
    x[MJ.index("left_hand")] = x[MJ.index("torso")] + [-0.15, -0.15, 0.0]
    pair = np.array([[chest, fore]])
    pa, pb = BODY.endpoints(x)
    assert capsule_capsule_distance(pa[chest], pb[chest], BODY.cap_r[chest], pa[fore], pb[fore], BODY.cap_r[fore])[0] < -0.05
    for _ in range(20):
        K.project_collisions(x, cap_idx, cap_w, BODY.cap_r, pair, 0.0, ti, tc, a, b)
    pa, pb = BODY.endpoints(x)
    d, _, _ = capsule_capsule_distance(pa[chest], pb[chest], BODY.cap_r[chest], pa[fore], pb[fore], BODY.cap_r[fore])
    assert d > -1e-3


def _samples():
    n = len(BODY.samples_t)
    idx, coef, cnt = np.zeros((n, 6), np.int64), np.zeros((n, 6)), np.zeros(n, np.int64)
    K.sample_coefs(BODY.cap_idx, BODY.cap_w, BODY.samples_cap, BODY.samples_t, idx, coef, cnt)
    return idx, coef, cnt


def _frame(x):
    depth, mask = render_pose(x, KI, SHAPE)
    inside = mask.astype(np.uint8)
    labels, table = nearest_inside(inside)
    return depth, inside, labels, table


def _sample_points(x):
    pa, pb = BODY.endpoints(x)
    t = BODY.samples_t[:, None]
    return (1 - t) * pa[BODY.samples_cap] + t * pb[BODY.samples_cap]


def test_silhouette_projection_brings_points_inside_and_leaves_inside_alone():
    cap_idx, cap_w, ti, tc = _arrays()
    x = _pose()
    depth, inside, labels, table = _frame(x)
    p = np.zeros(3)
    y = x.copy()
    args = (*_samples(), inside, labels, table, 1, 1, KI.fx, KI.fy, KI.cx, KI.cy)
    assert K.project_silhouette(y, *args, 1.0, 0.0, p) == 0
    assert np.array_equal(x, y)
    # shift the pose sideways by 0.3 m: centre-line points leave the silhouette
    y[:, 0] += 0.3
    for _ in range(30):
        K.project_silhouette(y, *args, 0.0, 0.0, p)
    uv = _sample_points(y)
    u = np.floor(KI.fx * uv[:, 0] / uv[:, 2] + KI.cx + 0.5).astype(int)
    v = np.floor(KI.fy * uv[:, 1] / uv[:, 2] + KI.cy + 0.5).astype(int)
    ok = (u >= 0) & (u < SHAPE[1]) & (v >= 0) & (v < SHAPE[0])
    assert ok.all()
    near = table[labels[v, u]]
    gap = np.hypot(near[:, 0] - v, near[:, 1] - u)
    # cyclic projection over points that share joints converges to within a few pixels (points
    # left on the outline flip by a pixel from cycle to cycle: 0.843-0.871 of them inside after
    # 10-60 cycles with the prototype shaped like people, 0.914 with the XML's body; 2 px at most)
    assert inside[v, u].mean() > 0.8 and gap.max() <= 3.0  # from up to 18 px
    assert np.allclose(y[:, 2], x[:, 2])  # the depth is kept


def test_zsurface_projection_pushes_behind_and_leaves_feasible_alone():
    cap_idx, cap_w, ti, tc = _arrays()
    x = _pose()
    depth, inside, labels, table = _frame(x)
    p = np.zeros(3)
    y = x.copy()
    args = (*_samples(), BODY.samples_cap, BODY.cap_r, inside, depth, 1, KI.fx, KI.fy, KI.cx, KI.cy)
    assert K.project_zsurface(y, *args, 0.01, 0.0, 1.0, 0.0, p) == 0
    assert np.array_equal(x, y)
    y[:, 2] -= 0.2  # the whole body in front of what the camera saw
    for _ in range(10):
        K.project_zsurface(y, *args, 0.01, 0.0, 1.0, 0.0, p)
    pts = _sample_points(y)
    u = np.floor(KI.fx * pts[:, 0] / pts[:, 2] + KI.cx + 0.5).astype(int)
    v = np.floor(KI.fy * pts[:, 1] / pts[:, 2] + KI.cy + 0.5).astype(int)
    ok = (u >= 0) & (u < SHAPE[1]) & (v >= 0) & (v < SHAPE[0])
    front = np.array([K.front_depth(inside, depth, a, b, 1) if k else 0 for a, b, k in zip(u, v, ok)])
    ok &= front > 0
    surface = pts[ok, 2] - BODY.cap_r[BODY.samples_cap[ok]]
    assert ok.sum() > 20 and np.all(surface >= front[ok] * 1e-3 - 0.0101 - 1e-3)  # mm steps


def test_front_depth_is_the_local_minimum_of_the_foreground():
    rng = np.random.default_rng(5)
    depth = rng.integers(0, 3000, size=(12, 16)).astype(np.uint16)
    inside = (rng.random((12, 16)) > 0.3).astype(np.uint8)
    for rad in (0, 1, 2):
        for v in range(12):
            for u in range(16):
                win = (slice(max(v - rad, 0), v + rad + 1), slice(max(u - rad, 0), u + rad + 1))
                vals = depth[win][(inside[win] > 0) & (depth[win] > 0)]
                assert K.front_depth(inside, depth, u, v, rad) == (vals.min() if vals.size else 0)


def test_silhouette_lowres_keeps_thin_parts_and_holes_next_to_the_person():
    inside = np.zeros((8, 8), np.uint8)
    inside[:, 3] = 1  # a one-pixel-wide limb
    depth = np.full((8, 8), 2000, np.uint16)
    depth[2, 5] = 0  # a dropout two pixels from the limb
    depth[6, 7] = 0  # a dropout far from it
    sil = silhouette_lowres(inside, depth, 2)
    assert sil[:, 1].all()  # the limb survives at half resolution
    assert sil[1, 2] == 1 and sil[3, 3] == 0


def test_nearest_inside_labels_match_scipy():
    from scipy import ndimage
    m = np.zeros((30, 40), np.uint8)
    m[5:20, 10:18] = 1
    m[22:25, 30:35] = 1
    labels, table = nearest_inside(m)
    near = table[labels]
    assert m[near[..., 0], near[..., 1]].all()
    _, ind = ndimage.distance_transform_edt(m == 0, return_indices=True)
    rr, cc = np.mgrid[0:30, 0:40]
    d_cv = np.hypot(near[..., 0] - rr, near[..., 1] - cc)
    d_sp = np.hypot(ind[0] - rr, ind[1] - cc)
    assert np.abs(d_cv - d_sp).max() < 0.5
    labels, table = nearest_inside(np.zeros((5, 5), np.uint8))
    assert (table[labels] == -1).all()


@pytest.mark.parametrize("seed", range(5))
def test_nearest_inside_on_random_silhouettes(seed):
    from scipy import ndimage
    rng = np.random.default_rng(seed)
    m = (ndimage.uniform_filter(rng.random((45, 37)), 5) > 0.55).astype(np.uint8)
    assert 0 < m.sum() < m.size
    labels, table = nearest_inside(m)
    near = table[labels]
    assert m[near[..., 0], near[..., 1]].all()
    assert (labels[m > 0] == np.arange(1, m.sum() + 1)).all()  # inside: its own label, row-major
    dist = ndimage.distance_transform_edt(m == 0)
    rr, cc = np.mgrid[0:45, 0:37]
    # OpenCV's 3x3 mask approximates the Euclidean distance to within a pixel
    assert np.abs(np.hypot(near[..., 0] - rr, near[..., 1] - cc) - dist).max() < 1.0


@pytest.mark.parametrize("ds", [1, 2, 3])
def test_silhouette_lowres_matches_its_definition(ds):
    from scipy import ndimage
    rng = np.random.default_rng(ds)
    h, w = 31, 44
    inside = np.zeros((h, w), np.uint8)
    inside[6:25, 12:30] = rng.random((19, 18)) > 0.3
    depth = np.where(rng.random((h, w)) > 0.15, 2000, 0).astype(np.uint16)
    depth[inside > 0] = 1500
    sil = silhouette_lowres(inside, depth, ds)
    hh, ww = -(-h // ds), -(-w // ds)
    fg = np.zeros((hh, ww), bool)
    holes = np.zeros((hh, ww), bool)
    vv, uu = np.nonzero(inside)
    fg[vv // ds, uu // ds] = True
    vv, uu = np.nonzero(depth == 0)
    holes[vv // ds, uu // ds] = True
    want = fg | (ndimage.binary_dilation(fg, np.ones((3, 3), bool)) & holes)
    assert (sil.astype(bool) == want).all()


def test_nearest_inside_on_the_bounding_box_only():
    m = np.zeros((60, 80), np.uint8)
    m[20:35, 30:38] = 1
    m[38:40, 40:45] = 1
    exact_l, exact_t = nearest_inside(m)
    crop_l, crop_t = nearest_inside(m, margin=5)
    exact, crop = exact_t[exact_l], crop_t[crop_l]
    assert m[crop[..., 0], crop[..., 1]].all()  # every pixel points at a silhouette pixel
    # within the grown box the answer is the exact one (up to ties between equidistant pixels)
    rr, cc = np.mgrid[0:60, 0:80]
    box = (rr >= 15) & (rr < 45) & (cc >= 25) & (cc < 50)
    d_exact = np.hypot(exact[..., 0] - rr, exact[..., 1] - cc)
    d_crop = np.hypot(crop[..., 0] - rr, crop[..., 1] - cc)
    assert np.abs(d_exact - d_crop)[box].max() < 0.5
    # beyond it the nearest pixel of the box's border cell is taken: a little farther at most
    assert (d_crop - d_exact).max() < 6.0


def test_silhouette_projection_leaves_points_beyond_the_image_alone():
    # a person cut off by the image's bottom edge: the legs below it are unobserved, not free
    x = _pose()
    depth, inside, _, _ = _frame(x)
    rows = 70  # the image ends at the hips
    crop = np.ascontiguousarray(inside[:rows])
    labels, table = nearest_inside(crop)
    p = np.zeros(3)
    args = (*_samples(), crop, labels, table, 1, 1, KI.fx, KI.fy, KI.cx, KI.cy)
    uv = _sample_points(x)
    below = KI.fy * uv[:, 1] / uv[:, 2] + KI.cy + 0.5 >= rows
    assert below.sum() > 10
    y = x.copy()
    K.project_silhouette(y, *args, 1.0, 0.0, p)
    assert np.array_equal(x, y)
    # the same pose shifted sideways: the points inside the image move, the legs below do not
    y[:, 0] += 0.3
    before = y.copy()
    assert K.project_silhouette(y, *args, 0.0, 0.0, p) > 0
    for name in ("left_foot", "right_foot", "left_toe", "right_toe"):
        assert np.array_equal(y[JI[name]], before[JI[name]])


def _end_on_forearm(offset_m: float):
    """A forearm (capsule radius 3 cm, joints 0 -> 1) pointing at the camera 0.35 m in front of a
    wall at 1.3 m, seen as a disc of its own depth (1.0 m) in the image: the capsule placed
    ``offset_m`` to the side of it.  (depth, inside, x, samples (idx, coef, n, cap), radii)."""
    k = Intrinsics(300.0, 300.0, 80.0, 60.0)
    depth = np.full(SHAPE, 1300, np.uint16)
    vv, uu = np.mgrid[: SHAPE[0], : SHAPE[1]]
    disc = (uu - k.cx) ** 2 + (vv - k.cy) ** 2 <= (0.03 * k.fx / 1.0) ** 2
    depth[disc] = 1000
    inside = np.ones(SHAPE, np.uint8)
    # tipped a little off the ray so that its samples fall on different pixels
    x = np.array([[offset_m + 0.04, 0.0, 1.33], [offset_m, 0.0, 1.03]])
    ts = np.linspace(0.0, 1.0, 5)
    idx = np.tile(np.array([0, 1, 0, 0, 0, 0], np.int64), (5, 1))
    coef = np.zeros((5, 6))
    coef[:, 0], coef[:, 1] = 1.0 - ts, ts
    return depth, inside, x, (idx, coef, np.full(5, 2, np.int64), np.zeros(5, np.int64)), np.array([0.03]), k


@pytest.mark.parametrize("offset_m", [0.04, 0.05])
def test_zsurface_footprint_keeps_an_end_on_forearm_that_is_a_little_off_sideways(offset_m):
    """Off sideways by more than its radius, the axis's pixels see the wall behind: without the
    footprint the forearm is pushed back towards the wall (main's behaviour), with it the disc
    beside the axis holds it in front."""
    depth, inside, x, (idx, coef, n, cap), radii, k = _end_on_forearm(offset_m)
    p = np.zeros(3)
    args = (idx, coef, n, cap, radii, inside, depth, 1, k.fx, k.fy, k.cx, k.cy, 0.02, 0.0, 0.4, 0.0, p)
    pushed = x.copy()
    for _ in range(5):
        K.project_zsurface(pushed, *args)
    assert pushed[1, 2] > x[1, 2] + 0.1  # the hand pushed back towards the wall
    kept = x.copy()
    for _ in range(5):
        K.project_zsurface(kept, *args, np.array([2.0]))
    assert np.array_equal(kept, x)


def test_zsurface_footprint_still_pushes_a_capsule_with_nothing_beside_it():
    """Moved 0.15 m to the side, the forearm's whole disc sees the wall: pushed as before."""
    depth, inside, x, (idx, coef, n, cap), radii, k = _end_on_forearm(0.15)
    p = np.zeros(3)
    args = (idx, coef, n, cap, radii, inside, depth, 1, k.fx, k.fy, k.cx, k.cy, 0.02, 0.0, 0.4, 0.0, p)
    a, b = x.copy(), x.copy()
    for _ in range(5):
        K.project_zsurface(a, *args)
        K.project_zsurface(b, *args, np.array([2.0]))
    assert np.array_equal(a, b) and a[1, 2] > x[1, 2] + 0.1
