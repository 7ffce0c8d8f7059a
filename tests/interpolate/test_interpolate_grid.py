"""volvis_ref.interpolate on grids: nearest, linear, bilinear, trilinear, cubic."""

import importlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.ndimage import map_coordinates

from tests.naive.interpolate import (
    naive_cubic,
    naive_multilinear,
    naive_multilinear_rectilinear,
    naive_nearest,
)
from volvis_ref.grids import RectilinearGrid, UniformGrid
from volvis_ref.interpolate import bilinear, cubic, linear, nearest, trilinear

LINEAR = {1: linear, 2: bilinear, 3: trilinear}
DTYPES = [np.float32, np.float64]
SETTINGS = settings(max_examples=40, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def _case(d, dtype, seed, *, shape=None, n=200, margin=0.3):
    """Random samples, spacing, origin and points (some outside the grid)."""
    rng = np.random.default_rng(seed)
    shape = shape or tuple(int(s) for s in rng.integers(2, 7, size=d))
    values = rng.normal(size=shape).astype(dtype)
    spacing = rng.uniform(0.3, 2.0, size=d)
    origin = rng.uniform(-3, 3, size=d)
    extent = (np.array(shape) - 1) * spacing
    points = origin + rng.uniform(-margin, 1 + margin, size=(n, d)) * extent
    return values, spacing, origin, points


def _with_grid_points(values, spacing, origin, points):
    """Add every grid point and the cell-face midpoints along axis 0 to ``points``."""
    idx = np.stack(np.meshgrid(*[np.arange(s) for s in values.shape], indexing="ij"), -1)
    grid_points = origin + idx.reshape(-1, values.ndim) * spacing
    return np.concatenate([points, grid_points])


# --------------------------------------------------------------------------- linear family


@pytest.mark.parametrize("d", [1, 2, 3])
@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("seed", range(4))
def test_linear_family_matches_naive(d, dtype, seed):
    values, spacing, origin, points = _case(d, dtype, seed)
    points = _with_grid_points(values, spacing, origin, points)
    got = LINEAR[d](values, points, spacing=spacing, origin=origin)
    want = naive_multilinear(values, points, spacing=spacing, origin=origin)
    assert got.dtype == np.float64 and got.shape == (len(points),)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@given(d=st.integers(1, 3), seed=st.integers(0, 2**32 - 1),
       dtype=st.sampled_from(DTYPES), fill=st.sampled_from([np.nan, 0.0, -7.5]))
@SETTINGS
def test_linear_family_matches_naive_hypothesis(d, seed, dtype, fill):
    values, spacing, origin, points = _case(d, dtype, seed, n=30)
    got = LINEAR[d](values, points, spacing=spacing, origin=origin, fill_value=fill)
    want = naive_multilinear(values, points, spacing=spacing, origin=origin, fill_value=fill)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("dtype", DTYPES)
def test_trilinear_equals_scipy_map_coordinates(dtype):
    rng = np.random.default_rng(0)
    vol = rng.random((17, 23, 11)).astype(dtype)
    u = rng.random((5000, 3)) * (np.array(vol.shape) - 1)
    want = map_coordinates(vol.astype(np.float64), u.T, order=1)
    np.testing.assert_allclose(trilinear(vol, u), want, rtol=0, atol=1e-6)


def test_trilinear_large_many_chunks_equals_scipy():
    rng = np.random.default_rng(1)
    vol = rng.random((40, 50, 30), dtype=np.float32)
    u = rng.random((20_011, 3)) * (np.array(vol.shape) - 1)
    u[::97] += 100.0  # a few outside, spread over many chunks
    got = trilinear(vol, u, fill_value=-1.0)
    inside = np.all(u <= np.array(vol.shape) - 1, axis=1)
    np.testing.assert_allclose(got[inside], map_coordinates(vol, u[inside].T, order=1),
                               atol=1e-6)
    assert np.all(got[~inside] == -1.0)


@given(d=st.integers(1, 3), seed=st.integers(0, 2**32 - 1),
       coef=st.lists(st.floats(-10, 10), min_size=4, max_size=4))
@SETTINGS
def test_linear_functions_are_reproduced(d, seed, coef):
    rng = np.random.default_rng(seed)
    shape = tuple(int(s) for s in rng.integers(2, 6, size=d))
    spacing = rng.uniform(0.2, 3.0, size=d)
    origin = rng.uniform(-5, 5, size=d)
    axes = [origin[a] + np.arange(shape[a]) * spacing[a] for a in range(d)]
    mesh = np.meshgrid(*axes, indexing="ij")
    values = coef[0] + sum(c * m for c, m in zip(coef[1:], mesh))
    points = origin + rng.random((50, d)) * (np.array(shape) - 1) * spacing
    want = coef[0] + points @ np.array(coef[1:1 + d])
    got = LINEAR[d](values, points, spacing=spacing, origin=origin)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_samples_are_interpolated_exactly_and_boundary_is_inside(d):
    values, spacing, origin, _ = _case(d, np.float64, 7)
    idx = np.stack(np.meshgrid(*[np.arange(s) for s in values.shape], indexing="ij"), -1)
    points = origin + idx.reshape(-1, d) * spacing
    for f in (LINEAR[d], nearest):
        got = f(values, points, spacing=spacing, origin=origin)
        np.testing.assert_allclose(got, values.reshape(-1), rtol=0, atol=1e-12)
    got = cubic(values, points, spacing=spacing, origin=origin)
    np.testing.assert_allclose(got, values.reshape(-1), rtol=0, atol=1e-12)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_just_outside_is_fill_and_rounding_slack_is_inside(d):
    values = np.ones((3,) * d)
    far = np.full((1, d), 2.0 + 1e-6)
    close = np.full((1, d), 2.0 + 1e-12)
    below = np.full((1, d), -1e-12)
    for f in (LINEAR[d], nearest, cubic):
        assert np.isnan(f(values, far))[0]
        assert f(values, close)[0] == 1.0
        assert f(values, below)[0] == 1.0


def test_linear_accepts_flat_points_and_examples():
    np.testing.assert_allclose(linear([0.0, 10.0, 20.0], [0.25, 1.5, 3.0]), [2.5, 15.0, np.nan])
    vol = np.arange(8.0).reshape(2, 2, 2)
    np.testing.assert_allclose(trilinear(vol, [[0.5, 0.5, 0.5], [1.0, 1.0, 1.0]]), [3.5, 7.0])


def test_nan_sample_propagates_to_touching_cells_only():
    vol = np.zeros((4, 4, 4))
    vol[1, 1, 1] = np.nan
    got = trilinear(vol, [[0.5, 0.5, 0.5], [1.0, 1.0, 1.0], [2.5, 2.5, 2.5], [2.0, 2.0, 2.0]])
    assert np.isnan(got[0]) and np.isnan(got[1])
    assert got[2] == 0.0 and got[3] == 0.0


# --------------------------------------------------------------------------- grids


@pytest.mark.parametrize("d", [1, 2, 3])
def test_uniform_grid_keyword_equals_spacing_origin(d):
    values, spacing, origin, points = _case(d, np.float64, 3)
    grid = UniformGrid(values.shape, spacing=spacing, origin=origin)
    for f in (LINEAR[d], nearest, cubic):
        np.testing.assert_array_equal(f(values, points, grid=grid),
                                      f(values, points, spacing=spacing, origin=origin))


@pytest.mark.parametrize("d", [1, 2, 3])
@pytest.mark.parametrize("dtype", DTYPES)
def test_rectilinear_with_uniform_axes_equals_uniform(d, dtype):
    values, spacing, origin, points = _case(d, dtype, 11)
    axes = [origin[a] + np.arange(values.shape[a]) * spacing[a] for a in range(d)]
    grid = RectilinearGrid(axes)
    got = LINEAR[d](values, points, grid=grid)
    want = LINEAR[d](values, points, spacing=spacing, origin=origin)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    inside = ~np.isnan(want)
    mid = points[inside]
    np.testing.assert_array_equal(nearest(values, mid, grid=grid),
                                  nearest(values, mid, spacing=spacing, origin=origin))


@pytest.mark.parametrize("d", [1, 2, 3])
@pytest.mark.parametrize("seed", range(3))
def test_rectilinear_matches_naive(d, seed):
    rng = np.random.default_rng(seed)
    shape = tuple(int(s) for s in rng.integers(2, 7, size=d))
    axes = [np.cumsum(rng.uniform(0.1, 2.0, size=n)) - 1.0 for n in shape]
    values = rng.normal(size=shape)
    lo = np.array([a[0] for a in axes])
    hi = np.array([a[-1] for a in axes])
    points = lo + rng.uniform(-0.2, 1.2, size=(200, d)) * (hi - lo)
    points = np.concatenate([points, np.stack(np.meshgrid(*axes, indexing="ij"), -1)
                             .reshape(-1, d)])
    got = LINEAR[d](values, points, grid=RectilinearGrid(axes))
    want = naive_multilinear_rectilinear(values, points, axes)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_rectilinear_nearest_picks_the_nearer_grid_line():
    grid = RectilinearGrid([[0.0, 1.0, 4.0]])
    got = nearest([10.0, 20.0, 30.0], [0.4, 0.5, 2.4, 2.5, 2.6, 4.0, 4.1], grid=grid)
    np.testing.assert_array_equal(got, [10.0, 20.0, 20.0, 30.0, 30.0, 30.0, np.nan])


# --------------------------------------------------------------------------- nearest


@pytest.mark.parametrize("d", [1, 2, 3])
@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("seed", range(3))
def test_nearest_matches_naive_and_returns_samples(d, dtype, seed):
    values, spacing, origin, points = _case(d, dtype, seed)
    got = nearest(values, points, spacing=spacing, origin=origin)
    want = naive_nearest(values, points, spacing=spacing, origin=origin)
    np.testing.assert_array_equal(got, want)
    finite = got[~np.isnan(got)]
    assert np.isin(finite, values.astype(np.float64)).all()


def test_nearest_ties_round_up_and_single_sample_axis():
    np.testing.assert_array_equal(nearest([0.0, 10.0, 20.0], [0.49, 0.5, 1.5, 2.0, 2.2]),
                                  [0.0, 10.0, 20.0, 20.0, np.nan])
    np.testing.assert_array_equal(nearest([[5.0, 6.0]], [[0.0, 0.6], [0.1, 0.0]]),
                                  [6.0, np.nan])


@given(d=st.integers(1, 3), seed=st.integers(0, 2**32 - 1))
@SETTINGS
def test_nearest_matches_naive_hypothesis(d, seed):
    values, spacing, origin, points = _case(d, np.float64, seed, n=30)
    np.testing.assert_array_equal(nearest(values, points, spacing=spacing, origin=origin),
                                  naive_nearest(values, points, spacing=spacing, origin=origin))


# --------------------------------------------------------------------------- cubic


@pytest.mark.parametrize("d", [1, 2, 3])
@pytest.mark.parametrize("kind", ["catmull-rom", "bspline"])
@pytest.mark.parametrize("dtype", DTYPES)
def test_cubic_matches_naive(d, kind, dtype):
    values, spacing, origin, points = _case(d, dtype, 5, shape=(5, 2, 6)[:d] if d > 1 else None,
                                            n=150)
    got = cubic(values, points, kind=kind, spacing=spacing, origin=origin)
    want = naive_cubic(values, points, kind=kind, spacing=spacing, origin=origin)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@given(d=st.integers(1, 3), seed=st.integers(0, 2**32 - 1),
       kind=st.sampled_from(["catmull-rom", "bspline"]))
@SETTINGS
def test_cubic_matches_naive_hypothesis(d, seed, kind):
    values, spacing, origin, points = _case(d, np.float64, seed, n=20)
    got = cubic(values, points, kind=kind, spacing=spacing, origin=origin)
    want = naive_cubic(values, points, kind=kind, spacing=spacing, origin=origin)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("d", [1, 2, 3])
@pytest.mark.parametrize("dtype", DTYPES)
def test_bspline_equals_scipy_on_the_whole_domain(d, dtype):
    rng = np.random.default_rng(d)
    shape = (9, 4, 12)[:d]
    values = rng.random(shape).astype(dtype)
    u = rng.random((3000, d)) * (np.array(shape) - 1)
    corners = np.array(np.meshgrid(*[[0.0, n - 1.0] for n in shape], indexing="ij"))
    u = np.concatenate([u, corners.reshape(d, -1).T])
    want = map_coordinates(values.astype(np.float64), u.T, order=3, prefilter=False,
                           mode="nearest")
    np.testing.assert_allclose(cubic(values, u, kind="bspline"), want, rtol=0, atol=1e-6)


def test_cubic_large_volume_uses_interior_and_border_paths():
    rng = np.random.default_rng(2)
    vol = rng.random((30, 20, 25), dtype=np.float32)
    u = rng.random((9000, 3)) * (np.array(vol.shape) - 1)
    want = map_coordinates(vol, u.T, order=3, prefilter=False, mode="nearest")
    np.testing.assert_allclose(cubic(vol, u, kind="bspline"), want, atol=1e-6)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_catmull_rom_reproduces_quadratics_away_from_the_border(d):
    rng = np.random.default_rng(4)
    shape = (8, 7, 9)[:d]
    spacing = np.array([0.5, 1.5, 1.0])[:d]
    axes = [np.arange(n) * h for n, h in zip(shape, spacing)]
    mesh = np.meshgrid(*axes, indexing="ij")
    quad = lambda x: 1.0 + sum((a + 1) * x[a] ** 2 - x[a] for a in range(d))  # noqa: E731
    values = quad(mesh)
    # cells 1 .. n - 3 use no clamped sample
    points = (1 + rng.random((300, d)) * (np.array(shape) - 4)) * spacing
    got = cubic(values, points, spacing=spacing)
    np.testing.assert_allclose(got, quad(points.T), rtol=0, atol=1e-9)


@pytest.mark.parametrize("kind", ["catmull-rom", "bspline"])
def test_cubic_reproduces_linear_functions_inside_and_constants_everywhere(kind):
    rng = np.random.default_rng(6)
    shape = (7, 6, 8)
    mesh = np.meshgrid(*[np.arange(n, dtype=float) for n in shape], indexing="ij")
    lin = 0.5 + 2 * mesh[0] - mesh[1] + 0.25 * mesh[2]
    inner = 1 + rng.random((300, 3)) * (np.array(shape) - 4)
    want = 0.5 + inner @ np.array([2.0, -1.0, 0.25])
    np.testing.assert_allclose(cubic(lin, inner, kind=kind), want, atol=1e-9)
    everywhere = rng.random((300, 3)) * (np.array(shape) - 1)
    np.testing.assert_allclose(cubic(np.full(shape, 3.25), everywhere, kind=kind), 3.25,
                               atol=1e-12)


def test_catmull_rom_is_not_exact_for_quadratics_at_the_border():
    values = np.arange(6.0) ** 2
    got = cubic(values, [0.5])[0]
    assert abs(got - 0.25) > 1e-3  # the clamped sample -1 -> 0 breaks reproduction


def test_cubic_example():
    np.testing.assert_allclose(cubic([0.0, 1.0, 4.0, 9.0, 16.0], [1.5, 2.5]), [2.25, 6.25])


def test_bspline_smooths_samples():
    values = np.zeros(7)
    values[3] = 6.0
    got = cubic(values, [2.0, 3.0, 4.0], kind="bspline")
    np.testing.assert_allclose(got, [1.0, 4.0, 1.0])


# --------------------------------------------------------------------------- dtypes


@pytest.mark.parametrize("f", [nearest, trilinear, cubic])
def test_float32_and_float64_agree_and_integers_work(f):
    rng = np.random.default_rng(9)
    vol = rng.random((6, 7, 8)).astype(np.float32)
    u = rng.random((100, 3)) * 5
    a = f(vol, u)
    b = f(vol.astype(np.float64), u)
    c = f((vol * 100).astype(np.int32), u)
    assert a.dtype == b.dtype == c.dtype == np.float64
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    np.testing.assert_allclose(c, f((vol * 100).astype(np.int32).astype(float), u))


def test_float32_volume_is_not_copied(monkeypatch):
    # the package attribute ``linear`` is the function; the module is in sys.modules
    lin = importlib.import_module("volvis_ref.interpolate.linear")
    kernels = importlib.import_module("volvis_ref.interpolate._linear_kernels")
    seen = {}
    kernel = kernels.trilinear_uniform_kernel

    def spy(values, *args):
        seen["values"] = values
        return kernel(values, *args)

    monkeypatch.setattr(kernels, "trilinear_uniform_kernel", spy)
    vol = np.zeros((4, 4, 4), dtype=np.float32)
    lin.trilinear(vol, [[1.0, 1.0, 1.0]])
    # the kernel reads the caller's buffer itself, through a read-only view
    assert np.shares_memory(seen["values"], vol) and not seen["values"].flags.writeable
