"""MetaImage .mha/.mhd: files written by VTK's vtkMetaImageWriter, and by hand."""

import zlib

import numpy as np
import pytest

from volvis_ref.io import load_volume

vtk = pytest.importorskip("vtk")
from vtkmodules.util import numpy_support  # noqa: E402

SPACING = (0.5, 1.25, 2.0)
ORIGIN = (-3.0, 4.5, 10.0)


def _vtk_image(values):
    """vtkImageData holding ``values[i, j, k]`` at VTK's point (i, j, k)."""
    img = vtk.vtkImageData()
    img.SetDimensions(*values.shape)
    img.SetSpacing(*SPACING)
    img.SetOrigin(*ORIGIN)
    img.GetPointData().SetScalars(numpy_support.numpy_to_vtk(values.ravel(order="F"), deep=True))
    return img


def _vtk_read(path):
    reader = vtk.vtkMetaImageReader()
    reader.SetFileName(str(path))
    reader.Update()
    out = reader.GetOutput()
    dims = out.GetDimensions()
    flat = numpy_support.vtk_to_numpy(out.GetPointData().GetScalars())
    return flat.reshape(dims, order="F"), out.GetSpacing(), out.GetOrigin()


@pytest.mark.parametrize("name, compress", [("a.mha", False), ("b.mha", True),
                                             ("c.mhd", False), ("d.mhd", True)])
@pytest.mark.parametrize("dtype", [np.uint8, np.int8, np.int16, np.uint16, np.int32,
                                   np.uint32, np.float32, np.float64])
def test_vtk_written(tmp_path, name, compress, dtype):
    rng = np.random.default_rng(3)
    values = rng.integers(0, 120, size=(4, 5, 6)).astype(dtype)
    writer = vtk.vtkMetaImageWriter()
    writer.SetFileName(str(tmp_path / name))
    writer.SetCompression(compress)
    writer.SetInputData(_vtk_image(values))
    writer.Write()
    if name.endswith(".mhd"):
        assert len(list(tmp_path.iterdir())) == 2  # header and data file
    f = load_volume(tmp_path / name)
    assert f.dtype == (np.float64 if dtype == np.float64 else np.float32)
    np.testing.assert_array_equal(f.values, values)
    np.testing.assert_array_equal(f.spacing, SPACING)
    np.testing.assert_array_equal(f.origin, ORIGIN)
    truth, spacing, origin = _vtk_read(tmp_path / name)  # VTK's own reader agrees
    np.testing.assert_array_equal(f.values, truth)
    np.testing.assert_array_equal(f.spacing, spacing)
    np.testing.assert_array_equal(f.origin, origin)


def _header(**fields):
    base = {"ObjectType": "Image", "NDims": "3", "BinaryData": "True",
            "BinaryDataByteOrderMSB": "False", "CompressedData": "False",
            "DimSize": "4 3 2", "ElementType": "MET_SHORT"}
    base.update(fields)
    data_file = base.pop("ElementDataFile", "LOCAL")
    lines = [f"{k} = {v}" for k, v in base.items() if v is not None]
    return ("\n".join(lines) + f"\nElementDataFile = {data_file}\n").encode()


def _samples(dtype="<i2"):
    """values[i, j, k] = 100 i + 10 j + k for DimSize 4 3 2, x fastest in the file."""
    i, j, k = np.indices((4, 3, 2))
    values = (100 * i + 10 * j + k).astype(np.dtype(dtype).newbyteorder("="))
    return values, values.astype(dtype).tobytes(order="F")


