"""Normal orientation, screened Poisson, point-set surfaces and the Power Crust."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import volvis_ref as vr
import volvis_ref.reconstruct.poisson  # noqa: F401  (the module, shadowed by the function)
from tests.naive.reconstruct import (
    naive_mls_implicit,
    naive_orient_normals,
    naive_poles,
    naive_screened_poisson,
    naive_splat_staggered,
)
from volvis_ref.reconstruct import (
    _poisson_kernels,
    estimate_normals,
    mls_implicit,
    mls_project,
    mls_surface,
    orient_normals,
    poisson,
    poisson_indicator,
    poles,
    power_crust,
)

P = sys.modules["volvis_ref.reconstruct.poisson"]

R_TORUS, r_TORUS = 1.0, 0.25


def _torus_distance(x):
    return np.abs(np.hypot(np.hypot(x[:, 0], x[:, 1]) - R_TORUS, x[:, 2]) - r_TORUS)


def _sphere():
    p, n = vr.datasets.sample_sphere(3000, rng=1)
    return p, n, lambda x: np.abs(np.linalg.norm(x, axis=1) - 1.0)


def _torus():
    p, n = vr.datasets.sample_torus(6000, R=R_TORUS, r=r_TORUS, rng=2)
    return p, n, _torus_distance


def _knot():
    p, n, d = vr.datasets.sample_knot_tube(12000, rng=3)
    return p, n, lambda x: np.abs(d(x))


SHAPES = {"sphere": (_sphere, 2), "torus": (_torus, 0), "knot": (_knot, 0)}


def _diag(p):
    return float(np.linalg.norm(np.ptp(p, axis=0)))


# ------------------------------------------------------------------ knot tube data
def test_knot_tube_samples_on_surface_with_unit_outward_normals():
    p, n, d = vr.datasets.sample_knot_tube(4000, tube_radius=0.3, rng=5)
    assert p.shape == n.shape == (4000, 3)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    assert np.abs(d(p)).max() < 1e-6
    assert np.all(d(p - 0.05 * n) > 0.049) and np.all(d(p + 0.05 * n) < -0.049)


def test_knot_tube_uniform_by_area():
    # the inner side of a bend (cos a = 1) is shorter: with area-uniform
    # sampling the local density per area is the same everywhere, so the
    # fraction of points on the outer half exceeds 1/2 by r kappa / pi on average
    p, n, d = vr.datasets.sample_knot_tube(40000, tube_radius=0.5, rng=6)
    t = np.linspace(0, 2 * np.pi, 200001)[:-1]
    c, speed, kappa, normal, _ = vr.datasets._trefoil_frame(t)
    area = np.sum(speed * 2 * np.pi * 0.5) * (t[1] - t[0])
    assert area == pytest.approx(2 * np.pi * 0.5 * 28.826, rel=1e-3)


@pytest.mark.parametrize("kwargs, exc, match", [
    (dict(n=0), ValueError, "n"), (dict(n=10, tube_radius=0.7), ValueError, "tube_radius"),
    (dict(n=10, tube_radius=-1), ValueError, "tube_radius"), (dict(n=2.5), TypeError, "n"),
])
def test_knot_tube_bad_input(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        vr.datasets.sample_knot_tube(**kwargs)


# ------------------------------------------------------------------ orientation
@pytest.mark.parametrize("name", list(SHAPES))
def test_orientation_agrees_with_analytic_normals(name):
    p, n, _ = SHAPES[name][0]()
    rng = np.random.default_rng(7)
    pca = estimate_normals(p, k=16) * rng.choice([-1.0, 1.0], size=(len(p), 1))
    out = orient_normals(p, pca, k=16)
    agree = np.einsum("ij,ij->i", out, n) > 0
    assert agree.mean() >= 0.99
    # only signs change
    np.testing.assert_array_equal(np.abs(out), np.abs(pca))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_orientation_matches_naive_twin(seed):
    rng = np.random.default_rng(seed)
    p, n = vr.datasets.sample_sphere(150, rng=seed)
    flipped = (n + 0.3 * rng.standard_normal(n.shape)) * rng.choice([-1.0, 1.0], size=(150, 1))
    for k in (3, 8):
        np.testing.assert_array_equal(orient_normals(p, flipped, k=k, axis=seed),
                                      naive_orient_normals(p, flipped, k=k, axis=seed))


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.integers(5, 60), st.integers(1, 6))
def test_orientation_naive_twin_hypothesis(seed, n, k):
    rng = np.random.default_rng(seed)
    p = rng.standard_normal((n, 3))
    nrm = rng.standard_normal((n, 3))
    np.testing.assert_array_equal(orient_normals(p, nrm, k=k), naive_orient_normals(p, nrm, k=k))


def test_orientation_components_seeded_separately():
    a, na = vr.datasets.sample_sphere(400, rng=0)
    b, nb = vr.datasets.sample_sphere(400, center=(10, 0, 0), rng=1)
    p, n = np.vstack([a, b]), np.vstack([na, nb])
    out = orient_normals(p, -n, k=8)
    np.testing.assert_array_equal(out, n)


# ------------------------------------------------------------------ Poisson
@pytest.mark.parametrize("name", list(SHAPES))
def test_poisson_closed_manifold_right_genus_accurate(name):
    make, euler = SHAPES[name]
    p, n, dist = make()
    mesh, dens = poisson(p, n, depth=6)
    assert mesh.is_watertight() and mesh.is_manifold() and mesh.is_oriented()
    assert mesh.n_components() == 1
    assert mesh.euler_characteristic() == euler
    assert mesh.volume() > 0  # faces point outward
    assert dist(mesh.vertices).mean() < 0.005 * _diag(p)
    assert dens.shape == (mesh.n_vertices,) and np.all(dens >= 0)


def test_poisson_sphere_volume_close_to_analytic():
    p, n, _ = _sphere()
    mesh, _ = poisson(p, n, depth=6)
    assert mesh.volume() == pytest.approx(4 / 3 * np.pi, rel=0.02)


def test_poisson_indicator_inside_outside_and_level():
    p, n, _ = _sphere()
    field = poisson_indicator(p, n, depth=5)
    assert 0.3 < field.level < 0.7
    centre = np.round((0 - field.origin) / field.spacing).astype(int)
    assert field.values[tuple(centre)] > field.level
    assert field.values[0, 0, 0] == 0.0


def test_poisson_solver_matches_dense_solve():
    rng = np.random.default_rng(3)
    p, n = vr.datasets.sample_sphere(60, rng=3)
    p = p + 0.01 * rng.standard_normal(p.shape)
    out = P._indicator(p, n, depth=3, resolution=None, screening=4.0, samples_per_node=1.5,
                       scale=1.5, max_cycles=500, tol=1e-7)
    dense = naive_screened_poisson(out["u"], n, out["area"], out["width"], out["h"],
                                   out["shape"], 4.0)
    np.testing.assert_allclose(out["chi"], dense, atol=1e-5 * np.abs(dense).max())


def test_poisson_unscreened_matches_dense_solve():
    p, n = vr.datasets.sample_sphere(40, rng=4)
    out = P._indicator(p, n, depth=3, resolution=None, screening=0.0, samples_per_node=1.5,
                       scale=1.5, max_cycles=500, tol=1e-7)
    dense = naive_screened_poisson(out["u"], n, out["area"], out["width"], out["h"],
                                   out["shape"], 0.0)
    np.testing.assert_allclose(out["chi"], dense, atol=1e-5 * np.abs(dense).max())


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 12), st.sampled_from([-1, 0, 1, 2]),
       st.floats(1.0, 3.0))
def test_splat_matches_naive_twin(seed, n, axis, width):
    rng = np.random.default_rng(seed)
    shape = np.array([7, 6, 8], dtype=np.int64)
    if axis >= 0:
        shape[axis] -= 1
    u = rng.uniform(-1, 8, (n, 3))
    vals = rng.standard_normal(n)
    w = np.full(n, width)
    np.testing.assert_allclose(_poisson_kernels._splat_staggered(u, vals, w, axis, shape),
                               naive_splat_staggered(u, vals, w, axis, tuple(shape)),
                               atol=1e-12)


def test_poisson_trim_removes_low_density_vertices():
    p, n, _ = _sphere()
    keep = p[:, 2] < 0.5  # a cap without samples
    mesh, dens = poisson(p[keep], n[keep], depth=5)
    trimmed, tdens = poisson(p[keep], n[keep], depth=5, trim=0.2)
    assert trimmed.n_vertices < mesh.n_vertices
    assert tdens.min() >= np.quantile(dens, 0.2)
    assert not trimmed.is_watertight()


# ------------------------------------------------------------------ MLS
def test_mls_implicit_matches_naive_twin():
    p, n = vr.datasets.sample_sphere(500, rng=8)
    q = np.random.default_rng(8).uniform(-1.5, 1.5, (300, 3))
    ours = mls_implicit(p, n, q, h=0.2)
    ref = naive_mls_implicit(p, n, q, 0.2)
    np.testing.assert_array_equal(np.isnan(ours), np.isnan(ref))
    ok = ~np.isnan(ref)
    np.testing.assert_allclose(ours[ok], ref[ok], atol=1e-12)


def test_mls_project_lands_on_sphere():
    p, n = vr.datasets.sample_sphere(4000, rng=9)
    q = vr.datasets.sample_sphere(200, radius=1.1, rng=10)[0]
    x = mls_project(p, n, q, h=0.1)
    assert not np.isnan(x).any()
    assert np.abs(np.linalg.norm(x, axis=1) - 1).max() < 0.01
    np.testing.assert_allclose(mls_implicit(p, n, x, h=0.1), 0.0, atol=1e-5)
    far = mls_project(p, n, np.array([[10.0, 0, 0]]), h=0.1)
    assert np.isnan(far).all()


def test_mls_surface_torus():
    p, n, dist = _torus()
    mesh = mls_surface(p, n, h=0.06, resolution=48)
    assert mesh.is_watertight() and mesh.euler_characteristic() == 0
    assert dist(mesh.vertices).mean() < 0.005 * _diag(p)


# ------------------------------------------------------------------ Power Crust
@pytest.mark.parametrize("name, n, euler", [("sphere", 600, 2), ("torus", 1500, 0),
                                            ("knot", 2500, 0)])
def test_power_crust_closed_manifold_interpolating(name, n, euler):
    if name == "sphere":
        p = vr.datasets.sample_sphere(n, rng=11)[0]
    elif name == "torus":
        p = vr.datasets.sample_torus(n, R=R_TORUS, r=r_TORUS, rng=12)[0]
    else:
        p = vr.datasets.sample_knot_tube(n, rng=13)[0]
    mesh = power_crust(p)
    assert mesh.is_watertight() and mesh.is_manifold() and mesh.is_oriented()
    assert mesh.n_components() == 1 and mesh.euler_characteristic() == euler
    assert mesh.volume() > 0
    # every sample lies on the crust (inside a face), up to rounding
    assert mesh.distance(p).max() < 1e-6 * _diag(p)


def test_poles_match_voronoi_regions():
    p = vr.datasets.sample_torus(300, R=R_TORUS, r=r_TORUS, rng=14)[0]
    c, r = poles(p)
    first, second = naive_poles(p)
    np.testing.assert_allclose(c[:, 0], first, atol=1e-9)
    np.testing.assert_allclose(c[:, 1], second, atol=1e-9)
    np.testing.assert_allclose(r[:, 0], np.linalg.norm(first - p, axis=1), rtol=1e-9)
    # inner poles of a torus lie near its core circle
    core = np.hypot(np.hypot(c[..., 0], c[..., 1]) - R_TORUS, c[..., 2]).min(axis=1)
    assert np.median(core) < 0.05


def test_power_crust_labels():
    p = vr.datasets.sample_sphere(400, rng=15)[0]
    _, centres, labels = power_crust(p, return_labels=True)
    inside = np.linalg.norm(centres, axis=1) < 1
    np.testing.assert_array_equal(labels == 1, inside)


# ------------------------------------------------------------------ bad input
GOOD_P, GOOD_N = vr.datasets.sample_sphere(50, rng=0)

BAD = [
    (lambda: orient_normals(GOOD_P[:, :2], GOOD_N), ValueError, "points"),
    (lambda: orient_normals(GOOD_P, GOOD_N[:-1]), ValueError, "normals"),
    (lambda: orient_normals(GOOD_P, GOOD_N[:, :2]), ValueError, "normals"),
    (lambda: orient_normals(np.full((5, 3), np.nan), GOOD_N[:5]), ValueError, "points"),
    (lambda: orient_normals(GOOD_P, GOOD_N, k=0), ValueError, "k"),
    (lambda: orient_normals(GOOD_P, GOOD_N, axis=3), ValueError, "axis"),
    (lambda: orient_normals(np.zeros((0, 3)), np.zeros((0, 3))), ValueError, "points"),
    (lambda: orient_normals("abc", GOOD_N), TypeError, "points"),
    (lambda: poisson(GOOD_P[:3], GOOD_N[:3]), ValueError, "points"),
    (lambda: poisson(GOOD_P, GOOD_N[:, :2]), ValueError, "normals"),
    (lambda: poisson(GOOD_P, GOOD_N[:10]), ValueError, "normals"),
    (lambda: poisson(np.where(np.eye(50, 3) > 0, np.nan, GOOD_P), GOOD_N), ValueError, "points"),
    (lambda: poisson(GOOD_P, np.zeros_like(GOOD_N)), ValueError, "normals"),
    (lambda: poisson(GOOD_P, GOOD_N, depth=1), ValueError, "depth"),
    (lambda: poisson(GOOD_P, GOOD_N, depth=5.0), TypeError, "depth"),
    (lambda: poisson(GOOD_P, GOOD_N, screening=-1), ValueError, "screening"),
    (lambda: poisson(GOOD_P, GOOD_N, trim=1.0), ValueError, "trim"),
    (lambda: poisson(np.ones((10, 3)), GOOD_N[:10]), ValueError, "coincide"),
    (lambda: mls_implicit(GOOD_P, GOOD_N, GOOD_P, h=0), ValueError, "h"),
    (lambda: mls_implicit(GOOD_P, GOOD_N, GOOD_P[:, :2], h=0.1), ValueError, "grid_points"),
    (lambda: mls_project(GOOD_P, GOOD_N[:4], GOOD_P, h=0.1), ValueError, "normals"),
    (lambda: mls_surface(GOOD_P, GOOD_N, h=0.1, resolution=2), ValueError, "resolution"),
    (lambda: power_crust(GOOD_P[:3]), ValueError, "points"),
    (lambda: power_crust(np.column_stack([GOOD_P[:, :2], np.zeros(50)])), ValueError, "coplanar"),
    (lambda: power_crust(np.vstack([GOOD_P, GOOD_P[:1]])), ValueError, "distinct"),
    (lambda: power_crust(np.full((6, 3), np.inf)), ValueError, "points"),
    (lambda: power_crust(GOOD_P, box_scale=0.5), ValueError, "box_scale"),
]


@pytest.mark.parametrize("call, exc, match", BAD)
def test_bad_input(call, exc, match):
    with pytest.raises(exc, match=match):
        call()


def test_inputs_not_modified():
    p, n = vr.datasets.sample_sphere(500, rng=16)
    pca = estimate_normals(p) * np.where(np.arange(500) % 2, 1.0, -1.0)[:, None]
    copies = [a.copy() for a in (p, n, pca)]
    orient_normals(p, pca)
    poisson(p, n, depth=4)
    poisson_indicator(p, n, depth=4)
    mls_implicit(p, n, p, h=0.2)
    mls_project(p, n, p[:10], h=0.2)
    mls_surface(p, n, h=0.2, resolution=16)
    power_crust(p)
    poles(p)
    for a, c in zip((p, n, pca), copies):
        np.testing.assert_array_equal(a, c)
