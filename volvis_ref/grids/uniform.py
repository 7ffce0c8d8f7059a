"""Uniform grids: points at ``origin + index * spacing``."""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_points, as_shape, as_vector
from volvis_ref.grids._base import LatticeGrid
from volvis_ref.grids._locate import locate_axis_aligned

__all__ = ["UniformGrid"]


class UniformGrid(LatticeGrid):
    """A uniform (regular, "image") grid in 1 to 3 dimensions.

    Grid point ``(i, j, k)`` sits at ``origin + (i, j, k) * spacing``, with
    the same axis order as the array that holds values on it; nothing is
    flipped to x/y/z. The grid stores only its shape, origin and spacing:
    points, cells and topology are implicit.

    Parameters
    ----------
    shape : sequence of int
        Number of points along each axis, ``d = len(shape)`` in {1, 2, 3},
        each at least 2 (a grid needs at least one cell along every axis).
    spacing : float or (d,) float, keyword-only
        Distance between neighbouring points along each axis, positive.
    origin : float or (d,) float, keyword-only
        Position of point ``(0, ..., 0)``.

    Raises
    ------
    TypeError, ValueError
        On a malformed ``shape``, non-positive or non-finite ``spacing``,
        non-finite ``origin``; the message names the parameter.

    See Also
    --------
    RectilinearGrid : axis-aligned grid lines at arbitrary positions.

    Notes
    -----
    Cells are segments (1D), VTK_QUAD (2D) or VTK_HEXAHEDRON (3D) with corners
    in VTK order: ``(i, j), (i+1, j), (i+1, j+1), (i, j+1)`` and, in 3D, the
    same four at ``k`` followed by the same four at ``k + 1``. Cell ids are
    C-order indices of the lowest corner in the ``shape - 1`` array of cells.

    Examples
    --------
    >>> g = UniformGrid((3, 4), spacing=(0.5, 1.0), origin=(1.0, 0.0))
    >>> g.n_points, g.n_cells
    (12, 6)
    >>> g.locate([[1.75, 2.5]])[0]
    array([5])
    """

    __slots__ = ("_shape", "_spacing", "_origin", "_axes")

    def __init__(self, shape, *, spacing=1.0, origin=0.0):
        shape = as_shape(shape, name="shape", ndim=(1, 2, 3), min_size=2)
        d = len(shape)
        self._set("_shape", shape)
        self._set("_spacing", as_vector(spacing, d, name="spacing", positive=True))
        self._set("_origin", as_vector(origin, d, name="origin"))
        self._set("_axes", None)

    # ------------------------------------------------------------------ geometry
    @property
    def ndim(self) -> int:
        """Number of dimensions ``d``."""
        return len(self._shape)

    @property
    def shape(self) -> tuple[int, ...]:
        """Number of points along each axis."""
        return self._shape

    @property
    def spacing(self) -> np.ndarray:
        """(d,) float64, read-only: distance between neighbouring points per axis."""
        return self._spacing

    @property
    def origin(self) -> np.ndarray:
        """(d,) float64, read-only: position of point ``(0, ..., 0)``."""
        return self._origin

    @property
    def axes(self) -> tuple[np.ndarray, ...]:
        """Grid lines: d read-only 1D float64 arrays, ``origin[a] + arange(n_a) * spacing[a]``."""
        return self._cached("_axes", lambda: tuple(
            _frozen(self._origin[a] + np.arange(n, dtype=np.float64) * self._spacing[a])
            for a, n in enumerate(self._shape)))

    @property
    def points(self) -> np.ndarray:
        """(n_points, d) float64: every grid point, in C order of its index (computed on access)."""
        return _lattice_points(self.axes)

    @property
    def bounds(self) -> np.ndarray:
        """(d, 2) float64: row ``a`` is ``(min, max)`` of the points along axis ``a``."""
        hi = self._origin + (np.asarray(self._shape) - 1) * self._spacing
        return np.stack([self._origin, hi], axis=1)

    @property
    def geometry_nbytes(self) -> int:
        """Bytes the grid must store for its geometry: origin and spacing, ``2 * d * 8``."""
        return 2 * self.ndim * 8

    @property
    def topology_nbytes(self) -> int:
        """Bytes the grid must store for its topology: the shape, ``d * 8``."""
        return self.ndim * 8

    # ------------------------------------------------------------------ queries
    def locate(self, points):
        """Find the cell that contains each point, by arithmetic.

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
            cell; rows of NaN for points outside.

        Notes
        -----
        Along each axis a point belongs to the highest cell ``c`` with
        ``axes[c] <= x`` (the cell rule of :mod:`volvis_ref._geometry`,
        shared with the interpolators): a point on an interior grid line goes
        to the cell above it (local coordinate 0), a point on the last grid
        line is inside (last cell, local coordinate 1). Points at most ``TOLERANCE = 1e-9`` cell widths
        outside the first or last grid line are snapped onto it. The result is
        identical to :meth:`RectilinearGrid.locate` on ``self.axes``.
        """
        q = as_points(points, name="points", dim=self.ndim, allow_nan=True)
        return locate_axis_aligned(self.axes, q, origin=self._origin, spacing=self._spacing)

    def to_pyvista(self):
        """The grid as a ``pyvista.ImageData``.

        Our axis i is VTK's x (j is y, k is z; missing axes have one point), with
        the same spacing and origin. VTK numbers points and cells with i
        fastest, so C-ordered per-point values go in as ``values.ravel(order="F")``.
        """
        import pyvista as pv

        d = self.ndim
        dims = list(self._shape) + [1] * (3 - d)
        spacing = list(self._spacing) + [1.0] * (3 - d)
        origin = list(self._origin) + [0.0] * (3 - d)
        return pv.ImageData(dimensions=dims, spacing=spacing, origin=origin)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _lattice_points(axes) -> np.ndarray:
    """(prod(len(a)), d) float64 points of the tensor-product grid, C order."""
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.reshape(-1) for m in mesh], axis=1)
