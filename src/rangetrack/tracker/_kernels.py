"""Numba kernels of the tracker's hot path: correspondences, gradient step, projections.

State is plain arrays: ``x`` (J, 3) joints; a capsule's end A is ``sum_k cap_w[c, k] x[cap_idx[c, k]]``
for k < 3 and end B the same for 3 <= k < 6; a point at parameter t on the centre line is
``(1 - t) A + t B``.  Every kernel works in place on preallocated arrays; none validates.
:func:`optimize` fuses the whole per-frame loop into one call; the single-stage kernels are what
it calls, and what the timed path of the tracker calls one by one.
"""

from __future__ import annotations

import numba
import numpy as np

from ..body._kernels import segment_segment_scalar


@numba.njit(cache=True)
def endpoints(x, cap_idx, cap_w, a, b):
    """Fill ``a``, ``b`` (C, 3) with the capsules' end points of pose ``x``."""
    for c in range(cap_idx.shape[0]):
        for d in range(3):
            sa = 0.0
            sb = 0.0
            for k in range(3):
                sa += cap_w[c, k] * x[cap_idx[c, k], d]
                sb += cap_w[c, 3 + k] * x[cap_idx[c, 3 + k], d]
            a[c, d] = sa
            b[c, d] = sb


@numba.njit(cache=True)
def point_coefs(c, t, cap_idx, cap_w, out_idx, out_coef):
    """Joints and coefficients of the centre-line point at t of capsule c (duplicates merged).

    Returns the number n of entries written to ``out_idx[:n]``, ``out_coef[:n]``.
    """
    n = 0
    for k in range(6):
        w = cap_w[c, k] * ((1.0 - t) if k < 3 else t)
        if w == 0.0:
            continue
        j = cap_idx[c, k]
        found = -1
        for m in range(n):
            if out_idx[m] == j:
                found = m
        if found >= 0:
            out_coef[found] += w
        else:
            out_idx[n] = j
            out_coef[n] = w
            n += 1
    return n


@numba.njit(cache=True)
def distribute(x, delta0, delta1, delta2, idx, coef, n):
    """Move joints so the point sum coef_k x_idx_k moves by delta, with the least joint motion."""
    s = 0.0
    for m in range(n):
        s += coef[m] * coef[m]
    if s < 1e-12:
        return
    for m in range(n):
        f = coef[m] / s
        x[idx[m], 0] += f * delta0
        x[idx[m], 1] += f * delta1
        x[idx[m], 2] += f * delta2


@numba.njit(cache=True)
def correspond(pts, a, b, radii, tau, tau2, corr_cap, corr_t, corr_sdf):
    """Step 1: the closest capsule surface for each data point.

    Parameters
    ----------
    pts : (N, 3) data points, camera frame, metres
    a, b : (C, 3) capsule end points; radii : (C,) scaled radii
    tau, tau2 : outlier distance tau + tau2 z^2 (metres; z the point's depth, since range noise
        grows as z^2): points farther than that from every surface are dropped
    corr_cap, corr_t, corr_sdf : (N,) outputs: capsule (-1 for an outlier), parameter, signed distance

    Returns
    -------
    float: sum over points of min(|sdf|, tau_i)^2 (the robust data energy, before weighting)
    """
    energy = 0.0
    nc = a.shape[0]
    # per capsule: axis d = b - a and 1 / |d|^2 (0 for a sphere)
    axis = np.empty((nc, 4))
    for c in range(nc):
        d0 = b[c, 0] - a[c, 0]
        d1 = b[c, 1] - a[c, 1]
        d2 = b[c, 2] - a[c, 2]
        dd = d0 * d0 + d1 * d1 + d2 * d2
        axis[c, 0] = d0
        axis[c, 1] = d1
        axis[c, 2] = d2
        axis[c, 3] = 1.0 / dd if dd > 1e-18 else 0.0
    for i in range(pts.shape[0]):
        p0 = pts[i, 0]
        p1 = pts[i, 1]
        p2 = pts[i, 2]
        best = 1e30
        best_c = -1
        best_t = 0.0
        for c in range(nc):
            r0 = p0 - a[c, 0]
            r1 = p1 - a[c, 1]
            r2 = p2 - a[c, 2]
            t = (r0 * axis[c, 0] + r1 * axis[c, 1] + r2 * axis[c, 2]) * axis[c, 3]
            t = min(max(t, 0.0), 1.0)
            q0 = r0 - t * axis[c, 0]
            q1 = r1 - t * axis[c, 1]
            q2 = r2 - t * axis[c, 2]
            dsq = q0 * q0 + q1 * q1 + q2 * q2
            # sqrt(dsq) - r < best only if dsq < (best + r)^2: skip the square root otherwise
            lim = best + radii[c]
            if lim <= 0.0 or dsq >= lim * lim:
                continue
            best = np.sqrt(dsq) - radii[c]
            best_c = c
            best_t = t
        tau_i = tau + tau2 * p2 * p2
        if abs(best) < tau_i:
            corr_cap[i] = best_c
            corr_t[i] = best_t
            corr_sdf[i] = best
            energy += best * best
        else:
            corr_cap[i] = -1
            corr_sdf[i] = best
            energy += tau_i * tau_i
    return energy


