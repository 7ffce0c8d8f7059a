"""Scattered points: geometry without topology."""

from __future__ import annotations

from operator import attrgetter

import numpy as np

from volvis_ref._validate import as_int, as_points
from volvis_ref.grids._base import Grid, pad3
from volvis_ref.grids._checks import cell_orientation
from volvis_ref.grids.unstructured import UnstructuredGrid

__all__ = ["ScatteredPoints"]


class ScatteredPoints(Grid):
    """A cloud of sample positions with no cells.

    Only the points are stored. Neighbourhoods come from a k-d tree (built on
    the first :meth:`nearest` call and kept), cells from a Delaunay
    triangulation (:meth:`triangulate`).

    Parameters
    ----------
    points : (n, d) array_like
        Finite positions, ``d`` in {1, 2, 3} (``(n,)`` is read as 1D).
        Duplicates are allowed.

    Raises
    ------
    TypeError, ValueError
        On a wrong shape, no points or non-finite coordinates.

    See Also
    --------
    scipy.spatial.cKDTree, scipy.spatial.Delaunay

    Examples
    --------
    >>> s = ScatteredPoints([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    >>> s.nearest([[0.9, 0.2]])
    (array([0.2236068]), array([1]))
    >>> s.triangulate().n_cells
    2
    """

    __slots__ = ("_points", "_tree")

    def __init__(self, points):
        try:
            flat = np.ndim(points) == 1
        except ValueError:  # ragged: as_points explains
            flat = False
        pts = as_points(points, name="points", dim=1 if flat else None).copy()
        if pts.shape[1] > 3:
            raise ValueError(f"points must have 1, 2 or 3 coordinates, got {pts.shape[1]}")
        self._set("_points", pts)
        self._set("_tree", None)

    @property
    def ndim(self) -> int:
        """Number of coordinates ``d``."""
        return self._points.shape[1]

    @property
    def n_points(self) -> int:
        """Number of points."""
        return self._points.shape[0]

    @property
    def n_cells(self) -> int:
        """Always 0: scattered points have no cells."""
        return 0

    points = property(attrgetter("_points"), doc="(n_points, d) float64, read-only.")

    @property
    def cells(self) -> np.ndarray:
        """(0, 1) int64: no cells."""
        return np.empty((0, 1), dtype=np.int64)

    @property
    def bounds(self) -> np.ndarray:
        """(d, 2) float64: row ``a`` is ``(min, max)`` of the points along axis ``a``."""
        return np.stack([self._points.min(axis=0), self._points.max(axis=0)], axis=1)

    @property
    def geometry_nbytes(self) -> int:
        """Bytes stored for the geometry: every point, ``n_points * d * 8``."""
        return self._points.size * 8

    @property
    def topology_nbytes(self) -> int:
        """Bytes stored for the topology: 0."""
        return 0

    def nearest(self, points, *, k=1):
        """The ``k`` nearest sample points of each query point (Euclidean).

        Parameters
        ----------
        points : (q, d) array_like
            Query points, finite.
        k : int, keyword-only
            Number of neighbours, ``1 <= k <= n_points``.

        Returns
        -------
        distance : (q,) float64 if ``k == 1`` else (q, k) float64
            Distances, increasing along each row.
        index : (q,) int64 if ``k == 1`` else (q, k) int64
            Row numbers into :attr:`points` of the neighbours (ties broken by
            the k-d tree).

        Notes
        -----
        Same convention as ``scipy.spatial.cKDTree.query``, which does the
        work; the tree is built on the first call and kept.
        """
        k = as_int(k, name="k", low=1, high=self.n_points)
        q = as_points(points, name="points", dim=self.ndim)

        def build():
            from scipy.spatial import cKDTree

            return cKDTree(self._points)

        tree = self._cached("_tree", build)
        dist, index = tree.query(q, k=k)
        return np.asarray(dist, dtype=np.float64), np.asarray(index, dtype=np.int64)

    def triangulate(self) -> UnstructuredGrid:
        """Delaunay triangulation of the points (``d`` in {2, 3}).

        Returns
        -------
        UnstructuredGrid
            Over the same points (in the same order): triangles in 2D,
            tetrahedra in 3D. Zero-volume simplices that Qhull can emit for
            co-circular/co-spherical points (below ``1e-12 * extent ** d``)
            are dropped; they cover no area.

        Raises
        ------
        ValueError
            If ``d == 1`` or the points span no d-dimensional simplex.

        References
        ----------
        C. B. Barber, D. P. Dobkin, H. Huhdanpaa, "The Quickhull algorithm for
        convex hulls", ACM TOMS 22(4), 1996. https://doi.org/10.1145/235815.235821
        """
        d = self.ndim
        if d == 1:
            raise ValueError("triangulate needs 2D or 3D points, got 1D points")
        from scipy.spatial import Delaunay, QhullError

        try:
            tri = Delaunay(self._points)
        except (QhullError, ValueError) as exc:
            flat = "line" if d == 2 else "plane"
            raise ValueError(f"points cannot be triangulated (are they all on a {flat}?): "
                             f"{str(exc).splitlines()[0]}") from None
        simplices = np.asarray(tri.simplices, dtype=np.int64)
        keep = cell_orientation(self._points, simplices, simplex=True) != 0
        if not keep.any():
            raise ValueError("points cannot be triangulated: every simplex is degenerate")
        return UnstructuredGrid(self._points, simplices[keep], "triangle" if d == 2 else "tetra")

    def to_pyvista(self):
        """The points as a ``pyvista.PolyData`` of vertices (missing coordinates are 0)."""
        import pyvista as pv

        return pv.PolyData(pad3(self._points))
