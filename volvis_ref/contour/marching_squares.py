"""Marching squares: isolines of a 2D scalar field sampled on a grid."""

from __future__ import annotations

import numpy as np

from volvis_ref._geometry import RECTILINEAR, resolve
from volvis_ref._validate import as_choice, as_scalar, describe
from volvis_ref.contour import _ms_kernels, tables

__all__ = ["marching_squares"]


def _levels(level):
    """``(levels, many)``: a list of finite floats and whether a sequence was given."""
    if isinstance(level, (str, bytes)):
        raise TypeError(f"level must be a real number or a sequence of them, got {describe(level)}")
    if np.ndim(level) == 0:
        return [as_scalar(level, name="level")], False
    arr = np.asarray(level)
    if arr.ndim != 1:
        raise ValueError(f"level must be a number or a 1D sequence of numbers, got {describe(arr)}")
    if arr.shape[0] == 0:
        raise ValueError("level must hold at least one isovalue, got an empty sequence")
    out = [as_scalar(v.item() if isinstance(v, np.generic) else v, name=f"level[{k}]")
           for k, v in enumerate(arr.tolist() if arr.dtype != object else list(arr))]
    return out, True


def _prepare(image, *, spacing, origin, grid, mask, name="image", func="marching_squares"):
    """Validated ``(values, ax0, ax1, valid, use_valid)`` for the 2D kernels.

    ``image`` may be a Field; where its samples sit is decided by
    :func:`volvis_ref._geometry.resolve` (uniform or rectilinear grids).
    """
    # Infinity is rejected by the first kernel (one pass instead of several).
    samples = resolve(image, ndim=2, name=name, spacing=spacing, origin=origin, grid=grid,
                      dtype=np.float64, rectilinear=True, func=func)
    values = samples.values
    shape = values.shape
    if samples.kind == RECTILINEAR:
        ax0, ax1 = samples.axes
    else:
        ax0 = samples.origin[0] + np.arange(shape[0], dtype=np.float64) * samples.spacing[0]
        ax1 = samples.origin[1] + np.arange(shape[1], dtype=np.float64) * samples.spacing[1]
    valid, use_valid = _as_mask(mask, shape, name)
    return values, ax0, ax1, valid, use_valid


def _as_mask(mask, shape, name):
    """``(valid, use_valid)``: a bool array of ``shape`` (one flag per grid point)."""
    if mask is None:
        return np.ones((1,) * len(shape), dtype=np.bool_), False
    valid = np.asarray(mask)
    if valid.dtype != np.bool_:
        raise TypeError(f"mask must be an array of bool, got {describe(valid)}")
    if valid.shape != shape:
        raise ValueError(f"mask must have the shape of {name} {shape}, got {describe(valid)}")
    return np.ascontiguousarray(valid), True


