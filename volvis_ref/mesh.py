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
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterator, Sequence

import numpy as np

from volvis_ref._jit import kernel, parallel_kernel, prange
from volvis_ref._validate import as_int, as_points, as_scalar, describe

__all__ = ["Mesh", "Polylines", "hausdorff"]


# --------------------------------------------------------------------------- #
# validation helpers                                                          #
# --------------------------------------------------------------------------- #

def _is_empty_sequence(value) -> bool:
    return isinstance(value, (list, tuple)) and len(value) == 0


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr.flags.writeable = False
    return arr


def _as_vertices(value, *, name: str) -> np.ndarray:
    """(n, 3) float64 finite copy; n may be 0 (an empty mesh)."""
    if _is_empty_sequence(value):
        return np.empty((0, 3), dtype=np.float64)
    arr = as_points(value, name=name, dim=3, min_points=0)
    return np.array(arr, dtype=np.float64, order="C", copy=True)


def _as_faces(value, n_vertices: int, *, name: str = "faces") -> np.ndarray:
    """(m, 3) int64 copy with every index in [0, n_vertices)."""
    if _is_empty_sequence(value):
        return np.empty((0, 3), dtype=np.int64)
    if value is None or isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be an (m, 3) array of integers, got {describe(value)}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{name} must be a rectangular (m, 3) array of integers: {exc}") from None
    if arr.dtype.kind not in "iu":
        raise TypeError(f"{name} must be an (m, 3) array of integers, got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (m, 3), got {describe(arr)}")
    if arr.size:
        lo, hi = arr.min(), arr.max()
        if lo < 0 or hi >= n_vertices:
            bad = int(np.argwhere((arr < 0) | (arr >= n_vertices))[0][0])
            raise ValueError(
                f"{name} must index vertices 0..{n_vertices - 1}; row {bad} is "
                f"{arr[bad].tolist()}"
            )
    return np.array(arr, dtype=np.int64, order="C", copy=True)


def _as_mesh(value, *, name: str) -> "Mesh":
    if isinstance(value, Mesh):
        return value
    if isinstance(value, tuple) and len(value) == 2:
        return Mesh(value[0], value[1])
    raise TypeError(f"{name} must be a Mesh or a (vertices, faces) tuple, got {describe(value)}")


# --------------------------------------------------------------------------- #
# kernels                                                                     #
# --------------------------------------------------------------------------- #

@kernel
def _point_triangle_sqdist(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz):
    """Squared distance from point p to the closed triangle abc.

    Classifies p against the Voronoi regions of the triangle's vertices,
    edges and face (Ericson, *Real-Time Collision Detection*, 2005, §5.1.5).
    A triangle of zero area is treated as the union of its three edges.
    """
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    nx = aby * acz - abz * acy
    ny = abz * acx - abx * acz
    nz = abx * acy - aby * acx
    area2 = nx * nx + ny * ny + nz * nz
    scale = (abx * abx + aby * aby + abz * abz) * (acx * acx + acy * acy + acz * acz)
    if area2 <= 1e-24 * scale or area2 == 0.0:
        best = _point_segment_sqdist(px, py, pz, ax, ay, az, bx, by, bz)
        d = _point_segment_sqdist(px, py, pz, bx, by, bz, cx, cy, cz)
        if d < best:
            best = d
        d = _point_segment_sqdist(px, py, pz, cx, cy, cz, ax, ay, az)
        if d < best:
            best = d
        return best
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return apx * apx + apy * apy + apz * apz
    bpx, bpy, bpz = px - bx, py - by, pz - bz
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return bpx * bpx + bpy * bpy + bpz * bpz
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        qx, qy, qz = ax + v * abx - px, ay + v * aby - py, az + v * abz - pz
        return qx * qx + qy * qy + qz * qz
    cpx, cpy, cpz = px - cx, py - cy, pz - cz
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return cpx * cpx + cpy * cpy + cpz * cpz
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        qx, qy, qz = ax + w * acx - px, ay + w * acy - py, az + w * acz - pz
        return qx * qx + qy * qy + qz * qz
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        qx = bx + w * (cx - bx) - px
        qy = by + w * (cy - by) - py
        qz = bz + w * (cz - bz) - pz
        return qx * qx + qy * qy + qz * qz
    # Inside the face region: distance to the plane.
    t = nx * apx + ny * apy + nz * apz
    return t * t / area2


@kernel
def _point_segment_sqdist(px, py, pz, ax, ay, az, bx, by, bz):
    """Squared distance from point p to the closed segment ab."""
    ux, uy, uz = bx - ax, by - ay, bz - az
    wx, wy, wz = px - ax, py - ay, pz - az
    uu = ux * ux + uy * uy + uz * uz
    t = 0.0
    if uu > 0.0:
        t = (ux * wx + uy * wy + uz * wz) / uu
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
    qx, qy, qz = wx - t * ux, wy - t * uy, wz - t * uz
    return qx * qx + qy * qy + qz * qz


