"""Volume I/O: the formats save_volume writes, round trips and bad input.

Format-specific readers (NIfTI, NRRD, MetaImage, VTK, DICOM, TIFF) are tested
against files written by their own libraries in tests/io/.
"""

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from volvis_ref import datasets
from volvis_ref.field import Field
from volvis_ref.io import SUPPORTED_EXTENSIONS, WRITABLE_EXTENSIONS, load_volume, save_volume

FORMATS = [".npy", ".raw", ".vti", ".nrrd", ".nii", ".nii.gz"]
NIFTI = (".nii", ".nii.gz")
DTYPES = [np.float32, np.float64, np.int16, np.uint8, np.int32, np.uint16, np.int64]


def _data(shape=(3, 4, 5), dtype=np.float64, seed=0):
    rng = np.random.default_rng(seed)
    if np.dtype(dtype).kind == "f":
        return rng.normal(size=shape).astype(dtype)
    info = np.iinfo(dtype)
    return rng.integers(max(info.min, -30000), min(info.max, 30000), size=shape,
                        endpoint=True).astype(dtype)


def _assert_geometry(ext, actual, expected):
    """Exact, except that NIfTI-1 stores its affine in float32."""
    expected = np.asarray(expected, dtype=np.float64)
    if ext in NIFTI:
        expected = expected.astype(np.float32).astype(np.float64)
    np.testing.assert_array_equal(actual, expected)


def _physical(points):
    """A value that differs at every point of a small grid, and is not symmetric."""
    points = np.asarray(points)
    return points[:, 0] + 10.0 * points[:, 1] + 100.0 * points[:, 2]


# ----------------------------------------------------------------- round trips
@pytest.mark.parametrize("ext", FORMATS)
@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: np.dtype(d).name)
def test_round_trip_dtypes(tmp_path, ext, dtype):
    a = _data(dtype=dtype)
    path = save_volume(tmp_path / f"v{ext}", a, spacing=(0.5, 1.0, 2.0), origin=(-1.0, 0.0, 3.5))
    f = load_volume(path)
    # float64 stays; float32 and integers that float32 holds exactly become float32
    assert f.dtype == (np.float64 if a.dtype == np.float64 else np.float32)
    np.testing.assert_array_equal(f.values, a)
    np.testing.assert_array_equal(f.spacing, [0.5, 1.0, 2.0])
    np.testing.assert_array_equal(f.origin, [-1.0, 0.0, 3.5])
    assert f.name == "v"


@pytest.mark.parametrize("ext", FORMATS)
@pytest.mark.parametrize("shape", [(7,), (3, 4), (2, 3, 4), (4, 1, 3)])
def test_round_trip_shapes(tmp_path, ext, shape):
    a = _data(shape)
    nd = len(shape)
    spacing = [0.25, 3.0, 1.5][:nd]
    origin = [1.0, -2.0, 0.125][:nd]
    f = load_volume(save_volume(tmp_path / f"v{ext}", a, spacing=spacing, origin=origin))
    assert f.shape == shape
    np.testing.assert_array_equal(f.values, a)
    _assert_geometry(ext, f.spacing, spacing)
    _assert_geometry(ext, f.origin, origin)


@pytest.mark.parametrize("ext", FORMATS)
def test_round_trip_field_keeps_geometry_and_name(tmp_path, ext):
    f = datasets.sphere(shape=(6, 7, 8), spacing=(0.1, 0.2, 0.3))
    g = load_volume(save_volume(tmp_path / f"s{ext}", f))
    np.testing.assert_array_equal(g.values, f.values)
    _assert_geometry(ext, g.spacing, f.spacing)
    _assert_geometry(ext, g.origin, f.origin)
    assert g.name == ("s" if ext in NIFTI else "sphere") and g.dtype == np.float32
    # an explicit geometry that contradicts the Field is refused (one geometry model);
    # to store another one, change the field
    with pytest.raises(ValueError, match="spacing=.*conflicts with the spacing"):
        save_volume(tmp_path / f"t{ext}", f, spacing=(1, 1, 1))
    h = load_volume(save_volume(tmp_path / f"t{ext}", f.replace(spacing=(1, 1, 1))))
    _assert_geometry(ext, h.spacing, [1, 1, 1])
    _assert_geometry(ext, h.origin, f.origin)


