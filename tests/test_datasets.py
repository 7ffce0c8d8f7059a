"""Datasets: analytic values, options, determinism, samplers, bad input; the shipped MRI."""


import numpy as np
import pytest
from scipy import stats

from volvis_ref import datasets as ds
from volvis_ref.datasets import mri
from volvis_ref.field import Field

VOLUMES = [ds.sphere, ds.ellipsoid, ds.torus, ds.gyroid, ds.tangle, ds.marschner_lobb,
           ds.phantom]
IMAGES = [ds.topography, ds.saddle, ds.sincos]
ALL = VOLUMES + IMAGES
NAMES = lambda f: f.__name__  # noqa: E731


def _small(fn, **kw):
    shape = (9, 11, 10) if fn in VOLUMES else (13, 12)
    return fn(shape=shape, **kw)


# ----------------------------------------------------------------- analytic values
@pytest.mark.parametrize("fn", ALL, ids=NAMES)
def test_values_equal_function_at_grid_points(fn):
    f = _small(fn, dtype=np.float64)
    assert isinstance(f, Field) and f.function is not None
    exact = f.function(f.points())
    assert exact.shape == (f.size,) and exact.dtype == np.float64
    np.testing.assert_allclose(f.values.ravel(), exact, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("fn", ALL, ids=NAMES)
def test_float32_is_float64_rounded_once(fn):
    f32 = _small(fn, dtype=np.float32)
    f64 = _small(fn, dtype=np.float64)
    assert f32.dtype == np.float32
    np.testing.assert_array_equal(f32.values, f64.values.astype(np.float32))


@pytest.mark.parametrize("fn", ALL, ids=NAMES)
def test_function_at_scattered_points(fn):
    f = _small(fn)
    d = f.ndim
    pts = np.random.default_rng(1).uniform(-1, 1, size=(50, d))
    out = f.function(pts)
    assert out.shape == (50,) and out.dtype == np.float64 and np.all(np.isfinite(out))
    with pytest.raises(ValueError, match="points"):
        f.function(np.zeros((5, d + 1)))
    with pytest.raises(ValueError, match="points"):
        f.function(np.full((2, d), np.nan))


def _xyz(n=200, seed=2):
    p = np.random.default_rng(seed).uniform(-1, 1, size=(n, 3))
    return p, p[:, 0], p[:, 1], p[:, 2]


def test_sphere_formula():
    p, x, y, z = _xyz()
    f = ds.sphere(radius=0.7, center=(0.1, -0.2, 0.3))
    want = 0.7 - np.sqrt((x - 0.1) ** 2 + (y + 0.2) ** 2 + (z - 0.3) ** 2)
    np.testing.assert_allclose(f.function(p), want, rtol=0, atol=1e-15)
    assert f.level == 0.0
    assert f.function([[0.1, -0.2, 0.3]])[0] == 0.7


def test_ellipsoid_formula_and_volume():
    p, x, y, z = _xyz()
    f = ds.ellipsoid(shape=(64, 64, 64), semi_axes=(0.9, 0.6, 0.4), dtype=np.float64)
    want = 1 - np.sqrt((x / 0.9) ** 2 + (y / 0.6) ** 2 + (z / 0.4) ** 2)
    np.testing.assert_allclose(f.function(p), want, atol=1e-14)
    np.testing.assert_allclose(f.function([[0.9, 0, 0], [0, 0.6, 0], [0, 0, -0.4]]), 0, atol=1e-15)
    cell = np.prod(f.spacing)
    inside = np.count_nonzero(f.values >= f.level) * cell
    assert inside == pytest.approx(4 / 3 * np.pi * 0.9 * 0.6 * 0.4, rel=0.02)


def test_torus_formula_and_volume():
    p, x, y, z = _xyz()
    f = ds.torus(shape=(80, 80, 80), R=0.6, r=0.25, dtype=np.float64)
    want = 0.25 - np.sqrt((np.sqrt(x * x + y * y) - 0.6) ** 2 + z * z)
    np.testing.assert_allclose(f.function(p), want, atol=1e-14)
    # on the centre line the value is the tube radius, at the centre -(R - r)
    np.testing.assert_allclose(f.function([[0.6, 0, 0], [0, -0.6, 0]]), 0.25, atol=1e-15)
    np.testing.assert_allclose(f.function([[0, 0, 0]]), -0.35, atol=1e-15)
    inside = np.count_nonzero(f.values >= 0) * np.prod(f.spacing)
    assert inside == pytest.approx(2 * np.pi ** 2 * 0.6 * 0.25 ** 2, rel=0.03)


def test_gyroid_formula():
    p, x, y, z = _xyz()
    f = ds.gyroid(frequency=4.0)
    want = (np.sin(4 * x) * np.cos(4 * y) + np.sin(4 * y) * np.cos(4 * z)
            + np.sin(4 * z) * np.cos(4 * x))
    np.testing.assert_allclose(f.function(p), want, atol=1e-14)
    np.testing.assert_array_equal(ds.gyroid().function([[0, 0, 0]]), [0.0])


def test_tangle_formula():
    p, x, y, z = _xyz()
    u, v, w = 2.5 * x, 2.5 * y, 2.5 * z
    want = -(u ** 4 - 5 * u ** 2 + v ** 4 - 5 * v ** 2 + w ** 4 - 5 * w ** 2 + 11.8)
    np.testing.assert_allclose(ds.tangle().function(p), want, rtol=1e-13, atol=1e-12)
    assert ds.tangle().function([[0, 0, 0]])[0] == pytest.approx(-11.8)


def test_tangle_topology_genus_5():
    measure = pytest.importorskip("skimage.measure")
    f = ds.tangle(shape=(64, 64, 64), dtype=np.float64)
    verts, faces, _, _ = measure.marching_cubes(f.values, 0.0)
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    n_edges = len(np.unique(edges, axis=0))
    assert len(verts) - n_edges + len(faces) == 2 - 2 * 5


def test_marschner_lobb_known_values():
    f = ds.marschner_lobb()
    assert f.shape == (41, 41, 41)
    np.testing.assert_allclose(f.spacing, 0.05)
    np.testing.assert_allclose(f.bounds, [[-1, 1]] * 3, atol=1e-15)
    # centre: r = 0, rho_r = cos(2 pi 6) = 1 -> (1 + 0.25 * 2) / 2.5
    np.testing.assert_allclose(f.function([[0, 0, 0]]), 0.6, atol=1e-15)
    # top (z = 1, r = 1): rho_r = cos(2 pi 6 cos(pi / 2)) = 1 -> 0.25 * 2 / 2.5
    np.testing.assert_allclose(f.function([[1, 0, 1]]), 0.2, atol=1e-15)
    p, x, y, z = _xyz()
    r = np.sqrt(x * x + y * y)
    want = (1 - np.sin(np.pi * z / 2)
            + 0.25 * (1 + np.cos(2 * np.pi * 6 * np.cos(np.pi * r / 2)))) / (2 * 1.25)
    np.testing.assert_allclose(f.function(p), want, atol=1e-14)
    assert f.level == 0.5
    assert 0 <= f.values.min() and f.values.max() <= 1


def test_image_formulas():
    p = np.random.default_rng(3).uniform(-1, 1, size=(100, 2))
    x, y = p[:, 0], p[:, 1]
    np.testing.assert_allclose(ds.sincos(frequency=3.0).function(p),
                               np.sin(3 * x) * np.cos(3 * y), atol=1e-15)
    np.testing.assert_allclose(ds.saddle(frequency=1.5).function(p),
                               np.sin(1.5 * np.pi * x) * np.sin(1.5 * np.pi * y), atol=1e-15)


def test_saddle_has_ambiguous_cells():
    f = ds.saddle()
    above = f.values >= f.level
    a, b, c, d = above[:-1, :-1], above[1:, :-1], above[1:, 1:], above[:-1, 1:]
    ambiguous = (a == c) & (b == d) & (a != b)
    assert ambiguous.sum() == 9


def test_topography_hills_and_valleys():
    f = ds.topography(n_hills=12, rng=5)
    assert f.values.max() > 0.2 and f.values.min() < -0.2
    assert f.level == 0.0
    g = ds.topography(n_hills=1, rng=0, shape=(65, 65))
    peak = np.unravel_index(np.argmax(np.abs(g.values)), g.shape)
    assert 0 < peak[0] < 64 and 0 < peak[1] < 64  # one Gaussian, centre inside


# ----------------------------------------------------------------- options
@pytest.mark.parametrize("fn", VOLUMES, ids=NAMES)
def test_volume_defaults(fn):
    f = fn(shape=(8, 9, 10))
    assert f.shape == (8, 9, 10) and f.dtype == np.float32
    np.testing.assert_allclose(f.bounds, [[-1, 1]] * 3, atol=1e-15)
    assert f.level is not None and f.name == fn.__name__


@pytest.mark.parametrize("fn", IMAGES, ids=NAMES)
def test_image_defaults(fn):
    f = fn(shape=(8, 9))
    assert f.shape == (8, 9) and f.dtype == np.float64
    np.testing.assert_allclose(f.bounds, [[-1, 1]] * 2, atol=1e-15)


@pytest.mark.parametrize("fn", ALL + [ds.sample_sphere, ds.sample_torus, ds.sample_knot_tube],
                         ids=NAMES)
def test_docstrings_have_their_shared_passages_in_place(fn):
    doc = fn.__doc__ or ""   # python -OO drops docstrings
    assert "%(" not in doc
    if doc and fn in ALL:
        d = 3 if fn in VOLUMES else 2
        assert f"    shape : ({d},) tuple of int\n" in doc and "    dtype : float32" in doc
    elif doc:
        assert "    rng : numpy.random.Generator or int or None\n" in doc


@pytest.mark.parametrize("fn", ALL, ids=NAMES)
def test_spacing_centres_the_grid(fn):
    d = 3 if fn in VOLUMES else 2
    shape = (6, 7, 8)[:d]
    spacing = (0.1, 0.2, 0.05)[:d]
    f = fn(shape=shape, spacing=spacing)
    np.testing.assert_allclose(f.spacing, spacing)
    np.testing.assert_allclose(f.bounds.mean(axis=1), 0.0, atol=1e-15)
    np.testing.assert_allclose(f.origin, -(np.array(shape) - 1) * np.array(spacing) / 2)
    np.testing.assert_allclose(f.values.ravel(), f.function(f.points()), rtol=1e-6, atol=1e-5)


@pytest.mark.parametrize("fn", ALL, ids=NAMES)
def test_deterministic(fn):
    a, b = _small(fn), _small(fn)
    assert a.values.tobytes() == b.values.tobytes()


def test_seeds_change_random_datasets():
    assert not np.array_equal(ds.topography(rng=0).values, ds.topography(rng=1).values)
    a = ds.phantom(shape=(16, 16, 16), noise=5.0, rng=1).values
    b = ds.phantom(shape=(16, 16, 16), noise=5.0, rng=1).values
    c = ds.phantom(shape=(16, 16, 16), noise=5.0, rng=2).values
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    g = np.random.default_rng(7)
    assert not np.array_equal(ds.topography(rng=g).values, ds.topography(rng=g).values)


@pytest.mark.slow
def test_sphere_256():
    """A large sphere is the same field as a small one, sampled finer (speed: benchmarks/)."""
    f = ds.sphere(shape=(256, 256, 256))
    assert f.shape == (256, 256, 256)
    small = ds.sphere(shape=(32, 32, 32))
    assert np.sign(f.values[128, 128, 128]) == np.sign(small.values[16, 16, 16])


# ----------------------------------------------------------------- phantom
def test_phantom_materials():
    f = ds.phantom(shape=(64, 64, 64))
    assert f.labels is not None and f.labels.shape == f.shape and f.labels.dtype == np.uint8
    present = set(np.unique(f.labels).tolist())
    assert present == {label for label, _ in ds.PHANTOM_MATERIALS.values()}
    for name, (label, hu) in ds.PHANTOM_MATERIALS.items():
        np.testing.assert_array_equal(f.values[f.labels == label], hu, err_msg=name)
    hus = sorted(hu for _, hu in ds.PHANTOM_MATERIALS.values())
    assert min(np.diff(hus)) >= 100
    assert set(np.unique(f.values).tolist()) == set(hus)  # sharp: no in-between values


def test_phantom_noise_keeps_ranges_disjoint():
    f = ds.phantom(shape=(64, 64, 64), noise=8.0, rng=3)
    ranges = sorted((f.values[f.labels == label].min(), f.values[f.labels == label].max())
                    for label, _ in ds.PHANTOM_MATERIALS.values())
    for (_, hi), (lo, _) in zip(ranges[:-1], ranges[1:]):
        assert hi < lo
    clean = ds.phantom(shape=(64, 64, 64))
    assert 6 < np.std(f.values - clean.values) < 10


def test_phantom_geometry():
    lab = {name: label for name, (label, _) in ds.PHANTOM_MATERIALS.items()}
    f = ds.phantom(shape=(48, 48, 48), dtype=np.float64)
    np.testing.assert_array_equal(f.values.ravel(), f.function(f.points()))
    # the cavity is enclosed: its voxels touch only fluid or soft tissue
    fluid = f.labels == lab["fluid"]
    pad = np.pad(f.labels, 1, constant_values=lab["air"])
    for axis in range(3):
        for shift in (-1, 1):
            nb = np.roll(pad, shift, axis=axis)[1:-1, 1:-1, 1:-1]
            assert set(np.unique(nb[fluid]).tolist()) <= {lab["fluid"], lab["soft_tissue"]}
    # the body never touches the border of the domain, and the level separates air
    assert np.all(pad[0] == lab["air"]) and np.all(f.labels[0] == lab["air"])
    assert np.array_equal(f.values >= f.level, f.labels != lab["air"])


# ----------------------------------------------------------------- samplers
def test_sample_sphere_on_surface():
    pts, nrm = ds.sample_sphere(2000, radius=2.5, center=(1, -2, 3), rng=0)
    assert pts.shape == nrm.shape == (2000, 3)
    assert pts.dtype == nrm.dtype == np.float64
    np.testing.assert_allclose(np.linalg.norm(pts - [1, -2, 3], axis=1), 2.5, rtol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(nrm, (pts - [1, -2, 3]) / 2.5, atol=1e-14)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_sample_sphere_uniform_by_area(axis):
    # Archimedes: each coordinate of a uniform point on the unit sphere is uniform on [-1, 1]
    _, nrm = ds.sample_sphere(20000, rng=11)
    assert stats.kstest(nrm[:, axis], stats.uniform(loc=-1, scale=2).cdf).pvalue > 1e-3


def test_sample_torus_on_surface():
    R, r = 1.5, 0.4
    c = np.array([0.5, 0.0, -1.0])
    pts, nrm = ds.sample_torus(3000, R=R, r=r, center=c, rng=0)
    q = pts - c
    rho = np.hypot(q[:, 0], q[:, 1])
    np.testing.assert_allclose((rho - R) ** 2 + q[:, 2] ** 2, r * r, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, rtol=1e-14)
    axis_pt = np.stack([R * q[:, 0] / rho, R * q[:, 1] / rho, np.zeros(len(q))], axis=1)
    np.testing.assert_allclose(nrm, (q - axis_pt) / r, atol=1e-12)  # outward
    f = ds.torus(R=R, r=r, center=c)
    np.testing.assert_allclose(f.function(pts), 0.0, atol=1e-12)
    np.testing.assert_array_less(f.function(pts + 0.01 * nrm), 0.0)


def test_sample_torus_uniform_by_area():
    R, r = 1.0, 0.5
    pts, nrm = ds.sample_torus(20000, R=R, r=r, rng=4)
    theta = np.mod(np.arctan2(pts[:, 1], pts[:, 0]), 2 * np.pi)
    radial = nrm[:, 0] * np.cos(theta) + nrm[:, 1] * np.sin(theta)  # cos(phi)
    phi = np.mod(np.arctan2(nrm[:, 2], radial), 2 * np.pi)

    def cdf_phi(t):  # area fraction with angle below t: (R t + r sin t) / (2 pi R)
        return (R * t + r * np.sin(t)) / (2 * np.pi * R)

    assert stats.kstest(phi, cdf_phi).pvalue > 1e-3
    assert stats.kstest(theta, stats.uniform(scale=2 * np.pi).cdf).pvalue > 1e-3
    # a naive uniform-in-angle sampler fails the same test
    naive = np.random.default_rng(4).uniform(0, 2 * np.pi, 20000)
    assert stats.kstest(naive, cdf_phi).pvalue < 1e-6


@pytest.mark.parametrize("sampler", [ds.sample_sphere, ds.sample_torus], ids=NAMES)
def test_samplers_deterministic_and_n(sampler):
    a = sampler(10, rng=3)
    b = sampler(10, rng=3)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert sampler(1)[0].shape == (1, 3)


# ----------------------------------------------------------------- bad input
@pytest.mark.parametrize("fn", ALL, ids=NAMES)
@pytest.mark.parametrize("kwargs, exc, word", [
    (dict(shape=(4, 4, 4, 4)), ValueError, "shape"),
    (dict(shape=(1, 4, 4)), ValueError, "shape"),
    (dict(shape=(4.0, 4, 4)), TypeError, "shape"),
    (dict(shape="abc"), TypeError, "shape"),
    (dict(spacing=(0.1, -0.1, 0.1)), ValueError, "spacing"),
    (dict(spacing=(0.1, np.nan, 0.1)), ValueError, "spacing"),
    (dict(spacing=(0.1, 0.1, 0.1, 0.1)), ValueError, "spacing"),
    (dict(dtype=np.int32), ValueError, "dtype"),
    (dict(dtype="nonsense"), TypeError, "dtype"),
])
def test_bad_grid_options(fn, kwargs, exc, word):
    if fn in IMAGES:
        kwargs = {k: (v[:2] if isinstance(v, tuple) and len(v) == 3 else v)
                  for k, v in kwargs.items()}
        if kwargs.get("shape") == (4, 4, 4, 4):
            kwargs["shape"] = (4, 4, 4)
    with pytest.raises(exc, match=word):
        fn(**kwargs)


@pytest.mark.parametrize("call, exc, word", [
    (lambda: ds.sphere(radius=0), ValueError, "radius"),
    (lambda: ds.sphere(radius=np.inf), ValueError, "radius"),
    (lambda: ds.sphere(radius="1"), TypeError, "radius"),
    (lambda: ds.sphere(center=(0, 0)), ValueError, "center"),
    (lambda: ds.ellipsoid(semi_axes=(1, 0, 1)), ValueError, "semi_axes"),
    (lambda: ds.ellipsoid(semi_axes=(1, 1)), ValueError, "semi_axes"),
    (lambda: ds.torus(R=0.2, r=0.3), ValueError, "r must be smaller"),
    (lambda: ds.torus(r=-0.1), ValueError, "r must be positive"),
    (lambda: ds.gyroid(frequency=0), ValueError, "frequency"),
    (lambda: ds.gyroid(frequency=np.nan), ValueError, "frequency"),
    (lambda: ds.marschner_lobb(alpha=-1), ValueError, "alpha"),
    (lambda: ds.marschner_lobb(f_m=0), ValueError, "f_m"),
    (lambda: ds.phantom(noise=-1), ValueError, "noise"),
    (lambda: ds.phantom(rng="seed"), TypeError, "rng"),
    (lambda: ds.topography(n_hills=0), ValueError, "n_hills"),
    (lambda: ds.topography(n_hills=2.5), TypeError, "n_hills"),
    (lambda: ds.saddle(frequency=-2), ValueError, "frequency"),
    (lambda: ds.sincos(frequency=0), ValueError, "frequency"),
    (lambda: ds.sample_sphere(0), ValueError, "n"),
    (lambda: ds.sample_sphere(5.0), TypeError, "n"),
    (lambda: ds.sample_sphere(5, radius=-1), ValueError, "radius"),
    (lambda: ds.sample_sphere(5, center=(0, 0)), ValueError, "center"),
    (lambda: ds.sample_sphere(5, rng=1.5), TypeError, "rng"),
    (lambda: ds.sample_torus(0), ValueError, "n"),
    (lambda: ds.sample_torus(5, R=1, r=1), ValueError, "r must be smaller"),
    (lambda: ds.sample_torus(5, R=np.nan), ValueError, "R"),
])
def test_bad_parameters(call, exc, word):
    with pytest.raises(exc, match=word):
        call()


def test_inputs_not_modified():
    center = np.array([0.1, 0.2, 0.3])
    spacing = np.array([0.1, 0.1, 0.2])
    semi = np.array([0.5, 0.4, 0.3])
    keep = [a.copy() for a in (center, spacing, semi)]
    ds.sphere(shape=(5, 5, 5), center=center, spacing=spacing)
    ds.ellipsoid(shape=(5, 5, 5), semi_axes=semi, center=center, spacing=spacing)
    ds.torus(shape=(5, 5, 5), center=center)
    ds.sample_sphere(5, center=center)
    ds.sample_torus(5, center=center)
    for a, b in zip((center, spacing, semi), keep):
        np.testing.assert_array_equal(a, b)
    pts = np.random.default_rng(0).uniform(-1, 1, (20, 3))
    before = pts.copy()
    ds.sphere().function(pts)
    ds.phantom(shape=(4, 4, 4)).function(pts)
    np.testing.assert_array_equal(pts, before)


def test_dataset_values_are_read_only():
    f = ds.sphere(shape=(4, 4, 4))
    with pytest.raises(ValueError):
        f.values[0, 0, 0] = 1.0


# ----------------------------------------------------------------- the real MRI
def _mni_nibabel():
    nib = pytest.importorskip("nibabel")
    return nib.load(str(ds.MNI152_PATH))


def test_mni152_geometry_and_values_equal_nibabels():
    img = _mni_nibabel()
    f = ds.mni152()
    raw = np.asanyarray(img.dataobj)
    assert raw.dtype == np.uint8 and f.shape == raw.shape == (197, 233, 189)
    assert f.dtype == np.float32 and f.values.flags.c_contiguous and not f.values.flags.writeable
    np.testing.assert_array_equal(f.values, raw)
    np.testing.assert_array_equal(f.spacing, img.header.get_zooms()[:3])
    np.testing.assert_array_equal(f.origin, img.affine[:3, 3])
    np.testing.assert_array_equal(f.origin, [-98.0, -134.0, -72.0])
    assert f.name == "MNI ICBM152 2009a T1" and f.function is None
    assert f.level == ds.MNI152_BRAIN_LEVEL
    assert (f.values.min(), f.values.max()) == (0.0, 255.0)


def test_mni152_sample_positions_are_nibabels_world_coordinates():
    nib = pytest.importorskip("nibabel")
    img = _mni_nibabel()
    f = ds.mni152()
    ijk = np.random.default_rng(5).integers(0, f.shape, size=(50, 3))
    np.testing.assert_array_equal(f.origin + ijk * f.spacing,
                                  nib.affines.apply_affine(img.affine, ijk))
    # RAS+: the first axis runs from the subject's left to right, and so on
    assert nib.aff2axcodes(img.affine) == ("R", "A", "S")


def test_mni152_float64_and_cached():
    f32, f64 = ds.mni152(), ds.mni152(dtype=np.float64)
    assert f64.dtype == np.float64
    np.testing.assert_array_equal(f64.values, f32.values)
    assert ds.mni152() is f32 and ds.mni152(dtype="float64") is f64
    with pytest.raises(ValueError):
        f32.values[100, 100, 100] = 0.0
    with pytest.raises(ValueError):   # the shared, cached samples cannot be made writable
        f32.values.flags.writeable = True
    with pytest.raises(ValueError, match="dtype"):
        ds.mni152(dtype=np.int16)


def test_mni152_needs_no_network(monkeypatch):
    import socket

    def refuse(*args, **kwargs):
        raise AssertionError("mni152 tried to open a network connection")

    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(socket, "create_connection", refuse)
    monkeypatch.setattr(socket, "getaddrinfo", refuse)
    mri._load_nifti.cache_clear()
    f = ds.mni152()
    assert f.shape == (197, 233, 189)


def test_mni152_level_gives_a_closed_brain_surface():
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from volvis_ref.contour import marching_cubes

    f = ds.mni152()
    mesh = marching_cubes(f.values, f.level, spacing=f.spacing, origin=f.origin, normals=False)
    assert mesh.n_faces > 300_000
    assert mesh.boundary_loops() == []
    # one surface holds nearly every triangle (the rest are small islands)
    faces = mesh.faces
    rows = np.concatenate([faces[:, 0], faces[:, 1]])
    cols = np.concatenate([faces[:, 1], faces[:, 2]])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(mesh.n_vertices,) * 2)
    _, label = connected_components(graph, directed=False)
    assert np.bincount(label[faces[:, 0]]).max() > 0.95 * mesh.n_faces
    # the enclosed volume is the volume of the voxels at or above the level (1 mm^3 each)
    inside = np.count_nonzero(f.values >= f.level)
    assert abs(mesh.volume() - inside) < 0.01 * inside
    # and it is a brain: about 1.1 to 1.8 litres, within the MNI bounding box
    assert 1.1e6 < mesh.volume() < 1.8e6
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    assert np.all(lo >= f.bounds[:, 0]) and np.all(hi <= f.bounds[:, 1])
    assert hi[0] - lo[0] > 120 and hi[1] - lo[1] > 150   # left-right and front-back in mm


def _write_nifti(path, affine, shape=(4, 5, 6), zooms=None):
    nib = pytest.importorskip("nibabel")
    data = np.arange(np.prod(shape), dtype=np.int16).reshape(shape)
    img = nib.Nifti1Image(data, affine)
    if zooms is not None:
        img.header.set_zooms(zooms)
    nib.save(img, str(path))
    return data


def test_nifti_reader_axis_aligned_file(tmp_path):
    affine = np.diag([0.5, 2.0, 3.0, 1.0])
    affine[:3, 3] = [10.0, -20.0, 5.5]
    data = _write_nifti(tmp_path / "a.nii.gz", affine)
    f = mri._load_nifti(str(tmp_path / "a.nii.gz"), "<f8", name="a", level=None)
    np.testing.assert_array_equal(f.values, data)
    np.testing.assert_array_equal(f.spacing, [0.5, 2.0, 3.0])
    np.testing.assert_array_equal(f.origin, [10.0, -20.0, 5.5])
    assert f.dtype == np.float64 and f.values.flags.c_contiguous


@pytest.mark.parametrize("linear", [
    [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],     # axes swapped
    [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],    # LAS: first axis flipped
    [[0.9, -0.1, 0.0], [0.1, 0.9, 0.0], [0.0, 0.0, 1.0]],    # rotated
], ids=["swapped", "flipped", "rotated"])
def test_nifti_reader_refuses_non_diagonal_affines(tmp_path, linear):
    affine = np.eye(4)
    affine[:3, :3] = linear
    _write_nifti(tmp_path / "b.nii", affine)
    with pytest.raises(ValueError, match="axis-aligned"):
        mri._load_nifti(str(tmp_path / "b.nii"), "<f4", name="b", level=None)


def test_nifti_reader_refuses_4d_and_zoom_mismatch(tmp_path):
    _write_nifti(tmp_path / "c.nii", np.eye(4), shape=(3, 3, 3, 2))
    with pytest.raises(ValueError, match="3D"):
        mri._load_nifti(str(tmp_path / "c.nii"), "<f4", name="c", level=None)
    # an sform of 1 mm voxels in a header whose pixdim says 2 mm
    nib = pytest.importorskip("nibabel")
    _write_nifti(tmp_path / "d.nii", np.eye(4), shape=(3, 3, 3))
    header = nib.load(str(tmp_path / "d.nii")).header.copy()
    header["pixdim"][1:4] = 2.0
    nib.save(nib.Nifti1Image(np.zeros((3, 3, 3), np.int16), None, header=header),
             str(tmp_path / "e.nii"))
    with pytest.raises(ValueError, match="voxel sizes"):
        mri._load_nifti(str(tmp_path / "e.nii"), "<f4", name="e", level=None)


def test_box_distance_is_exact_and_rotates():
    import volvis_ref as vr

    lo, hi = np.array([-1.0, -2.0, -0.5]), np.array([1.0, 2.0, 0.5])
    pts = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [2.0, 3.0, 0.0], [0.0, 0.0, 0.25]])
    value, grad = vr.datasets.box_distance(pts, lo, hi)
    np.testing.assert_allclose(value, [-0.5, 2.0, np.sqrt(2.0), -0.25])
    np.testing.assert_allclose(grad[1], [1, 0, 0])
    np.testing.assert_allclose(grad[2], [np.sqrt(0.5), np.sqrt(0.5), 0])
    np.testing.assert_allclose(grad[3], [0, 0, 1])
    # a quarter turn about axis 2 swaps the box's extents along axes 0 and 1
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    v_rot, _ = vr.datasets.box_distance(np.array([[0.0, 1.5, 0.0], [1.5, 0.0, 0.0]]), lo, hi,
                                        rotation=rot)
    np.testing.assert_allclose(v_rot, [0.5, -0.5])
    with pytest.raises(ValueError, match="lo"):
        vr.datasets.box_distance(pts, hi, lo)
    with pytest.raises(ValueError, match="rotation"):
        vr.datasets.box_distance(pts, lo, hi, rotation=np.eye(2))
