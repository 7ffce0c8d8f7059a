"""DICOM series folders through pydicom: synthetic CT series written by pydicom."""

import sys

import numpy as np
import pytest

from volvis_ref.io import load_volume

pydicom = pytest.importorskip("pydicom")
from pydicom.dataset import Dataset, FileMetaDataset  # noqa: E402
from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian, generate_uid  # noqa: E402

ROWS, COLS, N = 5, 6, 8
PIXEL = (0.75, 0.5)  # row spacing (between rows), column spacing


def _slice(path, pixels, position, orientation, *, series, number, slope=0.5, inter=-1024.0,
           pixel=PIXEL):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = CTImageStorage
    meta.MediaStorageSOPInstanceUID = generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = Dataset()
    ds.file_meta = meta
    ds.SOPClassUID = CTImageStorage
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.Modality = "CT"
    ds.SeriesInstanceUID = series
    ds.StudyInstanceUID = "1.2.3"
    ds.InstanceNumber = number
    ds.ImagePositionPatient = [float(v) for v in position]
    ds.ImageOrientationPatient = [float(v) for v in orientation]
    ds.PixelSpacing = list(pixel)
    ds.SliceThickness = 2.0
    ds.RescaleSlope = slope
    ds.RescaleIntercept = inter
    ds.Rows, ds.Columns = pixels.shape
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.BitsAllocated = 16
    ds.BitsStored = 16
    ds.HighBit = 15
    ds.PixelRepresentation = 1
    ds.PixelData = pixels.astype("<i2").tobytes()
    ds.save_as(path, enforce_file_format=True)


def _series(folder, orientation, *, step=2.0, first=(-40.0, 30.0, 100.0), n=N, seed=0,
            slopes=None, skip=(), series=None):
    """Write n slices in shuffled file order; returns the truth as world point -> value."""
    rng = np.random.default_rng(seed)
    folder.mkdir(exist_ok=True)
    row, col = np.asarray(orientation[:3]), np.asarray(orientation[3:])
    normal = np.cross(row, col)
    series = series or generate_uid()
    truth = {}
    order = rng.permutation(n)
    for s in order:
        if s in skip:
            continue
        pixels = rng.integers(-500, 3000, size=(ROWS, COLS)).astype(np.int16)
        position = np.asarray(first) + s * step * normal
        slope = 0.5 if slopes is None else slopes[s]
        _slice(folder / f"IM{int(rng.integers(1_000_000)):07d}.dcm", pixels, position,
               orientation, series=series, number=int(s), slope=slope)
        for r in range(ROWS):
            for c in range(COLS):
                world = position + c * PIXEL[1] * row + r * PIXEL[0] * col
                truth[tuple(np.round(world, 6))] = pixels[r, c] * slope - 1024.0
    return truth


def _check(field, truth):
    assert field.size == len(truth)
    idx = np.indices(field.shape).reshape(3, -1).T
    world = field.origin + idx * field.spacing
    got = field.values.reshape(-1)
    for point, value in zip(np.round(world, 6), got):
        assert truth[tuple(point + 0.0)] == value  # + 0.0 turns -0.0 into 0.0


def test_axial_series(tmp_path):
    truth = _series(tmp_path / "ax", [1, 0, 0, 0, 1, 0])
    f = load_volume(tmp_path / "ax")
    assert f.dtype == np.float32 and f.shape == (COLS, ROWS, N)  # x, y, z
    np.testing.assert_array_equal(f.spacing, [0.5, 0.75, 2.0])
    np.testing.assert_array_equal(f.origin, [-40.0, 30.0, 100.0])
    assert f.name == "ax"
    _check(f, truth)


def test_coronal_series_flipped_and_permuted(tmp_path):
    # rows run along +x, columns down along -z: normal = row x col = +y
    truth = _series(tmp_path / "cor", [1, 0, 0, 0, 0, -1], step=1.5)
    f = load_volume(tmp_path / "cor")
    assert f.shape == (COLS, N, ROWS)
    np.testing.assert_array_equal(f.spacing, [0.5, 1.5, 0.75])
    np.testing.assert_array_equal(f.origin, [-40.0, 30.0, 100.0 - (ROWS - 1) * 0.75])
    _check(f, truth)


def test_sagittal_series_with_negative_normal(tmp_path):
    # rows along +y, columns along -z: normal = (1, 0, 0) x ... = -x, so slices step towards -x
    truth = _series(tmp_path / "sag", [0, 1, 0, 0, 0, -1], step=3.0)
    f = load_volume(tmp_path / "sag")
    assert f.shape == (N, COLS, ROWS)
    np.testing.assert_array_equal(f.spacing, [3.0, 0.5, 0.75])
    _check(f, truth)


def test_per_slice_rescale(tmp_path):
    slopes = [0.5, 1.0, 2.0, 0.25, 1.0, 1.0, 0.5, 4.0]
    truth = _series(tmp_path / "sl", [1, 0, 0, 0, 1, 0], slopes=slopes)
    f = load_volume(tmp_path / "sl")
    assert f.dtype == np.float32
    _check(f, truth)


def test_other_files_are_ignored(tmp_path):
    truth = _series(tmp_path / "mix", [1, 0, 0, 0, 1, 0], n=3)
    (tmp_path / "mix" / "notes.txt").write_text("scanned on a Tuesday")
    (tmp_path / "mix" / "sub").mkdir()
    _check(load_volume(tmp_path / "mix"), truth)


