"""The Eigencrust: closed manifolds of the right topology, robust to noise and outliers."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import volvis_ref as vr
import volvis_ref.reconstruct  # noqa: F401
from tests.naive.eigen_crust import naive_pole_labels
from volvis_ref.reconstruct import eigen_crust

EC = sys.modules["volvis_ref.reconstruct.eigen_crust"]
PC = sys.modules["volvis_ref.reconstruct.power_crust"]

R_TORUS, r_TORUS = 1.0, 0.25
AXES = np.array([1.0, 0.7, 0.5])


def _sphere_distance(x):
    return np.abs(np.linalg.norm(x, axis=1) - 1.0)


def _torus_distance(x):
    return np.abs(np.hypot(np.hypot(x[:, 0], x[:, 1]) - R_TORUS, x[:, 2]) - r_TORUS)


def _ellipsoid_distance(x):
    """Distance to the ellipsoid with semi-axes ``AXES``, by bisection on the
    Lagrange multiplier of the closest-point problem (exact to 1e-12)."""
    a2 = AXES ** 2
    lo = np.full(x.shape[0], -a2.min() + 1e-15)
    hi = np.full(x.shape[0], np.linalg.norm(x, axis=1).max() * AXES.max() + 10.0)
    for _ in range(200):
        t = 0.5 * (lo + hi)
        f = np.sum(a2 * x ** 2 / (a2 + t[:, None]) ** 2, axis=1) - 1.0
        lo, hi = np.where(f > 0, t, lo), np.where(f > 0, hi, t)
    t = 0.5 * (lo + hi)
    closest = a2 * x / (a2 + t[:, None])
    return np.linalg.norm(x - closest, axis=1)


def _ellipsoid_surface(n, rng):
    """Points on the ellipsoid, uniform in area (rejection on the area stretch)."""
    gen = np.random.default_rng(rng)
    out = []
    while sum(len(o) for o in out) < n:
        u = gen.normal(size=(4 * n, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        stretch = np.linalg.norm(u / AXES, axis=1) * np.prod(AXES)
        keep = gen.uniform(0, stretch.max(), u.shape[0]) < stretch
        out.append(u[keep] * AXES)
    return np.concatenate(out)[:n]


def _cloud(name, n, rng):
    if name == "sphere":
        return vr.datasets.sample_sphere(n, rng=rng)[0], _sphere_distance
    if name == "ellipsoid":
        return _ellipsoid_surface(n, rng), _ellipsoid_distance
    return vr.datasets.sample_torus(n, R=R_TORUS, r=r_TORUS, rng=rng)[0], _torus_distance


def _face_points(mesh):
    """Vertices, edge midpoints and centroids of every face."""
    v = mesh.vertices[mesh.faces]
    mids = 0.5 * (v + np.roll(v, 1, axis=1))
    return np.concatenate([v.reshape(-1, 3), mids.reshape(-1, 3), v.mean(axis=1)])


def _rows_of(vertices, points):
    """Index of the row of ``points`` equal to each vertex (-1 if none)."""
    lookup = {row.tobytes(): i for i, row in enumerate(np.ascontiguousarray(points))}
    return np.array([lookup.get(v.tobytes(), -1) for v in np.ascontiguousarray(vertices)])


def _assert_closed_surface(mesh, euler):
    assert mesh.is_watertight() and mesh.is_manifold() and mesh.is_oriented()
    assert mesh.n_components() == 1
    assert mesh.euler_characteristic() == euler
    assert mesh.volume() > 0


# ------------------------------------------------------------------ clean shapes
@pytest.mark.parametrize("name, n, euler, volume", [
    ("sphere", 1500, 2, 4.0 / 3.0 * np.pi),
    ("ellipsoid", 2000, 2, 4.0 / 3.0 * np.pi * np.prod(AXES)),
    ("torus", 2500, 0, 2.0 * np.pi ** 2 * R_TORUS * r_TORUS ** 2),
])
def test_clean_closed_manifold_interpolating(name, n, euler, volume):
    p, dist = _cloud(name, n, 21)
    mesh = eigen_crust(p)
    _assert_closed_surface(mesh, euler)
    rows = _rows_of(mesh.vertices, p)
    assert (rows >= 0).all() and np.unique(rows).shape[0] == rows.shape[0]
    assert rows.shape[0] == n                       # clean data: every sample on the crust
    # two-sided Hausdorff distance to the analytic surface
    truth, _ = _cloud(name, 20000, 99)
    diag = float(np.linalg.norm(np.ptp(p, axis=0)))
    assert dist(_face_points(mesh)).max() < 0.02 * diag
    assert mesh.distance(truth).max() < 0.02 * diag
    # an inscribed polyhedron: a little smaller than the solid
    assert 0.95 * volume < mesh.volume() < volume


def test_pole_labels_torus_analytic():
    """A pole is inside exactly when its circumcentre is inside the solid torus (the
    outer poles of the hole's samples are finite; those of the convex hull are not poles)."""
    p = vr.datasets.sample_torus(2000, R=R_TORUS, r=r_TORUS, rng=22)[0]
    mesh, centres, labels = eigen_crust(p, return_labels=True)
    assert centres.shape == (labels.shape[0], 3) and labels.dtype == np.int64
    tube = np.hypot(np.hypot(centres[:, 0], centres[:, 1]) - R_TORUS, centres[:, 2])
    np.testing.assert_array_equal(labels == 1, tube < r_TORUS)
    assert set(np.unique(labels)) == {-1, 1}


def test_raw_crust_is_closed_boundary_of_tetrahedra():
    """Without the repair the crust bounds a union of tetrahedra: every edge is in an
    even number of faces; with heavy outliers it is not a manifold, the repair makes it one."""
    gen = np.random.default_rng(23)
    p = vr.datasets.sample_sphere(2000, rng=23)[0]
    q = np.vstack([p + gen.normal(0.0, 0.01, p.shape), gen.uniform(-1.0, 1.0, (1000, 3))])
    raw = eigen_crust(q, manifold=False)
    assert (raw.edge_valence() % 2 == 0).all()
    assert not raw.is_manifold() or raw.n_components() > 1
    _assert_closed_surface(eigen_crust(q), 2)


def test_repair_leaves_a_good_crust_alone():
    p = vr.datasets.sample_sphere(800, rng=27)[0]
    raw, fixed = eigen_crust(p, manifold=False), eigen_crust(p)
    assert raw.is_manifold() and raw.n_components() == 1
    np.testing.assert_array_equal(raw.vertices, fixed.vertices)
    np.testing.assert_array_equal(raw.faces, fixed.faces)


# ------------------------------------------------------------------ noise and outliers
@pytest.mark.parametrize("noise, n_out",
                         [(0.01, 0), (0.02, 0), (0.0, 100), (0.01, 100), (0.01, 400)])
def test_noisy_sphere_one_genus0_component(noise, n_out):
    gen = np.random.default_rng(24)
    p = vr.datasets.sample_sphere(2000, rng=24)[0]
    q = np.vstack([p + gen.normal(0.0, noise, p.shape),
                   gen.uniform(p.min(axis=0), p.max(axis=0), (n_out, 3))])
    mesh = eigen_crust(q)
    _assert_closed_surface(mesh, 2)
    assert (_rows_of(mesh.vertices, q) >= 0).all()
    truth = vr.datasets.sample_sphere(20000, rng=98)[0]
    assert mesh.distance(truth).max() < 0.1
    assert _sphere_distance(_face_points(mesh)).mean() < max(3 * noise, 0.01)


def test_acceptance_sphere_with_5_percent_outliers():
    """2,000 surface samples + 100 uniform in the bounding box: one closed genus-0 surface."""
    gen = np.random.default_rng(0)
    p = vr.datasets.sample_sphere(2000, rng=0)[0]
    q = np.vstack([p, gen.uniform(p.min(axis=0), p.max(axis=0), (100, 3))])
    mesh = eigen_crust(q)
    _assert_closed_surface(mesh, 2)
    assert (2 - mesh.euler_characteristic()) // 2 == 0


def test_noisy_torus_keeps_its_hole():
    gen = np.random.default_rng(25)
    p = vr.datasets.sample_torus(3000, R=R_TORUS, r=r_TORUS, rng=25)[0]
    mesh = eigen_crust(p + gen.normal(0.0, 0.01 * r_TORUS, p.shape))
    _assert_closed_surface(mesh, 0)


# ------------------------------------------------------------------ dense twin
@pytest.mark.parametrize("seed, n_out", [(31, 0), (32, 15), (33, 30)])
def test_pole_labels_match_dense_twin(seed, n_out):
    gen = np.random.default_rng(seed)
    p = vr.datasets.sample_sphere(150, rng=seed)[0] * AXES
    q = np.vstack([p + gen.normal(0.0, 0.01, p.shape), gen.uniform(-1.0, 1.0, (n_out, 3))])
    d = PC._polar(PC._check_points(q), 3.0)
    tets, labels, x = EC._pole_labels(d, q.shape[0])
    twin, vals = naive_pole_labels(q, 3.0)
    assert sorted(twin) == tets.tolist()
    assert vals[1] - vals[0] > 1e-3                  # a simple smallest eigenvalue
    np.testing.assert_array_equal(labels, [twin[t][0] for t in tets])
    x_twin = np.array([twin[t][1] for t in tets])
    np.testing.assert_allclose(x, x_twin, atol=1e-6 * np.abs(x_twin).max())


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(40, 120), n_out=st.integers(0, 20))
def test_pole_labels_dense_twin_hypothesis(seed, n, n_out):
    gen = np.random.default_rng(seed)
    q = np.vstack([vr.datasets.sample_sphere(n, rng=seed)[0] * AXES,
                   gen.uniform(-1.0, 1.0, (n_out, 3))])
    twin, vals = naive_pole_labels(q, 3.0)
    assume(vals[1] - vals[0] > 1e-4)                 # the eigenvector is well defined
    d = PC._polar(PC._check_points(q), 3.0)
    tets, labels, x = EC._pole_labels(d, q.shape[0])
    assert sorted(twin) == tets.tolist()
    x_twin = np.array([twin[t][1] for t in tets])
    np.testing.assert_allclose(x, x_twin, atol=1e-5 * np.abs(x_twin).max())
    sure = np.abs(x_twin) > 1e-4 * np.abs(x_twin).max()
    np.testing.assert_array_equal(labels[sure], np.array([twin[t][0] for t in tets])[sure])


