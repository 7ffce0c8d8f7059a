"""Assignment "grids" (lesson 01): grid points, cells, point location, barycentric
coordinates."""

from __future__ import annotations

import numpy as np

import volvis_ref as vr
from autograder import compare
from autograder.assignments import Assignment, Task, case, hidden_case, random_case, tuple_of


def _uniform_points(shape, spacing, origin):
    return vr.grids.UniformGrid(shape, spacing=spacing, origin=origin).points


def _quad_cells(shape):
    return vr.grids.UniformGrid(shape).cells


def _locate_rectilinear(axes, points):
    cell_id, local = vr.grids.RectilinearGrid(axes).locate(points)
    cells_shape = tuple(len(a) - 1 for a in axes)
    cell = np.full((len(cell_id), len(axes)), -1, dtype=np.int64)
    inside = cell_id >= 0
    if np.any(inside):
        cell[inside] = np.stack(np.unravel_index(cell_id[inside], cells_shape), axis=1)
    local = np.array(local, dtype=np.float64)
    local[~inside] = np.nan
    return cell, local


def _barycentric(triangles, points):
    """Barycentric weights by Cramer's rule (volvis_ref has no public function for it)."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    e1, e2, q = b - a, c - a, points - a
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    w1 = (q[:, 0] * e2[:, 1] - q[:, 1] * e2[:, 0]) / det
    w2 = (e1[:, 0] * q[:, 1] - e1[:, 1] * q[:, 0]) / det
    return np.stack([1.0 - w1 - w2, w1, w2], axis=1)


def _random_triangles(rng, n, scale=1.0, offset=0.0):
    tri = rng.uniform(-1, 1, (n, 3, 2)) * scale + offset
    # keep well-shaped triangles only, so the reference is well conditioned
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    return tri[area > 0.2 * scale * scale][: max(1, n // 2)]


def _inside_points(rng, tri):
    w = rng.dirichlet(np.ones(3), len(tri))
    return np.einsum("nk,nkd->nd", w, tri)


def _uniform_grid(rng, shape):
    return dict(shape=tuple(int(n) for n in shape),
                spacing=tuple(rng.uniform(0.05, 2.0, len(shape))),
                origin=tuple(rng.uniform(-10.0, 10.0, len(shape))))


def _long_axis_2d(rng):
    """A 2D grid with one short and one long axis (which one is random)."""
    shape = [int(rng.integers(2, 4)), int(rng.integers(12, 30))]
    return _uniform_grid(rng, shape[::-1] if rng.random() < 0.5 else shape)


def _random_axes(rng, sizes):
    """Strictly increasing, unevenly spaced axes."""
    return [np.cumsum(rng.uniform(0.1, 2.0, n)) + rng.uniform(-5.0, 5.0) for n in sizes]


def _first_grid_line_and_nan(rng):
    """Points on the first grid line of an axis (inside), NaN coordinates (outside)."""
    axes = _random_axes(rng, rng.integers(3, 7, 2))
    lo = np.array([a[0] for a in axes])
    hi = np.array([a[-1] for a in axes])
    n = int(rng.integers(5, 10))
    points = lo + rng.uniform(0.0, 1.0, (n, 2)) * (hi - lo)
    on_first = rng.integers(0, 2, n)
    points[np.arange(n), on_first] = lo[on_first]
    points[0] = lo  # the first corner, and a corner on the first and last lines
    points[1] = [lo[0], hi[1]]
    nan_rows = np.concatenate([[2], rng.choice(np.arange(3, n), int(rng.integers(1, 3)),
                                               replace=False)])
    points[nan_rows, rng.integers(0, 2, len(nan_rows))] = np.nan
    return dict(axes=axes, points=points[rng.permutation(n)])


def _on_interior_grid_lines(rng):
    """Points on interior grid lines (they start the cell above), on the first and
    last lines, and outside on either side, on axes of different lengths."""
    axes = _random_axes(rng, [int(rng.integers(4, 8)), int(rng.integers(3, 6))])
    n = int(rng.integers(8, 16))
    points = np.column_stack([rng.uniform(a[0], a[-1], n) for a in axes])
    for r in range(n):
        a = int(rng.integers(0, 2))
        points[r, a] = axes[a][int(rng.integers(0, len(axes[a])))]
    k = int(rng.integers(0, 2))
    points[0, k] = axes[k][0] - rng.uniform(0.01, 2.0)
    points[1, k] = axes[k][-1] + rng.uniform(0.01, 2.0)
    return dict(axes=axes, points=points[rng.permutation(n)])


_NONUNIFORM = [np.array([0.0, 0.5, 2.0, 2.25, 4.0]), np.array([-1.0, 0.0, 3.0])]

ASSIGNMENT = Assignment(
    "grids", lesson="01", title="Grids: points, cells and point location", tasks=[
        Task("uniform_points(shape, spacing, origin)", reference=_uniform_points,
             compare=compare.ROUNDING, cases=[
            case("1D", shape=(4,), spacing=(0.5,), origin=(1.0,)),
            case("2D, C order", shape=(3, 2), spacing=(1.0, 1.0), origin=(0.0, 0.0)),
            case("2D, integer spacing and origin", shape=(2, 4), spacing=(3, 1),
                 origin=(-2, 5)),
            case("3D anisotropic", shape=(2, 3, 4), spacing=(1.0, 0.5, 2.0),
                 origin=(-1.0, 0.0, 10.0)),
            hidden_case("2D long axis", make=_long_axis_2d),
            hidden_case("3D, random sizes", make=lambda rng: _uniform_grid(
                rng, rng.integers(2, 7, 3))),
        ], hint="point of index (i, j, k) is origin + (i, j, k) * spacing; the last index "
                "varies fastest (np.meshgrid(..., indexing='ij'))"),
        Task("quad_cells(shape)", reference=_quad_cells, compare=compare.EXACT, cases=[
            case("one cell", shape=(2, 2)),
            case("3 x 4 points", shape=(3, 4)),
            case("2 x 5 points", shape=(2, 5)),
            hidden_case("n x 2 or 2 x n points", make=lambda rng: (lambda n: dict(
                shape=(n, 2) if rng.random() < 0.5 else (2, n)))(int(rng.integers(3, 300)))),
            hidden_case("random sizes", make=lambda rng: dict(
                shape=tuple(int(n) for n in rng.integers(3, 80, 2)))),
        ], hint="point id = i * nj + j; corners (i, j), (i+1, j), (i+1, j+1), (i, j+1); "
                "int64"),
        Task("locate_rectilinear(axes, points)", reference=_locate_rectilinear,
             compare=tuple_of(compare.EXACT, compare.arrays(rtol=1e-9, atol=1e-12)),
             points=2.0, cases=[
            case("1D, inside", axes=[np.array([0.0, 1.0, 3.0, 6.0])],
                 points=[[0.5], [1.5], [5.0], [0.0]]),
            case("on interior grid lines: the cell above",
                 axes=[np.array([0.0, 1.0, 3.0, 6.0])],
                 points=[[1.0], [3.0], [6.0], [0.0], [2.0]]),
            case("2D on grid lines, outside on either side", axes=_NONUNIFORM,
                 points=[[0.5, 0.0], [2.0, 3.0], [2.25, -1.0], [-0.01, 0.0], [4.01, 0.0],
                         [1.0, -1.01], [1.0, 3.01], [4.0, 0.0]]),
            case("2D non-uniform", axes=_NONUNIFORM,
                 points=[[0.25, -0.5], [2.1, 1.0], [3.0, 2.5], [1.0, 0.5]]),
            case("on the last grid line", axes=_NONUNIFORM,
                 points=[[4.0, 3.0], [4.0, -0.5], [0.25, 3.0]]),
            case("outside -> -1 and NaN", axes=_NONUNIFORM,
                 points=[[-0.1, 0.0], [1.0, 3.5], [4.5, 5.0], [1.0, 1.0]]),
            hidden_case("3D random", make=lambda rng: dict(
                axes=[np.sort(rng.choice(np.arange(0.0, 10.0, 0.125), n, replace=False))
                      for n in rng.integers(3, 8, 3)],
                points=rng.uniform(-1.0, 11.0, (60, 3)))),
            hidden_case("first grid line and NaN", make=_first_grid_line_and_nan),
            hidden_case("interior grid lines, outside on either side",
                        make=_on_interior_grid_lines),
        ], hint="np.searchsorted(axis, x, side='right') - 1 per axis (a point on an interior "
                "grid line starts the cell above it); clip the cell index to [0, n - 2] so "
                "the last grid line belongs to the last cell; a row is outside if any "
                "coordinate is"),
        Task("barycentric(triangles, points)", reference=_barycentric,
             compare=compare.arrays(rtol=1e-9, atol=1e-9), cases=[
            case("the vertices", triangles=np.array([[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]] * 3),
                 points=[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]),
            case("centroid", triangles=np.array([[[0.0, 0.0], [3.0, 0.0], [0.0, 3.0]],
                                                 [[1.0, 1.0], [2.0, 4.0], [-1.0, 2.0]]]),
                 points=[[1.0, 1.0], [2.0 / 3.0, 7.0 / 3.0]]),
            random_case("random inside", seed=21, make=lambda rng: (lambda tri: dict(
                triangles=tri, points=_inside_points(rng, tri)))(
                    _random_triangles(rng, 40))),
            hidden_case("outside: negative weights", make=lambda rng: (lambda tri: dict(
                triangles=tri, points=rng.uniform(-3, 3, (len(tri), 2))))(
                    _random_triangles(rng, 40))),
            hidden_case("far from the origin", make=lambda rng: (lambda tri: dict(
                triangles=tri, points=_inside_points(rng, tri)))(
                    _random_triangles(rng, 40, scale=10.0,
                                      offset=rng.uniform(500.0, 2000.0, 2)
                                      * rng.choice([-1.0, 1.0], 2)))),
        ], hint="solve p = a + w1 (b - a) + w2 (c - a) for w1, w2 (Cramer's rule); "
                "w0 = 1 - w1 - w2"),
    ],
)
