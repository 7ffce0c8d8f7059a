"""volvis_ref.render.slicing: axis-aligned and oblique slices, multi-planar reformatting."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.naive.render_extras import naive_oblique_slice
from volvis_ref.render.slicing import Slice, mpr, slice_volume

SETTINGS = settings(max_examples=25, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])
SPACING = np.array([0.5, 1.0, 2.0])
ORIGIN = np.array([-1.0, 2.0, 0.5])


def _volume(seed=0, shape=(6, 7, 8), dtype=np.float64):
    return np.random.default_rng(seed).normal(size=shape).astype(dtype)


def _linear_field(shape=(9, 10, 11), coef=(0.7, -1.3, 0.4), c0=2.0):
    idx = np.stack(np.meshgrid(*[np.arange(n) for n in shape], indexing="ij"), -1)
    pts = ORIGIN + idx * SPACING
    return c0 + pts @ np.asarray(coef), np.asarray(coef), c0


# ----------------------------------------------------------------- axis-aligned

@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("axis", [0, 1, 2])
def test_axis_slice_equals_volume_index_exactly(axis, dtype):
    v = _volume(dtype=dtype)
    for index in range(v.shape[axis]):
        s = slice_volume(v, axis=axis, index=index, spacing=SPACING, origin=ORIGIN)
        assert s.image.dtype == np.float64
        np.testing.assert_array_equal(s.image, np.take(v, index, axis=axis))
        assert s.axis == axis and s.index == index


def test_axis_slice_geometry():
    v = _volume()
    s = slice_volume(v, axis=1, index=3, spacing=SPACING, origin=ORIGIN)
    assert s.image.shape == (6, 8)
    pts = s.points()
    for r, c in [(0, 0), (5, 7), (2, 4)]:
        np.testing.assert_allclose(pts[r, c], ORIGIN + np.array([r, 3, c]) * SPACING)
    np.testing.assert_allclose(s.corners[2], ORIGIN + np.array([5, 3, 7]) * SPACING)
    np.testing.assert_array_equal(s.normal, [0, 1, 0])
    assert s.shape == (6, 8)
    assert len(s.extent()) == 4


def test_axis_slice_default_middle_and_negative_index():
    v = _volume()
    np.testing.assert_array_equal(slice_volume(v, axis=2).image, v[:, :, 4])
    np.testing.assert_array_equal(slice_volume(v, axis=0, index=-1).image, v[-1])


def test_axis_slice_through_point_between_planes_blends_linearly():
    v = _volume()
    p = ORIGIN + np.array([2.25, 0.0, 0.0]) * SPACING
    s = slice_volume(v, axis=0, point=p, spacing=SPACING, origin=ORIGIN)
    np.testing.assert_allclose(s.image, 0.75 * v[2] + 0.25 * v[3], atol=1e-12)
    on = slice_volume(v, axis=0, point=ORIGIN + 4 * SPACING, spacing=SPACING, origin=ORIGIN)
    np.testing.assert_array_equal(on.image, v[4])
    last = slice_volume(v, axis=2, point=ORIGIN + 7 * SPACING, spacing=SPACING, origin=ORIGIN)
    np.testing.assert_array_equal(last.image, v[:, :, 7])


def test_mpr_three_slices_through_point():
    v = _volume()
    p = ORIGIN + np.array([1, 4, 6]) * SPACING
    a, b, c = mpr(v, p, spacing=SPACING, origin=ORIGIN)
    np.testing.assert_array_equal(a.image, v[1])
    np.testing.assert_array_equal(b.image, v[:, 4])
    np.testing.assert_array_equal(c.image, v[:, :, 6])
    centre = mpr(v)
    assert [s.axis for s in centre] == [0, 1, 2]
    np.testing.assert_allclose(centre[0].image, 0.5 * (v[2] + v[3]))


# ----------------------------------------------------------------- oblique

@pytest.mark.parametrize("normal", [(1, 1, 0), (1, 2, 3), (0, 0, 1), (-0.3, 0.2, 0.9)])
def test_oblique_slice_of_linear_field_is_exact(normal):
    vol, coef, c0 = _linear_field()
    centre = ORIGIN + np.array([4.0, 4.5, 5.0]) * SPACING
    s = slice_volume(vol, spacing=SPACING, origin=ORIGIN, point=centre, normal=normal,
                     size=(6.0, 5.0), resolution=(23, 19))
    pts = s.points()
    expected = c0 + pts @ coef
    inside = ~np.isnan(s.image)
    assert inside.mean() > 0.3
    np.testing.assert_allclose(s.image[inside], expected[inside], atol=1e-10)
    # Outside pixels are really outside the volume.
    lo, hi = ORIGIN, ORIGIN + (np.array(vol.shape) - 1) * SPACING
    out = ~inside
    assert np.all(np.any((pts[out] < lo - 1e-9) | (pts[out] > hi + 1e-9), axis=1))


def test_oblique_geometry_is_orthonormal_and_centred():
    vol, _, _ = _linear_field()
    n = np.array([1.0, 2.0, 2.0])
    p = np.array([1.0, 5.0, 9.0])
    s = slice_volume(vol, spacing=SPACING, origin=ORIGIN, point=p, normal=n, up=(1, 0, 0),
                     size=4.0, resolution=(5, 9))
    np.testing.assert_allclose(s.normal, n / 3)
    np.testing.assert_allclose(s.center, p)
    assert abs(np.dot(s.row_step, s.normal)) < 1e-12
    assert abs(np.dot(s.col_step, s.normal)) < 1e-12
    assert abs(np.dot(s.row_step, s.col_step)) < 1e-12
    np.testing.assert_allclose(np.linalg.norm(s.row_step), 1.0)
    np.testing.assert_allclose(np.linalg.norm(s.col_step), 0.5)
    # Row 0 is at the top: moving down a row goes against `up`.
    assert np.dot(s.row_step, [1, 0, 0]) < 0
    # right = up x normal: the columns run along it.
    np.testing.assert_allclose(np.cross(s.col_step, -s.row_step) / 0.5, s.normal, atol=1e-12)


def test_oblique_axis_normal_on_grid_plane_reproduces_grid_samples():
    v = _volume(shape=(5, 6, 7))
    # normal along axis 0 through grid plane 2, up along -axis 1, size matched to the grid.
    p = np.array([2.0, 2.5, 3.0])
    s = slice_volume(v, point=p, normal=(1, 0, 0), up=(0, -1, 0), size=(5.0, 6.0),
                     resolution=(6, 7))
    # right = up x normal = (0,-1,0) x (1,0,0) = (0,0,1): columns along +k, rows along +j.
    np.testing.assert_allclose(s.image, v[2], atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_oblique_matches_naive_twin(seed):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(5, 6, 4))
    normal = rng.normal(size=3)
    s = slice_volume(v, spacing=SPACING, origin=ORIGIN, normal=normal,
                     resolution=(9, 11))
    ref = naive_oblique_slice(v, s.corner, s.row_step, s.col_step, s.shape, SPACING, ORIGIN)
    np.testing.assert_allclose(s.image, ref, atol=1e-12, equal_nan=True)


@SETTINGS
@given(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
       st.integers(0, 1000))
def test_oblique_matches_naive_twin_hypothesis(normal, seed):
    if np.linalg.norm(normal) < 1e-3:
        return
    v = np.random.default_rng(seed).random((4, 5, 3))
    s = slice_volume(v, normal=normal, resolution=7)
    ref = naive_oblique_slice(v, s.corner, s.row_step, s.col_step, s.shape, np.ones(3),
                              np.zeros(3))
    np.testing.assert_allclose(s.image, ref, atol=1e-12, equal_nan=True)


def test_oblique_default_size_covers_the_volume_and_orders():
    v = _volume(shape=(8, 8, 8))
    s = slice_volume(v, normal=(1, 1, 1))
    diag = np.sqrt(3) * 7
    np.testing.assert_allclose(np.linalg.norm(s.corners[1] - s.corners[0]), diag)
    assert s.image.shape == (int(np.ceil(diag)) + 1,) * 2
    for order in ("nearest", "cubic"):
        t = slice_volume(v, normal=(1, 1, 1), order=order, fill_value=-7.0, resolution=16)
        assert np.any(t.image == -7.0) and np.all(np.isfinite(t.image))
    near = slice_volume(v, normal=(0, 0, 1), up=(1, 0, 0), order="nearest", size=(7, 7),
                        resolution=8, point=(3.5, 3.5, 2.2))
    # up = +i on rows going up: row r is i = 7 - r; right = up x normal = -j.
    np.testing.assert_array_equal(near.image, v[::-1, ::-1, 2])


# ----------------------------------------------------------------- bad input

@pytest.mark.parametrize("kwargs, exc, word", [
    (dict(), ValueError, "axis"),
    (dict(axis=0, normal=(1, 0, 0)), ValueError, "axis"),
    (dict(axis=3), ValueError, "axis"),
    (dict(axis=1.0), TypeError, "axis"),
    (dict(axis=0, index=6), ValueError, "index"),
    (dict(axis=0, index=2, point=(0, 0, 0)), ValueError, "index"),
    (dict(axis=0, point=(10, 0, 0)), ValueError, "point"),
    (dict(axis=0, up=(0, 1, 0)), ValueError, "up"),
    (dict(axis=0, resolution=5), ValueError, "resolution"),
    (dict(normal=(0, 0, 0)), ValueError, "normal"),
    (dict(normal=(1, 0)), ValueError, "normal"),
    (dict(normal=(1, 0, np.nan)), ValueError, "normal"),
    (dict(normal=(1, 0, 0), up=(2, 0, 0)), ValueError, "up"),
    (dict(normal=(1, 0, 0), index=2), ValueError, "index"),
    (dict(normal=(1, 0, 0), size=(0, 1)), ValueError, "size"),
    (dict(normal=(1, 0, 0), resolution=(1, 4)), ValueError, "resolution"),
    (dict(normal=(1, 0, 0), order="quintic"), ValueError, "order"),
    (dict(normal=(1, 0, 0), spacing=(1, -1, 1)), ValueError, "spacing"),
    (dict(normal=(1, 0, 0), origin=(0, 0)), ValueError, "origin"),
])
def test_bad_input(kwargs, exc, word):
    with pytest.raises(exc, match=word):
        slice_volume(_volume(), **kwargs)


@pytest.mark.parametrize("volume, exc", [
    (np.zeros((4, 4)), ValueError),
    (np.zeros((4, 1, 4)), ValueError),
    (np.full((3, 3, 3), np.inf), ValueError),
    (np.array([[["a"]]]), TypeError),
])
def test_bad_volume(volume, exc):
    with pytest.raises(exc, match="volume"):
        slice_volume(volume, axis=0)
    with pytest.raises(exc, match="volume"):
        mpr(volume)


def test_nan_samples_propagate():
    v = _volume()
    v[2, 3, 4] = np.nan
    s = slice_volume(v, axis=0, index=2)
    assert np.isnan(s.image[3, 4]) and np.isfinite(s.image).sum() == s.image.size - 1
    o = slice_volume(v, normal=(1, 0, 0), point=(2.0, 3.0, 4.0), up=(0, 1, 0), size=(2, 2),
                     resolution=3)
    assert np.isnan(o.image[1, 1])


def test_inputs_not_modified():
    v = _volume()
    c = v.copy()
    p = np.array([1.0, 2.0, 3.0])
    n = np.array([1.0, 1.0, 0.0])
    s = slice_volume(v, axis=0, index=1)
    s.image[:] = 0.0                      # the image is a copy, not a view of the volume
    slice_volume(v, normal=n, point=p)
    mpr(v, p)
    np.testing.assert_array_equal(v, c)
    np.testing.assert_array_equal(p, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(n, [1.0, 1.0, 0.0])
    assert isinstance(s, Slice)
