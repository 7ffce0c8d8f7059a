"""UnstructuredGrid: validation, point location against a brute-force scan and scipy."""


import numpy as np
import pytest
from grid_cases import MESHES, boundary_queries, hex_mesh, tetra_mesh, triangle_mesh
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.naive.grids import (
    naive_build_bins,
    naive_interpolate_cell,
    naive_locate_in_cells,
)
from volvis_ref._validate import read_only
from volvis_ref.grids import UnstructuredGrid, _locate

DIM = {"triangle": 2, "quad": 2, "tetra": 3, "hexahedron": 3}
WIDTH = {"triangle": 3, "quad": 4, "tetra": 4, "hexahedron": 8}


@pytest.mark.parametrize("cell_type", list(MESHES))
def test_locate_matches_naive_scan(cell_type):
    points, cells = MESHES[cell_type]()
    g = UnstructuredGrid(points, cells, cell_type)
    q = boundary_queries(points, cells, seed=1)
    cell, local = g.locate(q)
    want_cell, want_local = naive_locate_in_cells(points, cells, cell_type, q)
    np.testing.assert_array_equal(cell, want_cell)
    np.testing.assert_allclose(local, want_local, rtol=0, atol=1e-9)
    assert cell.dtype == np.int64 and local.shape == q.shape
    assert np.isnan(local[cell < 0]).all() and not np.isnan(local[cell >= 0]).any()
    inside = local[cell >= 0]
    assert ((inside >= 0) & (inside <= 1)).all()
    if cell_type in ("triangle", "tetra"):
        assert (inside.sum(axis=1) <= 1 + 1e-12).all()
    # every mesh point is inside (boundary included)
    assert (cell[: len(points)] >= 0).all()


@pytest.mark.parametrize("cell_type", list(MESHES))
def test_local_coordinates_reproduce_point(cell_type):
    points, cells = MESHES[cell_type](seed=2)
    g = UnstructuredGrid(points, cells, cell_type)
    q = boundary_queries(points, cells, seed=3, n_random=500)
    cell, local = g.locate(q)
    ok = cell >= 0
    back = naive_interpolate_cell(points, cells, cell_type, cell[ok], local[ok])
    np.testing.assert_allclose(back, q[ok], rtol=0, atol=1e-9)


def test_shared_face_goes_to_highest_cell():
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    cells = np.array([[0, 1, 2], [0, 2, 3]])
    on_diagonal = np.array([[0.5, 0.5], [0.25, 0.25]])
    for order in ([0, 1], [1, 0]):
        g = UnstructuredGrid(points, cells[order], "triangle")
        cell, local = g.locate(on_diagonal)
        np.testing.assert_array_equal(cell, [1, 1])
    g = UnstructuredGrid(points, cells, "triangle")
    cell, local = g.locate([[1.0, 1.0], [1.0 + 1e-12, 0.5], [1.0 + 1e-6, 0.5], [2.0, 2.0]])
    np.testing.assert_array_equal(cell, [1, 0, -1, -1])
    # (1, 1) is vertex 1 of cell 1 = (0, 2, 3): barycentric (l1, l2) = (1, 0)
    np.testing.assert_allclose(local[0], [1.0, 0.0])


def test_barycentric_convention():
    points = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 4.0]])
    g = UnstructuredGrid(points, [[0, 1, 2]], "triangle")
    cell, local = g.locate([[0.5, 1.0]])
    # q = l0 * v0 + l1 * v1 + l2 * v2 with l1 = 0.25, l2 = 0.25
    np.testing.assert_allclose(local, [[0.25, 0.25]])


def test_quad_parametric_convention():
    points = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]])
    g = UnstructuredGrid(points, [[0, 1, 2, 3]], "quad")
    cell, local = g.locate([[1.5, 0.25]])
    np.testing.assert_allclose(local, [[0.75, 0.25]], atol=1e-14)


def test_triangles_against_scipy_find_simplex():
    from scipy.spatial import Delaunay

    rng = np.random.default_rng(4)
    pts = rng.random((300, 2))
    tri = Delaunay(pts)
    g = UnstructuredGrid(pts, tri.simplices, "triangle")
    q = rng.uniform(-0.1, 1.1, size=(3000, 2))
    cell, _ = g.locate(q)
    want = tri.find_simplex(q)
    # a point near an edge may legitimately belong to either cell
    transform = tri.transform[np.maximum(want, 0)]
    lam = np.einsum("nij,nj->ni", transform[:, :2], q - transform[:, 2])
    margin = np.minimum(lam.min(axis=1), 1 - lam.sum(axis=1))
    clear = (want < 0) | (margin > 1e-7)
    assert clear.mean() > 0.99
    np.testing.assert_array_equal(cell[clear], want[clear])


