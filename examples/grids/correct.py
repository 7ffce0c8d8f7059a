"""A correct submission of the "grids" assignment (lesson 01), plain NumPy."""

import numpy as np


def uniform_points(shape, spacing, origin):
    axes = [o + h * np.arange(n) for n, h, o in zip(shape, spacing, origin)]
    grids = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1).astype(np.float64)


def quad_cells(shape):
    ni, nj = shape
    i, j = np.meshgrid(np.arange(ni - 1), np.arange(nj - 1), indexing="ij")
    i, j = i.ravel(), j.ravel()
    ids = lambda a, b: a * nj + b  # noqa: E731
    return np.stack([ids(i, j), ids(i + 1, j), ids(i + 1, j + 1), ids(i, j + 1)],
                    axis=1).astype(np.int64)


def locate_rectilinear(axes, points):
    points = np.asarray(points, dtype=np.float64)
    n, d = points.shape
    cell = np.empty((n, d), dtype=np.int64)
    local = np.empty((n, d), dtype=np.float64)
    outside = np.zeros(n, dtype=bool)
    for a, axis in enumerate(axes):
        x = points[:, a]
        # side="right": a point on an interior grid line starts the cell above it
        c = np.clip(np.searchsorted(axis, x, side="right") - 1, 0, len(axis) - 2)
        cell[:, a] = c
        local[:, a] = (x - axis[c]) / (axis[c + 1] - axis[c])
        outside |= ~((x >= axis[0]) & (x <= axis[-1]))
    cell[outside] = -1
    local[outside] = np.nan
    return cell, local


def barycentric(triangles, points):
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    m = np.stack([b - a, c - a], axis=2)  # (n, 2, 2): columns are the edges
    w12 = np.linalg.solve(m, (points - a)[:, :, None])[:, :, 0]
    return np.column_stack([1.0 - w12.sum(axis=1), w12])
