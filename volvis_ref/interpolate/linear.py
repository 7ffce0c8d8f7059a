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

from volvis_ref.interpolate._domain import UNIFORM, finish, prepare, with_common_doc
from volvis_ref.interpolate._linear_kernels import (
    bilinear_kernel,
    linear_kernel,
    trilinear_kernel,
    trilinear_uniform,
)

__all__ = ["linear", "bilinear", "trilinear"]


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
    return finish(linear_kernel(geom.values, pts, geom.kernel_args(), fill), pts)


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
    return finish(bilinear_kernel(geom.values, pts, geom.kernel_args(), fill), pts)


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
    return finish(trilinear_kernel(geom.values, pts, geom.kernel_args(), fill), pts)
