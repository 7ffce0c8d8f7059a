"""Slow, obviously-correct twins of 3D dual contouring and surface nets.

Plain Python loops over cells and edges; the QEF is solved with
``numpy.linalg.svd`` of the matrix of normals itself (the kernels use a
Jacobi eigen-decomposition of ``A^T A``), so the two agree only if both are
right.
"""

from __future__ import annotations

import numpy as np

# cell corner offsets of the lower ends of the 12 edges: axis e // 4, the other
# two offsets (in increasing axis order) (e % 4) // 2 and e % 2
EDGES = [(a, tuple(int(x) for x in np.insert([(r // 2), (r % 2)], a, 0)))
         for a in range(3) for r in range(4)]


def _usable(volume, mask):
    f = np.array(volume, dtype=np.float64)
    if mask is not None:
        f[~np.asarray(mask)] = np.nan
    return f


def naive_crossing(f0, f1, level):
    """Parameter t of the crossing from the lower end (exact at ends on the level)."""
    if f0 == level:
        return 0.0
    if f1 == level:
        return 1.0
    return (level - f0) / (f1 - f0)


def naive_qef(points, normals, svd_tol):
    """Least-squares point of the planes (p_k, n_k) about the mass point,
    with singular values below ``svd_tol`` times the largest dropped."""
    points = np.asarray(points, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    c = points.mean(axis=0)
    if not np.any(normals):
        return c
    b = np.einsum("ij,ij->i", normals, points - c)
    u, s, vt = np.linalg.svd(normals, full_matrices=False)
    x = c.copy()
    for k in range(s.shape[0]):
        if s[k] > 0 and s[k] >= svd_tol * s[0]:
            x += vt[k] * (u[:, k] @ b) / s[k]
    return x


def _bipolar(f, level, p, q):
    a, b = f[p], f[q]
    return not (np.isnan(a) or np.isnan(b)) and (a >= level) != (b >= level)


def _hermite(f, level, gradient, spacing, origin):
    """Dict edge (lower end, axis) -> (crossing point, gradient there)."""
    shape = f.shape
    if gradient is None:
        grad = np.stack(np.gradient(f, *spacing), axis=-1)
    elif callable(gradient):
        grad = None
    else:
        grad = np.asarray(gradient, dtype=np.float64)
    out = {}
    for i in range(shape[0]):
        for j in range(shape[1]):
            for k in range(shape[2]):
                for a in range(3):
                    p = (i, j, k)
                    q = list(p)
                    q[a] += 1
                    q = tuple(q)
                    if q[a] >= shape[a] or not _bipolar(f, level, p, q):
                        continue
                    t = naive_crossing(f[p], f[q], level)
                    x = origin + np.array(p, dtype=np.float64) * spacing
                    x[a] += t * spacing[a]
                    g = None if grad is None else (1 - t) * grad[p] + t * grad[q]
                    out[(p, a)] = (x, g)
    if grad is None and out:
        edges = list(out)
        pts = np.array([out[e][0] for e in edges])
        gs = np.asarray(gradient(pts.copy()), dtype=np.float64)
        out = {e: (pts[r], gs[r]) for r, e in enumerate(edges)}
    return out


def naive_dual_contouring(volume, level, *, gradient=None, spacing=(1.0, 1.0, 1.0),
                          origin=(0.0, 0.0, 0.0), mask=None, svd_tol=0.1, qef=True):
    """``(vertices, quads, cells)`` of dual contouring (``qef=False``: surface nets).

    vertices : (n, 3), one per cell with eight usable corners of both signs, cells in
    C order; quads : (q, 4), one per bipolar edge with four such cells around it,
    edges in C order of the lower end, then by axis; cells : list of cell indices.
    """
    f = _usable(volume, mask)
    spacing = np.asarray(spacing, dtype=np.float64)
    origin = np.asarray(origin, dtype=np.float64)
    hermite = _hermite(f, level, gradient if qef else None, spacing, origin)
    ni, nj, nk = f.shape
    cells = []
    vertices = []
    for i in range(ni - 1):
        for j in range(nj - 1):
            for k in range(nk - 1):
                corner = f[i:i + 2, j:j + 2, k:k + 2]
                if np.isnan(corner).any():
                    continue
                pos = corner >= level
                if pos.all() or not pos.any():
                    continue
                pts, nrm = [], []
                for a, off in EDGES:
                    p = (i + off[0], j + off[1], k + off[2])
                    if (p, a) in hermite:
                        x, g = hermite[(p, a)]
                        pts.append(x)
                        norm = np.linalg.norm(g) if g is not None else 0.0
                        nrm.append(g / norm if np.isfinite(norm) and norm > 0 else np.zeros(3))
                lo = origin + np.array([i, j, k]) * spacing
                if qef:
                    v = np.clip(naive_qef(pts, nrm, svd_tol), lo, lo + spacing)
                else:
                    v = np.mean(pts, axis=0)
                cells.append((i, j, k))
                vertices.append(v)
    index = {c: n for n, c in enumerate(cells)}
    quads = []
    for (p, a) in sorted(hermite, key=lambda e: (e[0], e[1])):
        b, c = (a + 1) % 3, (a + 2) % 3
        around = []
        for db, dc in ((1, 1), (0, 1), (0, 0), (1, 0)):
            cell = list(p)
            cell[b] -= db
            cell[c] -= dc
            around.append(tuple(cell))
        if not all(cl in index for cl in around):
            continue
        ids = [index[cl] for cl in around]
        quads.append(ids if f[p] >= level else ids[::-1])
    vertices = np.array(vertices, dtype=np.float64).reshape(-1, 3)
    quads = np.array(quads, dtype=np.int64).reshape(-1, 4)
    return vertices, quads, cells


def naive_triangles(vertices, quads):
    """Two triangles per quad along the shorter diagonal (the first one on ties)."""
    faces = []
    for a, b, c, d in quads:
        if np.sum((vertices[c] - vertices[a]) ** 2) <= np.sum((vertices[d] - vertices[b]) ** 2):
            faces += [[a, b, c], [a, c, d]]
        else:
            faces += [[a, b, d], [b, c, d]]
    return np.array(faces, dtype=np.int64).reshape(-1, 3)


def naive_surface_nets(volume, level, *, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0),
                       mask=None, smooth=0):
    """``(vertices, quads, cells)`` of surface nets with ``smooth`` iterations of
    neighbour averaging (neighbours along the quads' sides), clamped to the cells."""
    spacing = np.asarray(spacing, dtype=np.float64)
    origin = np.asarray(origin, dtype=np.float64)
    vertices, quads, cells = naive_dual_contouring(volume, level, spacing=spacing,
                                                   origin=origin, mask=mask, qef=False)
    neighbours = [set() for _ in range(vertices.shape[0])]
    for quad in quads:
        for s in range(4):
            u, w = int(quad[s]), int(quad[(s + 1) % 4])
            neighbours[u].add(w)
            neighbours[w].add(u)
    for _ in range(smooth):
        new = vertices.copy()
        for v, nb in enumerate(neighbours):
            if nb:
                lo = origin + np.array(cells[v]) * spacing
                new[v] = np.clip(vertices[sorted(nb)].mean(axis=0), lo, lo + spacing)
        vertices = new
    return vertices, quads, cells
