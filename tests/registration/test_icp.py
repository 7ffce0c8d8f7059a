import numpy as np
import pytest

from tests.naive.registration import naive_icp_step, naive_nearest
from tests.registration.cases import OBJECT_SIZE, moved_copy, scan_pair
from volvis_ref.reconstruct import estimate_normals
from volvis_ref.registration import apply_transform, icp, rotation_about, transform_error
from volvis_ref.registration.icp import point_to_plane_step

TRUTH = rotation_about([1.0, 2.0, 3.0], 6.0, translation=[0.05, -0.03, 0.04])


@pytest.fixture(scope="module")
def cloud():
    a, _, _ = scan_pair(points=3000)
    return a


@pytest.mark.parametrize("method", ["point_to_point", "point_to_plane"])
def test_recovers_known_transform_with_noise(cloud, method):
    target = moved_copy(cloud, TRUTH, noise=0.002, rng=1)
    res = icp(cloud, target, method=method, max_iterations=200, tolerance=1e-9)
    angle, dist = transform_error(res.transform, TRUTH)
    assert angle < 0.05 and dist < 1e-3 * OBJECT_SIZE
    assert res.fitness == 1.0 and res.rmse < 0.005
    assert len(res.history) == res.iterations + 1


def test_exact_copy_converges_to_the_transform(cloud):
    target = apply_transform(TRUTH, cloud)
    res = icp(cloud, target, method="point_to_plane")
    np.testing.assert_allclose(res.transform, TRUTH, atol=1e-9)
    assert res.converged and res.rmse < 1e-9


def test_point_to_plane_converges_in_fewer_iterations(cloud):
    target = moved_copy(cloud, TRUTH, noise=0.001, rng=2)
    normals = estimate_normals(target)
    p2p = icp(cloud, target, method="point_to_point", max_iterations=300, tolerance=1e-7,
              accelerate=False)
    p2l = icp(cloud, target, method="point_to_plane", target_normals=normals,
              max_iterations=300, tolerance=1e-7)
    assert p2l.iterations * 3 < p2p.iterations
    fast = icp(cloud, target, method="point_to_point", max_iterations=300, tolerance=1e-7)
    assert p2l.iterations < fast.iterations < p2p.iterations  # acceleration helps, not that much
    assert transform_error(p2l.transform, TRUTH)[0] < 0.05


@pytest.mark.parametrize("bound", [None, 0.5])
def test_acceleration_reaches_the_plain_fixed_point_sooner(bound):
    """Besl & McKay's jumps: from a 14 degree start, the same answer in fewer iterations."""
    from volvis_ref import datasets

    src = datasets.scan_surface("bunny-like", 4000, rng=1)
    truth = rotation_about([0.3, 1.0, -0.2], np.degrees(0.25), translation=[0.02, -0.01, 0.03])
    dst = apply_transform(truth, src) + np.random.default_rng(2).normal(0, 0.005, src.shape)
    kw = dict(max_iterations=500, tolerance=1e-9, max_distance=bound)
    plain = icp(src, dst, accelerate=False, **kw)
    fast = icp(src, dst, **kw)
    assert plain.converged and fast.converged
    assert fast.iterations * 3 < plain.iterations * 2  # here 13 against 27
    assert transform_error(fast.transform, truth)[0] < 0.1
    assert transform_error(fast.transform, plain.transform)[0] < 0.02
    assert fast.rmse <= plain.rmse * (1 + 1e-6)
    assert np.all(np.diff(fast.history) <= 1e-12)  # a jump that does not help is undone
    with pytest.raises(TypeError, match="accelerate"):
        icp(src, dst, accelerate="yes")


def test_point_to_point_rmse_never_increases(cloud):
    target = moved_copy(cloud, TRUTH, noise=0.003, rng=3)
    res = icp(cloud, target, max_iterations=40, tolerance=0.0)
    assert np.all(np.diff(res.history) <= 1e-12)


def test_two_different_scans_of_the_same_view():
    a, b, truth = scan_pair(points=3000, noise=0.002, rng=4, views=(0, 1))
    init = rotation_about([0, 1, 0], 2.0) @ truth
    res = icp(a, b, method="point_to_plane", init=init, max_distance=0.05)
    angle, dist = transform_error(res.transform, truth)
    # different samples, noise and partial overlap: a small bias remains
    assert angle < 0.2 and dist < 2e-3 * OBJECT_SIZE
    assert 0.2 < res.fitness < 1.0  # partial overlap


