"""Consistent orientation of unoriented normals by propagation along a spanning tree."""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import kernel
from volvis_ref._validate import as_int, as_points

__all__ = ["orient_normals"]

#: Added to every edge weight so that weight-0 edges (parallel normals) stay
#: edges of the sparse graph (scipy drops explicit zeros).
_EDGE_EPS = 1e-9


@kernel
def _propagate(indptr, indices, normals, seeds, seed_sign):
    """Signs that orient ``normals`` consistently along a tree, breadth first.

    Parameters
    ----------
    indptr, indices : (n + 1,), (e,) int
        The tree (a forest) as a symmetric CSR adjacency.
    normals : (n, 3) float64
        Unoriented normals.
    seeds : (c,) int64
        One vertex per tree of the forest, visited first.
    seed_sign : (c,) float64
        The sign (+1 or -1) given to each seed.

    Returns
    -------
    (n,) float64
        ``sign[v] = sign[parent]`` if ``normals[v] . normals[parent] >= 0``,
        else ``-sign[parent]``; vertices no seed reaches keep ``+1``.
    """
    n = normals.shape[0]
    sign = np.ones(n)
    visited = np.zeros(n, dtype=np.bool_)
    queue = np.empty(n, dtype=np.int64)
    for c in range(seeds.shape[0]):
        s = seeds[c]
        if visited[s]:
            continue
        visited[s] = True
        sign[s] = seed_sign[c]
        head = 0
        tail = 1
        queue[0] = s
        while head < tail:
            u = queue[head]
            head += 1
            for e in range(indptr[u], indptr[u + 1]):
                v = indices[e]
                if visited[v]:
                    continue
                visited[v] = True
                dot = (normals[u, 0] * normals[v, 0] + normals[u, 1] * normals[v, 1]
                       + normals[u, 2] * normals[v, 2])
                sign[v] = sign[u] if dot >= 0.0 else -sign[u]
                queue[tail] = v
                tail += 1
    return sign


def _knn_graph(points, normals, k):
    """Symmetric k-NN graph with Hoppe's weights ``1 - |n_i . n_j|`` (+ a tiny epsilon)."""
    from scipy.sparse import coo_matrix
    from scipy.spatial import cKDTree

    n = points.shape[0]
    kk = min(k + 1, n)
    _, idx = cKDTree(points).query(points, k=kk)
    idx = np.asarray(idx, dtype=np.int64).reshape(n, kk)
    rows = np.repeat(np.arange(n, dtype=np.int64), kk)
    cols = idx.reshape(-1)
    keep = rows != cols
    rows, cols = rows[keep], cols[keep]
    key = np.unique(np.minimum(rows, cols) * n + np.maximum(rows, cols))
    lo, hi = key // n, key % n
    unit = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    weight = np.maximum(1.0 - np.abs(np.einsum("ij,ij->i", unit[lo], unit[hi])), 0.0) + _EDGE_EPS
    graph = coo_matrix((weight, (lo, hi)), shape=(n, n)).tocsr()
    return graph


def orient_normals(points, normals, *, k: int = 16, axis: int = 0) -> np.ndarray:
    """Flip normals so that neighbouring normals agree (Hoppe et al. 1992).

    Builds the symmetric k-nearest-neighbour graph of ``points`` with edge
    weights ``1 - |n_i . n_j|`` (nearly parallel neighbours are cheap), takes
    its minimum spanning tree and propagates an orientation from a seed along
    the tree: a normal is flipped when it points against its parent's
    (oriented) normal. Because the tree prefers edges between nearly parallel
    normals, the orientation travels along the flat parts of the surface
    first and crosses sharp bends last.

    Each connected component of the graph is oriented on its own. Its seed is
    the point with the largest coordinate along ``axis``; there, on a closed
    surface, the outward normal points along ``+axis``, so the seed's normal
    is flipped to have a non-negative component along ``axis``.

    Parameters
    ----------
    points : (n, 3) array_like of float
        Finite coordinates, axis order ``[i, j, k]``.
    normals : (n, 3) array_like of float
        Finite normals, one per point, any signs (e.g. from
        :func:`~volvis_ref.reconstruct.estimate_normals`). Their lengths are
        kept; zero normals are allowed (they do not influence their
        neighbours and keep their zero).
    k : int
        Neighbours per point in the graph, ``>= 1`` (clipped to ``n - 1``).
    axis : int
        0, 1 or 2: the axis that chooses the seeds and their sign.

    Returns
    -------
    (n, 3) float64
        ``normals`` with some rows negated: a new array, the inputs are not
        modified.

    Raises
    ------
    ValueError, TypeError
        Wrong shapes, non-finite values, mismatched lengths, bad ``k``/``axis``.

    References
    ----------
    Hoppe, H., DeRose, T., Duchamp, T., McDonald, J., Stuetzle, W. "Surface
    reconstruction from unorganized points", *SIGGRAPH* 1992, 71-78,
    DOI 10.1145/133994.134011.
    """
    from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

    pts = as_points(points, name="points", dim=3)
    nrm = as_points(normals, name="normals", dim=3)
    if nrm.shape[0] != pts.shape[0]:
        raise ValueError(f"normals must have one row per point ({pts.shape[0]}), "
                         f"got {nrm.shape[0]} rows")
    k = as_int(k, name="k", low=1)
    axis = as_int(axis, name="axis", low=0, high=2)
    n = pts.shape[0]
    if n == 1:
        return nrm * (1.0 if nrm[0, axis] >= 0 else -1.0)
    tree = minimum_spanning_tree(_knn_graph(pts, nrm, k))
    tree = (tree + tree.T).tocsr()
    n_comp, labels = connected_components(tree, directed=False)
    order = np.lexsort((pts[:, axis], labels))
    last = np.flatnonzero(np.append(labels[order][1:] != labels[order][:-1], True))
    seeds = np.ascontiguousarray(order[last], dtype=np.int64)
    seed_sign = np.where(nrm[seeds, axis] >= 0.0, 1.0, -1.0)
    sign = _propagate(tree.indptr.astype(np.int64), tree.indices.astype(np.int64), nrm,
                      seeds, seed_sign)
    return nrm * sign[:, None]