def test_stray_tiff_in_a_dicom_folder(tmp_path):
    tifffile = pytest.importorskip("tifffile")
    truth = _series(tmp_path / "st", [1, 0, 0, 0, 1, 0], n=3)
    tifffile.imwrite(tmp_path / "st" / "thumbnail.tif", np.zeros((4, 4), np.uint8))
    _check(load_volume(tmp_path / "st"), truth)


def test_oblique_series(tmp_path):
    c, s = np.cos(0.25), np.sin(0.25)
    _series(tmp_path / "obl", [c, s, 0, -s, c, 0])
    with pytest.raises(ValueError, match=r'obl.*oblique="resample"'):
        load_volume(tmp_path / "obl")
    f = load_volume(tmp_path / "obl", oblique="resample")
    assert f.ndim == 3 and np.isfinite(f.values).any() and np.isnan(f.values).any()
    np.testing.assert_allclose(f.spacing, [0.5, 0.5, 0.5])


def test_mixed_series(tmp_path):
    _series(tmp_path / "two", [1, 0, 0, 0, 1, 0], n=3, seed=1)
    _series(tmp_path / "two", [1, 0, 0, 0, 1, 0], n=3, seed=2)
    with pytest.raises(ValueError, match=r"two.*mixed series.*2 DICOM series"):
        load_volume(tmp_path / "two")


def test_uneven_spacing(tmp_path):
    _series(tmp_path / "gap", [1, 0, 0, 0, 1, 0], skip=(3,))
    with pytest.raises(ValueError, match=r"gap.*uneven slice spacing.*from 2 to 4 mm"):
        load_volume(tmp_path / "gap")


def test_duplicate_position(tmp_path):
    uid = generate_uid()
    for k in range(2):
        _slice(tmp_path / f"d{k}.dcm", np.zeros((ROWS, COLS), np.int16), [0, 0, 0],
               [1, 0, 0, 0, 1, 0], series=uid, number=k)
    with pytest.raises(ValueError, match="same position"):
        load_volume(tmp_path)


def test_inconsistent_sizes(tmp_path):
    uid = generate_uid()
    _slice(tmp_path / "a.dcm", np.zeros((ROWS, COLS), np.int16), [0, 0, 0], [1, 0, 0, 0, 1, 0],
           series=uid, number=1)
    _slice(tmp_path / "b.dcm", np.zeros((ROWS + 1, COLS), np.int16), [0, 0, 2],
           [1, 0, 0, 0, 1, 0], series=uid, number=2)
    with pytest.raises(ValueError, match=r"inconsistent slice sizes.*a\.dcm.*b\.dcm"):
        load_volume(tmp_path)


def test_inconsistent_orientation_and_spacing(tmp_path):
    uid = generate_uid()
    _slice(tmp_path / "a.dcm", np.zeros((ROWS, COLS), np.int16), [0, 0, 0], [1, 0, 0, 0, 1, 0],
           series=uid, number=1)
    _slice(tmp_path / "b.dcm", np.zeros((ROWS, COLS), np.int16), [0, 0, 2], [1, 0, 0, 0, 0, 1],
           series=uid, number=2)
    with pytest.raises(ValueError, match="inconsistent ImageOrientationPatient"):
        load_volume(tmp_path)
    (tmp_path / "b.dcm").unlink()
    _slice(tmp_path / "c.dcm", np.zeros((ROWS, COLS), np.int16), [0, 0, 2], [1, 0, 0, 0, 1, 0],
           series=uid, number=2, pixel=(1.0, 1.0))
    with pytest.raises(ValueError, match="inconsistent PixelSpacing"):
        load_volume(tmp_path)


def test_single_slice_uses_thickness(tmp_path):
    truth = _series(tmp_path / "one", [1, 0, 0, 0, 1, 0], n=1)
    f = load_volume(tmp_path / "one")
    assert f.shape == (COLS, ROWS, 1)
    np.testing.assert_array_equal(f.spacing, [0.5, 0.75, 2.0])
    _check(f, truth)


def test_folder_without_dicom(tmp_path):
    with pytest.raises(ValueError, match=r"empty.*no DICOM image files"):
        (tmp_path / "empty").mkdir()
        load_volume(tmp_path / "empty")
    (tmp_path / "text").mkdir()
    (tmp_path / "text" / "a.dcm").write_text("not dicom at all")
    with pytest.raises(ValueError, match=r"text.*no DICOM image files"):
        load_volume(tmp_path / "text")
    with pytest.raises(FileNotFoundError, match="nowhere"):
        load_volume(tmp_path / "nowhere")


def test_truncated_slice(tmp_path):
    _series(tmp_path / "cut", [1, 0, 0, 0, 1, 0], n=2)
    victim = sorted((tmp_path / "cut").iterdir())[0]
    victim.write_bytes(victim.read_bytes()[:-20])
    with pytest.raises(ValueError, match=victim.name):
        load_volume(tmp_path / "cut")


def test_missing_pydicom(tmp_path, monkeypatch):
    _series(tmp_path / "s", [1, 0, 0, 0, 1, 0], n=2)
    monkeypatch.setitem(sys.modules, "pydicom", None)
    with pytest.raises(ImportError, match=r'pydicom.*pip install "volvis\[io\]"'):
        load_volume(tmp_path / "s")