@kernel
def _components(n, a, b):
    """Connected components of the graph on nodes 0..n-1 with edges (a[i], b[i]).

    Union-find with path halving. Returns ``(n_components, label)``; labels
    are numbered in the order of each component's lowest node.
    """
    parent = np.arange(n)
    for i in range(a.shape[0]):
        x = a[i]
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        y = b[i]
        while parent[y] != y:
            parent[y] = parent[parent[y]]
            y = parent[y]
        if x < y:
            parent[y] = x
        elif y < x:
            parent[x] = y
    label = np.empty(n, dtype=np.int64)
    n_labels = 0
    for v in range(n):
        r = v
        while parent[r] != r:
            r = parent[r]
        if r == v:
            label[v] = n_labels
            n_labels += 1
        else:
            label[v] = label[r]
    return n_labels, label


@kernel
def _walk_boundary(n_nodes, tail, head, tail_vertex, head_vertex):
    """Decompose boundary edges into trails by a greedy walk.

    Edges are numbered 0..e-1 (``tail``/``head`` are fan-vertex nodes in
    [0, n_nodes), ``tail_vertex``/``head_vertex`` the mesh vertex indices).
    A trail starts at the lowest-numbered unused edge, from its tail, and
    repeatedly leaves the current node along its lowest-numbered unused edge
    until the node has none left.

    Returns ``(sequence, offsets)``: trail t visits the mesh vertices
    ``sequence[offsets[t]:offsets[t + 1]]`` (both end points included).
    """
    e = tail.shape[0]
    degree = np.zeros(n_nodes + 1, dtype=np.int64)
    for i in range(e):
        degree[tail[i] + 1] += 1
        if head[i] != tail[i]:
            degree[head[i] + 1] += 1
    for v in range(n_nodes):
        degree[v + 1] += degree[v]
    start = degree
    fill = start[:-1].copy()
    adjacency = np.empty(start[n_nodes], dtype=np.int64)
    for i in range(e):
        adjacency[fill[tail[i]]] = i
        fill[tail[i]] += 1
        if head[i] != tail[i]:
            adjacency[fill[head[i]]] = i
            fill[head[i]] += 1
    cursor = start[:-1].copy()
    used = np.zeros(e, dtype=np.bool_)
    sequence = np.empty(2 * e, dtype=np.int64)
    offsets = np.empty(e + 1, dtype=np.int64)
    offsets[0] = 0
    pos = 0
    n_trails = 0
    for e0 in range(e):
        if used[e0]:
            continue
        used[e0] = True
        sequence[pos] = tail_vertex[e0]
        sequence[pos + 1] = head_vertex[e0]
        pos += 2
        node = head[e0]
        while True:
            c = cursor[node]
            stop = start[node + 1]
            while c < stop and used[adjacency[c]]:
                c += 1
            cursor[node] = c
            if c == stop:
                break
            edge = adjacency[c]
            used[edge] = True
            if tail[edge] == node:
                node = head[edge]
                sequence[pos] = head_vertex[edge]
            else:
                node = tail[edge]
                sequence[pos] = tail_vertex[edge]
            pos += 1
        n_trails += 1
        offsets[n_trails] = pos
    return sequence[:pos], offsets[: n_trails + 1]


_LEAF_SIZE = 4


@kernel
def _bvh_build(face_lo, face_hi, centroid, leaf_size):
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


@kernel
def _box_sqdist(px, py, pz, lo, hi):
    """Squared distance from point p to the box [lo, hi] (0 inside)."""
    d = 0.0
    if px < lo[0]:
        d += (lo[0] - px) * (lo[0] - px)
    elif px > hi[0]:
        d += (px - hi[0]) * (px - hi[0])
    if py < lo[1]:
        d += (lo[1] - py) * (lo[1] - py)
    elif py > hi[1]:
        d += (py - hi[1]) * (py - hi[1])
    if pz < lo[2]:
        d += (lo[2] - pz) * (lo[2] - pz)
    elif pz > hi[2]:
        d += (pz - hi[2]) * (pz - hi[2])
    return d


@parallel_kernel
def _bvh_sqdist(points, vertices, faces, perm, node_lo, node_hi, left, start, count, depth,
                out):
    """out[i] = squared distance from points[i] to the nearest face.

    Depth-first branch and bound in the hierarchy of :func:`_bvh_build`,
    nearer child first; a subtree whose box is no closer than the best face
    found so far is skipped, so the result is exact.
    """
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
            if _box_sqdist(px, py, pz, node_lo[node], node_hi[node]) >= best:
                continue
            child = left[node]
            if child < 0:
                for t in range(start[node], start[node] + count[node]):
                    f = perm[t]
                    a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
                    d = _point_triangle_sqdist(
                        px, py, pz,
                        vertices[a, 0], vertices[a, 1], vertices[a, 2],
                        vertices[b, 0], vertices[b, 1], vertices[b, 2],
                        vertices[c, 0], vertices[c, 1], vertices[c, 2],
                    )
                    if d < best:
                        best = d
                continue
            d0 = _box_sqdist(px, py, pz, node_lo[child], node_hi[child])
            d1 = _box_sqdist(px, py, pz, node_lo[child + 1], node_hi[child + 1])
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