def test_max_distance_and_trim_reject_outliers(cloud):
    rng = np.random.default_rng(5)
    target = moved_copy(cloud, TRUTH, noise=0.001, rng=5)
    source = np.r_[cloud, rng.uniform(-3, 3, (600, 3)) + [0, 0, 3]]
    plain = icp(source, target, max_iterations=100)
    trimmed = icp(source, target, max_iterations=100, trim=0.8)
    bounded = icp(source, target, max_iterations=100, max_distance=0.1)
    assert transform_error(plain.transform, TRUTH)[0] > 0.2
    for res in (trimmed, bounded):
        assert transform_error(res.transform, TRUTH)[0] < 0.05
    assert bounded.fitness == pytest.approx(len(cloud) / len(source), abs=0.02)


def test_one_step_matches_naive():
    rng = np.random.default_rng(6)
    src = rng.normal(size=(40, 3))
    dst = apply_transform(rotation_about([1, 0, 0], 5), rng.normal(size=(60, 3)))
    res = icp(src, dst, max_iterations=1)
    np.testing.assert_allclose(res.transform, naive_icp_step(src, dst), atol=1e-9)
    d, _ = naive_nearest(dst, apply_transform(res.transform, src))
    assert res.rmse == pytest.approx(np.sqrt(np.mean(d ** 2)))


def test_point_to_plane_step_solves_the_linear_system():
    rng = np.random.default_rng(7)
    p = rng.normal(size=(50, 3))
    n = rng.normal(size=(50, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    x = np.array([0.01, -0.02, 0.015, 0.1, 0.2, -0.1])
    # targets on planes through the points moved by the linearised motion x
    q = p + np.cross(x[:3], p) + x[3:] + np.cross(n, rng.normal(size=(50, 3)))
    step = point_to_plane_step(p, q, n)
    from scipy.spatial.transform import Rotation

    np.testing.assert_allclose(Rotation.from_matrix(step[:3, :3]).as_rotvec(), x[:3], atol=1e-9)
    np.testing.assert_allclose(step[:3, 3], x[3:], atol=1e-9)


def test_zero_iterations_and_init(cloud):
    target = apply_transform(TRUTH, cloud)
    res = icp(cloud, target, init=TRUTH, max_iterations=0)
    assert res.iterations == 0 and np.array_equal(res.transform, TRUTH)
    assert res.rmse < 1e-12


def test_inputs_not_modified(cloud):
    target = moved_copy(cloud, TRUTH)
    normals = estimate_normals(target)
    init = np.eye(4)
    copies = [a.copy() for a in (cloud, target, normals, init)]
    icp(cloud, target, method="point_to_plane", init=init, target_normals=normals,
        max_iterations=3)
    for a, c in zip((cloud, target, normals, init), copies):
        assert np.array_equal(a, c)


def test_bad_input(cloud):
    with pytest.raises(ValueError, match="method"):
        icp(cloud, cloud, method="plane")
    with pytest.raises(ValueError, match="at least 3"):
        icp(cloud[:2], cloud)
    with pytest.raises(ValueError, match="target"):
        icp(cloud, cloud[:, :2])
    with pytest.raises(ValueError, match="NaN"):
        icp(np.r_[cloud, [[np.nan, 0, 0]]], cloud)
    with pytest.raises(ValueError, match="init"):
        icp(cloud, cloud, init=np.diag([1.0, 1, -1, 1]))
    with pytest.raises(ValueError, match="trim"):
        icp(cloud, cloud, trim=1.5)
    with pytest.raises(ValueError, match="trim"):
        icp(cloud, cloud, trim=0.0)
    with pytest.raises(ValueError, match="max_distance"):
        icp(cloud, cloud, max_distance=0)
    with pytest.raises(ValueError, match="max_iterations"):
        icp(cloud, cloud, max_iterations=-1)
    with pytest.raises(ValueError, match="target_normals"):
        icp(cloud, cloud, method="point_to_plane", target_normals=np.ones((5, 3)))
    with pytest.raises(ValueError, match="zero vector"):
        icp(cloud, cloud, method="point_to_plane", target_normals=np.zeros_like(cloud))


def test_skipping_far_points_gives_the_plain_result():
    """_closest skips points known to be out of range; the iterates must be unchanged."""
    from scipy.spatial import cKDTree

    from volvis_ref.registration.icp import point_to_plane_step

    a, b, truth = scan_pair(points=3000, noise=0.002, rng=6)
    normals = estimate_normals(b)
    init = rotation_about([0, 1, 0], 1.0) @ truth
    res = icp(a, b, method="point_to_plane", init=init, max_distance=0.05, target_normals=normals,
              max_iterations=8, tolerance=0.0)
    tree, t = cKDTree(b), init.copy()
    for _ in range(8):
        moved = apply_transform(t, a)
        d, i = tree.query(moved, distance_upper_bound=0.05)
        ok = np.isfinite(d)
        t = point_to_plane_step(moved[ok], b[i[ok]], normals[i[ok]]) @ t
    np.testing.assert_allclose(res.transform, t, atol=1e-12)
