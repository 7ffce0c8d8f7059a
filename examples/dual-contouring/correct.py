"""A correct submission of the "dual-contouring" assignment (lesson 05), in NumPy."""

import numpy as np

# lower end of edge e (axis e // 4), see the lesson
EDGE_LOWER = np.array([
    [0, 0, 0], [0, 0, 1], [0, 1, 0], [0, 1, 1],
    [0, 0, 0], [0, 0, 1], [1, 0, 0], [1, 0, 1],
    [0, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0],
])


def qef_vertex(points, normals):
    p = np.asarray(points, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(length > 0, n / np.where(length > 0, length, 1.0), 0.0)
    c = p.mean(axis=0)
    b = np.sum(n * (p - c), axis=1)
    u, s, vt = np.linalg.svd(n, full_matrices=False)
    keep = (s > 0) & (s >= 0.1 * s[0])
    x = c + vt[keep].T @ ((u[:, keep].T @ b) / s[keep])
    return x


def cell_crossings(corner_values, level):
    f = np.asarray(corner_values, dtype=np.float64)
    out = np.full((12, 3), np.nan)
    for e in range(12):
        a = e // 4
        p = EDGE_LOWER[e]
        q = p.copy()
        q[a] += 1
        f0, f1 = f[tuple(p)], f[tuple(q)]
        if (f0 >= level) == (f1 >= level):
            continue
        if f0 == level:
            t = 0.0
        elif f1 == level:
            t = 1.0
        else:
            t = (level - f0) / (f1 - f0)
        x = p.astype(np.float64)
        x[a] += t
        out[e] = x
    return out


def surface_nets_vertex(corner_values, level):
    crossings = cell_crossings(corner_values, level)
    hit = ~np.isnan(crossings[:, 0])
    if not hit.any():
        return np.full(3, np.nan)
    return crossings[hit].mean(axis=0)


def dc_quads(signs):
    s = np.asarray(signs, dtype=bool)
    shape = s.shape
    quads = []
    for i in range(shape[0]):
        for j in range(shape[1]):
            for k in range(shape[2]):
                p = np.array([i, j, k])
                for a in range(3):
                    q = p.copy()
                    q[a] += 1
                    if q[a] >= shape[a] or s[tuple(p)] == s[tuple(q)]:
                        continue
                    b, c = (a + 1) % 3, (a + 2) % 3
                    if not (1 <= p[b] <= shape[b] - 2 and 1 <= p[c] <= shape[c] - 2):
                        continue
                    eb, ec = np.eye(3, dtype=np.int64)[b], np.eye(3, dtype=np.int64)[c]
                    cells = [p - eb - ec, p - ec, p, p - eb]
                    if not s[tuple(p)]:
                        cells = cells[::-1]
                    quads.append(cells)
    return np.array(quads, dtype=np.int64).reshape(-1, 4, 3)