@numba.njit(cache=True)
def gradient(pts, a, b, cap_idx, cap_w, corr_cap, corr_t, corr_sdf, x, x_prior, w_data, w_prior,
             grad, hdiag, tmp_idx, tmp_coef):
    """Gradient of the energy E = w_data sum sdf^2 + w_prior |x - x_prior|^2 (E = -G), and a
    diagonal majoriser of its Gauss-Newton curvature per joint (``hdiag`` (J,)), with the
    correspondences held fixed."""
    nj = x.shape[0]
    for j in range(nj):
        hdiag[j] = 2.0 * w_prior
        for d in range(3):
            grad[j, d] = 2.0 * w_prior * (x[j, d] - x_prior[j, d])
    for i in range(pts.shape[0]):
        c = corr_cap[i]
        if c < 0:
            continue
        t = corr_t[i]
        q0 = pts[i, 0] - (a[c, 0] + t * (b[c, 0] - a[c, 0]))
        q1 = pts[i, 1] - (a[c, 1] + t * (b[c, 1] - a[c, 1]))
        q2 = pts[i, 2] - (a[c, 2] + t * (b[c, 2] - a[c, 2]))
        nrm = np.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
        if nrm < 1e-9:
            continue
        # d sdf / d axis-point = -q / |q|
        g = -2.0 * w_data * corr_sdf[i] / nrm
        n = point_coefs(c, t, cap_idx, cap_w, tmp_idx, tmp_coef)
        sum_abs = 0.0
        for m in range(n):
            sum_abs += abs(tmp_coef[m])
        for m in range(n):
            j = tmp_idx[m]
            k = tmp_coef[m]
            grad[j, 0] += g * k * q0
            grad[j, 1] += g * k * q1
            grad[j, 2] += g * k * q2
            # |k| sum|k_m| >= k^2 row by row: a diagonal that majorises the point's c c^T, so the
            # step cannot overshoot where several joints move one point
            hdiag[j] += 2.0 * w_data * abs(k) * sum_abs


@numba.njit(cache=True)
def momentum_step(x, x_prev, grad, hdiag, lam, gamma, vel):
    """Step 2: x <- x + gamma (x - x_prev) - lam H^-1 grad (H the diagonal curvature)."""
    for j in range(x.shape[0]):
        for d in range(3):
            vel[j, d] = x[j, d] - x_prev[j, d]
            x_prev[j, d] = x[j, d]
            x[j, d] += gamma * vel[j, d] - lam * grad[j, d] / hdiag[j]


