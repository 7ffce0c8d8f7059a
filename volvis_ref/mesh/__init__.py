"""Triangle meshes and polylines: the geometry the contouring, reconstruction
and registration code returns, with their topology and distance measures.

:class:`Mesh` holds a triangle soup with shared vertices: ``vertices`` (n, 3)
float64 in physical coordinates (the same ``[i, j, k]`` axis order as the
volume they came from, nothing flipped to x/y/z) and ``faces`` (m, 3) int64
indices into them. A mesh never aliases the arrays it was built from, its
arrays are read-only, and every derived quantity (edges, fans, components) is
computed once, vectorised or in a jitted kernel, and cached.

Topology is combinatorial: it reads ``faces`` only. A face with a repeated
vertex index is degenerate; it is kept as given (so ``n_faces`` and the Euler
characteristic count it) but makes :meth:`Mesh.is_manifold` false; call
:meth:`Mesh.remove_degenerate` or :meth:`Mesh.weld` first to get rid of such
faces. Vertices that no face uses take no part in any topological or distance
measure.

:class:`Polylines` holds a list of (n_i, 2) or (n_i, 3) lines, open or closed;
a closed line ends on its first point (the point is repeated), so its
segments include the closing one.

:func:`hausdorff` measures the symmetric Hausdorff distance between two
meshes with exact point-to-triangle distances.

Modules: :mod:`~volvis_ref.mesh.surface` (:class:`Mesh`),
:mod:`~volvis_ref.mesh.polylines` (:class:`Polylines`),
:mod:`~volvis_ref.mesh.distance` (:func:`hausdorff`) with the bounding-volume
hierarchy of :mod:`~volvis_ref.mesh.bvh` and the point-to-triangle kernels of
``_distance_kernels``, :mod:`~volvis_ref.mesh.boundary` (the walk along the
boundary edges), and the input checks of ``_checks``.
"""

from __future__ import annotations

from volvis_ref.mesh.distance import hausdorff
from volvis_ref.mesh.distance import surface_samples as _surface_samples  # noqa: F401 - benchmarks
from volvis_ref.mesh.polylines import Polylines
from volvis_ref.mesh.surface import Mesh

__all__ = ["Mesh", "Polylines", "hausdorff"]
