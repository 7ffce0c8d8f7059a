"""Nearest-neighbour interpolation on grids (the voxel model seen from the samples).

Each point takes the value of the closest sample: a piecewise constant,
discontinuous reconstruction, halfway between samples it jumps. Along an axis
with fractional index ``u`` the chosen sample is ``floor(u + 0.5)``, so a point
exactly halfway goes to the higher index.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import parallel_kernel, prange
from volvis_ref.interpolate._axis import axis_nearest, row_not_finite
from volvis_ref.interpolate._domain import finish, prepare, with_common_doc

__all__ = ["nearest"]


@parallel_kernel
def _nearest_kernel(values, points, geom, fill):
    """Nearest sample of 3D ``values`` at ``points`` (n, d), ``d <= 3``: ``(out (n,), nbad)``.

    A 1D or 2D field comes with trailing axes of length 1 (the missing
    coordinates then never leave index 0). ``geom`` is ``(kind, origin,
    inv_spacing, axes)`` (``Geometry.kernel_args``).
    """
    kind, origin, inv_spacing, axes = geom
    n = points.shape[0]
    d = points.shape[1]
    n0, n1, n2 = values.shape
    out = np.empty(n)
    nbad = 0
    for p in prange(n):
        i = axis_nearest(points[p, 0], kind, origin[0], inv_spacing[0], axes[0], n0)
        j = 0
        k = 0
        if d > 1:
            j = axis_nearest(points[p, 1], kind, origin[1], inv_spacing[1], axes[1], n1)
        if d > 2:
            k = axis_nearest(points[p, 2], kind, origin[2], inv_spacing[2], axes[2], n2)
        if i < 0 or j < 0 or k < 0:
            if row_not_finite(points, p):
                nbad += 1
            out[p] = fill
            continue
        out[p] = values[i, j, k]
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
    geom, pts, fill = prepare(values, points, (1, 2, 3), spacing, origin, grid, fill_value,
                              min_size=1)
    vals = geom.values
    vol = vals.reshape(vals.shape + (1,) * (3 - vals.ndim))
    return finish(_nearest_kernel(vol, pts, geom.kernel_args(), fill), pts)
