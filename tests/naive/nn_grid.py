"""Slow, obviously-correct twins of volvis_ref.registration._nn_kernels.

Brute force over every pair, plain Python loops.
"""

from __future__ import annotations

import math

import numpy as np


def naive_nearest_within(points, queries, bound):
    """Nearest point with squared distance ``< bound ** 2``; ties to the smallest index.

    Returns ``(distances, indices)``: ``inf`` and ``len(points)`` where there is none.
    """
    points = np.asarray(points, dtype=float)
    queries = np.asarray(queries, dtype=float)
    dist = np.full(len(queries), np.inf)
    idx = np.full(len(queries), len(points), dtype=np.int64)
    for a, q in enumerate(queries):
        best = None
        for j, p in enumerate(points):
            d2 = sum((float(pi) - float(qi)) ** 2 for pi, qi in zip(p, q))
            if d2 < bound * bound and (best is None or d2 < best[0]):
                best = (d2, j)
        if best is not None:
            dist[a], idx[a] = math.sqrt(best[0]), best[1]
    return dist, idx


def naive_plane_sums(moved, targets, normals):
    """The point-to-plane normal equations of the pairs, summed one pair at a time.

    Row ``a = (p x n, n)``, right-hand side ``b = (q - p) · n``; returns
    ``(A^T A, A^T b)``.
    """
    ata = np.zeros((6, 6))
    atb = np.zeros(6)
    for p, q, n in zip(np.asarray(moved, float), np.asarray(targets, float),
                       np.asarray(normals, float)):
        a = [p[1] * n[2] - p[2] * n[1], p[2] * n[0] - p[0] * n[2], p[0] * n[1] - p[1] * n[0],
             n[0], n[1], n[2]]
        b = sum((q[d] - p[d]) * n[d] for d in range(3))
        for u in range(6):
            atb[u] += a[u] * b
            for v in range(6):
                ata[u, v] += a[u] * a[v]
    return ata, atb
