"""Kernels of the point-set surface: a uniform bucket grid and Gaussian-weighted planes."""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import kernel, parallel_kernel, prange


@kernel
def _bucket(points, lo, cell, dims):
    """Sort points into the cells of a uniform grid.

    Returns ``(order, starts)``: ``order`` lists point indices cell by cell
    (cell id ``(c0 * dims[1] + c1) * dims[2] + c2``), and the points of cell
    ``c`` are ``order[starts[c]:starts[c + 1]]``.
    """
    n = points.shape[0]
    ncell = dims[0] * dims[1] * dims[2]
    cid = np.empty(n, dtype=np.int64)
    for s in range(n):
        c0 = min(max(int((points[s, 0] - lo[0]) / cell), 0), dims[0] - 1)
        c1 = min(max(int((points[s, 1] - lo[1]) / cell), 0), dims[1] - 1)
        c2 = min(max(int((points[s, 2] - lo[2]) / cell), 0), dims[2] - 1)
        cid[s] = (c0 * dims[1] + c1) * dims[2] + c2
    starts = np.zeros(ncell + 1, dtype=np.int64)
    for s in range(n):
        starts[cid[s] + 1] += 1
    for c in range(ncell):
        starts[c + 1] += starts[c]
    fill = starts[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for s in range(n):
        order[fill[cid[s]]] = s
        fill[cid[s]] += 1
    return order, starts


@kernel
def _local_plane(x0, x1, x2, points, normals, order, starts, lo, cell, dims, h, out):
    """Gaussian-weighted centroid and normal of the samples within ``3 h`` of ``x``.

    Weights ``exp(-|x - p|^2 / h^2)``. Writes ``out = (a0, a1, a2, n0, n1,
    n2)`` (centroid, unit mean normal) and returns the number of samples
    used (0: ``out`` untouched).
    """
    cut = 3.0 * h
    cut2 = cut * cut
    inv_h2 = 1.0 / (h * h)
    g0 = int((x0 - lo[0]) / cell)
    g1 = int((x1 - lo[1]) / cell)
    g2 = int((x2 - lo[2]) / cell)
    r = int(np.ceil(cut / cell))
    wsum = 0.0
    a0 = a1 = a2 = 0.0
    m0 = m1 = m2 = 0.0
    count = 0
    for c0 in range(max(g0 - r, 0), min(g0 + r, dims[0] - 1) + 1):
        for c1 in range(max(g1 - r, 0), min(g1 + r, dims[1] - 1) + 1):
            for c2 in range(max(g2 - r, 0), min(g2 + r, dims[2] - 1) + 1):
                c = (c0 * dims[1] + c1) * dims[2] + c2
                for e in range(starts[c], starts[c + 1]):
                    s = order[e]
                    d0 = x0 - points[s, 0]
                    d1 = x1 - points[s, 1]
                    d2 = x2 - points[s, 2]
                    dd = d0 * d0 + d1 * d1 + d2 * d2
                    if dd > cut2:
                        continue
                    w = np.exp(-dd * inv_h2)
                    wsum += w
                    a0 += w * points[s, 0]
                    a1 += w * points[s, 1]
                    a2 += w * points[s, 2]
                    m0 += w * normals[s, 0]
                    m1 += w * normals[s, 1]
                    m2 += w * normals[s, 2]
                    count += 1
    if count == 0 or wsum <= 0.0:
        return 0
    norm = np.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
    if norm <= 0.0:
        return 0
    out[0] = a0 / wsum
    out[1] = a1 / wsum
    out[2] = a2 / wsum
    out[3] = m0 / norm
    out[4] = m1 / norm
    out[5] = m2 / norm
    return count


@parallel_kernel
def _implicit(queries, points, normals, order, starts, lo, cell, dims, h):
    """``f(x) = n(x) . (x - a(x))`` at every query; NaN where no sample is within ``3 h``."""
    m = queries.shape[0]
    f = np.empty(m)
    for q in prange(m):
        plane = np.empty(6)
        got = _local_plane(queries[q, 0], queries[q, 1], queries[q, 2], points, normals,
                           order, starts, lo, cell, dims, h, plane)
        if got == 0:
            f[q] = np.nan
        else:
            f[q] = (plane[3] * (queries[q, 0] - plane[0]) + plane[4] * (queries[q, 1] - plane[1])
                    + plane[5] * (queries[q, 2] - plane[2]))
    return f


@parallel_kernel
def _project(queries, points, normals, order, starts, lo, cell, dims, h, max_iter, tol):
    """Iterated projection ``x <- x - f(x) n(x)`` until ``|f| <= tol``; NaN rows where it fails."""
    m = queries.shape[0]
    out = np.empty((m, 3))
    for q in prange(m):
        plane = np.empty(6)
        x0 = queries[q, 0]
        x1 = queries[q, 1]
        x2 = queries[q, 2]
        ok = False
        for _ in range(max_iter):
            got = _local_plane(x0, x1, x2, points, normals, order, starts, lo, cell, dims, h,
                               plane)
            if got == 0:
                break
            f = plane[3] * (x0 - plane[0]) + plane[4] * (x1 - plane[1]) + plane[5] * (x2 - plane[2])
            x0 -= f * plane[3]
            x1 -= f * plane[4]
            x2 -= f * plane[5]
            if abs(f) <= tol:
                ok = True
                break
        if ok:
            out[q, 0] = x0
            out[q, 1] = x1
            out[q, 2] = x2
        else:
            out[q, 0] = np.nan
            out[q, 1] = np.nan
            out[q, 2] = np.nan
    return out
