"""ScatteredPoints: k-d tree neighbours, Delaunay triangulation, storage."""

import numpy as np
import pytest

from volvis_ref.grids import ScatteredPoints, UniformGrid, UnstructuredGrid


def brute_nearest(points, q, k):
    dist = np.linalg.norm(q[:, None, :] - points[None, :, :], axis=2)
    order = np.argsort(dist, axis=1, kind="stable")[:, :k]
    return np.take_along_axis(dist, order, axis=1), order


@pytest.mark.parametrize("d", [1, 2, 3])
@pytest.mark.parametrize("k", [1, 4])
def test_nearest_matches_brute_force(d, k):
    rng = np.random.default_rng(d * 10 + k)
    pts = rng.random((200, d))
    q = rng.uniform(-0.2, 1.2, size=(50, d))
    s = ScatteredPoints(pts)
    dist, index = s.nearest(q, k=k)
    want_dist, want_index = brute_nearest(pts, q, k)
    if k == 1:
        assert dist.shape == (50,) and index.shape == (50,)
        want_dist, want_index = want_dist[:, 0], want_index[:, 0]
    else:
        assert dist.shape == (50, k)
    assert index.dtype == np.int64 and dist.dtype == np.float64
    np.testing.assert_allclose(dist, want_dist, rtol=1e-12)
    np.testing.assert_array_equal(index, want_index)


def test_tree_is_built_once():
    s = ScatteredPoints(np.random.default_rng(0).random((20, 2)))
    s.nearest([[0.5, 0.5]])
    tree = s._tree
    s.nearest([[0.1, 0.5]], k=3)
    assert s._tree is tree


def test_sample_points_are_their_own_nearest():
    pts = np.random.default_rng(1).random((100, 3))
    dist, index = ScatteredPoints(pts).nearest(pts)
    np.testing.assert_array_equal(index, np.arange(100))
    np.testing.assert_array_equal(dist, 0.0)


def test_flat_input_is_one_dimensional():
    s = ScatteredPoints([0.0, 1.0, 3.0])
    assert s.ndim == 1 and s.n_points == 3
    np.testing.assert_array_equal(s.nearest([[2.4]])[1], [2])


@pytest.mark.parametrize("d, cell_type", [(2, "triangle"), (3, "tetra")])
def test_triangulate_matches_scipy(d, cell_type):
    from scipy.spatial import Delaunay

    pts = np.random.default_rng(2).random((60, d))
    tri = ScatteredPoints(pts).triangulate()
    assert isinstance(tri, UnstructuredGrid) and tri.cell_type == cell_type
    np.testing.assert_array_equal(tri.points, pts)
    np.testing.assert_array_equal(tri.cells, Delaunay(pts).simplices)


@pytest.mark.parametrize("shape", [(4, 5), (3, 3, 4)])
def test_triangulating_lattice_points_drops_flat_simplices(shape):
    """Lattice points are co-circular: Qhull may emit zero-area simplices; the
    kept ones still tile the box exactly (area/volume truth)."""
    g = UniformGrid(shape, spacing=0.5)
    tri = ScatteredPoints(g.points).triangulate()
    corners = tri.points[tri.cells]
    d = len(shape)
    measure = np.abs(np.linalg.det(corners[:, 1:] - corners[:, :1])) / (2 if d == 2 else 6)
    np.testing.assert_allclose(measure.sum(), np.prod(np.diff(g.bounds, axis=1)), rtol=1e-12)
    cell, _ = tri.locate(g.points)
    assert (cell >= 0).all()


def test_triangulate_bad_input():
    with pytest.raises(ValueError, match="2D or 3D"):
        ScatteredPoints([0.0, 1.0, 2.0]).triangulate()
    with pytest.raises(ValueError, match="triangulated"):
        ScatteredPoints([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]).triangulate()


def test_storage_and_pyvista():
    pv = pytest.importorskip("pyvista")
    pts = np.random.default_rng(3).random((30, 2))
    s = ScatteredPoints(pts)
    assert s.n_cells == 0 and s.cells.shape == (0, 1) and s.cells.dtype == np.int64
    assert s.geometry_nbytes == 30 * 2 * 8 and s.topology_nbytes == 0
    np.testing.assert_array_equal(s.bounds, np.stack([pts.min(0), pts.max(0)], axis=1))
    mesh = s.to_pyvista()
    assert isinstance(mesh, pv.PolyData) and mesh.n_points == 30
    np.testing.assert_array_equal(np.asarray(mesh.points)[:, :2], pts)
    assert not hasattr(s, "locate")


@pytest.mark.parametrize("points, err", [
    (np.zeros((0, 2)), ValueError),
    (np.zeros((3, 4)), ValueError),
    (np.zeros((2, 2, 2)), ValueError),
    ([[0.0, np.nan]], ValueError),
    ([[0.0, np.inf]], ValueError),
    ([["a", "b"]], TypeError),
    (None, TypeError),
    ([[0.0, 1.0], [2.0]], ValueError),
])
def test_bad_input(points, err):
    with pytest.raises(err, match="points"):
        ScatteredPoints(points)


def test_nearest_bad_input():
    s = ScatteredPoints(np.random.default_rng(4).random((5, 2)))
    with pytest.raises(ValueError, match="k"):
        s.nearest([[0.0, 0.0]], k=6)
    with pytest.raises(ValueError, match="k"):
        s.nearest([[0.0, 0.0]], k=0)
    with pytest.raises(TypeError, match="k"):
        s.nearest([[0.0, 0.0]], k=1.5)
    with pytest.raises(ValueError, match="points"):
        s.nearest([[0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="points"):
        s.nearest([[np.nan, 0.0]])
    with pytest.raises(ValueError, match="points"):
        s.nearest(np.zeros((0, 2)))


def test_inputs_not_modified_and_immutable():
    pts = np.random.default_rng(5).random((10, 3))
    before = pts.copy()
    s = ScatteredPoints(pts)
    q = pts[:2].copy()
    s.nearest(q, k=2)
    s.triangulate()
    np.testing.assert_array_equal(pts, before)
    np.testing.assert_array_equal(q, before[:2])
    assert pts.flags.writeable
    pts[0] = 7.0
    assert s.points[0, 0] != 7.0
    with pytest.raises(ValueError):
        s.points[0, 0] = 1.0
    with pytest.raises(AttributeError):
        s.points = pts
