"""Distances between meshes: the symmetric Hausdorff distance, from exact point-to-surface ones.

The points of one surface are sampled on a barycentric lattice of its faces
(:func:`surface_samples`) and measured exactly against the other surface's
faces through its bounding-volume hierarchy (:mod:`volvis_ref.mesh.bvh`).
"""

from __future__ import annotations

import math

import numpy as np

from volvis_ref._validate import as_int, describe
from volvis_ref.mesh import bvh
from volvis_ref.mesh.surface import Mesh

__all__ = ["hausdorff", "surface_samples"]


def _as_mesh(value, *, name: str) -> Mesh:
    if isinstance(value, Mesh):
        return value
    if isinstance(value, tuple) and len(value) == 2:
        return Mesh(value[0], value[1])
    raise TypeError(f"{name} must be a Mesh or a (vertices, faces) tuple, got {describe(value)}")


def surface_samples(mesh: Mesh, level: int) -> np.ndarray:
    """Points of the barycentric lattice (i, j, l) / level on every face."""
    v, f = mesh.vertices, mesh.faces
    parts = [v[mesh._used_vertices()]]
    if level > 1 and f.shape[0]:
        e = mesh.edges()
        a, b = v[e[:, 0]], v[e[:, 1]]
        d = b - a
        for i in range(1, level):
            parts.append(a + (i / level) * d)
        inner = [(i, j, level - i - j) for i in range(1, level) for j in range(1, level - i)]
        if inner:
            w = np.array(inner, dtype=np.float64) / level
            tri = v[f]
            parts.append(np.einsum("sk,fkd->fsd", w, tri).reshape(-1, 3))
    return np.concatenate(parts, axis=0)


def hausdorff(a, b, *, level: int = 2) -> float:
    """Symmetric Hausdorff distance between two triangle meshes.

    ``max(h(a, b), h(b, a))`` with ``h(x, y)`` the largest distance from a
    point of surface ``x`` to surface ``y``. Points of ``x`` are sampled on
    the barycentric lattice ``(i, j, l) / level`` of every face (``level = 1``
    uses the vertices, ``2`` adds edge midpoints, ``3`` face centres, ...);
    their distance to ``y`` is exact (point-to-triangle, not to ``y``'s
    vertices), found by branch and bound in a bounding-volume hierarchy of
    ``y``'s faces (built once per mesh and cached). Since the distance to a
    surface is 1-Lipschitz, the true Hausdorff distance ``H`` satisfies
    ``result <= H <= result + L / level`` with ``L`` the longest edge of
    either mesh. Unused vertices are not part of a surface and are ignored.

    Parameters
    ----------
    a, b : Mesh or (vertices, faces) tuple
    level : int, >= 1
        Sampling density along each edge.

    Returns
    -------
    float
        0 for two empty meshes, ``inf`` when exactly one is empty.

    Notes
    -----
    The cost is one exact point-to-mesh distance (a BVH query) per lattice
    point, in both directions: the vertices, ``level - 1`` points per edge
    and ``(level - 1) (level - 2) / 2`` inside each face, about ``level**2``
    times the vertex count on a closed mesh (``level=2`` queries about four
    times as many points as ``level=1``).

    References
    ----------
    Ericson, C. *Real-Time Collision Detection*, Morgan Kaufmann, 2005,
    §5.1.5 (closest point on a triangle).
    """
    a = _as_mesh(a, name="a")
    b = _as_mesh(b, name="b")
    level = as_int(level, name="level", low=1)
    if a.n_faces == 0 and b.n_faces == 0:
        return 0.0
    if a.n_faces == 0 or b.n_faces == 0:
        return math.inf
    ab = bvh.squared_distances(surface_samples(a, level), b).max()
    ba = bvh.squared_distances(surface_samples(b, level), a).max()
    return float(np.sqrt(max(ab, ba)))