# --------------------------------------------------------------------------- #
# Mesh                                                                        #
# --------------------------------------------------------------------------- #

class Mesh:
    """A triangle mesh with shared vertices.

    Parameters
    ----------
    vertices : (n, 3) array_like of float
        Vertex positions in physical coordinates, axis order ``[i, j, k]``.
        Must be finite. ``n`` may be 0 (an empty mesh, e.g. an isosurface at
        a level outside the data's range).
    faces : (m, 3) array_like of int
        Vertex indices of each triangle, each in ``[0, n)``. The order of a
        face's indices is its orientation: the face normal is
        ``cross(v1 - v0, v2 - v0)``.
    normals : (n, 3) array_like of float, optional
        Per-vertex normals (not normalised by the mesh).

    Raises
    ------
    TypeError
        ``faces`` is not an integer array, or an argument is not numeric.
    ValueError
        Wrong shapes, non-finite vertices or normals, indices out of range.

    Notes
    -----
    The arrays are copied, so later changes to the caller's arrays do not
    reach the mesh, and stored read-only. Topological queries are cached;
    on a mesh of two million faces all of them together take a few seconds.

    Definitions used by the topological queries:

    * An *edge* is an unordered pair of vertex indices consecutive in a face;
      its *valence* is the number of faces that use it.
    * A *boundary edge* has valence 1.
    * The *fan* of a vertex ``v`` is a set of faces around ``v`` joined by
      edges ``(v, w)``: two faces incident to ``v`` are in the same fan if a
      chain of faces around ``v``, consecutive ones sharing an edge that
      contains ``v``, joins them.
    """

    __slots__ = ("_vertices", "_faces", "_normals", "_cache")

    def __init__(self, vertices, faces, normals=None):
        verts = _as_vertices(vertices, name="vertices")
        tris = _as_faces(faces, verts.shape[0], name="faces")
        if normals is not None:
            nrm = _as_vertices(normals, name="normals")
            if nrm.shape[0] != verts.shape[0]:
                raise ValueError(
                    f"normals must have one row per vertex ({verts.shape[0]}), "
                    f"got {nrm.shape[0]} rows"
                )
            normals = _readonly(nrm)
        self._vertices = _readonly(verts)
        self._faces = _readonly(tris)
        self._normals = normals
        self._cache = {}

    @classmethod
    def _from_kernel(cls, vertices: np.ndarray, faces: np.ndarray,
                     normals: np.ndarray | None = None) -> "Mesh":
        """A Mesh around arrays a volvis_ref kernel has just made, without copies.

        For library code only: the arrays must be fresh (no one else holds
        them), C-contiguous, ``vertices``/``normals`` (n, 3) float64 and finite,
        ``faces`` (m, 3) int64 indexing them. They are made read-only here.
        The public constructor checks and copies instead.
        """
        mesh = object.__new__(cls)
        mesh._vertices = _readonly(vertices)
        mesh._faces = _readonly(faces)
        mesh._normals = None if normals is None else _readonly(normals)
        mesh._cache = {}
        return mesh

    # ----------------------------------------------------------------- basics
    @property
    def vertices(self) -> np.ndarray:
        """(n, 3) float64, read-only: vertex positions."""
        return self._vertices

    @property
    def faces(self) -> np.ndarray:
        """(m, 3) int64, read-only: vertex indices of each triangle."""
        return self._faces

    @property
    def normals(self) -> np.ndarray | None:
        """(n, 3) float64, read-only, or None: per-vertex normals."""
        return self._normals

    @property
    def n_vertices(self) -> int:
        """Number of vertices, used by faces or not."""
        return int(self._vertices.shape[0])

    @property
    def n_faces(self) -> int:
        """Number of faces, degenerate ones included."""
        return int(self._faces.shape[0])

    def __repr__(self) -> str:
        return f"Mesh(n_vertices={self.n_vertices}, n_faces={self.n_faces})"

    # ------------------------------------------------------------ edge table
    def _edge_table(self) -> dict:
        """Half-edges grouped by undirected edge (computed once).

        Half-edge ``h = 3 * f + k`` runs from corner ``h`` (vertex
        ``faces[f, k]``) to corner ``3 * f + (k + 1) % 3``.
        """
        table = self._cache.get("edges")
        if table is not None:
            return table
        f = self._faces
        n = max(self.n_vertices, 1)
        tail = f.reshape(-1)
        head = f[:, [1, 2, 0]].reshape(-1)
        lo = np.minimum(tail, head)
        hi = np.maximum(tail, head)
        key = lo * n + hi
        order = np.argsort(key)
        sorted_key = key[order]
        h = sorted_key.shape[0]
        first = np.ones(h, dtype=bool)
        if h:
            first[1:] = sorted_key[1:] != sorted_key[:-1]
        starts = np.flatnonzero(first)
        counts = np.diff(np.append(starts, h))
        representative = order[starts]
        edges = np.empty((starts.shape[0], 2), dtype=np.int64)
        edges[:, 0] = lo[representative]
        edges[:, 1] = hi[representative]
        forward = (np.add.reduceat((tail <= head)[order].astype(np.int64), starts)
                   if h else np.zeros(0, dtype=np.int64))
        table = dict(
            tail=tail, head=head, order=order, first=first, starts=starts,
            counts=counts, edges=_readonly(edges),
            forward=forward,
        )
        self._cache["edges"] = table
        return table

    def _fans(self) -> tuple[int, np.ndarray]:
        """Connected components of face corners around their vertex.

        Returns ``(n_fans, label)`` with ``label`` (3 m,) the fan of each
        corner ``3 * f + k``.
        """
        cached = self._cache.get("fans")
        if cached is not None:
            return cached
        t = self._edge_table()
        order, first, tail = t["order"], t["first"], t["tail"]
        n_corners = tail.shape[0]
        if n_corners == 0:
            result = (0, np.empty(0, dtype=np.int64))
            self._cache["fans"] = result
            return result
        # consecutive half-edges of the same undirected edge
        same = ~first[1:]
        h1 = order[:-1][same]
        h2 = order[1:][same]
        head_corner = np.arange(n_corners, dtype=np.int64)
        head_corner = head_corner - head_corner % 3 + (head_corner % 3 + 1) % 3
        parallel = tail[h1] == tail[h2]
        a = np.concatenate([h1, head_corner[h1]])
        b = np.concatenate([np.where(parallel, h2, head_corner[h2]),
                            np.where(parallel, head_corner[h2], h2)])
        n_fans, label = _components(np.int64(n_corners), a, b)
        result = (int(n_fans), label)
        self._cache["fans"] = result
        return result

    def _used_vertices(self) -> np.ndarray:
        used = self._cache.get("used")
        if used is None:
            used = np.zeros(self.n_vertices, dtype=bool)
            used[self._faces.reshape(-1)] = True
            self._cache["used"] = used
        return used

    # ---------------------------------------------------------------- topology
    def edges(self) -> np.ndarray:
        """Unique undirected edges.

        Returns
        -------
        (e, 2) int64, read-only
            Each row ``(a, b)`` with ``a <= b`` (``a == b`` only for edges of
            degenerate faces), rows sorted lexicographically.
        """
        return self._edge_table()["edges"]

    def edge_valence(self) -> np.ndarray:
        """(e,) int64: number of faces using each edge of :meth:`edges`."""
        return self._edge_table()["counts"].copy()

    def euler_characteristic(self) -> int:
        """Euler characteristic ``V - E + F``.

        ``V`` counts only the vertices used by at least one face, ``E`` the
        unique undirected edges (:meth:`edges`) and ``F`` all faces. A closed
        orientable surface of genus g has ``2 - 2 g`` (sphere 2, torus 0);
        a disc has 1; an empty mesh has 0.
        """
        v = int(np.count_nonzero(self._used_vertices()))
        return v - int(self.edges().shape[0]) + self.n_faces

    def n_components(self) -> int:
        """Number of connected components.

        Two faces are connected when a chain of faces, consecutive ones
        sharing at least one vertex, joins them; so two triangles touching at
        a single vertex (a bow-tie) form one component. Unused vertices are
        not components. Equivalently: the connected components of the graph
        of the mesh's edges, counted over the used vertices.
        """
        cached = self._cache.get("n_components")
        if cached is not None:
            return cached
        if self.n_faces == 0:
            self._cache["n_components"] = 0
            return 0
        e = self.edges()
        _, label = _components(np.int64(self.n_vertices), np.ascontiguousarray(e[:, 0]),
                               np.ascontiguousarray(e[:, 1]))
        result = int(np.unique(label[self._used_vertices()]).shape[0])
        self._cache["n_components"] = result
        return result

    def boundary_edges(self) -> np.ndarray:
        """(b, 2) int64: the edges used by exactly one face, as that face
        traverses them (so on an oriented mesh they chain head to tail),
        in the order of :meth:`edges`."""
        t = self._edge_table()
        single = t["starts"][t["counts"] == 1]
        h = t["order"][single]
        return np.stack([t["tail"][h], t["head"][h]], axis=1)

    def boundary_loops(self) -> list[np.ndarray]:
        """The boundary as closed loops of vertex indices.

        Boundary edges (used by exactly one face) are joined at vertices of
        the same fan, so two holes touching at one vertex (or the two
        triangles of a bow-tie) give separate loops. The decomposition is a
        greedy walk: a loop starts with the lowest-numbered unused boundary
        edge (numbered as in :meth:`edges`), in the direction its face
        traverses it, and repeatedly follows the lowest-numbered unused
        boundary edge at the current fan vertex until none is left.

        Returns
        -------
        list of (k_i + 1,) int64 arrays
            Vertex indices along each loop; a closed loop ends on its first
            index (repeated), so loop ``i`` has ``k_i`` edges. On an oriented
            mesh each loop runs in the direction of its faces. On a mesh that
            is edge-manifold every loop is closed; elsewhere (an edge shared
            by three faces) a walk can end on another vertex, and the
            returned chain is open. ``len(mesh.boundary_loops())`` is the
            number of boundary loops (0 for a closed surface, 1 for a disc).
        """
        cached = self._cache.get("loops")
        if cached is not None:
            return list(cached)
        t = self._edge_table()
        n_fans, label = self._fans()
        single = t["starts"][t["counts"] == 1]
        h = t["order"][single]
        head_corner = h - h % 3 + (h % 3 + 1) % 3
        sequence, offsets = _walk_boundary(
            np.int64(n_fans), label[h], label[head_corner],
            np.ascontiguousarray(t["tail"][h]), np.ascontiguousarray(t["head"][h]),
        )
        loops = tuple(_readonly(sequence[offsets[i]:offsets[i + 1]].copy())
                      for i in range(offsets.shape[0] - 1))
        self._cache["loops"] = loops
        return list(loops)

    def has_degenerate_faces(self) -> bool:
        """True when some face repeats a vertex index."""
        f = self._faces
        return bool(np.any((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 2] == f[:, 0])))

    def is_edge_manifold(self) -> bool:
        """True when no edge is used by more than two faces and no face is
        degenerate."""
        if self.has_degenerate_faces():
            return False
        counts = self._edge_table()["counts"]
        return bool(counts.size == 0 or counts.max() <= 2)

    def is_manifold(self) -> bool:
        """True for a (possibly bounded) 2-manifold.

        Edge-manifold (:meth:`is_edge_manifold`: every edge in one or two
        faces, no degenerate face) and vertex-manifold: the faces around each
        used vertex form a single fan (a disc or half-disc), so a bow-tie,
        two triangles sharing only a vertex, is not manifold. Orientation is
        not required (see :meth:`is_oriented`). An empty mesh is manifold.
        """
        if not self.is_edge_manifold():
            return False
        n_fans, _ = self._fans()
        return n_fans == int(np.count_nonzero(self._used_vertices()))

    def is_oriented(self) -> bool:
        """True when neighbouring faces agree on orientation.

        Every edge used by two faces is traversed once in each direction, and
        no edge is used by more than two faces.
        """
        t = self._edge_table()
        counts, forward = t["counts"], t["forward"]
        if counts.size and counts.max() > 2:
            return False
        two = counts == 2
        return bool(np.all(forward[two] == 1))

    def is_watertight(self) -> bool:
        """True for a closed surface: manifold and without boundary edges.
        An empty mesh counts as watertight."""
        if not self.is_manifold():
            return False
        return not bool(np.any(self._edge_table()["counts"] == 1))

    # --------------------------------------------------------------- measures
    def face_areas(self) -> np.ndarray:
        """(m,) float64: area of each face (0 for degenerate ones)."""
        v, f = self._vertices, self._faces
        a = v[f[:, 0]]
        n = np.cross(v[f[:, 1]] - a, v[f[:, 2]] - a)
        return 0.5 * np.sqrt(np.einsum("ij,ij->i", n, n))

    def area(self) -> float:
        """Total surface area, in squared physical units."""
        return float(self.face_areas().sum())

    def volume(self) -> float:
        """Enclosed volume, by the divergence theorem.

        ``sum(dot(v0, cross(v1, v2))) / 6`` over the faces: positive when
        the faces are oriented with normals ``cross(v1 - v0, v2 - v0)``
        pointing outwards, negative when they point inwards.

        Raises
        ------
        ValueError
            If the mesh is not watertight or not oriented (the sum would then
            depend on the position of the origin).
        """
        if not self.is_watertight():
            raise ValueError("volume needs a closed (watertight) mesh; this mesh has "
                             f"{len(self.boundary_loops())} boundary loop(s)"
                             + ("" if self.is_manifold() else " and is not manifold"))
        if not self.is_oriented():
            raise ValueError("volume needs a consistently oriented mesh; some edge is "
                             "traversed twice in the same direction")
        v, f = self._vertices, self._faces
        # centre for accuracy: the result does not depend on the origin
        c = v.mean(axis=0) if v.shape[0] else np.zeros(3)
        a, b, d = v[f[:, 0]] - c, v[f[:, 1]] - c, v[f[:, 2]] - c
        return float(np.einsum("ij,ij->i", a, np.cross(b, d)).sum() / 6.0)

    def distance(self, points) -> np.ndarray:
        """Unsigned distance from points to the surface.

        Parameters
        ----------
        points : (p, 3) array_like of float

        Returns
        -------
        (p,) float64
            Exact Euclidean distance from each point to the closest point on
            any face (``inf`` for an empty mesh).
        """
        pts = as_points(points, name="points", dim=3, min_points=0)
        return np.sqrt(_sqdist_to_mesh(pts, self))

    def hausdorff(self, other, *, level: int = 2) -> float:
        """Symmetric Hausdorff distance to ``other``; see :func:`hausdorff`."""
        return hausdorff(self, other, level=level)

    # ----------------------------------------------------------------- editing
    def remove_degenerate(self, *, area_tol: float | None = None) -> "Mesh":
        """A copy without degenerate faces.

        Drops faces that repeat a vertex index and, if ``area_tol`` is given,
        faces of area ``<= area_tol``. Vertices are kept (indices unchanged).
        """
        keep = ~((self._faces[:, 0] == self._faces[:, 1])
                 | (self._faces[:, 1] == self._faces[:, 2])
                 | (self._faces[:, 2] == self._faces[:, 0]))
        if area_tol is not None:
            area_tol = as_scalar(area_tol, name="area_tol", nonnegative=True)
            keep &= self.face_areas() > area_tol
        return Mesh(self._vertices, self._faces[keep], normals=self._normals)

    def weld(self, *, tol: float = 0.0) -> "Mesh":
        """Merge coincident vertices.

        Vertices joined by a chain of pairs at distance ``<= tol`` become one
        (single linkage; ``tol = 0`` merges exactly equal positions). Each
        merged vertex keeps the position and normal of its lowest-indexed
        member. Faces that become degenerate are dropped, and vertices no
        face uses are removed.
        """
        tol = as_scalar(tol, name="tol", nonnegative=True)
        v = self._vertices
        n = v.shape[0]
        if n == 0:
            return Mesh(v, self._faces, normals=self._normals)
        if tol == 0.0:
            order = np.lexsort((v[:, 2], v[:, 1], v[:, 0]))
            sv = v[order]
            new_group = np.ones(n, dtype=bool)
            new_group[1:] = np.any(sv[1:] != sv[:-1], axis=1)
            group = np.empty(n, dtype=np.int64)
            group[order] = np.cumsum(new_group) - 1
        else:
            from scipy.spatial import cKDTree

            pairs = cKDTree(v).query_pairs(tol, output_type="ndarray").astype(np.int64)
            _, group = _components(np.int64(n), np.ascontiguousarray(pairs[:, 0]),
                                   np.ascontiguousarray(pairs[:, 1]))
        # representative: lowest index in each group
        n_groups = int(group.max()) + 1
        rep = np.full(n_groups, n, dtype=np.int64)
        np.minimum.at(rep, group, np.arange(n, dtype=np.int64))
        target = rep[group]
        faces = target[self._faces]
        keep = ~((faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2])
                 | (faces[:, 2] == faces[:, 0]))
        faces = faces[keep]
        used = np.zeros(n, dtype=bool)
        used[faces.reshape(-1)] = True
        new_index = np.cumsum(used) - 1
        normals = None if self._normals is None else self._normals[used]
        return Mesh(v[used], new_index[faces], normals=normals)

    # ------------------------------------------------------------------- files
    def save(self, path, *, binary: bool = True):
        """Write the mesh to a ``.ply``, ``.obj``, ``.stl`` or ``.vtp`` file.

        The extension chooses the format; see :func:`volvis_ref._mesh_io.save_mesh`
        for what each format keeps (STL drops normals and vertex sharing, PLY
        and STL store float32, OBJ and VTP keep float64 vertices). ``binary`` selects
        binary or text PLY, STL and VTP; OBJ is always text. Returns the
        ``pathlib.Path`` written.
        """
        from volvis_ref._mesh_io import save_mesh

        return save_mesh(path, self, binary=binary)

    @classmethod
    def load(cls, path) -> "Mesh":
        """Read a mesh from a ``.ply``, ``.obj``, ``.stl`` or ``.vtp`` file.

        float64 vertices, int64 faces, normals where the file has them;
        polygons are triangulated and an STL file's equal corners are merged
        (see :func:`volvis_ref._mesh_io.load_mesh`). Raises ``ValueError``
        for an unknown extension or an unreadable file and
        ``FileNotFoundError`` for a missing one.
        """
        from volvis_ref._mesh_io import load_mesh

        return load_mesh(path)

    # ----------------------------------------------------------------- pyvista
    def to_pyvista(self):
        """A ``pyvista.PolyData`` with the same points and triangles.

        Coordinates are passed as they are (the mesh's ``[i, j, k]`` become
        VTK's x, y, z); normals, if any, go to ``point_data["Normals"]``.
        """
        import pyvista as pv

        if self.n_faces:
            poly = pv.PolyData.from_regular_faces(np.array(self._vertices), np.array(self._faces))
        else:
            poly = pv.PolyData(np.array(self._vertices)) if self.n_vertices else pv.PolyData()
        if self._normals is not None and self.n_vertices:
            poly.point_data["Normals"] = np.array(self._normals)
        return poly

    @classmethod
    def from_pyvista(cls, dataset) -> "Mesh":
        """A Mesh from a pyvista dataset.

        Polygons are triangulated first; lines and vertex cells are ignored.
        A dataset other than ``PolyData`` contributes its outer surface.
        Point data ``"Normals"`` of shape (n, 3), if present, is kept.
        """
        import pyvista as pv

        if not isinstance(dataset, pv.DataSet):
            raise TypeError(f"dataset must be a pyvista dataset, got {describe(dataset)}")
        poly = dataset if isinstance(dataset, pv.PolyData) else dataset.extract_surface()
        if poly.n_points == 0:
            return cls(np.empty((0, 3)), np.empty((0, 3), dtype=np.int64))
        tri = poly.triangulate()
        points = np.asarray(tri.points, dtype=np.float64)
        cells = np.asarray(tri.faces, dtype=np.int64)
        if cells.size == 0:
            faces = np.empty((0, 3), dtype=np.int64)
        else:
            cells = cells.reshape(-1, 4)
            if not np.all(cells[:, 0] == 3):
                raise ValueError("dataset could not be triangulated")
            faces = cells[:, 1:]
        poly = tri
        normals = None
        nrm = poly.point_data.get("Normals") if "Normals" in poly.point_data else None
        if nrm is not None and np.asarray(nrm).shape == points.shape:
            normals = np.asarray(nrm, dtype=np.float64)
        return cls(points, faces, normals=normals)