def test_hand_written_transform_matrix(tmp_path):
    values, raw = _samples()
    # axis 0 -> -y, axis 1 -> +z, axis 2 -> +x (ITK: the row n*a.. is axis a's direction)
    head = _header(TransformMatrix="0 -1 0  0 0 1  1 0 0", Offset="1 2 3",
                   ElementSpacing="0.5 2 4", AnatomicalOrientation="???")
    (tmp_path / "t.mha").write_bytes(head + raw)
    f = load_volume(tmp_path / "t.mha")
    assert f.shape == (2, 4, 3)
    np.testing.assert_array_equal(f.spacing, [4.0, 0.5, 2.0])
    np.testing.assert_array_equal(f.origin, [1.0, 2.0 - 3 * 0.5, 3.0])
    np.testing.assert_array_equal(f.values, values[::-1].transpose(2, 0, 1))
    # independently: the world point of every file sample holds that sample
    directions = np.array([[0, -1, 0], [0, 0, 1], [1, 0, 0]], dtype=float).T
    for index in np.ndindex(values.shape):
        world = np.array([1.0, 2, 3]) + directions @ (np.array(index) * [0.5, 2, 4])
        ours = np.rint((world - f.origin) / f.spacing).astype(int)
        assert f.values[tuple(ours)] == values[index]


def test_hand_written_variants(tmp_path):
    values, raw = _samples(">u4")
    head = _header(ElementType="MET_UINT", BinaryDataByteOrderMSB=None,
                   ElementByteOrderMSB="True", ElementSize="1 2 3", Position="5 6 7",
                   CompressedData="True", CompressedDataSize=str(len(zlib.compress(raw))))
    (tmp_path / "v.mha").write_bytes(head + zlib.compress(raw))
    f = load_volume(tmp_path / "v.mha")
    np.testing.assert_array_equal(f.values, values)
    np.testing.assert_array_equal(f.spacing, [1, 2, 3])
    np.testing.assert_array_equal(f.origin, [5, 6, 7])
    # a separate data file with a 16-byte preamble to skip, and one with the data at the end
    (tmp_path / "p.bin").write_bytes(b"P" * 16 + _samples()[1])
    (tmp_path / "p.mhd").write_bytes(_header(ElementDataFile="p.bin", HeaderSize="16"))
    np.testing.assert_array_equal(load_volume(tmp_path / "p.mhd").values, _samples()[0])
    (tmp_path / "e.mhd").write_bytes(_header(ElementDataFile="p.bin", HeaderSize="-1"))
    np.testing.assert_array_equal(load_volume(tmp_path / "e.mhd").values, _samples()[0])


def test_two_d_and_double(tmp_path):
    values = np.arange(12, dtype=np.float64).reshape(4, 3, order="F") / 7
    head = _header(NDims="2", DimSize="4 3", ElementType="MET_DOUBLE", ElementSpacing="0.1 0.2",
                   Origin="1 1")
    (tmp_path / "i.mha").write_bytes(head + values.tobytes(order="F"))
    f = load_volume(tmp_path / "i.mha")
    assert f.dtype == np.float64
    np.testing.assert_array_equal(f.values, values)
    np.testing.assert_array_equal(f.spacing, [0.1, 0.2])


def test_oblique_transform(tmp_path):
    _, raw = _samples()
    c, s = np.cos(0.4), np.sin(0.4)
    head = _header(TransformMatrix=f"{c} {s} 0 {-s} {c} 0 0 0 1")
    (tmp_path / "o.mha").write_bytes(head + raw)
    with pytest.raises(ValueError, match=r'o\.mha.*oblique="resample"'):
        load_volume(tmp_path / "o.mha")
    assert np.isfinite(load_volume(tmp_path / "o.mha", oblique="resample").values).any()


@pytest.mark.parametrize("cut, word", [(-1, "truncated"), (1, "too long"), (-48, "truncated")])
def test_size_mismatch(tmp_path, cut, word):
    _, raw = _samples()
    body = raw[:cut] if cut < 0 else raw + b"\0" * cut
    (tmp_path / "s.mha").write_bytes(_header() + body)
    with pytest.raises(ValueError, match=word) as info:
        load_volume(tmp_path / "s.mha")
    assert "s.mha" in str(info.value) and "48 bytes" in str(info.value)
    (tmp_path / "s.raw").write_bytes(body)
    (tmp_path / "s.mhd").write_bytes(_header(ElementDataFile="s.raw"))
    with pytest.raises(ValueError, match=word) as info:
        load_volume(tmp_path / "s.mhd")
    assert "s.mhd" in str(info.value)


