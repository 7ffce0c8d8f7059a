"""Grids: where data lives (geometry) and how its points connect (topology).

Five types, from the most implicit to the most explicit (what each must store):

* :class:`UniformGrid` -- geometry: origin and spacing; topology: the shape;
* :class:`RectilinearGrid` -- geometry: one coordinate array per axis; topology: the shape;
* :class:`StructuredGrid` -- geometry: every point; topology: the shape;
* :class:`UnstructuredGrid` -- geometry: every point; topology: every cell's corner ids;
* :class:`ScatteredPoints` -- geometry: every point; topology: none.

They share ``ndim``, ``n_points``, ``n_cells``, ``points`` ((n, d) float64 in C
order of the index), ``cells`` ((m, c) int64, VTK corner order), ``bounds``
((d, 2)), ``geometry_nbytes``/``topology_nbytes`` and ``to_pyvista()``; all but
scattered points have ``locate(points) -> (cell_id, local)``, with the tie rule
and tolerance (``TOLERANCE``) described in :mod:`volvis_ref.grids._locate`: a point
belongs to the highest-id cell that contains it, boundary included (on
axis-aligned grids: half-open cells, a point on an interior grid line is in the
cell above it, as in the interpolators; see :mod:`volvis_ref._geometry`).
"""

from volvis_ref.grids._locate import TOLERANCE
from volvis_ref.grids.rectilinear import RectilinearGrid
from volvis_ref.grids.scattered import ScatteredPoints
from volvis_ref.grids.structured import StructuredGrid
from volvis_ref.grids.uniform import UniformGrid
from volvis_ref.grids.unstructured import UnstructuredGrid

__all__ = [
    "UniformGrid",
    "RectilinearGrid",
    "StructuredGrid",
    "UnstructuredGrid",
    "ScatteredPoints",
    "TOLERANCE",
]
