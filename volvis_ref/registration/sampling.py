"""Thinning a point cloud before registration."""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_points, as_scalar

__all__ = ["voxel_downsample"]


def voxel_downsample(points, voxel_size: float) -> np.ndarray:
    """One point per occupied voxel: the mean of the points that fall in it.

    Voxels are the cells of a grid of spacing ``voxel_size`` anchored at the
    cloud's minimum corner; the output is ordered by voxel (lexicographic in
    the voxel index ``[i, j, k]``), so it does not depend on the input order
    beyond rounding.

    Parameters
    ----------
    points : (n, 3) array_like of float
    voxel_size : float
        > 0.

    Returns
    -------
    (m, 3) float64
        ``m <= n``.
    """
    pts = as_points(points, name="points", dim=3)
    size = as_scalar(voxel_size, name="voxel_size", positive=True)
    cells = np.floor((pts - pts.min(axis=0)) / size).astype(np.int64)
    _, inverse, counts = np.unique(cells, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    out = np.empty((counts.size, 3))
    for d in range(3):
        out[:, d] = np.bincount(inverse, weights=pts[:, d], minlength=counts.size) / counts
    return out