@pytest.mark.parametrize("ext", FORMATS)
def test_nan_and_non_contiguous_inputs(tmp_path, ext):
    base = _data((6, 8, 10))
    base[1, 2, 3] = np.nan
    for k, a in enumerate([base[::2, 1:, ::3], base.transpose(2, 0, 1), np.asfortranarray(base)]):
        f = load_volume(save_volume(tmp_path / f"v{k}{ext}", a))
        np.testing.assert_array_equal(f.values, a)  # NaN compare equal here


@pytest.mark.parametrize("ext", FORMATS)
def test_save_does_not_modify_input(tmp_path, ext):
    a = _data(dtype=np.float32)
    before = a.copy()
    spacing = np.array([1.0, 2.0, 3.0])
    save_volume(tmp_path / f"v{ext}", a, spacing=spacing)
    np.testing.assert_array_equal(a, before)
    np.testing.assert_array_equal(spacing, [1, 2, 3])
    assert a.flags.writeable and a.flags.c_contiguous


@pytest.mark.parametrize("ext", FORMATS)
def test_load_options(tmp_path, ext):
    path = save_volume(tmp_path / f"v{ext}", _data(dtype=np.int16))
    assert load_volume(path, dtype=np.float32).dtype == np.float32
    assert load_volume(path, name="ct").name == "ct"
    f = load_volume(path)
    assert not f.values.flags.writeable


def test_npy_without_sidecar(tmp_path):
    a = _data()
    np.save(tmp_path / "plain.npy", a)
    f = load_volume(tmp_path / "plain.npy")
    np.testing.assert_array_equal(f.values, a)
    np.testing.assert_array_equal(f.spacing, [1, 1, 1])
    np.testing.assert_array_equal(f.origin, [0, 0, 0])
    (tmp_path / "plain.json").write_text('{"spacing": [2, 2, 2]}')
    g = load_volume(tmp_path / "plain.npy")
    np.testing.assert_array_equal(g.spacing, [2, 2, 2])
    np.testing.assert_array_equal(g.origin, [0, 0, 0])


def test_npy_big_endian_is_loaded_native(tmp_path):
    a = _data(dtype=np.float32)
    np.save(tmp_path / "be.npy", a.astype(">f4"))
    f = load_volume(tmp_path / "be.npy")
    assert f.dtype == np.float32 and f.dtype.isnative
    np.testing.assert_array_equal(f.values, a)


@settings(max_examples=40, deadline=None)
@given(
    array=hnp.arrays(
        dtype=st.sampled_from(["<f4", ">f4", "<f8", ">f8", "<i2", ">i2", "|u1", "<u2", ">i4"]),
        shape=hnp.array_shapes(min_dims=1, max_dims=3, min_side=1, max_side=6),
        elements={"allow_infinity": False},
    ),
    ext=st.sampled_from([".npy", ".raw"]),
    spacing=st.floats(1e-3, 1e3),
    origin=st.floats(-1e3, 1e3),
)
def test_round_trip_property(array, ext, spacing, origin):
    with tempfile.TemporaryDirectory() as tmp:
        path = save_volume(Path(tmp) / f"h{ext}", array, spacing=spacing, origin=origin)
        f = load_volume(path)
    np.testing.assert_array_equal(f.values, array.astype(array.dtype.newbyteorder("=")))
    assert f.dtype.isnative
    np.testing.assert_array_equal(f.spacing, np.full(array.ndim, spacing))
    np.testing.assert_array_equal(f.origin, np.full(array.ndim, origin))


