"""The inline stencils against NumPy: lerp, bilinear, trilinear, grid derivatives."""

import numpy as np
import pytest

from volvis_ref import _stencil
from volvis_ref._jit import exact_kernel, kernel


@kernel
def _all_derivatives(vol, h, nan_policy):
    n0, n1, n2 = vol.shape
    out = np.empty((n0, n1, n2, 3))
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                for a in range(3):
                    out[i, j, k, a] = _stencil.derivative(vol, i, j, k, a, h[a], nan_policy)
    return out


@kernel
def _all_rectilinear(vol, x0, x1, x2):
    n0, n1, n2 = vol.shape
    out = np.empty((n0, n1, n2, 3))
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                out[i, j, k, 0] = _stencil.derivative_rectilinear(vol, i, j, k, 0, x0)
                out[i, j, k, 1] = _stencil.derivative_rectilinear(vol, i, j, k, 1, x1)
                out[i, j, k, 2] = _stencil.derivative_rectilinear(vol, i, j, k, 2, x2)
    return out


@kernel
def _cells(vol, uvw):
    out = np.empty(uvw.shape[0])
    for p in range(uvw.shape[0]):
        i = int(uvw[p, 0])
        j = int(uvw[p, 1])
        k = int(uvw[p, 2])
        out[p] = _stencil.trilinear(vol, i, j, k, uvw[p, 0] - i, uvw[p, 1] - j, uvw[p, 2] - k)
    return out


@kernel
def _cells2(img, uv):
    out = np.empty(uv.shape[0])
    for p in range(uv.shape[0]):
        i = int(uv[p, 0])
        j = int(uv[p, 1])
        out[p] = _stencil.bilinear(img, i, j, uv[p, 0] - i, uv[p, 1] - j)
    return out


@kernel
def _lerp(a, b, t):
    return _stencil.lerp(a, b, t)


@exact_kernel
def _lerp_exact(a, b, t):
    return _stencil.lerp(a, b, t)


def test_lerp_ends():
    rng = np.random.default_rng(0)
    for a, b in rng.normal(size=(200, 2)) * 1e3:
        # strict IEEE: both ends exact; fast-math: to a rounding
        assert _lerp_exact(a, b, 0.0) == a and _lerp_exact(a, b, 1.0) == b
        assert _lerp(a, b, 0.0) == pytest.approx(a, rel=1e-15, abs=1e-12)
        assert _lerp(a, b, 1.0) == pytest.approx(b, rel=1e-15, abs=1e-12)
    assert _lerp(2.0, 6.0, 0.25) == 3.0 and _lerp_exact(2.0, 6.0, 0.75) == 5.0


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_trilinear_matches_map_coordinates(dtype):
    from scipy.ndimage import map_coordinates

    rng = np.random.default_rng(1)
    vol = rng.normal(size=(5, 6, 7)).astype(dtype)
    uvw = rng.random((500, 3)) * (np.array(vol.shape) - 1 - 1e-9)
    np.testing.assert_allclose(_cells(vol, uvw), map_coordinates(vol.astype(float), uvw.T,
                                                                 order=1), rtol=0, atol=1e-12)
    img = vol[:, :, 0]
    np.testing.assert_allclose(_cells2(img, uvw[:, :2]),
                               map_coordinates(img.astype(float), uvw[:, :2].T, order=1),
                               rtol=0, atol=1e-12)


def test_trilinear_reproduces_a_trilinear_function():
    g = np.mgrid[0:4, 0:5, 0:3].astype(float)
    f = 1 + 2 * g[0] - g[1] + 0.5 * g[2] + 0.25 * g[0] * g[1] * g[2]
    x = np.array([[1.25, 2.5, 0.75], [2.999, 3.999, 1.999], [0.0, 0.0, 0.0]])
    want = 1 + 2 * x[:, 0] - x[:, 1] + 0.5 * x[:, 2] + 0.25 * x.prod(axis=1)
    np.testing.assert_allclose(_cells(f, x), want, rtol=1e-12)


def test_derivative_propagate_is_numpy_gradient():
    rng = np.random.default_rng(2)
    vol = rng.normal(size=(4, 5, 6))
    vol[2, 3, 1] = np.nan
    h = np.array([0.5, 1.0, 2.0])
    want = np.stack(np.gradient(vol, *h), axis=-1)
    got = _all_derivatives(vol, h, _stencil.NAN_PROPAGATE)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    np.testing.assert_allclose(got, want, rtol=1e-12, equal_nan=True)


def test_derivative_one_sided_skips_a_nan_neighbour():
    vol = np.zeros((5, 1, 1))
    vol[:, 0, 0] = [0.0, 1.0, 4.0, np.nan, 16.0]
    h = np.ones(3)
    got = _all_derivatives(vol, h, _stencil.NAN_ONE_SIDED)[:, 0, 0, 0]
    # one-sided at the border (0) and next to the NaN (2); the NaN sample itself has two
    # finite neighbours (central); the last one has a NaN and the border (0)
    assert list(got) == [1.0, 2.0, 3.0, (16.0 - 4.0) / 2, 0.0]
    lone = np.array([np.nan, 1.0, np.nan]).reshape(3, 1, 1)
    assert _all_derivatives(lone, h, _stencil.NAN_ONE_SIDED)[1, 0, 0, 0] == 0.0


def test_rectilinear_derivative_is_numpy_gradient_with_coordinates():
    rng = np.random.default_rng(3)
    axes = [np.cumsum(rng.random(n) + 0.1) for n in (4, 5, 6)]
    vol = rng.normal(size=(4, 5, 6))
    want = np.stack(np.gradient(vol, *axes), axis=-1)
    np.testing.assert_allclose(_all_rectilinear(vol, *axes), want, rtol=1e-12)
