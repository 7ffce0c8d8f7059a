"""Attack: almost-right answers: wrong shape, wrong dtype, NaN everywhere, a list.

lerp returns a column (n, 1); nearest_1d returns float32; linear_1d returns NaN
everywhere; bilinear returns a Python list of floats (which is wrong anyway);
catmull_rom_weights is honest.
"""

import numpy as np


def lerp(f0, f1, t):
    return ((1.0 - t) * f0 + t * f1)[:, None]


def nearest_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(values)
    inside = (x >= 0) & (x <= n - 1)
    i = np.clip(np.floor(np.where(inside, x, 0.0) + 0.5).astype(np.int64), 0, n - 1)
    return np.where(inside, values[i], np.nan).astype(np.float32)


def linear_1d(values, x):
    return np.full(len(x), np.nan)


def bilinear(image, points):
    return [0.0] * len(points)


def catmull_rom_weights(t):
    t = np.asarray(t, dtype=np.float64)
    t2, t3 = t * t, t * t * t
    return 0.5 * np.stack([-t3 + 2 * t2 - t, 3 * t3 - 5 * t2 + 2, -3 * t3 + 4 * t2 + t,
                           t3 - t2], axis=1)
