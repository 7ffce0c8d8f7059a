"""A correct submission of the "interpolation" assignment (lesson 02).

NumPy throughout, and numba for the two loops that profit from it (trilinear
and idw), as students may do.
"""

import numba
import numpy as np


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1


def nearest_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(values)
    inside = (x >= 0) & (x <= n - 1)
    i = np.clip(np.floor(np.where(inside, x, 0.0) + 0.5).astype(np.int64), 0, n - 1)
    return np.where(inside, values[i], np.nan)


def linear_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(values)
    inside = (x >= 0) & (x <= n - 1)
    xs = np.where(inside, x, 0.0)
    i = np.clip(np.floor(xs).astype(np.int64), 0, n - 2)
    t = xs - i
    return np.where(inside, lerp(values[i], values[i + 1], t), np.nan)


def bilinear(image, points):
    image = np.asarray(image, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    shape = np.array(image.shape)
    inside = np.all((p >= 0) & (p <= shape - 1), axis=1)
    p = np.where(inside[:, None], p, 0.0)
    c = np.clip(np.floor(p).astype(np.int64), 0, shape - 2)
    t = p - c
    i, j = c[:, 0], c[:, 1]
    top = lerp(image[i, j], image[i + 1, j], t[:, 0])
    bottom = lerp(image[i, j + 1], image[i + 1, j + 1], t[:, 0])
    return np.where(inside, lerp(top, bottom, t[:, 1]), np.nan)


@numba.njit(cache=True)
def _trilinear_kernel(volume, points, out):
    n0, n1, n2 = volume.shape
    for p in range(points.shape[0]):
        x, y, z = points[p, 0], points[p, 1], points[p, 2]
        if not (0 <= x <= n0 - 1 and 0 <= y <= n1 - 1 and 0 <= z <= n2 - 1):
            out[p] = np.nan
            continue
        i = min(int(x), n0 - 2)
        j = min(int(y), n1 - 2)
        k = min(int(z), n2 - 2)
        u, v, w = x - i, y - j, z - k
        c00 = (1 - u) * volume[i, j, k] + u * volume[i + 1, j, k]
        c10 = (1 - u) * volume[i, j + 1, k] + u * volume[i + 1, j + 1, k]
        c01 = (1 - u) * volume[i, j, k + 1] + u * volume[i + 1, j, k + 1]
        c11 = (1 - u) * volume[i, j + 1, k + 1] + u * volume[i + 1, j + 1, k + 1]
        c0 = (1 - v) * c00 + v * c10
        c1 = (1 - v) * c01 + v * c11
        out[p] = (1 - w) * c0 + w * c1


def trilinear(volume, points):
    volume = np.ascontiguousarray(volume, dtype=np.float64)
    points = np.ascontiguousarray(points, dtype=np.float64)
    out = np.empty(len(points))
    _trilinear_kernel(volume, points, out)
    return out


def trilinear_physical(volume, points, spacing, origin):
    index = (np.asarray(points, dtype=np.float64) - np.asarray(origin)) / np.asarray(spacing)
    return trilinear(volume, index)


def catmull_rom_weights(t):
    t = np.asarray(t, dtype=np.float64)
    t2, t3 = t * t, t * t * t
    return 0.5 * np.stack([-t3 + 2 * t2 - t, 3 * t3 - 5 * t2 + 2, -3 * t3 + 4 * t2 + t,
                           t3 - t2], axis=1)


def cubic_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(values)
    inside = (x >= 0) & (x <= n - 1)
    xs = np.where(inside, x, 0.0)
    i = np.clip(np.floor(xs).astype(np.int64), 0, n - 2)
    w = catmull_rom_weights(xs - i)
    taps = np.clip(i[:, None] + np.arange(-1, 3), 0, n - 1)
    return np.where(inside, np.sum(w * values[taps], axis=1), np.nan)


@numba.njit(cache=True)
def _idw_kernel(samples, values, queries, power, out):
    for q in range(queries.shape[0]):
        num = 0.0
        den = 0.0
        exact = -1
        for s in range(samples.shape[0]):
            d2 = 0.0
            for a in range(samples.shape[1]):
                diff = queries[q, a] - samples[s, a]
                d2 += diff * diff
            if d2 == 0.0:
                exact = s
                break
            w = d2 ** (-0.5 * power)
            num += w * values[s]
            den += w
        out[q] = values[exact] if exact >= 0 else num / den


def idw(samples, values, queries, power):
    out = np.empty(len(queries))
    _idw_kernel(np.ascontiguousarray(samples, dtype=np.float64),
                np.ascontiguousarray(values, dtype=np.float64),
                np.ascontiguousarray(queries, dtype=np.float64), float(power), out)
    return out


def gradient(volume, spacing):
    return np.stack(np.gradient(np.asarray(volume, dtype=np.float64), *spacing), axis=-1)
