"""Compiled kernels of what the camera sees of the person: each joint's support by the depth
(:mod:`.joint_state`), and the surfaces in front of the person that hide it (:mod:`.occlusion`)."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def joint_support(joints, radii_m, inside, depth_mm, fx, fy, cx, cy, band_m, samples, out_support, out_in_view):
    """The fraction of each joint's disc that the measured foreground supports.

    A joint's disc is the circle of radius ``radii_m[j]`` (metres, at the joint's depth) around
    its projection, sampled on a grid of about ``samples`` steps across its radius.  A sample
    supports the joint when it is foreground with depth (``inside``) within ``band_m`` of the
    joint's depth; samples beyond the image's edge count as not supporting (the disc is only
    partly in view).

    Parameters
    ----------
    joints : ndarray (N, 3) float64, camera frame, metres
    radii_m : ndarray (N,) float64, metres
    inside : ndarray (H, W) uint8, foreground with depth
    depth_mm : ndarray (H, W) uint16
    fx, fy, cx, cy : float, intrinsics
    band_m : float, metres
    samples : int, grid steps per disc radius
    out_support : ndarray (N,) float64, out: the supported fraction (0 out of view)
    out_in_view : ndarray (N,) bool, out: in front of the camera and projecting inside the image
    """
    h = inside.shape[0]
    w = inside.shape[1]
    for j in range(joints.shape[0]):
        z = joints[j, 2]
        out_support[j] = 0.0
        out_in_view[j] = False
        if not (z > 0.05):
            continue
        u = fx * joints[j, 0] / z + cx
        v = fy * joints[j, 1] / z + cy
        ui = int(np.floor(u + 0.5))
        vi = int(np.floor(v + 0.5))
        if ui < 0 or ui >= w or vi < 0 or vi >= h:
            continue
        out_in_view[j] = True
        r = max(1.5, fx * radii_m[j] / z)
        step = max(1.0, r / samples)
        n = int(np.ceil(r / step))
        total = 0
        hit = 0
        for a in range(-n, n + 1):
            dv = a * step
            for b in range(-n, n + 1):
                du = b * step
                if du * du + dv * dv > r * r:
                    continue
                total += 1
                uu = int(np.floor(u + du + 0.5))
                vv = int(np.floor(v + dv + 0.5))
                if uu < 0 or uu >= w or vv < 0 or vv >= h or not inside[vv, uu]:
                    continue
                if abs(depth_mm[vv, uu] * 0.001 - z) <= band_m:
                    hit += 1
        out_support[j] = hit / max(total, 1)


@numba.njit(cache=True)
def occluded_below(mask, depth_mm, margin_mm, reach_px, fx, min_run_m, occluder):
    """How wide a stretch of the person's lower outline lies on something nearer: a desk, a
    table, a counter.

    For each image column holding foreground (``mask`` and a depth), the first pixel with a
    depth below its lowest foreground pixel (within ``reach_px`` rows; pixels without depth are
    skipped) is looked at: the column is *cut* if that pixel is more than ``margin_mm`` nearer
    than the person there (the median foreground depth of the ``2 reach_px`` rows above).
    Columns whose lowest foreground pixel is on the image's last row, or that find no depth
    below, are not cut.  When the widest run of cut columns is at least ``min_run_m`` wide,
    ``occluder`` (H, W) uint8 is set, out, to the pixels that are not foreground, have a depth,
    and are more than ``margin_mm`` nearer than the median depth of the cut columns' lowest
    foreground pixels: surfaces in front of the person, behind which it may be hidden (else it
    is left as it was).

    Returns
    -------
    run_m : float, the widest run of cut columns (gaps of up to ``reach_px`` columns bridged),
        in metres at the person's depth
    """
    h, w = mask.shape
    cut_depth = np.empty(w, np.float64)
    near = np.empty(2 * reach_px + 1, np.float64)
    n_cut = 0
    run_m = 0.0
    run_px = 0
    run_d = 0.0
    last_cut = -w
    # each column's lowest foreground pixel, in one pass over the rows (memory order)
    lowest = np.full(w, -1, np.int64)
    for v in range(h):
        mrow = mask[v]
        drow = depth_mm[v]
        for u in range(w):  # branch-free: the compiler vectorises it
            lowest[u] = np.int64(v) if mrow[u] & (drow[u] > 0) else lowest[u]
    for u in range(w):
        low = lowest[u]
        if low < 0 or low >= h - 1:
            continue
        # the person's depth: the median of the column's lowest foreground pixels (a mask's
        # jittered border spills a pixel or two onto a desk in front)
        k = 0
        for v in range(low, max(-1, low - 2 * reach_px - 1), -1):
            if mask[v, u] and depth_mm[v, u] > 0:
                near[k] = depth_mm[v, u]
                k += 1
        d = np.float64(np.median(near[:k]))
        for v in range(low + 1, min(h, low + 1 + reach_px)):
            dv = depth_mm[v, u]
            if dv == 0 or mask[v, u]:
                continue
            if dv < d - margin_mm:
                cut_depth[n_cut] = d
                n_cut += 1
                if u - last_cut <= reach_px + 1:
                    run_px += u - last_cut
                    run_d = max(run_d, d)
                else:
                    run_px, run_d = 1, d
                last_cut = u
                run_m = max(run_m, run_px * run_d * 0.001 / fx)
            break
    if n_cut == 0 or run_m < min_run_m:
        return run_m
    ref = np.median(cut_depth[:n_cut]) - margin_mm
    for v in range(h):
        for u in range(w):
            dv = depth_mm[v, u]
            occluder[v, u] = 1 if dv > 0 and dv < ref and not mask[v, u] else 0
    return run_m


@numba.njit(cache=True)
def update_states(support, in_view, mean, fresh, rate, full_support, min_confidence, state, confidence):
    """The running mean of each joint's support (``mean`` (N,), in place; restarted from
    ``support`` when ``fresh``; 0 out of view), the confidence it gives (mean / ``full_support``,
    clipped to 0-1) and the state (2 tracked at ``min_confidence`` or more, else 1 inferred)."""
    for j in range(support.shape[0]):
        m = support[j] if fresh else mean[j] + rate * (support[j] - mean[j])
        if not in_view[j]:
            m = 0.0
        mean[j] = m
        c = min(1.0, max(0.0, m / full_support))
        confidence[j] = c
        state[j] = 2 if c >= min_confidence else 1


@numba.njit(cache=True)
def lay_out_bones(x, ref, rot, bones, out):
    """``out`` (J, 3) := ``x`` with each bone ``bones[k]`` = (parent, child), parents first, the
    child placed at its (new) parent plus the reference's bone direction ``ref[child] -
    ref[parent]`` turned by ``rot`` (3, 3), at the bone's length in ``x``
    (:func:`.occlusion.neutral_legs`)."""
    out[:] = x
    for k in range(bones.shape[0]):
        p, c = bones[k, 0], bones[k, 1]
        bx = ref[c, 0] - ref[p, 0]
        by = ref[c, 1] - ref[p, 1]
        bz = ref[c, 2] - ref[p, 2]
        nb = np.sqrt(bx * bx + by * by + bz * bz)
        dx = x[c, 0] - x[p, 0]
        dy = x[c, 1] - x[p, 1]
        dz = x[c, 2] - x[p, 2]
        f = np.sqrt(dx * dx + dy * dy + dz * dz) / nb if nb > 0.0 else 0.0
        for d in range(3):
            out[c, d] = out[p, d] + f * (rot[d, 0] * bx + rot[d, 1] * by + rot[d, 2] * bz)
