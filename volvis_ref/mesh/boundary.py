"""The boundary of a mesh as trails: a greedy walk over its boundary edges.

:meth:`volvis_ref.mesh.Mesh.boundary_loops` numbers the boundary edges and
the fan vertices they join; :func:`walk` chains them into loops (or, where
the mesh is not edge-manifold, open trails).
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import kernel

__all__ = ["walk"]


@kernel
def walk(n_nodes, tail, head, tail_vertex, head_vertex):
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
