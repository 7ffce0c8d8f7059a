"""Kernels of octree dual contouring (driven by :mod:`volvis_ref.contour.octree_dc`).

* :func:`_solve_nodes` places the vertex of every candidate node from its
  summed QEF (the same truncated eigen-solve about the mass point as the
  uniform :func:`~volvis_ref.contour._dc_kernels._qef_point`, from sums
  instead of the planes), clamps it to the node's box and evaluates the
  QEF there.
* :func:`_leaf_qefs` sums the QEF of every sign-changing cell from the
  bipolar edges, and :func:`_topology_safe` runs the collapse test of the
  paper on the signs of a node's 27 samples.
* :func:`_octree_quads` walks the finished octree with the cell, face and
  edge procedures of Ju et al. (``cellProc``, ``faceProc``, ``edgeProc``),
  run from an explicit stack instead of recursion, and writes one quad per
  bipolar minimal edge.

Child ``c`` of a node has offsets ``(c >> 2 & 1, c >> 1 & 1, c & 1)`` along
the axes ``(i, j, k)``. Around an edge along axis ``a``, with ``u = (a + 1) %
3`` and ``w = (a + 2) % 3``, the four nodes are listed by quadrant: ``q = 0``
below the edge along ``u`` and ``w``, ``1`` above along ``u``, ``2`` above
along both, ``3`` above along ``w`` (counter-clockwise about ``+e_a``, the
order of the uniform kernel's quads).
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import kernel
from volvis_ref.contour._dc_kernels import BAD, POSITIVE, _find, _jacobi3, _unit

#: Task kinds of :func:`_octree_quads` (the three procedures of Ju et al.).
CELL = 0
FACE = 1
EDGE = 2

#: Side of quadrant ``q`` along ``u`` (``QUAD_U``) and ``w`` (``QUAD_W``).
QUAD_U = np.array([0, 1, 1, 0], dtype=np.int64)
QUAD_W = np.array([0, 0, 1, 1], dtype=np.int64)


@kernel
def _solve_nodes(qef, mass, count, centre, lower, upper, svd_tol, vertices, errors):
    """Vertex and residual of every node from its summed QEF.

    Parameters
    ----------
    qef : (n, 10) float64
        ``A^T A`` (``a00, a01, a02, a11, a12, a22``), ``A^T b`` (3) and ``b^T b``
        of the node's planes, about ``centre`` (``b_k = n_k . (p_k - centre)``).
    mass : (n, 3) float64
        Sum of the crossing points (physical).
    count : (n,) float64
        Number of crossings (> 0).
    centre, lower, upper : (n, 3) float64
        The frame of ``qef`` and the node's box.
    svd_tol : float
        Eigenvalues of ``A^T A`` below ``svd_tol**2`` times the largest are
        dropped (singular values of ``A`` below ``svd_tol`` times the largest).
    vertices : (n, 3) float64, written
        ``c + sum_l v_l v_l^T (A^T b - A^T A c) / lambda_l`` (``c`` the mass
        point), clamped to the box coordinate by coordinate.
    errors : (n,) float64, written
        ``E(x) = sum_k (n_k . (x - p_k))^2`` at the written vertex ``x``
        (physical units squared, rounding below 0 cut to 0).
    """
    ata = np.empty((3, 3))
    vec = np.empty((3, 3))
    rhs = np.empty(3)
    y = np.empty(3)
    for r in range(qef.shape[0]):
        ata[0, 0] = qef[r, 0]
        ata[0, 1] = qef[r, 1]
        ata[0, 2] = qef[r, 2]
        ata[1, 1] = qef[r, 3]
        ata[1, 2] = qef[r, 4]
        ata[2, 2] = qef[r, 5]
        ata[1, 0] = ata[0, 1]
        ata[2, 0] = ata[0, 2]
        ata[2, 1] = ata[1, 2]
        c = np.empty(3)
        for b in range(3):
            c[b] = mass[r, b] / count[r] - centre[r, b]
        for b in range(3):
            rhs[b] = qef[r, 6 + b] - (ata[b, 0] * c[0] + ata[b, 1] * c[1] + ata[b, 2] * c[2])
        _jacobi3(ata, vec)
        top = max(ata[0, 0], ata[1, 1], ata[2, 2])
        for b in range(3):
            y[b] = c[b]
        if top > 0.0:
            cut = svd_tol * svd_tol * top
            for ev in range(3):
                lam = ata[ev, ev]
                if lam < cut or lam <= 0.0:
                    continue
                w = (vec[0, ev] * rhs[0] + vec[1, ev] * rhs[1] + vec[2, ev] * rhs[2]) / lam
                for b in range(3):
                    y[b] += w * vec[b, ev]
        for b in range(3):
            x = min(max(y[b] + centre[r, b], lower[r, b]), upper[r, b])
            vertices[r, b] = x
            y[b] = x - centre[r, b]
        # E(y) = y^T (A^T A) y - 2 y . A^T b + b^T b, with the original A^T A
        quad = (qef[r, 0] * y[0] * y[0] + qef[r, 3] * y[1] * y[1] + qef[r, 5] * y[2] * y[2]
                + 2.0 * (qef[r, 1] * y[0] * y[1] + qef[r, 2] * y[0] * y[2]
                         + qef[r, 4] * y[1] * y[2]))
        lin = qef[r, 6] * y[0] + qef[r, 7] * y[1] + qef[r, 8] * y[2]
        errors[r] = max(quad - 2.0 * lin + qef[r, 9], 0.0)


@kernel
def _sub(child, vertex, node, d0, d1, d2):
    """The child of ``node`` at offsets ``(d0, d1, d2)``, or ``node`` itself
    when it is a leaf (-1: no node there, nothing is crossed)."""
    if vertex[node] >= 0:
        return node
    return child[node, 4 * d0 + 2 * d1 + d2]


@kernel
def _push(ttype, tnodes, taxis, top, kind, n0, n1, n2, n3, axis):
    """Push a task unless one of its nodes is missing; returns the new top."""
    if n0 < 0 or n1 < 0 or n2 < 0 or n3 < 0:
        return top
    ttype[top] = kind
    tnodes[top, 0] = n0
    tnodes[top, 1] = n1
    tnodes[top, 2] = n2
    tnodes[top, 3] = n3
    taxis[top] = axis
    return top + 1


@kernel
def _push_faces(ttype, tnodes, taxis, top, child, vertex, off, lo, hi, a, side):
    """Push the four face tasks between ``lo`` and ``hi`` across a face
    normal to axis ``a``: the sub-nodes (:func:`_sub`) of ``lo`` at offset
    ``side`` along ``a`` paired with those of ``hi`` at ``1 - side``
    (``lo == hi``, ``side = 0`` for the faces inside a node; ``side = 1``
    for the face between two nodes). ``off``: (3,) int64 scratch."""
    b = (a + 1) % 3
    c = (a + 2) % 3
    for db in range(2):
        for dc in range(2):
            off[b] = db
            off[c] = dc
            off[a] = side
            l2 = _sub(child, vertex, lo, off[0], off[1], off[2])
            off[a] = 1 - side
            h2 = _sub(child, vertex, hi, off[0], off[1], off[2])
            top = _push(ttype, tnodes, taxis, top, FACE, l2, h2, l2, h2, a)
    return top


@kernel
def _octree_quads(code, base, size, child, vertex, root, max_depth):
    """One quad per bipolar minimal edge of the octree.

    Parameters
    ----------
    code : (ni, nj, nk) uint8
        Sample codes (1 positive, 0 negative, 16 unusable).
    base : (N, 3) int64
        Lower corner of each node, in grid indices.
    size : (N,) int64
        Edge length of each node, in cells.
    child : (N, 8) int64
        Children of internal nodes (-1 where the child holds no surface or
        lies outside the grid); unused for leaves.
    vertex : (N,) int64
        Vertex index of each leaf, -1 for internal nodes.
    root : int
    max_depth : int
        Depth of the tree (sizes the task stack).

    Returns
    -------
    (q, 4) int64
        Vertex indices around each bipolar minimal edge, in quadrant order
        when the edge's lower end is positive and reversed otherwise, so the
        quads face the lower values. Around an edge that runs along the face
        of a larger leaf, that leaf fills two neighbouring quadrants and
        its vertex is repeated.

    Notes
    -----
    A task is dropped as soon as one of its nodes is missing (-1): every
    edge it would reach touches that node, whose samples all have the same
    sign (or that lies outside the grid), so none of them is bipolar and
    contourable. The minimal edge of four leaves is the edge of the
    smallest one; its end samples decide the sign change.
    """
    cap = 32 * (max_depth + 4)
    ttype = np.empty(cap, dtype=np.int64)
    tnodes = np.empty((cap, 4), dtype=np.int64)
    taxis = np.empty(cap, dtype=np.int64)
    quads = np.empty((max(16, 2 * base.shape[0]), 4), dtype=np.int64)
    nq = 0
    nd = np.empty(4, dtype=np.int64)
    off = np.empty(3, dtype=np.int64)
    m = np.empty(4, dtype=np.int64)
    top = _push(ttype, tnodes, taxis, 0, CELL, root, root, root, root, 0)
    while top > 0:
        if top + 32 > ttype.shape[0]:
            grow = 2 * ttype.shape[0]
            t2 = np.empty(grow, dtype=np.int64)
            n2 = np.empty((grow, 4), dtype=np.int64)
            a2 = np.empty(grow, dtype=np.int64)
            t2[:top] = ttype[:top]
            n2[:top] = tnodes[:top]
            a2[:top] = taxis[:top]
            ttype, tnodes, taxis = t2, n2, a2
        top -= 1
        kind = ttype[top]
        a = taxis[top]
        for q in range(4):
            nd[q] = tnodes[top, q]
        if kind == CELL:
            node = nd[0]
            if vertex[node] >= 0:
                continue
            for c in range(8):
                top = _push(ttype, tnodes, taxis, top, CELL, child[node, c], child[node, c],
                            child[node, c], child[node, c], 0)
            for f in range(3):
                top = _push_faces(ttype, tnodes, taxis, top, child, vertex, off, node, node, f, 0)
            for e in range(3):
                u = (e + 1) % 3
                w = (e + 2) % 3
                for h in range(2):
                    for q in range(4):
                        off[e] = h
                        off[u] = QUAD_U[q]
                        off[w] = QUAD_W[q]
                        m[q] = child[node, 4 * off[0] + 2 * off[1] + off[2]]
                    top = _push(ttype, tnodes, taxis, top, EDGE, m[0], m[1], m[2], m[3], e)
        elif kind == FACE:
            lo = nd[0]
            hi = nd[1]
            if vertex[lo] >= 0 and vertex[hi] >= 0:
                continue
            top = _push_faces(ttype, tnodes, taxis, top, child, vertex, off, lo, hi, a, 1)
            b = (a + 1) % 3
            c2 = (a + 2) % 3
            for t in range(2):
                e = b if t == 0 else c2
                o = c2 if t == 0 else b
                u = (e + 1) % 3
                w = (e + 2) % 3
                for h in range(2):
                    for q in range(4):
                        s_a = QUAD_U[q] if u == a else QUAD_W[q]
                        s_o = QUAD_W[q] if u == a else QUAD_U[q]
                        src = lo if s_a == 0 else hi
                        off[a] = 1 - s_a
                        off[o] = s_o
                        off[e] = h
                        m[q] = _sub(child, vertex, src, off[0], off[1], off[2])
                    top = _push(ttype, tnodes, taxis, top, EDGE, m[0], m[1], m[2], m[3], e)
        else:
            leaves = True
            for q in range(4):
                if vertex[nd[q]] < 0:
                    leaves = False
            u = (a + 1) % 3
            w = (a + 2) % 3
            if not leaves:
                for h in range(2):
                    for q in range(4):
                        off[a] = h
                        off[u] = 1 - QUAD_U[q]
                        off[w] = 1 - QUAD_W[q]
                        m[q] = _sub(child, vertex, nd[q], off[0], off[1], off[2])
                    top = _push(ttype, tnodes, taxis, top, EDGE, m[0], m[1], m[2], m[3], a)
                continue
            small = 0
            for q in range(1, 4):
                if size[nd[q]] < size[nd[small]]:
                    small = q
            s = size[nd[small]]
            for b in range(3):
                off[b] = base[nd[small], b]
            if QUAD_U[small] == 0:
                off[u] += s
            if QUAD_W[small] == 0:
                off[w] += s
            c0 = code[off[0], off[1], off[2]]
            off[a] += s
            c1 = code[off[0], off[1], off[2]]
            if c0 + c1 != 1:
                continue
            if nq == quads.shape[0]:
                bigger = np.empty((2 * nq, 4), dtype=np.int64)
                bigger[:nq] = quads[:nq]
                quads = bigger
            for q in range(4):
                quads[nq, q] = vertex[nd[q]] if c0 == POSITIVE else vertex[nd[3 - q]]
            nq += 1
    return quads[:nq].copy()


@kernel
def _leaf_qefs(keys, points, gradients, shape, cell_keys, origin, spacing, qef, mass, count):
    """Summed QEFs of the sign-changing cells from the bipolar edges.

    Every edge belongs to the (up to) four cells around it; a cell without
    a vertex (an unusable corner) or outside the grid is skipped.

    Parameters
    ----------
    keys : (m,) int64
        ``((i nj + j) nk + k) 3 + axis`` of each edge's lower end.
    points, gradients : (m, 3) float64
        Crossings and gradients there (a zero or non-finite gradient adds
        to the mass point only).
    shape : (3,) int64
        Samples per axis.
    cell_keys : (n,) int64, increasing
        ``(i (nj - 1) + j) (nk - 1) + k`` of the cells with a vertex.
    origin, spacing : (3,) float64
    qef : (n, 10) float64, written
        ``A^T A`` (6), ``A^T b`` (3), ``b^T b`` about the cell's centre.
    mass : (n, 3) float64, written
        Sum of the crossings.
    count : (n,) float64, written
        Number of crossings.
    """
    n = cell_keys.shape[0]
    qef[:] = 0.0
    mass[:] = 0.0
    count[:] = 0.0
    ni, nj, nk = shape[0], shape[1], shape[2]
    nrm = np.empty(3)
    low = np.empty(3, dtype=np.int64)
    cell = np.empty(3, dtype=np.int64)
    for r in range(keys.shape[0]):
        a = keys[r] % 3
        lin = keys[r] // 3
        low[0] = lin // (nk * nj)
        low[1] = (lin // nk) % nj
        low[2] = lin % nk
        nrm[0], nrm[1], nrm[2] = _unit(gradients[r, 0], gradients[r, 1], gradients[r, 2])
        b = (a + 1) % 3
        c = (a + 2) % 3
        for q in range(4):
            for s in range(3):
                cell[s] = low[s]
            cell[b] -= q >> 1
            cell[c] -= q & 1
            if (cell[0] < 0 or cell[1] < 0 or cell[2] < 0 or cell[0] >= ni - 1
                    or cell[1] >= nj - 1 or cell[2] >= nk - 1):
                continue
            key = (cell[0] * (nj - 1) + cell[1]) * (nk - 1) + cell[2]
            v = _find(cell_keys, 0, n, key)
            if v < 0:
                continue
            d = 0.0
            for s in range(3):
                d += nrm[s] * (points[r, s] - (origin[s] + (cell[s] + 0.5) * spacing[s]))
            qef[v, 0] += nrm[0] * nrm[0]
            qef[v, 1] += nrm[0] * nrm[1]
            qef[v, 2] += nrm[0] * nrm[2]
            qef[v, 3] += nrm[1] * nrm[1]
            qef[v, 4] += nrm[1] * nrm[2]
            qef[v, 5] += nrm[2] * nrm[2]
            for s in range(3):
                qef[v, 6 + s] += nrm[s] * d
                mass[v, s] += points[r, s]
            qef[v, 9] += d * d
            count[v] += 1.0


@kernel
def _topology_safe(code, lower, size, support, n_support, manifold, out):
    """The topology test of Ju et al. on nodes of ``size`` cells.

    Parameters
    ----------
    code : (ni, nj, nk) uint8
    lower : (n, 3) int64
        Lower corners of the nodes (grid indices).
    size : int, even
    support : (27, 8) int64, n_support : (27,) int64
        For sample ``t`` (offsets ``(t // 9, t // 3 % 3, t % 3)`` in half
        sizes), the samples at the corners of the smallest edge, face or
        node that holds it inside (itself for a corner).
    manifold : (256,) bool
        :data:`~volvis_ref.contour.octree_dc.MANIFOLD_PATTERN`.
    out : (n,) bool, written
        No unusable sample among the 27, a manifold corner pattern, and
        every non-corner sample's sign equal to one of its support's.
    """
    half = size // 2
    s = np.empty(27, dtype=np.int64)
    for r in range(lower.shape[0]):
        ok = True
        for t in range(27):
            v = code[lower[r, 0] + (t // 9) * half, lower[r, 1] + (t // 3 % 3) * half,
                     lower[r, 2] + (t % 3) * half]
            if v == BAD:
                ok = False
            s[t] = v
        if ok:
            pattern = 0
            for c in range(8):
                t = 18 * (c >> 2 & 1) + 6 * (c >> 1 & 1) + 2 * (c & 1)
                pattern |= s[t] << c
            ok = manifold[pattern]
        if ok:
            for t in range(27):
                if n_support[t] == 1:
                    continue
                hit = False
                for q in range(n_support[t]):
                    if s[support[t, q]] == s[t]:
                        hit = True
                ok = ok and hit
        out[r] = ok
