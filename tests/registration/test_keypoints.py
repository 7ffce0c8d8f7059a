import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.naive.keypoints import naive_feature_points, naive_integral_volume
from tests.registration.cases import random_transform
from volvis_ref import datasets
from volvis_ref.registration import (
    apply_transform,
    feature_points,
    integral_volume,
    repeatability,
)


def _cube_surface(n, seed):
    """Uniform samples of the surface of the cube [-1, 1]^3 and its outward normals."""
    rng = np.random.default_rng(seed)
    face = rng.integers(0, 6, n)
    axis, sign = face // 2, np.where(face % 2 == 0, 1.0, -1.0)
    pts = rng.uniform(-1.0, 1.0, (n, 3))
    pts[np.arange(n), axis] = sign
    normals = np.zeros((n, 3))
    normals[np.arange(n), axis] = sign
    return pts, normals


def _bumpy_patch(seed, n=150):
    rng = np.random.default_rng(seed)
    uv = rng.uniform(-1, 1, (n, 2))
    z = 0.4 * np.sin(3 * uv[:, 0]) * np.cos(2 * uv[:, 1]) + 0.3 * uv[:, 0] * uv[:, 1]
    normals = np.c_[-1.2 * np.cos(3 * uv[:, 0]) * np.cos(2 * uv[:, 1]) - 0.3 * uv[:, 1],
                    0.8 * np.sin(3 * uv[:, 0]) * np.sin(2 * uv[:, 1]) - 0.3 * uv[:, 0], np.ones(n)]
    return np.c_[uv, z], normals


def _lens_fraction(r, big_r):
    """vol(B(p, r) ∩ B(0, R)) / vol(B(p, r)) for |p| = R: the lens of two balls."""
    return np.pi * r ** 2 * (8 * big_r * r - 3 * r ** 2) / (12 * big_r) / (4 / 3 * np.pi * r ** 3)


# ----------------------------------------------------------------- analytic values
def test_plane_is_half_the_ball():
    rng = np.random.default_rng(0)
    pts = np.c_[rng.uniform(-1, 1, (5000, 2)), np.zeros(5000)]
    inner = np.all(np.abs(pts[:, :2]) < 0.6, axis=1)
    for normals in (np.tile([0.0, 0.0, 2.0], (5000, 1)), None):
        v = integral_volume(pts, normals, radii=(0.1, 0.3))
        np.testing.assert_allclose(v[inner], 0.5, atol=1e-12)


@pytest.mark.parametrize("big_r,radii", [(1.0, (0.15, 0.3, 0.5)), (2.5, (0.4, 1.0))])
def test_sphere_gives_the_lens_volume(big_r, radii):
    pts, normals = datasets.sample_sphere(40_000, radius=big_r, center=(3.0, -1.0, 0.5), rng=1)
    v = integral_volume(pts, normals, radii=radii)
    truth = _lens_fraction(np.asarray(radii), big_r)
    # z = -|q - p|^2 / (2 R) holds exactly on a sphere; only the fitted normal wobbles
    np.testing.assert_allclose(v.mean(axis=0), truth, rtol=2e-3)
    assert np.all(np.abs(v - truth) < 0.01)


def test_inside_of_a_sphere_is_the_complement():
    pts, normals = datasets.sample_sphere(20_000, radius=1.0, rng=2)
    out = integral_volume(pts, normals, radii=(0.3,))
    inward = integral_volume(pts, -normals, radii=(0.3,))
    np.testing.assert_allclose(out + inward, 1.0, atol=1e-12)
    np.testing.assert_allclose(inward.mean(), 1.0 - _lens_fraction(0.3, 1.0), rtol=2e-3)
    unsigned = integral_volume(pts, None, radii=(0.3,))
    np.testing.assert_allclose(unsigned, out, atol=1e-12)


def _cube_lattice(h):
    """Cell centres of an ``h`` lattice on every face of [-1, 1]^3 (a quadrature of the area)."""
    u = np.arange(-1 + h / 2, 1, h)
    uu, vv = (a.ravel() for a in np.meshgrid(u, u))
    pts, normals = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            p = np.empty((uu.size, 3))
            p[:, axis] = sign
            p[:, [b for b in range(3) if b != axis]] = np.c_[uu, vv]
            pts.append(p)
            normals.append(np.tile(np.eye(3)[axis] * sign, (uu.size, 1)))
    return np.concatenate(pts), np.concatenate(normals)


def test_cube_corner_and_edge_values():
    pts, normals = _cube_lattice(0.02)
    corners = np.array([[1, 1, 1], [-1, 1, -1], [1, -1, -1]], dtype=float)
    edges = np.array([[1, 1, 0.0], [0.0, -1, 1], [-1, 0.2, -1]])
    cloud = np.r_[corners, edges, pts]
    qn = np.r_[corners, edges * (np.abs(edges) == 1)] / np.sqrt(3)
    v = integral_volume(cloud, np.r_[qn, normals], radii=(0.3, 0.5))[:6]
    # the height is linear in the distance t, z = -c t, and s = t^2 is uniform on
    # [0, r^2]: slope = -4 c / (5 r), with c = 4 / (pi sqrt 3) at a corner and
    # sqrt(2) / pi on an edge (means of the direction cosines over the quarter and
    # half discs); the truths 1/8 < 1/4 < 1/2 keep their order
    np.testing.assert_allclose(v[:3], 0.5 - 6 / (5 * np.pi * np.sqrt(3)), atol=0.01)
    np.testing.assert_allclose(v[3:], 0.5 - 3 * np.sqrt(2) / (10 * np.pi), atol=0.01)


