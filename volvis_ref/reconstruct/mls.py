"""Point-set surfaces: the implicit surface of locally weighted planes (MLS)."""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_int, as_points, as_scalar
from volvis_ref.reconstruct import _mls_kernels

__all__ = ["mls_implicit", "mls_project", "mls_surface"]

_MAX_CELLS = 1 << 22


def _check(points, normals, h):
    pts = as_points(points, name="points", dim=3)
    nrm = as_points(normals, name="normals", dim=3)
    if nrm.shape[0] != pts.shape[0]:
        raise ValueError(f"normals must have one row per point ({pts.shape[0]}), "
                         f"got {nrm.shape[0]} rows")
    h = as_scalar(h, name="h", positive=True)
    return pts, nrm, h


def _index(pts, h):
    """Bucket grid of cell size ``>= 3 h`` (larger when the box would need too many cells)."""
    lo = pts.min(axis=0)
    extent = np.ptp(pts, axis=0)
    cell = 3.0 * h
    while np.prod(np.floor(extent / cell) + 1) > _MAX_CELLS:
        cell *= 2.0
    dims = (np.floor(extent / cell) + 1).astype(np.int64)
    order, starts = _mls_kernels._bucket(pts, lo, cell, dims)
    return lo, cell, dims, order, starts


def mls_implicit(points, normals, grid_points, *, h: float) -> np.ndarray:
    """Signed distance to the locally weighted plane (a point-set surface).

    At a query ``x`` the samples within ``3 h`` get Gaussian weights
    ``w_s = exp(-|x - p_s|^2 / h^2)``; their weighted centroid ``a(x)`` and
    normalised weighted mean normal ``n(x)`` define a plane, and
    ``f(x) = n(x) . (x - a(x))``. The surface is ``f = 0``; ``f`` is positive
    on the side the normals point to (outside, for outward normals) and close
    to the signed distance near the surface.

    Parameters
    ----------
    points : (n, 3) array_like of float
        Samples.
    normals : (n, 3) array_like of float
        Oriented normals, one per sample.
    grid_points : (m, 3) array_like of float
        Where to evaluate (any points, not only a grid).
    h : float
        Gaussian width, positive: a few sample spacings.

    Returns
    -------
    (m,) float64
        ``f``; NaN where no sample lies within ``3 h`` (or the weighted
        normals cancel).

    References
    ----------
    Amenta, N., Kil, Y. J. "Defining point-set surfaces", *ACM Transactions
    on Graphics* 23(3), 2004, 264-270, DOI 10.1145/1015706.1015713.
    Alexa, M., Behr, J., Cohen-Or, D., Fleishman, S., Levin, D., Silva, C. T.
    "Computing and rendering point set surfaces", *IEEE TVCG* 9(1), 2003,
    3-15, DOI 10.1109/TVCG.2003.1175093.
    """
    pts, nrm, h = _check(points, normals, h)
    q = as_points(grid_points, name="grid_points", dim=3)
    lo, cell, dims, order, starts = _index(pts, h)
    return _mls_kernels._implicit(q, pts, nrm, order, starts, lo, cell, dims, h)


def mls_project(points, normals, queries, *, h: float, max_iter: int = 20,
                tol: float | None = None) -> np.ndarray:
    """Project points onto the point-set surface by iterated plane projection.

    Repeats ``x <- x - f(x) n(x)`` (see :func:`mls_implicit`; the plane is
    re-fitted at every step) until ``|f(x)| <= tol``.

    Parameters
    ----------
    points, normals : (n, 3) array_like of float
        Samples and their oriented normals.
    queries : (m, 3) array_like of float
        Points to project.
    h : float
        Gaussian width, positive.
    max_iter : int
        Most iterations, >= 1.
    tol : float, optional
        Stop when ``|f| <= tol``; default ``1e-6 h``.

    Returns
    -------
    (m, 3) float64
        Projected points; NaN rows where a query has no sample within ``3 h``
        or does not converge in ``max_iter`` steps.

    References
    ----------
    Amenta, N., Kil, Y. J. "Defining point-set surfaces", *ACM Transactions
    on Graphics* 23(3), 2004, 264-270, DOI 10.1145/1015706.1015713.
    """
    pts, nrm, h = _check(points, normals, h)
    q = as_points(queries, name="queries", dim=3)
    max_iter = as_int(max_iter, name="max_iter", low=1)
    tol = 1e-6 * h if tol is None else as_scalar(tol, name="tol", positive=True)
    lo, cell, dims, order, starts = _index(pts, h)
    return _mls_kernels._project(q, pts, nrm, order, starts, lo, cell, dims, h, max_iter, tol)


def mls_surface(points, normals, *, h: float, resolution: int = 64):
    """The zero set of :func:`mls_implicit`, contoured with marching cubes.

    The grid covers the samples' bounding box enlarged by ``3 h`` on every
    side, with ``resolution`` cells along its longest side and cubic cells.
    Nodes with no sample within ``3 h`` take the signed distance to the plane
    of their nearest sample instead (so the deep inside stays inside).

    Parameters
    ----------
    points, normals : (n, 3) array_like of float
        Samples and their oriented outward normals.
    h : float
        Gaussian width, positive.
    resolution : int
        Cells along the longest side, ``4 <= resolution <= 512``.

    Returns
    -------
    Mesh
        Faces oriented outward (along the normals).
    """
    from scipy.spatial import cKDTree

    from volvis_ref.reconstruct.poisson import _contour

    pts, nrm, h = _check(points, normals, h)
    resolution = as_int(resolution, name="resolution", low=4, high=512)
    lo = pts.min(axis=0) - 3.0 * h
    hi = pts.max(axis=0) + 3.0 * h
    step = float(np.max(hi - lo)) / resolution
    shape = tuple(int(np.ceil((hi[a] - lo[a]) / step)) + 1 for a in range(3))
    axes = [lo[a] + step * np.arange(shape[a]) for a in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    unit = nrm / np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
    f = mls_implicit(pts, unit, grid, h=h)
    missing = np.isnan(f)
    if missing.any():
        _, j = cKDTree(pts).query(grid[missing])
        f[missing] = np.einsum("ij,ij->i", unit[j], grid[missing] - pts[j])
    return _contour(-f.reshape(shape), 0.0, spacing=(step, step, step), origin=lo)