# --------------------------------------------------------------------------- #
# distances                                                                   #
# --------------------------------------------------------------------------- #

def _bvh(mesh: Mesh) -> tuple:
    """The mesh's bounding-volume hierarchy over its faces (built once)."""
    tree = mesh._cache.get("bvh")
    if tree is None:
        tri = mesh.vertices[mesh.faces]
        tree = _bvh_build(np.ascontiguousarray(tri.min(axis=1)),
                          np.ascontiguousarray(tri.max(axis=1)),
                          np.ascontiguousarray(tri.mean(axis=1)), np.int64(_LEAF_SIZE))
        mesh._cache["bvh"] = tree
    return tree


def _sqdist_to_mesh(points: np.ndarray, mesh: Mesh) -> np.ndarray:
    """Exact squared distances from points (p, 3) to the faces of ``mesh``
    (``inf`` when it has none), by branch and bound in a bounding-volume
    hierarchy of axis-aligned boxes."""
    out = np.empty(points.shape[0], dtype=np.float64)
    if points.shape[0] == 0:
        return out
    if mesh.n_faces == 0:
        out[:] = np.inf
        return out
    perm, node_lo, node_hi, node_left, node_start, node_count, depth = _bvh(mesh)
    _bvh_sqdist(np.ascontiguousarray(points), mesh.vertices, mesh.faces, perm, node_lo,
                node_hi, node_left, node_start, node_count, depth, out)
    return out


