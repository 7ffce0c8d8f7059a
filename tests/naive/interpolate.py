"""Slow, obviously-correct twins of the volvis_ref.interpolate kernels.

Plain Python loops over points and stencil entries, written from the
formulas: no chunking, no flat offsets, no prefetching. The fast versions
must give the same answers (to rounding).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

TOLERANCE = 1e-9


def _fractional_index(point, spacing, origin):
    return [(float(x) - float(o)) / float(h) for x, o, h in zip(point, origin, spacing)]


def _cell(u, n):
    """(i, t) with i = min(floor(u), n - 2), or None outside [0, n - 1] (with tolerance)."""
    if not (-TOLERANCE <= u <= n - 1 + TOLERANCE):
        return None
    u = min(max(u, 0.0), n - 1.0)
    i = min(int(math.floor(u)), n - 2)
    return i, u - i


def _broadcast(value, d):
    arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (d,))
    return [float(v) for v in arr]


def naive_nearest(values, points, *, spacing=1.0, origin=0.0, fill_value=np.nan):
    values = np.asarray(values)
    d = values.ndim
    points = np.asarray(points, dtype=np.float64).reshape(-1, d)
    spacing, origin = _broadcast(spacing, d), _broadcast(origin, d)
    out = []
    for point in points:
        u = _fractional_index(point, spacing, origin)
        index = []
        for a in range(d):
            if not (-TOLERANCE <= u[a] <= values.shape[a] - 1 + TOLERANCE):
                index = None
                break
            index.append(min(max(int(math.floor(u[a] + 0.5)), 0), values.shape[a] - 1))
        out.append(fill_value if index is None else float(values[tuple(index)]))
    return np.array(out, dtype=np.float64)


def naive_multilinear(values, points, *, spacing=1.0, origin=0.0, fill_value=np.nan):
    """Linear (1D), bilinear (2D) or trilinear (3D): sum over the 2^d corners of the cell."""
    values = np.asarray(values)
    d = values.ndim
    points = np.asarray(points, dtype=np.float64).reshape(-1, d)
    spacing, origin = _broadcast(spacing, d), _broadcast(origin, d)
    out = []
    for point in points:
        u = _fractional_index(point, spacing, origin)
        cells = [_cell(u[a], values.shape[a]) for a in range(d)]
        if any(c is None for c in cells):
            out.append(fill_value)
            continue
        total = 0.0
        for corner in itertools.product((0, 1), repeat=d):
            weight = 1.0
            index = []
            for a, bit in enumerate(corner):
                i, t = cells[a]
                weight *= t if bit else 1.0 - t
                index.append(i + bit)
            total += weight * float(values[tuple(index)])
        out.append(total)
    return np.array(out, dtype=np.float64)


def naive_multilinear_rectilinear(values, points, axes, *, fill_value=np.nan):
    """Multilinear interpolation on a rectilinear grid: search each axis by scanning."""
    values = np.asarray(values)
    d = values.ndim
    points = np.asarray(points, dtype=np.float64).reshape(-1, d)
    out = []
    for point in points:
        cells = []
        for a in range(d):
            ax = [float(v) for v in axes[a]]
            x = float(point[a])
            if not (ax[0] <= x <= ax[-1]):
                cells = None
                break
            i = 0
            while i + 2 < len(ax) and ax[i + 1] <= x:
                i += 1
            cells.append((i, (x - ax[i]) / (ax[i + 1] - ax[i])))
        if cells is None:
            out.append(fill_value)
            continue
        total = 0.0
        for corner in itertools.product((0, 1), repeat=d):
            weight = 1.0
            index = []
            for a, bit in enumerate(corner):
                i, t = cells[a]
                weight *= t if bit else 1.0 - t
                index.append(i + bit)
            total += weight * float(values[tuple(index)])
        out.append(total)
    return np.array(out, dtype=np.float64)


def naive_cubic_weights(t, kind):
    if kind == "catmull-rom":
        return [(-t ** 3 + 2 * t ** 2 - t) / 2, (3 * t ** 3 - 5 * t ** 2 + 2) / 2,
                (-3 * t ** 3 + 4 * t ** 2 + t) / 2, (t ** 3 - t ** 2) / 2]
    return [(1 - t) ** 3 / 6, (3 * t ** 3 - 6 * t ** 2 + 4) / 6,
            (-3 * t ** 3 + 3 * t ** 2 + 3 * t + 1) / 6, t ** 3 / 6]


def naive_cubic(values, points, *, kind="catmull-rom", spacing=1.0, origin=0.0,
                fill_value=np.nan):
    """Tensor-product cubic: sum over the 4^d samples, indices clamped to the grid."""
    values = np.asarray(values)
    d = values.ndim
    points = np.asarray(points, dtype=np.float64).reshape(-1, d)
    spacing, origin = _broadcast(spacing, d), _broadcast(origin, d)
    out = []
    for point in points:
        u = _fractional_index(point, spacing, origin)
        cells = [_cell(u[a], values.shape[a]) for a in range(d)]
        if any(c is None for c in cells):
            out.append(fill_value)
            continue
        weights = [naive_cubic_weights(t, kind) for _, t in cells]
        total = 0.0
        for offsets in itertools.product(range(4), repeat=d):
            weight = 1.0
            index = []
            for a, o in enumerate(offsets):
                i, _ = cells[a]
                weight *= weights[a][o]
                index.append(min(max(i - 1 + o, 0), values.shape[a] - 1))
            total += weight * float(values[tuple(index)])
        out.append(total)
    return np.array(out, dtype=np.float64)


def naive_gradient(values, *, spacing=1.0):
    """Central differences inside, one-sided on the border: (*shape, d)."""
    values = np.asarray(values, dtype=np.float64)
    d = values.ndim
    spacing = _broadcast(spacing, d)
    out = np.empty(values.shape + (d,))
    for index in itertools.product(*(range(n) for n in values.shape)):
        for a in range(d):
            n = values.shape[a]
            lo = list(index)
            hi = list(index)
            if index[a] == 0:
                hi[a] += 1
                step = spacing[a]
            elif index[a] == n - 1:
                lo[a] -= 1
                step = spacing[a]
            else:
                lo[a] -= 1
                hi[a] += 1
                step = 2 * spacing[a]
            out[index + (a,)] = (values[tuple(hi)] - values[tuple(lo)]) / step
    return out


def naive_barycentric_simplex(values, points, vertices, cells, *, fill_value=np.nan):
    """Linear interpolation in triangles/tetrahedra: test every cell, first hit wins."""
    vertices = np.asarray(vertices, dtype=np.float64)
    out = []
    for point in np.asarray(points, dtype=np.float64):
        result = fill_value
        for cell in cells:
            corners = vertices[list(cell)]
            matrix = (corners[1:] - corners[0]).T
            lam = np.linalg.solve(matrix, point - corners[0])
            lam = np.concatenate([[1.0 - lam.sum()], lam])
            if np.all(lam >= -1e-9):
                result = float(sum(w * values[v] for w, v in zip(lam, cell)))
                break
        out.append(result)
    return np.array(out, dtype=np.float64)


def naive_idw(values, points, samples, *, power=2.0, k=None):
    """Shepard weighting, sorting all samples by distance for every query."""
    samples = np.asarray(samples, dtype=np.float64)
    if samples.ndim == 1:
        samples = samples[:, None]
    points = np.asarray(points, dtype=np.float64).reshape(-1, samples.shape[1])
    out = []
    for q in points:
        dist = [math.dist(q, s) for s in samples]
        order = sorted(range(len(samples)), key=lambda s: dist[s])
        if k is not None:
            order = order[:k]
        if dist[order[0]] == 0.0:
            out.append(float(values[order[0]]))
            continue
        weights = [dist[s] ** -power for s in order]
        out.append(sum(w * values[s] for w, s in zip(weights, order)) / sum(weights))
    return np.array(out, dtype=np.float64)
