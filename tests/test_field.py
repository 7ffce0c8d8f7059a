"""Field: a scalar field on a uniform grid."""

import numpy as np
import pytest

from volvis_ref.field import Field


def _values(shape=(3, 4, 5), dtype=np.float64):
    return np.arange(np.prod(shape), dtype=dtype).reshape(shape)


def test_defaults():
    f = Field(_values())
    assert f.shape == (3, 4, 5) and f.ndim == 3 and f.size == 60
    assert f.spacing.dtype == np.float64 and f.origin.dtype == np.float64
    np.testing.assert_array_equal(f.spacing, [1, 1, 1])
    np.testing.assert_array_equal(f.origin, [0, 0, 0])
    assert f.name == "" and f.function is None and f.level is None and f.labels is None


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_float_dtype_kept(dtype):
    assert Field(_values(dtype=dtype)).dtype == dtype


@pytest.mark.parametrize("dtype", [np.int16, np.uint8, np.int64, np.bool_])
def test_integers_become_float64(dtype):
    f = Field(np.ones((2, 3), dtype=dtype))
    assert f.dtype == np.float64
    np.testing.assert_array_equal(f.values, 1.0)


@pytest.mark.parametrize("shape", [(7,), (3, 4), (2, 3, 4)])
def test_points_are_origin_plus_index_times_spacing(shape):
    nd = len(shape)
    spacing = np.array([0.5, 2.0, 0.25])[:nd]
    origin = np.array([1.0, -3.0, 10.0])[:nd]
    f = Field(np.zeros(shape), spacing=spacing, origin=origin)
    pts = f.points()
    assert pts.shape == (np.prod(shape), nd) and pts.dtype == np.float64
    index = np.array(list(np.ndindex(*shape)), dtype=np.float64)  # C order
    np.testing.assert_array_equal(pts, origin + index * spacing)


def test_bounds():
    f = Field(np.zeros((3, 5)), spacing=(0.5, 2.0), origin=(1.0, -1.0))
    np.testing.assert_array_equal(f.bounds, [[1.0, 2.0], [-1.0, 7.0]])


def test_scalar_spacing_and_origin_broadcast():
    f = Field(np.zeros((2, 2, 2)), spacing=0.5, origin=-1)
    np.testing.assert_array_equal(f.spacing, [0.5] * 3)
    np.testing.assert_array_equal(f.origin, [-1.0] * 3)


def test_copy_and_read_only():
    a = _values()
    before = a.copy()
    f = Field(a)
    assert not np.shares_memory(f.values, a)
    a[0, 0, 0] = 99.0
    assert f.values[0, 0, 0] == 0.0
    with pytest.raises(ValueError):
        f.values[0, 0, 0] = 1.0
    with pytest.raises(ValueError):
        f.spacing[0] = 2.0
    with pytest.raises(AttributeError):
        f.values = a
    a[0, 0, 0] = 0.0
    np.testing.assert_array_equal(a, before)
    assert a.flags.writeable


def test_from_list_and_from_field():
    f = Field([[1, 2], [3, 4]])
    g = Field(f)
    assert not np.shares_memory(f.values, g.values)
    np.testing.assert_array_equal(g.values, [[1, 2], [3, 4]])


def test_array_protocol():
    f = Field(_values(dtype=np.float32))
    a = np.asarray(f)
    assert a is f.values
    assert np.asarray(f, dtype=np.float64).dtype == np.float64
    c = np.array(f)
    assert not np.shares_memory(c, f.values) and c.flags.writeable
    assert float(np.sum(f)) == float(np.sum(f.values))


def test_labels_and_level():
    lab = np.zeros((2, 3), dtype=np.uint8)
    lab[1] = 4
    f = Field(np.zeros((2, 3)), labels=lab, level=0.5, name="x", function=np.sum)
    assert f.labels.dtype == np.uint8 and not np.shares_memory(f.labels, lab)
    assert not f.labels.flags.writeable
    assert f.level == 0.5 and isinstance(f.level, float)
    assert "x" in repr(f) and "level=0.5" in repr(f)


def test_nan_allowed():
    f = Field(np.array([1.0, np.nan]))
    assert np.isnan(f.values[1])


def test_replace():
    lab = np.ones((2, 3), dtype=np.int32)
    f = Field(np.zeros((2, 3)), spacing=(2, 3), labels=lab, name="a")
    g = f.replace(name="b")
    assert g.name == "b" and f.name == "a"
    np.testing.assert_array_equal(g.spacing, [2, 3])
    assert g.labels is not None
    h = f.replace(values=np.ones((4, 4)))
    assert h.shape == (4, 4) and h.labels is None
    k = f.replace(values=np.ones((2, 3)))
    assert k.labels is not None


def test_grid_property():
    grids = pytest.importorskip("volvis_ref.grids")
    if not hasattr(grids, "UniformGrid"):
        pytest.skip("volvis_ref.grids.UniformGrid not available yet")
    f = Field(np.zeros((3, 4, 5)), spacing=(0.5, 1, 2), origin=(1, 2, 3))
    g = f.grid
    assert isinstance(g, grids.UniformGrid)
    assert g is f.grid
    assert tuple(g.shape) == (3, 4, 5)
    np.testing.assert_array_equal(g.spacing, f.spacing)
    np.testing.assert_array_equal(g.origin, f.origin)


# ----------------------------------------------------------------- bad input
@pytest.mark.parametrize("values, exc", [
    (np.zeros((2, 2, 2, 2)), ValueError),   # 4D
    (np.float64(1.0), ValueError),          # 0D
    (np.zeros((0, 3)), ValueError),         # empty
    (np.array([1.0, np.inf]), ValueError),  # inf
    (np.array(["a", "b"]), TypeError),      # strings
    (np.zeros(3, dtype=complex), TypeError),
    ([[1, 2], [3]], ValueError),            # ragged
    (None, TypeError),
])
def test_bad_values(values, exc):
    with pytest.raises(exc, match="values"):
        Field(values)


@pytest.mark.parametrize("kwargs, exc, word", [
    (dict(spacing=(1, 2)), ValueError, "spacing"),
    (dict(spacing=(1, 0, 1)), ValueError, "spacing"),
    (dict(spacing=(1, -1, 1)), ValueError, "spacing"),
    (dict(spacing=(1, np.nan, 1)), ValueError, "spacing"),
    (dict(origin=(0, 0)), ValueError, "origin"),
    (dict(origin=(0, np.inf, 0)), ValueError, "origin"),
    (dict(name=3), TypeError, "name"),
    (dict(function=3), TypeError, "function"),
    (dict(level="a"), TypeError, "level"),
    (dict(level=np.nan), ValueError, "level"),
    (dict(labels=np.zeros((2, 2, 3), dtype=int)), ValueError, "labels"),
    (dict(labels=np.zeros((2, 2, 2))), TypeError, "labels"),
    (dict(labels="abc"), TypeError, "labels"),
])
def test_bad_options(kwargs, exc, word):
    with pytest.raises(exc, match=word):
        Field(np.zeros((2, 2, 2)), **kwargs)


def test_array_protocol_refuses_copy_false_conversion():
    f = Field(np.zeros(3, dtype=np.float32))
    with pytest.raises(ValueError):
        f.__array__(np.float64, copy=False)
