"""Validation shared by the interpolators: values, query points, grid geometry.

Every public interpolator turns its arguments into the same few things before
it calls a kernel:

* ``values``: a C-contiguous float32 or float64 array of the expected number of
  dimensions (float32 stays float32, integers and booleans become float64; the
  samples are not scanned, so NaN and infinity propagate);
* ``points``: an ``(n, d)`` C-contiguous float64 array. Its finiteness is
  checked inside the kernels, which count non-finite coordinates while they
  read them (one pass over the points instead of two); the wrapper then raises
  with :func:`raise_bad_points`, so a NaN coordinate is still a ``ValueError``;
* the geometry, either uniform (``origin`` and ``1 / spacing`` per axis) or
  rectilinear (one float64 coordinate array per axis).
"""

from __future__ import annotations

import numbers

import numpy as np

from volvis_ref import _geometry
from volvis_ref._validate import as_array, as_scalar, describe

#: The grid tolerance and the geometry kinds: one definition for the whole
#: library, in :mod:`volvis_ref._geometry`.
TOLERANCE = _geometry.TOLERANCE
UNIFORM = _geometry.UNIFORM
RECTILINEAR = _geometry.RECTILINEAR


def as_query_points(points, dim, *, name="points"):
    """``(n, dim)`` float64 C-contiguous points; finiteness is checked by the kernel.

    For ``dim == 1`` a flat ``(n,)`` array is accepted.
    """
    arr = as_array(points, name=name, ndim=(1, 2), dtype=np.float64, finite=False,
                   min_size=1)
    if arr.ndim == 1:
        if dim != 1:
            raise ValueError(f"{name} must have shape (n, {dim}), got {describe(arr)}")
        arr = arr.reshape(-1, 1)
    if arr.shape[1] != dim:
        raise ValueError(f"{name} must have shape (n, {dim}) to match {dim}D values, "
                         f"got {describe(arr)}")
    return arr


def raise_bad_points(points, name="points"):
    """Raise the ValueError for non-finite coordinates in ``points`` (n, d)."""
    bad = ~np.isfinite(points)
    row = int(np.argwhere(bad)[0][0])
    what = "NaN" if np.isnan(points[row]).any() else "infinite"
    raise ValueError(f"{name} contains {what} coordinates (first at row {row}); "
                     "query points must be finite")


def as_fill(fill_value):
    """``fill_value`` as a float (NaN allowed)."""
    return as_scalar(fill_value, name="fill_value", allow_nan=True)


def as_power(power):
    return as_scalar(power, name="power", positive=True)


def as_optional_k(k, m):
    """``k`` nearest samples: None (all) or an integer >= 1 (capped at ``m``)."""
    if k is None:
        return None
    if isinstance(k, (bool, np.bool_)) or not isinstance(k, numbers.Integral):
        raise TypeError(f"k must be None or a positive integer, got {describe(k)}")
    if k < 1:
        raise ValueError(f"k must be >= 1, got {int(k)}")
    return min(int(k), m)


COMMON_DOC = """
    spacing : float or (d,) float, optional, keyword-only
        Distance between neighbouring samples along each axis, positive;
        ``None`` means the Field's, or 1.
    origin : float or (d,) float, optional, keyword-only
        Physical position of the first sample; ``None`` means the Field's,
        or 0. With a Field, an explicit spacing or origin must agree with the
        field's (else ``ValueError`` naming both).
    grid : UniformGrid or RectilinearGrid, optional, keyword-only
        Where the samples sit, instead of ``spacing``/``origin`` (passing both
        is an error). Its ``shape`` must equal ``values.shape``.
    fill_value : float, optional, keyword-only
        Result for points outside the domain. Default NaN."""


def with_common_doc(fn):
    """Put the shared parameter descriptions in place of ``%(common)s`` in ``fn.__doc__``."""
    fn.__doc__ = fn.__doc__.replace("    %(common)s", COMMON_DOC.strip("\n"))
    return fn


def prepare(values, points, ndim, spacing, origin, grid, fill_value, *, min_size=2,
            allow_rectilinear=True, func="this function", fortran=False):
    """Validate the arguments of a grid interpolator: ``(Samples, points, fill)``.

    ``values`` may be a :class:`~volvis_ref.field.Field` (its geometry is
    used; an explicit one must agree with it). With ``fortran``, a
    Fortran-ordered array is passed on as its transposed view (see
    :mod:`volvis_ref._geometry`); the caller handles ``Samples.transposed``.
    """
    samples = _geometry.resolve(values, ndim=ndim, name="values", spacing=spacing,
                                origin=origin, grid=grid, min_size=min_size,
                                rectilinear=allow_rectilinear, func=func, fortran=fortran)
    pts = as_query_points(points, len(samples.shape))
    return samples, pts, as_fill(fill_value)


def finish(result, pts, name="points"):
    """Unpack a kernel's ``(out, nbad)``; raise if it saw non-finite coordinates."""
    out, nbad = result
    if nbad:
        raise_bad_points(pts, name)
    return out
