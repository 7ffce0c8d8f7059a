"""Slow, obviously-correct twins of volvis_ref.contour (2D).

Everything is a plain Python loop over cells that reasons about each cell's
corners directly, without the case table: find the bipolar sides, pair them
(one pair, or for a saddle by the decider), orient each pair by looking at
which side of the segment the cut-off corner lies, then join the segments by
walking a dictionary keyed by grid edges.
"""

from __future__ import annotations

import numpy as np

# corner offsets in the order (i, j), (i+1, j), (i+1, j+1), (i, j+1)
_CORNERS = [(0, 0), (1, 0), (1, 1), (0, 1)]
# the four sides, as pairs of corner numbers
_SIDES = [(0, 1), (1, 2), (2, 3), (3, 0)]


def naive_case_index(image, level):
    """(ni-1, nj-1) case indices: bit c set when corner c is >= level."""
    f = np.asarray(image, dtype=float)
    ni, nj = f.shape
    out = np.zeros((ni - 1, nj - 1), dtype=np.int64)
    for i in range(ni - 1):
        for j in range(nj - 1):
            for c, (di, dj) in enumerate(_CORNERS):
                if f[i + di, j + dj] >= level:
                    out[i, j] += 1 << c
    return out


def naive_saddle_joined(f00, f10, f11, f01, level, decider):
    """Whether the positive corners of a saddle cell are connected."""
    if decider == "asymptotic":
        saddle = (f00 * f11 - f01 * f10) / (f00 + f11 - f01 - f10)
        return saddle >= level
    if decider == "midpoint":
        return (f00 + f10 + f11 + f01) / 4 >= level
    if decider == "low":
        return False
    if decider == "high":
        return True
    raise ValueError(decider)


def _crossing(f, axes, p, q, level):
    """The isoline vertex on the grid edge p-q (p the lower index)."""
    f0, f1 = f[p], f[q]
    if f0 == level:
        t = 0.0
    elif f1 == level:
        t = 1.0
    else:
        t = (level - f0) / (f1 - f0)
    point = []
    for axis in range(2):
        a0, a1 = axes[axis][p[axis]], axes[axis][q[axis]]
        if t == 0.0 or p[axis] == q[axis]:
            point.append(float(a0))
        elif t == 1.0:
            point.append(float(a1))
        else:
            point.append(float((1 - t) * a0 + t * a1))
    return tuple(point)


def _cross(a, b, c):
    """z of (b - a) x (c - a) with i as x and j as y."""
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def naive_cell_segments(vals, level, decider):
    """Oriented side pairs of one cell with corner values ``vals`` (corner order).

    Returns a list of ``(side_from, side_to)``, positive corners on the left.
    """
    pos = [v >= level for v in vals]
    bipolar = [s for s, (a, b) in enumerate(_SIDES) if pos[a] != pos[b]]
    if not bipolar:
        return []
    if len(bipolar) == 2:
        pairs = [tuple(bipolar)]
    else:
        joined = naive_saddle_joined(vals[0], vals[1], vals[2], vals[3], level, decider)
        # cut off every corner of the sign that is *not* connected
        cut = [c for c in range(4) if pos[c] != joined]
        pairs = [tuple(s for s, side in enumerate(_SIDES) if c in side) for c in cut]
    out = []
    for a, b in pairs:
        # decide the direction on the square with midpoint vertices, where no
        # corner lies on a segment
        ma = np.mean([_CORNERS[c] for c in _SIDES[a]], axis=0)
        mb = np.mean([_CORNERS[c] for c in _SIDES[b]], axis=0)
        shared = set(_SIDES[a]) & set(_SIDES[b])
        if shared:
            corner = shared.pop()
        else:
            corner = next(c for c in range(4) if pos[c])
        left = _cross(ma, mb, _CORNERS[corner]) > 0
        if left == pos[corner]:
            out.append((a, b))
        else:
            out.append((b, a))
    return out


def _dedup(points, closed):
    """Drop consecutive repeats (cyclically if closed); None if < 2 points remain."""
    out = []
    for p in points:
        if not out or out[-1] != p:
            out.append(p)
    if closed and len(out) > 1 and out[-1] == out[0]:
        out.pop()
    if len(out) < 2:
        return None
    if closed:
        out.append(out[0])
    return out


def _skipped(f, valid, i, j):
    for di, dj in _CORNERS:
        v = f[i + di, j + dj]
        if v != v or (valid is not None and not valid[i + di, j + dj]):
            return True
    return False


