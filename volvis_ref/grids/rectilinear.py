"""Rectilinear grids: axis-aligned grid lines at arbitrary positions."""

from __future__ import annotations

from collections.abc import Sequence
from operator import attrgetter

import numpy as np

from volvis_ref._validate import as_array, as_points, describe, read_only
from volvis_ref.grids._base import AXIS_LOCATE_DOC, LatticeGrid
from volvis_ref.grids._locate import locate_axis_aligned
from volvis_ref.grids.uniform import _lattice_points

__all__ = ["RectilinearGrid"]


class RectilinearGrid(LatticeGrid):
    """A rectilinear grid: the tensor product of d strictly increasing axes.

    Grid point ``(i, j, k)`` sits at ``(axes[0][i], axes[1][j], axes[2][k])``.
    The grid stores its axes only; topology is implicit.

    Parameters
    ----------
    axes : sequence of d 1D array_like
        ``d`` in {1, 2, 3}; each axis holds at least 2 finite, strictly
        increasing coordinates.

    Raises
    ------
    TypeError, ValueError
        When ``axes`` is not a sequence of 1 to 3 one-dimensional arrays, or an
        axis is too short, non-finite or not strictly increasing; the message
        names the axis (``axes[1]``).

    See Also
    --------
    UniformGrid : the special case of equally spaced axes.

    Notes
    -----
    Cells, their VTK corner order and their ids are those of
    :class:`UniformGrid` of the same shape.

    Examples
    --------
    >>> g = RectilinearGrid([[0.0, 1.0, 3.0], [0.0, 2.0]])
    >>> g.shape, g.n_cells
    ((3, 2), 2)
    >>> cell, local = g.locate([[2.0, 1.0]])
    >>> cell, local
    (array([1]), array([[0.5, 0.5]]))
    """

    __slots__ = ("_axes",)

    def __init__(self, axes):
        if isinstance(axes, (str, bytes)) or not isinstance(axes, (Sequence, np.ndarray)):
            raise TypeError("axes must be a sequence of 1D arrays, one per axis, "
                            f"got {describe(axes)}")
        if isinstance(axes, np.ndarray) and axes.ndim < 2:
            raise TypeError("axes must be a sequence of 1D arrays, one per axis, got a "
                            f"{describe(axes)}; wrap a single axis in a list: [axis]")
        if not 1 <= len(axes) <= 3:
            raise ValueError(f"axes must hold 1, 2 or 3 axes, got {len(axes)}")
        checked = []
        for a, axis in enumerate(axes):
            name = f"axes[{a}]"
            arr = as_array(axis, name=name, ndim=1, min_size=2, copy=True)
            steps = np.diff(arr)
            if not np.all(steps > 0):
                bad = int(np.flatnonzero(~(steps > 0))[0])
                raise ValueError(f"{name} must be strictly increasing, got {arr[bad]!r} "
                                 f"at index {bad} followed by {arr[bad + 1]!r}")
            checked.append(read_only(arr))
        self._set("_axes", tuple(checked))

    @property
    def ndim(self) -> int:
        """Number of dimensions ``d``."""
        return len(self._axes)

    @property
    def shape(self) -> tuple[int, ...]:
        """Number of points along each axis."""
        return tuple(len(a) for a in self._axes)

    axes = property(attrgetter("_axes"), doc="Grid lines: tuple of d read-only 1D float64 arrays.")

    @property
    def points(self) -> np.ndarray:
        """(n_points, d) float64: every grid point, in C order of its index (computed on access)."""
        return _lattice_points(self._axes)

    @property
    def bounds(self) -> np.ndarray:
        """(d, 2) float64: row ``a`` is ``(axes[a][0], axes[a][-1])``."""
        return np.array([[a[0], a[-1]] for a in self._axes], dtype=np.float64)

    @property
    def geometry_nbytes(self) -> int:
        """Bytes the grid must store for its geometry: every axis, ``sum(shape) * 8``."""
        return int(sum(self.shape)) * 8

    @property
    def topology_nbytes(self) -> int:
        """Bytes the grid must store for its topology: the shape, ``d * 8``."""
        return self.ndim * 8

    def locate(self, points):
        q = as_points(points, name="points", dim=self.ndim, allow_nan=True)
        return locate_axis_aligned(self._axes, q)

    locate.__doc__ = AXIS_LOCATE_DOC.format(
        how="by binary search along each axis",
        more="""Cost: ``O(d log n)`` per point, in parallel over points.""")

    def to_pyvista(self):
        """The grid as a ``pyvista.RectilinearGrid``.

        Our axis i is VTK's x (missing axes are ``[0.0]``). VTK numbers points
        and cells with i fastest, so C-ordered per-point values go in as
        ``values.ravel(order="F")``.
        """
        import pyvista as pv

        coords = [np.array(a) for a in self._axes] + [np.zeros(1)] * (3 - self.ndim)
        return pv.RectilinearGrid(*coords)