def test_smallest_eigenvector_of_a_signed_path():
    """Path 0 - 1 - 2 with a positive edge (0, 1) and a negative edge (1, 2): the
    labels are balanced (0 and 1 together, 2 opposite), eigenvalue 0."""
    W, deg = EC._signed_graph(np.array([0, 1, 0, 4]), np.array([1, 2, 3, 4]),
                              np.array([2.0, -3.0, 1.0, 5.0]), 5)
    assert W[4, 4] == 0.0 and deg[4] == 0.0          # the self loop is dropped
    np.testing.assert_array_equal(deg, [3.0, 5.0, 3.0, 1.0, 0.0])
    x = EC._smallest_eigenvector(W, deg, 0)
    assert x[0] < 0 and x[1] < 0 and x[3] < 0 and x[2] > 0 and x[4] == 0.0
    np.testing.assert_allclose(x[[0, 1, 3]] / x[0], 1.0, rtol=1e-8)
    np.testing.assert_allclose(x[2] / x[0], -1.0, rtol=1e-8)


# ------------------------------------------------------------------ bad input
GOOD = vr.datasets.sample_sphere(60, rng=0)[0]


@pytest.mark.parametrize("kwargs, exc, match", [
    (dict(points=GOOD[:3]), ValueError, "points"),
    (dict(points=GOOD[:, :2]), ValueError, "points"),
    (dict(points=np.zeros((0, 3))), ValueError, "points"),
    (dict(points=np.where(np.eye(60, 3) > 0, np.nan, GOOD)), ValueError, "points"),
    (dict(points=np.full((6, 3), np.inf)), ValueError, "points"),
    (dict(points="abc"), TypeError, "points"),
    (dict(points=np.column_stack([GOOD[:, :2], np.zeros(60)])), ValueError, "coplanar"),
    (dict(points=np.vstack([GOOD, GOOD[:1]])), ValueError, "distinct"),
    (dict(points=GOOD, box_scale=0.5), ValueError, "box_scale"),
    (dict(points=GOOD, box_scale=np.nan), ValueError, "box_scale"),
    (dict(points=GOOD, manifold=1), TypeError, "manifold"),
    (dict(points=GOOD, return_labels="yes"), TypeError, "return_labels"),
])
def test_bad_input(kwargs, exc, match):
    points = kwargs.pop("points")
    with pytest.raises(exc, match=match):
        eigen_crust(points, **kwargs)


def test_inputs_not_modified():
    p = vr.datasets.sample_sphere(300, rng=26)[0]
    p.setflags(write=False)
    copy = p.copy()
    eigen_crust(p)
    eigen_crust(p, manifold=False, return_labels=True)
    np.testing.assert_array_equal(p, copy)
