"""StructuredGrid: curvilinear lattices, validation, location against a scan."""

import numpy as np
import pytest
from grid_cases import boundary_queries, warped_lattice
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.naive.grids import (
    naive_interpolate_cell,
    naive_locate_axis_aligned,
    naive_locate_in_cells,
    naive_structured_cells,
)
from volvis_ref.grids import RectilinearGrid, StructuredGrid, UniformGrid

SHAPES = [(5, 4), (3, 4, 5)]


@pytest.mark.parametrize("shape", SHAPES)
def test_structure(shape):
    lattice = warped_lattice(shape, seed=1)
    g = StructuredGrid(lattice)
    d = len(shape)
    assert g.ndim == d and g.shape == shape
    assert g.n_points == np.prod(shape) and g.n_cells == np.prod(np.array(shape) - 1)
    np.testing.assert_array_equal(g.points, lattice.reshape(-1, d))
    np.testing.assert_array_equal(g.lattice, lattice)
    np.testing.assert_array_equal(g.cells, naive_structured_cells(shape))
    np.testing.assert_array_equal(g.bounds[:, 0], lattice.reshape(-1, d).min(axis=0))
    np.testing.assert_array_equal(g.bounds[:, 1], lattice.reshape(-1, d).max(axis=0))
    assert g.cell_type == ("quad" if d == 2 else "hexahedron")
    assert g.geometry_nbytes == g.n_points * d * 8 and g.topology_nbytes == d * 8


@pytest.mark.parametrize("shape", SHAPES)
def test_locate_matches_naive(shape):
    lattice = warped_lattice(shape, seed=2)
    g = StructuredGrid(lattice)
    q = boundary_queries(g.points, g.cells, seed=3)
    cell, local = g.locate(q)
    want_cell, want_local = naive_locate_in_cells(g.points, g.cells, g.cell_type, q)
    np.testing.assert_array_equal(cell, want_cell)
    np.testing.assert_allclose(local, want_local, rtol=0, atol=1e-9)
    ok = cell >= 0
    back = naive_interpolate_cell(g.points, g.cells, g.cell_type, cell[ok], local[ok])
    np.testing.assert_allclose(back, q[ok], rtol=0, atol=1e-9)
    assert (cell[: g.n_points] >= 0).all()


@pytest.mark.parametrize("shape", SHAPES)
def test_unwarped_lattice_agrees_with_rectilinear(shape):
    """Away from grid lines, a straight lattice locates like the rectilinear grid."""
    rng = np.random.default_rng(4)
    axes = [np.cumsum(rng.uniform(0.5, 1.5, n)) for n in shape]
    rect = RectilinearGrid(axes)
    g = StructuredGrid(rect.points.reshape(shape + (len(shape),)))
    q = rng.uniform([a[0] for a in axes], [a[-1] for a in axes], size=(500, len(shape)))
    cell, local = g.locate(q)
    want_cell, want_local = rect.locate(q)
    np.testing.assert_array_equal(cell, want_cell)
    np.testing.assert_allclose(local, want_local, atol=1e-9)
    # grid points: both take the highest-index cell (the cell above the grid line)
    cell, _ = g.locate(rect.points)
    np.testing.assert_array_equal(cell, naive_locate_axis_aligned(axes, rect.points)[0])


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 1000), three_d=st.booleans(),
       amplitude=st.floats(0.0, 0.06),
       fracs=st.lists(st.tuples(st.floats(-0.1, 1.1), st.floats(-0.1, 1.1), st.floats(-0.1, 1.1)),
                      min_size=1, max_size=10))
def test_locate_hypothesis(seed, three_d, amplitude, fracs):
    shape = (3, 4, 3) if three_d else (4, 5)
    g = StructuredGrid(warped_lattice(shape, amplitude=amplitude, seed=seed))
    q = np.concatenate([np.array(fracs)[:, : len(shape)], g.points[::3]])
    cell, local = g.locate(q)
    want_cell, want_local = naive_locate_in_cells(g.points, g.cells, g.cell_type, q)
    np.testing.assert_array_equal(cell, want_cell)
    np.testing.assert_allclose(local, want_local, rtol=0, atol=1e-9)