# ----------------------------------------------------------------- the naive twin
@pytest.mark.parametrize("seed,radii,with_normals", [(0, (0.2, 0.35, 0.6), True),
                                                     (1, (0.3,), False), (2, (0.1, 0.5), True)])
def test_integral_volume_matches_naive(seed, radii, with_normals):
    pts, normals = _bumpy_patch(seed)
    normals = normals if with_normals else None
    np.testing.assert_allclose(integral_volume(pts, normals, radii=radii),
                               naive_integral_volume(pts, normals, radii), atol=1e-9)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), rarity=st.floats(0.3, 2.0),
       min_distance=st.floats(0.05, 0.8), max_features=st.one_of(st.none(), st.integers(1, 20)))
def test_feature_points_match_naive(seed, rarity, min_distance, max_features):
    pts, normals = _bumpy_patch(seed, 120)
    radii = (0.25, 0.35, 0.5)
    got = feature_points(pts, normals, radii=radii, rarity=rarity, min_distance=min_distance,
                         max_features=max_features)
    want = naive_feature_points(pts, normals, radii, rarity, min_distance, max_features)
    np.testing.assert_array_equal(got, want)


def test_sparse_points_get_nan_and_are_never_features():
    pts, normals = _bumpy_patch(5, 100)
    far = np.r_[pts, [[10.0, 10.0, 10.0]]]
    v = integral_volume(far, None, radii=(0.3, 0.4), min_neighbors=6)
    assert np.all(np.isnan(v[-1]))
    assert 100 not in feature_points(far, None, radii=(0.3, 0.4), rarity=0.1)


def test_too_few_points_give_no_features():
    for pts in (np.zeros((1, 3)), np.random.default_rng(0).uniform(size=(4, 3))):
        v = integral_volume(pts, radii=(0.5, 2.0))
        assert v.shape == (len(pts), 2) and np.all(np.isnan(v))
        f = feature_points(pts, radii=(0.5, 2.0))
        assert f.dtype == np.int64 and f.shape == (0,)


# ----------------------------------------------------------------- features
def test_cube_features_are_on_corners_and_edges():
    pts, normals = _cube_surface(30_000, 4)
    radii = (0.15, 0.2, 0.28)
    f = feature_points(pts, normals, radii=radii, min_distance=0.3)
    assert len(f) > 20
    second = np.sort(np.abs(pts[f]), axis=1)[:, 1]   # 1 on an edge: two coordinates at +-1
    assert np.all(second > 1 - radii[0])
    best = feature_points(pts, normals, radii=radii, min_distance=0.5, max_features=8)
    corners = np.sign(pts[best])
    assert len({tuple(c) for c in corners}) == 8           # one feature at each corner
    # the estimate smooths the corner over the ball: its minimum is near, not at, the tip
    assert np.all(np.linalg.norm(np.abs(pts[best]) - 1.0, axis=1) < radii[0])


def test_features_are_spread_and_best_first():
    pts = datasets.scan_surface("bunny-like", 8000, rng=0)
    f = feature_points(pts, radii=(0.12, 0.17, 0.24), min_distance=0.2)
    assert len(f) == len(set(f.tolist())) > 5
    d = np.linalg.norm(pts[f][:, None] - pts[f][None], axis=2)
    assert d[~np.eye(len(f), dtype=bool)].min() >= 0.2
    top = feature_points(pts, radii=(0.12, 0.17, 0.24), min_distance=0.2, max_features=3)
    np.testing.assert_array_equal(top, f[:3])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_detection_commutes_with_rigid_motion(seed):
    rng = np.random.default_rng(seed)
    t = random_transform(rng, max_shift=5.0)
    pts = datasets.scan_surface("bunny-like", 6000, rng=seed)
    f = feature_points(pts, radii=(0.12, 0.17, 0.24))
    g = feature_points(apply_transform(t, pts), radii=(0.12, 0.17, 0.24))
    np.testing.assert_array_equal(f, g)
    cube, normals = _cube_surface(8000, seed)
    f = feature_points(cube, normals, radii=(0.2, 0.3))
    g = feature_points(apply_transform(t, cube), normals @ t[:3, :3].T, radii=(0.2, 0.3))
    np.testing.assert_array_equal(f, g)


