"""Normals of a point cloud by principal component analysis of its neighbourhoods."""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import parallel_kernel, prange
from volvis_ref._validate import as_int, as_points

__all__ = ["estimate_normals"]


@parallel_kernel
def _neighborhood_covariances(points, neighbors):
    """Covariance matrices of the neighbourhoods of every point.

    Parameters
    ----------
    points : (n, 3) float64
    neighbors : (n, k) int64
        Indices into ``points`` (each row includes the point itself).

    Returns
    -------
    (n, 3, 3) float64
        ``(1/k) sum_j (p_j - c)(p_j - c)ᵀ`` with ``c`` the neighbourhood mean.
    """
    n, k = neighbors.shape
    out = np.empty((n, 3, 3))
    for i in prange(n):
        c0 = 0.0
        c1 = 0.0
        c2 = 0.0
        for a in range(k):
            j = neighbors[i, a]
            c0 += points[j, 0]
            c1 += points[j, 1]
            c2 += points[j, 2]
        c0 /= k
        c1 /= k
        c2 /= k
        s00 = 0.0
        s01 = 0.0
        s02 = 0.0
        s11 = 0.0
        s12 = 0.0
        s22 = 0.0
        for a in range(k):
            j = neighbors[i, a]
            d0 = points[j, 0] - c0
            d1 = points[j, 1] - c1
            d2 = points[j, 2] - c2
            s00 += d0 * d0
            s01 += d0 * d1
            s02 += d0 * d2
            s11 += d1 * d1
            s12 += d1 * d2
            s22 += d2 * d2
        out[i, 0, 0] = s00 / k
        out[i, 0, 1] = s01 / k
        out[i, 0, 2] = s02 / k
        out[i, 1, 0] = s01 / k
        out[i, 1, 1] = s11 / k
        out[i, 1, 2] = s12 / k
        out[i, 2, 0] = s02 / k
        out[i, 2, 1] = s12 / k
        out[i, 2, 2] = s22 / k
    return out


def estimate_normals(points, *, k: int = 16) -> np.ndarray:
    """Unit normals of a point cloud from its ``k`` nearest neighbours (PCA).

    The normal at a point is the eigenvector of the smallest eigenvalue of the
    covariance of its ``k`` nearest neighbours (the point included): the
    direction in which the neighbourhood is thinnest, i.e. the normal of the
    least-squares plane through them.

    The **sign is arbitrary**: ``n`` and ``-n`` fit equally well, and this
    function makes no attempt to orient them consistently (it returns what
    the eigen-solver gives, which depends only on the neighbourhood, so the
    same input always gives the same output). Orient them afterwards, for
    example towards the scanner or with ``volvis_ref.reconstruct.orient_normals``.

    Parameters
    ----------
    points : (n, 3) array_like of float
        Finite coordinates, ``n >= 3``.
    k : int
        Neighbourhood size, ``3 <= k``; clipped to ``n``.

    Returns
    -------
    (n, 3) float64
        Unit vectors. Where a neighbourhood is degenerate (all points equal)
        the normal is still a unit vector but meaningless.

    References
    ----------
    Hoppe, H., DeRose, T., Duchamp, T., McDonald, J., Stuetzle, W. "Surface
    reconstruction from unorganized points", *SIGGRAPH* 1992, 71-78,
    DOI 10.1145/133994.134011.
    """
    from volvis_ref.registration.neighbors import NeighborIndex

    pts = as_points(points, name="points", dim=3, min_points=3)
    k = as_int(k, name="k", low=3)
    k = min(k, pts.shape[0])
    _, idx = NeighborIndex(pts)._query(pts, k, np.inf)
    cov = _neighborhood_covariances(pts, np.ascontiguousarray(idx))
    _, vecs = np.linalg.eigh(cov)
    normals = np.ascontiguousarray(vecs[:, :, 0])
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)
