"""volvis_ref.interpolate.gradient: finite differences on grids, interpolated at points."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.naive.interpolate import naive_gradient, naive_multilinear
from volvis_ref.grids import RectilinearGrid, UniformGrid
from volvis_ref.interpolate import gradient

SETTINGS = settings(max_examples=30, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@pytest.mark.parametrize("d", [1, 2, 3])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_gradient_equals_numpy_and_naive(d, dtype):
    rng = np.random.default_rng(d)
    shape = (5, 2, 7)[:d]
    values = rng.normal(size=shape).astype(dtype)
    spacing = rng.uniform(0.2, 2.0, size=d)
    got = gradient(values, spacing=spacing)
    parts = np.gradient(values.astype(np.float64), *spacing)
    want = np.stack([parts] if d == 1 else parts, -1)
    assert got.shape == shape + (d,) and got.dtype == np.float64
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got, naive_gradient(values, spacing=spacing), rtol=1e-12,
                               atol=1e-12)


@given(seed=st.integers(0, 2**32 - 1), d=st.integers(1, 3))
@SETTINGS
def test_gradient_equals_naive_hypothesis(seed, d):
    rng = np.random.default_rng(seed)
    shape = tuple(int(s) for s in rng.integers(2, 6, size=d))
    values = rng.normal(size=shape)
    spacing = rng.uniform(0.1, 3.0, size=d)
    np.testing.assert_allclose(gradient(values, spacing=spacing),
                               naive_gradient(values, spacing=spacing), rtol=1e-12, atol=1e-12)


@given(seed=st.integers(0, 2**32 - 1), coef=st.lists(st.floats(-5, 5), min_size=3, max_size=3))
@SETTINGS
def test_gradient_is_exact_for_linear_fields(seed, coef):
    rng = np.random.default_rng(seed)
    shape = tuple(int(s) for s in rng.integers(2, 6, size=3))
    spacing = rng.uniform(0.2, 2.0, size=3)
    origin = rng.uniform(-2, 2, size=3)
    mesh = np.meshgrid(*[origin[a] + np.arange(shape[a]) * spacing[a] for a in range(3)],
                       indexing="ij")
    values = 1.0 + sum(c * m for c, m in zip(coef, mesh))
    g = gradient(values, spacing=spacing, origin=origin)
    np.testing.assert_allclose(g, np.broadcast_to(coef, shape + (3,)), atol=1e-9)
    points = origin + rng.random((40, 3)) * (np.array(shape) - 1) * spacing
    gp = gradient(values, spacing=spacing, origin=origin, points=points)
    np.testing.assert_allclose(gp, np.broadcast_to(coef, (40, 3)), atol=1e-9)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_gradient_at_points_interpolates_the_field(d):
    rng = np.random.default_rng(10 + d)
    shape = (6, 5, 4)[:d]
    values = rng.normal(size=shape)
    spacing = np.array([0.5, 2.0, 1.0])[:d]
    origin = np.array([1.0, -1.0, 0.5])[:d]
    points = origin + rng.uniform(-0.1, 1.1, size=(80, d)) * (np.array(shape) - 1) * spacing
    got = gradient(values, spacing=spacing, origin=origin, points=points, fill_value=-9.0)
    field = naive_gradient(values, spacing=spacing)
    assert got.shape == (80, d)
    for a in range(d):
        want = naive_multilinear(field[..., a], points, spacing=spacing, origin=origin,
                                 fill_value=-9.0)
        np.testing.assert_allclose(got[:, a], want, rtol=1e-12, atol=1e-12)


def test_gradient_on_grids():
    rng = np.random.default_rng(3)
    values = rng.normal(size=(5, 6, 4))
    g = UniformGrid(values.shape, spacing=(0.5, 1.0, 2.0), origin=(1.0, 2.0, 3.0))
    np.testing.assert_allclose(gradient(values, grid=g),
                               gradient(values, spacing=(0.5, 1.0, 2.0)), rtol=1e-14)
    axes = [np.cumsum(rng.uniform(0.2, 1.0, size=n)) for n in values.shape]
    got = gradient(values, grid=RectilinearGrid(axes))
    np.testing.assert_allclose(got, np.stack(np.gradient(values, *axes), -1), rtol=1e-10,
                               atol=1e-12)
    pts = np.array([[a[1] for a in axes]])
    np.testing.assert_allclose(gradient(values, grid=RectilinearGrid(axes), points=pts)[0],
                               got[1, 1, 1], rtol=1e-12)


def test_gradient_example_and_nan():
    np.testing.assert_allclose(gradient([0.0, 1.0, 4.0, 9.0], spacing=0.5)[:, 0],
                               [2.0, 4.0, 8.0, 10.0])
    g = gradient([0.0, np.nan, 4.0, 9.0, 16.0])[:, 0]
    # the central difference at a NaN sample does not use it; its neighbours' do
    np.testing.assert_array_equal(g, [np.nan, 2.0, np.nan, 6.0, 7.0])
