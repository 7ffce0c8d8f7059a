"""Inline stencils shared by the kernels: linear blends, trilinear cells, grid derivatives.

Every function here is an :data:`~volvis_ref._jit.inline_kernel`: numba copies
its IR into the caller before type inference, so a hot loop that calls
:func:`trilinear` pays no call and no array allocation, and the caller's
fast-math flags apply. Arguments are scalars or an array with indices; results
are scalars or tuples of scalars (never a new array).

Samples are promoted to float64 before any arithmetic.

NaN policy of the grid derivatives (``nan_policy``):

:data:`NAN_PROPAGATE`
    ``numpy.gradient`` with ``edge_order=1``: the difference is taken whatever
    the samples hold, so a NaN neighbour gives a NaN derivative.
:data:`NAN_ONE_SIDED`
    A NaN neighbour is left out: the one-sided difference towards the finite
    neighbour, and 0 when both neighbours are NaN (marching cubes' normals
    next to masked samples).
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import inline_kernel

__all__ = ["NAN_PROPAGATE", "NAN_ONE_SIDED", "lerp", "at", "trilinear", "bilinear",
           "derivative", "derivative_rectilinear"]

#: A NaN sample makes the derivative NaN (``numpy.gradient``).
NAN_PROPAGATE = 0
#: A NaN neighbour is skipped: one-sided difference, 0 when both neighbours are NaN.
NAN_ONE_SIDED = 1


@inline_kernel
def lerp(a, b, t):
    """``(1 - t) a + t b``: ``a`` at ``t = 0`` and ``b`` at ``t = 1``.

    The weighted form of the interpolation lessons and of
    ``scipy.ndimage.map_coordinates``. In an :data:`~volvis_ref._jit.exact_kernel`
    both ends are exact; the fast-math flags of the other kernels let LLVM
    reassociate it, so there an end may be off by a rounding.
    """
    return (1.0 - t) * a + t * b


@inline_kernel
def at(vol, i, j, k):
    """``vol[i, j, k]`` as float64."""
    return np.float64(vol[i, j, k])


@inline_kernel
def bilinear(img, i, j, u, v):
    """Bilinear value in the cell ``(i, j)`` of ``img`` at local coordinates ``(u, v)`` in [0, 1].

    Blended along axis 1 first, then axis 0.
    """
    f00 = np.float64(img[i, j])
    f01 = np.float64(img[i, j + 1])
    f10 = np.float64(img[i + 1, j])
    f11 = np.float64(img[i + 1, j + 1])
    return lerp(lerp(f00, f01, v), lerp(f10, f11, v), u)


@inline_kernel
def trilinear(vol, i, j, k, u, v, w):
    """Trilinear value in the cell ``(i, j, k)`` of ``vol`` at local coordinates ``(u, v, w)``.

    ``u, v, w`` in [0, 1] along axes 0, 1, 2; blended along axis 2 first, then
    1, then 0. The cell's eight corners must be inside ``vol``.
    """
    c00 = lerp(np.float64(vol[i, j, k]), np.float64(vol[i, j, k + 1]), w)
    c01 = lerp(np.float64(vol[i, j + 1, k]), np.float64(vol[i, j + 1, k + 1]), w)
    c10 = lerp(np.float64(vol[i + 1, j, k]), np.float64(vol[i + 1, j, k + 1]), w)
    c11 = lerp(np.float64(vol[i + 1, j + 1, k]), np.float64(vol[i + 1, j + 1, k + 1]), w)
    return lerp(lerp(c00, c01, v), lerp(c10, c11, v), u)


@inline_kernel
def _neighbour(vol, i, j, k, axis, step):
    if axis == 0:
        return np.float64(vol[i + step, j, k])
    if axis == 1:
        return np.float64(vol[i, j + step, k])
    return np.float64(vol[i, j, k + step])


@inline_kernel
def derivative(vol, i, j, k, axis, h, nan_policy):
    """Derivative along ``axis`` at the grid point ``(i, j, k)``, in physical units (step ``h``).

    Central ``(f[+1] - f[-1]) / 2h`` inside, one-sided ``(f[1] - f[0]) / h``
    on the border (``numpy.gradient``, ``edge_order=1``); a NaN neighbour is
    treated as ``nan_policy`` says (see the module). ``vol`` has 3 axes; a 2D
    field is passed with a trailing axis of length 1, and ``axis`` must have
    at least 2 samples.
    """
    n = vol.shape[axis]
    x = i if axis == 0 else (j if axis == 1 else k)
    f0 = np.float64(vol[i, j, k])
    lo = _neighbour(vol, i, j, k, axis, -1) if x > 0 else np.nan
    hi = _neighbour(vol, i, j, k, axis, 1) if x < n - 1 else np.nan
    if nan_policy == NAN_PROPAGATE:
        if x == 0:
            return (hi - f0) / h
        if x == n - 1:
            return (f0 - lo) / h
        return (hi - lo) / (2.0 * h)
    if lo == lo and hi == hi:
        return (hi - lo) / (2.0 * h)
    if hi == hi:
        return (hi - f0) / h
    if lo == lo:
        return (f0 - lo) / h
    return 0.0


@inline_kernel
def derivative_rectilinear(vol, i, j, k, axis, coords):
    """Derivative along ``axis`` at ``(i, j, k)`` on a rectilinear axis with coordinates ``coords``.

    One-sided on the border, and inside the second-order formula for unequal
    steps that ``numpy.gradient`` uses with coordinate arrays. NaN propagates.
    """
    n = vol.shape[axis]
    x = i if axis == 0 else (j if axis == 1 else k)
    f0 = np.float64(vol[i, j, k])
    if x == 0:
        return (_neighbour(vol, i, j, k, axis, 1) - f0) / (coords[1] - coords[0])
    if x == n - 1:
        return (f0 - _neighbour(vol, i, j, k, axis, -1)) / (coords[n - 1] - coords[n - 2])
    fm = _neighbour(vol, i, j, k, axis, -1)
    fp = _neighbour(vol, i, j, k, axis, 1)
    h1 = coords[x] - coords[x - 1]
    h2 = coords[x + 1] - coords[x]
    return (-(h2 / (h1 * (h1 + h2))) * fm + ((h2 - h1) / (h1 * h2)) * f0
            + (h1 / (h2 * (h1 + h2))) * fp)