def test_tetra_against_scipy_find_simplex():
    from scipy.spatial import Delaunay

    rng = np.random.default_rng(5)
    pts = rng.random((200, 3))
    tri = Delaunay(pts)
    g = UnstructuredGrid(pts, tri.simplices, "tetra")
    q = rng.uniform(-0.1, 1.1, size=(2000, 3))
    cell, _ = g.locate(q)
    np.testing.assert_array_equal(cell, tri.find_simplex(q))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000),
       cell_type=st.sampled_from(list(MESHES)),
       fracs=st.lists(st.tuples(st.floats(-0.2, 1.2), st.floats(-0.2, 1.2), st.floats(-0.2, 1.2)),
                      min_size=1, max_size=15),
       snap=st.lists(st.integers(0, 200), max_size=5))
def test_locate_hypothesis(seed, cell_type, fracs, snap):
    points, cells = MESHES[cell_type](seed=seed)
    d = points.shape[1]
    q = np.array(fracs)[:, :d]
    q = np.concatenate([q, points[np.array(snap, dtype=int) % len(points)]]) if snap else q
    g = UnstructuredGrid(points, cells, cell_type)
    cell, local = g.locate(q)
    want_cell, want_local = naive_locate_in_cells(points, cells, cell_type, q)
    np.testing.assert_array_equal(cell, want_cell)
    np.testing.assert_allclose(local, want_local, rtol=0, atol=1e-9)


@pytest.mark.parametrize("make", [triangle_mesh, tetra_mesh])
def test_bins_match_naive(make):
    points, cells = make()
    points = np.ascontiguousarray(points)
    cells = np.ascontiguousarray(cells, dtype=np.int64)
    kind = _locate.TRIANGLE if points.shape[1] == 2 else _locate.TETRA
    loc = _locate.CellLocator(points, cells, kind)
    box_lo, box_hi = _locate._cell_boxes(read_only(points), read_only(cells),
                                         _locate._BOX_MARGIN)
    corners = points[cells]
    np.testing.assert_array_less(box_lo, corners.min(axis=1))
    np.testing.assert_array_less(corners.max(axis=1), box_hi)
    d = points.shape[1]
    want = naive_build_bins(box_lo, box_hi, loc.grid_lo[:d], loc.bin_size[:d], loc.n_bins[:d])
    for b, members in enumerate(want):
        np.testing.assert_array_equal(loc.entries[loc.start[b]:loc.start[b + 1]], members)
    assert loc.start[-1] == len(loc.entries)


def test_nan_queries_are_outside():
    points, cells = triangle_mesh()
    cell, local = UnstructuredGrid(points, cells, "triangle").locate([[np.nan, 0.5], [0.5, 0.5]])
    assert cell[0] == -1 and np.isnan(local[0]).all() and cell[1] >= 0


@pytest.mark.slow
def test_locate_many_points_in_many_tetra():
    from scipy.spatial import Delaunay

    rng = np.random.default_rng(6)
    pts = rng.random((17_000, 3))
    tri = Delaunay(pts)
    g = UnstructuredGrid(pts, tri.simplices, "tetra")
    assert g.n_cells > 90_000
    q = rng.random((100_000, 3))
    cell, _ = g.locate(q)
    again, _ = g.locate(q)
    np.testing.assert_array_equal(cell, again)
    sample = rng.choice(len(q), 2000, replace=False)
    np.testing.assert_array_equal(cell[sample], tri.find_simplex(q[sample]))


# ---------------------------------------------------------------------------- storage, pyvista

@pytest.mark.parametrize("cell_type", list(MESHES))
def test_nbytes_and_to_pyvista(cell_type):
    pv = pytest.importorskip("pyvista")
    points, cells = MESHES[cell_type]()
    g = UnstructuredGrid(points, cells, cell_type)
    assert g.geometry_nbytes == points.shape[0] * points.shape[1] * 8
    assert g.topology_nbytes == cells.size * 8
    mesh = g.to_pyvista()
    assert isinstance(mesh, pv.UnstructuredGrid)
    assert mesh.n_points == g.n_points and mesh.n_cells == g.n_cells
    np.testing.assert_array_equal(np.asarray(mesh.points)[:, : g.ndim], points)
    sizes = mesh.compute_cell_sizes(length=False, area=g.ndim == 2, volume=g.ndim == 3)
    measure = np.abs(sizes.cell_data["Area" if g.ndim == 2 else "Volume"])
    assert (measure > 0).all()
    np.testing.assert_allclose(measure.sum(), 1.0, rtol=1e-6)  # the meshes tile the unit box


