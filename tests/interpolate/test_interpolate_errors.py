"""volvis_ref.interpolate: bad input gives clear errors; inputs are never modified."""

import numpy as np
import pytest

from volvis_ref.grids import RectilinearGrid, UniformGrid, UnstructuredGrid
from volvis_ref.interpolate import (
    barycentric,
    bilinear,
    cubic,
    gradient,
    idw,
    linear,
    nearest,
    trilinear,
)

GRID_FUNCS = {"nearest": nearest, "linear": linear, "bilinear": bilinear,
              "trilinear": trilinear, "cubic": cubic}
DIM = {"nearest": 3, "linear": 1, "bilinear": 2, "trilinear": 3, "cubic": 3}


def _ok(name):
    d = DIM[name]
    return np.zeros((3,) * d), np.full((2, d), 0.5)


@pytest.mark.parametrize("name", list(GRID_FUNCS))
class TestGridInterpolatorErrors:
    def test_wrong_ndim(self, name):
        f = GRID_FUNCS[name]
        _, pts = _ok(name)
        extra = 4 if name in ("nearest", "cubic") else DIM[name] + 1
        bad = np.zeros((3,) * extra)
        with pytest.raises(ValueError, match="values"):
            f(bad, pts)

    def test_empty_values_and_points(self, name):
        f = GRID_FUNCS[name]
        vals, pts = _ok(name)
        with pytest.raises(ValueError, match="values"):
            f(np.zeros((0,) + vals.shape[1:]), pts)
        with pytest.raises(ValueError, match="points"):
            f(vals, np.zeros((0, DIM[name])))

    @pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
    def test_non_finite_points(self, name, bad):
        f = GRID_FUNCS[name]
        vals, pts = _ok(name)
        pts = np.concatenate([pts, pts])
        pts[3, 0] = bad
        with pytest.raises(ValueError, match=r"points contains .* \(first at row 3\)"):
            f(vals, pts)

    def test_spacing_and_origin_of_wrong_length_or_sign(self, name):
        f = GRID_FUNCS[name]
        vals, pts = _ok(name)
        with pytest.raises(ValueError, match="spacing"):
            f(vals, pts, spacing=[1.0] * (DIM[name] + 1))
        with pytest.raises(ValueError, match="spacing"):
            f(vals, pts, spacing=0.0)
        with pytest.raises(ValueError, match="origin"):
            f(vals, pts, origin=[0.0] * (DIM[name] + 1))

    def test_non_numeric_dtypes(self, name):
        f = GRID_FUNCS[name]
        vals, pts = _ok(name)
        with pytest.raises(TypeError, match="values"):
            f(vals.astype(str), pts)
        with pytest.raises(TypeError, match="values"):
            f(vals.astype(complex), pts)
        with pytest.raises(TypeError, match="points"):
            f(vals, pts.astype(str))
        with pytest.raises(TypeError, match="values"):
            f(None, pts)
        with pytest.raises(TypeError, match="fill_value"):
            f(vals, pts, fill_value="zero")

    def test_points_of_wrong_width(self, name):
        f = GRID_FUNCS[name]
        vals, _ = _ok(name)
        with pytest.raises(ValueError, match="points"):
            f(vals, np.zeros((4, DIM[name] + 1)))
        with pytest.raises(ValueError, match="points"):
            f(vals, np.zeros((2, 2, DIM[name])))
        if DIM[name] > 1:
            with pytest.raises(ValueError, match="points"):
                f(vals, np.zeros(DIM[name]))

    def test_grid_and_spacing_together(self, name):
        f = GRID_FUNCS[name]
        vals, pts = _ok(name)
        grid = UniformGrid(vals.shape)
        with pytest.raises(ValueError, match="grid.*spacing"):
            f(vals, pts, grid=grid, spacing=1.0)
        with pytest.raises(ValueError, match="grid.*origin"):
            f(vals, pts, grid=grid, origin=0.0)

    def test_grid_of_wrong_shape_or_type(self, name):
        f = GRID_FUNCS[name]
        vals, pts = _ok(name)
        with pytest.raises(ValueError, match="grid"):
            f(vals, pts, grid=UniformGrid((4,) * vals.ndim))
        with pytest.raises(TypeError, match="grid"):
            f(vals, pts, grid="uniform")

    def test_inputs_not_modified(self, name):
        f = GRID_FUNCS[name]
        rng = np.random.default_rng(0)
        d = DIM[name]
        vals = rng.random((4,) * d)
        pts = rng.random((10, d)) * 3
        vals.flags.writeable = False
        pts.flags.writeable = False
        v0, p0 = vals.copy(), pts.copy()
        f(vals, pts, spacing=[1.0] * d)
        np.testing.assert_array_equal(vals, v0)
        np.testing.assert_array_equal(pts, p0)


