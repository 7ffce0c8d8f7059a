"""Surface nets: the dual-contouring mesh with vertices at the mass points."""

from __future__ import annotations

from volvis_ref._validate import as_int
from volvis_ref.contour.dual_contouring import _dual_mesh

__all__ = ["surface_nets"]


def surface_nets(volume, level, *, spacing=None, origin=None, mask=None, smooth=0,
                 return_quads=False, grid=None):
    """Isosurface of a 3D field by surface nets.

    The topology of :func:`~volvis_ref.contour.dual_contouring` (one vertex
    per sign-changing cell, one quad per bipolar edge between four cells),
    but each vertex is the mass point (centroid) of its cell's edge
    crossings, so no gradient is needed and sharp features are rounded off.

    Parameters
    ----------
    volume : (ni, nj, nk) array_like of float, or Field
        Samples at grid points (a Field brings its own spacing and origin),
        indexed ``[i, j, k]``, at least 2 along every axis; NaN marks
        missing samples, infinity is rejected.
    level : float or sequence of float
        Isovalue(s), finite; with a sequence, a list of results.
    spacing, origin : float or (3,) array_like of float, optional
        Grid point ``[i, j, k]`` is at ``origin + [i, j, k] * spacing``;
        default: the Field's, or spacing 1 and origin 0. With a Field, an
        explicit value must agree with the field's (else ``ValueError``).
    mask : (ni, nj, nk) array_like of bool, optional
        True where samples may be used; a False sample is treated as NaN.
    smooth : int, >= 0
        Iterations of Laplacian smoothing constrained to the cells: each
        vertex moves to the mean of its neighbours along the quads' sides
        (positions of the previous iteration), then is clamped to its cell
        [2]_. Default 0: the mass points.
    grid : volvis_ref.grids.UniformGrid, optional
        Where the samples sit, instead of ``spacing``/``origin``.
    return_quads : bool
        Also return the (q, 4) int64 quads, ``(mesh, quads)``.

    Returns
    -------
    volvis_ref.mesh.Mesh, or (Mesh, (q, 4) int64), or a list of them
        Vertices in C order of their cells, physical coordinates (float64);
        faces and orientation exactly those of :func:`dual_contouring`
        (normals towards lower values, quads split along the shorter
        diagonal). A vertex always lies in its cell.

    Notes
    -----
    The crossing on a bipolar edge from ``p0`` (lower index) to ``p1`` is
    ``p0 + t (p1 - p0)`` with ``t = (level - f0) / (f1 - f0)``; a sample is
    positive when its value is ``>= level``. Being an average of points on
    the cell's edges, the mass point is inside the cell, and smoothing keeps
    it there. The manifoldness caveat of dual contouring applies: a cell
    holding several pieces of surface gets one vertex, where they meet.

    References
    ----------
    .. [1] S. F. F. Gibson, "Constrained elastic surface nets: generating
       smooth surfaces from binary segmented data", MICCAI 1998, LNCS 1496,
       pp. 888-898. :DOI:`10.1007/BFb0056277`
    .. [2] T. Ju, F. Losasso, S. Schaefer and J. Warren, "Dual contouring of
       Hermite data", ACM Transactions on Graphics 21(3), 2002.
       :DOI:`10.1145/566654.566586`

    Examples
    --------
    >>> import numpy as np
    >>> vol = np.zeros((3, 3, 3)); vol[1, 1, 1] = 2.0
    >>> mesh = surface_nets(vol, 1.0)
    >>> mesh.vertices[0].round(4)
    array([0.8333, 0.8333, 0.8333])
    """
    n_iter = as_int(smooth, name="smooth", low=0)
    return _dual_mesh(volume, level, gradient=None, spacing=spacing, origin=origin, grid=grid,
                      mask=mask, svd_tol=0.1, return_quads=return_quads, qef=False,
                      smooth=n_iter, func="surface_nets")
