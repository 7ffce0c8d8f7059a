"""The triangle mesh: shared vertices, faces, and the topology and measures read from them.

See :mod:`volvis_ref.mesh` for the conventions (axis order, degenerate faces,
unused vertices). Every derived quantity (edges, fans, components, loops, the
distance hierarchy) is computed once, vectorised or in a kernel, and kept in
the mesh's cache; the arrays are read-only, so the cache never goes stale.
"""

from __future__ import annotations

from operator import attrgetter

import numpy as np

from volvis_ref import _union_find
from volvis_ref._validate import as_points, as_scalar, describe, read_only
from volvis_ref.mesh import _checks, _weld, boundary, bvh

__all__ = ["Mesh"]


def _degenerate(faces: np.ndarray) -> np.ndarray:
    """(m,) bool: the faces that repeat a vertex index."""
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    return (a == b) | (b == c) | (c == a)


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
    reach the mesh, and stored read-only. Topological queries are computed
    on first use and cached.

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
        verts = _checks.as_vertices(vertices, name="vertices")
        tris = _checks.as_faces(faces, verts.shape[0], name="faces")
        if normals is not None:
            nrm = _checks.as_vertices(normals, name="normals")
            if nrm.shape[0] != verts.shape[0]:
                raise ValueError(
                    f"normals must have one row per vertex ({verts.shape[0]}), "
                    f"got {nrm.shape[0]} rows"
                )
            normals = read_only(nrm)
        self._vertices = read_only(verts)
        self._faces = read_only(tris)
        self._normals = normals
        self._cache = {}

    @classmethod
    def _from_kernel(cls, vertices: np.ndarray, faces: np.ndarray,
                     normals: np.ndarray | None = None) -> Mesh:
        """A Mesh around arrays a volvis_ref kernel has just made, without copies.

        For library code only: the arrays must be fresh (no one else holds
        them), C-contiguous, ``vertices``/``normals`` (n, 3) float64 and finite,
        ``faces`` (m, 3) int64 indexing them. The mesh keeps read-only views
        of them. The public constructor checks and copies instead.
        """
        mesh = object.__new__(cls)
        mesh._vertices = read_only(vertices)
        mesh._faces = read_only(faces)
        mesh._normals = None if normals is None else read_only(normals)
        mesh._cache = {}
        return mesh

    # ----------------------------------------------------------------- basics
    vertices = property(attrgetter("_vertices"),
                        doc="(n, 3) float64, read-only: vertex positions.")
    faces = property(attrgetter("_faces"),
                     doc="(m, 3) int64, read-only: vertex indices of each triangle.")
    normals = property(attrgetter("_normals"),
                       doc="(n, 3) float64, read-only, or None: per-vertex normals.")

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
            counts=counts, edges=read_only(edges),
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
        n_fans, label = _union_find.components(np.int64(n_corners), a, b)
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
        _, label = _union_find.components(np.int64(self.n_vertices),
                                          np.ascontiguousarray(e[:, 0]),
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
        sequence, offsets = boundary.walk(
            np.int64(n_fans), label[h], label[head_corner],
            np.ascontiguousarray(t["tail"][h]), np.ascontiguousarray(t["head"][h]),
        )
        loops = tuple(read_only(sequence[offsets[i]:offsets[i + 1]].copy())
                      for i in range(offsets.shape[0] - 1))
        self._cache["loops"] = loops
        return list(loops)

    def has_degenerate_faces(self) -> bool:
        """True when some face repeats a vertex index."""
        return bool(np.any(_degenerate(self._faces)))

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
        return np.sqrt(bvh.squared_distances(pts, self))

    def hausdorff(self, other, *, level: int = 2) -> float:
        """Symmetric Hausdorff distance to ``other``; see :func:`~volvis_ref.mesh.hausdorff`."""
        from volvis_ref.mesh.distance import hausdorff

        return hausdorff(self, other, level=level)

    # ----------------------------------------------------------------- editing
    def remove_degenerate(self, *, area_tol: float | None = None) -> Mesh:
        """A copy without degenerate faces.

        Drops faces that repeat a vertex index and, if ``area_tol`` is given,
        faces of area ``<= area_tol``. Vertices are kept (indices unchanged).
        """
        keep = ~_degenerate(self._faces)
        if area_tol is not None:
            area_tol = as_scalar(area_tol, name="area_tol", nonnegative=True)
            keep &= self.face_areas() > area_tol
        return Mesh(self._vertices, self._faces[keep], normals=self._normals)

    def weld(self, *, tol: float = 0.0) -> Mesh:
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
            group = _weld.equal_positions(v)
        else:
            from scipy.spatial import cKDTree

            pairs = cKDTree(v).query_pairs(tol, output_type="ndarray").astype(np.int64)
            _, group = _union_find.components(np.int64(n), np.ascontiguousarray(pairs[:, 0]),
                                              np.ascontiguousarray(pairs[:, 1]))
        faces = _weld.lowest_index(group)[group][self._faces]
        faces = faces[~_degenerate(faces)]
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
    def load(cls, path) -> Mesh:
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
    def from_pyvista(cls, dataset) -> Mesh:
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
