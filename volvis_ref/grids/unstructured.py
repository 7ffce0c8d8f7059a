"""Unstructured grids: points plus an explicit list of cells of one type."""

from __future__ import annotations

from operator import attrgetter

import numpy as np

from volvis_ref._validate import as_array, as_choice, as_points, describe
from volvis_ref.grids._base import Grid, first_bad, pad3
from volvis_ref.grids._checks import cell_orientation
from volvis_ref.grids._locate import HEXAHEDRON, QUAD, TETRA, TRIANGLE, CellLocator

__all__ = ["UnstructuredGrid", "CELL_TYPES"]

#: cell type -> (dimension, corners per cell, kernel kind, VTK cell type name)
CELL_TYPES = {
    "triangle": (2, 3, TRIANGLE, "TRIANGLE"),
    "quad": (2, 4, QUAD, "QUAD"),
    "tetra": (3, 4, TETRA, "TETRA"),
    "hexahedron": (3, 8, HEXAHEDRON, "HEXAHEDRON"),
}


class UnstructuredGrid(Grid):
    """Points and an explicit connectivity list of cells of one type.

    Both the geometry (every point) and the topology (every cell's corner
    ids) are stored.

    Parameters
    ----------
    points : (n, d) array_like
        Point positions, finite; ``d`` is 2 for ``"triangle"``/``"quad"`` and
        3 for ``"tetra"``/``"hexahedron"``. Points no cell uses are allowed.
    cells : (m, c) array_like of int
        Corner point ids of each cell, ``0 <= id < n``; ``c`` is 3, 4, 4 or 8.
    cell_type : {"triangle", "quad", "tetra", "hexahedron"}

    Raises
    ------
    TypeError, ValueError
        On wrong shapes, non-integer ``cells``, ids out of range, a cell
        width that does not match ``cell_type``, or a degenerate cell (see
        Notes); the message names the parameter and the first bad cell.

    Notes
    -----
    Corner order is VTK's:

    * ``"triangle"`` ``(v0, v1, v2)`` and ``"tetra"`` ``(v0, v1, v2, v3)``: any
      order (either orientation);
    * ``"quad"`` (VTK_QUAD): ``v0, v1, v2, v3`` around the boundary, so that
      ``v0 -> v1`` is parametric axis r and ``v0 -> v3`` is axis s; parametric
      corners ``(0, 0), (1, 0), (1, 1), (0, 1)``;
    * ``"hexahedron"`` (VTK_HEXAHEDRON): the face ``v0 v1 v2 v3`` as a quad,
      then ``v4 .. v7`` opposite ``v0 .. v3``; parametric corners
      ``(0,0,0), (1,0,0), (1,1,0), (0,1,0), (0,0,1), (1,0,1), (1,1,1), (0,1,1)``.

    A cell is degenerate when a simplex's determinant, or the Jacobian
    determinant of a quad's/hexahedron's map at one of its corners, is below
    ``1e-12 * extent ** d`` in magnitude, or when those corner Jacobians
    disagree in sign (a non-convex quad, a twisted hexahedron).

    See Also
    --------
    ScatteredPoints.triangulate : Delaunay triangles/tetrahedra over scattered points.

    Examples
    --------
    >>> square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    >>> g = UnstructuredGrid(square, [[0, 1, 2], [0, 2, 3]], "triangle")
    >>> g.locate([[0.5, 0.5], [0.25, 0.75], [2.0, 0.0]])[0]  # the diagonal: the higher id
    array([ 1,  1, -1])
    """

    __slots__ = ("_points", "_cells", "_cell_type", "_locator")

    def __init__(self, points, cells, cell_type):
        cell_type = as_choice(cell_type, tuple(CELL_TYPES), name="cell_type")
        d, width, kind, _ = CELL_TYPES[cell_type]
        pts = as_points(points, name="points", dim=d)
        try:
            raw = np.asarray(cells)
        except (ValueError, TypeError) as exc:
            raise ValueError(f"cells must be a rectangular array of point ids: {exc}") from None
        if raw.dtype.kind not in "iu":
            raise TypeError(f"cells must be an array of integer point ids, got {describe(raw)}")
        if raw.ndim != 2 or raw.shape[1] != width:
            raise ValueError(f"cells must have shape (m, {width}) for cell_type {cell_type!r}, "
                             f"got {describe(raw)}")
        if raw.shape[0] == 0:
            raise ValueError("cells must hold at least one cell, got 0")
        n = pts.shape[0]
        out_of_range = (raw < 0) | (raw >= n)
        if out_of_range.any():
            c = first_bad(out_of_range.any(axis=1))
            raise ValueError(f"cells[{c}] = {raw[c].tolist()} refers to points outside "
                             f"0..{n - 1}")
        conn = as_array(raw, name="cells", ndim=2, dtype=np.int64, copy=True)
        pts = pts.copy()
        bad = cell_orientation(pts, conn, simplex=kind in (TRIANGLE, TETRA)) == 0
        if bad.any():
            c = first_bad(bad)
            raise ValueError(f"cells[{c}] = {conn[c].tolist()} is a degenerate or inverted "
                             f"{cell_type}")
        self._set("_points", pts)
        self._set("_cells", conn)
        self._set("_cell_type", cell_type)
        self._set("_locator", None)

    @property
    def ndim(self) -> int:
        """Number of dimensions ``d``."""
        return self._points.shape[1]

    @property
    def cell_type(self) -> str:
        """``"triangle"``, ``"quad"``, ``"tetra"`` or ``"hexahedron"``."""
        return self._cell_type

    @property
    def n_points(self) -> int:
        """Number of points."""
        return self._points.shape[0]

    @property
    def n_cells(self) -> int:
        """Number of cells."""
        return self._cells.shape[0]

    points = property(attrgetter("_points"), doc="(n_points, d) float64, read-only.")

    cells = property(attrgetter("_cells"),
                     doc="(n_cells, c) int64, read-only: corner point ids in VTK order.")

    @property
    def bounds(self) -> np.ndarray:
        """(d, 2) float64: row ``a`` is ``(min, max)`` of all points along axis ``a``."""
        return np.stack([self._points.min(axis=0), self._points.max(axis=0)], axis=1)

    @property
    def geometry_nbytes(self) -> int:
        """Bytes the grid must store for its geometry: every point, ``n_points * d * 8``."""
        return self.n_points * self.ndim * 8

    @property
    def topology_nbytes(self) -> int:
        """Bytes the grid must store for its topology: the connectivity, ``n_cells * c * 8``."""
        return self._cells.size * 8

    def locate(self, points):
        """Find the cell that contains each point.

        The first call builds a uniform grid of bins over the cells' bounding
        boxes (about one cell per bin, kept for later calls); each point then
        tests only the cells listed in its bin: barycentric coordinates for
        triangles and tetrahedra, Newton's method on the bilinear/trilinear
        map for quads and hexahedra.

        Parameters
        ----------
        points : (n, d) array_like
            Query points. NaN coordinates are allowed and give "outside";
            infinities are rejected.

        Returns
        -------
        cell_id : (n,) int64
            Highest id of a cell that contains the point, -1 if none does.
        local : (n, d) float64
            Triangles/tetrahedra: the barycentric coordinates
            ``(lambda_1, ..., lambda_d)`` of vertices 1..d (``lambda_0 = 1 -
            sum``), all in ``[0, 1]``. Quads/hexahedra: the parametric
            coordinates in ``[0, 1]^d`` (see the class Notes). Rows of NaN
            outside.

        Notes
        -----
        A point is in a cell when all its barycentric coordinates are
        ``>= -TOLERANCE`` (simplices) or its parametric coordinates lie in
        ``[-TOLERANCE, 1 + TOLERANCE]`` (quads, hexahedra), with
        ``TOLERANCE = 1e-9``; accepted coordinates are then clipped into the
        cell (barycentric ones renormalised to sum 1). A point on a face
        shared by two cells goes to the one with the higher id (the rule of
        every grid, see :mod:`volvis_ref.grids`); points on the boundary are
        inside.
        """
        q = as_points(points, name="points", dim=self.ndim, allow_nan=True)
        kind = CELL_TYPES[self._cell_type][2]
        locator = self._cached("_locator", lambda: CellLocator(self._points, self._cells, kind))
        return locator.locate(q)

    def to_pyvista(self):
        """The grid as a ``pyvista.UnstructuredGrid`` (2D points get z = 0)."""
        import pyvista as pv

        vtk_type = getattr(pv.CellType, CELL_TYPES[self._cell_type][3])
        return pv.UnstructuredGrid({vtk_type: np.array(self._cells)}, pad3(self._points))
