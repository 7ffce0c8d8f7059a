"""Legacy .vtk STRUCTURED_POINTS and .vti with a direction matrix, written by VTK/PyVista."""

import numpy as np
import pytest

from volvis_ref.io import load_volume

pv = pytest.importorskip("pyvista")
vtk = pytest.importorskip("vtk")
from vtkmodules.util import numpy_support  # noqa: E402


def _values(shape=(4, 5, 6), dtype=np.int16):
    i, j, k = np.indices(shape)
    return (100 * i + 10 * j + k).astype(dtype)


def test_legacy_vtk_written_by_vtk(tmp_path):
    values = _values()
    img = vtk.vtkImageData()
    img.SetDimensions(*values.shape)
    img.SetSpacing(0.5, 1.5, 2.0)
    img.SetOrigin(-1.0, 2.0, 3.0)
    scalars = numpy_support.numpy_to_vtk(values.ravel(order="F"), deep=True)
    scalars.SetName("density")
    img.GetPointData().SetScalars(scalars)
    for binary in (True, False):
        writer = vtk.vtkStructuredPointsWriter()
        writer.SetFileName(str(tmp_path / f"sp{binary}.vtk"))
        writer.SetInputData(img)
        writer.SetFileTypeToBinary() if binary else writer.SetFileTypeToASCII()
        writer.Write()
        text = (tmp_path / f"sp{binary}.vtk").read_bytes()[:200]
        assert b"DATASET STRUCTURED_POINTS" in text
        f = load_volume(tmp_path / f"sp{binary}.vtk")
        assert f.name == "density" and f.dtype == np.float32
        np.testing.assert_array_equal(f.values, values)
        np.testing.assert_array_equal(f.spacing, [0.5, 1.5, 2.0])
        np.testing.assert_array_equal(f.origin, [-1.0, 2.0, 3.0])


def test_extent_not_starting_at_zero(tmp_path):
    values = _values((3, 4, 2), dtype=np.float32)
    img = vtk.vtkImageData()
    img.SetExtent(2, 4, -1, 2, 5, 6)
    img.SetSpacing(0.5, 1.0, 2.0)
    img.SetOrigin(1.0, 1.0, 1.0)
    img.GetPointData().SetScalars(numpy_support.numpy_to_vtk(values.ravel(order="F"), deep=True))
    writer = vtk.vtkXMLImageDataWriter()
    writer.SetFileName(str(tmp_path / "e.vti"))
    writer.SetInputData(img)
    writer.Write()
    f = load_volume(tmp_path / "e.vti")
    np.testing.assert_array_equal(f.values, values)
    np.testing.assert_array_equal(f.origin, img.GetPoint(0))
    np.testing.assert_array_equal(f.origin, [1.0 + 2 * 0.5, 1.0 - 1.0, 1.0 + 5 * 2.0])
    np.testing.assert_array_equal(f.origin + (np.array(f.shape) - 1) * f.spacing,
                                  img.GetPoint(img.GetNumberOfPoints() - 1))


def test_legacy_vtk_written_by_pyvista(tmp_path):
    img = pv.ImageData(dimensions=(3, 4, 5), spacing=(1.0, 0.5, 2.0), origin=(0.0, 1.0, -1.0))
    img.point_data["t"] = np.asarray(img.points) @ np.array([1.0, 10.0, 100.0])
    img.save(tmp_path / "p.vtk")
    f = load_volume(tmp_path / "p.vtk")
    assert f.dtype == np.float64
    np.testing.assert_array_equal(f.values.ravel(), f.points() @ np.array([1.0, 10.0, 100.0]))


def test_legacy_vtk_not_image(tmp_path):
    pv.Sphere().save(tmp_path / "s.vtk")
    with pytest.raises(ValueError, match=r"s\.vtk.*image data"):
        load_volume(tmp_path / "s.vtk")


def test_vti_direction_permutation(tmp_path):
    values = _values(dtype=np.float32)
    img = pv.ImageData(dimensions=values.shape, spacing=(0.5, 1.5, 2.0), origin=(1.0, 2.0, 3.0))
    # axis 0 (VTK i) -> -y, axis 1 (j) -> +z, axis 2 (k) -> +x; columns are the axes
    direction = np.array([[0, 0, 1], [-1, 0, 0], [0, 1, 0]], dtype=float)
    img.direction_matrix = direction
    img.point_data["v"] = values.ravel(order="F")
    img.save(tmp_path / "d.vti")
    back = pv.read(tmp_path / "d.vti")
    np.testing.assert_array_equal(back.direction_matrix, direction)
    f = load_volume(tmp_path / "d.vti")
    assert f.shape == (6, 4, 5)
    np.testing.assert_array_equal(f.spacing, [2.0, 0.5, 1.5])
    np.testing.assert_array_equal(f.origin, [1.0, 2.0 - 3 * 0.5, 3.0])
    # VTK's own points: every sample sits at the point PyVista reports for it
    points = np.asarray(back.points)
    scalars = np.asarray(back.point_data["v"])
    ours = np.rint((points - f.origin) / f.spacing).astype(int)
    np.testing.assert_array_equal(f.values[tuple(ours.T)], scalars)


def test_vti_oblique_direction(tmp_path):
    img = pv.ImageData(dimensions=(4, 4, 4))
    c, s = np.cos(0.5), np.sin(0.5)
    img.direction_matrix = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    img.point_data["v"] = np.asarray(img.points) @ np.array([1.0, 2.0, 3.0])
    img.save(tmp_path / "o.vti")
    with pytest.raises(ValueError, match=r'o\.vti.*oblique="resample"'):
        load_volume(tmp_path / "o.vti")
    f = load_volume(tmp_path / "o.vti", oblique="resample")
    inside = np.isfinite(f.values.ravel())
    assert inside.any() and not inside.all()
    np.testing.assert_allclose(f.values.ravel()[inside],
                               f.points()[inside] @ np.array([1.0, 2.0, 3.0]), atol=1e-9)
