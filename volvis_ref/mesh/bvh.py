"""A bounding-volume hierarchy of axis-aligned boxes over a mesh's faces, for exact distances.

:func:`squared_distances` answers "how far is each point from the surface"
by branch and bound: boxes that cannot hold a closer face than the best one
found so far are skipped, so every distance is exact (point to triangle, by
:mod:`volvis_ref.mesh._distance_kernels`) while only a few faces near each
point are measured. The hierarchy is built once per mesh and kept in the
mesh's cache.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import kernel, parallel_kernel, prange
from volvis_ref.mesh import _distance_kernels

__all__ = ["LEAF_SIZE", "build", "nearest_sqdist", "for_mesh", "squared_distances"]

#: Most faces in a leaf of the hierarchy.
LEAF_SIZE = 4


@kernel
def build(face_lo, face_hi, centroid, leaf_size):
    """Bounding-volume hierarchy of axis-aligned boxes over m faces.

    face_lo, face_hi, centroid : (m, 3) float64 per-face box corners and
    centroids. A node's faces are split at the midpoint of the longest side
    of their centroids' box; when that leaves fewer than an eighth of them on
    one side, at the median along that side instead.

    Returns ``(perm, node_lo, node_hi, left, start, count, depth)``: node 0 is
    the root; an inner node has children ``left[n]`` and ``left[n] + 1``; a
    leaf (``left[n] == -1``) holds faces ``perm[start[n]:start[n] + count[n]]``.
    """
    m = face_lo.shape[0]
    max_nodes = 2 * m
    perm = np.arange(m)
    node_lo = np.empty((max_nodes, 3))
    node_hi = np.empty((max_nodes, 3))
    left = np.full(max_nodes, -1, dtype=np.int64)
    start = np.zeros(max_nodes, dtype=np.int64)
    count = np.zeros(max_nodes, dtype=np.int64)
    stack_node = np.empty(max_nodes, dtype=np.int64)
    stack_s = np.empty(max_nodes, dtype=np.int64)
    stack_e = np.empty(max_nodes, dtype=np.int64)
    stack_d = np.empty(max_nodes, dtype=np.int64)
    sp = 1
    stack_node[0], stack_s[0], stack_e[0], stack_d[0] = 0, 0, m, 1
    n_nodes = 1
    depth = 1
    key = np.empty(m)
    while sp > 0:
        sp -= 1
        node, s, e, d = stack_node[sp], stack_s[sp], stack_e[sp], stack_d[sp]
        if d > depth:
            depth = d
        blo = np.full(3, np.inf)
        bhi = np.full(3, -np.inf)
        clo = np.full(3, np.inf)
        chi = np.full(3, -np.inf)
        for i in range(s, e):
            f = perm[i]
            for a in range(3):
                blo[a] = min(blo[a], face_lo[f, a])
                bhi[a] = max(bhi[a], face_hi[f, a])
                clo[a] = min(clo[a], centroid[f, a])
                chi[a] = max(chi[a], centroid[f, a])
        node_lo[node] = blo
        node_hi[node] = bhi
        if e - s <= leaf_size:
            start[node] = s
            count[node] = e - s
            continue
        axis = 0
        for a in range(1, 3):
            if chi[a] - clo[a] > chi[axis] - clo[axis]:
                axis = a
        mid = (s + e) // 2
        if chi[axis] > clo[axis]:
            split = 0.5 * (clo[axis] + chi[axis])
            i, j = s, e - 1
            while i <= j:
                if centroid[perm[i], axis] < split:
                    i += 1
                else:
                    perm[i], perm[j] = perm[j], perm[i]
                    j -= 1
            mid = i
            if 8 * (mid - s) < e - s or 8 * (e - mid) < e - s:
                for i in range(s, e):
                    key[i] = centroid[perm[i], axis]
                order = np.argsort(key[s:e])
                perm[s:e] = perm[s:e][order]
                mid = (s + e) // 2
        left[node] = n_nodes
        stack_node[sp], stack_s[sp], stack_e[sp], stack_d[sp] = n_nodes, s, mid, d + 1
        stack_node[sp + 1], stack_s[sp + 1], stack_e[sp + 1], stack_d[sp + 1] = (
            n_nodes + 1, mid, e, d + 1)
        sp += 2
        n_nodes += 2
    return (perm, node_lo[:n_nodes].copy(), node_hi[:n_nodes].copy(), left[:n_nodes].copy(),
            start[:n_nodes].copy(), count[:n_nodes].copy(), depth)


@parallel_kernel
def nearest_sqdist(points, vertices, faces, tree, out):
    """out[i] = squared distance from points[i] to the nearest face.

    ``tree`` is what :func:`build` returns for these faces. Depth-first
    branch and bound, nearer child first; a subtree whose box is no closer
    than the best face found so far is skipped, so the result is exact.
    """
    perm, node_lo, node_hi, left, start, count, depth = tree
    n = points.shape[0]
    for i in prange(n):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        stack = np.empty(depth + 2, dtype=np.int64)
        stack[0] = 0
        sp = 1
        best = np.inf
        while sp > 0:
            sp -= 1
            node = stack[sp]
            if _distance_kernels.box_sqdist(px, py, pz, node_lo[node], node_hi[node]) >= best:
                continue
            child = left[node]
            if child < 0:
                for t in range(start[node], start[node] + count[node]):
                    f = perm[t]
                    a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
                    d = _distance_kernels.point_triangle_sqdist(
                        px, py, pz,
                        vertices[a, 0], vertices[a, 1], vertices[a, 2],
                        vertices[b, 0], vertices[b, 1], vertices[b, 2],
                        vertices[c, 0], vertices[c, 1], vertices[c, 2],
                    )
                    if d < best:
                        best = d
                continue
            d0 = _distance_kernels.box_sqdist(px, py, pz, node_lo[child], node_hi[child])
            d1 = _distance_kernels.box_sqdist(px, py, pz, node_lo[child + 1], node_hi[child + 1])
            near, far, dn, df = child, child + 1, d0, d1
            if d1 < d0:
                near, far, dn, df = child + 1, child, d1, d0
            if df < best:
                stack[sp] = far
                sp += 1
            if dn < best:
                stack[sp] = near
                sp += 1
        out[i] = best


def for_mesh(mesh) -> tuple:
    """The hierarchy over ``mesh``'s faces (:func:`build`), built on first use and cached."""
    found = mesh._cache.get("bvh")
    if found is None:
        tri = mesh.vertices[mesh.faces]
        found = build(np.ascontiguousarray(tri.min(axis=1)), np.ascontiguousarray(tri.max(axis=1)),
                      np.ascontiguousarray(tri.mean(axis=1)), np.int64(LEAF_SIZE))
        mesh._cache["bvh"] = found
    return found


def squared_distances(points: np.ndarray, mesh) -> np.ndarray:
    """(p,) float64: exact squared distances from ``points`` (p, 3) to the faces of ``mesh``.

    ``inf`` for every point when the mesh has no face.
    """
    out = np.empty(points.shape[0], dtype=np.float64)
    if points.shape[0] == 0:
        return out
    if mesh.n_faces == 0:
        out[:] = np.inf
        return out
    nearest_sqdist(np.ascontiguousarray(points), mesh.vertices, mesh.faces, for_mesh(mesh), out)
    return out
