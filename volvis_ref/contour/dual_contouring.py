"""Dual contouring: one vertex per sign-changing cell, in 2D and 3D."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from volvis_ref._geometry import resolve
from volvis_ref._validate import as_array, as_choice, as_points, as_scalar, describe
from volvis_ref.contour import _ms_kernels
from volvis_ref.contour.marching_squares import _as_mask, _edge_graph, _levels, _polylines, _prepare
from volvis_ref.field import Field

__all__ = ["dual_contouring", "edge_crossings", "EdgeCrossings"]


def dual_contouring(volume, level, *, gradient=None, spacing=None, origin=None, mask=None,
                    svd_tol=0.1, return_quads=False, grid=None, decider=None):
    """Isosurface of a 3D field (or isolines of a 2D one) by dual contouring.

    Every cell whose corners do not all have the same sign gets one vertex,
    placed from the Hermite data of its bipolar edges (crossing points and
    normals); in 3D, the four cells around each bipolar grid edge are joined
    by a quad, in 2D the two cells beside it by a segment.

    Parameters
    ----------
    volume : (ni, nj, nk) or (ni, nj) array_like of float, or Field
        Samples at grid points (a Field brings its own spacing and origin),
        indexed ``[i, j, k]``, at least 2 along every axis; NaN marks
        missing samples, infinity is rejected. A 2D image
        gives the 2D result (:class:`~volvis_ref.mesh.Polylines`, see Notes).
    level : float or sequence of float
        Isovalue(s), finite; with a sequence, a list of results, one per level.
    gradient : (ni, nj, nk, 3) array_like of float, or callable, optional
        The field's gradient ``(df/dx_i, df/dx_j, df/dx_k)`` in physical
        units at the grid points; the normal at a crossing is the gradient
        interpolated linearly along its edge. Or (3D only) a function
        ``gradient(points) -> (m, 3)`` evaluated at the (m, 3) crossing points
        in physical coordinates, for exact Hermite data (e.g. the analytic
        gradient of a signed distance function). Default: central
        differences of ``volume`` in physical units (one-sided at the
        border, as ``np.gradient(volume, *spacing)``), interpolated the same
        way. In 2D the default is no gradient (vertices at the centroid of
        the crossings) and a given one has shape ``(ni, nj, 2)``. A zero or
        NaN gradient gives no plane (the crossing still counts for the mass
        point).
    spacing, origin : float or (3,) array_like of float, optional
        Grid point ``[i, j, k]`` is at ``origin + [i, j, k] * spacing``;
        default: the Field's, or spacing 1 and origin 0. With a Field, an
        explicit value must agree with the field's (else ``ValueError``).
    mask : array_like of bool, the shape of ``volume``, optional
        True where samples may be used; a False sample is treated as NaN.
    svd_tol : float
        In ``(0, 1)``: singular values of the matrix of normals smaller than
        ``svd_tol`` times the largest are dropped (see Notes). Default 0.1.
    return_quads : bool
        3D only: also return the quads, ``(mesh, quads)``.
    grid : volvis_ref.grids.UniformGrid or RectilinearGrid, optional
        Where the samples sit, instead of ``spacing``/``origin``; a
        RectilinearGrid (non-uniform axes) in 2D only.
    decider : {"asymptotic", "midpoint", "low", "high"}, optional
        2D only: how saddle cells link their segments while the polylines
        are joined (default ``"asymptotic"``), as in
        :func:`~volvis_ref.contour.marching_squares`.

    Returns
    -------
    volvis_ref.mesh.Mesh, or (Mesh, (q, 4) int64), or a list of them
        3D: the vertices (one per sign-changing cell whose corners are all
        finite, in C order of the cells, physical coordinates, float64) and
        two triangles per quad (int64). With ``return_quads`` also the
        quads as vertex indices. 2D: a ``Polylines`` of cell vertices
        (see Notes).

    Notes
    -----
    *Signs and crossings.* A sample is positive when its value is ``>=
    level``. A bipolar edge (finite ends of different signs) from its lower
    index end ``p0`` to ``p1`` crosses the level at ``p0 + t (p1 - p0)``,
    ``t = (level - f0) / (f1 - f0)``, the marching-cubes vertex.

    *Vertex (QEF).* A cell's crossings ``p_k`` with unit normals ``n_k``
    define the quadratic error function ``E(x) = sum_k (n_k . (x - p_k))^2``
    [1]_. It is minimised about the mass point ``c`` (the mean of the
    crossings) with a truncated pseudo-inverse:
    ``x = c + sum_l v_l v_l^T A^T (b - A c) / s_l^2`` over the singular
    values ``s_l >= svd_tol * s_1`` of the matrix ``A`` of normals (``v_l``
    its right singular vectors, ``b_k = n_k . p_k``), computed from the
    eigen-decomposition of ``A^T A``. Directions in which the planes do not
    constrain the point (a flat piece: one direction constrained; an edge:
    two) keep the mass point's coordinate, so nearly parallel normals do not
    throw the vertex far away [2]_. The point is then clamped to the cell,
    coordinate by coordinate. Three independent planes meeting inside the
    cell give their corner exactly: sharp features survive.

    *Faces.* For a bipolar edge along axis ``a`` whose four surrounding cells
    all have a vertex, one quad joins those vertices in the order of the
    cells around the edge. Quads are oriented so that their normals
    (right-hand rule on the vertex order, ``cross(v1 - v0, v2 - v0)`` for
    the triangles) point towards the lower values, like marching cubes: the
    surface of a bump of high values faces outwards and encloses a positive
    :meth:`~volvis_ref.mesh.Mesh.volume`. Edges on the border of the grid
    (fewer than four cells) and edges next to a cell with a NaN corner make
    no quad, so the surface is open there. Each quad is split into two
    triangles along its shorter diagonal (the first diagonal on ties).

    *Manifoldness.* Dual contouring does not use a case table, and a cell
    whose corners carry several separate pieces of surface (the ambiguous
    marching-cubes cases, e.g. two diagonally opposite positive corners)
    still gets a single vertex: the pieces meet there, and the mesh is not
    manifold at that vertex (or along an edge). Where the field is resolved
    by the grid (one piece of surface per cell) the mesh is a 2-manifold,
    closed away from the border. Two vertices of a quad can coincide after
    clamping, leaving a triangle of zero area.

    *2D.* In 2D the result is the polylines of the segments' cell vertices,
    joined like marching squares and oriented with the higher values on the
    left; with ``gradient`` the vertex is the QEF point of the lines through
    the crossings (as above), without it the centroid of the crossings. A
    saddle cell is crossed twice, so two lines (or two passes of one) meet
    at its vertex.

    Vertices are independent of the number of numba threads.

    References
    ----------
    .. [1] T. Ju, F. Losasso, S. Schaefer and J. Warren, "Dual contouring of
       Hermite data", ACM Transactions on Graphics 21(3), pp. 339-346, 2002.
       :DOI:`10.1145/566654.566586`
    .. [2] P. Lindstrom, "Out-of-core simplification of large polygonal
       models", Proc. SIGGRAPH 2000, pp. 259-262.
       :DOI:`10.1145/344779.344912`

    See Also
    --------
    surface_nets : the same mesh with vertices at the mass points.
    marching_cubes : the primal method (vertices on the bipolar edges).

    Examples
    --------
    >>> img = np.zeros((3, 3)); img[1, 1] = 2.0
    >>> lines = dual_contouring(img, 1.0)
    >>> lines[0]
    array([[0.75, 0.75],
           [1.25, 0.75],
           [1.25, 1.25],
           [0.75, 1.25],
           [0.75, 0.75]])
    >>> vol = np.zeros((3, 3, 3)); vol[1, 1, 1] = 2.0
    >>> mesh = dual_contouring(vol, 1.0)
    >>> mesh.n_vertices, mesh.n_faces, mesh.euler_characteristic()
    (8, 12, 2)
    """
    ndim = _ndim(volume)
    if ndim == 2:
        if return_quads is not False:
            raise ValueError("return_quads is for 3D volumes; in 2D the result is polylines")
        return _dual_contouring_2d(volume, level, gradient=gradient, spacing=spacing,
                                   origin=origin, grid=grid,
                                   decider="asymptotic" if decider is None else decider,
                                   mask=mask, svd_tol=svd_tol)
    if decider is not None:
        raise ValueError("decider is only used for 2D images (3D dual contouring has "
                         "no case table)")
    return _dual_mesh(volume, level, gradient=gradient, spacing=spacing, origin=origin,
                      grid=grid, mask=mask, svd_tol=svd_tol, return_quads=return_quads,
                      qef=True, smooth=0, func="dual_contouring")


def _ndim(value) -> int:
    """The number of dimensions of an array_like or Field (3 when it cannot be
    told, so that validation reports the problem)."""
    if isinstance(value, (np.ndarray, Field)):
        return value.ndim
    try:
        return int(np.ndim(value))
    except (ValueError, TypeError):
        return 3


def _flag(value, *, name: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {describe(value)}")
    return bool(value)


def _prepare_3d(volume, *, spacing, origin, grid, mask, func):
    """Validated ``(values, spacing, origin, valid, use_valid)`` for the kernels."""
    ndim = _ndim(volume)
    if ndim not in (2, 3):
        raise ValueError(f"volume must have 3 dimensions (or 2 for an image, dual "
                         f"contouring only), got {describe(np.asarray(volume))}")
    # infinity is rejected by the first kernel (one pass instead of several)
    samples = resolve(volume, ndim=3, name="volume", spacing=spacing, origin=origin, grid=grid,
                      dtype=np.float64, func=func)
    valid, use_valid = _as_mask(mask, samples.shape, "volume")
    return samples.values, samples.spacing, samples.origin, valid, use_valid


def _prepare_gradient(gradient, shape):
    """``(grad, mode, function)`` for the edge kernel (a ``GRAD_*`` mode of
    :mod:`~volvis_ref.contour._dc_kernels`)."""
    from volvis_ref.contour import _dc_kernels

    if gradient is None:
        return np.zeros((1, 1, 1, 3)), _dc_kernels.GRAD_CENTRAL, None
    if callable(gradient) and not isinstance(gradient, np.ndarray):
        return np.zeros((1, 1, 1, 3)), _dc_kernels.GRAD_NONE, gradient
    grad = as_array(gradient, name="gradient", ndim=4, dtype=np.float64, allow_nan=True)
    if grad.shape != shape + (3,):
        raise ValueError(f"gradient must have shape {shape + (3,)}, got {describe(grad)}")
    return grad, _dc_kernels.GRAD_GIVEN, None


def _dual_mesh(volume, level, *, gradient, spacing, origin, grid, mask, svd_tol, return_quads,
               qef, smooth, func):
    """The shared pipeline of :func:`dual_contouring` (3D) and :func:`surface_nets`."""
    from volvis_ref.contour import _dc_kernels

    values, sp, org, valid, use_valid = _prepare_3d(volume, spacing=spacing, origin=origin,
                                                    grid=grid, mask=mask, func=func)
    levels, many = _levels(level)
    tol = as_scalar(svd_tol, name="svd_tol")
    if not 0.0 < tol < 1.0:
        raise ValueError(f"svd_tol must be in (0, 1), got {tol}")
    return_quads = _flag(return_quads, name="return_quads")
    if qef:
        grad, mode, function = _prepare_gradient(gradient, values.shape)
    else:
        grad, mode, function = np.zeros((1, 1, 1, 3)), _dc_kernels.GRAD_NONE, None
    ni, nj, _ = values.shape
    code = np.empty(values.shape, dtype=np.uint8)
    n_inf = np.empty(ni, dtype=np.int64)
    results = []
    for lev in levels:
        m, n_cells, cell_start, keys, cell_keys, vertices, _, _ = _hermite_cells(
            values, lev, valid, use_valid, code, n_inf, org, sp, grad, mode, function, qef, tol)
        quads = np.empty((m, 4), dtype=np.int64)
        _dc_kernels._quads(code, keys, cell_keys, n_cells, cell_start, quads)
        quads = np.ascontiguousarray(quads[quads[:, 0] >= 0])
        if smooth:
            vertices = _smooth(vertices, cell_keys, values.shape, org, sp, quads, smooth)
        results.append(_assemble(vertices, quads, return_quads))
    return results if many else results[0]


def _bipolar_edges(values, lev, valid, use_valid, code, n_inf, org, sp, grad, mode, function):
    """Signs, and the bipolar edges with their crossings and gradients (the Hermite data).

    Writes the sample codes into ``code``; returns ``(crossings, n_cells)``: a
    :data:`~volvis_ref.contour._dc_kernels.Crossings` and the sign-changing
    cells per grid row.
    """
    from volvis_ref.contour import _dc_kernels

    ni, nj, _ = values.shape
    _dc_kernels._codes(values, lev, valid, use_valid, code, n_inf)
    if n_inf.any():
        first = tuple(int(k) for k in np.argwhere(np.isinf(values))[0])
        raise ValueError(f"volume contains infinite values (first at index {first})")
    n_edges = np.empty((ni, nj), dtype=np.int64)
    n_cells = np.empty((ni, nj), dtype=np.int64)
    _dc_kernels._count(code, n_edges, n_cells)
    m = int(n_edges.sum())
    crossings = _dc_kernels.Crossings(n_edges, _exclusive_cumsum(n_edges),
                                      np.empty(m, dtype=np.int64), np.empty((m, 3)),
                                      np.empty((m, 3)))
    _dc_kernels._edges(values, code, lev, org, sp, grad, mode, crossings.n_edges,
                       crossings.start, crossings.keys, crossings.points,
                       crossings.gradients)
    if function is not None and m:
        got = function(crossings.points.copy())
        gradients = as_array(got, name="gradient(points)", ndim=2, dtype=np.float64,
                             allow_nan=True)
        if gradients.shape != (m, 3):
            raise ValueError(f"gradient(points) must return an array of shape {(m, 3)} "
                             f"(one gradient per crossing), got {describe(gradients)}")
        crossings = crossings._replace(gradients=gradients)
    return crossings, n_cells


def _hermite_cells(values, lev, valid, use_valid, code, n_inf, org, sp, grad, mode, function,
                   qef, tol):
    """Signs, edge crossings with their gradients, and one vertex per sign-changing cell.

    The first half of uniform and octree dual contouring. Returns ``(m, n_cells,
    cell_start, keys, cell_keys, vertices, points, gradients)``: the number of
    crossings, the cells per row and their offsets, each crossing's edge key, each
    cell's key and vertex (the QEF minimiser when ``qef``, else the centroid of the
    crossings), and the crossings with their gradients (the Hermite data).
    """
    from volvis_ref.contour import _dc_kernels

    crossings, n_cells = _bipolar_edges(values, lev, valid, use_valid, code, n_inf, org, sp,
                                        grad, mode, function)
    cells = _dc_kernels.Cells(n_cells, _exclusive_cumsum(n_cells))
    n = int(n_cells.sum())
    cell_keys = np.empty(n, dtype=np.int64)
    vertices = np.empty((n, 3), dtype=np.float64)
    _dc_kernels._cell_vertices(code, org, sp, crossings, cells, _dc_kernels.EDGE_LOWER, qef, tol,
                               cell_keys, vertices)
    return (crossings.keys.shape[0], n_cells, cells.start, crossings.keys, cell_keys, vertices,
            crossings.points, crossings.gradients)


def _exclusive_cumsum(counts):
    """Exclusive prefix sum of a 2D count array in C order (same shape)."""
    flat = counts.reshape(-1)
    out = np.zeros(flat.shape[0], dtype=np.int64)
    np.cumsum(flat[:-1], out=out[1:])
    return out.reshape(counts.shape)


def _cell_lower(cell_keys, shape, origin, spacing):
    """(n, 3) lower corners of the cells ``(i (nj-1) + j) (nk-1) + k``."""
    idx = np.stack(np.unravel_index(cell_keys, (shape[0] - 1, shape[1] - 1, shape[2] - 1)),
                   axis=1)
    return origin + idx * spacing


def _smooth(vertices, cell_keys, shape, origin, spacing, quads, n_iter):
    from volvis_ref.contour import _dc_kernels

    n = vertices.shape[0]
    if n == 0 or quads.shape[0] == 0:
        return vertices
    a = quads.reshape(-1)
    b = np.roll(quads, -1, axis=1).reshape(-1)
    pairs = np.unique(np.concatenate([np.stack([a, b], 1), np.stack([b, a], 1)]), axis=0)
    start = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(pairs[:, 0], minlength=n), out=start[1:])
    lower = _cell_lower(cell_keys, shape, origin, spacing)
    out = np.empty_like(vertices)
    _dc_kernels._smooth(vertices, lower, spacing, start, np.ascontiguousarray(pairs[:, 1]),
              np.int64(n_iter), out)
    return out


def _triangles(vertices, quads):
    """Two triangles per quad, split along the shorter diagonal (orientation kept)."""
    from volvis_ref.contour import _dc_kernels

    faces = np.empty((2 * quads.shape[0], 3), dtype=np.int64)
    _dc_kernels._triangulate(vertices, quads, faces)
    return faces


def _assemble(vertices, quads, return_quads):
    from volvis_ref.mesh import Mesh

    mesh = Mesh(vertices, _triangles(vertices, quads))
    return (mesh, quads) if return_quads else mesh


def _dual_contouring_2d(image, level, *, gradient, spacing, origin, grid, decider, mask,
                        svd_tol):
    """The 2D case of :func:`dual_contouring` (polylines of cell vertices)."""
    if gradient is not None and callable(gradient) and not isinstance(gradient, np.ndarray):
        raise TypeError("gradient must be an (ni, nj, 2) array for a 2D image (a function "
                        "is accepted in 3D only)")
    values, ax0, ax1, valid, use_valid = _prepare(image, spacing=spacing, origin=origin,
                                                  grid=grid, mask=mask, name="volume",
                                                  func="dual_contouring")
    code = _ms_kernels.DECIDERS[as_choice(decider, tuple(_ms_kernels.DECIDERS), name="decider")]
    tol = as_scalar(svd_tol, name="svd_tol")
    if not 0.0 < tol < 1.0:
        raise ValueError(f"svd_tol must be in (0, 1), got {tol}")
    if gradient is None:
        grad = np.zeros((1, 1, 2), dtype=np.float64)
        use_grad = False
    else:
        grad = as_array(gradient, name="gradient", ndim=3, dtype=np.float64, allow_nan=True)
        if grad.shape != values.shape + (2,):
            raise ValueError(f"gradient must have shape {values.shape + (2,)}, got "
                             f"{describe(grad)}")
        use_grad = True
    levels, many = _levels(level)
    results = []
    for lev in levels:
        pos, succ, has_pred, seg_cell = _edge_graph(values, lev, ax0, ax1, valid, use_valid,
                                                    code)
        dc = np.empty_like(pos)
        _ms_kernels._dc_points(values, lev, ax0, ax1, grad, use_grad, tol, succ, seg_cell, dc)
        points, offsets, closed, _ = _ms_kernels._join(dc, succ, has_pred, True)
        results.append(_polylines(points, offsets, closed))
    return results if many else results[0]


def qef_vertex(points, normals, *, svd_tol=0.1):
    """The vertex dual contouring puts in a cell: the minimiser of the QEF.

    The quadratic error function ``E(x) = sum_k (n_k . (x - p_k))^2`` of the
    planes through the crossing points ``p_k`` with normals ``n_k`` (made unit
    length; a zero normal contributes no plane), minimised about the mass
    point ``c`` of the points with a truncated pseudo-inverse: directions whose
    singular value of the normal matrix is below ``svd_tol`` times the largest
    are left at ``c`` (a flat or edge-like cell does not send its vertex far
    along the free directions).

    Parameters
    ----------
    points : (m, 3) array_like of float
        The crossings of the cell's edges with the surface, finite, m >= 1.
    normals : (m, 3) array_like of float
        The surface normal at each crossing (any length), finite.
    svd_tol : float, optional
        Relative singular-value cut-off in (0, 1). Default 0.1, as
        :func:`dual_contouring`.

    Returns
    -------
    (3,) float64
        The vertex: ``c`` plus the kept directions' least-squares step.

    Examples
    --------
    Three planes meeting at a box corner give the corner, wherever on the
    planes the crossings are:

    >>> import numpy as np
    >>> from volvis_ref.contour import qef_vertex
    >>> p = np.array([[0.2, 0.5, 0.1], [0.7, 0.3, 0.9], [0.4, 0.8, 0.3]])
    >>> n = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    >>> bool(np.allclose(qef_vertex(p, n), [0.4, 0.3, 0.1]))
    True
    """
    from volvis_ref.contour import _dc_kernels

    pts = as_points(points, name="points", dim=3)
    nrm = as_points(normals, name="normals", dim=3)
    if nrm.shape != pts.shape:
        raise ValueError(f"normals must have the shape of points {pts.shape}, "
                         f"got {describe(nrm)}")
    tol = as_scalar(svd_tol, name="svd_tol")
    if not 0.0 < tol < 1.0:
        raise ValueError(f"svd_tol must be in (0, 1), got {tol}")
    length = np.linalg.norm(nrm, axis=1, keepdims=True)
    unit = np.where(length > 0, nrm / np.where(length > 0, length, 1.0), 0.0)
    out = np.empty(3)
    _dc_kernels._qef_point(np.ascontiguousarray(pts), np.ascontiguousarray(unit), pts.shape[0], tol,
                 np.empty((3, 3)), np.empty((3, 3)), out)
    return out


class EdgeCrossings(NamedTuple):
    """The bipolar grid edges of a 3D field and their level crossings: :func:`edge_crossings`.

    Edge ``r`` runs from grid point ``lower[r]`` to ``lower[r] + e_axis[r]``.
    """

    #: (m, 3) int64: grid index ``[i, j, k]`` of each edge's lower end.
    lower: np.ndarray
    #: (m,) int64: the axis (0, 1 or 2) each edge runs along.
    axis: np.ndarray
    #: (m, 3) float64: where each edge crosses the level, physical coordinates.
    points: np.ndarray
    #: (m, 3) float64: the field's gradient there.
    gradients: np.ndarray


def edge_crossings(volume, level, *, gradient=None, spacing=None, origin=None, mask=None,
                   grid=None):
    """The bipolar grid edges of a 3D field, their crossings and gradients: Hermite data.

    The data dual contouring places its vertices from: every grid edge whose
    two end samples have different signs, the point where it crosses the
    level and the gradient of the field there.

    Parameters
    ----------
    volume : (ni, nj, nk) array_like of float, or Field
        Samples at grid points, indexed ``[i, j, k]``, at least 2 along every
        axis (a Field brings its own spacing and origin); NaN marks missing
        samples, infinity is rejected.
    level : float
        The isovalue, finite.
    gradient : (ni, nj, nk, 3) array_like of float, or callable, optional
        As in :func:`dual_contouring`: the gradient at the grid points
        (interpolated linearly along each edge), or a function
        ``gradient(points) -> (m, 3)`` evaluated at the crossings. Default:
        central differences of ``volume`` in physical units (one-sided at the
        border, as ``np.gradient(volume, *spacing)``), interpolated the same
        way; NaN where a sample it needs is missing or masked out.
    spacing, origin : float or (3,) array_like of float, optional
        Grid point ``[i, j, k]`` is at ``origin + [i, j, k] * spacing``;
        default: the Field's, or spacing 1 and origin 0.
    mask : (ni, nj, nk) array_like of bool, optional
        True where samples may be used; a False sample is treated as NaN.
    grid : volvis_ref.grids.UniformGrid, optional
        Where the samples sit, instead of ``spacing``/``origin``.

    Returns
    -------
    EdgeCrossings
        A named tuple ``(lower, axis, points, gradients)``: the lower end
        ``(m, 3)`` int64 and axis ``(m,)`` int64 of every bipolar edge, in C
        order of the lower end and then by axis, the crossing point ``(m, 3)``
        float64 (physical) and the gradient there ``(m, 3)`` float64.

    Notes
    -----
    A sample is positive when its value is ``>= level``; an edge is bipolar
    when both its samples are usable (finite, not masked out) and of
    different signs. It crosses the level at ``p0 + t (p1 - p0)``, ``t =
    (level - f0) / (f1 - f0)`` from the lower end ``p0`` (exactly an end
    whose value is the level), the marching-cubes vertex; the gradient there
    is ``(1 - t) g0 + t g1`` from the gradients ``g0, g1`` at the ends.

    See Also
    --------
    dual_contouring : places one vertex per cell from these crossings.
    qef_vertex : the vertex of one cell from its crossings and normals.

    Examples
    --------
    One positive corner of a cell: its three edges are bipolar, crossed
    half-way.

    >>> import numpy as np
    >>> from volvis_ref.contour import edge_crossings
    >>> vol = np.zeros((2, 2, 2)); vol[0, 0, 0] = 1.0
    >>> crossings = edge_crossings(vol, 0.5)
    >>> crossings.lower
    array([[0, 0, 0],
           [0, 0, 0],
           [0, 0, 0]])
    >>> crossings.axis
    array([0, 1, 2])
    >>> crossings.points
    array([[0.5, 0. , 0. ],
           [0. , 0.5, 0. ],
           [0. , 0. , 0.5]])
    >>> crossings.gradients[0]
    array([-1. , -0.5, -0.5])
    """
    values, sp, org, valid, use_valid = _prepare_3d(volume, spacing=spacing, origin=origin,
                                                    grid=grid, mask=mask, func="edge_crossings")
    level = as_scalar(level, name="level")
    grad, mode, function = _prepare_gradient(gradient, values.shape)
    code = np.empty(values.shape, dtype=np.uint8)
    n_inf = np.empty(values.shape[0], dtype=np.int64)
    crossings, _ = _bipolar_edges(values, level, valid, use_valid, code, n_inf, org, sp, grad,
                                  mode, function)
    lin, axis = np.divmod(crossings.keys, 3)
    lower = np.stack(np.unravel_index(lin, values.shape), axis=1).astype(np.int64)
    # a copy: gradients returned by a ``gradient`` function may be the caller's own array
    return EdgeCrossings(lower, axis, crossings.points, np.array(crossings.gradients))
