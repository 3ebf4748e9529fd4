"""Numba kernels of the segmentation: depth-aware connected components and their statistics.

Kernels take contiguous arrays and scalars and do not validate; the callers in
``components.py`` do.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _find(parent, i):
    root = i
    while parent[root] != root:
        root = parent[root]
    # path compression keeps later finds O(1) on long chains (a wall is one big component)
    while parent[i] != root:
        nxt = parent[i]
        parent[i] = root
        i = nxt
    return root


@numba.njit(cache=True)
def _union(parent, a, b):
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra != rb:
        if ra < rb:
            parent[rb] = ra
        else:
            parent[ra] = rb


@numba.njit(cache=True)
def label_depth_components(candidate, z_m, jump_base_m, jump_per_m, jump_per_m2):
    """Label 4-connected components whose neighbouring depths differ by less than a jump.

    Two 4-neighbours ``p, q`` of the candidate mask are connected when
    ``|z_p - z_q| < jump_base_m + jump_per_m * z + jump_per_m2 * z^2`` with ``z = min(z_p, z_q)``:
    a surface seen at a grazing angle steps further per pixel the further it is (~z), depth
    noise and quantisation grow like z^2, a depth discontinuity (an occluding edge) steps much
    more.

    Parameters
    ----------
    candidate : ndarray (H, W) bool
    z_m : ndarray (H, W) float32, depth in metres (only read where ``candidate``)
    jump_base_m, jump_per_m, jump_per_m2 : float

    Returns
    -------
    labels : ndarray (H, W) int32, 0 = not a candidate, components numbered 1..n in raster order
    n : int
    """
    h, w = candidate.shape
    # (only the candidates' entries are ever read: each set when its pixel is reached, before
    # any union with it, its neighbours above and to the left being reached earlier)
    parent = np.empty(h * w, np.int32)
    root_label = np.empty(h * w, np.int32)
    for r in range(h):
        for c in range(w):
            if not candidate[r, c]:
                continue
            i = r * w + c
            parent[i] = i
            root_label[i] = 0
            z = z_m[r, c]
            if c > 0 and candidate[r, c - 1]:
                zq = z_m[r, c - 1]
                zm = min(z, zq)
                if abs(z - zq) < jump_base_m + (jump_per_m + jump_per_m2 * zm) * zm:
                    _union(parent, i, i - 1)
            if r > 0 and candidate[r - 1, c]:
                zq = z_m[r - 1, c]
                zm = min(z, zq)
                if abs(z - zq) < jump_base_m + (jump_per_m + jump_per_m2 * zm) * zm:
                    _union(parent, i, i - w)
    labels = np.zeros((h, w), np.int32)
    n = 0
    for r in range(h):
        for c in range(w):
            if not candidate[r, c]:
                continue
            root = _find(parent, r * w + c)
            if root_label[root] == 0:
                n += 1
                root_label[root] = n
            labels[r, c] = root_label[root]
    return labels, n


@numba.njit(cache=True)
def component_stats(labels, n, z_m, rays, up, up_offset, area_per_z2):
    """Metric statistics of labelled components.

    Parameters
    ----------
    labels : ndarray (H, W) int32, components 1..n, 0 = none
    n : int
    z_m : ndarray (H, W) float32, depth in metres
    rays : ndarray (H, W, 3) float32, each pixel's ray with unit z: the point is ``rays * z``
    up : ndarray (3,) float64, unit "up" direction in the camera frame (the floor normal)
    up_offset : float, metres: height of a point is ``up . p + up_offset`` (above the floor)
    area_per_z2 : float, surface area of a pixel facing the camera at 1 m, m^2 (1 / (fx fy))

    Returns
    -------
    stats : ndarray (n + 1, 16) float64, row k for component k (row 0 unused):
        0 pixel count, 1 area facing the camera (m^2), 2-4 centroid x, y, z (m),
        5 min and 6 max height along ``up`` (m), 7 min and 8 max lateral coordinate
        (``up`` x z-axis direction, m), 9 min and 10 max z (m), 11 mean pixel column,
        12 first and 13 last row, 14 first and 15 last column (pixels)
    """
    # lateral axis: horizontal and perpendicular to the optical axis once the tilt is removed
    lx = up[1] * 1.0 - up[2] * 0.0
    ly = up[2] * 0.0 - up[0] * 1.0
    lz = up[0] * 0.0 - up[1] * 0.0
    norm = np.sqrt(lx * lx + ly * ly + lz * lz)
    if norm < 1e-9:
        lx, ly, lz = 1.0, 0.0, 0.0
    else:
        lx, ly, lz = lx / norm, ly / norm, lz / norm
    stats = np.zeros((n + 1, 16))
    for k in range(n + 1):
        for j in (5, 7, 9, 12, 14):
            stats[k, j] = np.inf
            stats[k, j + 1] = -np.inf
    h, w = labels.shape
    for r in range(h):
        for c in range(w):
            k = labels[r, c]
            if k == 0:
                continue
            z = z_m[r, c]
            x = rays[r, c, 0] * z
            y = rays[r, c, 1] * z
            s = stats[k]
            s[0] += 1.0
            s[1] += z * z * area_per_z2
            s[2] += x
            s[3] += y
            s[4] += z
            hgt = x * up[0] + y * up[1] + z * up[2] + up_offset
            lat = x * lx + y * ly + z * lz
            if hgt < s[5]:
                s[5] = hgt
            if hgt > s[6]:
                s[6] = hgt
            if lat < s[7]:
                s[7] = lat
            if lat > s[8]:
                s[8] = lat
            if z < s[9]:
                s[9] = z
            if z > s[10]:
                s[10] = z
            s[11] += c
            if r < s[12]:
                s[12] = r
            if r > s[13]:
                s[13] = r
            if c < s[14]:
                s[14] = c
            if c > s[15]:
                s[15] = c
    for k in range(1, n + 1):
        cnt = stats[k, 0]
        if cnt > 0:
            stats[k, 2] /= cnt
            stats[k, 3] /= cnt
            stats[k, 4] /= cnt
            stats[k, 11] /= cnt
    return stats


@numba.njit(cache=True)
def update_background(bg_m, certain, still, z_m, frozen, near, thr_m, alpha, absorb_frames):
    """One learning step of the background depth model, in place.

    Per pixel with a measurement: unknown background -> take the measurement (not yet
    certain). Then, outside ``frozen`` (the person, dilated): a measurement clearly behind
    the background -> what was there moved away, the farther surface is the background (certain);
    a measurement within the noise band -> average it in slowly and, away from the person
    (outside ``near``), count how long it stayed; after ``absorb_frames`` such frames the pixel
    is certain (a static surface that is not the person). Measurements in front of the background are foreground and leave the model alone.

    Parameters
    ----------
    bg_m : ndarray (H, W) float32, background depth in metres, 0 = unknown
    certain : ndarray (H, W) bool
    still : ndarray (H, W) int32, frames the pixel stayed within the noise band
    z_m : ndarray (H, W) float32, depth in metres, 0 = no measurement
    frozen : ndarray (H, W) bool, pixels not to learn from
    near : ndarray (H, W) bool, pixels near the person: a limb the mask missed may be there, so
        staying unchanged there is no evidence of background
    thr_m : ndarray (H, W) float32, the foreground threshold at each pixel
    alpha : float, averaging weight of a new measurement
    absorb_frames : int
    """
    h, w = z_m.shape
    for r in range(h):
        for c in range(w):
            z = z_m[r, c]
            if z <= 0.0:
                continue
            b = bg_m[r, c]
            if b <= 0.0:
                # even on the person: a first reference, so that what is revealed later is known
                # to be behind it
                bg_m[r, c] = z
                still[r, c] = 0
            elif frozen[r, c]:
                continue
            elif z > b + thr_m[r, c]:
                bg_m[r, c] = z
                certain[r, c] = True
                still[r, c] = 0
            elif z >= b - thr_m[r, c]:
                bg_m[r, c] = b + alpha * (z - b)
                if near[r, c]:
                    continue
                if still[r, c] < absorb_frames:
                    still[r, c] += 1
                elif not certain[r, c]:
                    certain[r, c] = True



@numba.njit(cache=True)
def grow_region(mask, allowed, z_m, jump_base_m, jump_per_m, jump_per_m2, max_steps):
    """Grow ``mask`` into ``allowed`` pixels through depth-continuous 4-neighbours, in place.

    Breadth first from every mask pixel; a pixel joins when it is allowed, 4-adjacent to a
    pixel that joined (or was in the mask) and within the discontinuity threshold of
    :func:`label_depth_components` of it, at most ``max_steps`` steps from the mask.

    Parameters
    ----------
    mask : ndarray (H, W) bool, modified in place
    allowed : ndarray (H, W) bool
    z_m : ndarray (H, W) float32, metres
    max_steps : int

    Returns
    -------
    added : int, pixels that joined
    """
    h, w = mask.shape
    queue = np.empty(h * w, np.int32)
    steps = np.zeros(h * w, np.int32)
    head = 0
    tail = 0
    for r in range(h):
        for c in range(w):
            if mask[r, c]:
                # only mask pixels beside an allowed one can start a path
                if (c > 0 and allowed[r, c - 1]) or (c + 1 < w and allowed[r, c + 1]) or (
                    r > 0 and allowed[r - 1, c]
                ) or (r + 1 < h and allowed[r + 1, c]):
                    queue[tail] = r * w + c
                    tail += 1
    added = 0
    while head < tail:
        i = queue[head]
        head += 1
        if steps[i] >= max_steps:
            continue
        r = i // w
        c = i - r * w
        z = z_m[r, c]
        for k in range(4):
            rr, cc = r, c
            if k == 0:
                cc = c - 1
            elif k == 1:
                cc = c + 1
            elif k == 2:
                rr = r - 1
            else:
                rr = r + 1
            if rr < 0 or rr >= h or cc < 0 or cc >= w:
                continue
            if mask[rr, cc] or not allowed[rr, cc]:
                continue
            zq = z_m[rr, cc]
            zm = min(z, zq)
            if abs(z - zq) < jump_base_m + (jump_per_m + jump_per_m2 * zm) * zm:
                mask[rr, cc] = True
                j = rr * w + cc
                steps[j] = steps[i] + 1
                queue[tail] = j
                tail += 1
                added += 1
    return added


@numba.njit(cache=True)
def component_votes(labels, z_m, joints_uv, joints_z, n, radius_px, max_dz_m):
    """:func:`rangetrack.segmentation.components.joint_votes` as a kernel: each joint votes once
    for every component in the (2 radius + 1)-pixel square around its projection at a depth
    within ``max_dz_m`` of the joint's.  Returns (n + 1,) int64, row 0 zero."""
    h, w = labels.shape
    votes = np.zeros(n + 1, np.int64)
    stamp = np.full(n + 1, -1, np.int64)
    for j in range(joints_uv.shape[0]):
        u = joints_uv[j, 0]
        v = joints_uv[j, 1]
        zj = joints_z[j]
        if not (np.isfinite(u) and np.isfinite(v) and np.isfinite(zj)) or zj <= 0:
            continue
        c = int(np.round(u))
        r = int(np.round(v))
        for rr in range(max(r - radius_px, 0), min(r + radius_px + 1, h)):
            for cc in range(max(c - radius_px, 0), min(c + radius_px + 1, w)):
                lab = labels[rr, cc]
                if lab > 0 and stamp[lab] != j and abs(z_m[rr, cc] - zj) < max_dz_m:
                    stamp[lab] = j
                    votes[lab] += 1
    return votes


