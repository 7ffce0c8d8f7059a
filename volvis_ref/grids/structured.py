"""Structured (curvilinear) grids: a lattice of points at arbitrary positions."""

from __future__ import annotations

from operator import attrgetter

import numpy as np

from volvis_ref._validate import as_array, as_points, describe
from volvis_ref.grids._base import LatticeGrid, first_bad, structured_cells
from volvis_ref.grids._checks import lattice_orientation
from volvis_ref.grids._locate import HEXAHEDRON, QUAD, CellLocator

__all__ = ["StructuredGrid"]


class StructuredGrid(LatticeGrid):
    """A curvilinear grid: the topology of a lattice, points anywhere.

    Point ``(i, j[, k])`` is ``points[i, j[, k]]``; its neighbours in the
    lattice are its neighbours in the grid, so the topology is implicit (only
    the shape is stored) while every point's position is stored.

    Parameters
    ----------
    points : (ni, nj, 2) or (ni, nj, nk, 3) array_like
        Point positions; the last axis holds the ``d`` coordinates and there
        are ``d`` lattice axes, each with at least 2 points. Finite.

    Raises
    ------
    TypeError, ValueError
        On a wrong shape, non-finite coordinates, or a degenerate or folded
        cell: the Jacobian determinant of the bilinear/trilinear map, taken at
        every corner of every cell, must be non-zero (above
        ``1e-12 * extent ** d`` of the cell) and of one sign over the grid.

    See Also
    --------
    RectilinearGrid, UnstructuredGrid

    Notes
    -----
    Cells are VTK_QUAD or VTK_HEXAHEDRON with corners in VTK order (see
    :class:`UniformGrid`), listed in C order of their lowest corner; inside a
    cell the position is the bilinear (trilinear) interpolation of its corners
    in the parametric coordinates ``(r, s[, t])`` along ``i, j[, k]``.

    Examples
    --------
    >>> r, t = np.meshgrid([1.0, 1.5, 2.0], np.linspace(0, np.pi / 2, 4), indexing="ij")
    >>> g = StructuredGrid(np.stack([r * np.cos(t), r * np.sin(t)], axis=-1))  # polar
    >>> g.shape, g.n_cells
    ((3, 4), 6)
    >>> g.locate([[1.2, 0.1], [0.1, 0.1]])[0]
    array([ 0, -1])
    """

    __slots__ = ("_grid", "_locator")

    def __init__(self, points):
        arr = as_array(points, name="points", ndim=(3, 4), min_size=2, copy=True)
        d = arr.ndim - 1
        if arr.shape[-1] != d:
            raise ValueError(
                f"points must have shape (ni, nj, 2) or (ni, nj, nk, 3) (last axis = number of "
                f"lattice axes), got {describe(arr)}")
        cells_shape = tuple(n - 1 for n in arr.shape[:-1])
        sign = lattice_orientation(arr.reshape(-1, d), arr.shape[:-1])
        if not sign.all():
            c = first_bad(sign == 0)
            raise ValueError(f"points: cell {c} (lowest corner "
                             f"{tuple(int(i) for i in np.unravel_index(c, cells_shape))}) is "
                             "degenerate, non-convex or twisted (its Jacobian vanishes or changes "
                             "sign at a corner)")
        if not (np.all(sign > 0) or np.all(sign < 0)):
            majority = 1 if np.count_nonzero(sign > 0) >= sign.size / 2 else -1
            c = first_bad(sign != majority)
            raise ValueError(f"points: cell {c} (lowest corner "
                             f"{tuple(int(i) for i in np.unravel_index(c, cells_shape))}) is "
                             "folded over (its orientation differs from the rest of the grid)")
        self._set("_grid", arr)
        self._set("_locator", None)

    @property
    def ndim(self) -> int:
        """Number of dimensions ``d`` (2 or 3)."""
        return self._grid.ndim - 1

    @property
    def shape(self) -> tuple[int, ...]:
        """Number of points along each lattice axis."""
        return self._grid.shape[:-1]

    @property
    def points(self) -> np.ndarray:
        """(n_points, d) float64, read-only: the points in C order of their lattice index."""
        return self._grid.reshape(-1, self.ndim)

    lattice = property(attrgetter("_grid"),
                       doc="(*shape, d) float64, read-only: the points arranged as given.")

    @property
    def bounds(self) -> np.ndarray:
        """(d, 2) float64: row ``a`` is ``(min, max)`` of the points along axis ``a``."""
        p = self.points
        return np.stack([p.min(axis=0), p.max(axis=0)], axis=1)

    @property
    def geometry_nbytes(self) -> int:
        """Bytes the grid must store for its geometry: every point, ``n_points * d * 8``."""
        return self.n_points * self.ndim * 8

    @property
    def topology_nbytes(self) -> int:
        """Bytes the grid must store for its topology: the shape, ``d * 8``."""
        return self.ndim * 8

    def locate(self, points):
        """Find the cell that contains each point.

        The first call builds a uniform grid of bins over the cells' bounding
        boxes (kept for later calls); each point then tests only the cells of
        its bin, inverting their bilinear/trilinear map by Newton's method.

        Parameters
        ----------
        points : (n, d) array_like
            Query points. NaN coordinates are allowed and give "outside";
            infinities are rejected.

        Returns
        -------
        cell_id : (n,) int64
            Highest id of a cell that contains the point, -1 outside the grid
            (on a point of a shared face: the cell above it in C order).
        local : (n, d) float64
            Parametric coordinates ``(r, s[, t])`` in ``[0, 1]`` along
            ``i, j[, k]``: the point is the bilinear (trilinear) interpolation
            of the cell's corners with them. Rows of NaN outside.

        Notes
        -----
        A point is in a cell when its parametric coordinates lie in
        ``[-TOLERANCE, 1 + TOLERANCE]``, ``TOLERANCE = 1e-9``, and they are
        then clipped to ``[0, 1]``. A point on a face shared by two cells goes
        to the one with the higher id (the rule of every grid, see
        :mod:`volvis_ref.grids`); points on the boundary are inside.
        """
        q = as_points(points, name="points", dim=self.ndim, allow_nan=True)
        locator = self._cached("_locator", lambda: CellLocator(
            self.points, structured_cells(self.shape), QUAD if self.ndim == 2 else HEXAHEDRON))
        return locator.locate(q)

    def to_pyvista(self):
        """The grid as a ``pyvista.StructuredGrid``.

        Our lattice axis i is VTK's first dimension (a 2D grid lies in z = 0).
        VTK numbers points and cells with i fastest, so C-ordered per-point
        values go in as ``values.ravel(order="F")``.
        """
        import pyvista as pv

        shape = self.shape + (1,) * (3 - self.ndim)
        coords = [self._grid[..., a].reshape(shape) for a in range(self.ndim)]
        coords += [np.zeros(shape)] * (3 - self.ndim)
        return pv.StructuredGrid(*coords)
