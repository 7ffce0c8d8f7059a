"""NRRD and detached .nhdr through pynrrd: files written by pynrrd."""

import sys

import numpy as np
import pytest

from volvis_ref.io import load_volume, save_volume

nrrd = pytest.importorskip("nrrd")

# NRRD axis 0 -> -z (2.5), axis 1 -> +x (0.5), axis 2 -> -y (1.25): permuted and flipped
DIRECTIONS = np.array([[0.0, 0.0, -2.5], [0.5, 0.0, 0.0], [0.0, -1.25, 0.0]])
ORIGIN = np.array([10.0, 20.0, -30.0])


def _world_of_index(index, directions=DIRECTIONS, origin=ORIGIN):
    return origin + index @ directions


def _check_positions(field, data, directions=DIRECTIONS, origin=ORIGIN):
    """Each sample equals the file's sample at the same world point."""
    idx = np.indices(field.shape).reshape(field.ndim, -1).T
    world = field.origin + idx * field.spacing
    voxel = np.linalg.solve(directions.T, (world - origin).T).T
    voxel_int = np.rint(voxel).astype(int)
    np.testing.assert_allclose(voxel, voxel_int, atol=1e-9)
    np.testing.assert_array_equal(field.values.reshape(-1), data[tuple(voxel_int.T)])


def _write(path, data, **extra):
    head = {"space": "left-posterior-superior", "space directions": DIRECTIONS,
            "space origin": ORIGIN, **extra}
    nrrd.write(str(path), data, head, index_order="F")


@pytest.mark.parametrize("name, options", [
    ("g.nrrd", {}),
    ("r.nrrd", {"encoding": "raw"}),
    ("d.nhdr", {"detached_header": True}),
    ("dr.nhdr", {"detached_header": True, "encoding": "raw"}),
])
def test_pynrrd_files(tmp_path, name, options):
    rng = np.random.default_rng(2)
    data = rng.integers(0, 4000, size=(4, 5, 6)).astype(np.uint16)
    detached = options.pop("detached_header", False)
    head = {"space": "left-posterior-superior", "space directions": DIRECTIONS,
            "space origin": ORIGIN, **options}
    nrrd.write(str(tmp_path / name), data, head, index_order="F", detached_header=detached)
    f = load_volume(tmp_path / name)
    assert f.dtype == np.float32 and f.shape == (5, 6, 4)
    np.testing.assert_array_equal(f.spacing, [0.5, 1.25, 2.5])
    corner = _world_of_index(np.array([0, 0, 5]))  # first x, first y is the last along axis 2
    corner = np.minimum(corner, _world_of_index(np.array([3, 0, 5])))
    np.testing.assert_array_equal(f.origin, [10.0, 20.0 - 5 * 1.25, -30.0 - 3 * 2.5])
    np.testing.assert_array_equal(f.origin, corner)
    np.testing.assert_array_equal(f.values, data[::-1, :, ::-1].transpose(1, 2, 0))
    _check_positions(f, data)


def test_nhdr_with_missing_or_short_data_file(tmp_path):
    data = np.arange(60, dtype=np.int16).reshape(3, 4, 5)
    nrrd.write(str(tmp_path / "x.nhdr"), data, {"encoding": "raw"}, detached_header=True,
               index_order="F")
    data_files = [p for p in tmp_path.iterdir() if p.suffix != ".nhdr"]
    assert len(data_files) == 1
    blob = data_files[0].read_bytes()
    data_files[0].write_bytes(blob[:-10])
    with pytest.raises(ValueError, match=r"x\.nhdr"):
        load_volume(tmp_path / "x.nhdr")
    data_files[0].unlink()
    with pytest.raises(FileNotFoundError, match=r"x\.nhdr"):
        load_volume(tmp_path / "x.nhdr")


def test_header_lying_about_size(tmp_path):
    data = np.arange(60, dtype=np.int16).reshape(3, 4, 5)
    nrrd.write(str(tmp_path / "l.nrrd"), data, {"encoding": "raw"}, index_order="F")
    blob = (tmp_path / "l.nrrd").read_bytes().replace(b"sizes: 3 4 5", b"sizes: 3 4 9")
    (tmp_path / "l.nrrd").write_bytes(blob)
    with pytest.raises(ValueError, match=r"l\.nrrd"):
        load_volume(tmp_path / "l.nrrd")


def test_spacings_without_space(tmp_path):
    data = np.arange(12, dtype=np.float64).reshape(3, 4)
    nrrd.write(str(tmp_path / "p.nrrd"), data, {"spacings": [0.5, 2.0]}, index_order="F")
    f = load_volume(tmp_path / "p.nrrd")
    assert f.dtype == np.float64
    np.testing.assert_array_equal(f.values, data)
    np.testing.assert_array_equal(f.spacing, [0.5, 2.0])
    np.testing.assert_array_equal(f.origin, [0.0, 0.0])