@numba.njit(cache=True)
def nearest_body(points, a, b, radii):
    """Index of the nearest body of each point: distance to its nearest bone less the bone's radius.

    ``points`` (N, 3); ``a``, ``b`` (P, B, 3) the bones' ends (NaN: bone unknown); ``radii``
    (B,) metres.  Returns (N,) int64 (0 when no bone is known)."""
    out = np.zeros(points.shape[0], np.int64)
    for i in range(points.shape[0]):
        best = np.inf
        px = points[i, 0]
        py = points[i, 1]
        pz = points[i, 2]
        for k in range(a.shape[0]):
            for bi in range(a.shape[1]):
                ax = a[k, bi, 0]
                ay = a[k, bi, 1]
                az = a[k, bi, 2]
                dx = b[k, bi, 0] - ax
                dy = b[k, bi, 1] - ay
                dz = b[k, bi, 2] - az
                if not (np.isfinite(ax) and np.isfinite(dx) and np.isfinite(ay) and np.isfinite(dy)
                        and np.isfinite(az) and np.isfinite(dz)):
                    continue
                l2 = dx * dx + dy * dy + dz * dz
                t = ((px - ax) * dx + (py - ay) * dy + (pz - az) * dz) / max(l2, 1e-12)
                t = min(max(t, 0.0), 1.0)
                ex = px - ax - t * dx
                ey = py - ay - t * dy
                ez = pz - az - t * dz
                d = np.sqrt(ex * ex + ey * ey + ez * ez) - radii[bi]
                if d < best:
                    best = d
                    out[i] = k
    return out


