"""Per-axis helpers the interpolation kernels share (serial, inlined by LLVM).

An axis is either uniform (``kind == UNIFORM``: sample ``i`` at
``origin + i * spacing``, passed as ``origin`` and ``inv_spacing``) or
rectilinear (``kind == RECTILINEAR``: sample ``i`` at ``axis[i]``, strictly
increasing). ``n`` is the number of samples along the axis.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import inline_kernel, kernel
from volvis_ref.interpolate._domain import TOLERANCE, UNIFORM

_BIG = np.finfo(np.float64).max

#: Unsigned offsets 1, 2, 3 for sample offsets kept unsigned in the hot reads:
#: numba then skips its negative-index wrap-around test on each read.
OFF1 = np.uint64(1)
OFF2 = np.uint64(2)
OFF3 = np.uint64(3)


@kernel
def not_finite(x):
    """True for NaN and +-inf."""
    return not (abs(x) <= _BIG)


@kernel
def axis_cell(x, kind, origin, inv_spacing, axis, n):
    """The cell ``c`` in ``[0, n - 2]`` holding coordinate ``x`` and the local ``t`` in [0, 1].

    ``c = min(floor(u), n - 2)`` with ``u`` the (fractional) index of ``x``, so
    the last sample belongs to the last cell. Coordinates within
    ``TOLERANCE`` cell widths outside the first or last sample are snapped
    onto it. Returns ``(-1, 0.0)`` outside the axis or for NaN. Needs
    ``n >= 2``.
    """
    if kind == UNIFORM:
        u = (x - origin) * inv_spacing
        m = n - 1.0
        if not (u >= -TOLERANCE and u <= m + TOLERANCE):
            return -1, 0.0
        u = min(max(u, 0.0), m)
        c = min(int(u), n - 2)
        return c, u - c
    lo = axis[0]
    hi = axis[n - 1]
    if not (x >= lo and x <= hi):
        if x < lo and x >= lo - TOLERANCE * (axis[1] - lo):
            x = lo
        elif x > hi and x <= hi + TOLERANCE * (hi - axis[n - 2]):
            x = hi
        else:
            return -1, 0.0
    a = 0
    b = n - 1
    while b - a > 1:
        mid = (a + b) >> 1
        if axis[mid] <= x:
            a = mid
        else:
            b = mid
    return a, (x - axis[a]) / (axis[a + 1] - axis[a])


@kernel
def axis_nearest(x, kind, origin, inv_spacing, axis, n):
    """Index of the sample nearest to ``x`` (ties go to the higher index), -1 outside.

    Uniform: ``floor(u + 0.5)`` clamped to ``[0, n - 1]``, domain
    ``[0, n - 1]`` in index units (``n == 1`` allowed). Rectilinear: the
    nearer end of the cell that holds ``x`` (``t >= 0.5`` picks the upper one).
    """
    if kind == UNIFORM:
        u = (x - origin) * inv_spacing
        if not (u >= -TOLERANCE and u <= n - 1.0 + TOLERANCE):
            return -1
        i = int(np.floor(u + 0.5))
        return min(max(i, 0), n - 1)
    c, t = axis_cell(x, kind, origin, inv_spacing, axis, n)
    if c < 0:
        return -1
    return c + 1 if t >= 0.5 else c


@inline_kernel
def row_not_finite(points, p):
    """True if any coordinate of ``points[p]`` is NaN or infinite."""
    bad = False
    for a in range(points.shape[1]):
        bad |= not_finite(points[p, a])
    return bad


