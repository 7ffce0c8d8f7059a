"""Numba kernels of marching squares and 2D dual contouring.

Vertex ids
----------
Every bipolar grid edge gets one vertex id. Ids are grouped by grid row
``i``: first the bipolar edges along axis 1 in row ``i`` (between ``(i, j)``
and ``(i, j + 1)``), in increasing ``j``, then the bipolar edges along axis 0
between rows ``i`` and ``i + 1`` (between ``(i, j)`` and ``(i + 1, j)``), in
increasing ``j``. :func:`_count_bipolar` counts both kinds per row; a prefix
sum over rows gives each row's first id, so the row-parallel kernels know
every id without talking to each other, and the result does not depend on
the number of threads.

Segments are stored as a successor map over vertex ids: ``succ[a] = b`` when
a segment runs from vertex ``a`` to vertex ``b``. With consistent orientation
each vertex starts at most one segment and ends at most one, so every write
goes to its own slot. :func:`_join` walks the map into polylines.

Cell corners and edges follow :mod:`volvis_ref.contour.tables`: corners
``c0 = (i, j)``, ``c1 = (i + 1, j)``, ``c2 = (i + 1, j + 1)``,
``c3 = (i, j + 1)``; edges ``e0 = c0-c1``, ``e1 = c1-c2``, ``e2 = c3-c2``
(interpolated from ``c3``), ``e3 = c0-c3``.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from volvis_ref._jit import exact_kernel, kernel, parallel_kernel, prange
from volvis_ref._stencil import lerp

#: Decider codes passed to the kernels (see :func:`_positives_joined`).
ASYMPTOTIC, MIDPOINT, LOW, HIGH = 0, 1, 2, 3
DECIDERS = {"asymptotic": ASYMPTOTIC, "midpoint": MIDPOINT, "low": LOW, "high": HIGH}

#: Grid coordinates along each axis: ``ax0`` (ni,) and ``ax1`` (nj,) float64.
Axes = namedtuple("Axes", ["ax0", "ax1"])
#: First vertex id of the axis-1 and of the axis-0 edges of each row, (ni,) int64 each.
RowIds = namedtuple("RowIds", ["base1", "base0"])
#: The segments of each case: :data:`volvis_ref.contour.tables.SEGMENTS` and ``N_SEGMENTS``.
SegmentTable = namedtuple("SegmentTable", ["segments", "n_segments"])
#: The vertices and the successor map (written by :func:`_ms_cells`).
EdgeGraph = namedtuple("EdgeGraph", ["pos", "succ", "has_pred", "seg_cell"])


@exact_kernel
def _edge_t(f0, f1, level):
    """Interpolation parameter of the crossing ``t = (level - f0) / (f1 -
    f0)`` on an edge, exactly 0 or 1 at an end on the level (marching
    squares and dual contouring, 2D and 3D)."""
    if f0 == level:
        return 0.0
    if f1 == level:
        return 1.0
    return (level - f0) / (f1 - f0)


@exact_kernel
def _lerp_edge(a0, a1, f0, f1, level):
    """Position of the level crossing on an edge from coordinate a0 to a1:
    ``(1 - t) a0 + t a1`` with ``t`` of :func:`_edge_t`, so exactly ``a0``
    when ``f0 == level`` and exactly ``a1`` when ``f1 == level``."""
    return lerp(a0, a1, _edge_t(f0, f1, level))


@exact_kernel
def _positives_joined(f0, f1, f2, f3, level, case, decider):
    """Whether the positive corners of saddle case 5 or 10 are connected.

    ``f0..f3`` are the corner values in corner order. :data:`ASYMPTOTIC`
    compares the bilinear saddle value with the level in the cancellation-free
    form ``(f0 - L)(f2 - L) - (f1 - L)(f3 - L)``, whose sign is that of
    ``saddle - L`` for case 5 and the opposite for case 10; a saddle exactly
    at the level counts as positive (joined). :data:`MIDPOINT` tests the
    mean of the corners ``>= level``. :data:`LOW` never joins, :data:`HIGH`
    always does.
    """
    if decider == ASYMPTOTIC:
        d = (f0 - level) * (f2 - level) - (f1 - level) * (f3 - level)
        if case == 5:
            return d >= 0.0
        return d <= 0.0
    if decider == MIDPOINT:
        return (f0 + f1 + f2 + f3) * 0.25 >= level
    return decider == HIGH


#: ``pair_code`` rows are padded to a multiple of this many bytes, so that
#: :func:`_ms_cells` can pass over eight cells at a time in a uint64 word.
WORD = 8
_ALL_POSITIVE = np.uint64(0x0303030303030303)


@parallel_kernel
def _count_bipolar(f, level, n_axis1, n_axis0, pair_code, n_inf):
    """Signs of vertical point pairs, bipolar edges and infinities per grid row.

    Parameters
    ----------
    f : (ni, nj) float64
    level : float
    n_axis1 : (ni,) int64, written
        Bipolar edges along axis 1 in each row.
    n_axis0 : (ni,) int64, written
        Bipolar edges along axis 0 between row ``i`` and ``i + 1`` (0 in the
        last row).
    pair_code : (ni - 1, w) uint8, written, ``w >= nj`` a multiple of :data:`WORD`
        ``(f[i, j] >= level) | (f[i + 1, j] >= level) << 1``, the columns past
        ``nj - 1`` repeating the last one. Cell ``(i, j)`` crosses the level
        unless ``pair_code[i, j] == pair_code[i, j + 1]`` is 0 or 3.
    n_inf : (ni,) int64, written
        Number of infinite values in each row (the caller rejects them).
    """
    ni, nj = f.shape
    width = pair_code.shape[1]
    for i in prange(ni - 1):
        c0 = 0
        c1 = 0
        c_inf = 0
        prev = f[i, 0] >= level
        for j in range(nj):
            v = f[i, j]
            top = v >= level
            bot = f[i + 1, j] >= level
            pair_code[i, j] = np.uint8(top) | (np.uint8(bot) << 1)
            c0 += top != bot
            c1 += top != prev
            c_inf += (v == np.inf) | (v == -np.inf)
            prev = top
        for j in range(nj, width):
            pair_code[i, j] = pair_code[i, nj - 1]
        n_axis0[i] = c0
        n_axis1[i] = c1
        n_inf[i] = c_inf
    c1 = 0
    c_inf = 0
    prev = f[ni - 1, 0] >= level
    for j in range(nj):
        v = f[ni - 1, j]
        s = v >= level
        c1 += s != prev
        c_inf += (v == np.inf) | (v == -np.inf)
        prev = s
    n_axis1[ni - 1] = c1
    n_axis0[ni - 1] = 0
    n_inf[ni - 1] = c_inf


@parallel_kernel
def _ms_cells(f, level, pair_code, pair_words, axes, valid, use_valid, ids, table, decider,
              graph):
    """Vertices and segments of every cell, rows in parallel.

    Parameters
    ----------
    f : (ni, nj) float64
        Values; NaN marks missing points.
    level : float
    pair_code : (ni - 1, w) uint8
        From :func:`_count_bipolar`.
    pair_words : (ni - 1, w // 8) uint64
        The same bytes viewed as words: eight cells whose nine pair codes are
        all 0 or all 3 are passed over at once, without reading ``f``.
    axes : :data:`Axes`
        Grid coordinates along each axis: ``ax0`` (ni,), ``ax1`` (nj,) float64.
    valid : (ni, nj) bool
        Points that may be used (read only when ``use_valid``).
    use_valid : bool
    ids : :data:`RowIds`
        ``base1``, ``base0`` (ni,) int64: first vertex id of the axis-1 and
        axis-0 edges of each row.
    table : :data:`SegmentTable`
        ``segments`` (16, 2, 2, 2) int8
        (:data:`volvis_ref.contour.tables.SEGMENTS`), ``n_segments`` (16,)
        int8.
    decider : int
        A code of :data:`DECIDERS`.
    graph : :data:`EdgeGraph`, written
        ``pos`` (n_vertices, 2) float64: vertex positions ``[i, j]`` in
        physical coordinates; ``succ`` (n_vertices,) int64: successor of each
        vertex (``-1`` on entry); ``has_pred`` (n_vertices,) uint8: 1 where a
        segment ends at the vertex (0 on entry); ``seg_cell`` (n_vertices,)
        int64: flat id ``i * (nj - 1) + j`` of the cell of the segment
        starting at each vertex (only where ``succ >= 0``).

    Notes
    -----
    Cells touching NaN or an invalid point are skipped; the vertices on their
    edges still get positions (NaN where an end point is NaN) but no
    segments, so a contour reaching such a cell ends there.
    """
    ax0, ax1 = axes.ax0, axes.ax1
    base1, base0 = ids.base1, ids.base0
    segments, n_segments = table.segments, table.n_segments
    pos, succ, has_pred, seg_cell = graph.pos, graph.succ, graph.has_pred, graph.seg_cell
    ni, nj = f.shape
    last_i = ni - 2
    last_j = nj - 2
    n_words = pair_words.shape[1]
    for i in prange(ni - 1):
        c_top = base1[i]
        c_bot = base1[i + 1]
        c_vert = base0[i]
        x0 = ax0[i]
        x1 = ax0[i + 1]
        edge_ids = np.empty(4, dtype=np.int64)
        for k in range(n_words):
            j_start = k * WORD
            if j_start >= nj - 1:
                break
            w = pair_words[i, k]
            if j_start + WORD < nj:
                nxt = pair_code[i, j_start + WORD]
                if (w == 0 and nxt == 0) or (w == _ALL_POSITIVE and nxt == 3):
                    continue  # eight cells of one sign: the counters do not move
            j_end = min(j_start + WORD, nj - 1)
            left = pair_code[i, j_start]
            for j in range(j_start, j_end):
                right = pair_code[i, j + 1]
                if left == right and (left == 0 or left == 3):
                    continue
                sa = (left & 1) != 0
                sb = (left & 2) != 0
                sc = (right & 1) != 0
                sd = (right & 2) != 0
                left = right
                b0 = sa != sb
                b1 = sb != sd
                b2 = sc != sd
                b3 = sa != sc
                fa = f[i, j]
                fb = f[i + 1, j]
                fc = f[i, j + 1]
                fd = f[i + 1, j + 1]
                y0 = ax1[j]
                y1 = ax1[j + 1]
                edge_ids[0] = c_vert
                edge_ids[1] = c_bot
                edge_ids[2] = c_vert + b0
                edge_ids[3] = c_top
                if b0:
                    pos[c_vert, 0] = _lerp_edge(x0, x1, fa, fb, level)
                    pos[c_vert, 1] = y0
                if b3:
                    pos[c_top, 0] = x0
                    pos[c_top, 1] = _lerp_edge(y0, y1, fa, fc, level)
                if b1 and i == last_i:
                    pos[c_bot, 0] = x1
                    pos[c_bot, 1] = _lerp_edge(y0, y1, fb, fd, level)
                if b2 and j == last_j:
                    pos[c_vert + b0, 0] = _lerp_edge(x0, x1, fc, fd, level)
                    pos[c_vert + b0, 1] = y1
                skip = (fa != fa) or (fb != fb) or (fc != fc) or (fd != fd)
                if use_valid and not skip:
                    skip = not (valid[i, j] and valid[i + 1, j] and valid[i + 1, j + 1]
                                and valid[i, j + 1])
                if not skip:
                    case = np.int64(sa) | (np.int64(sb) << 1) | (np.int64(sd) << 2) \
                        | (np.int64(sc) << 3)
                    joined = 0
                    if case == 5 or case == 10:
                        if _positives_joined(fa, fb, fd, fc, level, case, decider):
                            joined = 1
                    cell = i * (nj - 1) + j
                    for s in range(n_segments[case]):
                        a = edge_ids[segments[case, joined, s, 0]]
                        b = edge_ids[segments[case, joined, s, 1]]
                        succ[a] = b
                        has_pred[b] = 1
                        seg_cell[a] = cell
                c_top += b3
                c_bot += b1
                c_vert += b0


@kernel
def _join(pos, succ, has_pred, per_segment):
    """Walk the successor map into maximal polylines.

    With ``per_segment`` false a polyline lists ``pos`` of the vertices it
    walks through (marching squares). With ``per_segment`` true ``pos`` holds
    one point per segment, stored at the segment's first vertex, and a
    polyline lists the points of the segments it walks through (dual
    contouring: one point per cell crossed).

    Open chains (starting at a vertex nothing ends at) come first, in order
    of their first vertex id, then closed loops, each starting at its lowest
    id. Consecutive points that are exactly equal (several edge vertices on
    one grid point whose value equals the level) are written once; a closed
    loop is ended by repeating its first point; a polyline left with fewer
    than two distinct points is dropped.

    Returns
    -------
    points : (m, 2) float64
    offsets : (n_lines + 1,) int64
        Polyline ``k`` is ``points[offsets[k]:offsets[k + 1]]``.
    closed : (n_lines,) bool
    order : (m,) int64
        The vertex id of each point (the first point's id for the closing
        repetition).
    """
    nv = succ.shape[0]
    visited = np.zeros(nv, dtype=np.uint8)
    points = np.empty((2 * nv + 1, 2), dtype=np.float64)
    order = np.empty(2 * nv + 1, dtype=np.int64)
    offsets = np.empty(nv + 1, dtype=np.int64)
    closed = np.empty(nv, dtype=np.bool_)
    n_pts = 0
    n_lines = 0
    offsets[0] = 0
    for phase in range(2):
        for v in range(nv):
            if succ[v] < 0 or visited[v] != 0:
                continue
            if phase == 0 and has_pred[v] != 0:
                continue
            start = n_pts
            u = v
            while True:
                visited[u] = 1
                if not per_segment or succ[u] >= 0:
                    px = pos[u, 0]
                    py = pos[u, 1]
                    if not (n_pts > start and points[n_pts - 1, 0] == px
                            and points[n_pts - 1, 1] == py):
                        points[n_pts, 0] = px
                        points[n_pts, 1] = py
                        order[n_pts] = u
                        n_pts += 1
                u = succ[u]
                if u < 0 or (phase == 1 and u == v):
                    break
            if phase == 1:
                if (n_pts - start > 1 and points[n_pts - 1, 0] == points[start, 0]
                        and points[n_pts - 1, 1] == points[start, 1]):
                    n_pts -= 1
            if n_pts - start < 2:
                n_pts = start
                continue
            if phase == 1:
                points[n_pts, 0] = points[start, 0]
                points[n_pts, 1] = points[start, 1]
                order[n_pts] = order[start]
                n_pts += 1
            closed[n_lines] = phase == 1
            n_lines += 1
            offsets[n_lines] = n_pts
    return points[:n_pts].copy(), offsets[:n_lines + 1].copy(), closed[:n_lines].copy(), \
        order[:n_pts].copy()


@kernel
def _sym2_eig(a, b, d):
    """Eigen-decomposition of the symmetric matrix ``[[a, b], [b, d]]``.

    Returns ``(l1, l2, v1x, v1y)`` with ``l1 >= l2`` and ``(v1x, v1y)`` the
    unit eigenvector of ``l1``; the other one is ``(-v1y, v1x)``.
    """
    half = 0.5 * (a - d)
    disc = np.sqrt(half * half + b * b)
    mean = 0.5 * (a + d)
    l1 = mean + disc
    l2 = mean - disc
    if disc == 0.0:
        return l1, l2, 1.0, 0.0
    # (l1 - d, b) and (b, l1 - a) are both eigenvectors; take the longer one.
    ux = l1 - d
    uy = b
    wx = b
    wy = l1 - a
    if ux * ux + uy * uy >= wx * wx + wy * wy:
        norm = np.sqrt(ux * ux + uy * uy)
        return l1, l2, ux / norm, uy / norm
    norm = np.sqrt(wx * wx + wy * wy)
    return l1, l2, wx / norm, wy / norm


@parallel_kernel
def _dc_points(f, level, ax0, ax1, grad, use_grad, rel_tol, succ, seg_cell, out):
    """The dual-contouring point of the cell of every segment.

    Parameters
    ----------
    f : (ni, nj) float64
    level : float
    ax0 : (ni,) float64, ax1 : (nj,) float64
    grad : (ni, nj, 2) float64
        Gradient at the grid points (read only when ``use_grad``).
    use_grad : bool
    rel_tol : float
        Singular values of the normal matrix below ``rel_tol`` times the
        largest are truncated.
    succ, seg_cell : (n_vertices,) int64
        From :func:`_ms_cells`.
    out : (n_vertices, 2) float64, written where ``succ >= 0``
        Without gradients, the centroid of the cell's edge crossings. With
        them, the point minimising ``sum_k (n_k . (x - p_k))^2`` over the
        crossings ``p_k`` with unit normals ``n_k`` (the gradient
        interpolated linearly along the edge), solved by truncated SVD about
        the centroid and clamped to the cell.
    """
    nj = f.shape[1]
    for v in prange(succ.shape[0]):
        if succ[v] < 0:
            continue
        cell = seg_cell[v]
        i = cell // (nj - 1)
        j = cell - i * (nj - 1)
        x0 = ax0[i]
        x1 = ax0[i + 1]
        y0 = ax1[j]
        y1 = ax1[j + 1]
        # corners in corner order and the four edges (from, to) in that order
        cf = (f[i, j], f[i + 1, j], f[i + 1, j + 1], f[i, j + 1])
        cx = (x0, x1, x1, x0)
        cy = (y0, y0, y1, y1)
        ci = (i, i + 1, i + 1, i)
        cj = (j, j, j + 1, j + 1)
        px = np.zeros(4)
        py = np.zeros(4)
        nx = np.zeros(4)
        ny = np.zeros(4)
        m = 0
        for e in range(4):
            # interpolate from the lower-index end, as the vertices are
            if e == 0 or e == 3:
                p, q = 0, (1 if e == 0 else 3)
            elif e == 1:
                p, q = 1, 2
            else:
                p, q = 3, 2
            if (cf[p] >= level) == (cf[q] >= level):
                continue
            px[m] = _lerp_edge(cx[p], cx[q], cf[p], cf[q], level)
            py[m] = _lerp_edge(cy[p], cy[q], cf[p], cf[q], level)
            if use_grad:
                t = _edge_t(cf[p], cf[q], level)
                gx = (1.0 - t) * grad[ci[p], cj[p], 0] + t * grad[ci[q], cj[q], 0]
                gy = (1.0 - t) * grad[ci[p], cj[p], 1] + t * grad[ci[q], cj[q], 1]
                g = np.sqrt(gx * gx + gy * gy)
                if g > 0.0:
                    nx[m] = gx / g
                    ny[m] = gy / g
            m += 1
        mx = 0.0
        my = 0.0
        for k in range(m):
            mx += px[k]
            my += py[k]
        mx /= m
        my /= m
        if use_grad:
            a = 0.0
            b = 0.0
            d = 0.0
            rx = 0.0
            ry = 0.0
            for k in range(m):
                a += nx[k] * nx[k]
                b += nx[k] * ny[k]
                d += ny[k] * ny[k]
                dist = nx[k] * (px[k] - mx) + ny[k] * (py[k] - my)
                rx += nx[k] * dist
                ry += ny[k] * dist
            l1, l2, ux, uy = _sym2_eig(a, b, d)
            if l1 > 0.0:
                cut = rel_tol * rel_tol * l1
                s1 = (ux * rx + uy * ry) / l1
                mx += s1 * ux
                my += s1 * uy
                if l2 > cut:
                    s2 = (-uy * rx + ux * ry) / l2
                    mx += -s2 * uy
                    my += s2 * ux
            mx = min(max(mx, x0), x1)
            my = min(max(my, y0), y1)
        out[v, 0] = mx
        out[v, 1] = my

