"""Slow, obviously-correct twins of transfer functions, slicing and slice rendering.

Plain Python loops written from the formulas in the docstrings of
``volvis_ref.render.transfer``, ``.slicing`` and ``.object_order``.
"""

from __future__ import annotations

import math

import numpy as np


def naive_tf_1d(values, colors, opacities, x):
    """Piecewise-linear RGBA at each x, clamped outside [values[0], values[-1]]."""
    out = []
    table = [list(map(float, c)) + [float(a)] for c, a in zip(colors, opacities)]
    for q in np.asarray(x, dtype=float).ravel():
        q = float(q)
        if q <= values[0]:
            out.append(table[0])
            continue
        if q >= values[-1]:
            out.append(table[-1])
            continue
        for m in range(len(values) - 1):
            if values[m] <= q <= values[m + 1]:
                t = (q - values[m]) / (values[m + 1] - values[m])
                out.append([(1 - t) * a + t * b for a, b in zip(table[m], table[m + 1])])
                break
    return np.array(out, dtype=float).reshape(np.shape(x) + (4,))


def naive_histogram(data, bins, lo, hi):
    """Counts of equal-width bins over [lo, hi], the last bin closed (numpy's rule)."""
    counts = [0] * bins
    for v in np.asarray(data, dtype=float).ravel():
        if not math.isfinite(v) or v < lo or v > hi:
            continue
        k = int((v - lo) / (hi - lo) * bins)
        counts[min(k, bins - 1)] += 1
    return np.array(counts)


def naive_trilinear(volume, point):
    """Trilinear value at an index-space point inside the grid (eight weighted corners)."""
    n = volume.shape
    idx, frac = [], []
    for a in range(3):
        u = min(max(float(point[a]), 0.0), n[a] - 1.0)
        i = min(int(math.floor(u)), n[a] - 2)
        idx.append(i)
        frac.append(u - i)
    total = 0.0
    for di in (0, 1):
        for dj in (0, 1):
            for dk in (0, 1):
                w = ((frac[0] if di else 1 - frac[0]) * (frac[1] if dj else 1 - frac[1])
                     * (frac[2] if dk else 1 - frac[2]))
                total += w * float(volume[idx[0] + di, idx[1] + dj, idx[2] + dk])
    return total


def naive_oblique_slice(volume, corner, row_step, col_step, shape, spacing, origin):
    """Trilinear samples at corner + r row_step + c col_step; NaN outside the grid."""
    h, w = shape
    out = np.full((h, w), np.nan)
    n = volume.shape
    for r in range(h):
        for c in range(w):
            p = [corner[a] + r * row_step[a] + c * col_step[a] for a in range(3)]
            u = [(p[a] - origin[a]) / spacing[a] for a in range(3)]
            if all(-1e-9 <= u[a] <= n[a] - 1 + 1e-9 for a in range(3)):
                out[r, c] = naive_trilinear(volume, u)
    return out


def naive_render_slices(volume, ray_origins, ray_dirs, axis, lut, lo, hi, spacing, origin,
                        reference_step):
    """Per pixel, planes along ``axis`` sorted far to near by ray parameter; over operator.

    The opacities of the two LUT entries around a value are corrected for the
    distance between planes along the ray, then interpolated.

    Returns (color (P, 3) premultiplied, alpha (P,)).
    """
    n = volume.shape
    others = [a for a in range(3) if a != axis]
    nl = len(lut)
    color = np.zeros((len(ray_origins), 3))
    alpha = np.zeros(len(ray_origins))
    for p, (o, d) in enumerate(zip(ray_origins, ray_dirs)):
        d = np.asarray(d) / np.linalg.norm(d)
        if d[axis] == 0:
            continue
        hits = []
        for k in range(n[axis]):
            t = (origin[axis] + k * spacing[axis] - o[axis]) / d[axis]
            if t >= 0:
                hits.append((t, k))
        hits.sort(reverse=True)
        C, A = [0.0, 0.0, 0.0], 0.0
        for t, k in hits:
            pt = [o[a] + t * d[a] for a in range(3)]
            u = [(pt[a] - origin[a]) / spacing[a] for a in range(3)]
            u[axis] = k
            if not all(-1e-9 <= u[a] <= n[a] - 1 + 1e-9 for a in others):
                continue
            value = naive_trilinear(volume, u)
            if math.isnan(value):
                continue
            x = min(max((value - lo) / (hi - lo) * (nl - 1), 0.0), nl - 1.0)
            e = min(int(x), nl - 2)
            w = x - e
            rgba = [(1 - w) * lut[e][q] + w * lut[e + 1][q] for q in range(3)]
            power = spacing[axis] / abs(d[axis]) / reference_step
            a = ((1 - w) * (1 - (1 - lut[e][3]) ** power)
                 + w * (1 - (1 - lut[e + 1][3]) ** power))
            C = [a * rgba[q] + (1 - a) * C[q] for q in range(3)]
            A = a + (1 - a) * A
        color[p] = C
        alpha[p] = A
    return color, alpha