def test_polar_grid():
    r, t = np.meshgrid(np.linspace(1.0, 2.0, 6), np.linspace(0.0, np.pi / 2, 9), indexing="ij")
    g = StructuredGrid(np.stack([r * np.cos(t), r * np.sin(t)], axis=-1))
    q = np.array([[1.5 * np.cos(0.3), 1.5 * np.sin(0.3)], [0.5, 0.5], [2.5, 0.0]])
    cell, local = g.locate(q)
    assert cell[0] >= 0 and cell[1] == -1 and cell[2] == -1
    i, j = np.unravel_index(cell[0], (5, 8))
    assert i == int(0.5 / 0.2) and j == int(0.3 / (np.pi / 16))


def test_to_pyvista():
    pv = pytest.importorskip("pyvista")
    for shape in SHAPES:
        g = StructuredGrid(warped_lattice(shape, seed=5))
        mesh = g.to_pyvista()
        assert isinstance(mesh, pv.StructuredGrid)
        assert mesh.n_points == g.n_points and mesh.n_cells == g.n_cells
        d = len(shape)
        fortran = g.lattice.transpose(tuple(range(d - 1, -1, -1)) + (d,)).reshape(-1, d)
        np.testing.assert_allclose(np.asarray(mesh.points)[:, :d], fortran)
        if d == 3:
            vol = mesh.compute_cell_sizes(length=False, area=False).cell_data["Volume"]
            np.testing.assert_allclose(np.sum(vol), 1.0, rtol=1e-2)


def test_uniform_points_make_a_structured_grid():
    u = UniformGrid((3, 4, 2), spacing=(1.0, 0.5, 2.0))
    g = StructuredGrid(u.points.reshape(3, 4, 2, 3))
    np.testing.assert_array_equal(g.cells, u.cells)
    np.testing.assert_array_equal(g.bounds, u.bounds)


@pytest.mark.parametrize("points, err, match", [
    (np.zeros((4, 2)), ValueError, "points"),
    (np.zeros((3, 4, 3)), ValueError, r"points.*\(ni, nj, 2\)"),
    (np.zeros((3, 4, 5, 2)), ValueError, "points"),
    (np.zeros((1, 4, 2)), ValueError, "points"),
    (np.zeros((0, 4, 2)), ValueError, "points"),
    (np.zeros((3, 3, 2)), ValueError, "degenerate"),
    (np.where(warped_lattice((3, 3)) > 0.9, np.nan, warped_lattice((3, 3))), ValueError, "NaN"),
    (warped_lattice((3, 3))[::-1, :][:, [0, 2, 1]], ValueError, "folded"),
    (np.full((2, 2, 2), "a"), TypeError, "points"),
])
def test_bad_input(points, err, match):
    with pytest.raises(err, match=match):
        StructuredGrid(points)


def test_mirrored_grid_is_accepted():
    lattice = warped_lattice((4, 5), seed=6)
    g = StructuredGrid(lattice[::-1])  # all Jacobians negative: still a valid grid
    q = boundary_queries(g.points, g.cells, seed=7)
    np.testing.assert_array_equal(g.locate(q)[0],
                                  naive_locate_in_cells(g.points, g.cells, "quad", q)[0])


def test_inputs_not_modified_and_grid_immutable():
    lattice = warped_lattice((4, 3), seed=8)
    before = lattice.copy()
    g = StructuredGrid(lattice)
    q = np.array([[0.5, 0.5]])
    g.locate(q)
    np.testing.assert_array_equal(lattice, before)
    assert lattice.flags.writeable
    lattice[0, 0] = 5.0
    assert g.lattice[0, 0, 0] != 5.0
    with pytest.raises(ValueError):
        g.points[0, 0] = 1.0
    with pytest.raises(AttributeError):
        g.foo = 1
    with pytest.raises(ValueError, match="points"):
        g.locate(np.zeros((2, 3)))
