"""Nearest-neighbour interpolation on grids (the voxel model seen from the samples).

Each point takes the value of the closest sample: a piecewise constant,
discontinuous reconstruction, halfway between samples it jumps. Along an axis
with fractional index ``u`` the chosen sample is ``floor(u + 0.5)``, so a point
exactly halfway goes to the higher index.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import parallel_kernel, prange
from volvis_ref.interpolate._axis import axis_nearest, not_finite
from volvis_ref.interpolate._domain import finish, prepare, with_common_doc

__all__ = ["nearest"]


@parallel_kernel
def _nearest_1d_kernel(values, points, kind, origin, inv_spacing, axis0, fill):
    """Nearest sample of 1D ``values`` at ``points`` (n, 1): ``(out (n,), nbad)``."""
    n = points.shape[0]
    out = np.empty(n)
    nbad = 0
    for p in prange(n):
        x0 = points[p, 0]
        if not_finite(x0):
            nbad += 1
            out[p] = fill
            continue
        i = axis_nearest(x0, kind, origin[0], inv_spacing[0], axis0, values.shape[0])
        out[p] = fill if i < 0 else values[i]
    return out, nbad


@parallel_kernel
def _nearest_2d_kernel(values, points, kind, origin, inv_spacing, axis0, axis1, fill):
    """Nearest sample of 2D ``values`` at ``points`` (n, 2): ``(out (n,), nbad)``."""
    n = points.shape[0]
    out = np.empty(n)
    nbad = 0
    for p in prange(n):
        x0 = points[p, 0]
        x1 = points[p, 1]
        if not_finite(x0) or not_finite(x1):
            nbad += 1
            out[p] = fill
            continue
        i = axis_nearest(x0, kind, origin[0], inv_spacing[0], axis0, values.shape[0])
        j = axis_nearest(x1, kind, origin[1], inv_spacing[1], axis1, values.shape[1])
        out[p] = fill if (i < 0 or j < 0) else values[i, j]
    return out, nbad


@parallel_kernel
def _nearest_3d_kernel(values, points, kind, origin, inv_spacing, axis0, axis1, axis2, fill):
    """Nearest sample of 3D ``values`` at ``points`` (n, 3): ``(out (n,), nbad)``."""
    n = points.shape[0]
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
        i = axis_nearest(x0, kind, origin[0], inv_spacing[0], axis0, values.shape[0])
        j = axis_nearest(x1, kind, origin[1], inv_spacing[1], axis1, values.shape[1])
        k = axis_nearest(x2, kind, origin[2], inv_spacing[2], axis2, values.shape[2])
        out[p] = fill if (i < 0 or j < 0 or k < 0) else values[i, j, k]
    return out, nbad


@with_common_doc
def nearest(values, points, *, spacing=None, origin=None, grid=None, fill_value=np.nan):
    """Nearest-neighbour interpolation of 1D, 2D or 3D samples.

    Parameters
    ----------
    values : (n0,) or (n0, n1) or (n0, n1, n2) array_like of float
        Samples indexed ``[i, j, k]`` at ``origin + index * spacing``. On a
        uniform grid one sample per axis is enough; a rectilinear grid has at
        least 2.
    points : (n, d) array_like of float
        Query positions in physical coordinates, same axis order (for 1D also
        ``(n,)``). Must be finite.
    %(common)s

    Returns
    -------
    (n,) float64
        ``values[floor(u + 0.5)]`` with ``u = (x - origin) / spacing`` per
        axis (ties, exactly halfway, round up); on a rectilinear grid the
        nearer grid line per axis, ties again going up. ``fill_value`` outside
        ``[0, n - 1]`` in index units (the domain is the same as for
        :func:`trilinear`: half a cell beyond the last sample is outside).

    Raises
    ------
    ValueError, TypeError
        Wrong shapes or dtypes, non-finite points, ``grid`` together with
        ``spacing``/``origin``; the message names the parameter.

    Notes
    -----
    Every result is one of the samples (or ``fill_value``), so a NaN sample
    shows up only where it is the nearest one.

    See Also
    --------
    linear, bilinear, trilinear

    Examples
    --------
    >>> nearest([0.0, 10.0, 20.0], [0.49, 0.5, 2.0, 2.2])
    array([ 0., 10., 20., nan])
    """
    geom, pts, fill = prepare(values, points, (1, 2, 3), spacing, origin, grid,
                                    fill_value, min_size=1)
    vals = geom.values
    a0, a1, a2 = geom.padded_axes()
    args = (geom.kind, geom.origin, geom.inv_spacing)
    if vals.ndim == 1:
        result = _nearest_1d_kernel(vals, pts, *args, a0, fill)
    elif vals.ndim == 2:
        result = _nearest_2d_kernel(vals, pts, *args, a0, a1, fill)
    else:
        result = _nearest_3d_kernel(vals, pts, *args, a0, a1, a2, fill)
    return finish(result, pts)
