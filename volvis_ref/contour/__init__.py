"""Contouring: isolines and isosurfaces of sampled scalar fields.

- :func:`marching_squares`: isolines of a 2D field, saddle cases resolved by
  a choice of deciders (asymptotic by default).
- :func:`dual_contouring`: one vertex per sign-changing cell, from the
  quadratic error function of the Hermite data, connected across bipolar
  edges (2D polylines, 3D meshes).
- :func:`surface_nets`: dual contouring with the vertex at the centroid of
  the cell's edge crossings.
- :mod:`volvis_ref.contour.tables`: the case tables, derived in code from
  the sign and edge rules.

A grid point with value ``>= level`` is positive, in 2D and 3D alike.
"""

from __future__ import annotations

from volvis_ref.contour import tables
from volvis_ref.contour.dual_contouring import dual_contouring
from volvis_ref.contour.marching_squares import marching_squares
from volvis_ref.contour.surface_nets import surface_nets

__all__ = ["marching_squares", "dual_contouring", "surface_nets", "tables"]
