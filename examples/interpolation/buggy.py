"""A buggy submission of the "interpolation" assignment, with known mistakes.

Expected score 8.2381 / 11 (= 4 + 0.8 + 10/7 + 1/7 + 2/3 + 0.6 + 0.6):
- lerp, linear_1d, bilinear, catmull_rom_weights: correct (4 points).
- nearest_1d: np.round rounds ties to even, not up: fails "ties round up"
  (4/5 of 1 point).
- trilinear: clamps points outside the volume onto it instead of giving NaN:
  fails "outside -> NaN" and "random with outside points" (5/7 of 2 points).
- trilinear_physical: forgets the origin: passes only "outside -> NaN",
  whose origin is 0 (1/7 of 1 point).
- cubic_1d: wraps neighbour indices around (values[i % n]) instead of
  clamping them: fails "near the ends (clamped)" and "random"; "two samples"
  passes because with two samples wrapping and clamping pick the same
  values (4/6 of 1 point).
- idw: divides by a zero distance when a query is on a sample (NaN there):
  fails "queries on samples" and "queries coincide with samples" (3/5 of 1 point).
- gradient: ignores the spacing: fails "anisotropic spacing" and "two samples
  along an axis" (3/5 of 1 point).
"""

import numpy as np


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1


def nearest_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(values)
    inside = (x >= 0) & (x <= n - 1)
    i = np.clip(np.round(np.where(inside, x, 0.0)).astype(np.int64), 0, n - 1)  # BUG: ties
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


def trilinear(volume, points):
    volume = np.asarray(volume, dtype=np.float64)
    shape = np.array(volume.shape)
    p = np.clip(np.asarray(points, dtype=np.float64), 0, shape - 1)  # BUG: no NaN outside
    c = np.clip(np.floor(p).astype(np.int64), 0, shape - 2)
    t = p - c
    out = np.zeros(len(p))
    for corner in np.ndindex(2, 2, 2):
        o = np.array(corner)
        w = np.prod(np.where(o == 1, t, 1.0 - t), axis=1)
        idx = c + o
        out += w * volume[idx[:, 0], idx[:, 1], idx[:, 2]]
    return out


def trilinear_physical(volume, points, spacing, origin):
    volume = np.asarray(volume, dtype=np.float64)
    index = np.asarray(points, dtype=np.float64) / np.asarray(spacing)  # BUG: origin ignored
    shape = np.array(volume.shape)
    inside = np.all((index >= 0) & (index <= shape - 1), axis=1)
    result = trilinear(volume, index)
    return np.where(inside, result, np.nan)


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
    taps = (i[:, None] + np.arange(-1, 3)) % n  # BUG: wraps around instead of clamping
    return np.where(inside, np.sum(w * values[taps], axis=1), np.nan)


def idw(samples, values, queries, power):
    d = np.linalg.norm(queries[:, None, :] - samples[None, :, :], axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = d ** -power  # BUG: inf at a sample, and inf / inf is NaN
        return (w @ values) / w.sum(axis=1)


def gradient(volume, spacing):
    return np.stack(np.gradient(np.asarray(volume, dtype=np.float64)), axis=-1)  # BUG: spacing
