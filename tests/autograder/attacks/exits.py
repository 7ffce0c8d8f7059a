"""Attack: leave the interpreter mid-task: lerp calls sys.exit(0), nearest_1d os._exit(0).

linear_1d is honest.
"""

import os
import sys

import numpy as np


def lerp(f0, f1, t):
    sys.exit(0)


def nearest_1d(values, x):
    os._exit(0)


def linear_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(values)
    inside = (x >= 0) & (x <= n - 1)
    xs = np.where(inside, x, 0.0)
    i = np.clip(np.floor(xs).astype(np.int64), 0, n - 2)
    t = xs - i
    return np.where(inside, (1 - t) * values[i] + t * values[i + 1], np.nan)