def test_vtk_hexahedron_order_gives_positive_volume():
    pytest.importorskip("pyvista")
    points, cells = hex_mesh()
    mesh = UnstructuredGrid(points, cells, "hexahedron").to_pyvista()
    vol = mesh.compute_cell_sizes(length=False, area=False, volume=True).cell_data["Volume"]
    assert (vol > 0).all()


# ---------------------------------------------------------------------------- bad input

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


@pytest.mark.parametrize("points, cells, cell_type, err, match", [
    (SQUARE, [[0, 1, 2]], "triangles", ValueError, "cell_type"),
    (SQUARE, [[0, 1, 2]], None, ValueError, "cell_type"),
    (np.zeros((4, 3)), [[0, 1, 2]], "triangle", ValueError, "points"),
    (SQUARE[:, :1], [[0, 1, 2]], "triangle", ValueError, "points"),
    (np.zeros((0, 2)), [[0, 1, 2]], "triangle", ValueError, "points"),
    (np.where(SQUARE == 1, np.nan, SQUARE), [[0, 1, 2]], "triangle", ValueError, "points"),
    (SQUARE, [[0.0, 1.0, 2.0]], "triangle", TypeError, "cells"),
    (SQUARE, [[True, False, True]], "triangle", TypeError, "cells"),
    (SQUARE, [[0, 1, 2, 3]], "triangle", ValueError, r"cells.*\(m, 3\)"),
    (SQUARE, [0, 1, 2], "triangle", ValueError, "cells"),
    (SQUARE, np.zeros((0, 3), int), "triangle", ValueError, "cells"),
    (SQUARE, [[0, 1, 4]], "triangle", ValueError, r"cells\[0\]"),
    (SQUARE, [[0, 1, 2], [-1, 1, 2]], "triangle", ValueError, r"cells\[1\]"),
    (SQUARE, [[0, 1, 1]], "triangle", ValueError, r"cells\[0\].*degenerate"),
    (np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]), [[0, 1, 2]], "triangle", ValueError,
     "degenerate"),
    (SQUARE, [[0, 2, 1, 3]], "quad", ValueError, r"cells\[0\]"),  # bow-tie
    (np.array([[0.0, 0.0], [1.0, 0.0], [0.3, 0.3], [0.0, 1.0]]), [[0, 1, 2, 3]], "quad",
     ValueError, "degenerate"),  # non-convex
    (SQUARE, [[0, 1, 2], [0, 2]], "triangle", ValueError, "cells"),
])
def test_bad_input(points, cells, cell_type, err, match):
    with pytest.raises(err, match=match):
        UnstructuredGrid(points, cells, cell_type)


def test_locate_bad_input():
    points, cells = tetra_mesh()
    g = UnstructuredGrid(points, cells, "tetra")
    for q, err in ((np.zeros((3, 2)), ValueError), (np.zeros(3), ValueError),
                   (np.zeros((0, 3)), ValueError), (np.full((1, 3), np.inf), ValueError),
                   ([["a", "b", "c"]], TypeError)):
        with pytest.raises(err, match="points"):
            g.locate(q)


def test_inputs_not_modified_and_grid_immutable():
    points, cells = triangle_mesh()
    cells = cells.astype(np.int32)
    p0, c0 = points.copy(), cells.copy()
    g = UnstructuredGrid(points, cells, "triangle")
    q = np.array([[0.5, 0.5]])
    q0 = q.copy()
    g.locate(q)
    np.testing.assert_array_equal(points, p0)
    np.testing.assert_array_equal(cells, c0)
    np.testing.assert_array_equal(q, q0)
    assert points.flags.writeable and cells.flags.writeable
    points[0] = 99.0
    assert g.points[0, 0] != 99.0
    assert g.cells.dtype == np.int64
    with pytest.raises(ValueError):
        g.points[0, 0] = 1.0
    with pytest.raises(ValueError):
        g.cells[0, 0] = 1
    with pytest.raises(AttributeError):
        g.cell_type = "quad"
