"""Slow, obviously-correct twins of the volvis_ref.reconstruct kernels.

Dense matrices and plain loops written from the formulas: brute-force
neighbours, Prim's algorithm on a dense weight matrix, a dense linear solve of
the screened Poisson system, brute-force weighted planes, and the poles read
off :class:`scipy.spatial.Voronoi` regions.
"""

from __future__ import annotations

import math

import numpy as np

EDGE_EPS = 1e-9


# ------------------------------------------------------------------ orientation
def naive_orient_normals(points, normals, k=16, axis=0):
    """Hoppe orientation with a brute-force k-NN graph, Prim's MST and a DFS."""
    pts = np.asarray(points, float)
    nrm = np.asarray(normals, float)
    n = len(pts)
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    unit = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    w = np.full((n, n), np.inf)
    for i in range(n):
        order = np.argsort(d[i], kind="stable")
        for j in order[: min(k + 1, n)]:
            if j != i:
                wij = max(1.0 - abs(float(unit[i] @ unit[j])), 0.0) + EDGE_EPS
                w[i, j] = w[j, i] = wij
    # Prim on every component
    in_tree = np.zeros(n, bool)
    parent = -np.ones(n, int)
    children = [[] for _ in range(n)]
    component_roots = []
    for start in range(n):
        if in_tree[start]:
            continue
        best = np.full(n, np.inf)
        best[start] = 0.0
        members = []
        while True:
            cand = np.where(~in_tree & np.isfinite(best))[0]
            if len(cand) == 0:
                break
            u = cand[np.argmin(best[cand])]
            in_tree[u] = True
            members.append(u)
            if parent[u] >= 0:
                children[parent[u]].append(u)
                children[u].append(parent[u])
            for v in range(n):
                if not in_tree[v] and w[u, v] < best[v]:
                    best[v] = w[u, v]
                    parent[v] = u
        component_roots.append(max(members, key=lambda i: (pts[i, axis], i)))
    sign = np.ones(n)
    seen = np.zeros(n, bool)
    for root in component_roots:
        sign[root] = 1.0 if nrm[root, axis] >= 0 else -1.0
        seen[root] = True
        stack = [root]
        while stack:
            u = stack.pop()
            for v in children[u]:
                if not seen[v]:
                    seen[v] = True
                    sign[v] = sign[u] if float(nrm[u] @ nrm[v]) >= 0 else -sign[u]
                    stack.append(v)
    return nrm * sign[:, None]


# ------------------------------------------------------------------ Poisson
def _bspline2(t):
    a = abs(t)
    if a < 0.5:
        return 0.75 - a * a
    if a < 1.5:
        return 0.5 * (1.5 - a) ** 2
    return 0.0


def naive_splat_staggered(u, values, width, axis, shape):
    """Quadratic B-spline splat, weights normalised per axis, by plain loops."""
    out = np.zeros(shape)
    for s in range(len(u)):
        x = [u[s, a] - (0.5 if a == axis else 0.0) for a in range(3)]
        taps = []
        for a in range(3):
            lo = math.ceil(x[a] - 1.5 * width[s])
            hi = math.floor(x[a] + 1.5 * width[s])
            nodes = list(range(lo, hi + 1))
            ws = [_bspline2((m - x[a]) / width[s]) for m in nodes]
            total = sum(ws)
            taps.append([(m, wv / total) for m, wv in zip(nodes, ws) if 0 <= m < shape[a]])
        for i, wi in taps[0]:
            for j, wj in taps[1]:
                for k, wk in taps[2]:
                    out[i, j, k] += values[s] * wi * wj * wk
    return out


def _hat_weights(u, shape):
    """Trilinear weights of a point in grid units as {node: weight}."""
    base = [min(max(int(math.floor(u[a])), 0), shape[a] - 2) for a in range(3)]
    t = [u[a] - base[a] for a in range(3)]
    out = {}
    for a in range(2):
        for b in range(2):
            for c in range(2):
                w = ((t[0] if a else 1 - t[0]) * (t[1] if b else 1 - t[1])
                     * (t[2] if c else 1 - t[2]))
                out[(base[0] + a, base[1] + b, base[2] + c)] = w
    return out


