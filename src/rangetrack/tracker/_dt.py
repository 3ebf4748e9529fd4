"""Nearest-silhouette-pixel labels: OpenCV's labelled chamfer distance transform, in numba.

:func:`nearest_labels_into` gives, bit for bit, the labels of ``cv2.distanceTransformWithLabels(
inside == 0, cv2.DIST_L2, cv2.DIST_MASK_3, labelType=cv2.DIST_LABEL_PIXEL)`` (OpenCV 4.x
``modules/imgproc/src/distransform.cpp``; checked against 5.1.0), fused with the silhouette's
bounding box and the label table.  What OpenCV does, and this module reproduces:

* with labels it always runs ``distanceTransformEx_5x5`` with the 5x5 mask's L2 metrics
  (``getDistanceTransformMask`` case 52), whatever mask size is asked for;
* distances are fixed point, ``cvRound(metric * 2^DIST_SHIFT)``: 65536 for a horizontal or
  vertical step, 91750 (1.4) diagonally, 143976 (2.1969) for a knight's move;
* the zero pixels of the source (the silhouette's pixels here) are labelled 1, 2, ... in
  row-major order and keep label and distance 0; a two-pixel frame around the image, and every
  pixel no zero pixel has reached yet, is at "infinity" with label 0;
* a forward pass (rows down, columns left to right) compares the neighbours (-2,-1), (-2,+1),
  (-1,-2), (-1,-1), (-1,0), (-1,+1), (-1,+2), (0,-1) in this order, starting from infinity;
  a backward pass (rows up, right to left) compares (+2,+1), (+2,-1), (+1,+2), (+1,+1), (+1,0),
  (+1,-1), (+1,-2), (0,+1), starting from the pixel's forward result (OpenCV skips pixels at
  distance <= one step, which no neighbour can improve on); a candidate replaces the running
  best only if strictly nearer, so of equally near ones the first in that order wins.

How it is made fast with the same sequence of comparisons:

* distance, rank and label are packed into one int64 key, ``(d / 2) << KEY_SHIFT | rank <<
  RANK_SHIFT | label``, where rank is a candidate's position in the comparison order (stored
  keys have rank 0, the pixel's own value in the backward pass comes first).  The smallest key
  is then OpenCV's winner: the nearest candidate, the first one of equally near ones.  (All
  three steps are even, so halving distances is exact.  The pixels OpenCV skips in the backward
  pass need no test: their own key wins.)
* the neighbours in the rows above (forward) or below (backward) are final before a row is
  scanned, so their minimum is taken for a whole row at once, a loop the compiler vectorises;
  only the same-row neighbour is left to a sequential scan (two instructions deep per pixel).
"""

from __future__ import annotations

import numba
import numpy as np

#: Fixed-point fractional bits of OpenCV's chamfer distances.
DIST_SHIFT = 16
#: OpenCV's fixed-point steps of the 5x5 L2 mask: horizontal/vertical, diagonal, knight's move.
HV_DIST = int(np.rint(np.float32(1.0) * np.float32(1 << DIST_SHIFT)))  # 65536
DIAG_DIST = int(np.rint(np.float32(1.4) * np.float32(1 << DIST_SHIFT)))  # 91750
LONG_DIST = int(np.rint(np.float32(2.1969) * np.float32(1 << DIST_SHIFT)))  # 143976

#: Bit position of the (halved) distance in a key, and of the candidate's rank.
KEY_SHIFT = 36
RANK_SHIFT = 32
#: Halved distance of "infinity": above every reachable distance of a box with h + w <=
#: MAX_EXTENT (at most (h + w) HV_DIST / 2), and a step more still fits 63 bits.
FAR_HALF = (1 << (63 - KEY_SHIFT)) - (1 << 17)
#: Largest h + w of the transformed box for which the keys are exact.
MAX_EXTENT = 4000
#: Columns a row is padded to a multiple of (the vector loops' width); frame width.
LANES = 4
BORDER = 2

