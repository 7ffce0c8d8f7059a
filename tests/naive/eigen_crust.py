"""Slow, obviously-correct twin of the Eigencrust pole labelling (stage 1).

Everything is rebuilt with loops over samples and tetrahedra: circumcentres
by solving the 3x3 system of each tetrahedron, poles by scanning each
sample's tetrahedra, the signed pole graph as a dense matrix, and the
eigenvector by a dense symmetric eigensolve (``numpy.linalg.eigh``).
Only the Delaunay tetrahedralisation (scipy) is shared with the library.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay

GAIN = 4.0


def _normalised(points, box_scale):
    pts = np.asarray(points, dtype=np.float64)
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    unit = (pts - centre) / size
    corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    return unit, np.vstack([unit, box_scale * corners])


def _circumsphere(p):
    a = p[0]
    edges = p[1:] - a
    lengths = np.linalg.norm(edges, axis=1)
    det = 2.0 * np.linalg.det(edges)
    if abs(det) <= 1e-10 * np.prod(lengths):
        return None, 0.0
    c = np.linalg.solve(2.0 * edges, np.sum(edges * edges, axis=1))
    return a + c, float(np.linalg.norm(c))


def naive_pole_labels(points, box_scale=3.0):
    """``{tetrahedron index: (label, x)}`` for the poles of the Eigencrust.

    ``label`` is +1 inside / -1 outside / 0 unreached and ``x`` the entry of
    the smallest generalised eigenvector (sign: the infinity node negative);
    tetrahedra with a box corner are the single node "infinity" and are not
    in the dictionary.
    """
    unit, allp = _normalised(points, box_scale)
    n = unit.shape[0]
    simplices = Delaunay(allp).simplices
    m = simplices.shape[0]
    centre = np.zeros((m, 3))
    radius = np.zeros(m)
    valid = np.zeros(m, dtype=bool)
    for t in range(m):
        c, r = _circumsphere(allp[simplices[t]])
        if c is not None:
            centre[t], radius[t], valid[t] = c, r, True
    star = [[] for _ in range(n)]
    for t in range(m):
        for v in simplices[t]:
            if v < n:
                star[v].append(t)
    plus = [-1] * n
    minus = [-1] * n
    for s in range(n):
        for t in star[s]:
            if valid[t] and (plus[s] < 0 or radius[t] > radius[plus[s]]):
                plus[s] = t
        if plus[s] < 0:
            continue
        for t in star[s]:
            if not valid[t]:
                continue
            if np.dot(centre[t] - unit[s], centre[plus[s]] - unit[s]) < 0 and (
                    minus[s] < 0 or radius[t] > radius[minus[s]]):
                minus[s] = t
    outer = [bool((simplices[t] >= n).any()) for t in range(m)]
    poles = sorted({t for t in plus + minus if t >= 0 and not outer[t]})
    node = {t: i + 1 for i, t in enumerate(poles)}

    def node_of(t):
        return 0 if outer[t] else node[t]

    weights = {}
    for s in range(n):
        if plus[s] < 0 or minus[s] < 0:
            continue
        key = (min(plus[s], minus[s]), max(plus[s], minus[s]), "neg")
        if key not in weights:
            u, v = centre[plus[s]] - unit[s], centre[minus[s]] - unit[s]
            cos = np.dot(u, v) / (np.linalg.norm(u) * np.linalg.norm(v))
            weights[key] = -np.exp(GAIN - GAIN * cos)
    neighbours = set()
    for t in range(m):
        for i in range(4):
            for j in range(i + 1, 4):
                a, b = sorted((simplices[t, i], simplices[t, j]))
                if b < n:
                    neighbours.add((a, b))
    for a, b in neighbours:
        for ta in (plus[a], minus[a]):
            for tb in (plus[b], minus[b]):
                if ta < 0 or tb < 0 or ta == tb:
                    continue
                key = (min(ta, tb), max(ta, tb), "pos")
                if key in weights:
                    continue
                d2 = np.sum((centre[ta] - centre[tb]) ** 2)
                cos = (radius[ta] ** 2 + radius[tb] ** 2 - d2) / (2 * radius[ta] * radius[tb])
                if cos > -1.0:
                    weights[key] = np.exp(GAIN + GAIN * cos)
    size = len(poles) + 1
    W = np.zeros((size, size))
    for (ta, tb, _), w in weights.items():
        i, j = node_of(ta), node_of(tb)
        if i != j:
            W[i, j] += w
            W[j, i] += w
    # the component of infinity, by breadth-first search
    seen = {0}
    todo = [0]
    while todo:
        i = todo.pop()
        for j in np.flatnonzero(W[i]):
            if j not in seen:
                seen.add(int(j))
                todo.append(int(j))
    comp = sorted(seen)
    Wc = W[np.ix_(comp, comp)]
    deg = np.abs(Wc).sum(axis=1)
    Lc = np.diag(deg) - Wc
    s = 1.0 / np.sqrt(deg)
    vals, vecs = np.linalg.eigh(s[:, None] * Lc * s[None, :])
    x_c = vecs[:, 0] * s
    if x_c[0] > 0:
        x_c = -x_c
    x = np.zeros(size)
    x[comp] = x_c
    out = {}
    for t in poles:
        i = node[t]
        label = 0 if i not in seen else (1 if x[i] > 0 else -1)
        out[t] = (label, x[i])
    return out, vals[:2]