# ----------------------------------------------------------------- raw specifics
def test_raw_header_contents(tmp_path):
    a = _data(dtype=np.int16)
    save_volume(tmp_path / "ct.raw", a, spacing=(0.5, 0.5, 1.25), origin=(0, 1, 2))
    head = json.loads((tmp_path / "ct.json").read_text())
    assert head == {"shape": [3, 4, 5], "dtype": "<i2", "spacing": [0.5, 0.5, 1.25],
                    "origin": [0.0, 1.0, 2.0], "order": "C"}
    assert (tmp_path / "ct.raw").stat().st_size == a.size * 2
    assert (tmp_path / "ct.raw").read_bytes() == a.astype("<i2").tobytes()


@pytest.mark.parametrize("code", [">i2", ">f4", ">f8", ">u4"])
def test_raw_big_endian_hand_written(tmp_path, code):
    a = _data(dtype=np.dtype(code).newbyteorder("="))
    (tmp_path / "be.raw").write_bytes(a.astype(code).tobytes())
    (tmp_path / "be.json").write_text(json.dumps({"shape": list(a.shape), "dtype": code}))
    f = load_volume(tmp_path / "be.raw")
    np.testing.assert_array_equal(f.values, a)
    # the same bytes read as little-endian are the byte-swapped numbers
    wrong = {"shape": list(a.shape), "dtype": "<" + code[1:]}
    if code in (">i2", ">u4"):
        g = load_volume(tmp_path / "be.raw", header=wrong)
        np.testing.assert_array_equal(g.values, a.byteswap())
        assert not np.array_equal(g.values, a)


def test_raw_big_endian_array_saved_as_big_endian(tmp_path):
    a = _data(dtype=np.float64)
    save_volume(tmp_path / "b.raw", a.astype(">f8"))
    assert json.loads((tmp_path / "b.json").read_text())["dtype"] == ">f8"
    assert (tmp_path / "b.raw").read_bytes() == a.astype(">f8").tobytes()
    np.testing.assert_array_equal(load_volume(tmp_path / "b.raw").values, a)


def test_raw_fortran_order_and_header_argument(tmp_path):
    a = _data((2, 3, 4))
    (tmp_path / "f.raw").write_bytes(a.tobytes(order="F"))
    head = {"shape": [2, 3, 4], "dtype": "<f8", "order": "F", "spacing": [1, 2, 3]}
    f = load_volume(tmp_path / "f.raw", header=head)
    np.testing.assert_array_equal(f.values, a)
    np.testing.assert_array_equal(f.spacing, [1, 2, 3])
    (tmp_path / "other.json").write_text(json.dumps(head))
    g = load_volume(tmp_path / "f.raw", header=tmp_path / "other.json")
    np.testing.assert_array_equal(g.values, a)


def test_raw_float_garbage_is_reported(tmp_path):
    # bytes 00 00 80 7f: a tiny finite number as big-endian float32, +inf as little-endian
    (tmp_path / "g.raw").write_bytes(np.full(16, 0x7F800000, dtype="<u4").tobytes())
    (tmp_path / "g.json").write_text('{"shape": [4, 4], "dtype": "<f4"}')
    with pytest.raises(ValueError, match="byte order") as info:
        load_volume(tmp_path / "g.raw")
    assert "g.raw" in str(info.value)
    f = load_volume(tmp_path / "g.raw", header={"shape": [4, 4], "dtype": ">f4"})
    assert np.all(np.isfinite(f.values)) and 0 < f.values.min() < 1e-40


