"""Feature points: where the surface is unusual, at several scales.

A global registration pairs points by their descriptors; trying every pair of
two clouds of ``n`` points costs ``O(n^2)``. Describing and matching only a
few hundred *feature points* (points whose shape is rare on the object)
cuts the candidate pairs to ``m << n^2`` and raises the fraction of correct
ones, since a flat, common-looking spot matches many others equally well.

The detector follows Gelfand et al. (2005): each point gets an *integral
volume* descriptor at several radii, the points whose value is far from the
mean of its distribution are rare, a point is a feature when it is rare at two
consecutive radii (persistence), and non-maximum suppression spreads the
features out.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_array, as_int, as_points, as_scalar
from volvis_ref.registration._keypoint_kernels import _ball_moments, _suppress
from volvis_ref.registration.neighbors import NeighborIndex

__all__ = ["integral_volume", "feature_points", "repeatability"]


def _as_radii(radii) -> np.ndarray:
    r = np.atleast_1d(as_array(radii, name="radii", ndim=(0, 1))).astype(np.float64)
    if np.any(r <= 0):
        raise ValueError(f"radii must be positive, got {r.tolist()}")
    if np.any(np.diff(r) <= 0):
        raise ValueError(f"radii must be strictly increasing, got {r.tolist()}")
    return r


def _as_optional_normals(normals, n: int):
    if normals is None:
        return None
    nrm = as_points(normals, name="normals", dim=3)
    if nrm.shape[0] != n:
        raise ValueError(f"normals must have one row per point ({n}), got {nrm.shape[0]}")
    if np.any(np.linalg.norm(nrm, axis=1) < 1e-12):
        raise ValueError("normals contains a zero vector (row "
                         f"{int(np.argmin(np.linalg.norm(nrm, axis=1)))})")
    return nrm


def _moments(pts: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """``(n, k, N_MOMENTS)`` neighbourhood moments of every point at every radius (see the
    kernel)."""
    from volvis_ref.registration._nn_kernels import _bounds, _build_grid

    lo, hi, _ = _bounds(pts)
    reach = 2  # cells of half the largest radius: about half the points scanned of cells of one
    h = float(radii[-1]) * (1.0 + 1e-9) / reach
    # at most 16 cells per point, as the other grids of the package
    while float(np.prod(np.floor((hi - lo) / h) + 1.0)) > max(16 * pts.shape[0], 1 << 15):
        h *= 1.25
    dims = np.floor((hi - lo) / h).astype(np.int64) + 1
    start, order, sorted_points = _build_grid(pts, lo, 1.0 / h, dims)
    return _ball_moments(pts, radii * radii, sorted_points, order, start, lo, h, reach, dims)


def _fractions(pts: np.ndarray, radii: np.ndarray, normals, min_neighbors: int) -> np.ndarray:
    """The integral-volume fraction of every point at every radius (validated inputs)."""
    moments = _moments(pts, radii)
    count = moments[..., 0]
    safe = np.maximum(count, 1.0)[..., None]
    mean = moments[..., 1:4] / safe
    second = moments[..., 4:10] / safe
    cov = np.empty(moments.shape[:2] + (3, 3))
    for a, (u, v) in enumerate(((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
        cov[..., u, v] = cov[..., v, u] = second[..., a] - mean[..., u] * mean[..., v]
    normal = np.linalg.eigh(cov)[1][..., 0]  # eigenvector of the smallest eigenvalue
    if normals is not None:
        side = np.sign(np.sum(normal * normals[:, None, :], axis=-1))
        normal *= np.where(side == 0, 1.0, side)[..., None]
    # least-squares slope of the height z = o . n against s = |o|^2
    s_mean = moments[..., 13] / safe[..., 0]
    cov_zs = np.sum(normal * (moments[..., 10:13] / safe - mean * s_mean[..., None]), axis=-1)
    var_s = moments[..., 14] / safe[..., 0] - s_mean ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = cov_zs / var_s
    if normals is None:
        slope = -np.abs(slope)
    frac = 0.5 + 0.375 * slope * radii
    frac[(count < min_neighbors) | ~(var_s > 0)] = np.nan
    return frac


def integral_volume(points, normals=None, *, radii, min_neighbors: int = 6) -> np.ndarray:
    """The fraction of a ball centred on each point that lies inside the surface.

    For a point ``p`` of a surface bounding a solid ``D`` and a radius ``r``,
    the integral volume is ``V_r(p) = vol(B(p, r) ∩ D)``; this returns
    ``V_r(p) / (4/3 pi r^3)``: 1/2 on a plane, less on a convex bump, more
    in a hollow.

    Parameters
    ----------
    points : (n, 3) array_like of float
        Finite (NaN and infinity are rejected).
    normals : (n, 3) array_like of float, optional
        Outward normals (their sign only is used; any length but zero).
        Without them the side of the solid is unknown and the slope is taken
        as ``-|b|`` (see Notes): hollows then look like bumps (the value is
        at most 1/2).
    radii : sequence of float
        Positive, strictly increasing, in the units of ``points``.
    min_neighbors : int
        A point with fewer points within a radius (itself included), or whose
        neighbours are all at the same distance, gets NaN at that radius; >= 3.

    Returns
    -------
    (n, k) float64
        Column ``k`` for ``radii[k]``.

    Notes
    -----
    The estimator. For a smooth surface,
    ``V_r = 2 pi r^3 / 3 - pi H r^4 / 4 + O(r^5)``, ``H`` the mean curvature
    (Pottmann et al. 2007), so the fraction is ``1/2 - 3 H r / 16``. ``H`` is
    read from the points ``q`` within ``r`` of
    ``p``: with ``n`` the outward normal of the plane fitted to them (the
    eigenvector of the smallest eigenvalue of their covariance, turned to the
    side of the given ``normals``), their height ``z = (q - p) . n`` is, to
    second order, ``z = z_0 - (H / 2) s`` with ``s = |q - p|^2`` (on average
    over the directions around ``p``). The least-squares slope ``b`` of ``z``
    against ``s`` gives ``H = -2 b`` and::

        V_r(p) / (4/3 pi r^3) = 1/2 + 3 b r / 8.

    On a sphere of radius ``R`` the relation ``z = -s / (2 R)`` is exact, so
    the estimate is the exact lens volume ``pi r^2 (8 R r - 3 r^2) / (12 R)``
    whenever the fitted plane is the tangent plane (a random sampling tilts
    it a little, a relative error of a few 1e-4 on average); on a plane it
    is exactly 1/2. The intercept ``z_0`` absorbs the noise of ``p`` itself
    and the slope averages the noise of all the neighbours. Sharp features are
    smoothed but keep their order: at a cube's corner (height linear in
    ``sqrt(s)``) the estimate is
    ``1/2 - 6 / (5 pi sqrt(3)) = 0.280`` (the truth is 1/8), on an edge
    ``1/2 - 3 sqrt(2) / (10 pi) = 0.365`` (the truth is 1/4), for any ``r``.

    References
    ----------
    Gelfand, N., Mitra, N. J., Guibas, L. J., Pottmann, H. "Robust global
    registration", *Symposium on Geometry Processing* 2005, 197-206,
    DOI 10.2312/SGP/SGP05/197-206.
    Pottmann, H., Wallner, J., Yang, Y.-L., Lai, Y.-K., Hu, S.-M.
    "Principal curvatures from the integral invariant viewpoint", *Computer
    Aided Geometric Design* 24(8-9) (2007) 428-442, DOI 10.1016/j.cagd.2007.07.004.
    """
    pts = as_points(points, name="points", dim=3)
    nrm = _as_optional_normals(normals, pts.shape[0])
    r = _as_radii(radii)
    min_neighbors = as_int(min_neighbors, name="min_neighbors", low=3)
    return _fractions(pts, r, nrm, min_neighbors)


def feature_points(points, normals=None, *, radii, rarity: float = 1.0,
                   min_distance: float | None = None, max_features: int | None = None,
                   min_neighbors: int = 6) -> np.ndarray:
    """Indices of the points whose integral volume is rare at consecutive radii.

    1. :func:`integral_volume` at every radius ``r_k``.
    2. At each radius the values are standardised over the points that have
       one, ``z_k = (V_k - mean_k) / std_k``; a point is *rare* at ``r_k``
       when ``|z_k| > rarity`` (the tails of the histogram of ``V_k``).
    3. *Persistence*: a point is a candidate when it is rare at two
       consecutive radii ``r_k, r_{k+1}``; its score is the largest
       ``min(|z_k|, |z_{k+1}|)`` over such pairs. With a single radius, rare
       points are candidates with score ``|z_0|``.
    4. *Non-maximum suppression*: candidates are taken by decreasing score
       (ties by index) and kept unless a kept one is closer than
       ``min_distance``.

    Every step uses distances only, so the features of a rigidly moved copy
    of the cloud are the same indices (up to rounding of values that tie).

    Parameters
    ----------
    points : (n, 3) array_like of float
    normals : (n, 3) array_like of float, optional
        Outward normals; see :func:`integral_volume`.
    radii : sequence of float
        Positive, strictly increasing: for instance 2 to 8 times the point
        spacing, each about 1.4 times the previous one.
    rarity : float
        Threshold on ``|z|`` in standard deviations, > 0.
    min_distance : float, optional
        Smallest distance between two features, > 0; default ``radii[-1]``.
    max_features : int, optional
        Keep at most this many (the best), >= 1.
    min_neighbors : int
        See :func:`integral_volume`.

    Returns
    -------
    (f,) int64
        Point indices, best first.

    References
    ----------
    Gelfand, N., Mitra, N. J., Guibas, L. J., Pottmann, H. (2005),
    DOI 10.2312/SGP/SGP05/197-206 (integral volumes, rarity, persistence).
    Huang, Q.-X., Flöry, S., Gelfand, N., Hofer, M., Pottmann, H.
    "Reassembling fractured objects by geometric matching", *ACM Trans.
    Graph.* 25(3) (2006) 569-578, DOI 10.1145/1141911.1141925 (multi-scale
    surface features).
    """
    pts = as_points(points, name="points", dim=3)
    nrm = _as_optional_normals(normals, pts.shape[0])
    r = _as_radii(radii)
    rarity = as_scalar(rarity, name="rarity", positive=True)
    min_distance = float(r[-1]) if min_distance is None else as_scalar(
        min_distance, name="min_distance", positive=True)
    max_features = pts.shape[0] if max_features is None else as_int(
        max_features, name="max_features", low=1)
    min_neighbors = as_int(min_neighbors, name="min_neighbors", low=3)
    values = _fractions(pts, r, nrm, min_neighbors)
    score = _persistent_rarity(values, rarity)
    candidates = np.flatnonzero(score > 0)
    candidates = candidates[np.argsort(-score[candidates], kind="stable")]
    return _suppress(pts, candidates.astype(np.int64), min_distance * min_distance, max_features)


def _persistent_rarity(values: np.ndarray, rarity: float) -> np.ndarray:
    """``(n,)`` score: > 0 for the candidates of :func:`feature_points`, 0 elsewhere."""
    z = np.zeros_like(values)
    for k in range(values.shape[1]):
        v = values[:, k]
        ok = np.isfinite(v)
        if ok.sum() < 2:
            continue
        sd = v[ok].std()
        if sd > 0:
            z[ok, k] = np.abs(v[ok] - v[ok].mean()) / sd
    rare = np.where(z > rarity, z, 0.0)
    if values.shape[1] == 1:
        return rare[:, 0]
    return np.max(np.minimum(rare[:, :-1], rare[:, 1:]), axis=1)


def repeatability(keypoints_a, keypoints_b, *, epsilon: float, transform=None) -> float:
    """The fraction of the features of A that have a feature of B within ``epsilon``.

    Parameters
    ----------
    keypoints_a : (f, 3) array_like of float
        Feature positions found in cloud A.
    keypoints_b : (g, 3) array_like of float
        Feature positions found in cloud B.
    epsilon : float
        Distance, > 0.
    transform : (4, 4) array_like, optional
        The true rigid motion of A into B's frame (default the identity).

    Returns
    -------
    float
        In [0, 1]; 0 when B has no feature.
    """
    from volvis_ref.registration.rigid import apply_transform

    a = as_points(keypoints_a, name="keypoints_a", dim=3)
    b = as_points(keypoints_b, name="keypoints_b", dim=3, min_points=0)
    epsilon = as_scalar(epsilon, name="epsilon", positive=True)
    if transform is not None:
        a = apply_transform(transform, a)
    if b.shape[0] == 0:
        return 0.0
    dist, _ = NeighborIndex(b)._query(a, 1, np.inf)
    return float(np.mean(dist <= epsilon))

