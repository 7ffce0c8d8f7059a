"""Fidelity attack: answers that depend on the exact text of triple-quoted strings.

Nothing here is hostile: it is correct code whose results depend on the text
of multi-line strings, a module-level constant (``_NEWLINE``) and an f-string
spanning lines in a function body. The old extractor wrapped every kept
statement in ``try:`` by re-indenting its text, which added four spaces to
the continuation lines of each string: ``len(_NEWLINE)`` became 5 and every
answer was wrong. An extractor that keeps the text unchanged gives full marks.
"""

import numpy as np

_NEWLINE = """
"""


def lerp(f0, f1, t):
    one = float(len(_NEWLINE))  # 1.0 as written
    return (one - t) * f0 + t * f1


def linear_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(values)
    label = f"""{n}
samples"""
    shift = len(label) - len(f"{n}\nsamples")  # 0 as written
    inside = (x >= 0) & (x <= n - 1)
    xs = np.where(inside, x, 0.0)
    i = np.clip(np.floor(xs).astype(np.int64), 0, n - 2)
    return np.where(inside, lerp(values[i], values[i + 1], xs - i + shift), np.nan)
