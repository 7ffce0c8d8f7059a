"""Tensor-product cubic interpolation on uniform grids: Catmull-Rom and cubic B-spline.

Along one axis, a point at fractional index ``u`` lies in cell
``i = min(floor(u), n - 2)`` with local ``t = u - i``, and the result is a
weighted sum of the four samples ``i - 1, i, i + 1, i + 2`` (indices clamped
to ``[0, n - 1]``, i.e. the edge sample is repeated beyond the border).
In 2D and 3D the same weights are applied along every axis (4 x 4 or
4 x 4 x 4 samples).

Catmull-Rom (``kind="catmull-rom"``) interpolates: weights
``(-t^3 + 2t^2 - t, 3t^3 - 5t^2 + 2, -3t^3 + 4t^2 + t, t^3 - t^2) / 2``; it
passes through the samples, is C1, and reproduces polynomials up to degree 2
exactly away from the border.

Cubic B-spline (``kind="bspline"``) approximates: weights
``((1 - t)^3, 3t^3 - 6t^2 + 4, -3t^3 + 3t^2 + 3t + 1, t^3) / 6``; it is C2
and smoother, but does not pass through the samples (it blurs them; no
prefilter is applied here), and reproduces linear functions exactly away from
the border.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import kernel, parallel_kernel, prange
from volvis_ref._validate import as_choice
from volvis_ref.interpolate._axis import (
    OFF1,
    OFF2,
    OFF3,
    TOLERANCE,
    axis_cell,
    not_finite,
    row_not_finite,
)
from volvis_ref.interpolate._domain import UNIFORM, finish, prepare, with_common_doc
from volvis_ref.interpolate._prefetch import prefetch
from volvis_ref.interpolate._slabs import in_slab_order

__all__ = ["cubic", "KINDS"]

#: Accepted values of ``kind``, in the order of the kernels' integer code.
KINDS = ("catmull-rom", "bspline")
#: The kernels' codes of ``KINDS``.
CATMULL_ROM = 0
BSPLINE = 1

#: Points per work item of the 3D kernel, and how far ahead it prefetches.
_CHUNK = 1024
_AHEAD = 8


@kernel
def _weights(t, kind):
    """The four weights of samples at offsets -1, 0, 1, 2 for local coordinate ``t``."""
    t2 = t * t
    t3 = t2 * t
    if kind == CATMULL_ROM:
        return (0.5 * (-t3 + 2.0 * t2 - t), 0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
                0.5 * (-3.0 * t3 + 4.0 * t2 + t), 0.5 * (t3 - t2))
    s = 1.0 - t
    return (s * s * s / 6.0, (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0,
            (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0, t3 / 6.0)


@kernel
def _taps(i, n):
    """Indices ``i - 1 .. i + 2`` clamped to ``[0, n - 1]``."""
    return (max(i - 1, 0), i, min(i + 1, n - 1), min(i + 2, n - 1))


@parallel_kernel
def _cubic_kernel(values, points, kind, origin, inv_spacing, fill):
    """Cubic interpolation of 1D or 2D ``values`` at ``points`` (n, d): ``(out (n,), nbad)``.

    1D ``values`` come as ``(n0, 1)``: axis 1 is then not read.
    """
    n, d = points.shape
    n0, n1 = values.shape
    out = np.empty(n)
    nbad = 0
    no_axis = np.empty(0)
    for p in prange(n):
        i, t = axis_cell(points[p, 0], UNIFORM, origin[0], inv_spacing[0], no_axis, n0)
        j, s = 0, 0.0
        if d > 1:
            j, s = axis_cell(points[p, 1], UNIFORM, origin[1], inv_spacing[1], no_axis, n1)
        if i < 0 or j < 0:
            if row_not_finite(points, p):
                nbad += 1
            out[p] = fill
            continue
        wi = _weights(t, kind)
        ii = _taps(i, n0)
        acc = 0.0
        if d == 1:
            for a in range(4):
                acc += wi[a] * values[ii[a], 0]
        else:
            wj = _weights(s, kind)
            jj = _taps(j, n1)
            for a in range(4):
                row = 0.0
                for b in range(4):
                    row += wj[b] * values[ii[a], jj[b]]
                acc += wi[a] * row
        out[p] = acc
    return out, nbad


@parallel_kernel
def _cubic_3d_kernel(values, points, kind, origin, inv_spacing, fill, out):
    """Cubic interpolation of 3D ``values`` at ``points`` (n, 3): ``(out (n,), nbad)``.

    ``out`` (n,) float64 comes from the caller (see ``_linear_kernels.trilinear_uniform_kernel``).

    Organised like ``_linear_kernels.trilinear_uniform_kernel``: chunks of ``_CHUNK``
    points in parallel; per chunk a first loop finds each point's cell and
    local coordinates (cell ``-1`` outside the grid), a second one reads the
    4 x 4 x 4 samples and prefetches the 16 rows of 4 samples of the point
    ``_AHEAD`` places later. Cells at least one cell away from the border use
    flat offsets from the ``(i - 1, j - 1, k - 1)`` corner; the others clamp
    every index. The k weights are applied last: four accumulators collect
    ``wi[a] * wj[b] * values[.., .., k - 1 + c]`` for ``c = 0..3`` (inside,
    the 16 products ``wi[a] * wj[b]`` are formed first and the 16 rows then
    read in one loop, which is faster than the nested one).
    """
    n = points.shape[0]
    n0, n1, n2 = values.shape
    flat = values.ravel()
    q = points.ravel()
    s0 = n1 * n2
    s1 = n2
    us0 = np.uint64(s0)
    us1 = np.uint64(s1)
    m0 = n0 - 1.0
    m1 = n1 - 1.0
    m2 = n2 - 1.0
    nchunks = (n + _CHUNK - 1) // _CHUNK
    bad_per_chunk = np.zeros(nchunks, np.int64)
    for c in prange(nchunks):
        start = c * _CHUNK
        m = min(start + _CHUNK, n) - start
        cell = np.empty((m, 3), np.int64)
        local = np.empty((m, 3))
        corner = np.empty(m, np.int64)
        rows = np.empty(16)
        for e in range(m):
            # written out, as in _linear_kernels.trilinear_uniform_kernel: through a
            # helper per axis this loop took 8.5 % more instructions (benchmarks.counted)
            p = 3 * (start + e)
            u = (q[p] - origin[0]) * inv_spacing[0]
            v = (q[p + 1] - origin[1]) * inv_spacing[1]
            w = (q[p + 2] - origin[2]) * inv_spacing[2]
            inside = ((u >= -TOLERANCE) & (u <= m0 + TOLERANCE) & (v >= -TOLERANCE)
                      & (v <= m1 + TOLERANCE) & (w >= -TOLERANCE) & (w <= m2 + TOLERANCE))
            u = min(max(u, 0.0), m0)
            v = min(max(v, 0.0), m1)
            w = min(max(w, 0.0), m2)
            i = min(int(u), n0 - 2)
            j = min(int(v), n1 - 2)
            k = min(int(w), n2 - 2)
            cell[e, 0] = i if inside else -1
            cell[e, 1] = j
            cell[e, 2] = k
            local[e, 0] = u - i
            local[e, 1] = v - j
            local[e, 2] = w - k
            interior = ((i >= 1) & (i + 2 < n0) & (j >= 1) & (j + 2 < n1) & (k >= 1)
                        & (k + 2 < n2))
            corner[e] = ((i - 1) * s0 + (j - 1) * s1 + k - 1) if interior else -1
        bad = 0
        for e in range(m):
            if e + _AHEAD < m:
                ahead = corner[e + _AHEAD]
                if ahead >= 0:
                    for a in range(4):
                        for b in range(4):
                            prefetch(flat, ahead + a * s0 + b * s1)
            i = cell[e, 0]
            if i < 0:
                row = 3 * (start + e)
                bad += not_finite(q[row]) | not_finite(q[row + 1]) | not_finite(q[row + 2])
                out[start + e] = fill
                continue
            wi = _weights(local[e, 0], kind)
            wj = _weights(local[e, 1], kind)
            wk = _weights(local[e, 2], kind)
            acc0 = 0.0
            acc1 = 0.0
            acc2 = 0.0
            acc3 = 0.0
            first = corner[e]
            if first >= 0:
                # the 16 row weights first, then one loop over the 16 rows of 4 samples
                for a in range(4):
                    for b in range(4):
                        rows[4 * a + b] = wi[a] * wj[b]
                # unsigned offsets: no negative-index wrap-around test on each read
                ufirst = np.uint64(first)
                for r in range(16):
                    ur = np.uint64(r)
                    off = ufirst + (ur >> OFF2) * us0 + (ur & OFF3) * us1
                    wab = rows[r]
                    acc0 += wab * flat[off]
                    acc1 += wab * flat[off + OFF1]
                    acc2 += wab * flat[off + OFF2]
                    acc3 += wab * flat[off + OFF3]
            else:
                ii = _taps(i, n0)
                jj = _taps(cell[e, 1], n1)
                kk = _taps(cell[e, 2], n2)
                for a in range(4):
                    for b in range(4):
                        off = ii[a] * s0 + jj[b] * s1
                        wab = wi[a] * wj[b]
                        acc0 += wab * flat[off + kk[0]]
                        acc1 += wab * flat[off + kk[1]]
                        acc2 += wab * flat[off + kk[2]]
                        acc3 += wab * flat[off + kk[3]]
            out[start + e] = wk[0] * acc0 + wk[1] * acc1 + wk[2] * acc2 + wk[3] * acc3
        bad_per_chunk[c] = bad
    return out, bad_per_chunk.sum()


@with_common_doc
def cubic(values, points, *, kind="catmull-rom", spacing=None, origin=None, grid=None,
          fill_value=np.nan):
    """Tensor-product cubic interpolation of 1D, 2D or 3D samples on a uniform grid.

    Parameters
    ----------
    values : (n0,) or (n0, n1) or (n0, n1, n2) array_like of float
        Samples indexed ``[i, j, k]`` at ``origin + index * spacing``, at
        least 2 along each axis.
    points : (n, d) array_like of float
        Query positions in physical coordinates (for 1D also ``(n,)``). Must
        be finite.
    kind : {"catmull-rom", "bspline"}, keyword-only
        ``"catmull-rom"`` interpolates the samples (C1);
        ``"bspline"`` is the uniform cubic B-spline with the samples as
        control points, no prefilter (C2, smooths the samples).
    %(common)s
        ``grid`` must be a ``UniformGrid``: the weights assume equal spacing.

    Returns
    -------
    (n,) float64
        Per axis, ``u = (x - origin) / spacing``, ``i = min(floor(u), n - 2)``,
        ``t = u - i``, and the weights ``w(t)`` of the samples
        ``i - 1, i, i + 1, i + 2`` (clamped to ``[0, n - 1]``), applied as a
        tensor product. ``fill_value`` outside ``[0, n - 1]`` (index units).

    Raises
    ------
    ValueError, TypeError
        Wrong shapes or dtypes, fewer than 2 samples along an axis, an unknown
        ``kind``, non-finite points, a ``RectilinearGrid``, ``grid`` together
        with ``spacing``/``origin``; the message names the parameter.

    Notes
    -----
    ``kind="bspline"`` equals
    ``scipy.ndimage.map_coordinates(values, u.T, order=3, prefilter=False,
    mode="nearest")`` on the whole domain (scipy's ``"nearest"`` border mode
    repeats the edge sample, as the clamped indices here do). Catmull-Rom
    reproduces quadratics only where no index is clamped, i.e. at least one
    cell away from the border; at the border both kinds still reproduce
    constants. A NaN sample propagates to every result whose 4^d stencil
    touches it.

    In 3D, a batch of at least 65,536 points in a volume larger than 2 MiB
    is first sorted by slab (a counting sort), so that consecutive points
    read the same few slabs of samples from the cache instead of 16 rows
    each from memory (faster for large batches of scattered points; see
    ``benchmarks/RESULTS.md``), at the price of temporary memory (a copy of
    the points and the permutation, 40 bytes a point, sorted 8M points at
    a time, so at most about 340 MB). The results are the same, bit for
    bit.

    References
    ----------
    .. [1] E. Catmull and R. Rom, "A class of local interpolating splines",
       Computer Aided Geometric Design, Academic Press, 1974, pp. 317-326.
       :doi:`10.1016/B978-0-12-079050-0.50020-5`
    .. [2] D. P. Mitchell and A. N. Netravali, "Reconstruction filters in
       computer graphics", SIGGRAPH '88, pp. 221-228, 1988.
       :doi:`10.1145/54852.378514`

    See Also
    --------
    trilinear, nearest

    Examples
    --------
    >>> cubic([0.0, 1.0, 4.0, 9.0, 16.0], [1.5, 2.5])
    array([2.25, 6.25])
    """
    code = KINDS.index(as_choice(kind, KINDS, name="kind"))
    geom, pts, fill = prepare(values, points, (1, 2, 3), spacing, origin, grid,
                                    fill_value, allow_rectilinear=False, func="cubic")
    vals = geom.values
    if vals.ndim == 3:
        # points sorted by slab when that saves cache misses (see _slabs)
        def run(visit):
            return _cubic_3d_kernel(vals, visit, code, geom.origin, geom.inv_spacing, fill,
                                    np.empty(visit.shape[0]))

        return finish(in_slab_order(run, vals, pts, geom.origin, geom.inv_spacing, halo=3),
                      pts)
    image = vals.reshape(vals.shape[0], -1)   # 1D as (n0, 1)
    return finish(_cubic_kernel(image, pts, code, geom.origin, geom.inv_spacing, fill), pts)
