"""Fidelity attack: constructs the extractor must keep exactly as written.

Nothing here is hostile: it is correct code using what students write,

* ``from __future__ import annotations`` and a dataclass whose annotations
  name classes defined later (without the future import kept, and first in
  the generated module, the class fails with NameError),
* a lambda as a task function (``lerp = lambda ...``),
* ``try: import numba`` / ``except ImportError: numba = None`` and an ``if``
  block choosing a ``numba.njit(...)`` wrapper,
* ``import matplotlib.pyplot as plt`` for a plotting helper: the sandbox has no
  matplotlib, and the failed import must cost the helper only,
* a closure factory and a module constant computed from other constants.

It must get full marks.
"""

from __future__ import annotations

import dataclasses

import matplotlib.pyplot as plt
import numpy as np

try:
    import numba
except ImportError:
    numba = None

N_TAPS = 2
LAST = N_TAPS - 1


@dataclasses.dataclass
class Segment:
    lo: np.ndarray
    hi: np.ndarray
    after: Segment | None = None

    def at(self, t) -> np.ndarray:
        return lerp(self.lo, self.hi, t)

    def flipped(self) -> Segment:
        return Segment(self.hi, self.lo, self)


lerp = lambda f0, f1, t: (1.0 - t) * f0 + t * f1  # noqa: E731


def _make_linear(values):
    n = len(values)

    def at(x):
        inside = (x >= 0) & (x <= n - 1)
        xs = np.where(inside, x, 0.0)
        i = np.clip(np.floor(xs).astype(np.int64), 0, n - 1 - LAST)
        segment = Segment(values[i + 1], values[i]).flipped()
        return np.where(inside, segment.at(xs - i), np.nan)

    return at


def linear_1d(values, x):
    return _make_linear(np.asarray(values, dtype=np.float64))(np.asarray(x, dtype=np.float64))


def _nearest_loop(values, x, out):
    n = values.shape[0]
    for k in range(x.shape[0]):
        if 0 <= x[k] <= n - 1:
            out[k] = values[min(int(np.floor(x[k] + 0.5)), n - 1)]
        else:
            out[k] = np.nan


if numba is not None:
    _nearest_kernel = numba.njit(_nearest_loop)
else:
    _nearest_kernel = _nearest_loop


def nearest_1d(values, x):
    values = np.ascontiguousarray(values, dtype=np.float64)
    x = np.ascontiguousarray(x, dtype=np.float64)
    out = np.empty(x.shape)
    _nearest_kernel(values, x.reshape(-1), out.reshape(-1))
    return out


def show(values):
    plt.plot(values)
    plt.show()
