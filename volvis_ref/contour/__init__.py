"""Contouring: isolines and isosurfaces of sampled scalar fields.

- :func:`marching_squares`: isolines of a 2D field, saddle cases resolved by
  a choice of deciders (asymptotic by default).
- :func:`marching_cubes`: isosurfaces of a 3D field; ``method="lorensen"``
  (the classic table, with its holes), ``"asymptotic"`` (face ambiguities
  resolved consistently) or ``"topological"`` (also the interior ones).
- :func:`dual_contouring`: one vertex per sign-changing cell, from the
  quadratic error function of the Hermite data, connected across bipolar
  edges (2D polylines, 3D meshes).
- :func:`qef_vertex`: the vertex of one cell from its Hermite data (the QEF
  minimiser dual contouring uses).
- :func:`edge_crossings`: the Hermite data itself, every bipolar grid edge
  with its level crossing and the gradient there.
- :func:`surface_nets`: dual contouring with the vertex at the centroid of
  the cell's edge crossings.
- :func:`octree_dual_contouring`: dual contouring on an adaptive octree
  (QEF-driven, topology-safe merging of cells; crack-free polygons from the
  cell/face/edge procedures).
- :mod:`volvis_ref.contour.tables` and :mod:`volvis_ref.contour.mc_tables`:
  the case tables, derived in code from the sign and edge rules and the
  symmetries of the square and the cube.

A grid point with value ``>= level`` is positive, in 2D and 3D alike.
"""

from __future__ import annotations

from volvis_ref.contour import mc_tables, tables
from volvis_ref.contour.dual_contouring import (
    EdgeCrossings,
    dual_contouring,
    edge_crossings,
    qef_vertex,
)
from volvis_ref.contour.marching_cubes import MarchingCubesMemoryError, marching_cubes
from volvis_ref.contour.marching_squares import marching_squares
from volvis_ref.contour.octree_dc import octree_dual_contouring
from volvis_ref.contour.surface_nets import surface_nets

__all__ = ["marching_squares", "marching_cubes", "MarchingCubesMemoryError", "dual_contouring",
           "qef_vertex", "edge_crossings", "EdgeCrossings", "octree_dual_contouring",
           "surface_nets", "tables", "mc_tables"]
