"""Errors shared by every format: missing files, unknown extensions, options."""

import numpy as np
import pytest

from volvis_ref.io import SUPPORTED_EXTENSIONS, load_volume, save_volume


@pytest.mark.parametrize("ext", SUPPORTED_EXTENSIONS)
def test_missing_file_names_the_path(tmp_path, ext):
    with pytest.raises(FileNotFoundError, match=f"nothere{ext}".replace(".", r"\.")):
        load_volume(tmp_path / f"nothere{ext}")


@pytest.mark.parametrize("ext", [e for e in SUPPORTED_EXTENSIONS if e not in (".npy", ".raw")])
def test_empty_file_is_a_value_error(tmp_path, ext):
    (tmp_path / f"empty{ext}").write_bytes(b"")
    with pytest.raises(ValueError, match=f"empty{ext}".replace(".", r"\.")):
        load_volume(tmp_path / f"empty{ext}")


@pytest.mark.parametrize("ext", [e for e in SUPPORTED_EXTENSIONS if e not in (".npy", ".raw")])
def test_garbage_file_is_a_value_error(tmp_path, ext):
    (tmp_path / f"junk{ext}").write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ValueError, match=f"junk{ext}".replace(".", r"\.")):
        load_volume(tmp_path / f"junk{ext}")


def test_unknown_extension_lists_nii_gz(tmp_path):
    (tmp_path / "scan.img").write_bytes(b"x")
    with pytest.raises(ValueError, match=r"scan\.img.*'\.img'.*\.nii\.gz.*\.tiff"):
        load_volume(tmp_path / "scan.img")


def test_bad_oblique_option(tmp_path):
    path = save_volume(tmp_path / "a.npy", np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="oblique must be one of 'refuse', 'resample'"):
        load_volume(path, oblique="nearest")


def test_header_option_only_for_raw(tmp_path):
    path = save_volume(tmp_path / "a.nrrd", np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="header is only used for .raw"):
        load_volume(path, header={"shape": [2], "dtype": "<f4"})
    with pytest.raises(ValueError, match="header is only used for .raw"):
        load_volume(tmp_path, header={"shape": [2], "dtype": "<f4"})


@pytest.mark.parametrize("ext", [".npy", ".raw", ".nrrd", ".vti"])
def test_wide_integers_become_float64_only_when_needed(tmp_path, ext):
    small = np.array([[-(2 ** 24), 2 ** 24]], dtype=np.int64)
    big = np.array([[2 ** 24 + 1, 7]], dtype=np.int32)
    f = load_volume(save_volume(tmp_path / f"s{ext}", small))
    assert f.dtype == np.float32
    np.testing.assert_array_equal(f.values, small)
    g = load_volume(save_volume(tmp_path / f"b{ext}", big))
    assert g.dtype == np.float64
    np.testing.assert_array_equal(g.values, big)


def test_loaded_field_owns_its_values(tmp_path):
    a = np.arange(24, dtype=np.float64).reshape(2, 3, 4)
    f = load_volume(save_volume(tmp_path / "o.nii", a, spacing=(1, 2, 3)))
    assert f.values.flags.c_contiguous and not f.values.flags.writeable