def naive_screened_poisson(u, normals, area, width, h, shape, screening):
    """Dense solve of ``(-Lap_h + S) chi = div V + S 1/2``, Dirichlet 0 on the box.

    ``S = (alpha / h) / h^3 sum_s area_s hat_s hat_s^T`` (exact, not lumped).
    """
    v = []
    for a in range(3):
        sh = list(shape)
        sh[a] -= 1
        v.append(naive_splat_staggered(u, normals[:, a] * area / h ** 3, width, a, tuple(sh)))
    interior = [(i, j, k) for i in range(1, shape[0] - 1) for j in range(1, shape[1] - 1)
                for k in range(1, shape[2] - 1)]
    index = {node: r for r, node in enumerate(interior)}
    m = len(interior)
    A = np.zeros((m, m))
    rhs = np.zeros(m)
    for r, (i, j, k) in enumerate(interior):
        A[r, r] += 6.0 / h ** 2
        for nb in ((i - 1, j, k), (i + 1, j, k), (i, j - 1, k), (i, j + 1, k),
                   (i, j, k - 1), (i, j, k + 1)):
            if nb in index:
                A[r, index[nb]] -= 1.0 / h ** 2
        rhs[r] = ((v[0][i, j, k] - v[0][i - 1, j, k]) + (v[1][i, j, k] - v[1][i, j - 1, k])
                  + (v[2][i, j, k] - v[2][i, j, k - 1])) / h
    beta = screening / h / h ** 3
    for s in range(len(u)):
        hw = _hat_weights(u[s], shape)
        for p, wp in hw.items():
            if p not in index:
                continue
            rhs[index[p]] += beta * area[s] * wp * 0.5
            for q, wq in hw.items():
                if q in index:
                    A[index[p], index[q]] += beta * area[s] * wp * wq
    sol = np.linalg.solve(A, rhs)
    chi = np.zeros(shape)
    for r, node in enumerate(interior):
        chi[node] = sol[r]
    return chi


# ------------------------------------------------------------------ MLS
def naive_mls_implicit(points, normals, queries, h):
    """``n(x) . (x - a(x))`` with Gaussian weights over all samples within 3h."""
    out = np.empty(len(queries))
    for q, x in enumerate(queries):
        d2 = np.sum((points - x) ** 2, axis=1)
        near = d2 <= (3 * h) ** 2
        if not near.any():
            out[q] = np.nan
            continue
        w = np.exp(-d2[near] / h ** 2)
        a = (w[:, None] * points[near]).sum(0) / w.sum()
        nv = (w[:, None] * normals[near]).sum(0)
        out[q] = float(nv / np.linalg.norm(nv) @ (x - a))
    return out


# ------------------------------------------------------------------ Power Crust
def naive_poles(points, box_scale=3.0):
    """Poles from :class:`scipy.spatial.Voronoi` regions, with the same far box."""
    from scipy.spatial import Voronoi

    pts = np.asarray(points, float)
    centre = 0.5 * (pts.min(0) + pts.max(0))
    size = np.linalg.norm(np.ptp(pts, axis=0))
    corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    allp = np.vstack([(pts - centre) / size, box_scale * corners])
    vor = Voronoi(allp)
    first = np.empty((len(pts), 3))
    second = np.full((len(pts), 3), np.nan)
    for s in range(len(pts)):
        region = [v for v in vor.regions[vor.point_region[s]] if v >= 0]
        verts = vor.vertices[region]
        dist = np.linalg.norm(verts - allp[s], axis=1)
        p = verts[np.argmax(dist)]
        first[s] = p
        other = (verts - allp[s]) @ (p - allp[s]) < 0
        if other.any():
            second[s] = verts[other][np.argmax(dist[other])]
    return first * size + centre, second * size + centre
