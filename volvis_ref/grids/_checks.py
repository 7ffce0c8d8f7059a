"""Cell validity kernels: orientation and degeneracy of every cell, without copies.

A cell is *valid* when its map from parametric space is invertible:

* simplex (triangle, tetrahedron): ``det([v1 - v0, ..., vd - v0])`` is not
  (nearly) zero;
* quad, hexahedron: the Jacobian determinant of the bilinear/trilinear map,
  taken at each of its ``2 ** d`` corners, is not (nearly) zero and has the
  same sign at all of them (a convex quad; a hexahedron that is not twisted).

"Nearly zero" means ``|det| <= rel * L ** d``, ``L`` the largest extent of the
cell's bounding box. The kernels return one ``int8`` per cell: ``+1`` or
``-1`` (the orientation) for valid cells, ``0`` for invalid ones.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import kernel
from volvis_ref._validate import read_only

#: Relative threshold on Jacobian determinants (see the module docstring).
DEGENERACY = 1e-12


@kernel
def _corner_of(bits0, bits1, bits2):
    """VTK corner number of the corner with parametric bits ``(b0, b1, b2)``."""
    return bits2 * 4 + bits1 * 2 + (bits0 ^ bits1)


@kernel
def _extent_power(points, ids, n, d):
    ext = 0.0
    for a in range(d):
        lo = points[ids[0], a]
        hi = lo
        for v in range(1, n):
            x = points[ids[v], a]
            lo = min(lo, x)
            hi = max(hi, x)
        ext = max(ext, hi - lo)
    return ext ** d


@kernel
def _det(m, d):
    if d == 2:
        return m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    return (m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1])
            - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
            + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]))


@kernel
def _simplex_sign(points, ids, d, rel, jac):
    for a in range(d):
        for b in range(d):
            jac[a, b] = points[ids[b + 1], a] - points[ids[0], a]
    det = _det(jac, d)
    tiny = rel * _extent_power(points, ids, d + 1, d)
    if det > tiny:
        return 1
    if det < -tiny:
        return -1
    return 0


@kernel
def _box_sign(points, ids, d, rel, jac):
    n = 1 << d
    tiny = rel * _extent_power(points, ids, n, d)
    sign = 0
    for v in range(n):
        bits = ((v ^ (v >> 1)) & 1, (v >> 1) & 1, (v >> 2) & 1)
        for b in range(d):
            b0 = bits[0]
            b1 = bits[1]
            b2 = bits[2]
            if b == 0:
                hi = _corner_of(1, b1, b2)
                lo = _corner_of(0, b1, b2)
            elif b == 1:
                hi = _corner_of(b0, 1, b2)
                lo = _corner_of(b0, 0, b2)
            else:
                hi = _corner_of(b0, b1, 1)
                lo = _corner_of(b0, b1, 0)
            for a in range(d):
                jac[a, b] = points[ids[hi], a] - points[ids[lo], a]
        det = _det(jac, d)
        if det > tiny:
            s = 1
        elif det < -tiny:
            s = -1
        else:
            return 0
        if sign == 0:
            sign = s
        elif s != sign:
            return 0
    return sign


@kernel
def _cell_orientation(points, cells, simplex, rel):
    """Orientation of every cell of an explicit connectivity list.

    Parameters
    ----------
    points : (n, d) float64
    cells : (m, c) int64
        Corner ids, VTK order; ``c = d + 1`` for simplices, ``2 ** d`` otherwise.
    simplex : bool
        Whether the cells are simplices.
    rel : float
        Relative degeneracy threshold.

    Returns
    -------
    (m,) int8
        +1/-1 for valid cells, 0 for degenerate or inverted ones.
    """
    m = cells.shape[0]
    d = points.shape[1]
    out = np.empty(m, dtype=np.int8)
    jac = np.empty((3, 3))
    for c in range(m):
        if simplex:
            out[c] = _simplex_sign(points, cells[c], d, rel, jac)
        else:
            out[c] = _box_sign(points, cells[c], d, rel, jac)
    return out


@kernel
def _lattice_orientation(points, shape, rel):
    """Orientation of every cell of a structured grid (cells in C order).

    Parameters
    ----------
    points : (prod(shape), d) float64
        Points in C order of their lattice index.
    shape : (d,) int64
        Points per lattice axis, ``d`` in {2, 3}.
    rel : float

    Returns
    -------
    (prod(shape - 1),) int8
    """
    d = shape.shape[0]
    n0 = shape[0]
    n1 = shape[1]
    n2 = shape[2] if d == 3 else 1
    c2 = n2 - 1 if d == 3 else 1
    m = (n0 - 1) * (n1 - 1) * c2
    out = np.empty(m, dtype=np.int8)
    jac = np.empty((3, 3))
    ids = np.empty(1 << d, dtype=np.int64)
    for c in range(m):
        k = c % c2
        j = (c // c2) % (n1 - 1)
        i = c // (c2 * (n1 - 1))
        for v in range(1 << d):
            di = (v ^ (v >> 1)) & 1
            dj = (v >> 1) & 1
            dk = (v >> 2) & 1
            ids[v] = ((i + di) * n1 + (j + dj)) * n2 + (k + dk)
        out[c] = _box_sign(points, ids, d, rel, jac)
    return out


def cell_orientation(points: np.ndarray, cells: np.ndarray, *, simplex: bool) -> np.ndarray:
    """(m,) int8 orientation (+1, -1) of each cell, 0 where degenerate or inverted."""
    return _cell_orientation(read_only(points), read_only(cells), bool(simplex), DEGENERACY)


def lattice_orientation(points: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """(prod(shape - 1),) int8 orientation of each cell of a structured grid."""
    return _lattice_orientation(read_only(points), read_only(np.asarray(shape, dtype=np.int64)),
                                DEGENERACY)
