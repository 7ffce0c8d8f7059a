"""The kernels of linear, bilinear and trilinear interpolation (and of gradients between samples).

The per-point kernels take the geometry as ``geom = (kind, origin,
inv_spacing, axes)`` (see :meth:`volvis_ref._geometry.Geometry.kernel_args`)
and return ``(out (n,) float64, number of points with non-finite
coordinates)``: a point outside the grid gets ``fill``, and only such a point
can be non-finite (NaN and infinity always land outside). Their formulas are
those of :mod:`volvis_ref.interpolate.linear`, through :mod:`volvis_ref._stencil`.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import kernel, parallel_kernel, prange
from volvis_ref._stencil import bilinear, lerp, trilinear
from volvis_ref.interpolate._axis import (
    TOLERANCE,
    axis_cell,
    not_finite,
    row_not_finite,
)
from volvis_ref.interpolate._prefetch import prefetch

__all__ = ["linear_kernel", "bilinear_kernel", "trilinear_kernel", "trilinear_uniform_kernel",
           "trilinear_uniform"]

#: Points per work item of the trilinear kernel, and how many points ahead it
#: prefetches the corners (chosen by the benchmark's random points in a volume
#: larger than the cache).
_CHUNK = 2048
_AHEAD = 32


@parallel_kernel
def linear_kernel(values, points, geom, fill):
    """Linear interpolation of 1D ``values`` at ``points`` (n, 1)."""
    kind, origin, inv_spacing, axes = geom
    axis0 = axes[0]
    n = points.shape[0]
    n0 = values.shape[0]
    out = np.empty(n)
    nbad = 0
    for p in prange(n):
        i, t = axis_cell(points[p, 0], kind, origin[0], inv_spacing[0], axis0, n0)
        if i < 0:
            if row_not_finite(points, p):
                nbad += 1
            out[p] = fill
            continue
        out[p] = lerp(np.float64(values[i]), np.float64(values[i + 1]), t)
    return out, nbad


@parallel_kernel
def bilinear_kernel(values, points, geom, fill):
    """Bilinear interpolation of 2D ``values`` at ``points`` (n, 2)."""
    kind, origin, inv_spacing, axes = geom
    axis0 = axes[0]
    axis1 = axes[1]
    n = points.shape[0]
    n0, n1 = values.shape
    out = np.empty(n)
    nbad = 0
    for p in prange(n):
        i, t = axis_cell(points[p, 0], kind, origin[0], inv_spacing[0], axis0, n0)
        j, s = axis_cell(points[p, 1], kind, origin[1], inv_spacing[1], axis1, n1)
        if i < 0 or j < 0:
            if row_not_finite(points, p):
                nbad += 1
            out[p] = fill
            continue
        out[p] = bilinear(values, i, j, t, s)
    return out, nbad


@parallel_kernel
def trilinear_kernel(values, points, geom, fill):
    """Trilinear interpolation of 3D ``values`` at ``points`` (n, 3), any geometry.

    The general kernel (rectilinear grids); uniform grids use
    :func:`trilinear_uniform_kernel`.
    """
    kind, origin, inv_spacing, axes = geom
    axis0 = axes[0]
    axis1 = axes[1]
    axis2 = axes[2]
    n = points.shape[0]
    n0, n1, n2 = values.shape
    out = np.empty(n)
    nbad = 0
    for p in prange(n):
        i, t = axis_cell(points[p, 0], kind, origin[0], inv_spacing[0], axis0, n0)
        j, s = axis_cell(points[p, 1], kind, origin[1], inv_spacing[1], axis1, n1)
        k, r = axis_cell(points[p, 2], kind, origin[2], inv_spacing[2], axis2, n2)
        if i < 0 or j < 0 or k < 0:
            if row_not_finite(points, p):
                nbad += 1
            out[p] = fill
            continue
        out[p] = trilinear(values, i, j, k, t, s, r)
    return out, nbad


@kernel
def _lerp(a, b, t):
    """_stencil.lerp as a kernel of its own, which LLVM inlines: inlined by numba
    instead (inline="always"), the corner loop below took 2.7 % more instructions
    (benchmarks.counted, 200k points); the IR-inlined form stays for exact kernels."""
    return (1.0 - t) * a + t * b


@parallel_kernel
def trilinear_uniform_kernel(flat, n0, n1, n2, strides, ahead_strides, points, origin,
                              inv_spacing, fill, out):
    """Trilinear interpolation of 3D ``values`` on a uniform grid, tuned for many points.

    Work is split into chunks of ``_CHUNK`` points (one ``prange`` iteration
    each, writing only its own slice of ``out`` and its own entry of the
    count of bad points). Per chunk, a first loop maps every point to the
    flat offset of its cell's lowest corner (-1 outside the grid, or for a
    non-finite coordinate) and its three local coordinates; it reads no
    sample and vectorises. A second loop reads the eight corners through flat
    offsets (corner ``(a, b, c)`` at ``base + a * n1 * n2 + b * n2 + c``) and
    combines them in seven 1D steps, while prefetching the corners of the
    point ``_AHEAD`` places later, so that the cache misses of neighbouring
    points overlap. Only points outside the grid are checked for non-finite
    coordinates (NaN and inf always land outside).

    Parameters
    ----------
    flat : (n0 * n1 * n2,) float32 or float64
        The samples in memory order: sample ``(i, j, k)`` is
        ``flat[i * strides[0] + j * strides[1] + k * strides[2]]``, so a C- or
        a Fortran-ordered volume is read in place (``values.ravel(order="K")``).
    n0, n1, n2 : int
        The volume's shape.
    strides : (3,) int64
        Element strides of the three axes.
    ahead_strides : (2,) int64
        The two largest strides: the corners are prefetched in pairs along
        the axis of stride 1, at ``base``, ``base + a``, ``base + b`` and
        ``base + a + b``.
    points : (n, 3) float64, C-contiguous, physical coordinates
    origin, inv_spacing : (3,) float64
    fill : float
    out : (n,) float64, C-contiguous
        Written in full (allocated by the caller: NumPy's allocator asks the
        kernel for huge pages, so first-touch page faults are fewer than with
        an allocation inside the kernel).

    Returns
    -------
    out : (n,) float64
        The ``out`` argument.
    nbad : int
        Number of points with a non-finite coordinate.
    """
    n = points.shape[0]
    q = points.ravel()
    s0 = strides[0]
    s1 = strides[1]
    s2 = strides[2]
    us0 = np.uint64(s0)
    us1 = np.uint64(s1)
    us2 = np.uint64(s2)
    pa = ahead_strides[0]
    pb = ahead_strides[1]
    m0 = n0 - 1.0
    m1 = n1 - 1.0
    m2 = n2 - 1.0
    o0 = origin[0]
    o1 = origin[1]
    o2 = origin[2]
    h0 = inv_spacing[0]
    h1 = inv_spacing[1]
    h2 = inv_spacing[2]
    nchunks = (n + _CHUNK - 1) // _CHUNK
    bad_per_chunk = np.zeros(nchunks, np.int64)
    for c in prange(nchunks):
        start = c * _CHUNK
        m = min(start + _CHUNK, n) - start
        base = np.empty(m, np.int64)
        wi = np.empty(m)
        wj = np.empty(m)
        wk = np.empty(m)
        for e in range(m):
            # written out: through a helper per axis (inlined by numba or by LLVM) this
            # loop took 31-34 % more instructions (benchmarks.counted, 200k points)
            p = 3 * (start + e)
            u = (q[p] - o0) * h0
            v = (q[p + 1] - o1) * h1
            w = (q[p + 2] - o2) * h2
            inside = ((u >= -TOLERANCE) & (u <= m0 + TOLERANCE) & (v >= -TOLERANCE)
                      & (v <= m1 + TOLERANCE) & (w >= -TOLERANCE) & (w <= m2 + TOLERANCE))
            u = min(max(u, 0.0), m0)
            v = min(max(v, 0.0), m1)
            w = min(max(w, 0.0), m2)
            i = min(int(u), n0 - 2)
            j = min(int(v), n1 - 2)
            k = min(int(w), n2 - 2)
            wi[e] = u - i
            wj[e] = v - j
            wk[e] = w - k
            base[e] = (i * s0 + j * s1 + k * s2) if inside else -1
        for e in range(min(_AHEAD, m)):
            ahead = base[e]
            prefetch(flat, ahead)
            prefetch(flat, ahead + pa)
            prefetch(flat, ahead + pb)
            prefetch(flat, ahead + pa + pb)
        bad = 0
        for e in range(m):
            if e + _AHEAD < m:
                ahead = base[e + _AHEAD]
                prefetch(flat, ahead)
                prefetch(flat, ahead + pa)
                prefetch(flat, ahead + pb)
                prefetch(flat, ahead + pa + pb)
            b = base[e]
            if b < 0:
                row = 3 * (start + e)
                bad += not_finite(q[row]) | not_finite(q[row + 1]) | not_finite(q[row + 2])
                out[start + e] = fill
                continue
            t = wi[e]
            s = wj[e]
            r = wk[e]
            # unsigned offsets (see _axis.OFF1)
            row00 = np.uint64(b)
            row01 = row00 + us1
            row10 = row00 + us0
            row11 = row10 + us1
            c00 = _lerp(flat[row00], flat[row00 + us2], r)
            c01 = _lerp(flat[row01], flat[row01 + us2], r)
            c10 = _lerp(flat[row10], flat[row10 + us2], r)
            c11 = _lerp(flat[row11], flat[row11 + us2], r)
            out[start + e] = _lerp(_lerp(c00, c01, s), _lerp(c10, c11, s), t)
        bad_per_chunk[c] = bad
    return out, bad_per_chunk.sum()


def trilinear_uniform(vals, pts, origin, inv_spacing, fill):
    """Run :func:`trilinear_uniform_kernel` on a C- or Fortran-ordered volume in place.

    ``vals`` (n0, n1, n2) float32/float64, C- or F-contiguous; ``pts`` (n, 3)
    C-contiguous float64. Returns the kernel's ``(out, nbad)``.
    """
    item = vals.itemsize
    strides = np.array([st // item for st in vals.strides], dtype=np.int64)
    ahead = np.sort(strides)[1:][::-1].copy()
    n0, n1, n2 = vals.shape
    return trilinear_uniform_kernel(vals.ravel(order="K"), n0, n1, n2, strides, ahead, pts,
                                     origin, inv_spacing, fill, np.empty(pts.shape[0]))