@numba.njit(cache=True)
def project_links(x, links, target, eps, alpha):
    """Link lengths into [(1 - eps) target, (1 + eps) target] (eps (L,) per link), both joints
    moved along the link.

    ``x := alpha x + (1 - alpha) proj(x)`` per link, in the links' order.  Returns the number of
    links that were out of range.
    """
    moved = 0
    for li in range(links.shape[0]):
        i = links[li, 0]
        j = links[li, 1]
        d0 = x[j, 0] - x[i, 0]
        d1 = x[j, 1] - x[i, 1]
        d2 = x[j, 2] - x[i, 2]
        length = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        lo = (1.0 - eps[li]) * target[li]
        hi = (1.0 + eps[li]) * target[li]
        if length > hi:
            goal = hi
        elif length < lo:
            goal = lo
        else:
            continue
        moved += 1
        if length < 1e-9:
            d0, d1, d2, length = 0.0, -1e-9, 0.0, 1e-9
        f = 0.5 * (1.0 - alpha) * (length - goal) / length
        x[i, 0] += f * d0
        x[i, 1] += f * d1
        x[i, 2] += f * d2
        x[j, 0] -= f * d0
        x[j, 1] -= f * d1
        x[j, 2] -= f * d2
    return moved


@numba.njit(cache=True)
def project_collisions(x, cap_idx, cap_w, radii, pairs, alpha, tmp_idx, tmp_coef, a, b):
    """Push apart capsules (pairs sharing no joint) that intersect, along their closest points.

    Each capsule's closest point moves half the penetration; the motion reaches its joints
    with the least joint motion.  ``a``, ``b`` (C, 3) are scratch for the end points.
    Returns the number of intersecting pairs found.
    """
    hit = 0
    endpoints(x, cap_idx, cap_w, a, b)
    for k in range(pairs.shape[0]):
        ca = pairs[k, 0]
        cb = pairs[k, 1]
        s, t = segment_segment_scalar(a[ca, 0], a[ca, 1], a[ca, 2], b[ca, 0], b[ca, 1], b[ca, 2],
                                      a[cb, 0], a[cb, 1], a[cb, 2], b[cb, 0], b[cb, 1], b[cb, 2])
        d0 = (a[ca, 0] + s * (b[ca, 0] - a[ca, 0])) - (a[cb, 0] + t * (b[cb, 0] - a[cb, 0]))
        d1 = (a[ca, 1] + s * (b[ca, 1] - a[ca, 1])) - (a[cb, 1] + t * (b[cb, 1] - a[cb, 1]))
        d2 = (a[ca, 2] + s * (b[ca, 2] - a[ca, 2])) - (a[cb, 2] + t * (b[cb, 2] - a[cb, 2]))
        rr = radii[ca] + radii[cb]
        dsq = d0 * d0 + d1 * d1 + d2 * d2
        if dsq >= rr * rr:
            continue
        dist = np.sqrt(dsq)
        pen = rr - dist
        hit += 1
        if dist < 1e-9:
            d0, d1, d2, dist = 0.0, 0.0, -1.0, 1.0
        f = 0.5 * (1.0 - alpha) * pen / dist
        n = point_coefs(ca, s, cap_idx, cap_w, tmp_idx, tmp_coef)
        distribute(x, f * d0, f * d1, f * d2, tmp_idx, tmp_coef, n)
        n = point_coefs(cb, t, cap_idx, cap_w, tmp_idx, tmp_coef)
        distribute(x, -f * d0, -f * d1, -f * d2, tmp_idx, tmp_coef, n)
        endpoints(x, cap_idx, cap_w, a, b)
    return hit


@numba.njit(cache=True)
def sample_coefs(cap_idx, cap_w, samp_cap, samp_t, out_idx, out_coef, out_n):
    """Joint indices and coefficients (S, 6) of the constraint sample points (computed once)."""
    for s in range(samp_cap.shape[0]):
        out_n[s] = point_coefs(samp_cap[s], samp_t[s], cap_idx, cap_w, out_idx[s], out_coef[s])


@numba.njit(cache=True)
def _sample_point(x, sidx, scoef, n, p):
    p[0] = 0.0
    p[1] = 0.0
    p[2] = 0.0
    for m in range(n):
        j = sidx[m]
        c = scoef[m]
        p[0] += c * x[j, 0]
        p[1] += c * x[j, 1]
        p[2] += c * x[j, 2]


