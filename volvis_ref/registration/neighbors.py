"""Nearest neighbours: the one wrapper around ``scipy.spatial.cKDTree``.

Every k-d tree query of the registration code goes through
:class:`NeighborIndex`, so the tree options (``workers=-1``: all cores) live
in one place. A k-d tree query returns the same neighbours whatever the number
of workers, so results never depend on the thread count. Ties between equally
distant points are broken by the tree, consistently between calls.

ICP's correspondence search, when bounded by its ``max_distance``, uses the
private :class:`_RadiusGrid` instead: a uniform grid with cells the size of
the bound, whose answers are the exact nearest neighbours within the bound
(ties to the smallest index), the same as the tree's but for exact ties.
"""

from __future__ import annotations

import math

import numpy as np

from volvis_ref._validate import as_int, as_points, as_scalar, read_only
from volvis_ref.registration import _nn_kernels

__all__ = ["NeighborIndex", "nearest_neighbors"]

#: A grid may have at most this many cells per indexed point (and at least
#: ``_MIN_CELLS`` cells); beyond, its cells grow.
_CELLS_PER_POINT = 16
_MIN_CELLS = 1 << 15

#: Cells per bound along an axis, before the growth above.
_SPLIT = 1

#: The cells are made about this small in points: a search scans the few cells
#: around the nearest point, however far the bound reaches (nearest shells first).
_POINTS_PER_CELL = 24


def _dense_cell(points: np.ndarray, lo: np.ndarray, hi: np.ndarray, h: float) -> float:
    """A cell side holding about ``_POINTS_PER_CELL`` points in the occupied cells.

    Starts from ``h`` and rescales twice by the occupancy measured: for points
    on a surface the points per occupied cell grow as ``h ** 2`` (for a solid
    cloud as ``h ** 3``, where this errs towards larger cells).
    """
    m = points.shape[0]
    extent = float(np.max(hi - lo))
    if m <= _POINTS_PER_CELL or not extent > 0.0:
        return h
    h = min(h, extent)
    for _ in range(2):
        keys = np.floor((points - lo) / h).astype(np.int64)
        dims = keys.max(axis=0) + 1
        flat = (keys[:, 0] * dims[1] + keys[:, 1]) * dims[2] + keys[:, 2]
        per_cell = m / np.unique(flat).size
        h *= math.sqrt(_POINTS_PER_CELL / per_cell)
    return h


#: A grid whose cells would have to exceed this multiple of the bound (a very
#: small bound over a very large box) is not built: the k-d tree is faster.
_MAX_CELL_FACTOR = 2.0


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

        self.points = read_only(as_points(points, name="points").copy())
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


class _RadiusGrid:
    """Exact nearest neighbours within a fixed bound, from a uniform grid.

    The cells (cubes of side ``h``: at most just above ``bound / _SPLIT``, and
    smaller when the points are dense, about ``_POINTS_PER_CELL`` per occupied
    cell) cover the bounding box of ``points``; a query scans its own cell, then those of the
    ``(2 w + 1) ** 3`` around it (``w h`` just above ``bound``) whose box is
    not farther than the best point so far (see
    :mod:`volvis_ref.registration._nn_kernels`). Every point within ``bound``
    is in those cells, so the answer is exact: the nearest point with
    distance ``< bound`` (strictly, as the k-d tree's
    ``distance_upper_bound``), ties to the smallest index, whatever the number
    of threads. Use :meth:`build`, which returns ``None`` when the grid would
    need cells much larger than ``bound``.

    Parameters
    ----------
    points : (m, 3) float64
        Validated, finite, C-contiguous (not copied: the caller must not
        modify them).
    bound : float
        ``> 0`` and finite.
    h : float
        Cell side.
    w : int
        Cells searched on each side of a query's own cell; ``w h > bound``.
    slack : float
        Widening of the cell boxes, above any rounding error.
    lo, hi : (3,) float64
        The bounding box of ``points``.

    Attributes
    ----------
    cells : volvis_ref.registration._nn_kernels.Grid
        The grid as the kernels take it (``cells.h``, ``cells.w``, ``cells.order``, ...).
    """

    __slots__ = ("points", "bound", "cells")

    def __init__(self, points: np.ndarray, bound: float, h: float, w: int, slack: float,
                 lo: np.ndarray, hi: np.ndarray):
        self.points = points
        self.bound = float(bound)
        dims = np.floor((hi - lo) / h).astype(np.int64) + 1
        origin = lo.copy()
        start, order, sorted_points = _nn_kernels._build_grid(points, origin, 1.0 / h, dims)
        self.cells = _nn_kernels.Grid(sorted_points, order, start, origin, float(h), int(w), dims,
                                      lo, hi, float(slack))

    @classmethod
    def build(cls, points: np.ndarray, bound: float):
        """The grid for ``(m, 3)`` ``points`` and ``bound``; ``None`` when it would be too coarse.

        The cells' side is ``bound / _SPLIT`` (a little more) or the side
        holding about ``_POINTS_PER_CELL`` points per occupied cell, whichever is
        smaller, grown while the
        grid would have more than ``max(_CELLS_PER_POINT * m, _MIN_CELLS)``
        cells; ``None`` when it would exceed ``_MAX_CELL_FACTOR * bound``.
        """
        if not (np.isfinite(bound) and bound > 0):
            return None
        points = np.ascontiguousarray(points, dtype=np.float64)
        lo, hi, big = _nn_kernels._bounds(points)
        # far above the rounding error of (x - origin) / h for any query near the grid
        slack = 1e-9 * (float(big) + 8.0 * bound)
        reach = bound * (1.0 + 1e-9) + 4.0 * slack  # w h must be at least this
        h = min(reach / _SPLIT, _dense_cell(points, lo, hi, reach))
        limit = max(_CELLS_PER_POINT * points.shape[0], _MIN_CELLS)
        extent = hi - lo
        while True:
            cells = float(np.prod(np.floor(extent / h) + 1.0))
            if cells <= limit:
                break
            h *= max(1.05, (cells / limit) ** (1.0 / 3.0))
            if h > _MAX_CELL_FACTOR * bound:
                return None
        w = max(1, int(math.ceil(reach / h)))
        return cls(points, bound, h, w, slack, lo, hi)

    @property
    def n(self) -> int:
        return self.points.shape[0]

    def query(self, queries: np.ndarray):
        """Nearest indexed point of each ``(q, 3)`` query within ``bound``.

        Returns
        -------
        distances : (q,) float64
            ``inf`` where there is none.
        indices : (q,) int64
            ``n`` where there is none.
        """
        q = np.ascontiguousarray(queries, dtype=np.float64)
        return _nn_kernels._grid_query(q, self.cells, self.bound * self.bound)


def _spatial_order(points: np.ndarray, h: float) -> np.ndarray:
    """An order of ``(n, 3)`` ``points`` cell by cell of a grid with cells of side ``>= h``.

    Neighbouring points end up close in the order, so that queries made in it
    touch memory coherently. The cells grow until there are at most
    ``max(_CELLS_PER_POINT * n, _MIN_CELLS)`` of them.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    lo, hi, _ = _nn_kernels._bounds(points)
    limit = max(_CELLS_PER_POINT * points.shape[0], _MIN_CELLS)
    h = float(h)
    while True:
        cells = float(np.prod(np.floor((hi - lo) / h) + 1.0))
        if cells <= limit:
            break
        h *= max(1.05, (cells / limit) ** (1.0 / 3.0))
    dims = np.floor((hi - lo) / h).astype(np.int64) + 1
    return _nn_kernels._build_grid(points, lo, 1.0 / h, dims)[1]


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
