"""UniformGrid and RectilinearGrid: structure, point location, truths, bad input."""


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.naive.grids import (
    naive_lattice_points,
    naive_locate_axis_aligned,
    naive_structured_cells,
)
from volvis_ref.grids import TOLERANCE, RectilinearGrid, UniformGrid

SHAPES = [(5,), (4, 3), (3, 4, 5), (2, 2, 2)]


def random_axes(shape, seed):
    rng = np.random.default_rng(seed)
    return [np.cumsum(rng.uniform(0.1, 1.0, n)) - 2.0 for n in shape]


def stress_points(axes, n_random=200, seed=0):
    """Grid points, cell centres, points on every grid line, around the tolerance band."""
    rng = np.random.default_rng(seed)
    d = len(axes)
    choices = []
    for ax in axes:
        w0 = ax[1] - ax[0]
        w1 = ax[-1] - ax[-2]
        mids = (ax[:-1] + ax[1:]) / 2
        band = [ax[0] - 0.5 * TOLERANCE * w0, ax[0] - 2 * TOLERANCE * w0,
                ax[-1] + 0.5 * TOLERANCE * w1, ax[-1] + 2 * TOLERANCE * w1,
                ax[0] - 1.0, ax[-1] + 1.0]
        choices.append(np.concatenate([ax, mids, band]))
    picked = np.stack([rng.choice(c, size=400) for c in choices], axis=1)
    lo = np.array([a[0] for a in axes])
    hi = np.array([a[-1] for a in axes])
    random = rng.uniform(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo), size=(n_random, d))
    return np.concatenate([picked, random])


# ---------------------------------------------------------------------------- structure

@pytest.mark.parametrize("shape", SHAPES)
def test_uniform_points_cells_axes(shape):
    spacing = np.arange(1, len(shape) + 1) * 0.5
    origin = -np.arange(len(shape), dtype=float)
    g = UniformGrid(shape, spacing=spacing, origin=origin)
    assert g.ndim == len(shape) and g.shape == shape
    assert g.n_points == np.prod(shape)
    assert g.n_cells == np.prod(np.array(shape) - 1)
    for a, ax in enumerate(g.axes):
        np.testing.assert_array_equal(ax, origin[a] + np.arange(shape[a]) * spacing[a])
        assert ax.dtype == np.float64
    pts = g.points
    assert pts.shape == (g.n_points, len(shape)) and pts.dtype == np.float64
    np.testing.assert_array_equal(pts, naive_lattice_points(g.axes))
    cells = g.cells
    assert cells.dtype == np.int64 and cells.shape == (g.n_cells, 2 ** len(shape))
    np.testing.assert_array_equal(cells, naive_structured_cells(shape))
    np.testing.assert_array_equal(g.bounds, np.stack([origin, origin + (np.array(shape) - 1)
                                                      * spacing], axis=1))
    assert g.cell_type == {1: "segment", 2: "quad", 3: "hexahedron"}[len(shape)]


def test_point_index_is_c_order():
    g = UniformGrid((3, 4, 5), spacing=(1.0, 10.0, 100.0))
    pts = g.points
    i, j, k = 2, 1, 3
    np.testing.assert_array_equal(pts[(i * 4 + j) * 5 + k], [i, 10.0 * j, 100.0 * k])


def test_quad_cells_follow_vtk_order():
    g = UniformGrid((3, 4))
    # cell 0 has lowest corner (0, 0): corners (0,0), (1,0), (1,1), (0,1)
    np.testing.assert_array_equal(g.cells[0], [0, 4, 5, 1])
    np.testing.assert_array_equal(g.cells[1], [1, 5, 6, 2])  # lowest corner (0, 1)


@pytest.mark.parametrize("shape", SHAPES)
def test_rectilinear_structure(shape):
    axes = random_axes(shape, seed=1)
    g = RectilinearGrid(axes)
    assert g.shape == shape and g.ndim == len(shape)
    np.testing.assert_array_equal(g.points, naive_lattice_points(axes))
    np.testing.assert_array_equal(g.cells, naive_structured_cells(shape))
    np.testing.assert_array_equal(g.bounds, [[a[0], a[-1]] for a in axes])
    for a, b in zip(g.axes, axes):
        np.testing.assert_array_equal(a, b)


