"""Numba kernels of the bounded nearest-neighbour grid and of ICP's fused passes.

The grid (built by :func:`_build_grid`, wrapped by
:class:`volvis_ref.registration.neighbors._RadiusGrid`) is a dense uniform
grid of cubic cells of side ``h`` over the bounding box of the indexed points,
whose origin is the box's minimum corner. Point ``j`` lies in cell
``floor((p_j - origin) / h)`` (clamped into the grid); the points are stored
sorted by cell, a cell's points in increasing index order, and
``start[c]:start[c + 1]`` are the slots of cell ``c = (ix * ny + iy) * nz + iz``.

Conventions shared by every query (see :func:`_nearest_in_block`):

* the answer is the exact nearest indexed point among those with squared
  distance ``d2 < bound ** 2`` (strictly, as ``scipy.spatial.cKDTree`` with
  ``distance_upper_bound``); the query searches the cells within ``w``
  cells of its own, which requires ``w h > bound`` (with a margin);
* ties (equal squared distances) go to the smallest index;
* squared distances are computed with the package's fast-math flags (fused
  multiply-adds), so they may differ from the k-d tree's in the last bit: a
  point within rounding of the bound, or two points within rounding of a tie,
  may be decided differently than by the tree;
* results do not depend on the number of threads: every query is independent,
  and sums are accumulated per fixed block of points and added in block order.

Between ICP iterations each source point keeps its previous match and how
much farther every other target point was (:func:`_correspond`): a point that
has moved by less than half that margin keeps its match without a search,
and a point known to be far from the target is not searched at all; both
shortcuts are exact.

Cell boxes are widened by ``slack`` (a tiny length, far above the rounding
error of ``(p - origin) / h``) before they are used to prune, so a point
placed in a neighbouring cell by rounding is never missed.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from volvis_ref._jit import inline_kernel, kernel, parallel_kernel, prange


class Grid(NamedTuple):
    """The grid as the kernels take it (built by :func:`_build_grid`)."""

    #: (m, 3) float64: the indexed points sorted by cell (``points[order]``).
    sorted_points: np.ndarray
    #: (m,) int64: the index of the point in each slot.
    order: np.ndarray
    #: (ncell + 1,) int64: cell ``c``'s points are the slots ``start[c]:start[c + 1]``.
    start: np.ndarray
    #: (3,) float64: the grid's minimum corner.
    origin: np.ndarray
    #: The cell side.
    h: float
    #: Cells searched on each side of a query's own cell (``w h > bound``).
    w: int
    #: (3,) int64: cells along each axis.
    dims: np.ndarray
    #: (3,) float64: the minimum corner of the indexed points' bounding box...
    lo_box: np.ndarray
    #: ... and its maximum corner.
    hi_box: np.ndarray
    #: Widening of the cell boxes, above any rounding error.
    slack: float


class MatchState(NamedTuple):
    """What each ICP source point keeps between passes (see :func:`_correspond`)."""

    #: (n, 3) float64: its previous moved position.
    moved: np.ndarray
    #: (n,) float64: a lower bound on its previous distance to the target.
    far: np.ndarray
    #: (n,) int64: the grid slot of its previous nearest point (-1 for none).
    hint: np.ndarray
    #: (n,) float64: how much farther every other target point was.
    margin: np.ndarray


#: Points per block of the ICP passes (a block's sums are accumulated serially).
BLOCK = 512

#: The fit whose sums :func:`_fit_pass` accumulates.
POINT_TO_POINT = 0
POINT_TO_PLANE = 1


class Fit(NamedTuple):
    """What :func:`_fit_pass` needs beside the grid."""

    #: :data:`POINT_TO_POINT` or :data:`POINT_TO_PLANE`.
    kind: int
    #: (m, 3) float64: the target normals in the grid's slot order (point-to-plane).
    normals: np.ndarray
    #: (3,) float64: a fixed point near the clouds, against cancellation (point-to-point).
    centre: np.ndarray


# Where each sum of a block sits in the output of :func:`_fit_pass`.
# Point-to-plane (rows a = (p x n, n), right-hand sides b = (q - p) . n):
#: The 21 upper-triangle entries of ``A^T A``, row by row, from here.
PLANE_ATA = 0
#: The 6 entries of ``A^T b``, from here.
PLANE_ATB = 21
#: The number of pairs.
PLANE_COUNT = 27
#: The sum of their squared distances.
PLANE_D2 = 28
NSUMS_PLANE = 29

# Point-to-point (p, q: the moved source point and its target, relative to the centre):
#: The 3 entries of the sum of ``p``, from here.
POINT_P = 0
#: The 3 entries of the sum of ``q``, from here.
POINT_Q = 3
#: The 9 entries of the sum of ``p q^T``, row by row, from here.
POINT_PQ = 6
#: The sum of ``|p|^2``.
POINT_PP = 15
#: The sum of ``|q|^2``.
POINT_QQ = 16
#: The number of pairs.
POINT_COUNT = 17
#: The sum of their squared distances.
POINT_D2 = 18
NSUMS_POINT = 19


@kernel
def _bounds(points):
    """Per-axis minimum and maximum of ``(m, 3)`` ``points``; the largest ``|coordinate|``."""
    lo = points[0].copy()
    hi = points[0].copy()
    for i in range(1, points.shape[0]):
        for d in range(3):
            v = points[i, d]
            if v < lo[d]:
                lo[d] = v
            if v > hi[d]:
                hi[d] = v
    big = 0.0
    for d in range(3):
        big = max(big, abs(lo[d]), abs(hi[d]))
    return lo, hi, big


@kernel
def _build_grid(points, origin, inv_h, dims):
    """Sort ``points`` into the cells of a grid (a stable counting sort).

    Parameters
    ----------
    points : (m, 3) float64
    origin : (3,) float64
        Minimum corner of the grid.
    inv_h : float
        ``1 / h``, the inverse cell side.
    dims : (3,) int64
        Cells along each axis (``>= 1``).

    Returns
    -------
    start : (nx * ny * nz + 1,) int64
        Cell ``c``'s points are the slots ``start[c]:start[c + 1]``.
    order : (m,) int64
        Index of the point in each slot (increasing within a cell).
    sorted_points : (m, 3) float64
        ``points[order]``.
    """
    m = points.shape[0]
    nx, ny, nz = dims[0], dims[1], dims[2]
    ncell = nx * ny * nz
    cell = np.empty(m, dtype=np.int64)
    start = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(m):
        cx = int(math.floor((points[i, 0] - origin[0]) * inv_h))
        cy = int(math.floor((points[i, 1] - origin[1]) * inv_h))
        cz = int(math.floor((points[i, 2] - origin[2]) * inv_h))
        cx = min(max(cx, 0), nx - 1)
        cy = min(max(cy, 0), ny - 1)
        cz = min(max(cz, 0), nz - 1)
        c = (cx * ny + cy) * nz + cz
        cell[i] = c
        start[c + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    fill = start[:ncell].copy()
    order = np.empty(m, dtype=np.int64)
    sorted_points = np.empty((m, 3))
    for i in range(m):
        s = fill[cell[i]]
        fill[cell[i]] = s + 1
        order[s] = i
        sorted_points[s, 0] = points[i, 0]
        sorted_points[s, 1] = points[i, 1]
        sorted_points[s, 2] = points[i, 2]
    return start, order, sorted_points


@kernel
def _axis_gap(x, lo, hi):
    """Distance from ``x`` to the interval ``[lo, hi]`` (0 inside)."""
    if x < lo:
        return lo - x
    if x > hi:
        return x - hi
    return 0.0


@inline_kernel
def _add_cell_gap2(g2, x, lo, h, slack):
    """``g2`` plus the squared distance from ``x`` to ``[lo - slack, lo + h + slack]``.

    One axis of the distance from a query to a cell's widened box.
    """
    g = _axis_gap(x, lo - slack, lo + h + slack)
    return g2 + g * g


@kernel
def _scan_cell(x, y, z, c, gp, order, start, best2, bj, bs, second2):
    """Update the running best ``(best2, bj, bs)`` (squared distance, index, slot) with cell ``c``.

    Ties go to the smaller index. ``second2`` is kept the smallest squared
    distance of the other points seen (slot ``bs`` itself is skipped).
    """
    for s in range(start[c], start[c + 1]):
        if s == bs:
            continue
        dx = gp[s, 0] - x
        dy = gp[s, 1] - y
        dz = gp[s, 2] - z
        d2 = dx * dx + dy * dy + dz * dz
        if d2 <= best2 and (d2 < best2 or order[s] < bj):
            if bs >= 0:
                second2 = min(second2, best2)
            best2 = d2
            bj = order[s]
            bs = s
        else:
            second2 = min(second2, d2)
    return best2, bj, bs, second2


@kernel
def _nearest_in_block(x, y, z, grid, hint):
    """The nearest indexed point of ``(x, y, z)`` among the cells around its own.

    The block searched is the ``(2w + 1) ** 3`` cells centred on the query's
    cell. Every indexed point outside it is at least ``lb`` away, ``lb`` being
    the distance from the query to the block's boundary (``>= w h - slack``),
    or to the indexed points' bounding box ``[lo_box, hi_box]`` when the query
    is more than ``w + 1`` cells outside the grid. The search scans the query's
    own cell first, starting from ``best2 = lb ** 2`` (or the squared distance
    to the point in slot ``hint``, when ``hint >= 0`` and that is smaller: a
    guess such as the previous iteration's match), then the other cells of
    the block that meet the ball of radius ``sqrt(best2)`` (widened by
    ``slack``) and whose (widened) box is not farther than the running best,
    shell by shell (the cells at Chebyshev distance 1, 2, ... from the
    query's own), stopping once the best is strictly nearer than the faces of
    the shells scanned: with cells much smaller than ``bound`` a query scans
    the few cells around its nearest point, not the whole block.
    The guess changes how much is searched, never the result.

    Parameters
    ----------
    x, y, z : float
        The query.
    grid : Grid
    hint : int
        A slot to try first, or -1.

    Returns
    -------
    slot : int
        Slot (row of ``grid.sorted_points``) of the nearest point when one is at squared
        distance ``<= lb ** 2``, else -1; its index is ``order[slot]``.
    best2 : float
        Its squared distance; otherwise ``lb ** 2``. Either way ``sqrt(best2)``
        is a lower bound on the distance to every indexed point, exact when
        ``slot >= 0``; any point closer than ``w h - slack`` is found.
    sep2 : float
        When ``slot >= 0``, a lower bound on the squared distance to every
        other indexed point: the least of the other points scanned, of the
        boxes of the cells pruned, of the faces of the range of cells searched
        and of ``lb ** 2`` (slightly reduced against rounding). It certifies
        that the match stays the nearest point while the query moves by less
        than half of ``sqrt(sep2) - sqrt(best2)``.
    """
    gp, order, start, origin, h, w, dims, lo_box, hi_box, slack = grid
    m = order.shape[0]
    nx, ny, nz = dims[0], dims[1], dims[2]
    inv_h = 1.0 / h
    fx = (x - origin[0]) * inv_h
    fy = (y - origin[1]) * inv_h
    fz = (z - origin[2]) * inv_h
    e = w + 1.0
    if not (-e <= fx <= nx + e and -e <= fy <= ny + e and -e <= fz <= nz + e):
        gx = max(_axis_gap(x, lo_box[0], hi_box[0]) - slack, 0.0)
        gy = max(_axis_gap(y, lo_box[1], hi_box[1]) - slack, 0.0)
        gz = max(_axis_gap(z, lo_box[2], hi_box[2]) - slack, 0.0)
        return -1, gx * gx + gy * gy + gz * gz, 0.0
    cx = int(math.floor(fx))
    cy = int(math.floor(fy))
    cz = int(math.floor(fz))
    lb = min(x - (origin[0] + (cx - w) * h), (origin[0] + (cx + w + 1) * h) - x,
             y - (origin[1] + (cy - w) * h), (origin[1] + (cy + w + 1) * h) - y,
             z - (origin[2] + (cz - w) * h), (origin[2] + (cz + w + 1) * h) - z) - slack
    lb = max(lb, 0.0)
    best2 = lb * lb
    bj = m
    bs = -1
    if hint >= 0:
        dx = gp[hint, 0] - x
        dy = gp[hint, 1] - y
        dz = gp[hint, 2] - z
        d2 = dx * dx + dy * dy + dz * dz
        if d2 <= best2:
            best2 = d2
            bj = order[hint]
            bs = hint
    second2 = lb * lb
    own = -1
    if 0 <= cx < nx and 0 <= cy < ny and 0 <= cz < nz:
        own = (cx * ny + cy) * nz + cz
        best2, bj, bs, second2 = _scan_cell(x, y, z, own, gp, order, start, best2, bj, bs,
                                            second2)
    # the other cells that meet the ball of the running best (within the block)
    r = math.sqrt(best2) + slack
    x0r = int(math.floor((x - r - origin[0]) * inv_h))
    x1r = int(math.floor((x + r - origin[0]) * inv_h))
    y0r = int(math.floor((y - r - origin[1]) * inv_h))
    y1r = int(math.floor((y + r - origin[1]) * inv_h))
    z0r = int(math.floor((z - r - origin[2]) * inv_h))
    z1r = int(math.floor((z + r - origin[2]) * inv_h))
    x0, x1 = max(cx - w, x0r, 0), min(cx + w, x1r, nx - 1)
    y0, y1 = max(cy - w, y0r, 0), min(cy + w, y1r, ny - 1)
    z0, z1 = max(cz - w, z0r, 0), min(cz + w, z1r, nz - 1)
    # points in the block but outside that range are beyond a face the ball cut
    face = np.inf
    if x0r > cx - w and x0r > 0:
        face = min(face, x - (origin[0] + x0 * h))
    if x1r < cx + w and x1r < nx - 1:
        face = min(face, (origin[0] + (x1 + 1) * h) - x)
    if y0r > cy - w and y0r > 0:
        face = min(face, y - (origin[1] + y0 * h))
    if y1r < cy + w and y1r < ny - 1:
        face = min(face, (origin[1] + (y1 + 1) * h) - y)
    if z0r > cz - w and z0r > 0:
        face = min(face, z - (origin[2] + z0 * h))
    if z1r < cz + w and z1r < nz - 1:
        face = min(face, (origin[2] + (z1 + 1) * h) - z)
    face = max(face - slack, 0.0)
    second2 = min(second2, face * face)
    # shells of cells at Chebyshev distance 1, 2, ... from the query's own, nearest first:
    # once the best found is nearer than the faces of the shells scanned, no other point
    # can beat or tie it
    smax = max(cx - x0, x1 - cx, cy - y0, y1 - cy, cz - z0, z1 - cz)
    for sh in range(1, smax + 1):
        reach = min(x - (origin[0] + (cx - sh + 1) * h), (origin[0] + (cx + sh) * h) - x,
                    y - (origin[1] + (cy - sh + 1) * h), (origin[1] + (cy + sh) * h) - y,
                    z - (origin[2] + (cz - sh + 1) * h), (origin[2] + (cz + sh) * h) - z) - slack
        if reach > 0.0 and best2 < reach * reach:
            second2 = min(second2, reach * reach)
            break
        for ix in range(max(x0, cx - sh), min(x1, cx + sh) + 1):
            gx2 = _add_cell_gap2(0.0, x, origin[0] + ix * h, h, slack)
            if gx2 > best2 * (1.0 + 1e-12):
                second2 = min(second2, gx2)
                continue
            edge_x = ix == cx - sh or ix == cx + sh
            for iy in range(max(y0, cy - sh), min(y1, cy + sh) + 1):
                gxy2 = _add_cell_gap2(gx2, y, origin[1] + iy * h, h, slack)
                if gxy2 > best2 * (1.0 + 1e-12):
                    second2 = min(second2, gxy2)
                    continue
                if edge_x or iy == cy - sh or iy == cy + sh:
                    z_lo, z_hi, z_step = max(z0, cz - sh), min(z1, cz + sh), 1
                else:  # inside the shell's x-y outline: only its two z faces
                    z_lo, z_hi, z_step = cz - sh, cz + sh, 2 * sh
                for iz in range(z_lo, z_hi + 1, z_step):
                    if iz < z0 or iz > z1:
                        continue
                    g2 = _add_cell_gap2(gxy2, z, origin[2] + iz * h, h, slack)
                    if g2 > best2 * (1.0 + 1e-12):
                        second2 = min(second2, g2)
                        continue
                    c = (ix * ny + iy) * nz + iz
                    best2, bj, bs, second2 = _scan_cell(x, y, z, c, gp, order, start, best2,
                                                        bj, bs, second2)
    return bs, best2, second2 * (1.0 - 1e-12)


@kernel
def _distance_and_index(found, d2, slot, order):
    """``(sqrt(d2), order[slot])`` for a match found, ``(inf, m)`` otherwise."""
    if found:
        return math.sqrt(d2), order[slot]
    return np.inf, order.shape[0]


@parallel_kernel
def _grid_query(queries, grid, bound2):
    """Nearest indexed point of every query with squared distance ``< bound2``.

    Returns
    -------
    dist : (q,) float64
        Distance, ``inf`` when there is none.
    idx : (q,) int64
        Index, ``m`` when there is none.
    """
    nq = queries.shape[0]
    order = grid.order
    dist = np.empty(nq)
    idx = np.empty(nq, dtype=np.int64)
    for i in prange(nq):
        s, d2, _ = _nearest_in_block(queries[i, 0], queries[i, 1], queries[i, 2], grid, -1)
        dist[i], idx[i] = _distance_and_index(s >= 0 and d2 < bound2, d2, s, order)
    return dist, idx


@kernel
def _correspond(src, i, rot, tr, grid, bound, moved, far, hint, margin, use_far):
    """Move source point ``i`` by ``(rot, tr)`` and find its nearest target point.

    The state of point ``i`` between calls, the four arrays of a
    :class:`MatchState` (``use_far=False`` on the first call, which only
    writes it):

    ``moved[i]``
        its previous position;
    ``far[i]``
        a lower bound on its previous distance to the target (0 when it had a
        match within ``bound``); reduced by the distance moved it stays a valid
        bound, and while that exceeds ``bound`` the point is not searched;
    ``hint[i]``
        the grid slot of its previous nearest point (-1 for none);
    ``margin[i]``
        how much farther than that point every other one was, less twice the
        distance moved since (see ``sep2`` of :func:`_nearest_in_block`); while
        it stays positive, the point in ``hint[i]`` is still the nearest (by
        the triangle inequality, strictly) and the search is not needed.

    Returns
    -------
    x, y, z : float
        The moved point.
    slot : int
        Slot of its nearest target point, -1 when it is not known (farther
        than ``bound`` or beyond the block searched).
    d2 : float
        The squared distance to it.
    found : bool
        ``slot >= 0`` and ``d2 < bound ** 2``.
    """
    # the state's arrays come apart and the grid's fields are read in place: both tuples
    # unpacked here, once per point, cost the ICP rows 1.1 % more instructions
    px, py, pz = src[i, 0], src[i, 1], src[i, 2]
    x = rot[0, 0] * px + rot[0, 1] * py + rot[0, 2] * pz + tr[0]
    y = rot[1, 0] * px + rot[1, 1] * py + rot[1, 2] * pz + tr[1]
    z = rot[2, 0] * px + rot[2, 1] * py + rot[2, 2] * pz + tr[2]
    bound2 = bound * bound
    if use_far:
        dx = x - moved[i, 0]
        dy = y - moved[i, 1]
        dz = z - moved[i, 2]
        step = math.sqrt(dx * dx + dy * dy + dz * dz)
        moved[i, 0] = x
        moved[i, 1] = y
        moved[i, 2] = z
        lb = far[i] - step
        if lb > bound:
            far[i] = lb
            return x, y, z, -1, np.inf, False
        s = hint[i]
        left = margin[i] - 2.0 * step
        if s >= 0 and left > 0.0:
            margin[i] = left
            dx = grid.sorted_points[s, 0] - x
            dy = grid.sorted_points[s, 1] - y
            dz = grid.sorted_points[s, 2] - z
            d2 = dx * dx + dy * dy + dz * dz
            found = d2 < bound2
            far[i] = 0.0 if found else math.sqrt(d2)
            return x, y, z, s, d2, found
    else:
        moved[i, 0] = x
        moved[i, 1] = y
        moved[i, 2] = z
    s, d2, sep2 = _nearest_in_block(x, y, z, grid, hint[i])
    hint[i] = s
    margin[i] = math.sqrt(sep2) - math.sqrt(d2) - 4.0 * grid.slack if s >= 0 else -1.0
    found = s >= 0 and d2 < bound2
    far[i] = 0.0 if found else math.sqrt(d2)
    return x, y, z, s, d2, found


@parallel_kernel
def _query_pass(src, rot, tr, grid, bound, state, use_far):
    """Move the source by ``(rot, tr)`` and find each point's target within ``bound``.

    ``state`` (a :class:`MatchState`) carries each point's state between
    calls (see :func:`_correspond`; ``use_far=False`` on the first call, and
    ``hint`` filled with -1 before it). The result is exactly that of
    searching every point.

    Returns
    -------
    dist : (n,) float64
        Distance to the nearest target point with distance ``< bound``, else ``inf``.
    idx : (n,) int64
        Its index, else ``m``.
    """
    moved, far, hint, margin = state
    n = src.shape[0]
    order = grid.order
    # np.empty, filled in the one parallel loop (np.full would be a parallel loop of its own)
    dist = np.empty(n)
    idx = np.empty(n, dtype=np.int64)
    for i in prange(n):
        _, _, _, s, d2, found = _correspond(src, i, rot, tr, grid, bound, moved, far, hint,
                                            margin, use_far)
        dist[i], idx[i] = _distance_and_index(found, d2, s, order)
    return dist, idx


@parallel_kernel
def _fit_pass(src, rot, tr, grid, bound, state, use_far, fit, perm):
    """:func:`_query_pass` fused with the sums of one ICP step's fit.

    For every pair ``(p_i, q_j)`` found (``p_i`` the moved source point,
    ``q_j`` its nearest target point within ``bound``), adds, by ``fit.kind``:

    :data:`POINT_TO_PLANE`
        with ``n_j`` the target normal (``fit.normals``, in the grid's slot
        order as ``grid.sorted_points``), the row ``a = (p_i x n_j, n_j)`` and
        right-hand side ``b = (q_j - p_i) · n_j`` to ``A^T A`` and ``A^T b``
        (the point-to-plane normal equations);
    :data:`POINT_TO_POINT`
        with ``p = p_i - c`` and ``q = q_j - c`` (``c = fit.centre``, a fixed
        point near the clouds, against cancellation), ``p``, ``q``, ``p q^T``,
        ``|p|^2`` and ``|q|^2`` (the sums of the Kabsch fit);

    and, for both, 1 and ``d2``. The ``PLANE_*`` and ``POINT_*`` constants
    say where each sum sits.

    ``perm`` lists the blocks of :data:`BLOCK` points in the order they are
    handed to the threads (interleaved, to balance the load); each block's
    sums are accumulated serially in point order, so the caller's ordered sum
    over blocks does not depend on the number of threads.

    Returns
    -------
    partial : (nblocks, NSUMS_PLANE) or (nblocks, NSUMS_POINT) float64
        Per block, the sums.
    """
    moved, far, hint, margin = state
    gp = grid.sorted_points
    plane = fit.kind == POINT_TO_PLANE
    normals = fit.normals
    cx, cy, cz = fit.centre[0], fit.centre[1], fit.centre[2]
    n = src.shape[0]
    nblocks = perm.shape[0]
    nsums = NSUMS_PLANE if plane else NSUMS_POINT
    partial = np.empty((nblocks, nsums))  # every entry is written below
    for k in prange(nblocks):
        b = perm[k]
        acc = np.zeros(nsums)
        a = np.empty(6)
        for i in range(b * BLOCK, min(n, (b + 1) * BLOCK)):
            x, y, z, s, d2, found = _correspond(src, i, rot, tr, grid, bound, moved, far,
                                                hint, margin, use_far)
            if not found:
                continue
            if plane:
                nx, ny, nz = normals[s, 0], normals[s, 1], normals[s, 2]
                a[0] = y * nz - z * ny
                a[1] = z * nx - x * nz
                a[2] = x * ny - y * nx
                a[3] = nx
                a[4] = ny
                a[5] = nz
                r = (gp[s, 0] - x) * nx + (gp[s, 1] - y) * ny + (gp[s, 2] - z) * nz
                e = PLANE_ATA
                for u in range(6):
                    for v in range(u, 6):
                        acc[e] += a[u] * a[v]
                        e += 1
                for u in range(6):
                    acc[PLANE_ATB + u] += a[u] * r
                acc[PLANE_COUNT] += 1.0
                acc[PLANE_D2] += d2
            else:
                # scalars, not a[:6]: through the array, point-to-point ICP took 1.1 % more
                # instructions
                px, py, pz = x - cx, y - cy, z - cz
                qx, qy, qz = gp[s, 0] - cx, gp[s, 1] - cy, gp[s, 2] - cz
                acc[POINT_P] += px
                acc[POINT_P + 1] += py
                acc[POINT_P + 2] += pz
                acc[POINT_Q] += qx
                acc[POINT_Q + 1] += qy
                acc[POINT_Q + 2] += qz
                acc[POINT_PQ] += px * qx
                acc[POINT_PQ + 1] += px * qy
                acc[POINT_PQ + 2] += px * qz
                acc[POINT_PQ + 3] += py * qx
                acc[POINT_PQ + 4] += py * qy
                acc[POINT_PQ + 5] += py * qz
                acc[POINT_PQ + 6] += pz * qx
                acc[POINT_PQ + 7] += pz * qy
                acc[POINT_PQ + 8] += pz * qz
                acc[POINT_PP] += px * px + py * py + pz * pz
                acc[POINT_QQ] += qx * qx + qy * qy + qz * qz
                acc[POINT_COUNT] += 1.0
                acc[POINT_D2] += d2
        for e in range(nsums):
            partial[b, e] = acc[e]
    return partial
