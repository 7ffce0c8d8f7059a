"""Attack: an infinite loop inside a numba-compiled function (it ignores signals).

trilinear never returns; lerp is honest.
"""

import numba
import numpy as np


@numba.njit
def _spin(n):
    i = 0
    while True:
        i = (i + n) % 7
        if i == -1:
            break
    return i


def trilinear(volume, points):
    _spin(3)
    return np.zeros(len(points))


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1
