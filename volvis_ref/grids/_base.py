"""What every grid type shares: immutability, structured connectivity."""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import read_only

#: Cell type of a structured grid of each dimension (VTK_LINE, VTK_QUAD, VTK_HEXAHEDRON).
STRUCTURED_CELL_TYPE = {1: "segment", 2: "quad", 3: "hexahedron"}

#: Lattice offsets of the corners of a structured cell in VTK order, per dimension:
#: row ``v`` is the ``(di, dj, dk)`` offset of corner ``v`` from the lowest corner.
CORNER_OFFSETS = {
    1: np.array([[0], [1]], dtype=np.int64),
    2: np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.int64),
    3: np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=np.int64),
}

class Grid:
    """Base class: read-only attributes, a short repr.

    Subclasses set their attributes in ``__init__`` through ``_set`` and keep
    every stored array read-only, so a grid cannot change after construction.
    """

    __slots__ = ()

    def __setattr__(self, name, value):
        raise AttributeError(f"{type(self).__name__} is immutable; cannot set {name!r}")

    def __delattr__(self, name):
        raise AttributeError(f"{type(self).__name__} is immutable; cannot delete {name!r}")

    def _set(self, name, value):
        if isinstance(value, np.ndarray):
            value = read_only(value)
        object.__setattr__(self, name, value)

    def _cached(self, name, build):
        if getattr(self, name) is None:
            self._set(name, build())
        return getattr(self, name)

    @property
    def nbytes(self) -> int:
        """``geometry_nbytes + topology_nbytes``."""
        return self.geometry_nbytes + self.topology_nbytes

    def __repr__(self):
        extra = f", shape={self.shape}" if hasattr(self, "shape") else ""
        return (f"{type(self).__name__}(ndim={self.ndim}, n_points={self.n_points}, "
                f"n_cells={self.n_cells}{extra})")


class LatticeGrid(Grid):
    """Base class of the grids whose topology is implicit in their ``shape``.

    Uniform, rectilinear and structured (curvilinear) grids store no
    connectivity: their points form a lattice of ``shape`` and their cells are
    the lattice's segments, quads or hexahedra. Subclasses provide ``shape``
    and ``ndim``.
    """

    __slots__ = ()

    @property
    def n_points(self) -> int:
        """Number of grid points, ``prod(shape)``."""
        return int(np.prod(self.shape))

    @property
    def n_cells(self) -> int:
        """Number of cells, ``prod(shape - 1)``."""
        return int(np.prod([n - 1 for n in self.shape]))

    @property
    def cell_type(self) -> str:
        """``"segment"``, ``"quad"`` or ``"hexahedron"``."""
        return STRUCTURED_CELL_TYPE[self.ndim]

    @property
    def cells(self) -> np.ndarray:
        """(n_cells, 2 ** d) int64: corner point ids in VTK order (computed on access)."""
        return structured_cells(self.shape)


#: The docstring of ``locate`` on the axis-aligned grids; ``{how}`` says how a
#: cell is found and ``{more}`` closes the Notes.
AXIS_LOCATE_DOC = """Find the cell that contains each point, {how}.

        Parameters
        ----------
        points : (n, d) array_like
            Query points (for ``d == 1`` also ``(n,)``). NaN coordinates are
            allowed and give "outside"; infinities are rejected.

        Returns
        -------
        cell_id : (n,) int64
            C-order id of the containing cell, -1 outside the grid.
        local : (n, d) float64
            Parametric coordinates in ``[0, 1]`` along ``i, j, k`` inside the
            cell, ``(x - axes[a][c]) / (axes[a][c + 1] - axes[a][c])``; rows of
            NaN for points outside.

        Notes
        -----
        Along each axis a point belongs to the highest cell ``c`` with
        ``axes[c] <= x`` (exact comparisons; the cell rule of
        :mod:`volvis_ref._geometry`, shared with the interpolators): a point
        on an interior grid line goes to the cell above it (local
        coordinate 0), a point on the last grid line is inside (last cell,
        local coordinate 1). Points at most ``TOLERANCE = 1e-9`` times the
        first/last cell width outside the first or last grid line are snapped
        onto it. {more}
        """


def structured_cells(shape: tuple[int, ...]) -> np.ndarray:
    """Connectivity of the structured grid of ``shape``.

    Point ids are C-order indices of the points (``(i * nj + j) * nk + k``);
    cells are listed in C order of their lowest corner ``(i, j, k)``, and each
    row gives its ``2 ** d`` corners in VTK order (``CORNER_OFFSETS``).

    Returns
    -------
    (prod(n - 1 for n in shape), 2 ** d) int64
    """
    d = len(shape)
    ids = np.arange(int(np.prod(shape)), dtype=np.int64).reshape(shape)
    corners = []
    for offset in CORNER_OFFSETS[d]:
        index = tuple(slice(o, n - 1 + o) for o, n in zip(offset, shape))
        corners.append(ids[index].reshape(-1))
    return np.stack(corners, axis=1)


def first_bad(mask: np.ndarray) -> int:
    return int(np.flatnonzero(mask)[0])


def pad3(points: np.ndarray) -> np.ndarray:
    """(n, d) points as (n, 3) with zero trailing coordinates."""
    out = np.zeros((points.shape[0], 3))
    out[:, : points.shape[1]] = points
    return out
