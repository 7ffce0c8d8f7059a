"""Kernels of 3D dual contouring and surface nets.

The pipeline (driven by :mod:`volvis_ref.contour.dual_contouring`):

0. :func:`_codes` classifies every sample (positive, negative, unusable).
1. :func:`_count` counts, per grid row ``(i, j)``, the bipolar edges whose
   lower end is on the row and the sign-changing cells of the row.
2. :func:`_edges` writes every bipolar edge once, in C order of its lower end
   and then by axis: a sorted ``key`` ``((i nj + j) nk + k) 3 + axis``, the
   crossing point (physical) and the gradient there (interpolated from
   ``grad`` or from central differences of the samples).
3. :func:`_cell_vertices` gives every sign-changing cell its vertex: the
   minimiser of the quadratic error function of its crossings (truncated
   eigen-decomposition of the 3 x 3 normal matrix about the mass point,
   clamped to the cell) or the mass point itself (surface nets).
4. :func:`_quads` joins, for every bipolar edge, the vertices of the four
   cells around it into one quad; :func:`_triangulate` splits the quads.

A sample is positive when its value is ``>= level``; unusable samples (NaN,
masked out) belong to no bipolar edge and to no cell. Cells and edges are
found again by binary search within their row of the sorted key arrays, so
beyond the one-byte codes no array of the grid's size is allocated, and rows
without crossings are skipped.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from volvis_ref._jit import kernel, parallel_kernel, prange
from volvis_ref._stencil import lerp
from volvis_ref.contour._ms_kernels import _edge_t
from volvis_ref.contour.mc_tables import EDGE_ORIGIN

#: Edge ``e`` of a cell: axis ``e // 4``; its lower end is the corner whose
#: other two offsets (in increasing axis order) are ``((e % 4) // 2, e % 2)``
#: (the edge numbering of marching cubes, :data:`mc_tables.EDGE_ORIGIN
#: <volvis_ref.contour.mc_tables.EDGE_ORIGIN>`).
EDGE_LOWER = EDGE_ORIGIN

#: Sample codes: positive (``>= level``) 1, negative 0, unusable (NaN or
#: masked out) 16; a cell is usable when its eight codes sum to less than 16
#: and changes sign when that sum is in (0, 8); an edge is bipolar when its
#: two codes sum to 1.
POSITIVE = 1
NEGATIVE = 0
BAD = 16

#: Gradient modes of :func:`_edges`: central differences of the samples, a
#: given gradient at the grid points, none (zeros, filled in by the caller).
GRAD_CENTRAL, GRAD_GIVEN, GRAD_NONE = 0, 1, 2

#: The bipolar edges: per grid row ``(i, j)`` their number ``n_edges`` and
#: the first of their rows ``start`` ((ni, nj) int64 each, from :func:`_count`
#: and its exclusive prefix sum), and per edge its ``keys`` (m,) int64,
#: crossing ``points`` and ``gradients`` (m, 3) float64 (written by
#: :func:`_edges`).
Crossings = namedtuple("Crossings", ["n_edges", "start", "keys", "points", "gradients"])
#: The sign-changing cells: per grid row their number ``n_cells`` (from
#: :func:`_count`) and their first output row ``start`` ((ni, nj) int64 each).
Cells = namedtuple("Cells", ["n_cells", "start"])


@parallel_kernel
def _codes(f, level, valid, use_valid, code, n_inf):
    """Sample codes (see :data:`BAD`) and the number of infinite samples per slab.

    Parameters
    ----------
    f : (ni, nj, nk) float64
    level : float
    valid : (ni, nj, nk) bool
        Read when ``use_valid``: False marks a sample as unusable.
    use_valid : bool
    code : (ni, nj, nk) uint8, written
    n_inf : (ni,) int64, written
    """
    ni, nj, nk = f.shape
    for i in prange(ni):
        bad = 0
        for j in range(nj):
            for k in range(nk):
                v = f[i, j, k]
                if v != v:
                    code[i, j, k] = BAD
                elif use_valid and not valid[i, j, k]:
                    code[i, j, k] = BAD
                else:
                    if v == np.inf or v == -np.inf:
                        bad += 1
                    code[i, j, k] = POSITIVE if v >= level else NEGATIVE
        n_inf[i] = bad


@parallel_kernel
def _count(code, n_edges, n_cells):
    """Per row ``(i, j)``: bipolar edges with lower end on it, sign-changing cells.

    Parameters
    ----------
    code : (ni, nj, nk) uint8
        From :func:`_codes`.
    n_edges : (ni, nj) int64, written
        Edges from ``(i, j, k)`` to ``(i + 1, j, k)``, ``(i, j + 1, k)`` and
        ``(i, j, k + 1)`` whose codes sum to 1.
    n_cells : (ni, nj) int64, written
        Cells ``(i, j, k)`` whose corner codes sum to 1..7 (0 on the last
        rows, which start no cell).
    """
    ni, nj, nk = code.shape
    for ii in prange(ni):
        i = np.int64(ii)
        for j in range(nj):
            ne = 0
            for k in range(nk - 1):
                ne += np.int64(code[i, j, k] + code[i, j, k + 1] == 1)
            if j + 1 < nj:
                for k in range(nk):
                    ne += np.int64(code[i, j, k] + code[i, j + 1, k] == 1)
            if i + 1 < ni:
                for k in range(nk):
                    ne += np.int64(code[i, j, k] + code[i + 1, j, k] == 1)
            n_edges[i, j] = ne
            nc = 0
            if i + 1 < ni and j + 1 < nj:
                prev = (np.int64(code[i, j, 0]) + code[i + 1, j, 0] + code[i, j + 1, 0]
                        + code[i + 1, j + 1, 0])
                for k in range(1, nk):
                    cur = (np.int64(code[i, j, k]) + code[i + 1, j, k] + code[i, j + 1, k]
                           + code[i + 1, j + 1, k])
                    s = prev + cur
                    nc += np.int64(s > 0 and s < 8)
                    prev = cur
            n_cells[i, j] = nc


@kernel
def _central_gradient(f, code, i, j, k, axis, h):
    """``np.gradient(f, h, axis=axis)`` at one sample (one-sided at the
    borders, as :func:`~volvis_ref._stencil.derivative` with ``NAN_PROPAGATE``);
    NaN when a sample it needs is unusable (NaN, or masked out: a finite value
    the stencil alone would use)."""
    n = f.shape[axis]
    p = i if axis == 0 else (j if axis == 1 else k)
    lo = p - 1 if p > 0 else p
    hi = p + 1 if p < n - 1 else p
    # the two samples read beside their mask test, not through _stencil.derivative:
    # that took 11 % more instructions in dual_contouring (benchmarks.counted, 64^3)
    if axis == 0:
        a, b = f[lo, j, k], f[hi, j, k]
        bad = code[lo, j, k] == BAD or code[hi, j, k] == BAD
    elif axis == 1:
        a, b = f[i, lo, k], f[i, hi, k]
        bad = code[i, lo, k] == BAD or code[i, hi, k] == BAD
    else:
        a, b = f[i, j, lo], f[i, j, hi]
        bad = code[i, j, lo] == BAD or code[i, j, hi] == BAD
    if bad:
        return np.nan
    return (b - a) / ((hi - lo) * h)


@parallel_kernel
def _edges(f, code, level, origin, spacing, grad, grad_mode, n_edges, start, keys, points,
           gradients):
    """Every bipolar edge: its key, crossing point and gradient.

    Parameters
    ----------
    f : (ni, nj, nk) float64
    code : (ni, nj, nk) uint8
    level : float
    origin, spacing : (3,) float64
    grad : (ni, nj, nk, 3) float64
        Read when ``grad_mode == GRAD_GIVEN``.
    grad_mode : int
        :data:`GRAD_CENTRAL`: central differences of ``f`` (``np.gradient``
        in physical units) at both ends, interpolated; :data:`GRAD_GIVEN`:
        ``grad`` at both ends, interpolated; :data:`GRAD_NONE`: no gradient
        (zeros, filled in later by the caller).
    n_edges, start : (ni, nj) int64
        Per row, from :func:`_count`, and the first output row of each
        (exclusive prefix sum in C order).
    keys : (m,) int64, written
        ``((i * nj + j) * nk + k) * 3 + axis`` of the lower end ``(i, j, k)``;
        increasing.
    points, gradients : (m, 3) float64, written
        Crossing ``p0 + t (p1 - p0)``, ``t = (level - f0) / (f1 - f0)`` from the
        lower end (exactly an end when its value is the level), and the
        gradient ``(1 - t) g0 + t g1`` there.
    """
    ni, nj, nk = f.shape
    for ii in prange(ni):
        i = np.int64(ii)
        for j in range(nj):
            if n_edges[i, j] == 0:
                continue
            r = start[i, j]
            for k in range(nk):
                c0 = code[i, j, k]
                if c0 == BAD:
                    continue
                for a in range(3):
                    i1 = i + 1 if a == 0 else i
                    j1 = j + 1 if a == 1 else j
                    k1 = k + 1 if a == 2 else k
                    if i1 >= ni or j1 >= nj or k1 >= nk:
                        continue
                    if c0 + code[i1, j1, k1] != 1:
                        continue
                    v = f[i, j, k]
                    w = f[i1, j1, k1]
                    t = _edge_t(v, w, level)
                    keys[r] = ((i * nj + j) * nk + k) * 3 + a
                    points[r, 0] = origin[0] + i * spacing[0]
                    points[r, 1] = origin[1] + j * spacing[1]
                    points[r, 2] = origin[2] + k * spacing[2]
                    points[r, a] += t * spacing[a]
                    if grad_mode == GRAD_CENTRAL:
                        for b in range(3):
                            g0 = _central_gradient(f, code, i, j, k, b, spacing[b])
                            g1 = _central_gradient(f, code, i1, j1, k1, b, spacing[b])
                            gradients[r, b] = lerp(g0, g1, t)
                    elif grad_mode == GRAD_GIVEN:
                        for b in range(3):
                            gradients[r, b] = lerp(grad[i, j, k, b], grad[i1, j1, k1, b], t)
                    else:
                        for b in range(3):
                            gradients[r, b] = 0.0
                    r += 1


@kernel
def _find(keys, lo, hi, key):
    """Index of ``key`` in the sorted slice ``keys[lo:hi]``, or -1."""
    end = hi
    while lo < hi:
        mid = (lo + hi) >> 1
        if keys[mid] < key:
            lo = mid + 1
        else:
            hi = mid
    if lo < end and keys[lo] == key:
        return lo
    return -1


@kernel
def _jacobi3(a, v):
    """Eigen-decomposition of a symmetric 3 x 3 matrix by cyclic Jacobi rotations.

    ``a`` is overwritten: its diagonal holds the eigenvalues on return; the
    columns of ``v`` (written) are the matching orthonormal eigenvectors.
    """
    for r in range(3):
        for c in range(3):
            v[r, c] = 1.0 if r == c else 0.0
    for _ in range(50):
        off = a[0, 1] * a[0, 1] + a[0, 2] * a[0, 2] + a[1, 2] * a[1, 2]
        diag = a[0, 0] * a[0, 0] + a[1, 1] * a[1, 1] + a[2, 2] * a[2, 2]
        if off == 0.0 or off <= 1e-32 * diag:
            return
        for p in range(2):
            for q in range(p + 1, 3):
                apq = a[p, q]
                if apq == 0.0:
                    continue
                theta = (a[q, q] - a[p, p]) / (2.0 * apq)
                if abs(theta) > 1e150:
                    t = 0.5 / theta
                elif theta >= 0.0:
                    t = 1.0 / (theta + np.sqrt(theta * theta + 1.0))
                else:
                    t = -1.0 / (-theta + np.sqrt(theta * theta + 1.0))
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for m in range(3):
                    amp = a[m, p]
                    amq = a[m, q]
                    a[m, p] = c * amp - s * amq
                    a[m, q] = s * amp + c * amq
                for m in range(3):
                    apm = a[p, m]
                    aqm = a[q, m]
                    a[p, m] = c * apm - s * aqm
                    a[q, m] = s * apm + c * aqm
                for m in range(3):
                    vmp = v[m, p]
                    vmq = v[m, q]
                    v[m, p] = c * vmp - s * vmq
                    v[m, q] = s * vmp + c * vmq


@kernel
def _qef_point(pts, nrm, m, svd_tol, ata, vec, out):
    """The QEF minimiser of ``m`` crossings, about their mass point.

    Parameters
    ----------
    pts, nrm : (>= m, 3) float64
        Crossing points and unit normals (a zero row: no plane).
    m : int, > 0
    svd_tol : float
        Singular values of the normal matrix (square roots of the eigenvalues
        of ``A^T A``) below ``svd_tol`` times the largest are dropped.
    ata, vec : (3, 3) float64 work arrays
    out : (3,) float64, written
        ``c + sum_l v_l v_l^T A^T (b - A c) / s_l^2`` over the kept ``l``, with
        ``c`` the mass point, rows of ``A`` the normals and ``b_k = n_k . p_k``.
    """
    c0 = 0.0
    c1 = 0.0
    c2 = 0.0
    for q in range(m):
        c0 += pts[q, 0]
        c1 += pts[q, 1]
        c2 += pts[q, 2]
    c0 /= m
    c1 /= m
    c2 /= m
    for r in range(3):
        for s in range(3):
            ata[r, s] = 0.0
    r0 = 0.0
    r1 = 0.0
    r2 = 0.0
    for q in range(m):
        n0, n1, n2 = nrm[q, 0], nrm[q, 1], nrm[q, 2]
        d = n0 * (pts[q, 0] - c0) + n1 * (pts[q, 1] - c1) + n2 * (pts[q, 2] - c2)
        r0 += n0 * d
        r1 += n1 * d
        r2 += n2 * d
        ata[0, 0] += n0 * n0
        ata[0, 1] += n0 * n1
        ata[0, 2] += n0 * n2
        ata[1, 1] += n1 * n1
        ata[1, 2] += n1 * n2
        ata[2, 2] += n2 * n2
    ata[1, 0] = ata[0, 1]
    ata[2, 0] = ata[0, 2]
    ata[2, 1] = ata[1, 2]
    _jacobi3(ata, vec)
    top = max(ata[0, 0], ata[1, 1], ata[2, 2])
    out[0] = c0
    out[1] = c1
    out[2] = c2
    if top <= 0.0:
        return
    cut = svd_tol * svd_tol * top
    for ev in range(3):
        lam = ata[ev, ev]
        if lam < cut or lam <= 0.0:
            continue
        w = (vec[0, ev] * r0 + vec[1, ev] * r1 + vec[2, ev] * r2) / lam
        out[0] += w * vec[0, ev]
        out[1] += w * vec[1, ev]
        out[2] += w * vec[2, ev]


@kernel
def _unit(g0, g1, g2):
    """``g / |g|``, or ``(0, 0, 0)`` when ``g`` is zero or not finite (no plane)."""
    g = np.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
    if g > 0.0 and g < np.inf:
        return g0 / g, g1 / g, g2 / g
    return 0.0, 0.0, 0.0


@parallel_kernel
def _cell_vertices(code, origin, spacing, crossings, cells, edge_lower, use_qef, svd_tol,
                   cell_keys, vertices):
    """One vertex per sign-changing cell, in C order of the cells.

    Parameters
    ----------
    code : (ni, nj, nk) uint8
    origin, spacing : (3,) float64
    crossings : :data:`Crossings`
        From :func:`_edges` (gradients may be any non-zero multiple of the
        field's gradient; non-finite or zero ones give no plane).
    cells : :data:`Cells`
        Sign-changing cells per row (:func:`_count`) and the first output row
        of each.
    edge_lower : (12, 3) int64
        :data:`EDGE_LOWER`.
    use_qef : bool
        The QEF minimiser clamped to the cell (dual contouring), or the mass
        point of the crossings (surface nets).
    svd_tol : float
    cell_keys : (n,) int64, written
        ``(i * (nj - 1) + j) * (nk - 1) + k``, increasing.
    vertices : (n, 3) float64, written
    """
    n_edges, edge_start, keys = crossings.n_edges, crossings.start, crossings.keys
    points, gradients = crossings.points, crossings.gradients
    n_cells, cell_start = cells.n_cells, cells.start
    ni, nj, nk = code.shape
    for ii in prange(ni - 1):
        i = np.int64(ii)
        pts = np.empty((12, 3))
        nrm = np.zeros((12, 3))
        ata = np.empty((3, 3))
        vec = np.empty((3, 3))
        x = np.empty(3)
        for j in range(nj - 1):
            if n_cells[i, j] == 0:
                continue
            r = cell_start[i, j]
            prev = (np.int64(code[i, j, 0]) + code[i + 1, j, 0] + code[i, j + 1, 0]
                    + code[i + 1, j + 1, 0])
            for k in range(nk - 1):
                cur = (np.int64(code[i, j, k + 1]) + code[i + 1, j, k + 1]
                       + code[i, j + 1, k + 1] + code[i + 1, j + 1, k + 1])
                total = prev + cur
                prev = cur
                if total == 0 or total >= 8:
                    continue
                m = 0
                for e in range(12):
                    a = e // 4
                    i0 = i + edge_lower[e, 0]
                    j0 = j + edge_lower[e, 1]
                    k0 = k + edge_lower[e, 2]
                    i1 = i0 + 1 if a == 0 else i0
                    j1 = j0 + 1 if a == 1 else j0
                    k1 = k0 + 1 if a == 2 else k0
                    if code[i0, j0, k0] + code[i1, j1, k1] != 1:
                        continue
                    lo = edge_start[i0, j0]
                    row = _find(keys, lo, lo + n_edges[i0, j0], ((i0 * nj + j0) * nk + k0) * 3 + a)
                    for b in range(3):
                        pts[m, b] = points[row, b]
                    nrm[m, 0], nrm[m, 1], nrm[m, 2] = _unit(gradients[row, 0], gradients[row, 1],
                                                            gradients[row, 2])
                    m += 1
                if use_qef:
                    _qef_point(pts, nrm, m, svd_tol, ata, vec, x)
                    lo0 = origin[0] + i * spacing[0]
                    lo1 = origin[1] + j * spacing[1]
                    lo2 = origin[2] + k * spacing[2]
                    vertices[r, 0] = min(max(x[0], lo0), lo0 + spacing[0])
                    vertices[r, 1] = min(max(x[1], lo1), lo1 + spacing[1])
                    vertices[r, 2] = min(max(x[2], lo2), lo2 + spacing[2])
                else:
                    for b in range(3):
                        acc = 0.0
                        for q in range(m):
                            acc += pts[q, b]
                        vertices[r, b] = acc / m
                cell_keys[r] = (i * (nj - 1) + j) * (nk - 1) + k
                r += 1


@kernel
def _step(i, j, k, axis, d):
    """The grid index ``(i, j, k)`` moved by ``d`` along ``axis``."""
    if axis == 0:
        return i + d, j, k
    if axis == 1:
        return i, j + d, k
    return i, j, k + d


@parallel_kernel
def _quads(code, keys, cell_keys, n_cells, cell_start, quads):
    """The quad of every bipolar edge whose four surrounding cells have vertices.

    Parameters
    ----------
    code : (ni, nj, nk) uint8
    keys : (m,) int64
        Bipolar edges, from :func:`_edges`.
    cell_keys : (n,) int64
        Cells with a vertex, from :func:`_cell_vertices` (vertex ``v`` is the
        one of cell ``cell_keys[v]``).
    n_cells, cell_start : (ni, nj) int64
        The cells of each row: ``cell_keys[cell_start[i, j]:][:n_cells[i, j]]``.
    quads : (m, 4) int64, written
        Vertex indices, or -1 in every column where the edge makes no quad
        (on the border of the grid, or next to a cell with an unusable
        corner). For an edge along axis ``a`` at ``p`` and the other axes
        ``b = (a + 1) % 3``, ``c = (a + 2) % 3``, the cells
        ``p - e_b - e_c, p - e_c, p, p - e_b`` in this order turn
        counter-clockwise about ``+e_a``; the order is kept when ``p`` is
        positive (the field decreases along ``+e_a``) and reversed
        otherwise, so quads face the lower values.
    """
    ni, nj, nk = code.shape
    for rr in prange(keys.shape[0]):
        r = np.int64(rr)
        key = keys[r]
        a = key % 3
        lin = key // 3
        k = lin % nk
        j = (lin // nk) % nj
        i = lin // (nk * nj)
        for q in range(4):
            quads[r, q] = -1
        b = (a + 1) % 3
        c = (a + 2) % 3
        pb = i if b == 0 else (j if b == 1 else k)
        pc = i if c == 0 else (j if c == 1 else k)
        if pb < 1 or pb > code.shape[b] - 2 or pc < 1 or pc > code.shape[c] - 2:
            continue
        v0 = np.int64(-1)
        v1 = np.int64(-1)
        v2 = np.int64(-1)
        v3 = np.int64(-1)
        ok = True
        for q in range(4):
            db = 1 if (q == 0 or q == 3) else 0
            dc = 1 if (q == 0 or q == 1) else 0
            ci, cj, ck = _step(i, j, k, b, -db)
            ci, cj, ck = _step(ci, cj, ck, c, -dc)
            lo = cell_start[ci, cj]
            v = _find(cell_keys, lo, lo + n_cells[ci, cj],
                      (ci * (nj - 1) + cj) * (nk - 1) + ck)
            if v < 0:
                ok = False
                break
            if q == 0:
                v0 = v
            elif q == 1:
                v1 = v
            elif q == 2:
                v2 = v
            else:
                v3 = v
        if not ok:
            continue
        if code[i, j, k] == POSITIVE:
            quads[r, 0], quads[r, 1], quads[r, 2], quads[r, 3] = v0, v1, v2, v3
        else:
            quads[r, 0], quads[r, 1], quads[r, 2], quads[r, 3] = v3, v2, v1, v0


#: The two ways to split a quad ``(0, 1, 2, 3)`` into triangles that keep its
#: orientation: along the diagonal 0-2 and along 1-3.
SPLITS = np.array([[[0, 1, 2], [0, 2, 3]], [[0, 1, 3], [1, 2, 3]]], dtype=np.int64)


@parallel_kernel
def _triangulate(vertices, quads, faces):
    """Two triangles per quad, split along the shorter diagonal.

    ``faces[2 q]`` and ``faces[2 q + 1]`` are ``(0, 1, 2), (0, 2, 3)`` of quad
    ``q`` when ``|v2 - v0| <= |v3 - v1|``, else ``(0, 1, 3), (1, 2, 3)``
    (:data:`SPLITS`); both keep the quad's orientation.
    """
    for qq in prange(quads.shape[0]):
        q = np.int64(qq)
        a, b, c, d = quads[q, 0], quads[q, 1], quads[q, 2], quads[q, 3]
        d02 = 0.0
        d13 = 0.0
        for s in range(3):
            u = vertices[c, s] - vertices[a, s]
            w = vertices[d, s] - vertices[b, s]
            d02 += u * u
            d13 += w * w
        split = 0 if d02 <= d13 else 1
        for t in range(2):
            for m in range(3):
                faces[2 * q + t, m] = quads[q, SPLITS[split, t, m]]


@parallel_kernel
def _smooth(vertices, lower, spacing, start, neighbours, n_iter, out):
    """Laplacian smoothing constrained to the cells (surface nets).

    Parameters
    ----------
    vertices : (n, 3) float64
    lower : (n, 3) float64
        Lower corner of each vertex's cell.
    spacing : (3,) float64
    start : (n + 1,) int64, neighbours : (e,) int64
        Mesh neighbours of vertex ``v``: ``neighbours[start[v]:start[v + 1]]``.
    n_iter : int
    out : (n, 3) float64, written
        After each iteration every vertex with neighbours moves to their mean
        (computed from the previous iteration's positions), clamped to its cell.
    """
    n = vertices.shape[0]
    cur = vertices.copy()
    nxt = vertices.copy()
    for _ in range(n_iter):
        for v in prange(n):
            s, e = start[v], start[v + 1]
            if e == s:
                continue
            for b in range(3):
                acc = 0.0
                for q in range(s, e):
                    acc += cur[neighbours[q], b]
                x = acc / (e - s)
                nxt[v, b] = min(max(x, lower[v, b]), lower[v, b] + spacing[b])
        cur, nxt = nxt, cur
    out[:] = cur
