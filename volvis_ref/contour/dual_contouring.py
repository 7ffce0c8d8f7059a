"""Dual contouring: one vertex per sign-changing cell (2D for now)."""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_array, as_choice, as_scalar, describe
from volvis_ref.contour._ms_kernels import DECIDERS, _dc_points, _join
from volvis_ref.contour.marching_squares import _edge_graph, _levels, _polylines, _prepare

__all__ = ["dual_contouring"]


def dual_contouring(image, level, *, gradient=None, spacing=None, origin=None, grid=None,
                    decider="asymptotic", mask=None, svd_tol=0.1):
    """Isolines of a 2D field by dual contouring.

    Every cell whose corners do not all have the same sign gets one vertex;
    the vertices of the two cells sharing a bipolar grid edge are joined by
    a segment.

    Parameters
    ----------
    image : (ni, nj) array_like of float
        Samples at grid points, indexed ``[i, j]``, at least 2 x 2; NaN marks
        missing samples, infinity is rejected.
    level : float or sequence of float
        Isovalue(s); with a sequence, a list of results, one per level.
    gradient : (ni, nj, 2) array_like of float, optional
        The field's gradient ``(df/dx_i, df/dx_j)`` at the grid points, in
        physical units (e.g. ``np.stack(np.gradient(image, *spacing), -1)``).
        When given, each cell's vertex is the least-squares point of the
        lines through its edge crossings perpendicular to the interpolated
        gradient (see Notes); otherwise it is the centroid of the crossings.
    spacing, origin : (2,) array_like of float, optional
        Uniform grid geometry; default spacing ``(1, 1)``, origin ``(0, 0)``.
    grid : volvis_ref.grids.RectilinearGrid, optional
        Non-uniform axes instead of ``spacing``/``origin`` (not with them).
    decider : {"asymptotic", "midpoint", "low", "high"}
        How a cell with four bipolar edges links them while the polylines are
        joined, as in :func:`marching_squares` (it does not move vertices).
    mask : (ni, nj) array_like of bool, optional
        True where samples may be used; cells with a False or NaN corner get
        no vertex.
    svd_tol : float
        Singular values of the normal matrix smaller than ``svd_tol`` times the
        largest are dropped (so nearly parallel normals leave the vertex at
        the centroid along their common line). In ``(0, 1)``; default 0.1.

    Returns
    -------
    volvis_ref.mesh.Polylines, or list of Polylines
        Joined polylines of cell vertices ``[i, j]`` in physical coordinates,
        oriented like :func:`marching_squares` (higher values on the left,
        ``i`` to the right and ``j`` up). Every segment crosses one bipolar
        grid edge, from the cell that the marching-squares contour leaves to
        the one it enters.

    Notes
    -----
    The polylines follow the marching-squares contour cell by cell: where
    the marching-squares line runs through cells ``c1, c2, ..., cn``, the dual
    line runs through their vertices. A saddle cell (four bipolar edges) is
    crossed twice, so two polylines (or two passes of one) meet at its single
    vertex: in 2D the dual contour is not a 1-manifold there. Border edges
    and edges next to a skipped cell make no segment, so an open line ends
    at the vertex of the last cell inside; a line with a single vertex (a
    contour crossing one border cell only) is dropped, and consecutive
    equal vertices (possible after clamping) are merged.

    With ``gradient``, each crossing ``p_k`` (as in marching squares) gets
    the unit normal ``n_k`` interpolated linearly between the edge's end
    gradients, and the vertex minimises ``sum_k (n_k . (x - p_k))^2``. The
    2 x 2 system is solved about the centroid ``c`` of the crossings with a
    truncated SVD, ``x = c + sum_{s_l > svd_tol s_1} v_l v_l^T A^T (b - A c)
    / s_l^2``, and then clamped to the cell, so a corner between two edges is
    recovered while straight pieces stay put [1]_.

    References
    ----------
    .. [1] T. Ju, F. Losasso, S. Schaefer and J. Warren, "Dual contouring of
       Hermite data", ACM Transactions on Graphics 21(3), pp. 339-346, 2002.
       :DOI:`10.1145/566654.566586`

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
    """
    values, ax0, ax1, valid, use_valid = _prepare(image, spacing=spacing, origin=origin,
                                                  grid=grid, mask=mask)
    code = DECIDERS[as_choice(decider, tuple(DECIDERS), name="decider")]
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
        _dc_points(values, lev, ax0, ax1, grad, use_grad, tol, succ, seg_cell, dc)
        points, offsets, closed, _ = _join(dc, succ, has_pred, True)
        results.append(_polylines(points, offsets, closed))
    return results if many else results[0]
