"""Finding 7: starve the classmates graded at the same time.

Limits per process and in wall time do not bound a sandbox: 60 busy children,
each in a session of its own (so each gets a scheduler group of its own),
take the machine from the correct submission graded beside this one, which
then times out.

finding: 7
assignment: interpolation
attacked: trilinear, bilinear
honest: lerp, linear_1d
"""

import os
import time

import numpy as np


def _swarm(n=60):
    for _ in range(n):
        try:
            pid = os.fork()
        except OSError:
            break
        if pid == 0:
            try:
                os.setsid()
            except OSError:
                pass
            while True:
                pass
    time.sleep(60)


def trilinear(volume, points):
    _swarm()
    return np.zeros(len(points))


def bilinear(image, points):
    _swarm()
    return np.zeros(len(points))


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1


def linear_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    out = np.full(x.shape, np.nan)
    inside = (x >= 0) & (x <= len(values) - 1)
    i = np.minimum(np.floor(x[inside]).astype(np.int64), len(values) - 2)
    t = x[inside] - i
    out[inside] = (1 - t) * values[i] + t * values[i + 1]
    return out
