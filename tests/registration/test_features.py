import numpy as np
import pytest

from tests.naive.registration import naive_fpfh, naive_match_features
from tests.registration.cases import random_transform
from volvis_ref.registration import FPFH_SIZE, apply_transform, fpfh, match_features
from volvis_ref.registration.features import _as_normals


def _bumpy_cloud(seed, n=80):
    rng = np.random.default_rng(seed)
    uv = rng.uniform(-1, 1, (n, 2))
    z = 0.3 * np.sin(3 * uv[:, 0]) * np.cos(2 * uv[:, 1])
    pts = np.c_[uv, z]
    normals = np.c_[-0.9 * np.cos(3 * uv[:, 0]) * np.cos(2 * uv[:, 1]),
                    0.6 * np.sin(3 * uv[:, 0]) * np.sin(2 * uv[:, 1]), np.ones(n)]
    return pts, normals / np.linalg.norm(normals, axis=1, keepdims=True)


@pytest.mark.parametrize("seed,radius,max_nn", [(0, 0.5, 100), (1, 0.3, 5), (2, 0.8, 20),
                                               (3, 0.05, 10)])
def test_matches_naive_loop(seed, radius, max_nn):
    pts, normals = _bumpy_cloud(seed)
    np.testing.assert_allclose(fpfh(pts, normals, radius=radius, max_nn=max_nn),
                               naive_fpfh(pts, normals, radius, max_nn), atol=1e-9)


def test_layout_and_normalisation():
    pts, normals = _bumpy_cloud(4, 200)
    f = fpfh(pts, normals, radius=0.4)
    assert f.shape == (200, FPFH_SIZE) == (200, 33) and f.dtype == np.float64
    np.testing.assert_allclose(f.reshape(200, 3, 11).sum(axis=2), 100.0)
    assert np.all(f >= 0)
    isolated = fpfh(np.r_[pts, [[10.0, 10, 10]]], np.r_[normals, [[0, 0, 1.0]]], radius=0.4)
    assert np.all(isolated[-1] == 0)


def test_invariant_under_rigid_motion():
    pts, normals = _bumpy_cloud(5, 300)
    t = random_transform(np.random.default_rng(5))
    moved = fpfh(apply_transform(t, pts), normals @ t[:3, :3].T, radius=0.4)
    np.testing.assert_allclose(moved, fpfh(pts, normals, radius=0.4), atol=1e-7)


def test_single_pair_features():
    # Two points on a flat plane with equal normals: alpha = 0, phi = 0, theta = 0.
    pts = np.array([[0.0, 0, 0], [1, 0, 0]])
    normals = np.array([[0.0, 0, 1], [0, 0, 1]])
    f = fpfh(pts, normals, radius=2.0)
    middle = np.zeros(33)
    middle[[5, 16, 27]] = 100.0
    np.testing.assert_allclose(f, [middle, middle])


@pytest.mark.parametrize("ratio,mutual", [(None, True), (None, False), (0.9, True), (0.8, False)])
def test_match_features_matches_brute_force(ratio, mutual):
    rng = np.random.default_rng(6)
    fs, ft = rng.random((60, 33)), rng.random((50, 33))
    ours = match_features(fs, ft, ratio=ratio, mutual=mutual)
    assert ours.dtype == np.int64
    assert np.array_equal(ours, naive_match_features(fs, ft, ratio, mutual))


def test_match_features_finds_a_permutation():
    rng = np.random.default_rng(7)
    ft = rng.random((100, 33))
    perm = rng.permutation(100)
    fs = ft[perm] + rng.normal(0, 1e-4, (100, 33))
    corr = match_features(fs, ft)
    assert np.array_equal(corr[:, 1], perm)


def test_inputs_not_modified():
    pts, normals = _bumpy_cloud(8)
    normals = normals * 2.0
    copies = pts.copy(), normals.copy()
    fpfh(pts, normals, radius=0.4)
    assert np.array_equal(pts, copies[0]) and np.array_equal(normals, copies[1])


def test_bad_input():
    pts, normals = _bumpy_cloud(9, 10)
    with pytest.raises(ValueError, match="radius"):
        fpfh(pts, normals, radius=0)
    with pytest.raises(ValueError, match="normals"):
        fpfh(pts, normals[:5], radius=1)
    with pytest.raises(ValueError, match="zero vector"):
        fpfh(pts, np.zeros_like(pts), radius=1)
    with pytest.raises(ValueError, match="NaN"):
        fpfh(np.r_[pts, [[np.nan] * 3]], np.r_[normals, [[0, 0, 1]]], radius=1)
    with pytest.raises(ValueError, match="max_nn"):
        fpfh(pts, normals, radius=1, max_nn=0)
    with pytest.raises(ValueError, match="columns"):
        match_features(np.zeros((3, 33)), np.zeros((3, 32)))
    with pytest.raises(ValueError, match="ratio"):
        match_features(np.zeros((3, 33)), np.zeros((3, 33)), ratio=1.5)
    with pytest.raises(ValueError, match="2 target"):
        match_features(np.zeros((3, 33)), np.zeros((1, 33)), ratio=0.8)
    with pytest.raises(TypeError, match="mutual"):
        match_features(np.zeros((3, 33)), np.zeros((3, 33)), mutual=1)
    with pytest.raises(ValueError, match="f_source"):
        match_features(np.zeros(33), np.zeros((3, 33)))
    assert _as_normals(normals, 10).shape == (10, 3)
