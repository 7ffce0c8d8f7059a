"""Interpolation inside the cells of an unstructured grid.

Triangles and tetrahedra interpolate linearly with barycentric coordinates:
a point with barycentric coordinates ``(l0, l1, ..., ld)`` (non-negative,
summing to 1) gets ``sum(l_v * f_v)`` over the cell's corners. Quads and
hexahedra interpolate bilinearly/trilinearly in their parametric coordinates
``(r, s[, t])`` in ``[0, 1]^d``, with corner weights in VTK order
(``(1-r)(1-s), r(1-s), rs, (1-r)s`` for a quad; the same times ``(1-t)`` for
corners 0..3 of a hexahedron and times ``t`` for corners 4..7).
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import parallel_kernel, prange
from volvis_ref._validate import as_array, as_points, describe
from volvis_ref.interpolate._domain import as_fill

__all__ = ["barycentric"]

_SIMPLEX = 0
_QUAD = 1
_HEXAHEDRON = 2
_CODES = {"triangle": _SIMPLEX, "tetra": _SIMPLEX, "quad": _QUAD, "hexahedron": _HEXAHEDRON}


@parallel_kernel
def _cell_kernel(values, cells, cell_id, local, code, fill):
    """Interpolate point ``values`` inside located cells.

    Parameters
    ----------
    values : (n_points,) float32 or float64
    cells : (m, c) int64, corner point ids in VTK order
    cell_id : (n,) int64, -1 outside
    local : (n, d) float64, barycentric coordinates of corners 1..d (simplex)
        or parametric coordinates (quad, hexahedron)
    code : int, ``_SIMPLEX``, ``_QUAD`` or ``_HEXAHEDRON``
    fill : float

    Returns
    -------
    (n,) float64
    """
    n = cell_id.shape[0]
    d = local.shape[1]
    out = np.empty(n)
    for p in prange(n):
        c = cell_id[p]
        if c < 0:
            out[p] = fill
            continue
        if code == 0:
            lam0 = 1.0
            acc = 0.0
            for v in range(d):
                lam0 -= local[p, v]
                acc += local[p, v] * values[cells[c, v + 1]]
            out[p] = acc + lam0 * values[cells[c, 0]]
        elif code == 1:
            r = local[p, 0]
            s = local[p, 1]
            out[p] = ((1.0 - r) * (1.0 - s) * values[cells[c, 0]]
                      + r * (1.0 - s) * values[cells[c, 1]]
                      + r * s * values[cells[c, 2]]
                      + (1.0 - r) * s * values[cells[c, 3]])
        else:
            r = local[p, 0]
            s = local[p, 1]
            t = local[p, 2]
            bottom = ((1.0 - r) * (1.0 - s) * values[cells[c, 0]]
                      + r * (1.0 - s) * values[cells[c, 1]]
                      + r * s * values[cells[c, 2]]
                      + (1.0 - r) * s * values[cells[c, 3]])
            top = ((1.0 - r) * (1.0 - s) * values[cells[c, 4]]
                   + r * (1.0 - s) * values[cells[c, 5]]
                   + r * s * values[cells[c, 6]]
                   + (1.0 - r) * s * values[cells[c, 7]])
            out[p] = (1.0 - t) * bottom + t * top
    return out


def barycentric(values, points, *, grid, fill_value=np.nan):
    """Interpolate values given at the points of an unstructured grid.

    Parameters
    ----------
    values : (grid.n_points,) array_like of float
        One value per grid point. NaN allowed (see Notes).
    points : (n, d) array_like of float
        Query positions, ``d = grid.ndim``. Must be finite.
    grid : UnstructuredGrid, keyword-only
        Triangles or quads (2D), tetrahedra or hexahedra (3D).
    fill_value : float, optional, keyword-only
        Result for points in no cell. Default NaN.

    Returns
    -------
    (n,) float64
        Triangles/tetrahedra: ``sum(l_v * values[cell[v]])`` with the
        barycentric coordinates of the point (``l0 = 1 - l1 - ... - ld``);
        quads/hexahedra: the bilinear/trilinear combination of the corners in
        the point's parametric coordinates (VTK corner order). The cell is
        the one ``grid.locate`` reports (the lowest id on shared faces; the
        interpolant is continuous across them for conforming meshes).

    Raises
    ------
    ValueError, TypeError
        ``grid`` not an ``UnstructuredGrid``, ``values`` of the wrong length,
        points of the wrong width or not finite; the message names the
        parameter.

    Notes
    -----
    Exact for linear functions on every cell type (and for bilinear/trilinear
    functions on parallelogram quads and parallelepiped hexahedra). A NaN
    value propagates to every point in the cells that use it.

    See Also
    --------
    volvis_ref.grids.UnstructuredGrid.locate, trilinear, idw
    """
    from volvis_ref.grids import UnstructuredGrid

    if not isinstance(grid, UnstructuredGrid):
        raise TypeError(f"grid must be a volvis_ref.grids.UnstructuredGrid, got {describe(grid)}")
    vals = as_array(values, name="values", ndim=1, dtype=None, allow_nan=True)
    if vals.shape[0] != grid.n_points:
        raise ValueError(f"values must hold one value per grid point ({grid.n_points}), "
                         f"got {describe(vals)}")
    pts = as_points(points, name="points", dim=grid.ndim)
    fill = as_fill(fill_value)
    cell_id, local = grid.locate(pts)
    cells = np.ascontiguousarray(grid.cells, dtype=np.int64)
    return _cell_kernel(vals, cells, np.ascontiguousarray(cell_id, dtype=np.int64),
                        np.ascontiguousarray(local, dtype=np.float64), _CODES[grid.cell_type],
                        fill)
