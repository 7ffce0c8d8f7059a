"""Gradients of sampled fields: finite differences on the grid, interpolated between.

At grid points, along each axis: central differences inside,
``(f[i + 1] - f[i - 1]) / (2 h)``, and one-sided first-order differences on
the border, ``(f[1] - f[0]) / h`` and ``(f[n - 1] - f[n - 2]) / h``, in
physical units (divided by the spacing). This is ``numpy.gradient`` with
``edge_order=1``; on a rectilinear grid the interior formula is the
second-order one for unequal steps that ``numpy.gradient`` uses with
coordinate arrays. Between grid points the gradient field is interpolated
(bi/tri)linearly, component by component.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._geometry import resolve
from volvis_ref._jit import parallel_kernel, prange
from volvis_ref._stencil import NAN_PROPAGATE, derivative, derivative_rectilinear
from volvis_ref.interpolate._domain import UNIFORM, as_fill, as_query_points, finish
from volvis_ref.interpolate._linear_kernels import (
    bilinear_kernel,
    linear_kernel,
    trilinear_kernel,
    trilinear_uniform,
)

__all__ = ["gradient"]


@parallel_kernel
def _gradient_kernel(vol, d, kind, spacing, axes):
    """Finite-difference gradient of ``vol`` (n0, n1, n2) along its first ``d`` axes.

    A 1D or 2D field is passed with trailing axes of length 1. ``kind`` is
    ``UNIFORM`` (steps ``spacing``) or ``RECTILINEAR`` (coordinates
    ``axes[a]``). Returns ``(n0, n1, n2, d)`` float64.
    """
    axis0, axis1, axis2 = axes
    n0, n1, n2 = vol.shape
    out = np.empty((n0, n1, n2, d))
    for i0 in prange(n0):
        i = np.int64(i0)
        for j in range(n1):
            for k in range(n2):
                for a in range(d):
                    if kind == UNIFORM:
                        g = derivative(vol, i, j, k, a, spacing[a], NAN_PROPAGATE)
                    else:
                        coords = axis0 if a == 0 else (axis1 if a == 1 else axis2)
                        g = derivative_rectilinear(vol, i, j, k, a, coords)
                    out[i, j, k, a] = g
    return out


def gradient(values, *, spacing=None, origin=None, grid=None, points=None, fill_value=np.nan):
    """Gradient of a sampled 1D, 2D or 3D field, on the grid or at points.

    Parameters
    ----------
    values : (n0,) or (n0, n1) or (n0, n1, n2) array_like of float
        Samples indexed ``[i, j, k]``, at least 2 along each axis.
    spacing : float or (d,) float, optional, keyword-only
        Sample spacing per axis (physical units); ``None`` means 1.
    origin : float or (d,) float, optional, keyword-only
        Position of the first sample; ``None`` means 0. Only used with
        ``points``.
    grid : UniformGrid or RectilinearGrid, optional, keyword-only
        Instead of ``spacing``/``origin`` (not both); shape ``values.shape``.
    points : (n, d) array_like of float, optional, keyword-only
        Where to evaluate the gradient, physical coordinates. Must be finite.
    fill_value : float, optional, keyword-only
        Result for points outside the grid (all ``d`` components). Default NaN.

    Returns
    -------
    (*values.shape, d) float64 when ``points`` is None
        ``g[..., a]`` is the derivative along axis ``a`` at every grid point:
        central differences inside, one-sided first-order differences on the
        border. Equals ``np.stack(np.gradient(values, *spacing), axis=-1)``
        (``np.gradient(values, *grid.axes)`` on a rectilinear grid).
    (n, d) float64 when ``points`` is given
        That field interpolated linearly (1D), bilinearly (2D) or
        trilinearly (3D) at each point, component by component.

    Raises
    ------
    ValueError, TypeError
        Wrong shapes or dtypes, fewer than 2 samples along an axis,
        non-finite points, ``grid`` together with ``spacing``/``origin``; the
        message names the parameter.

    Notes
    -----
    Exact for linear fields (everywhere, border included). A NaN sample
    makes the differences that use it NaN: those of its neighbours along
    each axis (its own central differences do not read it, its one-sided
    border differences do). The interpolated gradient is
    continuous but is not the derivative of the trilinear interpolant (which
    jumps across cell faces).

    See Also
    --------
    trilinear, numpy.gradient

    Examples
    --------
    >>> gradient([0.0, 1.0, 4.0, 9.0], spacing=0.5)[:, 0]
    array([ 2.,  4.,  8., 10.])
    """
    geom = resolve(values, ndim=(1, 2, 3), name="values", spacing=spacing, origin=origin,
                   grid=grid, rectilinear=True, func="gradient")
    vals = geom.values
    d = vals.ndim
    pts = None if points is None else as_query_points(points, d)
    fill = as_fill(fill_value)
    vol = vals.reshape(vals.shape + (1,) * (3 - d))
    field = _gradient_kernel(vol, d, geom.kind, geom.spacing, geom.padded_axes())
    field = field.reshape(vals.shape + (d,))
    if pts is None:
        return field
    out = np.empty((pts.shape[0], d))
    for a in range(d):
        comp = np.ascontiguousarray(field[..., a])
        if d == 3 and geom.kind == UNIFORM:
            result = trilinear_uniform(comp, pts, geom.origin, geom.inv_spacing, fill)
        else:
            run = {1: linear_kernel, 2: bilinear_kernel, 3: trilinear_kernel}[d]
            result = run(comp, pts, geom.kernel_args(), fill)
        out[:, a] = finish(result, pts)
    return out