@numba.njit(cache=True)
def project_silhouette(x, samp_idx, samp_coef, samp_n, inside_ds, labels_ds, table_ds, ds, f, fx, fy, cx, cy,
                       tol_ds, alpha, p):
    """Centre-line points projecting outside the silhouette move to the nearest inside pixel.

    The sample points are ``sum_k samp_coef[s, k] x[samp_idx[s, k]]`` (k < samp_n[s], see
    :func:`sample_coefs`).  ``inside_ds`` (h, w) uint8 is the silhouette at 1/ds resolution;
    the nearest inside cell of a grid f times coarser is ``table_ds[labels_ds[v // f, u // f]]``
    (row, column).  The point keeps its depth.  Points within ``tol_ds`` cells of ``inside_ds``
    of that target are left alone (masks are uncertain by a pixel or two at their boundary), and
    so are points projecting outside the image (a person cut off by the image's edge).
    Returns the number of points moved.
    """
    h = inside_ds.shape[0]
    w = inside_ds.shape[1]
    moved = 0
    for s in range(samp_n.shape[0]):
        n = samp_n[s]
        _sample_point(x, samp_idx[s], samp_coef[s], n, p)
        z = p[2]
        if z < 0.05:
            continue
        ui = int(np.floor((fx * p[0] / z + cx + 0.5) / ds))
        vi = int(np.floor((fy * p[1] / z + cy + 0.5) / ds))
        if not (0 <= ui < w and 0 <= vi < h) or inside_ds[vi, ui]:
            continue  # beyond the image there is no evidence of free space
        lab = labels_ds[vi // f, ui // f]
        nv = table_ds[lab, 0]
        nu = table_ds[lab, 1]
        if nv < 0:
            continue
        # the target cell's centre, in cells of inside_ds
        tv = (nv + 0.5) * f - 0.5
        tu = (nu + 0.5) * f - 0.5
        if (tv - vi) ** 2 + (tu - ui) ** 2 <= tol_ds * tol_ds:
            continue
        # target: that centre in the image, at the point's depth
        tx = (((tu + 0.5) * ds - 0.5) - cx) * z / fx
        ty = (((tv + 0.5) * ds - 0.5) - cy) * z / fy
        a = 1.0 - alpha
        distribute(x, a * (tx - p[0]), a * (ty - p[1]), 0.0, samp_idx[s], samp_coef[s], n)
        moved += 1
    return moved


@numba.njit(cache=True)
def front_depth(inside, depth_mm, u, v, rad):
    """Nearest foreground depth (mm) in the (2 rad + 1)-pixel square around pixel (u, v); 0 if
    the square holds no foreground."""
    h = inside.shape[0]
    w = inside.shape[1]
    best = 0
    for vv in range(max(v - rad, 0), min(v + rad + 1, h)):
        for uu in range(max(u - rad, 0), min(u + rad + 1, w)):
            if inside[vv, uu]:
                d = depth_mm[vv, uu]
                if d > 0 and (best == 0 or d < best):
                    best = d
    return best


#: The eight directions of :func:`_seen_beside`'s circle, (cos, sin) of k * 45 degrees.
_RING = np.array([[1.0, 0.0], [0.7071067811865476, 0.7071067811865476], [0.0, 1.0],
                  [-0.7071067811865476, 0.7071067811865476], [-1.0, 0.0], [-0.7071067811865476, -0.7071067811865476],
                  [0.0, -1.0], [0.7071067811865476, -0.7071067811865476]])


@numba.njit(cache=True)
def _seen_beside(inside, depth_mm, u, v, rho, rad, surface_m):
    """Whether any of eight points on the circle of ``rho`` pixels about pixel (u, v) observes a
    foreground depth (the nearest within ``rad`` pixels, :func:`front_depth`) no farther than
    ``surface_m`` metres; False when the circle is no wider than ``rad``."""
    if rho <= rad:
        return False
    h = inside.shape[0]
    w = inside.shape[1]
    lim = surface_m * 1000.0
    for k in range(8):
        uu = int(np.floor(u + rho * _RING[k, 0] + 0.5))
        vv = int(np.floor(v + rho * _RING[k, 1] + 0.5))
        if uu < 0 or uu >= w or vv < 0 or vv >= h:
            continue
        d = front_depth(inside, depth_mm, uu, vv, rad)
        if d > 0 and d <= lim:
            return True
    return False


@numba.njit(cache=True)
def project_zsurface(x, samp_idx, samp_coef, samp_n, samp_cap, radii, inside, depth_mm, rad, fx, fy, cx, cy,
                     tol0, tol2, max_push, alpha, p, footprint=None):
    """Centre-line points inside the silhouette whose capsule surface lies in front of the
    observed depth d (by more than ``tol0 + tol2 d^2`` metres: depth noise grows as d^2) are
    pushed back along their camera ray until the surface is at the observed depth (the axis one
    radius behind it).  Sample points as in :func:`project_silhouette`; ``samp_cap`` (S,) their
    capsules, ``radii`` (C,) the capsules' radii.

    The observed depth is the nearest foreground depth within ``rad`` pixels of the point's
    pixel (:func:`front_depth`; ``inside`` (H, W) uint8 foreground with depth, ``depth_mm``
    (H, W) uint16), so that one noisy or mixed (flying) pixel never counts as free space.  A
    depth more than ``max_push`` metres behind the model's surface is not trusted to be the
    person (a mask spilling onto the background) and is skipped.

    With ``footprint`` (C,), each capsule's factor, a point of a capsule whose factor is above 0
    that would be pushed is first looked at across its capsule's disc in the image: the observed
    depths (each again the nearest within ``rad`` pixels) at eight points on the circle of that
    factor times the capsule's radius projected about it
    (when that is more than ``rad`` pixels); if any of them lies at or in front of the capsule's
    surface (within the tolerance), something the capsule may be is seen beside its axis and the
    point is not pushed.  A thin limb seen end-on (a forearm pointing at the camera covers a few
    pixels) that is a centimetre or two off sideways is then left to the data term to slide onto
    its pixels, instead of being pushed back along the ray onto whatever lies behind it.
    Returns points moved.
    """
    h = inside.shape[0]
    w = inside.shape[1]
    moved = 0
    for s in range(samp_n.shape[0]):
        c = samp_cap[s]
        n = samp_n[s]
        _sample_point(x, samp_idx[s], samp_coef[s], n, p)
        z = p[2]
        if z < 0.05:
            continue
        ui = int(np.floor(fx * p[0] / z + cx + 0.5))
        vi = int(np.floor(fy * p[1] / z + cy + 0.5))
        if ui < 0 or ui >= w or vi < 0 or vi >= h:
            continue
        dobs = front_depth(inside, depth_mm, ui, vi, rad) * 0.001
        if dobs <= 0.0:
            continue
        r = radii[c]
        tol = tol0 + tol2 * dobs * dobs
        if z - r >= dobs - tol or dobs - (z - r) > max_push:
            continue
        if footprint is not None and footprint[c] > 0.0 and _seen_beside(inside, depth_mm, ui, vi,
                                                                          footprint[c] * r * fx / z, rad, z - r + tol):
            continue
        f = (1.0 - alpha) * ((dobs + r - tol) / z - 1.0)
        distribute(x, f * p[0], f * p[1], f * p[2], samp_idx[s], samp_coef[s], n)
        moved += 1
    return moved


@numba.njit(cache=True)
def prior_energy(x, x_prior):
    e = 0.0
    for j in range(x.shape[0]):
        for d in range(3):
            e += (x[j, d] - x_prior[j, d]) ** 2
    return e


@numba.njit(cache=True)
def optimize(x, x_prior, pts, cap_idx, cap_w, radii, coll_radii, links, link_target, link_eps,
             pairs, samp_idx, samp_coef, samp_n, samp_cap, inside_ds, labels_ds, table_ds, ds, dt_f, inside, depth_mm, z_rad,
             fx, fy, cx, cy,
             n_iter, lam, gamma, alpha, tau, tau2, w_data, w_prior, z_tol, z_tol2, z_max, sil_tol,
             do_links, do_collision, do_silhouette, do_zsurface, work, check_iter=-1, abort_energy=np.inf,
             final_cycles=0, z_footprint=None):
    """The fused per-frame loop of section 4.1: ``n_iter`` times correspondences, momentum
    gradient step, cyclic projection; then the final correspondences.

    ``x`` (J, 3) is the start (moved in place to the result); ``work`` is the tuple of scratch
    arrays of :func:`make_work`.  Returns the final energy E = -G without log P(m)
    (w_data * robust sum of squares + w_prior |x - x_prior|^2).  Early rejection of a
    proposal: if the energy after ``check_iter`` iterations exceeds ``abort_energy`` the loop
    stops there and returns inf.
    """
    a, b, corr_cap, corr_t, corr_sdf, grad, hdiag, x_prev, vel, tmp_idx, tmp_coef, p0, p1, p2, p3 = work
    for j in range(x.shape[0]):
        for d in range(3):
            x_prev[j, d] = x[j, d]
    for it in range(n_iter):
        endpoints(x, cap_idx, cap_w, a, b)
        e = correspond(pts, a, b, radii, tau, tau2, corr_cap, corr_t, corr_sdf)
        if it == check_iter and w_data * e + w_prior * prior_energy(x, x_prior) > abort_energy:
            return np.inf
        gradient(pts, a, b, cap_idx, cap_w, corr_cap, corr_t, corr_sdf, x, x_prior, w_data, w_prior,
                 grad, hdiag, tmp_idx, tmp_coef)
        momentum_step(x, x_prev, grad, hdiag, lam, gamma, vel)
        if do_links:
            project_links(x, links, link_target, link_eps, alpha)
        if do_collision:
            project_collisions(x, cap_idx, cap_w, coll_radii, pairs, alpha, tmp_idx, tmp_coef, a, b)
        if do_silhouette:
            project_silhouette(x, samp_idx, samp_coef, samp_n, inside_ds, labels_ds, table_ds, ds, dt_f,
                               fx, fy, cx, cy, sil_tol, alpha, p0)
        if do_zsurface:
            project_zsurface(x, samp_idx, samp_coef, samp_n, samp_cap, radii, inside, depth_mm, z_rad, fx, fy, cx, cy,
                             z_tol, z_tol2, z_max, alpha, p0, z_footprint)
    if do_links:
        for _ in range(final_cycles):
            if project_links(x, links, link_target, link_eps, 0.0) == 0:
                break
    endpoints(x, cap_idx, cap_w, a, b)
    e = correspond(pts, a, b, radii, tau, tau2, corr_cap, corr_t, corr_sdf)
    return w_data * e + w_prior * prior_energy(x, x_prior)


@numba.njit(cache=True)
def energy(x, x_prior, pts, cap_idx, cap_w, radii, tau, tau2, w_data, w_prior, work):
    """E = -G (without log P(m)) of pose ``x`` on the points ``pts`` (closest correspondences)."""
    a, b, corr_cap, corr_t, corr_sdf = work[0], work[1], work[2], work[3], work[4]
    endpoints(x, cap_idx, cap_w, a, b)
    e = correspond(pts, a, b, radii, tau, tau2, corr_cap, corr_t, corr_sdf)
    return w_data * e + w_prior * prior_energy(x, x_prior)


@numba.njit(cache=True)
def subsample_energy(x, x_prior, pts, corr_cap, corr_sdf, step, tau, tau2, w_data, w_prior):
    """:func:`energy` of ``x`` on ``pts[::step]`` from the correspondences last computed for ``x``
    on all of ``pts`` (each point's term depends on that point alone): the same value, bit for
    bit, without a second pass over the capsules."""
    e = 0.0
    for i in range(0, pts.shape[0], step):
        if corr_cap[i] >= 0:
            e += corr_sdf[i] * corr_sdf[i]
        else:
            tau_i = tau + tau2 * pts[i, 2] * pts[i, 2]
            e += tau_i * tau_i
    return w_data * e + w_prior * prior_energy(x, x_prior)


def make_work(n_joints: int, n_caps: int, n_points: int):
    """Scratch arrays for :func:`optimize` (allocated once per tracker, grown when needed)."""
    return (
        np.zeros((n_caps, 3)),
        np.zeros((n_caps, 3)),
        np.zeros(n_points, np.int64),
        np.zeros(n_points),
        np.zeros(n_points),
        np.zeros((n_joints, 3)),
        np.zeros(n_joints),
        np.zeros((n_joints, 3)),
        np.zeros((n_joints, 3)),
        np.zeros(6, np.int64),
        np.zeros(6),
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
    )


@numba.njit(cache=True)
def foreground(mask, depth_mm, inside):
    """``inside`` (H, W) uint8 := mask and depth > 0; returns (count, first row, last row)."""
    h, w = mask.shape
    n = 0
    r0 = -1
    r1 = -1
    for v in range(h):
        row = 0
        for u in range(w):
            val = 1 if (mask[v, u] and depth_mm[v, u] > 0) else 0
            inside[v, u] = val
            row += val
        if row:
            n += row
            if r0 < 0:
                r0 = v
            r1 = v
    return n, r0, r1


@numba.njit(cache=True)
def sample_grid(inside, depth_mm, step, offset, max_points, fx, fy, cx, cy, out):
    """Back-project the foreground pixels of the grid (offset + k step) into ``out`` (N, 3).

    When the grid holds more than ``max_points`` of them, evenly spaced ones (in row-major
    order) are kept.  Returns the number of points written.
    """
    h, w = inside.shape
    m = 0
    for v in range(offset, h, step):
        for u in range(offset, w, step):
            if inside[v, u]:
                m += 1
    keep = min(m, max_points)
    if keep == 0:
        return 0
    k = 0
    j = 0
    target = 0
    for v in range(offset, h, step):
        for u in range(offset, w, step):
            if inside[v, u]:
                if j == target and k < keep:
                    z = depth_mm[v, u] * 0.001
                    out[k, 0] = (u - cx) * z / fx
                    out[k, 1] = (v - cy) * z / fy
                    out[k, 2] = z
                    k += 1
                    target = (k * m) // keep
                j += 1
    return k


@numba.njit(cache=True)
def label_table(inside, table):
    """(row, column) of the set pixels of ``inside`` in row-major order into ``table[1:]`` (the
    order in which OpenCV's DIST_LABEL_PIXEL numbers them); returns their count."""
    h, w = inside.shape
    n = 0
    for v in range(h):
        for u in range(w):
            if inside[v, u]:
                n += 1
                table[n, 0] = v
                table[n, 1] = u
    return n


@numba.njit(cache=True)
def silhouette_rows(inside, lo_frac, hi_frac):
    """Rows of ``inside`` (H, W) uint8 at which the cumulative foreground count first reaches
    ``lo_frac`` and ``hi_frac`` of the total (``np.searchsorted`` on the cumulative row counts)."""
    h, w = inside.shape
    counts = np.zeros(h, np.int64)
    for v in range(h):
        s = 0
        for u in range(w):
            s += inside[v, u]
        counts[v] = s
    cum = np.cumsum(counts)
    total = float(cum[-1])
    return np.searchsorted(cum, lo_frac * total), np.searchsorted(cum, hi_frac * total)


@numba.njit(cache=True)
def robust_centroid(points, band):
    """Median depth of ``points`` (N, 3), and the mean of the points within ``band`` of it in
    depth (all points' mean if none is)."""
    z = np.median(points[:, 2])
    c = np.zeros(3)
    n = 0
    for i in range(points.shape[0]):
        if abs(points[i, 2] - z) < band:
            n += 1
            for k in range(3):
                c[k] += points[i, k]
    if n == 0:
        for i in range(points.shape[0]):
            for k in range(3):
                c[k] += points[i, k]
        n = points.shape[0]
    return z, c / n
