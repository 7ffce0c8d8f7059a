"""NIfTI through nibabel: files written by nibabel, geometry against the affine."""

import gzip
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from volvis_ref.io import load_volume, save_volume

nib = pytest.importorskip("nibabel")

MNI = "volvis_ref/data/mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz"


def _check_against_affine(field, data, affine):
    """Every sample of ``field`` equals nibabel's voxel at the same world point."""
    idx = np.indices(field.shape).reshape(3, -1).T
    world = field.origin + idx * field.spacing
    voxel = (np.linalg.inv(affine) @ np.c_[world, np.ones(len(world))].T)[:3].T
    voxel_int = np.rint(voxel).astype(int)
    np.testing.assert_allclose(voxel, voxel_int, atol=1e-9)
    np.testing.assert_array_equal(field.values.reshape(-1), data[tuple(voxel_int.T)])


def test_flipped_and_permuted_axes(tmp_path):
    rng = np.random.default_rng(1)
    data = rng.integers(-100, 100, size=(4, 5, 6)).astype(np.int16)
    # array axis 0 -> +y (2 mm), axis 1 -> -x (0.5 mm, flipped), axis 2 -> +z (3 mm)
    affine = np.array([[0.0, -0.5, 0.0, 10.0],
                       [2.0, 0.0, 0.0, -20.0],
                       [0.0, 0.0, 3.0, 5.0],
                       [0.0, 0.0, 0.0, 1.0]])
    img = nib.Nifti1Image(data, affine)
    img.header.set_slope_inter(2.0, -10.0)
    nib.save(img, tmp_path / "perm.nii.gz")
    f = load_volume(tmp_path / "perm.nii.gz")
    truth = nib.load(tmp_path / "perm.nii.gz")
    assert f.shape == (5, 4, 6) and f.dtype == np.float32
    np.testing.assert_array_equal(f.spacing, [0.5, 2.0, 3.0])
    np.testing.assert_array_equal(f.origin, [10.0 - 0.5 * 4, -20.0, 5.0])
    np.testing.assert_array_equal(f.values, (data * 2.0 - 10.0)[:, ::-1, :].transpose(1, 0, 2))
    _check_against_affine(f, truth.get_fdata(), truth.affine)
    assert f.name == "perm"


def test_qform_used_when_no_sform(tmp_path):
    data = np.arange(24, dtype=np.float32).reshape(2, 3, 4)
    affine = np.diag([-1.5, 1.0, 2.0, 1.0])
    affine[:3, 3] = [4.0, 5.0, 6.0]
    img = nib.Nifti1Image(data, None)
    img.set_qform(affine, code=1)
    img.set_sform(None, code=0)
    nib.save(img, tmp_path / "q.nii")
    truth = nib.load(tmp_path / "q.nii")
    assert truth.header["sform_code"] == 0
    f = load_volume(tmp_path / "q.nii")
    assert f.dtype == np.float32
    np.testing.assert_array_equal(f.spacing, [1.5, 1.0, 2.0])
    np.testing.assert_array_equal(f.origin, [4.0 - 1.5, 5.0, 6.0])
    np.testing.assert_array_equal(f.values, data[::-1])
    _check_against_affine(f, truth.get_fdata(), truth.affine)