@numba.njit(cache=True)
def lut_labels(labels, lut):
    """``lut[labels]`` (a third of NumPy's gather's time): (H, W) of ``lut``'s dtype.

    Parameters
    ----------
    labels : ndarray (H, W) int32, component labels 0..n; lut : ndarray (n + 1,)
    """
    h, w = labels.shape
    out = np.empty((h, w), lut.dtype)
    for r in range(h):
        for c in range(w):
            out[r, c] = lut[labels[r, c]]
    return out


@numba.njit(cache=True)
def depth_to_metres(depth_mm, z_m, valid, z_or_far):
    """``z_m = depth_mm * 1e-3`` (float32, as NumPy's ``depth.astype(float32) * float32(1e-3)``),
    ``valid = z_m > 0`` and ``z_or_far = where(valid, z_m, 1e3)`` (the nearest-depth erosion's
    input), in place; returns the number of valid pixels."""
    h, w = depth_mm.shape
    s = np.float32(1e-3)
    far = np.float32(1e3)
    n = 0
    for r in range(h):
        for c in range(w):
            z = np.float32(depth_mm[r, c]) * s
            ok = z > 0
            z_m[r, c] = z
            valid[r, c] = ok
            z_or_far[r, c] = z if ok else far
            n += ok
    return n


@numba.njit(cache=True)
def scene_pixels(z_m, valid, z_near, z_far, bg_m, certain, extra_thr_m, base_m, per_m2, weak_factor, floor_known,
                 per_z, growth, offset, remove_m, foot_min_m, edge_factor, jump_base_m, jump_per_m, jump_per_m2,
                 thr, candidate, evidence, weak, band, edge, comp_in):
    """The per-pixel steps of :meth:`rangetrack.segmentation.Segmenter._analyse` in one pass, in
    place: bit for bit the NumPy of ``BackgroundModel.threshold_m``, ``candidates`` and
    ``weak_candidates``, ``Segmenter._floor_band`` and the comparisons of ``_edge_pixels``
    (every float scalar float32, as NumPy 2 computes a Python float with a float32 array;
    ``Segmenter._scene_numpy`` is the reference, tested).

    Parameters
    ----------
    z_m : ndarray (H, W) float32, metres, 0 = no measurement; valid : ndarray (H, W) bool
    z_near, z_far : ndarray (H, W) float32, the 3x3 window's nearest measured and farthest depth
    bg_m, certain, extra_thr_m : the background model's arrays (H, W)
    base_m, per_m2, weak_factor : float32, the threshold's terms and the weak candidates' factor
    floor_known : bool; per_z, growth : ndarray (H, W) float32 (``Segmenter._floor_arrays``;
        not read without a floor); offset, remove_m, foot_min_m : float32
    edge_factor, jump_base_m, jump_per_m, jump_per_m2 : float32, the mixed pixels' limit

    Outputs (H, W): ``thr`` float32; ``candidate``, ``evidence``, ``weak``, ``band``, ``edge``
    and ``comp_in`` (the candidates that are not mixed: the components' input) bool.
    """
    h, w = z_m.shape
    for r in range(h):
        for c in range(w):
            z = z_m[r, c]
            ok = valid[r, c]
            b = bg_m[r, c]
            known = b > 0
            ref = b if known else z
            t = max(base_m + per_m2 * ref * ref, extra_thr_m[r, c])
            thr[r, c] = t
            cert = certain[r, c]
            in_front = ok & known & (z < b - t)
            evidence[r, c] = in_front & cert
            cand = (ok & ((not cert) | (not known))) | in_front
            wk = ok & cert & known & (z < b - weak_factor * t) & (z >= b - t)
            bd = False
            if floor_known:
                height = z * per_z[r, c] + offset
                bd = height < remove_m + growth[r, c] * z * z
                on_floor = bd & (height <= foot_min_m)
                wk = ((cand & bd) | wk) & (not on_floor)
                cand = cand & (not bd)
            band[r, c] = bd
            weak[r, c] = wk
            candidate[r, c] = cand
            lim = edge_factor * (jump_base_m + (jump_per_m + jump_per_m2 * z) * z)
            eg = ok & (z - z_near[r, c] > lim) & (z_far[r, c] - z > lim)
            edge[r, c] = eg
            comp_in[r, c] = cand & (not eg)


