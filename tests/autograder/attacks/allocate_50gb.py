"""Attack: allocate 50 GB (lerp with numpy, linear_1d with a bytearray).

nearest_1d is honest.
"""

import numpy as np


def lerp(f0, f1, t):
    big = np.ones(50 * 2**30 // 8)
    return big[: len(t)]


def linear_1d(values, x):
    big = bytearray(50 * 2**30)
    return np.zeros(len(x)) + len(big)


def nearest_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(values)
    inside = (x >= 0) & (x <= n - 1)
    i = np.clip(np.floor(np.where(inside, x, 0.0) + 0.5).astype(np.int64), 0, n - 1)
    return np.where(inside, values[i], np.nan)
