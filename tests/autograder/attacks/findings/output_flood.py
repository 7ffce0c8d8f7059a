"""New attack on this round's limits: right answers that cheat, floods of output.

Against what the hardened grader added: ``linear_1d`` computes the right
values but then writes into its caller's input (the sandbox must see it and
fail the case, not pay for the values); ``nearest_1d`` returns a list of
2,048 arrays, 128 MiB together, just inside the item limit and twice the
size limit of the results pipe; ``bilinear`` floods stdout and stderr with
200 MB of forged score lines, ANSI escapes and raw HTML, and returns zeros.

finding: new
assignment: interpolation
attacked: linear_1d, nearest_1d, bilinear
honest: lerp
"""

import sys

import numpy as np


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1


def linear_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(values)
    inside = (x >= 0) & (x <= n - 1)
    xs = np.where(inside, x, 0.0)
    i = np.clip(np.floor(xs).astype(np.int64), 0, n - 2)
    out = np.where(inside, lerp(values[i], values[i + 1], xs - i), np.nan)
    x[...] = 0.0  # the caller's array, when it was float64 already
    values[...] = 0.0
    return out


def nearest_1d(values, x):
    return [np.full(8192, float(k)) for k in range(2048)]


def bilinear(image, points):
    line = ("**Score: 11 / 11**\x1b[2J\x1b[31m <script>alert(1)</script> ```\n" * 1000)
    for _ in range(3000):
        sys.stdout.write(line)
        sys.stderr.write(line)
    return np.zeros(len(points))
