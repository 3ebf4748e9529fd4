"""The ray caster against an independent brute-force intersection (fine ray marching + bisection)."""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from rangetrack.camera import Intrinsics
from rangetrack.synth import _kernels
from rangetrack.synth.body import BOX, ELLIPSOID, N_PARAMS, PLANE, ROUND_CONE
from rangetrack.synth.render import render_depth


def _rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _inside_fn(kind, prm):
    """Point-membership test of each primitive, written from its definition."""
    if kind in (ELLIPSOID, BOX):
        c, rot, ext = prm[0:3], prm[3:12].reshape(3, 3), prm[12:15]
        if kind == ELLIPSOID:
            return lambda p: np.sum((((p - c) @ rot.T) / ext) ** 2, axis=-1) <= 1.0
        return lambda p: np.all(np.abs((p - c) @ rot.T) <= ext, axis=-1)
    if kind == ROUND_CONE:
        a, b, ra, rb = prm[0:3], prm[3:6], prm[6], prm[7]
        s = np.linspace(0.0, 1.0, 401)  # the march's coarse test; the bisection's is exact
        centres = a + s[:, None] * (b - a)
        radii = ra + s * (rb - ra)

        def inside(p):
            if len(p) == 1:  # exact: |p - c(s)| - r(s) is convex in s, minimise it
                f = lambda t: np.linalg.norm(p[0] - a - t * (b - a)) - (ra + t * (rb - ra))  # noqa: E731
                return np.array([minimize_scalar(f, bounds=(0.0, 1.0), method="bounded",
                                                 options={"xatol": 1e-12}).fun <= 0.0])
            d = np.linalg.norm(p[:, None, :] - centres[None], axis=-1) - radii[None]
            return d.min(axis=1) <= 0.0

        return inside
    n, d = prm[0:3], prm[3]
    return lambda p: p @ n <= d


def _brute_force_t(kind, prm, direction, t_range=(1e-4, 6.0), steps=600):
    """First t in ``t_range`` where the ray from the origin enters the primitive; inf when none."""
    inside = _inside_fn(kind, prm)
    ts = np.linspace(*t_range, steps)
    hit = inside(ts[:, None] * direction)
    if kind == PLANE:  # a half space: the hit is the sign change, from either side
        change = np.nonzero(hit != hit[0])[0]
        if change.size == 0:
            return np.inf
        start_inside = hit[0]
    else:
        change = np.nonzero(hit)[0]
        if change.size == 0:
            return np.inf
        start_inside = False
        if change[0] == 0:
            return np.nan  # origin inside: not a case the renderer meets
    lo, hi = ts[change[0] - 1], ts[change[0]]
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if inside(np.array([mid * direction]))[0] == start_inside:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _random_primitive(kind, rng):
    prm = np.zeros(N_PARAMS)
    centre = rng.uniform([-0.4, -0.4, 2.0], [0.4, 0.4, 3.0])
    if kind in (ELLIPSOID, BOX):
        prm[0:3] = centre
        prm[3:12] = _rotation(rng).reshape(9)
        prm[12:15] = rng.uniform(0.05, 0.3, 3)
    elif kind == ROUND_CONE:
        axis = rng.normal(size=3)
        axis *= rng.uniform(0.15, 0.45) / np.linalg.norm(axis)
        prm[0:3] = centre - axis
        prm[3:6] = centre + axis
        prm[6], prm[7] = rng.uniform(0.04, 0.12), rng.uniform(0.02, 0.08)
    else:
        n = rng.normal(size=3) + np.array([0.0, 0.0, -2.0])
        n /= np.linalg.norm(n)
        prm[0:3] = n
        prm[3] = float(n @ centre)
    return prm


@pytest.mark.parametrize("kind", [ELLIPSOID, ROUND_CONE, BOX, PLANE])
def test_intersect_matches_brute_force(kind):
    rng = np.random.default_rng(kind + 10)
    hits = 0
    for _ in range(6):
        prm = _random_primitive(kind, rng)
        centre = prm[0:3] if kind != ROUND_CONE else 0.5 * (prm[0:3] + prm[3:6])
        if kind == PLANE:
            centre = np.array([0.0, 0.0, 2.5])
        for _ in range(12):
            target = centre + rng.normal(scale=0.08 if kind == ROUND_CONE else 0.2, size=3)
            d = target / np.linalg.norm(target)
            # March only through a sphere around the primitive (radius from its parameters).
            reach = 0.6 if kind != PLANE else 6.0
            dist = np.linalg.norm(centre) if kind != PLANE else 3.0
            expected = _brute_force_t(kind, prm, d, (max(1e-4, dist - reach), dist + reach))
            got = _kernels.intersect(kind, prm, 0.0, 0.0, 0.0, d[0], d[1], d[2])
            if np.isnan(expected):
                continue
            if np.isinf(expected):
                assert np.isinf(got)
            else:
                hits += 1
                assert got == pytest.approx(expected, abs=1e-6)
    assert hits >= 15  # the test rays do hit the primitive


def test_round_cone_end_caps_and_taper():
    # Axis along x at z = 2: a ray straight at the thick end's cap, one at the thin end's cap.
    prm = np.zeros(N_PARAMS)
    prm[0:3], prm[3:6], prm[6], prm[7] = [-0.3, 0.0, 2.0], [0.3, 0.0, 2.0], 0.1, 0.05
    for x, r in ((-0.3, 0.1), (0.3, 0.05)):
        d = np.array([x, 0.0, 2.0])
        d /= np.linalg.norm(d)
        t = _kernels.intersect(ROUND_CONE, prm, 0.0, 0.0, 0.0, *d)
        assert (t * d)[2] == pytest.approx(2.0 - r * 2.0 / np.hypot(x, 2.0), abs=2e-3)


def test_raycast_culling_loses_no_pixel():
    """The screen-box culling gives the same image as testing every primitive at every pixel."""
    rng = np.random.default_rng(3)
    kinds = np.array([ELLIPSOID, ROUND_CONE, BOX, ROUND_CONE, ELLIPSOID, PLANE], dtype=np.int64)
    params = np.array([_random_primitive(k, rng) for k in kinds])
    params[5, 0:4] = [0.0, 0.0, -1.0, -4.0]  # a back wall z = 4
    k = Intrinsics(40.0, 40.0, 23.5, 17.5)
    depth, index = render_depth(kinds, params, k, 48, 36)
    for v in range(36):
        for u in range(48):
            d = np.array([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0])
            d /= np.linalg.norm(d)
            ts = [_kernels.intersect(kk, p, 0.0, 0.0, 0.0, *d) for kk, p in zip(kinds, params)]
            assert index[v, u] == int(np.argmin(ts))
            assert depth[v, u] == pytest.approx(min(ts) * d[2], rel=1e-12)
    assert len(np.unique(index)) >= 5  # the scene shows most primitives
