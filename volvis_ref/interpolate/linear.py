"""Linear interpolation on grids: linear (1D), bilinear (2D), trilinear (3D).

The cell model: values live at the grid points and vary linearly along each
axis inside a cell, so the interpolant is continuous, exact at the samples,
and reproduces every (multi)linear function exactly. Along each axis the
point at fractional index ``u`` lies in cell ``i = min(floor(u), n - 2)`` with
local coordinate ``t = u - i`` in ``[0, 1]``, and

    linear:     f = (1 - t) f[i] + t f[i + 1]

Bilinear is that along axis j at rows i and i + 1, then along i between the
two results (three 1D steps); trilinear does four steps along k, two along j
and one along i (seven steps), over the eight corners of the cell.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import kernel, parallel_kernel, prange
from volvis_ref.interpolate._axis import axis_cell, not_finite
from volvis_ref.interpolate._domain import TOLERANCE, UNIFORM, finish, prepare, with_common_doc
from volvis_ref.interpolate._prefetch import prefetch

__all__ = ["linear", "bilinear", "trilinear"]

#: Points per work item of the trilinear kernel, and how many points ahead it
#: prefetches the corners (chosen by the benchmark's random points in a volume
#: larger than the cache).
_CHUNK = 2048
_AHEAD = 32


# --------------------------------------------------------------------------- kernels


@kernel
def _lerp(a, b, t):
    return (1.0 - t) * a + t * b


@parallel_kernel
def _linear_kernel(values, points, kind, origin, inv_spacing, axis0, fill):
    """Linear interpolation of 1D ``values`` at ``points`` (n, 1).

    Returns ``(out (n,) float64, number of points with non-finite coordinates)``.
    """
    n = points.shape[0]
    n0 = values.shape[0]
    out = np.empty(n)
    nbad = 0
    for p in prange(n):
        x = points[p, 0]
        if not_finite(x):
            nbad += 1
            out[p] = fill
            continue
        i, t = axis_cell(x, kind, origin[0], inv_spacing[0], axis0, n0)
        if i < 0:
            out[p] = fill
        else:
            out[p] = _lerp(values[i], values[i + 1], t)
    return out, nbad


@parallel_kernel
def _bilinear_kernel(values, points, kind, origin, inv_spacing, axis0, axis1, fill):
    """Bilinear interpolation of 2D ``values`` at ``points`` (n, 2); see ``_linear_kernel``."""
    n = points.shape[0]
    n0, n1 = values.shape
    out = np.empty(n)
    nbad = 0
    for p in prange(n):
        x0 = points[p, 0]
        x1 = points[p, 1]
        if not_finite(x0) or not_finite(x1):
            nbad += 1
            out[p] = fill
            continue
        i, t = axis_cell(x0, kind, origin[0], inv_spacing[0], axis0, n0)
        j, s = axis_cell(x1, kind, origin[1], inv_spacing[1], axis1, n1)
        if i < 0 or j < 0:
            out[p] = fill
            continue
        a = _lerp(values[i, j], values[i, j + 1], s)
        b = _lerp(values[i + 1, j], values[i + 1, j + 1], s)
        out[p] = _lerp(a, b, t)
    return out, nbad


@parallel_kernel
def _trilinear_kernel(values, points, kind, origin, inv_spacing, axis0, axis1, axis2, fill):
    """Trilinear interpolation of 3D ``values`` at ``points`` (n, 3), any geometry.

    The general kernel (rectilinear grids); uniform grids use
    ``_trilinear_uniform_kernel``. See ``_linear_kernel`` for the result.
    """
    n = points.shape[0]
    n0, n1, n2 = values.shape
    out = np.empty(n)
    nbad = 0
    for p in prange(n):
        x0 = points[p, 0]
        x1 = points[p, 1]
        x2 = points[p, 2]
        if not_finite(x0) or not_finite(x1) or not_finite(x2):
            nbad += 1
            out[p] = fill
            continue
        i, t = axis_cell(x0, kind, origin[0], inv_spacing[0], axis0, n0)
        j, s = axis_cell(x1, kind, origin[1], inv_spacing[1], axis1, n1)
        k, r = axis_cell(x2, kind, origin[2], inv_spacing[2], axis2, n2)
        if i < 0 or j < 0 or k < 0:
            out[p] = fill
            continue
        c00 = _lerp(values[i, j, k], values[i, j, k + 1], r)
        c01 = _lerp(values[i, j + 1, k], values[i, j + 1, k + 1], r)
        c10 = _lerp(values[i + 1, j, k], values[i + 1, j, k + 1], r)
        c11 = _lerp(values[i + 1, j + 1, k], values[i + 1, j + 1, k + 1], r)
        out[p] = _lerp(_lerp(c00, c01, s), _lerp(c10, c11, s), t)
    return out, nbad


@parallel_kernel
def _trilinear_uniform_kernel(flat, n0, n1, n2, strides, ahead_strides, points, origin,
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
            # unsigned offsets (see _axis.U1)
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
    """Run :func:`_trilinear_uniform_kernel` on a C- or Fortran-ordered volume in place.

    ``vals`` (n0, n1, n2) float32/float64, C- or F-contiguous; ``pts`` (n, 3)
    C-contiguous float64. Returns the kernel's ``(out, nbad)``.
    """
    item = vals.itemsize
    strides = np.array([st // item for st in vals.strides], dtype=np.int64)
    ahead = np.sort(strides)[1:][::-1].copy()
    n0, n1, n2 = vals.shape
    return _trilinear_uniform_kernel(vals.ravel(order="K"), n0, n1, n2, strides, ahead, pts,
                                     origin, inv_spacing, fill, np.empty(pts.shape[0]))


# --------------------------------------------------------------------------- public

@with_common_doc
def linear(values, points, *, spacing=None, origin=None, grid=None, fill_value=np.nan):
    """Linear interpolation of 1D samples.

    Parameters
    ----------
    values : (n0,) array_like of float
        Samples at ``origin + i * spacing`` (or ``grid.axes[0]``), ``n0 >= 2``.
        float32 is read as float32; integers become float64.
    points : (n,) or (n, 1) array_like of float
        Query positions in physical coordinates. Must be finite.
    %(common)s

    Returns
    -------
    (n,) float64
        ``(1 - t) * values[i] + t * values[i + 1]`` with
        ``u = (x - origin) / spacing``, ``i = min(floor(u), n0 - 2)``,
        ``t = u - i``; ``fill_value`` outside ``[0, n0 - 1]`` in index units
        (both ends included; points within 1e-9 cells outside are snapped in).

    Raises
    ------
    ValueError, TypeError
        Wrong shapes or dtypes, fewer than 2 samples, non-finite points,
        ``grid`` together with ``spacing``/``origin``; the message names the
        parameter.

    Notes
    -----
    A NaN sample propagates to every result whose cell touches it (even with
    weight 0), so masked regions stay visible. Inputs are never modified.

    See Also
    --------
    bilinear, trilinear, nearest, cubic

    Examples
    --------
    >>> linear([0.0, 10.0, 20.0], [0.25, 1.5, 3.0])
    array([ 2.5, 15. ,  nan])
    """
    geom, pts, fill = prepare(values, points, 1, spacing, origin, grid, fill_value)
    vals = geom.values
    ax0 = geom.padded_axes()[0]
    return finish(_linear_kernel(vals, pts, geom.kind, geom.origin, geom.inv_spacing, ax0,
                                  fill), pts)


@with_common_doc
def bilinear(values, points, *, spacing=None, origin=None, grid=None, fill_value=np.nan):
    """Bilinear interpolation of a 2D image.

    Parameters
    ----------
    values : (n0, n1) array_like of float
        Samples, indexed ``[i, j]``, at ``origin + (i, j) * spacing``; at
        least 2 along each axis.
    points : (n, 2) array_like of float
        Query positions ``(x_i, x_j)`` in physical coordinates, same axis
        order as ``values``. Must be finite.
    %(common)s

    Returns
    -------
    (n,) float64
        Linear along j on rows ``i`` and ``i + 1`` of the cell, then linear
        along i between the two; ``fill_value`` outside the grid.

    Raises
    ------
    ValueError, TypeError
        As :func:`linear`.

    Notes
    -----
    Exact for every function ``a + b x_i + c x_j + d x_i x_j``. NaN samples
    propagate to the results of the cells that touch them.

    See Also
    --------
    linear, trilinear
    """
    geom, pts, fill = prepare(values, points, 2, spacing, origin, grid, fill_value)
    vals = geom.values
    ax0, ax1, _ = geom.padded_axes()
    return finish(_bilinear_kernel(vals, pts, geom.kind, geom.origin, geom.inv_spacing, ax0,
                                    ax1, fill), pts)


@with_common_doc
def trilinear(values, points, *, spacing=None, origin=None, grid=None, fill_value=np.nan):
    """Trilinear interpolation of a 3D volume.

    Parameters
    ----------
    values : (n0, n1, n2) array_like of float
        Samples, indexed ``[i, j, k]``, at ``origin + (i, j, k) * spacing``;
        at least 2 along each axis. A float32 volume is read in place as
        float32 (not copied); arithmetic is float64.
    points : (n, 3) array_like of float
        Query positions ``(x_i, x_j, x_k)`` in physical coordinates. Must be
        finite.
    %(common)s

    Returns
    -------
    (n,) float64
        The trilinear interpolant: with ``u = (x - origin) / spacing`` per
        axis, cell ``(i, j, k) = min(floor(u), shape - 2)`` and local
        ``(t, s, r) = u - (i, j, k)``, four linear steps along k, two along j
        and one along i over the cell's eight corners. ``fill_value`` for
        points outside ``[0, n - 1]`` (index units) along any axis.

    Raises
    ------
    ValueError, TypeError
        As :func:`linear`.

    Notes
    -----
    Equals ``scipy.ndimage.map_coordinates(values, u.T, order=1)`` inside the
    grid. Exact for every trilinear function (in particular every linear
    one). A NaN sample propagates to every result whose cell touches it.
    Uniform grids use a kernel that splits the points into chunks (in
    parallel) and prefetches the corners of upcoming points; rectilinear grids
    locate each coordinate by binary search along its axis.

    See Also
    --------
    linear, bilinear, cubic, gradient

    Examples
    --------
    >>> vol = np.arange(8.0).reshape(2, 2, 2)
    >>> trilinear(vol, [[0.5, 0.5, 0.5], [1.0, 1.0, 1.0]])
    array([3.5, 7. ])
    """
    geom, pts, fill = prepare(values, points, 3, spacing, origin, grid, fill_value,
                              fortran=True)
    vals = geom.values
    if geom.kind == UNIFORM:
        if geom.transposed:
            # a Fortran-ordered volume, read in place: its transpose with the axes reversed
            vals = vals.T
            origin, inv = geom.origin[::-1].copy(), geom.inv_spacing[::-1].copy()
        else:
            origin, inv = geom.origin, geom.inv_spacing
        return finish(trilinear_uniform(vals, pts, origin, inv, fill), pts)
    if geom.transposed:   # rectilinear: the general kernel reads C order
        geom = prepare(values, points, 3, spacing, origin, grid, fill_value)[0]
        vals = geom.values
    ax0, ax1, ax2 = geom.padded_axes()
    return finish(_trilinear_kernel(vals, pts, geom.kind, geom.origin, geom.inv_spacing, ax0,
                                     ax1, ax2, fill), pts)