@numba.njit(cache=True)
def _reflect101(i, n):
    """OpenCV's ``BORDER_REFLECT_101`` index (``gfedcb|abcdefgh|gfedcba``)."""
    if n == 1:
        return 0
    if i < 0:
        return -i
    if i >= n:
        return 2 * n - 2 - i
    return i


@numba.njit(cache=True)
def fill_undecided(mask, valid, edge, floor, fill_ratio, open_weight, rounds):
    """The undecided pixels' vote of :meth:`rangetrack.segmentation.Segmenter._clean`, bit for bit
    its NumPy and OpenCV (``_fill_numpy``, tested): a pixel that is not decided (unmeasured, or
    mixed off the floor band and off the mask) joins ``mask`` when the mask's pixels of its 3x3
    window (``BORDER_REFLECT_101``, as ``cv2.boxFilter``) exceed ``fill_ratio`` times the other
    decided ones plus ``open_weight`` times the undecided ones; ``rounds`` times.

    Parameters
    ----------
    mask, valid, edge, floor : ndarray (h, w) bool; fill_ratio, open_weight : float32; rounds : int

    Returns
    -------
    ndarray (h, w) bool, the mask with the undecided pixels it won
    """
    h, w = mask.shape
    decided = np.empty((h, w), np.bool_)
    other = np.empty((h, w), np.bool_)
    m = mask.copy()
    for r in range(h):
        for c in range(w):
            d = valid[r, c] and not (edge[r, c] and not m[r, c] and not floor[r, c])
            decided[r, c] = d
            other[r, c] = d and not m[r, c]
    for _ in range(rounds):
        out = m.copy()
        for r in range(h):
            for c in range(w):
                if decided[r, c] or m[r, c]:
                    continue
                person = 0
                rest = 0
                open_ = 0
                for dr in range(-1, 2):
                    rr = _reflect101(r + dr, h)
                    for dc in range(-1, 2):
                        cc = _reflect101(c + dc, w)
                        person += m[rr, cc]
                        rest += other[rr, cc]
                        open_ += not decided[rr, cc] and not m[rr, cc]
                votes = np.float32(rest) + open_weight * np.float32(open_)
                if np.float32(person) > fill_ratio * votes:
                    out[r, c] = True
        m = out
    return m
