"""Slow, obviously-correct twin of volvis_ref.contour.marching_cubes.

A plain Python loop over cubes that uses the same tables
(:mod:`volvis_ref.contour.mc_tables`): for each cube, the configuration from
its eight shifted values (``cell_config``, pure Python), then its triangles;
edge vertices are welded through a dictionary keyed by the grid edge
``(i, j, k, axis)`` of the edge's lower end point, interior vertices are
centroids of the listed edge vertices.
"""

from __future__ import annotations

import numpy as np

from volvis_ref.contour import mc_tables as T


def naive_marching_cubes(volume, level, *, method="topological", spacing=(1, 1, 1),
                         origin=(0, 0, 0)):
    """(vertices (n, 3), faces (m, 3)) with vertices in the order they are
    first used; no normals."""
    f = np.asarray(volume, dtype=np.float64)
    sp = np.asarray(spacing, dtype=np.float64)
    org = np.asarray(origin, dtype=np.float64)
    ni, nj, nk = f.shape
    flat = T.flat_tables()
    verts, faces, ids = [], [], {}

    def edge_point(i, j, k, e):
        a = int(T.EDGE_AXIS[e])
        p0 = np.array([i, j, k]) + T.EDGE_ORIGIN[e]
        p1 = p0.copy()
        p1[a] += 1
        f0, f1 = f[tuple(p0)], f[tuple(p1)]
        t = (level - f0) / (f1 - f0)
        x = p0.astype(np.float64)
        x[a] += t
        return (tuple(int(c) for c in p0) + (a,)), org + x * sp

    for i in range(ni - 1):
        for j in range(nj - 1):
            for k in range(nk - 1):
                vals = [f[i + dx, j + dy, k + dz] - level for dx, dy, dz in T.CORNERS]
                if any(np.isnan(vals)):
                    continue
                cfg = T.cell_config(vals, method)
                tris = T.config_triangles(cfg)
                if not tris:
                    continue
                local = {}
                for e in range(12):
                    a, b = T.EDGES[e]
                    if (vals[a] >= 0) != (vals[b] >= 0):
                        key, x = edge_point(i, j, k, e)
                        if key not in ids:
                            ids[key] = len(verts)
                            verts.append(x)
                        local[e] = ids[key]
                for m in range(int(flat["n_centers"][cfg])):
                    bits = int(flat["center_edges"][cfg, m])
                    pts = [verts[local[e]] for e in range(12) if (bits >> e) & 1]
                    local[12 + m] = len(verts)
                    verts.append(np.mean(pts, axis=0))
                for t in tris:
                    faces.append([local[e] for e in t])
    v = np.array(verts, dtype=np.float64).reshape(-1, 3)
    fa = np.array(faces, dtype=np.int64).reshape(-1, 3)
    return v, fa