def test_inputs_unchanged():
    pts, normals = _bumpy_patch(6)
    p0, n0 = pts.copy(), normals.copy()
    radii = [0.2, 0.3]
    integral_volume(pts, normals, radii=radii)
    feature_points(pts, normals, radii=radii, rarity=0.5)
    repeatability(pts[:5], pts[5:9], epsilon=0.1, transform=np.eye(4))
    np.testing.assert_array_equal(pts, p0)
    np.testing.assert_array_equal(normals, n0)
    assert radii == [0.2, 0.3]


# ----------------------------------------------------------------- repeatability
def test_repeatability_counts_features_with_a_partner():
    rng = np.random.default_rng(7)
    t = random_transform(rng)
    a = rng.uniform(-1, 1, (10, 3))
    b = apply_transform(t, a[:6]) + [0.01, 0.0, 0.0]
    assert repeatability(a, b, epsilon=0.02, transform=t) == pytest.approx(0.6)
    assert repeatability(a, b, epsilon=0.005, transform=t) == 0.0
    assert repeatability(a, np.empty((0, 3)), epsilon=1.0) == 0.0
    assert repeatability(a, a, epsilon=1e-9) == 1.0


def test_repeatability_of_a_resampled_moved_copy():
    dense = datasets.scan_surface("bunny-like", 16_000, rng=3)
    rng = np.random.default_rng(3)
    a = dense[rng.permutation(16_000)[:8000]]
    t = random_transform(rng, max_shift=2.0)
    b = apply_transform(t, dense[rng.permutation(16_000)[:8000]])
    radii = (0.12, 0.17, 0.24)
    fa, fb = feature_points(a, radii=radii), feature_points(b, radii=radii)
    rep = repeatability(a[fa], b[fb], epsilon=0.1, transform=t)
    random_b = b[rng.choice(len(b), len(fb), replace=False)]
    chance = repeatability(a[fa], random_b, epsilon=0.1, transform=t)
    assert rep > 0.5 and rep > 2 * chance


# ----------------------------------------------------------------- bad inputs
@pytest.mark.parametrize("kwargs,err,match", [
    (dict(radii=()), ValueError, "radii"),
    (dict(radii=(0.2, 0.1)), ValueError, "radii must be strictly increasing"),
    (dict(radii=(0.0, 0.1)), ValueError, "radii must be positive"),
    (dict(radii=(np.nan,)), ValueError, "radii"),
    (dict(radii=[[0.1]]), ValueError, "radii"),
    (dict(radii=0.2, min_neighbors=2), ValueError, "min_neighbors"),
    (dict(radii=0.2, min_neighbors=6.0), TypeError, "min_neighbors"),
])
def test_integral_volume_bad_inputs(kwargs, err, match):
    pts, normals = _bumpy_patch(0, 30)
    with pytest.raises(err, match=match):
        integral_volume(pts, normals, **kwargs)


def test_bad_points_and_normals():
    pts, normals = _bumpy_patch(0, 30)
    for fn in (integral_volume, feature_points):
        with pytest.raises(ValueError, match="points"):
            fn(pts[:, :2], radii=0.3)
        with pytest.raises(ValueError, match="points"):
            fn(np.empty((0, 3)), radii=0.3)
        bad = pts.copy()
        bad[3, 1] = np.nan
        with pytest.raises(ValueError, match="points contains NaN"):
            fn(bad, radii=0.3)
        with pytest.raises(ValueError, match="normals must have one row per point"):
            fn(pts, normals[:-1], radii=0.3)
        zero = normals.copy()
        zero[4] = 0.0
        with pytest.raises(ValueError, match="normals contains a zero vector"):
            fn(pts, zero, radii=0.3)
        with pytest.raises(TypeError, match="radii"):
            fn(pts, radii="wide")
        with pytest.raises(TypeError, match="points must be an array of numbers"):
            fn(np.array([["a", "b", "c"]]), radii=0.3)
        with pytest.raises(ValueError, match="normals must have shape"):
            fn(pts, normals[:, :2], radii=0.3)


@pytest.mark.parametrize("kwargs,err,match", [
    (dict(rarity=0.0), ValueError, "rarity"),
    (dict(rarity=True), TypeError, "rarity"),
    (dict(min_distance=-1.0), ValueError, "min_distance"),
    (dict(max_features=0), ValueError, "max_features"),
    (dict(max_features=2.5), TypeError, "max_features"),
])
def test_feature_points_bad_options(kwargs, err, match):
    pts, normals = _bumpy_patch(0, 30)
    with pytest.raises(err, match=match):
        feature_points(pts, normals, radii=(0.2, 0.3), **kwargs)


def test_repeatability_bad_inputs():
    a = np.zeros((3, 3))
    with pytest.raises(ValueError, match="keypoints_a"):
        repeatability(np.zeros((0, 3)), a, epsilon=0.1)
    with pytest.raises(ValueError, match="keypoints_b"):
        repeatability(a, np.zeros((3, 2)), epsilon=0.1)
    with pytest.raises(ValueError, match="epsilon"):
        repeatability(a, a, epsilon=0.0)
    with pytest.raises(ValueError, match="transform"):
        repeatability(a, a, epsilon=0.1, transform=np.eye(3))
