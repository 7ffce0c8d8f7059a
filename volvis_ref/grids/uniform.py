"""Uniform grids: points at ``origin + index * spacing``."""

from __future__ import annotations

from operator import attrgetter

import numpy as np

from volvis_ref._validate import as_points, as_shape, as_vector, read_only
from volvis_ref.grids._base import AXIS_LOCATE_DOC, LatticeGrid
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

    shape = property(attrgetter("_shape"), doc="Number of points along each axis.")

    spacing = property(attrgetter("_spacing"),
                       doc="(d,) float64, read-only: distance between neighbouring points.")

    origin = property(attrgetter("_origin"),
                      doc="(d,) float64, read-only: position of point ``(0, ..., 0)``.")

    @property
    def axes(self) -> tuple[np.ndarray, ...]:
        """Grid lines: d read-only 1D float64 arrays, ``origin[a] + arange(n_a) * spacing[a]``."""
        return self._cached("_axes", lambda: tuple(
            read_only(self._origin[a] + np.arange(n, dtype=np.float64) * self._spacing[a])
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
        q = as_points(points, name="points", dim=self.ndim, allow_nan=True)
        return locate_axis_aligned(self.axes, q, origin=self._origin, spacing=self._spacing)

    locate.__doc__ = AXIS_LOCATE_DOC.format(
        how="by arithmetic",
        more="""The result is identical to :meth:`RectilinearGrid.locate` on
        ``self.axes``.""")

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


def _lattice_points(axes) -> np.ndarray:
    """(prod(len(a)), d) float64 points of the tensor-product grid, C order."""
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.reshape(-1) for m in mesh], axis=1)
