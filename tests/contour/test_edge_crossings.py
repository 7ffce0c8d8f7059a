"""edge_crossings: naive twin, the dual-contouring vertices it feeds, options, bad input."""

import numpy as np
import pytest

from tests.naive.dual_contouring import _hermite, _usable
from volvis_ref import datasets
from volvis_ref.contour import EdgeCrossings, edge_crossings, surface_nets


def _naive(volume, level, *, gradient=None, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0),
           mask=None):
    """``(lower, axis, points, gradients)`` of the naive twin, edges in sorted order."""
    f = _usable(volume, mask)
    out = _hermite(f, level, gradient, np.asarray(spacing, float), np.asarray(origin, float))
    edges = sorted(out)
    lower = np.array([p for p, _ in edges], dtype=np.int64).reshape(-1, 3)
    axis = np.array([a for _, a in edges], dtype=np.int64)
    points = np.array([out[e][0] for e in edges]).reshape(-1, 3)
    gradients = np.array([out[e][1] for e in edges]).reshape(-1, 3)
    return lower, axis, points, gradients


def _assert_same(got, want):
    lower, axis, points, gradients = want
    np.testing.assert_array_equal(got.lower, lower)
    np.testing.assert_array_equal(got.axis, axis)
    np.testing.assert_allclose(got.points, points, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.gradients, gradients, rtol=1e-12, atol=1e-12)


def test_matches_the_naive_twin_on_random_fields():
    rng = np.random.default_rng(7)
    for shape in [(2, 2, 2), (3, 4, 5), (6, 5, 4)]:
        f = rng.normal(size=shape)
        got = edge_crossings(f, 0.1)
        assert isinstance(got, EdgeCrossings)
        assert got.lower.dtype == np.int64 and got.axis.dtype == np.int64
        assert got.points.dtype == np.float64 and got.gradients.dtype == np.float64
        _assert_same(got, _naive(f, 0.1))


def test_edges_in_c_order_of_the_lower_end_then_by_axis():
    f = datasets.sphere(shape=(9, 10, 11), dtype=np.float64).values
    got = edge_crossings(f, 0.0)
    key = (np.ravel_multi_index(got.lower.T, f.shape) * 3 + got.axis)
    assert got.lower.shape[0] > 100
    assert np.all(np.diff(key) > 0)


def test_physical_coordinates_and_a_field():
    field = datasets.sphere(shape=(8, 9, 10), dtype=np.float64)
    got = edge_crossings(field, 0.0)
    _assert_same(got, _naive(field.values, 0.0, spacing=field.spacing, origin=field.origin))
    sp, org = (0.5, 2.0, 1.5), (-1.0, 3.0, 0.25)
    got = edge_crossings(field.values, 0.0, spacing=sp, origin=org)
    _assert_same(got, _naive(field.values, 0.0, spacing=sp, origin=org))
    # the crossing lies on its edge, between the two end points
    lo = np.asarray(org) + got.lower * sp
    off = got.points - lo
    along = off[np.arange(off.shape[0]), got.axis]
    assert np.all((along >= 0) & (along <= np.asarray(sp)[got.axis]))
    off[np.arange(off.shape[0]), got.axis] = 0.0
    assert np.all(off == 0.0)


def test_given_gradient_array_and_function():
    rng = np.random.default_rng(3)
    f = rng.normal(size=(4, 5, 3))
    grad = rng.normal(size=f.shape + (3,))
    _assert_same(edge_crossings(f, 0.0, gradient=grad), _naive(f, 0.0, gradient=grad))
    got = edge_crossings(f, 0.0, gradient=lambda q: 2.0 * q)
    np.testing.assert_array_equal(got.gradients, 2.0 * got.points)


def test_gradient_function_result_is_copied():
    f = np.zeros((2, 2, 2))
    f[0, 0, 0] = 1.0
    held = np.ones((3, 3))
    got = edge_crossings(f, 0.5, gradient=lambda q: held)
    got.gradients[:] = 7.0
    assert np.all(held == 1.0)


def test_exact_ends_on_the_level():
    f = np.zeros((2, 2, 2))
    f[0, 0, 0] = 0.5
    f[1, 1, 1] = 2.0
    got = edge_crossings(f, 0.5)
    # (0, 0, 0) is positive (>= level): its three edges cross exactly at it
    at_origin = np.all(got.lower == 0, axis=1)
    assert at_origin.sum() == 3
    np.testing.assert_array_equal(got.points[at_origin], np.zeros((3, 3)))
    _assert_same(got, _naive(f, 0.5))


def test_nan_and_mask_make_samples_unusable():
    rng = np.random.default_rng(11)
    f = rng.normal(size=(5, 4, 6))
    mask = rng.random(f.shape) > 0.2
    got = edge_crossings(f, 0.0, mask=mask)
    want = _naive(f, 0.0, mask=mask)
    np.testing.assert_array_equal(got.lower, want[0])
    np.testing.assert_array_equal(got.axis, want[1])
    np.testing.assert_allclose(got.points, want[2], rtol=0, atol=1e-12)
    # a gradient that needs a masked sample is NaN, like np.gradient of the NaN field
    np.testing.assert_allclose(got.gradients, want[3], rtol=1e-12, atol=1e-12)
    assert np.isnan(got.gradients).any()
    g = f.copy()
    g[~mask] = np.nan
    nan_field = edge_crossings(g, 0.0)
    for a, b in zip(got, nan_field):
        np.testing.assert_array_equal(a, b)


def test_feeds_the_surface_nets_vertex():
    # surface nets puts a cell's vertex at the mean of its crossings
    rng = np.random.default_rng(5)
    f = rng.normal(size=(2, 2, 2))
    level = float(np.median(f))
    got = edge_crossings(f, level)
    mesh = surface_nets(f, level)
    np.testing.assert_allclose(mesh.vertices[0], got.points.mean(axis=0), rtol=0, atol=1e-12)


def test_no_sign_change_gives_empty_arrays():
    got = edge_crossings(np.ones((3, 3, 3)), 0.5)
    assert got.lower.shape == (0, 3) and got.axis.shape == (0,)
    assert got.points.shape == (0, 3) and got.gradients.shape == (0, 3)


@pytest.mark.parametrize("kwargs, error, words", [
    (dict(volume=np.zeros((3, 3)), level=0.5), ValueError, "volume"),
    (dict(volume=np.zeros((1, 3, 3)), level=0.5), ValueError, "volume"),
    (dict(volume=np.zeros((2, 2, 2)), level=np.nan), ValueError, "level"),
    (dict(volume=np.full((2, 2, 2), np.inf), level=0.5), ValueError, "infinite"),
    (dict(volume=np.zeros((2, 2, 2)), level=0.5, gradient=np.zeros((2, 2, 2))), ValueError,
     "gradient"),
    (dict(volume=np.zeros((2, 2, 2)), level=0.5, mask=np.ones((2, 2, 2))), TypeError, "mask"),
])
def test_bad_input_names_the_parameter(kwargs, error, words):
    with pytest.raises(error, match=words):
        edge_crossings(**kwargs)