def _edge_graph(values, level, ax0, ax1, valid, use_valid, decider_code):
    """Run the two cell kernels: ``(pos, succ, has_pred, seg_cell)``."""
    ni = values.shape[0]
    n_axis1 = np.empty(ni, dtype=np.int64)
    n_axis0 = np.empty(ni, dtype=np.int64)
    width = -(-values.shape[1] // _ms_kernels.WORD) * _ms_kernels.WORD
    pair_code = np.empty((ni - 1, width), dtype=np.uint8)
    n_inf = np.empty(ni, dtype=np.int64)
    _ms_kernels._count_bipolar(values, level, n_axis1, n_axis0, pair_code, n_inf)
    if n_inf.any():
        first = tuple(int(k) for k in np.argwhere(np.isinf(values))[0])
        raise ValueError(f"image contains infinite values (first at index {first})")
    per_row = n_axis1 + n_axis0
    row_start = np.zeros(ni, dtype=np.int64)
    np.cumsum(per_row[:-1], out=row_start[1:])
    base1 = row_start
    base0 = row_start + n_axis1
    nv = int(per_row.sum())
    pos = np.empty((nv, 2), dtype=np.float64)
    succ = np.full(nv, -1, dtype=np.int64)
    has_pred = np.zeros(nv, dtype=np.uint8)
    seg_cell = np.empty(nv, dtype=np.int64)
    _ms_kernels._ms_cells(values, level, pair_code, pair_code.view(np.uint64),
                          _ms_kernels.Axes(ax0, ax1), valid, use_valid,
                          _ms_kernels.RowIds(base1, base0),
                          _ms_kernels.SegmentTable(np.asarray(tables.SEGMENTS),
                                                   np.asarray(tables.N_SEGMENTS)),
                          decider_code, _ms_kernels.EdgeGraph(pos, succ, has_pred, seg_cell))
    return pos, succ, has_pred, seg_cell


def _polylines(points, offsets, closed):
    from volvis_ref.mesh import Polylines

    lines = np.split(points, offsets[1:-1]) if closed.shape[0] else []
    return Polylines(lines, closed=closed, dim=2)


def marching_squares(image, level, *, spacing=None, origin=None, grid=None,
                     decider="asymptotic", mask=None):
    """Isolines of a 2D scalar field by marching squares.

    Parameters
    ----------
    image : (ni, nj) array_like of float, or Field
        Samples at grid points (a Field brings its own spacing and origin),
        indexed ``[i, j]``, at least 2 x 2. Integers and booleans are
        converted to float64. NaN marks missing samples (see Notes); infinity
        is rejected.
    level : float or sequence of float
        Isovalue, or several isovalues (then a list of results, one per
        level, in the same order). Must be finite.
    spacing : float or (2,) array_like of float, optional
        Grid spacing along ``i`` and ``j``, positive; default: the Field's,
        or ``(1, 1)``.
    origin : float or (2,) array_like of float, optional
        Physical position of ``image[0, 0]``; default: the Field's, or
        ``(0, 0)``. With a Field, an explicit spacing or origin must agree
        with the field's (else ``ValueError`` naming both).
    grid : volvis_ref.grids.UniformGrid or RectilinearGrid, optional
        A 2D grid with one axis per image axis (for non-uniform spacing).
        Grid point ``(i, j)`` is at ``(grid.axes[0][i], grid.axes[1][j])``.
        Not allowed together with ``spacing`` or ``origin``.
    decider : {"asymptotic", "midpoint", "low", "high"}
        How the two saddle cases (5 and 10: diagonally opposite corners of
        the same sign) are resolved, see Notes.
    mask : (ni, nj) array_like of bool, optional
        True where the samples may be used; cells with a False corner are
        skipped like cells touching NaN.

    Returns
    -------
    volvis_ref.mesh.Polylines, or list of Polylines
        Maximal polylines with points ``[i, j]`` in physical coordinates
        (float64). Closed lines end on their first point (repeated) and are
        flagged in ``.closed``. With a sequence of levels, one ``Polylines``
        per level.

    Notes
    -----
    *Signs.* A grid point is positive when its value is ``>= level``, the
    rule of [1]_ (fig. 2.4) used throughout volvis.

    *Vertices.* Every bipolar grid edge (one positive, one negative end)
    holds exactly one isoline vertex at ``p0 + t (p1 - p0)`` with
    ``t = (level - f0) / (f1 - f0)``, ``p0`` being the end with the lower
    index. A vertex lies exactly on ``p0`` when ``f0 == level`` (exactly on
    ``p1`` when ``f1 == level``). Several edge vertices may then coincide on
    one grid point; a polyline passes through such a point once (equal
    consecutive points are merged, so there are no zero-length segments and
    no gaps). A polyline left with a single distinct point (an isolated grid
    point at the level with only negative neighbours) is dropped.

    *Topology.* Segments are taken from a 16-case table derived from these
    sign rules (:mod:`volvis_ref.contour.tables`) and joined through their
    shared edge vertices into maximal polylines; each vertex is used by two
    segments, or one at the border of the grid or of a skipped region.
    Where several vertices coincide on a grid point at the level, lines may
    touch there.

    *Orientation.* Walking along a polyline, higher values (the positive
    side) are on the left when the ``[i, j]`` plane is drawn with ``i``
    to the right and ``j`` up: for a step ``d`` and the gradient ``g`` of the
    field, ``d[0] * g[1] - d[1] * g[0] > 0``. This is
    ``skimage.measure.find_contours(..., positive_orientation="high")``.
    Closed lines therefore run counter-clockwise around maxima.

    *Saddles.* In cases 5 and 10 the positive corners are either joined
    (the isoline cuts off the two negative corners) or separated:

    - ``"asymptotic"`` (default): the decider of Nielson and Hamann [2]_.
      The bilinear interpolant of the cell has the saddle value
      ``(f00 f11 - f01 f10) / (f00 + f11 - f01 - f10)``; the positive
      corners are joined when it is ``>= level``, the choice that matches the
      topology of the bilinear interpolant. A saddle value exactly equal to
      the level counts as positive (joined), like grid points. The test is
      evaluated as the equivalent, cancellation-free sign of
      ``(f00 - L)(f11 - L) - (f10 - L)(f01 - L)``.
    - ``"midpoint"``: joined when the mean of the four corners is ``>= level``.
    - ``"low"``: never joined (the negative, low-valued corners are
      connected); the same topology as ``find_contours(fully_connected="low")``.
    - ``"high"``: always joined; as ``find_contours(fully_connected="high")``.

    *Missing data.* Cells with a NaN corner or a corner where ``mask`` is
    False are skipped: no segments are made there, and a contour reaching
    such a cell ends there as an open line.

    The result does not depend on the number of numba threads. Lines are
    ordered: open ones first, then closed ones, each group by the row-major
    position of its first edge.

    References
    ----------
    .. [1] R. Wenger, *Isosurfaces: Geometry, Topology, and Algorithms*,
       CRC Press, 2013, chapter 2. :DOI:`10.1201/b15025`
    .. [2] G. M. Nielson and B. Hamann, "The asymptotic decider: resolving
       the ambiguity in marching cubes", Proc. IEEE Visualization '91,
       pp. 83-91, 1991. :DOI:`10.1109/VISUAL.1991.175782`

    Examples
    --------
    >>> img = np.zeros((3, 3)); img[1, 1] = 2.0
    >>> lines = marching_squares(img, 1.0)
    >>> len(lines), bool(lines.closed[0])
    (1, True)
    >>> lines[0]
    array([[0.5, 1. ],
           [1. , 0.5],
           [1.5, 1. ],
           [1. , 1.5],
           [0.5, 1. ]])
    """
    values, ax0, ax1, valid, use_valid = _prepare(image, spacing=spacing, origin=origin,
                                                  grid=grid, mask=mask)
    code = _ms_kernels.DECIDERS[as_choice(decider, tuple(_ms_kernels.DECIDERS), name="decider")]
    levels, many = _levels(level)
    results = []
    for lev in levels:
        pos, succ, has_pred, _ = _edge_graph(values, lev, ax0, ax1, valid, use_valid, code)
        points, offsets, closed, _ = _ms_kernels._join(pos, succ, has_pred, False)
        results.append(_polylines(points, offsets, closed))
    return results if many else results[0]
