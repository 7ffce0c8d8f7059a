import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.naive.registration import naive_estimate_normals, naive_nearest, naive_voxel_downsample
from volvis_ref.reconstruct import estimate_normals
from volvis_ref.registration import NeighborIndex, nearest_neighbors, voxel_downsample


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 40), m=st.integers(1, 20),
       k=st.integers(1, 4))
def test_nearest_matches_brute_force(seed, n, m, k):
    rng = np.random.default_rng(seed)
    pts, q = rng.normal(size=(n, 3)), rng.normal(size=(m, 3))
    k = min(k, n)
    dist, idx = nearest_neighbors(pts, q, k=k)
    nd, ni = naive_nearest(pts, q, k)
    if k == 1:
        dist, idx = dist[:, None], idx[:, None]
    np.testing.assert_allclose(dist, nd, atol=1e-12)
    assert np.array_equal(idx, ni)


def test_max_distance_and_radius_query():
    pts = np.array([[0.0, 0, 0], [1, 0, 0], [3, 0, 0]])
    index = NeighborIndex(pts)
    d, i = index.query([[0.2, 0, 0], [10, 0, 0]], max_distance=1.0)
    assert i.tolist() == [0, 3] and d[1] == np.inf
    d, i = index.query_radius_knn([[0.9, 0, 0]], radius=1.5, max_nn=3)
    assert i.tolist() == [[1, 0, 3]]
    with pytest.raises(ValueError, match="queries"):
        index.query(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="max_distance"):
        index.query(pts, max_distance=-1)
    with pytest.raises(TypeError, match="k"):
        index.query(pts, k=1.5)
    with pytest.raises(ValueError, match="NaN"):
        NeighborIndex([[np.nan, 0, 0]])


def test_index_keeps_its_own_copy():
    pts = np.random.default_rng(0).normal(size=(10, 3))
    index = NeighborIndex(pts)
    pts[:] = 100
    assert index.query([[100.0, 100, 100]])[0] > 1


def test_voxel_downsample_matches_naive():
    rng = np.random.default_rng(1)
    pts = rng.uniform(0, 1, (500, 3))
    ours = voxel_downsample(pts, 0.2)
    np.testing.assert_allclose(ours, naive_voxel_downsample(pts, 0.2), atol=1e-12)
    assert len(ours) <= 125
    with pytest.raises(ValueError, match="voxel_size"):
        voxel_downsample(pts, 0.0)


def test_normals_of_a_plane_are_exact():
    rng = np.random.default_rng(2)
    uv = rng.uniform(-1, 1, (300, 2))
    n = np.array([1.0, 2.0, 2.0]) / 3.0
    a = np.cross(n, [1.0, 0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    pts = uv[:, :1] * a + uv[:, 1:] * b + 0.5
    normals = estimate_normals(pts, k=10)
    np.testing.assert_allclose(np.abs(normals @ n), 1.0, atol=1e-10)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)


def test_normals_of_a_sphere_are_radial():
    from volvis_ref.datasets import sample_sphere

    pts, true = sample_sphere(5000, rng=3)
    normals = estimate_normals(pts, k=16)
    assert np.min(np.abs(np.sum(normals * true, axis=1))) > 0.99


@pytest.mark.parametrize("seed,k", [(0, 3), (1, 8), (2, 16), (3, 50)])
def test_normals_match_naive(seed, k):
    pts = np.random.default_rng(seed).normal(size=(40, 3)) * [1.0, 1.0, 0.2]
    ours = estimate_normals(pts, k=k)
    naive = naive_estimate_normals(pts, k)
    # up to sign, where the smallest eigenvalue is well separated
    np.testing.assert_allclose(np.abs(np.sum(ours * naive, axis=1)), 1.0, atol=1e-6)


def test_normals_bad_input_and_no_modification():
    pts = np.random.default_rng(4).normal(size=(20, 3))
    copy = pts.copy()
    estimate_normals(pts)
    assert np.array_equal(pts, copy)
    with pytest.raises(ValueError, match="at least 3"):
        estimate_normals(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="NaN"):
        estimate_normals(np.r_[pts, [[np.nan, 0, 0]]])
    with pytest.raises(ValueError, match="k"):
        estimate_normals(pts, k=2)
    with pytest.raises(ValueError, match=r"\(n, 3\)"):
        estimate_normals(pts[:, :2])