def _surface_samples(mesh: Mesh, level: int) -> np.ndarray:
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
    ab = _sqdist_to_mesh(_surface_samples(a, level), b).max()
    ba = _sqdist_to_mesh(_surface_samples(b, level), a).max()
    return float(np.sqrt(max(ab, ba)))


# --------------------------------------------------------------------------- #
# Polylines                                                                   #
# --------------------------------------------------------------------------- #

class Polylines:
    """A set of open and closed polylines in 2D or 3D.

    Parameters
    ----------
    lines : sequence of (n_i, d) array_like of float, or Polylines
        Points of each line in physical coordinates (axis order ``[i, j]`` or
        ``[i, j, k]``), all with the same ``d`` in {2, 3}, finite. A closed
        line ends on its first point (the point is repeated).
    closed : bool or sequence of bool, optional
        Which lines are closed. ``None`` (default) infers it: a line with at
        least 3 points whose last point equals its first exactly is closed.
        A line flagged closed whose last point differs from its first gets
        the first point appended.
    dim : int, optional
        ``d``, needed only to build an empty set (default 2 then).

    Notes
    -----
    Open lines need at least 2 points, closed ones at least 3 (the repeated
    point included). Arrays are copied and stored read-only.
    """

    __slots__ = ("_lines", "_closed", "_dim", "_segments")

    def __init__(self, lines, *, closed=None, dim: int | None = None):
        if isinstance(lines, Polylines):
            if closed is None:
                closed = lines.closed
            lines = list(lines)
        if isinstance(lines, np.ndarray) or not isinstance(lines, Sequence) or isinstance(
                lines, (str, bytes)):
            raise TypeError("lines must be a list of (n, d) arrays (wrap a single line in "
                            f"a list), got {describe(lines)}")
        if dim is not None:
            dim = as_int(dim, name="dim", low=2, high=3)
        n_lines = len(lines)
        if closed is None:
            flags = None
        elif isinstance(closed, (bool, np.bool_)):
            flags = np.full(n_lines, bool(closed))
        else:
            flags = np.asarray(closed)
            if flags.dtype != bool or flags.shape != (n_lines,):
                raise ValueError(f"closed must be a bool or {n_lines} bools, got {describe(closed)}")
        out = []
        closed_out = np.empty(n_lines, dtype=bool)
        for i, line in enumerate(lines):
            name = f"lines[{i}]"
            pts = as_points(line, name=name, min_points=1)
            if pts.shape[1] not in (2, 3):
                raise ValueError(f"{name} must have 2 or 3 columns, got {describe(pts)}")
            if dim is None:
                dim = pts.shape[1]
            elif pts.shape[1] != dim:
                raise ValueError(f"{name} has {pts.shape[1]} columns; the other lines have {dim}")
            ends_on_start = pts.shape[0] >= 2 and bool(np.all(pts[0] == pts[-1]))
            if flags is None:
                is_closed = ends_on_start and pts.shape[0] >= 3
            else:
                is_closed = bool(flags[i])
                if is_closed and not ends_on_start:
                    pts = np.concatenate([pts, pts[:1]], axis=0)
            need = 3 if is_closed else 2
            if pts.shape[0] < need:
                kind = "a closed" if is_closed else "an open"
                raise ValueError(f"{name} is {kind} line of {pts.shape[0]} point(s); "
                                 f"it needs at least {need}")
            out.append(_readonly(np.array(pts, dtype=np.float64, order="C", copy=True)))
            closed_out[i] = is_closed
        self._lines = tuple(out)
        self._closed = _readonly(closed_out)
        self._dim = 2 if dim is None else int(dim)
        self._segments = None

    @property
    def closed(self) -> np.ndarray:
        """(k,) bool, read-only: which lines are closed."""
        return self._closed

    @property
    def dim(self) -> int:
        """Number of coordinates per point (2 or 3)."""
        return self._dim

    @property
    def n_points(self) -> int:
        """Total number of stored points (a closed line's repeated end counts)."""
        return int(sum(line.shape[0] for line in self._lines))

    def _offsets(self) -> np.ndarray:
        sizes = np.array([line.shape[0] for line in self._lines], dtype=np.int64)
        return np.concatenate([[0], np.cumsum(sizes)])

    @property
    def segments(self) -> np.ndarray:
        """(s, 2, d) float64, read-only: every segment of every line, in order
        (a closed line's closing segment included)."""
        if self._segments is None:
            if not self._lines:
                seg = np.empty((0, 2, self._dim), dtype=np.float64)
            else:
                pts = np.concatenate(self._lines, axis=0)
                last = self._offsets()[1:] - 1
                starts = np.setdiff1d(np.arange(pts.shape[0] - 1), last[:-1])
                seg = np.stack([pts[starts], pts[starts + 1]], axis=1)
            self._segments = _readonly(np.ascontiguousarray(seg))
        return self._segments

    def length(self, *, per_line: bool = False):
        """Total length, or ``(k,)`` float64 lengths of each line if
        ``per_line``."""
        seg = self.segments
        seg_len = np.sqrt(((seg[:, 1] - seg[:, 0]) ** 2).sum(axis=1))
        if not per_line:
            return float(seg_len.sum())
        counts = np.array([line.shape[0] - 1 for line in self._lines], dtype=np.int64)
        line_id = np.repeat(np.arange(len(self._lines)), counts)
        return np.bincount(line_id, weights=seg_len, minlength=len(self._lines))

    def __len__(self) -> int:
        return len(self._lines)

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter(self._lines)

    def __getitem__(self, index):
        if isinstance(index, slice):
            picked = list(range(len(self._lines)))[index]
            return Polylines([self._lines[i] for i in picked],
                             closed=self._closed[picked] if picked else False, dim=self._dim)
        if isinstance(index, (bool, np.bool_)) or not isinstance(index, numbers.Integral):
            raise TypeError(f"index must be an integer or a slice, got {describe(index)}")
        return self._lines[index]

    def __repr__(self) -> str:
        return (f"Polylines({len(self)} lines, {int(self._closed.sum())} closed, "
                f"{self.n_points} points, dim={self._dim})")

    def to_pyvista(self):
        """A ``pyvista.PolyData`` with one polyline cell per line.

        2D points get a third coordinate 0; a closed line's cell reuses its
        first point id at the end instead of storing the point twice.
        """
        import pyvista as pv

        if not self._lines:
            return pv.PolyData()
        points, cells, base = [], [], 0
        for line, is_closed in zip(self._lines, self._closed):
            own = line[:-1] if is_closed else line
            ids = np.arange(base, base + own.shape[0])
            if is_closed:
                ids = np.append(ids, base)
            cells.append(np.concatenate([[ids.shape[0]], ids]))
            points.append(own)
            base += own.shape[0]
        pts = np.concatenate(points, axis=0)
        if self._dim == 2:
            pts = np.column_stack([pts, np.zeros(pts.shape[0])])
        return pv.PolyData(pts, lines=np.concatenate(cells).astype(np.int64))