def naive_segments(image, level, *, decider="asymptotic", axes=None, mask=None):
    """All oriented segments as a dict ``edge_from -> (edge_to, cell)``.

    Edges are keys ``(p, q)`` of grid index tuples, ``p`` the lower index.
    """
    f = np.asarray(image, dtype=float)
    ni, nj = f.shape
    valid = None if mask is None else np.asarray(mask)
    nxt = {}
    for i in range(ni - 1):
        for j in range(nj - 1):
            if _skipped(f, valid, i, j):
                continue
            corners = [(i + di, j + dj) for di, dj in _CORNERS]
            vals = [f[c] for c in corners]
            for a, b in naive_cell_segments(vals, level, decider):
                ea = tuple(sorted((corners[_SIDES[a][0]], corners[_SIDES[a][1]])))
                eb = tuple(sorted((corners[_SIDES[b][0]], corners[_SIDES[b][1]])))
                assert ea not in nxt
                nxt[ea] = (eb, (i, j))
    return nxt


def _walk(nxt):
    """Maximal chains of the successor dict: list of (edge list, closed)."""
    has_pred = {b for b, _ in nxt.values()}
    seen = set()
    chains = []
    for start in sorted(nxt):
        if start in has_pred:
            continue
        chain = [start]
        seen.add(start)
        while chain[-1] in nxt:
            chain.append(nxt[chain[-1]][0])
            seen.add(chain[-1])
        chains.append((chain, False))
    for start in sorted(nxt):
        if start in seen:
            continue
        chain = [start]
        seen.add(start)
        while nxt[chain[-1]][0] != start:
            chain.append(nxt[chain[-1]][0])
            seen.add(chain[-1])
        chains.append((chain, True))
    return chains


def _default_axes(f, axes):
    if axes is None:
        return (np.arange(f.shape[0], dtype=float), np.arange(f.shape[1], dtype=float))
    return tuple(np.asarray(a, dtype=float) for a in axes)


def naive_marching_squares(image, level, *, decider="asymptotic", axes=None, mask=None):
    """Marching squares, cell by cell.

    Returns
    -------
    list of (list of (float, float), bool)
        Each polyline's points (closed ones end on their first point) and
        whether it is closed, in no particular order.
    """
    f = np.asarray(image, dtype=float)
    axes = _default_axes(f, axes)
    nxt = naive_segments(f, level, decider=decider, axes=axes, mask=mask)
    out = []
    for chain, closed in _walk(nxt):
        pts = [_crossing(f, axes, p, q, level) for p, q in chain]
        pts = _dedup(pts, closed)
        if pts is not None:
            out.append((pts, closed))
    return out


def naive_dc_point(f, axes, i, j, level, gradient=None, svd_tol=0.1):
    """The dual-contouring vertex of cell (i, j)."""
    corners = [(i + di, j + dj) for di, dj in _CORNERS]
    pts, normals = [], []
    for a, b in _SIDES:
        p, q = sorted((corners[a], corners[b]))
        if (f[p] >= level) == (f[q] >= level):
            continue
        pts.append(_crossing(f, axes, p, q, level))
        if gradient is not None:
            f0, f1 = f[p], f[q]
            t = 0.0 if f0 == level else 1.0 if f1 == level else (level - f0) / (f1 - f0)
            n = (1 - t) * gradient[p] + t * gradient[q]
            norm = np.linalg.norm(n)
            normals.append(n / norm if norm > 0 else np.zeros(2))
    pts = np.array(pts)
    c = pts.mean(axis=0)
    if gradient is None:
        return c
    A = np.array(normals)
    rhs = np.einsum("kd,kd->k", A, pts - c)
    u, s, vt = np.linalg.svd(A, full_matrices=False)
    x = c.copy()
    if s[0] > 0:
        for k in range(len(s)):
            if s[k] > svd_tol * s[0]:
                x += vt[k] * (u[:, k] @ rhs) / s[k]
    lo = [axes[0][i], axes[1][j]]
    hi = [axes[0][i + 1], axes[1][j + 1]]
    return np.clip(x, lo, hi)


def naive_dual_contouring(image, level, *, gradient=None, decider="asymptotic", axes=None,
                          mask=None, svd_tol=0.1):
    """Dual contouring: the marching-squares chains, one point per cell crossed.

    Returns a list of (points, closed) like :func:`naive_marching_squares`.
    """
    f = np.asarray(image, dtype=float)
    axes = _default_axes(f, axes)
    g = None if gradient is None else np.asarray(gradient, dtype=float)
    nxt = naive_segments(f, level, decider=decider, axes=axes, mask=mask)
    out = []
    for chain, closed in _walk(nxt):
        cells = [nxt[e][1] for e in chain if e in nxt]
        if not closed:
            cells = [nxt[e][1] for e in chain[:-1]]
        pts = [tuple(float(v) for v in naive_dc_point(f, axes, i, j, level, g, svd_tol))
               for i, j in cells]
        pts = _dedup(pts, closed)
        if pts is not None:
            out.append((pts, closed))
    return out
