"""Nearest neighbours: the one wrapper around ``scipy.spatial.cKDTree``.

Every neighbour query of the registration code goes through
:class:`NeighborIndex`, so the tree options (``workers=-1``: all cores) live
in one place. A k-d tree query returns the same neighbours whatever the number
of workers, so results never depend on the thread count. Ties between equally
distant points are broken by the tree, consistently between calls.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_int, as_points, as_scalar

__all__ = ["NeighborIndex", "nearest_neighbors"]


class NeighborIndex:
    """A k-d tree over ``points`` answering k-nearest and radius queries.

    Parameters
    ----------
    points : (n, d) array_like of float
        Finite coordinates (copied).

    References
    ----------
    Bentley, J. L. "Multidimensional binary search trees used for associative
    searching", *Commun. ACM* 18(9) (1975) 509-517, DOI 10.1145/361002.361007.
    """

    __slots__ = ("points", "_tree")

    def __init__(self, points):
        from scipy.spatial import cKDTree

        self.points = as_points(points, name="points").copy()
        self.points.setflags(write=False)
        self._tree = cKDTree(self.points)

    @property
    def n(self) -> int:
        return self.points.shape[0]

    def query(self, queries, *, k: int = 1, max_distance: float | None = None):
        """The ``k`` nearest indexed points of every query point.

        Parameters
        ----------
        queries : (m, d) array_like of float
        k : int
            Number of neighbours, ``1 <= k``.
        max_distance : float, optional
            Ignore points farther than this (their distance is ``inf`` and
            their index ``n``, the number of indexed points).

        Returns
        -------
        distances : (m,) or (m, k) float64
            Sorted ascending; ``(m,)`` when ``k == 1``.
        indices : (m,) or (m, k) int64
        """
        q = as_points(queries, name="queries", dim=self.points.shape[1])
        k = as_int(k, name="k", low=1)
        bound = np.inf if max_distance is None else as_scalar(
            max_distance, name="max_distance", positive=True)
        return self._query(q, k, bound)

    def _query(self, q: np.ndarray, k: int, bound: float):
        """:meth:`query` on validated arrays (the hot path of ICP)."""
        dist, idx = self._tree.query(q, k=k, distance_upper_bound=bound, workers=-1)
        return np.asarray(dist, dtype=np.float64), np.asarray(idx, dtype=np.int64)

    def query_radius_knn(self, queries, *, radius: float, max_nn: int):
        """At most ``max_nn`` nearest neighbours within ``radius`` (a hybrid search).

        Returns
        -------
        distances : (m, max_nn) float64
            ``inf`` in unused slots.
        indices : (m, max_nn) int64
            ``n`` (one past the last point) in unused slots.
        """
        q = as_points(queries, name="queries", dim=self.points.shape[1])
        radius = as_scalar(radius, name="radius", positive=True)
        max_nn = as_int(max_nn, name="max_nn", low=1)
        dist, idx = self._query(q, max_nn, radius)
        if max_nn == 1:
            dist, idx = dist[:, None], idx[:, None]
        return dist, idx


def nearest_neighbors(points, queries, *, k: int = 1, max_distance: float | None = None):
    """The ``k`` nearest ``points`` of each query (builds a :class:`NeighborIndex`).

    Parameters
    ----------
    points : (n, d) array_like of float
    queries : (m, d) array_like of float
    k : int
    max_distance : float, optional

    Returns
    -------
    distances, indices
        As :meth:`NeighborIndex.query`.
    """
    return NeighborIndex(points).query(queries, k=k, max_distance=max_distance)