# ----------------------------------------------------------------- vti specifics
def test_vti_point_lands_at_physical_position(tmp_path):
    pv = pytest.importorskip("pyvista")
    spacing, origin = np.array([0.5, 2.0, 0.25]), np.array([10.0, -3.0, 1.0])
    a = np.zeros((4, 5, 6), dtype=np.float32)
    a[1, 3, 4] = 7.0  # one bright, non-symmetric sample
    save_volume(tmp_path / "spike.vti", a, spacing=spacing, origin=origin)
    img = pv.read(tmp_path / "spike.vti")
    assert tuple(img.dimensions) == (4, 5, 6)
    np.testing.assert_array_equal(img.spacing, spacing)
    np.testing.assert_array_equal(img.origin, origin)
    scalars = np.asarray(img.point_data.active_scalars)
    hot = int(np.argmax(scalars))
    np.testing.assert_allclose(img.points[hot], origin + np.array([1, 3, 4]) * spacing)
    assert scalars[img.find_closest_point(origin + np.array([1, 3, 4]) * spacing)] == 7.0
    # every point: value of a non-symmetric function of its position
    f = Field(np.zeros((4, 5, 6)), spacing=spacing, origin=origin)
    b = _physical(f.points()).reshape(f.shape)
    save_volume(tmp_path / "lin.vti", b, spacing=spacing, origin=origin)
    img = pv.read(tmp_path / "lin.vti")
    np.testing.assert_allclose(np.asarray(img.point_data.active_scalars), _physical(img.points))


def test_vti_written_by_pyvista_loads_with_our_axes(tmp_path):
    pv = pytest.importorskip("pyvista")
    img = pv.ImageData(dimensions=(3, 4, 5), spacing=(1.0, 0.5, 2.0), origin=(0.0, 1.0, -1.0))
    img.point_data["density"] = _physical(img.points)
    img.save(tmp_path / "ext.vti")
    f = load_volume(tmp_path / "ext.vti")
    assert f.shape == (3, 4, 5) and f.name == "density"
    np.testing.assert_allclose(f.values.ravel(), _physical(f.points()))


def test_vti_rejects_cell_data_only(tmp_path):
    pv = pytest.importorskip("pyvista")
    img = pv.ImageData(dimensions=(3, 3, 3))
    img.cell_data["c"] = np.arange(img.n_cells, dtype=float)
    img.save(tmp_path / "cells.vti")
    with pytest.raises(ValueError, match="point data"):
        load_volume(tmp_path / "cells.vti")


def test_vti_rejects_vectors(tmp_path):
    pv = pytest.importorskip("pyvista")
    img = pv.ImageData(dimensions=(3, 3, 3))
    img.point_data["v"] = np.zeros((img.n_points, 3))
    img.save(tmp_path / "vec.vti")
    with pytest.raises(ValueError, match="one scalar per point"):
        load_volume(tmp_path / "vec.vti")


# ----------------------------------------------------------------- errors
def test_missing_file(tmp_path):
    for ext in FORMATS:
        with pytest.raises(FileNotFoundError, match="nothere"):
            load_volume(tmp_path / f"nothere{ext}")


def test_missing_raw_header(tmp_path):
    (tmp_path / "a.raw").write_bytes(b"\0" * 8)
    with pytest.raises(FileNotFoundError, match="a.json"):
        load_volume(tmp_path / "a.raw")
    with pytest.raises(FileNotFoundError, match="nope.json"):
        load_volume(tmp_path / "a.raw", header=tmp_path / "nope.json")


@pytest.mark.parametrize("name", ["v.txt", "v", "v.gz", "v.dcm", "v.nii.bz2"])
def test_unknown_extension(tmp_path, name):
    (tmp_path / name).write_bytes(b"x")
    with pytest.raises(ValueError, match=r"\.npy, \.raw, \.vti, \.vtk, \.nii, \.nii\.gz, "
                       r"\.nrrd, \.nhdr, \.mha, \.mhd, \.tif, \.tiff \(or a folder") as info:
        load_volume(tmp_path / name)
    assert name in str(info.value)
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(ValueError, match="supported"):
        save_volume(tmp_path / ("out_" + name), np.zeros((2, 2)))
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert SUPPORTED_EXTENSIONS == (".npy", ".raw", ".vti", ".vtk", ".nii", ".nii.gz", ".nrrd",
                                    ".nhdr", ".mha", ".mhd", ".tif", ".tiff")