def test_real_mri():
    f = load_volume(MNI)
    truth = nib.load(MNI)
    assert f.shape == (197, 233, 189) == truth.shape
    assert truth.get_data_dtype() == np.uint8 and f.dtype == np.float32
    np.testing.assert_array_equal(f.spacing, [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(f.origin, [-98.0, -134.0, -72.0])
    np.testing.assert_array_equal(f.values, truth.get_fdata())
    assert f.name == "mni_icbm152_t1_tal_nlin_sym_09a_converted"


@pytest.mark.parametrize("dtype, expected", [
    (np.float64, np.float64), (np.float32, np.float32), (np.uint8, np.float32),
    (np.int16, np.float32), (np.uint16, np.float32), (np.int32, np.float32),
])
def test_dtypes(tmp_path, dtype, expected):
    data = (np.arange(60).reshape(3, 4, 5) - 7).astype(dtype) if np.dtype(dtype).kind != "u" \
        else np.arange(60, dtype=dtype).reshape(3, 4, 5)
    nib.save(nib.Nifti1Image(data, np.eye(4)), tmp_path / "d.nii")
    f = load_volume(tmp_path / "d.nii")
    assert f.dtype == expected
    np.testing.assert_array_equal(f.values, data)
    assert load_volume(tmp_path / "d.nii", dtype=np.float64).dtype == np.float64


def test_wide_integers_keep_precision(tmp_path):
    data = np.array([[[2 ** 24 + 1, -3]]], dtype=np.int32)
    nib.save(nib.Nifti1Image(data, np.eye(4)), tmp_path / "w.nii")
    f = load_volume(tmp_path / "w.nii")
    assert f.dtype == np.float64
    np.testing.assert_array_equal(f.values, data)


def test_scaled_float_slope(tmp_path):
    data = np.arange(24, dtype=np.int16).reshape(2, 3, 4)
    img = nib.Nifti1Image(data, np.eye(4))
    img.header.set_slope_inter(0.25, 1.5)
    nib.save(img, tmp_path / "s.nii")
    f = load_volume(tmp_path / "s.nii")
    np.testing.assert_array_equal(f.values, nib.load(tmp_path / "s.nii").get_fdata())


def test_two_d_and_single_volume_4d(tmp_path):
    img2 = np.arange(12, dtype=np.float32).reshape(3, 4)
    affine = np.diag([0.5, 2.0, 7.0, 1.0])
    nib.save(nib.Nifti1Image(img2, affine), tmp_path / "flat.nii")
    f = load_volume(tmp_path / "flat.nii")
    assert f.shape == (3, 4)
    np.testing.assert_array_equal(f.values, img2)
    np.testing.assert_array_equal(f.spacing, [0.5, 2.0])
    vol = np.arange(24, dtype=np.float32).reshape(2, 3, 4, 1)
    nib.save(nib.Nifti1Image(vol, np.eye(4)), tmp_path / "t1.nii")
    np.testing.assert_array_equal(load_volume(tmp_path / "t1.nii").values, vol[..., 0])


def test_time_series_refused(tmp_path):
    nib.save(nib.Nifti1Image(np.zeros((2, 3, 4, 5), np.float32), np.eye(4)), tmp_path / "ts.nii")
    with pytest.raises(ValueError, match=r"ts\.nii.*4D"):
        load_volume(tmp_path / "ts.nii")


def _oblique_affine():
    c, s = np.cos(0.3), np.sin(0.3)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    affine = np.eye(4)
    affine[:3, :3] = rot @ np.diag([1.0, 1.5, 2.0])
    affine[:3, 3] = [3.0, -4.0, 1.0]
    return affine.astype(np.float32).astype(np.float64)  # what NIfTI-1 stores


def test_oblique_refused_then_resampled(tmp_path):
    affine = _oblique_affine()
    idx = np.indices((6, 7, 5)).reshape(3, -1).T
    world = (affine @ np.c_[idx, np.ones(len(idx))].T)[:3].T
    weights = np.array([1.0, -2.0, 0.5])
    data = (world @ weights + 3.0).reshape(6, 7, 5)  # linear in world coordinates
    nib.save(nib.Nifti1Image(data, affine), tmp_path / "obl.nii")
    with pytest.raises(ValueError, match=r'obl\.nii.*oblique.*oblique="resample"'):
        load_volume(tmp_path / "obl.nii")
    f = load_volume(tmp_path / "obl.nii", oblique="resample")
    assert f.dtype == np.float64
    np.testing.assert_allclose(f.spacing, [1.0, 1.0, 1.0])  # the smallest voxel size
    np.testing.assert_allclose(f.origin, world.min(axis=0))
    last = f.origin + (np.array(f.shape) - 1) * f.spacing
    assert np.all(last <= world.max(axis=0) + 1e-9)
    assert np.all(last > world.max(axis=0) - f.spacing)
    points = f.points()
    inside = ~np.isnan(f.values.ravel())
    # trilinear interpolation is exact for a linear function; outside the volume is NaN
    np.testing.assert_allclose(f.values.ravel()[inside], points[inside] @ weights + 3.0,
                               rtol=0, atol=1e-9)
    assert 0.3 < inside.mean() < 0.95
    voxel = (np.linalg.inv(affine) @ np.c_[points, np.ones(len(points))].T)[:3].T
    strictly_in = np.all((voxel > 1e-6) & (voxel < np.array([5, 6, 4]) - 1e-6), axis=1)
    strictly_out = np.any((voxel < -1e-6) | (voxel > np.array([5, 6, 4]) + 1e-6), axis=1)
    assert np.all(inside[strictly_in]) and not np.any(inside[strictly_out])


def test_tiny_quaternion_noise_is_axis_aligned(tmp_path):
    affine = np.diag([1.0, 1.0, 1.0, 1.0])
    affine[0, 1] = 1e-7  # rounding noise, not an obliquity
    data = np.arange(8, dtype=np.float32).reshape(2, 2, 2)
    nib.save(nib.Nifti1Image(data, affine), tmp_path / "n.nii")
    np.testing.assert_array_equal(load_volume(tmp_path / "n.nii").values, data)


def test_save_nifti_is_read_by_nibabel(tmp_path):
    a = np.arange(60, dtype=np.int16).reshape(3, 4, 5)
    save_volume(tmp_path / "o.nii.gz", a, spacing=(0.5, 1.0, 2.0), origin=(1.0, 2.0, 3.0))
    img = nib.load(tmp_path / "o.nii.gz")
    expected = np.diag([0.5, 1.0, 2.0, 1.0])
    expected[:3, 3] = [1, 2, 3]
    np.testing.assert_array_equal(img.affine, expected)
    assert int(img.header["sform_code"]) == 1 and int(img.header["qform_code"]) == 1
    assert img.get_data_dtype() == np.int16
    np.testing.assert_array_equal(np.asanyarray(img.dataobj), a)
    # LPS coordinates: the same anatomy, with RAS's x and y reversed
    save_volume(tmp_path / "lps.nii", a, spacing=(0.5, 1.0, 2.0), origin=(1.0, 2.0, 3.0),
                space="LPS")
    img = nib.load(tmp_path / "lps.nii")
    np.testing.assert_array_equal(img.affine, np.diag([-1.0, -1.0, 1.0, 1.0]) @ expected)


def test_save_nifti_int64(tmp_path):
    small = np.arange(8, dtype=np.int64).reshape(2, 2, 2)
    save_volume(tmp_path / "s.nii", small)
    assert nib.load(tmp_path / "s.nii").get_data_dtype() == np.int32
    big = small * 2 ** 40
    save_volume(tmp_path / "b.nii", big)
    assert nib.load(tmp_path / "b.nii").get_data_dtype() == np.float64
    np.testing.assert_array_equal(load_volume(tmp_path / "b.nii").values, big)


def test_truncated_and_corrupt(tmp_path):
    data = np.arange(1000, dtype=np.float32).reshape(10, 10, 10)
    nib.save(nib.Nifti1Image(data, np.eye(4)), tmp_path / "full.nii")
    blob = (tmp_path / "full.nii").read_bytes()
    (tmp_path / "cut.nii").write_bytes(blob[: len(blob) - 100])
    with pytest.raises(ValueError, match=r"cut\.nii"):
        load_volume(tmp_path / "cut.nii")
    (tmp_path / "cut.nii.gz").write_bytes(gzip.compress(blob)[:-40])
    with pytest.raises(ValueError, match=r"cut\.nii\.gz"):
        load_volume(tmp_path / "cut.nii.gz")
    (tmp_path / "junk.nii").write_bytes(b"\0" * 10)
    with pytest.raises(ValueError, match=r"junk\.nii.*NIfTI"):
        load_volume(tmp_path / "junk.nii")


def test_missing_nibabel(tmp_path, monkeypatch):
    nib.save(nib.Nifti1Image(np.zeros((2, 2, 2), np.float32), np.eye(4)), tmp_path / "m.nii")
    monkeypatch.setitem(sys.modules, "nibabel", None)
    with pytest.raises(ImportError, match=r'nibabel.*pip install "volvis\[io\]"'):
        load_volume(tmp_path / "m.nii")
    with pytest.raises(ImportError, match=r'pip install "volvis\[io\]"'):
        save_volume(tmp_path / "o.nii", np.zeros((2, 2, 2)))


@settings(max_examples=25, deadline=None)
@given(perm=st.permutations([0, 1, 2]), signs=st.lists(st.sampled_from([-1.0, 1.0]), min_size=3,
                                                         max_size=3),
       spacing=st.lists(st.sampled_from([0.25, 0.5, 1.0, 1.5, 3.0]), min_size=3, max_size=3),
       origin=st.lists(st.integers(-50, 50), min_size=3, max_size=3))
def test_every_signed_permutation(perm, signs, spacing, origin):
    affine = np.zeros((4, 4))
    for axis, world in enumerate(perm):
        affine[world, axis] = signs[axis] * spacing[axis]
    affine[:3, 3] = origin
    affine[3, 3] = 1.0
    data = np.arange(2 * 3 * 4, dtype=np.int16).reshape(2, 3, 4)
    with tempfile.TemporaryDirectory() as tmp:
        nib.save(nib.Nifti1Image(data, affine), Path(tmp) / "p.nii")
        f = load_volume(Path(tmp) / "p.nii")
    assert f.shape == tuple(np.array(data.shape)[np.argsort(perm)])
    np.testing.assert_array_equal(f.spacing, np.array(spacing)[np.argsort(perm)])
    _check_against_affine(f, data, affine)
