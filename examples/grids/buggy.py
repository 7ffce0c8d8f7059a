"""A buggy submission of the "grids" assignment, with known mistakes.

Expected score 3.0556 / 5:
- uniform_points: x/y swapped, Fortran order (first index fastest): passes only
  the 1D case (1/6 of 1 point).
- quad_cells: correct (1 point).
- locate_rectilinear: uses side="left" (a point on an interior grid line goes
  to the cell below it, not above) and does not clip, so a point on the first
  grid line is "outside"; fails the five cases with a point on a grid line
  ("1D, inside", "on interior grid lines: the cell above", "2D on grid lines,
  outside on either side", "first grid line and NaN", "interior grid lines,
  outside on either side") (4/9 of 2 points).
- barycentric: correct (1 point).
Total 1/6 + 1 + 8/9 + 1 = 3.0556."""

import numpy as np


def uniform_points(shape, spacing, origin):
    axes = [o + h * np.arange(n) for n, h, o in zip(shape, spacing, origin)]
    grids = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel(order="F") for g in grids], axis=1)  # BUG: first index fastest


def quad_cells(shape):
    ni, nj = shape
    i, j = np.meshgrid(np.arange(ni - 1), np.arange(nj - 1), indexing="ij")
    i, j = i.ravel(), j.ravel()
    return np.stack([i * nj + j, (i + 1) * nj + j, (i + 1) * nj + j + 1, i * nj + j + 1],
                    axis=1).astype(np.int64)


def locate_rectilinear(axes, points):
    points = np.asarray(points, dtype=np.float64)
    n, d = points.shape
    cell = np.empty((n, d), dtype=np.int64)
    local = np.empty((n, d), dtype=np.float64)
    outside = np.zeros(n, dtype=bool)
    for a, axis in enumerate(axes):
        x = points[:, a]
        c = np.searchsorted(axis, x, side="left") - 1  # BUGS: the cell below; axis[0] gives -1
        c = np.minimum(c, len(axis) - 2)
        bad = (c < 0) | ~(x <= axis[-1])
        c = np.where(bad, 0, c)
        cell[:, a] = c
        local[:, a] = (x - axis[c]) / (axis[c + 1] - axis[c])
        outside |= bad
    cell[outside] = -1
    local[outside] = np.nan
    return cell, local


def barycentric(triangles, points):
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    m = np.stack([b - a, c - a], axis=2)
    w12 = np.linalg.solve(m, (points - a)[:, :, None])[:, :, 0]
    return np.column_stack([1.0 - w12.sum(axis=1), w12])
