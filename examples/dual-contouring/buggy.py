"""A buggy submission of the "dual-contouring" assignment, with known mistakes.

Expected score 2.2938 / 5 (= 1 + 8/19 + 3/11 + 3/10 * 2):
- cell_crossings: correct (1 point).
- qef_vertex: solves the least-squares problem about the origin with
  ``np.linalg.lstsq`` (no mass point, no truncation, NaN for a zero normal).
  Where the planes fix the point (three or more independent normals) that is
  the same point, but an edge, a flat piece, planes about the truncation
  threshold or zero normals get another point: passes the 8 cases of well-fixed
  planes ("three axis planes", "corner of a box", "four planes through a
  point", the integer and float32 ones, "many noisy planes") of 19 (8/19 of 1
  point).
- surface_nets_vertex: returns the centre of the cell whenever the cell
  changes sign instead of the mean of its crossings; right only where the
  two agree by symmetry ("opposite corners") and where there is no crossing
  ("no sign change: NaN", "all corners at the level: NaN") (3/11 of 1 point).
- dc_quads: never reverses the cycle of cells when the edge's lower end is
  negative, so half of the quads face the wrong way; only the 3 cases without
  quads pass (3/10 of 2 points).
"""

import numpy as np

EDGE_LOWER = np.array([
    [0, 0, 0], [0, 0, 1], [0, 1, 0], [0, 1, 1],
    [0, 0, 0], [0, 0, 1], [1, 0, 0], [1, 0, 1],
    [0, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0],
])


def qef_vertex(points, normals):
    p = np.asarray(points, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    b = np.sum(n * p, axis=1)
    x, *_ = np.linalg.lstsq(n, b, rcond=None)  # BUG: about the origin, no truncation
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
        t = 0.0 if f0 == level else (1.0 if f1 == level else (level - f0) / (f1 - f0))
        x = p.astype(np.float64)
        x[a] += t
        out[e] = x
    return out


def surface_nets_vertex(corner_values, level):
    f = np.asarray(corner_values, dtype=np.float64)
    pos = f >= level
    if pos.all() or not pos.any():
        return np.full(3, np.nan)
    return np.full(3, 0.5)  # BUG: the cell centre, not the mass point of the crossings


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
                    quads.append([p - eb - ec, p - ec, p, p - eb])  # BUG: never reversed
    return np.array(quads, dtype=np.int64).reshape(-1, 4, 3)
