"""The shared input checks: normalise good input, name the parameter on bad input."""

import numpy as np
import pytest

from volvis_ref import _validate as v


def test_as_array_normalises_to_contiguous_float64():
    a = np.arange(12, dtype=np.int32).reshape(3, 4)[:, ::2]
    out = v.as_array(a, name="a")
    assert out.dtype == np.float64 and out.flags.c_contiguous
    np.testing.assert_array_equal(out, a)


def test_as_array_keeps_float32_when_dtype_none():
    a = np.ones((2, 2), np.float32)
    assert v.as_array(a, name="a", dtype=None).dtype == np.float32
    assert v.as_array(a.astype(np.int16), name="a", dtype=None).dtype == np.float64


def test_as_array_copy_never_aliases():
    a = np.ones(5)
    out = v.as_array(a, name="a", copy=True)
    out[0] = 7
    assert a[0] == 1


@pytest.mark.parametrize("value, exc, words", [
    (None, TypeError, "got None"),
    ("abc", TypeError, "numbers"),
    (np.array(["a", "b"]), TypeError, "dtype <U1"),
    (np.array([1 + 2j]), TypeError, "complex"),
    ([[1, 2], [3]], ValueError, "rectangular"),
    (np.zeros((0, 3)), ValueError, "at least 1"),
    (np.array([1.0, np.inf]), ValueError, "infinite"),
    (np.array([1.0, np.nan]), ValueError, "NaN"),
])
def test_as_array_errors_name_the_parameter(value, exc, words):
    with pytest.raises(exc, match="thing") as info:
        v.as_array(value, name="thing")
    assert words in str(info.value)


def test_as_array_ndim():
    with pytest.raises(ValueError,
                       match=r"volume must have 3 dimensions, got array of shape \(2, 2\)"):
        v.as_array(np.zeros((2, 2)), name="volume", ndim=3)
    assert v.as_array(np.zeros((2, 2)), name="x", ndim=(2, 3)).shape == (2, 2)


def test_as_array_allow_nan_still_rejects_inf():
    assert np.isnan(v.as_array([1.0, np.nan], name="x", allow_nan=True)[1])
    with pytest.raises(ValueError, match="x contains infinite"):
        v.as_array([1.0, -np.inf], name="x", allow_nan=True)


def test_as_volume_and_image():
    assert v.as_volume(np.zeros((2, 3, 4), np.float32)).dtype == np.float32
    with pytest.raises(ValueError, match="volume must have at least 2"):
        v.as_volume(np.zeros((1, 3, 4)))
    with pytest.raises(ValueError, match="image must have 2 dimensions"):
        v.as_image(np.zeros((2, 3, 4)))


def test_as_points():
    pts = v.as_points([[0, 1, 2]], dim=3)
    assert pts.shape == (1, 3) and pts.dtype == np.float64
    assert v.as_points([1.0, 2.0, 3.0], dim=1).shape == (3, 1)
    with pytest.raises(ValueError,
                       match=r"points must have shape \(n, 3\), got array of shape \(3,\)"):
        v.as_points([1.0, 2.0, 3.0], dim=3)
    with pytest.raises(ValueError, match=r"queries must have shape \(n, 2\)"):
        v.as_points(np.zeros((4, 3)), name="queries", dim=2)
    with pytest.raises(ValueError,
                       match="points contains NaN or infinite coordinates \\(first at row 1\\)"):
        v.as_points([[0.0, 0.0], [np.nan, 0.0]])
    with pytest.raises(ValueError, match="at least 3 point"):
        v.as_points(np.zeros((2, 3)), min_points=3)


def test_as_vector():
    np.testing.assert_array_equal(v.as_vector(2, 3, name="spacing"), [2, 2, 2])
    with pytest.raises(ValueError, match="spacing must be a scalar or a sequence of 3 numbers, "
                                         "got tuple of length 2"):
        v.as_vector((1, 2), 3, name="spacing")
    with pytest.raises(ValueError, match="spacing must be positive"):
        v.as_vector((1, 0, 2), 3, name="spacing", positive=True)
    with pytest.raises(ValueError, match="origin must be finite"):
        v.as_vector((1, np.nan, 2), 3, name="origin")
    with pytest.raises(TypeError, match="origin"):
        v.as_vector("abc", 3, name="origin")


def test_as_scalar_and_int():
    assert v.as_scalar(np.float32(0.5), name="level") == 0.5
    with pytest.raises(TypeError, match="level must be a real number"):
        v.as_scalar("0.5", name="level")
    with pytest.raises(TypeError, match="level"):
        v.as_scalar(True, name="level")
    with pytest.raises(ValueError, match="step must be positive"):
        v.as_scalar(0, name="step", positive=True)
    with pytest.raises(ValueError, match="level must not be NaN"):
        v.as_scalar(float("nan"), name="level")
    assert v.as_int(np.int64(3), name="k", low=1) == 3
    with pytest.raises(TypeError, match="k must be an integer"):
        v.as_int(3.0, name="k")
    with pytest.raises(ValueError, match="k must be >= 1, got 0"):
        v.as_int(0, name="k", low=1)


def test_as_shape_choice_rng():
    assert v.as_shape((4, 5), ndim=2) == (4, 5)
    assert v.as_shape(7) == (7,)
    with pytest.raises(ValueError, match=r"shape\[1\] must be >= 2, got 1"):
        v.as_shape((4, 1), min_size=2)
    with pytest.raises(TypeError, match=r"shape\[0\] must be an integer"):
        v.as_shape((4.0, 5))
    with pytest.raises(ValueError, match="shape must have 3 entries, got 2"):
        v.as_shape((4, 5), ndim=3)
    assert v.as_choice("mip", ("mip", "composite"), name="mode") == "mip"
    with pytest.raises(ValueError, match="mode must be one of 'mip', 'composite', got str 'x'"):
        v.as_choice("x", ("mip", "composite"), name="mode")
    g = np.random.default_rng(1)
    assert v.as_rng(g) is g
    assert v.as_rng(5).integers(1000) == np.random.default_rng(5).integers(1000)
    with pytest.raises(TypeError, match="rng must be"):
        v.as_rng("seed")


def test_validators_never_modify_input():
    a = np.array([[3.0, 1.0], [2.0, 5.0]])
    before = a.copy()
    v.as_array(a, name="a", copy=True)[:] = 0
    v.as_points(a, dim=2)
    v.as_image(a)
    np.testing.assert_array_equal(a, before)