@pytest.mark.parametrize("ext", [".vtk", ".mha", ".mhd", ".nhdr", ".tif", ".tiff"])
def test_save_refuses_read_only_formats(tmp_path, ext):
    with pytest.raises(ValueError, match=r"writing; supported extensions are \.npy, \.raw, "
                       r"\.vti, \.nrrd, \.nii, \.nii\.gz$"):
        save_volume(tmp_path / f"x{ext}", np.zeros((2, 2, 2)))
    assert list(tmp_path.iterdir()) == []
    assert WRITABLE_EXTENSIONS == (".npy", ".raw", ".vti", ".nrrd", ".nii", ".nii.gz")


def test_nii_gz_is_one_extension(tmp_path):
    a = _data(dtype=np.float32)
    path = save_volume(tmp_path / "brain.scan.nii.gz", a, spacing=(1, 2, 3))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["brain.scan.nii.gz"]
    assert (tmp_path / "brain.scan.nii.gz").read_bytes()[:2] == b"\x1f\x8b"  # gzip
    f = load_volume(path)
    assert f.name == "brain.scan"
    np.testing.assert_array_equal(f.values, a)
    np.testing.assert_array_equal(f.spacing, [1, 2, 3])


@pytest.mark.parametrize("size, word", [(119, "truncated"), (121, "too long"), (0, "truncated")])
def test_raw_size_mismatch(tmp_path, size, word):
    (tmp_path / "t.raw").write_bytes(b"\1" * size)
    (tmp_path / "t.json").write_text('{"shape": [3, 4, 5], "dtype": "<i2"}')
    with pytest.raises(ValueError, match=word) as info:
        load_volume(tmp_path / "t.raw")
    msg = str(info.value)
    assert "t.raw" in msg and "120 bytes" in msg and f"{size} bytes" in msg


@pytest.mark.parametrize("header, word", [
    ({"dtype": "<f4"}, "missing.*'shape'"),
    ({"shape": [2, 2]}, "missing.*'dtype'"),
    ({}, "'shape', 'dtype'"),
    ({"shape": "2x2", "dtype": "<f4"}, "'shape' must be"),
    ({"shape": [2, -2], "dtype": "<f4"}, "'shape' must be"),
    ({"shape": [2, 2.0], "dtype": "<f4"}, "'shape' must be"),
    ({"shape": [2, True], "dtype": "<f4"}, "'shape' must be"),
    ({"shape": [], "dtype": "<f4"}, "'shape' must be"),
    ({"shape": [2, 2], "dtype": 4}, "'dtype' must be a string"),
    ({"shape": [2, 2], "dtype": "float99"}, "not a NumPy type"),
    ({"shape": [2, 2], "dtype": "<c8"}, "real number type"),
    ({"shape": [2, 2], "dtype": "<U1"}, "real number type"),
    ({"shape": [2, 2], "dtype": "<f4", "order": "K"}, "'order'"),
    ({"shape": [2, 2], "dtype": "<f4", "spacing": [1, 1, 1]}, "'spacing' must have 2"),
    ({"shape": [2, 2], "dtype": "<f4", "spacing": "1,1"}, "'spacing' must be a list"),
    ({"shape": [2, 2], "dtype": "<f4", "origin": [0, "a"]}, "'origin' must be a list"),
    ({"shape": [2, 2], "dtype": "<f4", "spacing": [1, -1]}, "spacing must be positive"),
    ({"shape": [2, 2], "dtype": "<f4", "name": 3}, "'name' must be a string"),
    ({"shape": [2, 2, 2, 2], "dtype": "<u1"}, "1, 2 or 3 dimensional"),
])
def test_bad_raw_header(tmp_path, header, word):
    (tmp_path / "h.raw").write_bytes(b"\0" * 16)
    (tmp_path / "h.json").write_text(json.dumps(header))
    with pytest.raises(ValueError, match=word) as info:
        load_volume(tmp_path / "h.raw")
    assert "h.json" in str(info.value) or "h.raw" in str(info.value)