@pytest.mark.parametrize("f", [linear, bilinear, trilinear, cubic])
def test_at_least_two_samples_per_axis(f):
    d = {linear: 1, bilinear: 2, trilinear: 3, cubic: 2}[f]
    with pytest.raises(ValueError, match="values"):
        f(np.zeros((1,) + (3,) * (d - 1)), np.zeros((1, d)))


def test_cubic_kind_and_rectilinear_grid():
    vals = np.zeros((3, 3))
    with pytest.raises(ValueError, match="kind"):
        cubic(vals, [[0.5, 0.5]], kind="lanczos")
    with pytest.raises(ValueError, match="grid"):
        cubic(vals, [[0.5, 0.5]], grid=RectilinearGrid([[0.0, 1.0, 3.0], [0.0, 1.0, 2.0]]))


def test_gradient_errors_and_inputs():
    vals = np.random.default_rng(1).random((4, 5))
    with pytest.raises(ValueError, match="values"):
        gradient(np.zeros((1, 4)))
    with pytest.raises(ValueError, match="values"):
        gradient(np.zeros((2, 2, 2, 2)))
    with pytest.raises(ValueError, match="spacing"):
        gradient(vals, spacing=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="points"):
        gradient(vals, points=[[0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="points"):
        gradient(vals, points=[[np.nan, 0.0]])
    with pytest.raises(TypeError, match="values"):
        gradient(vals.astype(str))
    with pytest.raises(ValueError, match="grid.*spacing"):
        gradient(vals, grid=UniformGrid(vals.shape), spacing=1.0)
    v0 = vals.copy()
    vals.flags.writeable = False
    gradient(vals, points=[[1.0, 1.0]])
    np.testing.assert_array_equal(vals, v0)


def test_barycentric_errors_and_inputs():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    grid = UnstructuredGrid(pts, [[0, 1, 2]], "triangle")
    values = np.array([1.0, 2.0, 3.0])
    with pytest.raises(TypeError, match="grid"):
        barycentric(values, [[0.1, 0.1]], grid=UniformGrid((2, 2)))
    with pytest.raises(ValueError, match="values"):
        barycentric(values[:2], [[0.1, 0.1]], grid=grid)
    with pytest.raises(ValueError, match="points"):
        barycentric(values, [[0.1, 0.1, 0.1]], grid=grid)
    with pytest.raises(ValueError, match="points"):
        barycentric(values, [[np.nan, 0.1]], grid=grid)
    with pytest.raises(ValueError, match="points"):
        barycentric(values, np.zeros((0, 2)), grid=grid)
    with pytest.raises(TypeError, match="values"):
        barycentric(values.astype(str), [[0.1, 0.1]], grid=grid)
    q = np.array([[0.25, 0.25]])
    values.flags.writeable = False
    q.flags.writeable = False
    np.testing.assert_allclose(barycentric(values, q, grid=grid), [1.75])


def test_idw_errors_and_inputs():
    samples = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    values = np.array([1.0, 2.0, 3.0])
    q = np.array([[0.2, 0.2]])
    with pytest.raises(ValueError, match="values"):
        idw(values[:2], q, samples=samples)
    with pytest.raises(ValueError, match="points"):
        idw(values, [[0.2, 0.2, 0.2]], samples=samples)
    with pytest.raises(ValueError, match="points"):
        idw(values, [[np.nan, 0.2]], samples=samples)
    with pytest.raises(ValueError, match="samples"):
        idw(values, q, samples=[[np.nan, 0.0], [1.0, 0.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="samples"):
        idw(values, q, samples=np.zeros((0, 2)))
    with pytest.raises(ValueError, match="power"):
        idw(values, q, samples=samples, power=0.0)
    with pytest.raises(ValueError, match="k"):
        idw(values, q, samples=samples, k=0)
    with pytest.raises(TypeError, match="k"):
        idw(values, q, samples=samples, k=2.5)
    with pytest.raises(TypeError, match="samples"):
        idw(values, q, samples="abc")
    for arr in (samples, values, q):
        arr.flags.writeable = False
    s0, v0 = samples.copy(), values.copy()
    idw(values, q, samples=samples, k=2)
    np.testing.assert_array_equal(samples, s0)
    np.testing.assert_array_equal(values, v0)
