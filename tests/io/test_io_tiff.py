"""TIFF stacks through tifffile: ImageJ hyperstacks, plain multi-page files, folders."""

import sys

import numpy as np
import pytest

from volvis_ref.io import load_volume

tifffile = pytest.importorskip("tifffile")


def _stack(shape=(3, 4, 5), dtype=np.uint16):
    z, y, x = np.indices(shape)
    return (100 * z + 10 * y + x).astype(dtype)


def test_imagej_hyperstack_with_spacing(tmp_path):
    stack = _stack()  # (pages, rows, columns)
    tifffile.imwrite(tmp_path / "cells.tif", stack, imagej=True, resolution=(4.0, 2.0),
                     metadata={"spacing": 2.5, "unit": "um", "axes": "ZYX"})
    with tifffile.TiffFile(tmp_path / "cells.tif") as tif:
        assert tif.imagej_metadata["spacing"] == 2.5
    f = load_volume(tmp_path / "cells.tif")
    assert f.shape == (5, 4, 3) and f.dtype == np.float32  # x, y, z
    np.testing.assert_array_equal(f.spacing, [0.25, 0.5, 2.5])
    np.testing.assert_array_equal(f.origin, [0.0, 0.0, 0.0])
    for x, y, z in [(0, 0, 0), (4, 3, 2), (1, 2, 0), (3, 0, 1)]:
        assert f.values[x, y, z] == stack[z, y, x] == 100 * z + 10 * y + x
    np.testing.assert_array_equal(f.values, tifffile.imread(tmp_path / "cells.tif").T)


def test_imagej_tzcyx_with_single_channel_and_frame(tmp_path):
    stack = _stack(dtype=np.float32)[None, :, None]  # T=1, Z=3, C=1, Y, X
    tifffile.imwrite(tmp_path / "h.tif", stack, imagej=True, metadata={"axes": "TZCYX",
                                                                         "spacing": 0.75})
    f = load_volume(tmp_path / "h.tif")
    np.testing.assert_array_equal(f.values, stack[0, :, 0].transpose(2, 1, 0))
    np.testing.assert_array_equal(f.spacing, [1.0, 1.0, 0.75])


def test_channels_refused(tmp_path):
    stack = np.zeros((3, 2, 4, 5), np.uint8)  # Z, C, Y, X
    tifffile.imwrite(tmp_path / "c.tif", stack, imagej=True, metadata={"axes": "ZCYX"})
    with pytest.raises(ValueError, match=r"c\.tif.*2 channels"):
        load_volume(tmp_path / "c.tif")
    tifffile.imwrite(tmp_path / "rgb.tiff", np.zeros((4, 5, 3), np.uint8), photometric="rgb")
    with pytest.raises(ValueError, match=r"rgb\.tiff.*3 samples per pixel"):
        load_volume(tmp_path / "rgb.tiff")


def test_plain_multipage_has_unit_spacing(tmp_path):
    stack = _stack(dtype=np.int16)
    tifffile.imwrite(tmp_path / "p.tiff", stack, photometric="minisblack",
                     resolution=(300.0, 300.0))  # a print resolution
    f = load_volume(tmp_path / "p.tiff")
    np.testing.assert_array_equal(f.values, stack.transpose(2, 1, 0))
    np.testing.assert_array_equal(f.spacing, [1.0, 1.0, 1.0])


def test_single_page_is_2d(tmp_path):
    page = _stack((1, 4, 5), np.uint8)[0]
    tifffile.imwrite(tmp_path / "one.tif", page, imagej=True, resolution=(2.0, 5.0))
    f = load_volume(tmp_path / "one.tif")
    assert f.shape == (5, 4)
    np.testing.assert_array_equal(f.values, page.T)
    np.testing.assert_array_equal(f.spacing, [0.5, 0.2])


def test_folder_of_pages_in_natural_order(tmp_path):
    stack = _stack((11, 4, 5), np.uint16)
    for z in range(11):
        tifffile.imwrite(tmp_path / f"slice{z}.tif", stack[z], imagej=True,
                         resolution=(4.0, 4.0), metadata={"spacing": 3.0})
    (tmp_path / "readme.txt").write_text("x")
    f = load_volume(tmp_path)
    assert f.shape == (5, 4, 11) and f.name == tmp_path.name
    np.testing.assert_array_equal(f.values, stack.transpose(2, 1, 0))  # slice10 after slice9
    np.testing.assert_array_equal(f.spacing, [0.25, 0.25, 3.0])


def test_folder_with_inconsistent_pages(tmp_path):
    tifffile.imwrite(tmp_path / "a1.tif", np.zeros((4, 5), np.uint8))
    tifffile.imwrite(tmp_path / "a2.tif", np.zeros((4, 6), np.uint8))
    with pytest.raises(ValueError, match=r"inconsistent slice sizes.*a1\.tif.*a2\.tif"):
        load_volume(tmp_path)


def test_truncated_tiff(tmp_path):
    tifffile.imwrite(tmp_path / "t.tif", _stack((4, 30, 30)), photometric="minisblack")
    blob = (tmp_path / "t.tif").read_bytes()
    (tmp_path / "t.tif").write_bytes(blob[: len(blob) // 2])
    with pytest.raises(ValueError, match=r"t\.tif"):
        load_volume(tmp_path / "t.tif")
    (tmp_path / "junk.tif").write_bytes(b"II*\0garbage")
    with pytest.raises(ValueError, match=r"junk\.tif.*TIFF"):
        load_volume(tmp_path / "junk.tif")


def test_missing_tifffile(tmp_path, monkeypatch):
    tifffile.imwrite(tmp_path / "m.tif", _stack(), photometric="minisblack")
    monkeypatch.setitem(sys.modules, "tifffile", None)
    with pytest.raises(ImportError, match=r'tifffile.*pip install "volvis\[io\]"'):
        load_volume(tmp_path / "m.tif")