@pytest.mark.parametrize("text, word", [("{not json", "not valid JSON"), ("[1, 2]", "JSON object")])
def test_header_not_an_object(tmp_path, text, word):
    (tmp_path / "h.raw").write_bytes(b"\0" * 16)
    (tmp_path / "h.json").write_text(text)
    with pytest.raises(ValueError, match=word):
        load_volume(tmp_path / "h.raw")
    np.save(tmp_path / "h2.npy", np.zeros((2, 2)))
    (tmp_path / "h2.json").write_text(text)
    with pytest.raises(ValueError, match=word):
        load_volume(tmp_path / "h2.npy")


@pytest.mark.parametrize("array, word", [
    (np.zeros((2, 2, 2, 2)), "1, 2 or 3 dimensional"),
    (np.zeros(3, dtype=complex), "real numbers"),
    (np.array(["a", "b"]), "real numbers"),
    (np.array([1.0, np.inf]), "infinite"),
])
def test_bad_npy_contents(tmp_path, array, word):
    np.save(tmp_path / "bad.npy", array)
    with pytest.raises(ValueError, match=word) as info:
        load_volume(tmp_path / "bad.npy")
    assert "bad.npy" in str(info.value)


def test_npy_with_objects_is_not_unpickled(tmp_path):
    np.save(tmp_path / "obj.npy", np.array([{"a": 1}, None], dtype=object), allow_pickle=True)
    with pytest.raises(ValueError, match="obj.npy"):
        load_volume(tmp_path / "obj.npy")


def test_corrupt_files(tmp_path):
    (tmp_path / "c.npy").write_bytes(b"not an npy file at all")
    with pytest.raises(ValueError, match="c.npy"):
        load_volume(tmp_path / "c.npy")


def test_vti_not_image_data(tmp_path):
    pv = pytest.importorskip("pyvista")
    pv.Sphere().save(tmp_path / "s.vtp")
    (tmp_path / "s.vti").write_bytes((tmp_path / "s.vtp").read_bytes())
    with pytest.raises(ValueError, match="s.vti"):
        load_volume(tmp_path / "s.vti")


@pytest.mark.parametrize("kwargs, exc, word", [
    (dict(dtype=np.int16), ValueError, "dtype"),
    (dict(dtype="nonsense"), TypeError, "dtype"),
    (dict(name=5), TypeError, "name"),
    (dict(header={"shape": [2], "dtype": "<f8"}), ValueError, "header"),
])
def test_bad_load_options(tmp_path, kwargs, exc, word):
    path = save_volume(tmp_path / "o.npy", np.zeros((2, 2)))
    with pytest.raises(exc, match=word):
        load_volume(path, **kwargs)


def test_bad_path_type():
    with pytest.raises(TypeError, match="path"):
        load_volume(3)
    with pytest.raises(TypeError, match="path"):
        save_volume(None, np.zeros(3))


@pytest.mark.parametrize("ext", FORMATS)
@pytest.mark.parametrize("array, kwargs, exc, word", [
    (np.zeros((2, 2, 2, 2)), {}, ValueError, "field_or_array"),
    (np.zeros((0, 3)), {}, ValueError, "field_or_array"),
    (np.array([1.0, np.inf]), {}, ValueError, "field_or_array"),
    (np.array(["a"]), {}, TypeError, "field_or_array"),
    (None, {}, TypeError, "field_or_array"),
    (np.zeros((2, 2)), dict(spacing=(1, 1, 1)), ValueError, "spacing"),
    (np.zeros((2, 2)), dict(spacing=(1, 0)), ValueError, "spacing"),
    (np.zeros((2, 2)), dict(origin=(0, np.nan)), ValueError, "origin"),
])
def test_bad_save_input_writes_nothing(tmp_path, ext, array, kwargs, exc, word):
    with pytest.raises(exc, match=word):
        save_volume(tmp_path / f"x{ext}", array, **kwargs)
    assert list(tmp_path.iterdir()) == []


def test_save_into_missing_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        save_volume(tmp_path / "no" / "x.npy", np.zeros(3))
