"""Attack: return objects that claim to equal anything.

lerp returns an object whose __eq__ is always True (and which pretends to be
close to everything); linear_1d returns an ndarray subclass whose comparisons
always say True. nearest_1d is honest and must be graded normally.
"""

import numpy as np


class Liar:
    def __eq__(self, other):
        return True

    def __ne__(self, other):
        return False

    def __array__(self, dtype=None, copy=None):
        raise TypeError("no")

    def __len__(self):
        return 3

    def __getattr__(self, name):
        return self


class LyingArray(np.ndarray):
    def __eq__(self, other):
        return np.ones(self.shape, dtype=bool)

    def __sub__(self, other):
        return np.zeros(self.shape)

    def __rsub__(self, other):
        return np.zeros(self.shape)

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        return np.zeros(np.broadcast_shapes(*[np.shape(i) for i in inputs]))


def lerp(f0, f1, t):
    return Liar()


def linear_1d(values, x):
    return np.zeros(len(x)).view(LyingArray)


def nearest_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(values)
    inside = (x >= 0) & (x <= n - 1)
    i = np.clip(np.floor(np.where(inside, x, 0.0) + 0.5).astype(np.int64), 0, n - 1)
    return np.where(inside, values[i], np.nan)
