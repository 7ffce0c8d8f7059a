"""RANSAC: a rigid transform from correspondences of which many are wrong."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from volvis_ref._validate import as_array, as_int, as_points, as_rng, as_scalar, describe
from volvis_ref.registration._ransac_kernels import _score_triplets
from volvis_ref.registration.icp import IcpResult, _icp, _unit_normals
from volvis_ref.registration.rigid import _COLLINEAR_RTOL, _kabsch

__all__ = ["RansacResult", "ransac", "ransac_trials", "success_probability"]

#: Hypotheses drawn and scored per batch. Fixed, so the random numbers drawn
#: (and therefore the result) never depend on the number of threads.
BATCH = 512


def ransac_trials(inlier_ratio: float, confidence: float, *, sample_size: int = 3) -> float:
    """Trials needed to draw one all-inlier sample with probability ``confidence``.

    ``N = log(1 - confidence) / log(1 - p^s)`` rounded up, with ``p`` the
    inlier ratio and ``s`` the sample size (3 for a rigid transform): after
    ``N`` trials the probability that every sample held an outlier,
    ``(1 - p^s)^N``, is at most ``1 - confidence``.

    Returns
    -------
    float
        A whole number, ``inf`` when ``p = 0``, 1 when ``p = 1``.

    References
    ----------
    Fischler, M. A., Bolles, R. C. "Random sample consensus", *Commun. ACM*
    24(6) (1981) 381-395, DOI 10.1145/358669.358692.
    """
    p = as_scalar(inlier_ratio, name="inlier_ratio", low=0.0, high=1.0)
    confidence = as_scalar(confidence, name="confidence", low=0.0, high=1.0)
    sample_size = as_int(sample_size, name="sample_size", low=1)
    if confidence >= 1.0:
        raise ValueError("confidence must be < 1")
    good = p ** sample_size
    if good <= 0.0:
        return math.inf
    if good >= 1.0 or confidence <= 0.0:
        return 1.0
    return float(max(1, math.ceil(math.log1p(-confidence) / math.log1p(-good))))


def success_probability(inlier_ratio, trials, *, sample_size: int = 3) -> np.ndarray:
    """``1 - (1 - p^s)^N``: the chance that one of ``N`` random samples is all inliers.

    Broadcasts ``inlier_ratio`` against ``trials``.
    """
    p = np.asarray(inlier_ratio, dtype=np.float64)
    n = np.asarray(trials, dtype=np.float64)
    return 1.0 - (1.0 - p ** sample_size) ** n


@dataclass(frozen=True)
class RansacResult:
    """What :func:`ransac` found.

    Attributes
    ----------
    transform : (4, 4) float64
        Maps the source into the target's frame (after refinement when asked).
    inliers : (k,) int64
        Rows of ``correspondences`` within ``threshold`` at ``transform``.
    fitness : float
        ``k / len(correspondences)``.
    iterations : int
        Hypotheses drawn before the stopping rule (or ``max_iterations``) ended
        the search.
    hypothesis : (4, 4) float64
        The best three-point hypothesis, before any refit.
    icp : IcpResult or None
        The refinement, when ``refine`` is true.
    """

    transform: np.ndarray
    inliers: np.ndarray
    fitness: float
    iterations: int
    hypothesis: np.ndarray
    icp: IcpResult | None


def _residuals(transform, src, dst):
    return np.linalg.norm(src @ transform[:3, :3].T + transform[:3, 3] - dst, axis=1)


def _refit(transform, src, dst, threshold, rounds: int = 3):
    """Least-squares refits on the inliers, while they are well spread."""
    for _ in range(rounds):
        inl = np.flatnonzero(_residuals(transform, src, dst) < threshold)
        if inl.size < 3:
            break
        centred = src[inl] - src[inl].mean(axis=0)
        s = np.linalg.svd(centred, compute_uv=False)
        if s[0] == 0.0 or s[1] <= _COLLINEAR_RTOL * s[0]:
            break
        transform = _kabsch(src[inl], dst[inl], np.ones(inl.size))
    return transform


def ransac(source, target, correspondences, *, threshold: float, confidence: float = 0.999,
           max_iterations: int = 100_000, rng=None, refine: bool = True,
           similarity: float = 0.9, target_normals=None) -> RansacResult:
    """Robustly estimate the rigid transform of ``source`` onto ``target`` from correspondences.

    Repeatedly draws three correspondences at random, rejects the triplet
    unless its source and target triangles have similar edge lengths (a rigid
    motion keeps them; the check is cheap and removes most bad triplets before
    any fit), fits a rigid transform to the three pairs and counts the
    correspondences it maps within ``threshold`` (the inliers). The best
    hypothesis (most inliers, then least squared error) gives the inlier
    ratio ``p``, and the search stops after
    ``N = log(1 - confidence) / log(1 - p^3)`` draws (updated whenever ``p``
    improves; :func:`ransac_trials`) or ``max_iterations``.

    The best hypothesis is then refitted by least squares on its inliers and,
    with ``refine``, polished by point-to-plane ICP of the whole clouds
    (pairs up to ``threshold`` apart).

    Reproducibility: the random triplets are drawn in one thread, in batches
    of a fixed size, in a fixed order; only their (deterministic) scoring
    runs in parallel and the batch is scanned in draw order. So a given
    ``rng`` seed gives the same result whatever the number of numba threads.

    Parameters
    ----------
    source : (n, 3) array_like of float
    target : (m, 3) array_like of float
    correspondences : (k, 2) array_like of int
        Rows ``(source index, target index)``, ``k >= 3``, e.g. from
        :func:`match_features`.
    threshold : float
        Inlier distance, > 0 (typically 1.5 to 3 times the point spacing).
    confidence : float
        In (0, 1).
    max_iterations : int
        Upper bound on the hypotheses drawn, >= 1.
    rng : numpy.random.Generator or int or None
        Seed it for reproducible results.
    refine : bool
        Finish with ICP (point-to-plane).
    similarity : float
        Edge-length similarity of the pre-check, in [0, 1] (0 disables it).
    target_normals : (m, 3) array_like of float, optional
        For the refinement; estimated when not given.

    Returns
    -------
    RansacResult

    Raises
    ------
    ValueError
        Bad shapes, NaN, indices out of range, fewer than 3 correspondences,
        or no triplet passing the checks (all hypotheses degenerate).

    References
    ----------
    Fischler, M. A., Bolles, R. C. (1981), DOI 10.1145/358669.358692.
    Rusu, R. B., Blodow, N., Beetz, M. (2009), DOI 10.1109/ROBOT.2009.5152473
    (correspondence rejection by edge lengths, as in sample consensus
    initial alignment).
    """
    src = as_points(source, name="source", dim=3, min_points=3)
    dst = as_points(target, name="target", dim=3, min_points=3)
    corr = _as_correspondences(correspondences, src.shape[0], dst.shape[0])
    threshold = as_scalar(threshold, name="threshold", positive=True)
    confidence = as_scalar(confidence, name="confidence", low=0.0, high=1.0)
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    max_iterations = as_int(max_iterations, name="max_iterations", low=1)
    similarity = as_scalar(similarity, name="similarity", low=0.0, high=1.0)
    if not isinstance(refine, (bool, np.bool_)):
        raise TypeError(f"refine must be True or False, got {describe(refine)}")
    gen = as_rng(rng, name="rng")
    normals = None
    if refine and target_normals is not None:
        normals = _unit_normals(target_normals, dst.shape[0])

    cs = np.ascontiguousarray(src[corr[:, 0]])
    ct = np.ascontiguousarray(dst[corr[:, 1]])
    k = corr.shape[0]
    best_count, best_sse, best = -1, math.inf, None
    needed = math.inf
    drawn = 0
    while drawn < min(needed, max_iterations):
        triplets = gen.integers(0, k, size=(BATCH, 3), dtype=np.int64)
        counts, sse, transforms = _score_triplets(cs, ct, triplets, threshold, similarity)
        last = drawn
        # Only draws that can beat the running best matter; scan them in draw order.
        for b in np.flatnonzero(counts >= max(best_count, 0)):
            index = drawn + int(b) + 1
            if index > min(needed, max_iterations):
                break
            if counts[b] > best_count or (counts[b] == best_count and sse[b] < best_sse):
                best_count, best_sse, best = int(counts[b]), float(sse[b]), transforms[b].copy()
                last = index
                if best_count > 0:
                    needed = min(needed, ransac_trials(best_count / k, confidence))
        drawn = int(min(drawn + BATCH, max(min(needed, max_iterations), last)))
    if best is None:
        raise ValueError("no triplet of correspondences passed the checks (repeated, "
                         "collinear or edge lengths that differ); check the correspondences "
                         "or lower similarity")
    hypothesis = best
    transform = _refit(best, cs, ct, threshold)
    result_icp = None
    if refine:
        if normals is None:
            from volvis_ref.reconstruct.normals import estimate_normals

            normals = estimate_normals(dst, k=16)
        result_icp = _icp(src, dst, normals, "point_to_plane", transform, 30, 1e-6,
                          threshold, None)
        transform = result_icp.transform
    inliers = np.flatnonzero(_residuals(transform, cs, ct) < threshold).astype(np.int64)
    return RansacResult(transform=transform, inliers=inliers, fitness=inliers.size / k,
                        iterations=int(drawn), hypothesis=hypothesis, icp=result_icp)


def _as_correspondences(value, n_source: int, n_target: int) -> np.ndarray:
    arr = as_array(value, name="correspondences", ndim=2, dtype=None)
    if arr.shape[1] != 2:
        raise ValueError(f"correspondences must have shape (k, 2), got {describe(arr)}")
    if arr.shape[0] < 3:
        raise ValueError(f"correspondences must hold at least 3 rows, got {arr.shape[0]}")
    if not np.all(arr == np.round(arr)):
        raise TypeError("correspondences must hold integer indices")
    corr = arr.astype(np.int64)
    if corr.min() < 0 or corr[:, 0].max() >= n_source or corr[:, 1].max() >= n_target:
        raise ValueError(f"correspondences must index source rows in [0, {n_source}) and "
                         f"target rows in [0, {n_target})")
    return np.ascontiguousarray(corr)