def test_vector_axis(tmp_path):
    one = np.arange(24, dtype=np.float32).reshape(1, 4, 6)
    directions = np.array([[np.nan] * 3, [1.0, 0, 0], [0, 2.0, 0], ])
    head = {"kinds": ["vector", "domain", "domain"], "space": "left-posterior-superior",
            "space directions": directions, "space origin": ORIGIN}
    nrrd.write(str(tmp_path / "v1.nrrd"), one, head, index_order="F")
    f = load_volume(tmp_path / "v1.nrrd")  # a 2D image in the z = -30 plane of LPS space
    assert f.shape == (4, 6)
    np.testing.assert_array_equal(f.values, one[0])
    np.testing.assert_array_equal(f.spacing, [1.0, 2.0])
    np.testing.assert_array_equal(f.origin, ORIGIN[:2])
    three = np.zeros((3, 4, 6), dtype=np.float32)
    nrrd.write(str(tmp_path / "v3.nrrd"), three, head, index_order="F")
    with pytest.raises(ValueError, match=r"v3\.nrrd.*vector.*one scalar per sample"):
        load_volume(tmp_path / "v3.nrrd")


def test_oblique_refused(tmp_path):
    c, s = np.cos(0.2), np.sin(0.2)
    directions = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    nrrd.write(str(tmp_path / "o.nrrd"), np.zeros((3, 3, 3)),
               {"space": "left-posterior-superior", "space directions": directions},
               index_order="F")
    with pytest.raises(ValueError, match='oblique="resample"'):
        load_volume(tmp_path / "o.nrrd")
    f = load_volume(tmp_path / "o.nrrd", oblique="resample")
    assert np.nanmax(np.abs(f.values)) == 0.0


def test_save_nrrd_header_for_slicer(tmp_path):
    a = np.arange(60, dtype=np.int16).reshape(3, 4, 5)
    save_volume(tmp_path / "ct.nrrd", a, spacing=(0.5, 1.0, 2.0), origin=(1.0, 2.0, 3.0))
    data, head = nrrd.read(str(tmp_path / "ct.nrrd"), index_order="F")
    assert head["space"] == "left-posterior-superior"
    np.testing.assert_array_equal(head["space directions"], np.diag([0.5, 1.0, 2.0]))
    np.testing.assert_array_equal(head["space origin"], [1.0, 2.0, 3.0])
    assert data.dtype == np.int16
    np.testing.assert_array_equal(data, a)
    text = (tmp_path / "ct.nrrd").read_bytes().split(b"\n\n")[0].decode()
    assert "space: left-posterior-superior" in text
    assert "space directions: (0.5,0,0) (0,1,0) (0,0,2)" in text
    assert "space origin: (1,2,3)" in text
    save_volume(tmp_path / "ras.nrrd", a, space="RAS")
    assert nrrd.read_header(str(tmp_path / "ras.nrrd"))["space"] == "right-anterior-superior"
    save_volume(tmp_path / "flat.nrrd", a[0], spacing=(2.0, 3.0))
    head = nrrd.read_header(str(tmp_path / "flat.nrrd"))
    assert head["space dimension"] == 2 and "space" not in head
    f = load_volume(tmp_path / "flat.nrrd")
    np.testing.assert_array_equal(f.values, a[0])
    np.testing.assert_array_equal(f.spacing, [2.0, 3.0])


def test_save_nrrd_name_and_bad_space(tmp_path):
    save_volume(tmp_path / "n.nrrd", _named_field(), space=None)
    assert load_volume(tmp_path / "n.nrrd").name == "knot"
    with pytest.raises(ValueError, match="space"):
        save_volume(tmp_path / "b.nrrd", np.zeros((2, 2, 2)), space="XYZ")
    with pytest.raises(ValueError, match="space"):
        save_volume(tmp_path / "b.npy", np.zeros((2, 2, 2)), space="LPS")
    assert list(tmp_path.iterdir()) == [tmp_path / "n.nrrd"]


def _named_field():
    from volvis_ref.field import Field

    return Field(np.ones((2, 3, 4)), name="knot")


def test_missing_pynrrd(tmp_path, monkeypatch):
    nrrd.write(str(tmp_path / "m.nrrd"), np.zeros((2, 2, 2)), index_order="F")
    monkeypatch.setitem(sys.modules, "nrrd", None)
    with pytest.raises(ImportError, match=r'pynrrd.*pip install "volvis\[io\]"'):
        load_volume(tmp_path / "m.nrrd")
    with pytest.raises(ImportError, match=r'pynrrd.*pip install "volvis\[io\]"'):
        save_volume(tmp_path / "o.nrrd", np.zeros((2, 2, 2)))


def test_two_d_oblique_resampled_bilinearly(tmp_path):
    c, s = np.cos(0.6), np.sin(0.6)
    directions = np.array([[c, s], [-2 * s, 2 * c]])  # rows: the steps of axis 0 and axis 1
    origin = np.array([5.0, -1.0])
    index = np.indices((5, 4)).reshape(2, -1).T
    world = origin + index @ directions
    data = (world @ np.array([3.0, -1.0])).reshape(5, 4)
    nrrd.write(str(tmp_path / "o2.nrrd"), data, {"space dimension": 2,
                                                  "space directions": directions,
                                                  "space origin": origin}, index_order="F")
    with pytest.raises(ValueError, match='oblique="resample"'):
        load_volume(tmp_path / "o2.nrrd")
    f = load_volume(tmp_path / "o2.nrrd", oblique="resample")
    assert f.ndim == 2
    np.testing.assert_array_equal(f.spacing, [1.0, 1.0])
    np.testing.assert_allclose(f.origin, world.min(axis=0))
    inside = np.isfinite(f.values.ravel())
    assert 0.2 < inside.mean() < 0.9
    np.testing.assert_allclose(f.values.ravel()[inside], f.points()[inside] @ [3.0, -1.0],
                               atol=1e-9)