def test_corrupt_compressed(tmp_path):
    _, raw = _samples()
    blob = zlib.compress(raw)
    (tmp_path / "z.mha").write_bytes(_header(CompressedData="True") + blob[:-6])
    with pytest.raises(ValueError, match=r"z\.mha.*(truncated|corrupt)"):
        load_volume(tmp_path / "z.mha")
    (tmp_path / "y.mha").write_bytes(_header(CompressedData="True") + b"garbage!" * 4)
    with pytest.raises(ValueError, match=r"y\.mha.*corrupt"):
        load_volume(tmp_path / "y.mha")


@pytest.mark.parametrize("fields, word", [
    ({"ElementType": "MET_FLOAT_MATRIX"}, "ElementType"),
    ({"DimSize": None}, "DimSize"),
    ({"DimSize": "4 3"}, "DimSize must have 3"),
    ({"DimSize": "4 x 2"}, "DimSize must be"),
    ({"NDims": "4", "DimSize": "1 1 1 1"}, "NDims"),
    ({"NDims": None}, "NDims"),
    ({"ElementNumberOfChannels": "3"}, "ElementNumberOfChannels"),
    ({"BinaryData": "False"}, "ASCII"),
    ({"ElementSpacing": "1 0 1"}, "ElementSpacing must be positive"),
    ({"ObjectType": "Mesh"}, "ObjectType"),
    ({"TransformMatrix": "1 0 0 0 1 0"}, "TransformMatrix"),
    ({"ElementDataFile": "LIST"}, "not supported"),
    ({"ElementDataFile": "slice%03d.raw 1 10 1"}, "not supported"),
    ({"CompressedData": "maybe"}, "CompressedData must be True or False"),
])
def test_bad_headers(tmp_path, fields, word):
    _, raw = _samples()
    (tmp_path / "h.mha").write_bytes(_header(**fields) + raw)
    with pytest.raises(ValueError, match=word) as info:
        load_volume(tmp_path / "h.mha")
    assert "h.mha" in str(info.value)


def test_not_a_header_and_missing_data_file(tmp_path):
    (tmp_path / "b.mha").write_bytes(b"\x00\x01\x02 binary junk \xff" * 10)
    with pytest.raises(ValueError, match=r"b\.mha.*not a MetaImage header"):
        load_volume(tmp_path / "b.mha")
    (tmp_path / "n.mhd").write_bytes(b"NDims = 3\nDimSize = 1 1 1\n")
    with pytest.raises(ValueError, match="ElementDataFile"):
        load_volume(tmp_path / "n.mhd")
    (tmp_path / "m.mhd").write_bytes(_header(ElementDataFile="gone.raw"))
    with pytest.raises(FileNotFoundError, match=r"m\.mhd.*gone\.raw"):
        load_volume(tmp_path / "m.mhd")


def test_vtk_written_permuted_and_flipped(tmp_path):
    # a symmetric direction matrix reads the same under VTK's and ITK's TransformMatrix order
    values = np.arange(4 * 5 * 6, dtype=np.int16).reshape(4, 5, 6)
    img = _vtk_image(values)
    img.SetDirectionMatrix(0, 1, 0, 1, 0, 0, 0, 0, -1)  # axis 0 -> +y, 1 -> +x, 2 -> -z
    writer = vtk.vtkMetaImageWriter()
    writer.SetFileName(str(tmp_path / "p.mha"))
    writer.SetInputData(img)
    writer.Write()
    f = load_volume(tmp_path / "p.mha")
    assert f.shape == (5, 4, 6)
    np.testing.assert_array_equal(f.spacing, [SPACING[1], SPACING[0], SPACING[2]])
    reader = vtk.vtkMetaImageReader()
    reader.SetFileName(str(tmp_path / "p.mha"))
    reader.Update()
    out = reader.GetOutput()
    for index in [(0, 0, 0), (3, 4, 5), (1, 2, 3), (3, 0, 2)]:
        point = [0.0, 0.0, 0.0]
        out.TransformContinuousIndexToPhysicalPoint(*[float(i) for i in index], point)
        ours = np.rint((np.array(point) - f.origin) / f.spacing).astype(int)
        assert f.values[tuple(ours)] == values[index]
