"""volvis_ref.interpolate.barycentric (unstructured grids) and .idw (scattered points)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.naive.interpolate import naive_barycentric_simplex, naive_idw
from volvis_ref.grids import ScatteredPoints, UniformGrid, UnstructuredGrid
from volvis_ref.interpolate import barycentric, bilinear, idw, trilinear

SETTINGS = settings(max_examples=25, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def _triangulated_square(n=5, seed=0):
    """An n x n lattice of jittered points, each square split into two triangles."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    pts = np.stack([i.ravel(), j.ravel()], 1).astype(float)
    inner = (pts > 0).all(1) & (pts < n - 1).all(1)
    pts[inner] += rng.uniform(-0.2, 0.2, size=(inner.sum(), 2))
    tris = []
    for a in range(n - 1):
        for b in range(n - 1):
            p0, p1, p2, p3 = a * n + b, (a + 1) * n + b, (a + 1) * n + b + 1, a * n + b + 1
            tris += [[p0, p1, p2], [p0, p2, p3]]
    return pts, np.array(tris)


def _tetrahedralised_cube():
    """The unit cube split into six tetrahedra around the main diagonal."""
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    # ids: 0 (000) ... 7 (111); paths from 0 to 7 along edges
    tets = [[0, 1, 3, 7], [0, 1, 5, 7], [0, 2, 3, 7], [0, 2, 6, 7], [0, 4, 5, 7], [0, 4, 6, 7]]
    return corners, np.array(tets)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_barycentric_reproduces_linear_fields_on_triangles(dtype):
    pts, tris = _triangulated_square()
    grid = UnstructuredGrid(pts, tris, "triangle")
    values = (1.0 + 2.0 * pts[:, 0] - 3.0 * pts[:, 1]).astype(dtype)
    rng = np.random.default_rng(1)
    q = rng.uniform(-0.5, 4.5, size=(300, 2))
    got = barycentric(values, q, grid=grid)
    inside = (q >= 0).all(1) & (q <= 4).all(1)
    np.testing.assert_allclose(got[inside], 1.0 + 2.0 * q[inside, 0] - 3.0 * q[inside, 1],
                               atol=1e-5 if dtype == np.float32 else 1e-9)
    assert np.isnan(got[~inside]).all()
    want = naive_barycentric_simplex(values.astype(float), q, pts, tris)
    np.testing.assert_allclose(got, want, atol=1e-5 if dtype == np.float32 else 1e-9)


def test_barycentric_reproduces_linear_fields_on_tetrahedra():
    pts, tets = _tetrahedralised_cube()
    grid = UnstructuredGrid(pts, tets, "tetra")
    values = 0.5 - pts @ np.array([1.0, 2.0, -4.0])
    q = np.random.default_rng(2).random((200, 3))
    got = barycentric(values, q, grid=grid)
    np.testing.assert_allclose(got, 0.5 - q @ np.array([1.0, 2.0, -4.0]), atol=1e-9)
    np.testing.assert_allclose(got, naive_barycentric_simplex(values, q, pts, tets), atol=1e-9)


@pytest.mark.parametrize("d", [2, 3])
def test_barycentric_on_box_cells_equals_multilinear(d):
    shape = (4, 3, 5)[:d]
    ug = UniformGrid(shape, spacing=(0.5, 1.0, 2.0)[:d], origin=(1.0, 0.0, -1.0)[:d])
    grid = UnstructuredGrid(ug.points, ug.cells, "quad" if d == 2 else "hexahedron")
    rng = np.random.default_rng(d)
    values = rng.normal(size=shape)
    lo, hi = ug.bounds[:, 0], ug.bounds[:, 1]
    q = lo + rng.random((200, d)) * (hi - lo)
    f = bilinear if d == 2 else trilinear
    np.testing.assert_allclose(barycentric(values.ravel(), q, grid=grid),
                               f(values, q, grid=ug), atol=1e-9)


def test_barycentric_fill_value():
    pts, tris = _triangulated_square(3)
    grid = UnstructuredGrid(pts, tris, "triangle")
    got = barycentric(np.zeros(len(pts)), [[10.0, 10.0], [1.0, 1.0]], grid=grid, fill_value=-1)
    np.testing.assert_array_equal(got, [-1.0, 0.0])


# --------------------------------------------------------------------------- idw


@pytest.mark.parametrize("k", [None, 1, 3, 50])
@pytest.mark.parametrize("d", [1, 2, 3])
def test_idw_matches_naive(k, d):
    rng = np.random.default_rng(d)
    samples = rng.random((20, d))
    values = rng.normal(size=20)
    q = rng.random((40, d))
    got = idw(values, q, samples=samples, power=1.5, k=k)
    want = naive_idw(values, q, samples, power=1.5, k=None if k is None else min(k, 20))
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@given(seed=st.integers(0, 2**32 - 1), k=st.sampled_from([None, 1, 4]),
       power=st.floats(0.5, 4.0))
@SETTINGS
def test_idw_is_exact_at_samples_and_bounded(seed, k, power):
    rng = np.random.default_rng(seed)
    samples = rng.random((15, 2))
    values = rng.normal(size=15)
    np.testing.assert_array_equal(idw(values, samples, samples=samples, power=power, k=k),
                                  values)
    q = rng.random((30, 2))
    got = idw(values, q, samples=samples, power=power, k=k)
    assert np.all(got >= values.min() - 1e-12) and np.all(got <= values.max() + 1e-12)
    np.testing.assert_allclose(got, naive_idw(values, q, samples, power=power, k=k),
                               rtol=1e-10, atol=1e-12)


def test_idw_accepts_scattered_points_and_example():
    samples = np.array([[0.0], [1.0]])
    np.testing.assert_allclose(idw([0.0, 1.0], [[0.0], [0.25], [1.0]], samples=samples),
                               [0.0, 0.1, 1.0])
    sp = ScatteredPoints(np.random.default_rng(0).random((10, 3)))
    vals = np.arange(10.0)
    np.testing.assert_array_equal(idw(vals, sp.points[:4], samples=sp), vals[:4])
