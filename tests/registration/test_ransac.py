import math

import numba
import numpy as np
import pytest

from tests.naive.registration import naive_score_triplet
from tests.registration.cases import OBJECT_SIZE, random_transform, scan_pair
from volvis_ref.reconstruct import estimate_normals
from volvis_ref.registration import (
    apply_transform,
    fpfh,
    match_features,
    ransac,
    ransac_trials,
    success_probability,
    transform_error,
    voxel_downsample,
)
from volvis_ref.registration._ransac_kernels import _score_triplets


def _problem(seed, *, n=400, outlier_fraction=0.5, noise=0.002):
    """Correspondences of which ``outlier_fraction`` point to random target rows."""
    rng = np.random.default_rng(seed)
    src = rng.uniform(-1, 1, (n, 3)) * [1.6, 1.0, 0.7]
    truth = random_transform(rng)
    dst = apply_transform(truth, src) + rng.normal(0, noise, src.shape)
    corr = np.c_[np.arange(n), np.arange(n)]
    bad = rng.permutation(n)[:int(outlier_fraction * n)]
    corr[bad, 1] = (bad + rng.integers(1, n, bad.size)) % n
    return src, dst, corr, truth


def test_succeeds_in_19_of_20_trials_at_half_outliers():
    wins = 0
    for seed in range(20):
        src, dst, corr, truth = _problem(seed)
        res = ransac(src, dst, corr, threshold=0.01, rng=seed, refine=False)
        angle, dist = transform_error(res.transform, truth)
        wins += angle < 1.0 and dist < 0.01 * 3.5
    assert wins >= 19


def test_iteration_count_follows_the_inlier_ratio():
    src, dst, corr, truth = _problem(1)
    res = ransac(src, dst, corr, threshold=0.01, rng=0, refine=False, confidence=0.99)
    p = res.fitness
    assert res.iterations <= ransac_trials(p * 0.9, 0.99) + 1
    assert res.fitness == pytest.approx(0.5, abs=0.01)
    # all inliers found, no outlier among them
    assert set(res.inliers.tolist()) == set(np.flatnonzero(corr[:, 0] == corr[:, 1]).tolist())


def test_ransac_trials_formula():
    assert ransac_trials(0.5, 0.999) == math.ceil(math.log(0.001) / math.log(1 - 0.125))
    assert ransac_trials(1.0, 0.99) == 1
    assert ransac_trials(0.0, 0.99) == math.inf
    assert ransac_trials(0.1, 0.99) == math.ceil(math.log(0.01) / math.log(0.999))
    np.testing.assert_allclose(success_probability(0.5, [0, 1, 52]),
                               [0, 0.125, 1 - 0.875 ** 52])
    assert success_probability(0.5, ransac_trials(0.5, 0.999)) >= 0.999


def test_reproducible_for_a_seed_and_independent_of_threads():
    src, dst, corr, _ = _problem(2, outlier_fraction=0.8)
    before = numba.get_num_threads()
    results = []
    try:
        for threads in (1, 2, 1):
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
            results.append(ransac(src, dst, corr, threshold=0.01, rng=7, refine=False))
    finally:
        numba.set_num_threads(before)
    for r in results[1:]:
        assert np.array_equal(r.transform, results[0].transform)
        assert np.array_equal(r.inliers, results[0].inliers)
        assert r.iterations == results[0].iterations
    other = ransac(src, dst, corr, threshold=0.01, rng=8, refine=False)
    assert other.iterations != results[0].iterations or not np.array_equal(
        other.hypothesis, results[0].hypothesis)


def test_scoring_kernel_matches_naive():
    src, dst, corr, _ = _problem(3, n=60)
    cs, ct = src[corr[:, 0]], dst[corr[:, 1]]
    rng = np.random.default_rng(3)
    trip = rng.integers(0, 60, (300, 3))
    trip[:5, 1] = trip[:5, 0]  # repeated rows
    counts, sse, transforms = _score_triplets(cs, ct, trip, 0.05, 0.9)
    for t in range(300):
        count, tr = naive_score_triplet(cs, ct, trip[t], 0.05, 0.9)
        assert counts[t] == count
        if count >= 0:
            np.testing.assert_allclose(transforms[t], tr, atol=1e-8)
    assert np.all(counts[:5] == -1)
    assert (counts > 0).sum() > 5


def test_global_registration_of_two_scans():
    a, b, truth = scan_pair(points=6000, noise=0.002, rng=5)
    voxel = 0.05
    a, b = voxel_downsample(a, voxel), voxel_downsample(b, voxel)
    na, nb = estimate_normals(a, k=20), estimate_normals(b, k=20)
    na[np.sum(na * a, axis=1) > 0] *= -1  # towards the scanner at the origin
    nb[np.sum(nb * b, axis=1) > 0] *= -1
    corr = match_features(fpfh(a, na, radius=5 * voxel), fpfh(b, nb, radius=5 * voxel))
    res = ransac(a, b, corr, threshold=1.5 * voxel, rng=0, target_normals=nb)
    angle, dist = transform_error(res.transform, truth)
    assert angle < 1.0 and dist < 0.01 * OBJECT_SIZE
    assert res.icp is not None and res.icp.fitness > 0.3


def test_inputs_not_modified():
    src, dst, corr, _ = _problem(4, n=50)
    copies = src.copy(), dst.copy(), corr.copy()
    ransac(src, dst, corr, threshold=0.01, rng=0)
    for a, c in zip((src, dst, corr), copies):
        assert np.array_equal(a, c)


def test_bad_input():
    src, dst, corr, _ = _problem(5, n=20)
    with pytest.raises(ValueError, match="correspondences"):
        ransac(src, dst, corr[:2], threshold=0.1)
    with pytest.raises(ValueError, match="correspondences"):
        ransac(src, dst, corr[:, :1], threshold=0.1)
    with pytest.raises(ValueError, match="correspondences"):
        ransac(src, dst, corr + 100, threshold=0.1)
    with pytest.raises(TypeError, match="integer"):
        ransac(src, dst, corr + 0.5, threshold=0.1)
    with pytest.raises(ValueError, match="threshold"):
        ransac(src, dst, corr, threshold=0)
    with pytest.raises(ValueError, match="confidence"):
        ransac(src, dst, corr, threshold=0.1, confidence=1.0)
    with pytest.raises(ValueError, match="NaN"):
        ransac(np.r_[src, [[np.nan] * 3]], dst, corr, threshold=0.1)
    with pytest.raises(ValueError, match="at least 3"):
        ransac(src[:2], dst, [[0, 0], [1, 1], [0, 1]], threshold=0.1)
    with pytest.raises(TypeError, match="rng"):
        ransac(src, dst, corr, threshold=0.1, rng="seed")
    collinear = np.c_[np.arange(20.0), np.zeros(20), np.zeros(20)]
    with pytest.raises(ValueError, match="no triplet"):
        ransac(collinear, collinear, corr, threshold=0.1, max_iterations=100, refine=False)
