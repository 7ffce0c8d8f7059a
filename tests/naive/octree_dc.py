"""Slow, obviously-correct twins of octree dual contouring.

* :func:`naive_qef_solve`: the QEF of explicit planes, solved with
  ``numpy.linalg.svd`` of the matrix of normals (the library solves from
  the summed ``A^T A``, ``A^T b``, ``b^T b`` with a Jacobi eigen-solver) and
  its residual summed plane by plane.
* :func:`naive_manifold` and :func:`naive_topology_safe`: the sign tests,
  with ``scipy.ndimage.label`` for connectivity and the edges, faces and
  centre of a node spelled out one by one.
* :func:`naive_leaves`: the simplified octree, built top-down by recursion
  over boxes, each node carrying the list of its planes (no sums).
* :func:`naive_quads`: the polygons, found without the octree's procedures:
  every bipolar edge of the fine grid, mapped through "which leaf holds
  this cell" to the leaves around it.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy import ndimage

from tests.naive.dual_contouring import EDGES, _hermite, _usable, naive_qef


def naive_qef_solve(points, normals, svd_tol, lower=None, upper=None):
    """``(x, E(x))``: the truncated-SVD minimiser about the mass point,
    clamped to ``[lower, upper]`` if given, and the residual there."""
    points = np.asarray(points, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    x = naive_qef(points, normals, svd_tol)
    if lower is not None:
        x = np.clip(x, lower, upper)
    error = float(sum((n @ (x - p)) ** 2 for p, n in zip(points, normals)))
    return x, error


def naive_manifold(signs):
    """True when the positive corners of a 2 x 2 x 2 sign block are
    face-connected (6-connectivity) and so are the negative ones."""
    s = np.asarray(signs, dtype=bool)
    for part in (s, ~s):
        if part.any() and ndimage.label(part)[1] != 1:
            return False
    return True


def naive_topology_safe(block):
    """The test of Ju et al. on a 3 x 3 x 3 block of signs of one node."""
    s = np.asarray(block, dtype=bool)
    if not naive_manifold(s[::2, ::2, ::2]):
        return False
    ends = (0, 2)
    for a in range(3):  # 12 edges: midpoint vs its two ends
        for u, w in itertools.product(ends, ends):
            idx = [0, 0, 0]
            others = [b for b in range(3) if b != a]
            idx[others[0]], idx[others[1]] = u, w
            mid, e0, e1 = list(idx), list(idx), list(idx)
            mid[a], e0[a], e1[a] = 1, 0, 2
            if s[tuple(mid)] not in (s[tuple(e0)], s[tuple(e1)]):
                return False
    for a in range(3):  # 6 faces: centre vs its four corners
        for side in ends:
            centre = [1, 1, 1]
            centre[a] = side
            corners = []
            for u, w in itertools.product(ends, ends):
                c = [u, w]
                c.insert(a, side)
                corners.append(s[tuple(c)])
            if s[tuple(centre)] not in corners:
                return False
    return bool(s[1, 1, 1] in s[::2, ::2, ::2].ravel())


def naive_leaves(volume, level, *, gradient, spacing, origin, max_error, svd_tol=0.1,
                 mask=None):
    """Leaves of the simplified octree: a dict ``(i, j, k, size) -> vertex``.

    The octree covers ``2**d`` cells per axis (the smallest power of two
    that holds the grid's cells); cells outside the grid hold nothing.
    """
    f = _usable(volume, mask)
    spacing = np.asarray(spacing, dtype=np.float64)
    origin = np.asarray(origin, dtype=np.float64)
    hermite = _hermite(f, level, gradient, spacing, origin)
    cells = np.array(f.shape) - 1
    side = 1
    while side < cells.max():
        side *= 2

    def planes_of_cell(i, j, k):
        pts, nrm = [], []
        for a, off in EDGES:
            p = (i + off[0], j + off[1], k + off[2])
            if (p, a) in hermite:
                x, g = hermite[(p, a)]
                pts.append(x)
                norm = np.linalg.norm(g) if g is not None else 0.0
                nrm.append(g / norm if np.isfinite(norm) and norm > 0 else np.zeros(3))
        return pts, nrm

    def build(lo, size):
        """('empty' | 'leaf' | 'internal', planes, {box: vertex} of the leaves below)."""
        if np.any(lo >= cells):
            return "empty", None, {}
        if size == 1:
            corner = f[lo[0]:lo[0] + 2, lo[1]:lo[1] + 2, lo[2]:lo[2] + 2]
            if np.isnan(corner).any():
                return "empty", None, {}
            pos = corner >= level
            if pos.all() or not pos.any():
                return "empty", None, {}
            pts, nrm = planes_of_cell(*lo)
            box_lo = origin + lo * spacing
            x, _ = naive_qef_solve(pts, nrm, svd_tol, box_lo, box_lo + spacing)
            kind = "leaf" if naive_manifold(pos) else "internal"
            return kind, (pts, nrm), {(*lo, 1): x}
        half = size // 2
        kinds, planes, below = [], ([], []), {}
        for d in itertools.product((0, 1), repeat=3):
            kind, pl, lv = build(lo + half * np.array(d), half)
            kinds.append(kind)
            below.update(lv)
            if pl is not None:
                planes[0].extend(pl[0])
                planes[1].extend(pl[1])
        if all(k == "empty" for k in kinds):
            return "empty", None, {}
        if "internal" in kinds or np.any(lo + size > cells):
            return "internal", None, below
        block = f[lo[0]:lo[0] + size + 1, lo[1]:lo[1] + size + 1, lo[2]:lo[2] + size + 1]
        if np.isnan(block).any():
            return "internal", None, below
        if not naive_topology_safe(block[::half, ::half, ::half] >= level):
            return "internal", None, below
        box_lo = origin + lo * spacing
        x, error = naive_qef_solve(planes[0], planes[1], svd_tol, box_lo,
                                   box_lo + size * spacing)
        if error > max_error:
            return "internal", None, below
        return "leaf", planes, {(*lo, size): x}

    kind, _, below = build(np.zeros(3, dtype=np.int64), side)
    return below


def naive_quads(volume, level, leaves, *, mask=None):
    """Oriented quads (or triangles, as lists of 3) of leaf indices.

    ``leaves`` is an (n, 4) array of leaf boxes (lower corner, size): every
    bipolar edge of the fine grid whose four cells lie in leaves gives the
    leaves around it in the order of the uniform method's quads
    (``p - e_b - e_c, p - e_c, p, p - e_b``, reversed when ``p`` is
    negative), consecutive repeats removed; those with fewer than three
    different leaves (the edge lies inside a leaf or a face between two) are
    dropped, and each remaining polygon appears once.
    """
    f = _usable(volume, mask)
    shape = f.shape
    owner = np.full(tuple(np.array(shape) - 1), -1, dtype=np.int64)
    for n, (i, j, k, s) in enumerate(np.asarray(leaves)):
        owner[i:i + s, j:j + s, k:k + s] = n
    out = set()
    for p in itertools.product(*(range(n) for n in shape)):
        for a in range(3):
            q = list(p)
            q[a] += 1
            if q[a] >= shape[a]:
                continue
            f0, f1 = f[p], f[tuple(q)]
            if np.isnan(f0) or np.isnan(f1) or (f0 >= level) == (f1 >= level):
                continue
            b, c = (a + 1) % 3, (a + 2) % 3
            ids = []
            for db, dc in ((1, 1), (0, 1), (0, 0), (1, 0)):
                cell = list(p)
                cell[b] -= db
                cell[c] -= dc
                if min(cell) < 0 or any(cell[x] >= owner.shape[x] for x in range(3)):
                    ids = None
                    break
                ids.append(int(owner[tuple(cell)]))
            if ids is None or min(ids) < 0:
                continue
            if f0 < level:
                ids = ids[::-1]
            poly = [v for r, v in enumerate(ids) if v != ids[(r + 1) % 4]]
            if len(set(poly)) >= 3:
                out.add(_canonical(poly))
    return out


def _canonical(poly):
    """A cyclic sequence rotated to start at its smallest entry (orientation kept)."""
    r = int(np.argmin(poly))
    return tuple(poly[r:] + poly[:r])