assert MAX_EXTENT * (HV_DIST // 2) + LONG_DIST // 2 < FAR_HALF  # keys exact up to MAX_EXTENT
_FAR_KEY = FAR_HALF << KEY_SHIFT
_NO_RANK = ~(0xF << RANK_SHIFT)


def _candidate(step: int, rank: int) -> int:
    """What a neighbour's stored key gains as the candidate of the given rank."""
    return ((step // 2) << KEY_SHIFT) | (rank << RANK_SHIFT)


# the steps, in OpenCV's order, of the neighbours of the rows above (forward pass) or below
# (backward pass); both sequences read long, long, long, diagonal, straight, diagonal, long
_C1, _C2, _C3, _C4, _C5, _C6, _C7 = (
    _candidate(s, r + 1)
    for r, s in enumerate((LONG_DIST, LONG_DIST, LONG_DIST, DIAG_DIST, HV_DIST, DIAG_DIST, LONG_DIST)))
#: The same-row neighbour: one straight step, compared last (rank 8).
_SIDE = _candidate(HV_DIST, 8)
_STEP = _candidate(HV_DIST, 0)
_U = np.uint64  # unsigned flat indices: no negative-index wraparound, so the loops vectorise


@numba.njit(cache=True)
def _row_any(flat, start, n):
    """Whether ``flat[start:start + n]`` holds a nonzero byte."""
    acc = np.uint8(0)
    for u in range(n):
        acc = max(acc, flat[_U(start + u)])
    return acc != 0


@numba.njit(cache=True)
def bounding_box(inside, margin):
    """The silhouette's bounding box grown by ``margin`` pixels, clipped to the image.

    Parameters
    ----------
    inside : ndarray (h, w) uint8, C-contiguous, nonzero = silhouette
    margin : int, pixels added on every side; negative: the whole image

    Returns
    -------
    v0, v1, u0, u1 : int
        Rows ``v0:v1`` and columns ``u0:u1`` of the box (the whole image if the silhouette is
        empty or ``margin`` is negative).
    found : bool
        Whether the silhouette has a pixel.
    """
    h, w = inside.shape
    flat = inside.ravel()
    r0 = 0
    while r0 < h and not _row_any(flat, r0 * w, w):
        r0 += 1
    if r0 == h:
        return 0, h, 0, w, False
    if margin < 0:
        return 0, h, 0, w, True
    r1 = h - 1
    while not _row_any(flat, r1 * w, w):
        r1 -= 1
    cols = np.zeros(w, np.uint8)
    for v in range(r0, r1 + 1):
        start = v * w
        for u in range(w):
            cols[_U(u)] = max(cols[_U(u)], flat[_U(start + u)])
    c0 = 0
    while cols[c0] == 0:
        c0 += 1
    c1 = w - 1
    while cols[c1] == 0:
        c1 -= 1
    return max(0, r0 - margin), min(h, r1 + margin + 1), max(0, c0 - margin), min(w, c1 + margin + 1), True


# The two row minima are separate (not inlined) functions: the compiler then checks once per
# call that ``best`` does not overlap ``key`` and runs the vector loop.

@numba.njit(cache=True)
def _rows_above(key, row, wp, n, best):
    """``best[j]``: smallest candidate key of padded column j + BORDER of the row starting at
    flat index ``row`` of ``key`` among its neighbours in the two rows above, from infinity."""
    r2 = row - 2 * wp
    r1 = row - wp
    for j in range(n):
        b = min(_FAR_KEY, key[_U(r2 + j + 1)] + _C1)
        b = min(b, key[_U(r2 + j + 3)] + _C2)
        b = min(b, key[_U(r1 + j)] + _C3)
        b = min(b, key[_U(r1 + j + 1)] + _C4)
        b = min(b, key[_U(r1 + j + 2)] + _C5)
        b = min(b, key[_U(r1 + j + 3)] + _C6)
        b = min(b, key[_U(r1 + j + 4)] + _C7)
        best[j] = b


@numba.njit(cache=True)
def _rows_below(key, row, wp, n, best):
    """``best[j]``: smallest of the pixel's own key and its candidates from the two rows below
    (padded column j + BORDER of the row starting at flat index ``row``)."""
    r1 = row + wp
    r2 = row + 2 * wp
    for j in range(n):
        b = min(key[_U(row + j + 2)], key[_U(r2 + j + 3)] + _C1)
        b = min(b, key[_U(r2 + j + 1)] + _C2)
        b = min(b, key[_U(r1 + j + 4)] + _C3)
        b = min(b, key[_U(r1 + j + 3)] + _C4)
        b = min(b, key[_U(r1 + j + 2)] + _C5)
        b = min(b, key[_U(r1 + j + 1)] + _C6)
        b = min(b, key[_U(r1 + j)] + _C7)
        best[j] = b


@numba.njit(cache=True)
def _forward(inside, v0, u0, wc, key, table, best):
    """Forward pass over the box of width ``wc`` at (v0, u0) of ``inside`` (h, w) uint8.

    ``key`` is the flat padded work array ((hc + 2 BORDER) * wp) int64, all infinity on entry;
    the silhouette's pixels get labels 1..n and their (row, column) go to ``table[1:n + 1]``.
    Returns n.
    """
    w = inside.shape[1]
    src = inside.ravel()
    wr = best.shape[0]
    wp = wr + 2 * BORDER
    hc = key.shape[0] // wp - 2 * BORDER
    n = 0
    for i in range(hc):
        row = (i + BORDER) * wp
        _rows_above(key, row, wp, wr, best)
        start = (v0 + i) * w + u0
        out = row + BORDER
        side = _FAR_KEY + _SIDE  # the left neighbour's candidate: the frame's at first
        for j in range(wc):
            if src[_U(start + j)] != 0:
                n += 1
                table[_U(n), 0] = v0 + i
                table[_U(n), 1] = u0 + j
                side = n + _SIDE
            else:
                b = best[_U(j)]
                # the candidate for the next pixel from the winner, computed either way so the
                # choice is a conditional move, not a branch
                from_b = (b & _NO_RANK) + _SIDE
                from_side = side + _STEP
                side = from_b if b < side else from_side
            key[_U(out + j)] = side - _SIDE
    return n


@numba.njit(cache=True)
def _backward(key, v0, u0, wc, labels, best):
    """Backward pass; writes the box's labels into ``labels`` (h, w) int32 at (v0, u0) and
    replicates them to the image's edges (``cv2.BORDER_REPLICATE``)."""
    h, w = labels.shape
    flat = labels.ravel()
    wr = best.shape[0]
    wp = wr + 2 * BORDER
    hc = key.shape[0] // wp - 2 * BORDER
    for i in range(hc - 1, -1, -1):
        row = (i + BORDER) * wp
        _rows_below(key, row, wp, wr, best)
        out = row + BORDER
        side = _FAR_KEY + _SIDE
        for j in range(wc - 1, -1, -1):
            b = best[_U(j)]
            from_b = (b & _NO_RANK) + _SIDE
            from_side = side + _STEP
            side = from_b if b < side else from_side
            key[_U(out + j)] = side - _SIDE
        start = (v0 + i) * w
        for j in range(wc):
            flat[_U(start + u0 + j)] = np.int32(key[_U(out + j)])  # the label: the low 32 bits
        first = flat[_U(start + u0)]
        last = flat[_U(start + u0 + wc - 1)]
        for u in range(u0):
            flat[_U(start + u)] = first
        for u in range(u0 + wc, w):
            flat[_U(start + u)] = last
    for v in range(v0):
        labels[v] = labels[v0]
    for v in range(v0 + hc, h):
        labels[v] = labels[v0 + hc - 1]


@numba.njit(cache=True)
def nearest_labels_into(inside, margin, labels, table):
    """Label of the nearest silhouette pixel of every pixel, and the label table.

    The labels are those of ``cv2.distanceTransformWithLabels(box == 0, cv2.DIST_L2,
    cv2.DIST_MASK_3, labelType=cv2.DIST_LABEL_PIXEL)`` on the silhouette's bounding box grown
    by ``margin`` pixels (:func:`bounding_box`), extended beyond it as ``cv2.BORDER_REPLICATE``
    does.

    Parameters
    ----------
    inside : ndarray (h, w) uint8, C-contiguous, nonzero = silhouette
    margin : int, pixels around the bounding box; negative: the transform of the whole image
        (the box's h + w must be at most MAX_EXTENT)
    labels : ndarray (h, w) int32, C-contiguous, output
        Label of the nearest silhouette pixel (its own inside; 1..n in row-major order); 0
        everywhere when the silhouette is empty.
    table : ndarray (>= n + 1, 2) int32, output
        (row, column) of label k in row k for k = 1..n; row 0 is set to (-1, -1).

    Returns
    -------
    n : int, silhouette pixels
    """
    table[0, 0] = -1
    table[0, 1] = -1
    v0, v1, u0, u1, found = bounding_box(inside, margin)
    if not found:
        labels[:] = 0
        return 0
    hc = v1 - v0
    wc = u1 - u0
    wr = -(-wc // LANES) * LANES
    key = np.full((hc + 2 * BORDER) * (wr + 2 * BORDER), _FAR_KEY, np.int64)
    best = np.empty(wr, np.int64)
    n = _forward(inside, v0, u0, wc, key, table, best)
    _backward(key, v0, u0, wc, labels, best)
    return n


@numba.njit(cache=True)
def distance_labels(src):
    """``cv2.distanceTransformWithLabels(src, cv2.DIST_L2, cv2.DIST_MASK_3,
    labelType=cv2.DIST_LABEL_PIXEL)[1]``: the label of every pixel's nearest zero pixel.

    Parameters
    ----------
    src : ndarray (h, w) uint8, zero = seed; h + w <= MAX_EXTENT

    Returns
    -------
    ndarray (h, w) int32, the seeds numbered from 1 in row-major order (0 everywhere if none)
    """
    h, w = src.shape
    seeds = (src == 0).astype(np.uint8)
    labels = np.empty((h, w), np.int32)
    table = np.empty((h * w + 1, 2), np.int32)
    nearest_labels_into(seeds, -1, labels, table)
    return labels
