"""Interpolation of scattered samples: Shepard's inverse-distance weighting.

With samples ``x_s`` holding values ``f_s``, a query ``q`` gets

    f(q) = sum_s w_s f_s / sum_s w_s,      w_s = 1 / |q - x_s| ** power

over all samples, or over its ``k`` nearest ones. At a sample the weight is
infinite and the result is that sample's value exactly. The result is a
weighted mean, so it stays between the smallest and largest value; with
``power <= d`` far samples dominate, so the usual choice is ``power = 2``
with a local ``k``.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import parallel_kernel, prange
from volvis_ref._validate import as_array, as_points, describe
from volvis_ref.interpolate._domain import as_optional_k, as_power

__all__ = ["idw"]


@parallel_kernel
def _idw_all_kernel(samples, values, queries, half_power):
    """IDW over all samples: ``samples`` (m, d), ``values`` (m,), ``queries`` (n, d) -> (n,)."""
    n = queries.shape[0]
    m, d = samples.shape
    out = np.empty(n)
    for p in prange(n):
        num = 0.0
        den = 0.0
        exact = -1
        for s in range(m):
            d2 = 0.0
            for a in range(d):
                diff = queries[p, a] - samples[s, a]
                d2 += diff * diff
            if d2 == 0.0:
                exact = s
                break
            w = d2 ** (-half_power)
            num += w * values[s]
            den += w
        out[p] = values[exact] if exact >= 0 else num / den
    return out


@parallel_kernel
def _idw_neighbours_kernel(values, dist, index, power):
    """IDW over given neighbours: ``dist``/``index`` (n, k) from a k-d tree query -> (n,)."""
    n, k = dist.shape
    out = np.empty(n)
    for p in prange(n):
        num = 0.0
        den = 0.0
        exact = -1
        for e in range(k):
            r = dist[p, e]
            if r == 0.0:
                exact = index[p, e]
                break
            w = r ** (-power)
            num += w * values[index[p, e]]
            den += w
        out[p] = values[exact] if exact >= 0 else num / den
    return out


def idw(values, points, *, samples, power=2.0, k=None):
    """Shepard's inverse-distance-weighted interpolation of scattered samples.

    Parameters
    ----------
    values : (m,) array_like of float
        Value at each sample. NaN allowed (see Notes).
    points : (n, d) array_like of float
        Query positions (for ``d == 1`` also ``(n,)``). Must be finite.
    samples : (m, d) array_like of float or ScatteredPoints, keyword-only
        Sample positions, finite.
    power : float, keyword-only
        Exponent of the inverse distance, positive. Default 2.
    k : int, optional, keyword-only
        Use only the ``k`` nearest samples of each query (found with
        ``scipy.spatial.cKDTree``); ``None`` (default) uses all samples,
        ``O(n m)``. ``k >= m`` is the same as all samples.

    Returns
    -------
    (n,) float64
        ``sum(w_s values_s) / sum(w_s)`` with ``w_s = |q - x_s| ** -power``;
        at a query that coincides with a sample, that sample's value exactly
        (one of them if several samples coincide).

    Raises
    ------
    ValueError, TypeError
        Mismatched lengths or widths, non-finite points or samples, bad
        ``power`` or ``k``; the message names the parameter.

    Notes
    -----
    A NaN value propagates to every query that uses its sample (every
    query, without ``k``), except queries that coincide with another sample.

    References
    ----------
    .. [1] D. Shepard, "A two-dimensional interpolation function for
       irregularly-spaced data", Proc. 23rd ACM National Conference, 1968,
       pp. 517-524. :doi:`10.1145/800186.810616`

    See Also
    --------
    barycentric, volvis_ref.grids.ScatteredPoints

    Examples
    --------
    >>> idw([0.0, 1.0], [[0.0], [0.25], [1.0]], samples=[[0.0], [1.0]])
    array([0. , 0.1, 1. ])
    """
    from volvis_ref.grids import ScatteredPoints

    if isinstance(samples, ScatteredPoints):
        samples = samples.points
    src = as_array(samples, name="samples", ndim=(1, 2), dtype=np.float64)
    if src.ndim == 1:
        src = src.reshape(-1, 1)
    d = src.shape[1]
    vals = as_array(values, name="values", ndim=1, dtype=None, allow_nan=True)
    if vals.shape[0] != src.shape[0]:
        raise ValueError(f"values must hold one value per sample ({src.shape[0]}), "
                         f"got {describe(vals)}")
    pts = as_points(points, name="points", dim=d)
    p = as_power(power)
    kk = as_optional_k(k, src.shape[0])
    if kk is None or kk == src.shape[0]:
        return _idw_all_kernel(src, vals, pts, 0.5 * p)
    from scipy.spatial import cKDTree

    dist, index = cKDTree(src).query(pts, k=kk)
    dist = np.ascontiguousarray(np.reshape(dist, (pts.shape[0], kk)), dtype=np.float64)
    index = np.ascontiguousarray(np.reshape(index, (pts.shape[0], kk)), dtype=np.int64)
    return _idw_neighbours_kernel(vals, dist, index, p)