# ---------------------------------------------------------------------------- locate

@pytest.mark.parametrize("shape", SHAPES)
def test_rectilinear_locate_matches_naive(shape):
    axes = random_axes(shape, seed=2)
    q = stress_points(axes, seed=3)
    cell, local = RectilinearGrid(axes).locate(q)
    want_cell, want_local = naive_locate_axis_aligned(axes, q)
    np.testing.assert_array_equal(cell, want_cell)
    np.testing.assert_allclose(local, want_local, rtol=0, atol=1e-12)
    assert cell.dtype == np.int64 and local.dtype == np.float64
    assert np.isnan(local[cell < 0]).all() and not np.isnan(local[cell >= 0]).any()
    assert ((local[cell >= 0] >= 0) & (local[cell >= 0] <= 1)).all()


@pytest.mark.parametrize("shape", SHAPES)
def test_uniform_locate_matches_naive_and_rectilinear(shape):
    g = UniformGrid(shape, spacing=np.linspace(0.3, 0.7, len(shape)), origin=0.1)
    q = stress_points(g.axes, seed=4)
    cell, local = g.locate(q)
    want_cell, want_local = naive_locate_axis_aligned(g.axes, q)
    np.testing.assert_array_equal(cell, want_cell)
    np.testing.assert_allclose(local, want_local, rtol=0, atol=1e-12)
    r_cell, r_local = RectilinearGrid(g.axes).locate(q)
    np.testing.assert_array_equal(cell, r_cell)
    np.testing.assert_array_equal(local, r_local)


def test_tie_rules():
    # the cell rule of volvis_ref._geometry: an interior grid line starts the cell above it
    g = RectilinearGrid([[0.0, 1.0, 3.0]])
    cell, local = g.locate([[1.0], [3.0], [0.0], [3.0 + 1e-12], [-1e-12], [3.1], [np.nan]])
    np.testing.assert_array_equal(cell, [1, 1, 0, 1, 0, -1, -1])
    np.testing.assert_array_equal(local[:5, 0], [0.0, 1.0, 0.0, 1.0, 0.0])
    assert np.isnan(local[5:]).all()


def test_local_coordinates_reproduce_point():
    axes = random_axes((6, 5, 4), seed=5)
    g = RectilinearGrid(axes)
    q = stress_points(axes, seed=6)
    cell, local = g.locate(q)
    inside = cell >= 0
    low = np.array(np.unravel_index(cell[inside], (5, 4, 3))).T
    for a, ax in enumerate(axes):
        x = ax[low[:, a]] + local[inside, a] * (ax[low[:, a] + 1] - ax[low[:, a]])
        np.testing.assert_allclose(x, np.clip(q[inside, a], ax[0], ax[-1]), rtol=0, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    steps=st.lists(st.lists(st.floats(0.01, 10.0), min_size=1, max_size=6), min_size=1, max_size=3),
    start=st.floats(-100, 100),
    picks=st.lists(st.tuples(st.integers(0, 20), st.floats(-0.5, 1.5)), min_size=3, max_size=30),
)
def test_rectilinear_locate_hypothesis(steps, start, picks):
    axes = [start + np.concatenate([[0.0], np.cumsum(s)]) for s in steps]
    rows = []
    for idx, frac in picks:
        row = []
        for a, ax in enumerate(axes):
            c = (idx + a) % len(ax)
            row.append(ax[c] if frac < 0.2 else ax[0] + frac * (ax[-1] - ax[0]))
        rows.append(row)
    q = np.array(rows)
    cell, local = RectilinearGrid(axes).locate(q)
    want_cell, want_local = naive_locate_axis_aligned(axes, q)
    np.testing.assert_array_equal(cell, want_cell)
    np.testing.assert_allclose(local, want_local, rtol=0, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(shape=st.lists(st.integers(2, 7), min_size=1, max_size=3),
       spacing=st.floats(1e-3, 1e3), origin=st.floats(-1e3, 1e3),
       frac=st.lists(st.floats(-0.2, 1.2), min_size=1, max_size=20))
def test_uniform_equals_rectilinear_hypothesis(shape, spacing, origin, frac):
    g = UniformGrid(shape, spacing=spacing, origin=origin)
    d = len(shape)
    f = np.array(frac)
    extent = (np.array(shape) - 1) * spacing
    q = origin + np.stack([np.roll(f, a) for a in range(d)], axis=1) * extent
    grid_pts = g.points[:: max(1, g.n_points // 10)]
    q = np.concatenate([q, grid_pts])
    a = g.locate(q)
    b = RectilinearGrid(g.axes).locate(q)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(a[0], naive_locate_axis_aligned(g.axes, q)[0])


def test_one_dimensional_points_may_be_flat():
    g = UniformGrid(5)
    cell, local = g.locate(np.array([0.5, 3.25]))
    np.testing.assert_array_equal(cell, [0, 3])
    np.testing.assert_allclose(local[:, 0], [0.5, 0.25])


def test_locate_rectilinear_256_cubed_matches_searchsorted():
    """A million points in a 256^3 rectilinear grid (no wall time asserted: benchmarks/)."""
    rng = np.random.default_rng(7)
    axes = [np.cumsum(rng.uniform(0.5, 1.5, 256)) for _ in range(3)]
    g = RectilinearGrid(axes)
    q = rng.uniform(0, 250, size=(1_000_000, 3))
    cell, _ = g.locate(q)
    inside = cell >= 0
    assert inside.mean() > 0.5
    # along each axis the highest cell c with axes[c] <= x (half-open cells, the last closed)
    per_axis = [np.clip(np.searchsorted(a, q[inside, k], side="right") - 1, 0, len(a) - 2)
                for k, a in enumerate(axes)]
    expected = np.ravel_multi_index(per_axis, [len(a) - 1 for a in axes])
    np.testing.assert_array_equal(cell[inside], expected)


# ---------------------------------------------------------------------------- storage, pyvista

def test_nbytes():
    g = UniformGrid((10, 20, 30))
    assert g.geometry_nbytes == 2 * 3 * 8 and g.topology_nbytes == 3 * 8
    r = RectilinearGrid(g.axes)
    assert r.geometry_nbytes == (10 + 20 + 30) * 8 and r.topology_nbytes == 3 * 8
    assert g.nbytes == g.geometry_nbytes + g.topology_nbytes


@pytest.mark.parametrize("shape", SHAPES)
def test_to_pyvista(shape):
    pv = pytest.importorskip("pyvista")
    g = UniformGrid(shape, spacing=np.linspace(0.5, 1.5, len(shape)), origin=1.0)
    r = RectilinearGrid(random_axes(shape, seed=8))
    for grid, cls in ((g, pv.ImageData), (r, pv.RectilinearGrid)):
        mesh = grid.to_pyvista()
        assert isinstance(mesh, cls)
        assert mesh.n_points == grid.n_points and mesh.n_cells == grid.n_cells
        np.testing.assert_allclose(np.array(mesh.bounds).reshape(3, 2)[: len(shape)], grid.bounds)
        # VTK numbers points with i fastest: our C-order points, re-ordered
        ours = grid.points.reshape(shape + (len(shape),))
        ours = ours.transpose(tuple(range(len(shape) - 1, -1, -1)) + (len(shape),))
        np.testing.assert_allclose(np.asarray(mesh.points)[:, : len(shape)],
                                   ours.reshape(-1, len(shape)))


# ---------------------------------------------------------------------------- bad input

@pytest.mark.parametrize("kwargs, err, match", [
    (dict(shape=()), ValueError, "shape"),
    (dict(shape=(2, 2, 2, 2)), ValueError, "shape"),
    (dict(shape=(1, 4)), ValueError, r"shape\[0\]"),
    (dict(shape=(3.0, 4)), TypeError, r"shape\[0\]"),
    (dict(shape="abc"), TypeError, "shape"),
    (dict(shape=(3, 4), spacing=0.0), ValueError, "spacing"),
    (dict(shape=(3, 4), spacing=(1.0, -1.0)), ValueError, "spacing"),
    (dict(shape=(3, 4), spacing=(1.0, 2.0, 3.0)), ValueError, "spacing"),
    (dict(shape=(3, 4), spacing=np.nan), ValueError, "spacing"),
    (dict(shape=(3, 4), origin=(0.0, np.inf)), ValueError, "origin"),
    (dict(shape=(3, 4), origin="x"), TypeError, "origin"),
])
def test_uniform_bad_input(kwargs, err, match):
    shape = kwargs.pop("shape")
    with pytest.raises(err, match=match):
        UniformGrid(shape, **kwargs)


@pytest.mark.parametrize("axes, err, match", [
    ([], ValueError, "axes"),
    ([[0.0, 1.0]] * 4, ValueError, "axes"),
    (np.array([0.0, 1.0, 2.0]), TypeError, "axes"),
    (5.0, TypeError, "axes"),
    ("abc", TypeError, "axes"),
    ([[0.0]], ValueError, r"axes\[0\]"),
    ([[0.0, 1.0], []], ValueError, r"axes\[1\]"),
    ([[0.0, 1.0], [0.0, 0.0, 1.0]], ValueError, r"axes\[1\].*increasing"),
    ([[1.0, 0.0]], ValueError, "increasing"),
    ([[0.0, np.nan, 2.0]], ValueError, r"axes\[0\]"),
    ([[0.0, np.inf]], ValueError, r"axes\[0\]"),
    ([[[0.0, 1.0]]], ValueError, r"axes\[0\]"),
    ([["a", "b"]], TypeError, r"axes\[0\]"),
])
def test_rectilinear_bad_input(axes, err, match):
    with pytest.raises(err, match=match):
        RectilinearGrid(axes)


@pytest.mark.parametrize("make", [lambda: UniformGrid((3, 4)),
                                  lambda: RectilinearGrid([[0.0, 1.0, 2.0], [0.0, 1.0]])])
@pytest.mark.parametrize("points, err", [
    (np.zeros((4, 3)), ValueError),
    (np.zeros(2), ValueError),
    (np.zeros((0, 2)), ValueError),
    (np.array([[0.0, np.inf]]), ValueError),
    (np.array([["a", "b"]]), TypeError),
    (np.zeros((2, 2, 2)), ValueError),
])
def test_locate_bad_input(make, points, err):
    with pytest.raises(err, match="points"):
        make().locate(points)


def test_inputs_not_modified_and_grid_immutable():
    axes = [np.array([0.0, 1.0, 3.0]), np.array([-1.0, 0.0])]
    copies = [a.copy() for a in axes]
    g = RectilinearGrid(axes)
    for a, c in zip(axes, copies):
        np.testing.assert_array_equal(a, c)
        assert a.flags.writeable
    axes[0][0] = -5.0  # the grid kept its own copy
    assert g.axes[0][0] == 0.0
    q = np.array([[0.5, -0.5], [2.0, 0.0]])
    q0 = q.copy()
    g.locate(q)
    UniformGrid((3, 2)).locate(q)
    np.testing.assert_array_equal(q, q0)
    spacing = np.array([1.0, 2.0])
    u = UniformGrid((3, 2), spacing=spacing)
    spacing[0] = 9.0
    assert u.spacing[0] == 1.0
    for grid in (g, u):
        with pytest.raises(AttributeError):
            grid.shape = (1, 1)
        with pytest.raises(ValueError):
            grid.axes[0][0] = 7.0
    with pytest.raises(ValueError):
        u.origin[0] = 1.0
