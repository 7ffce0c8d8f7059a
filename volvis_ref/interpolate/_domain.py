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

from volvis_ref._validate import as_array, as_scalar, as_vector, describe

#: Points at most this many cell widths outside the first or last grid line
#: are snapped onto it (the same tolerance as ``volvis_ref.grids``), so a
#: point computed as ``origin + (n - 1) * spacing`` is inside despite rounding.
TOLERANCE = 1e-9

#: An empty float64 array handed to kernels in place of unused axis arrays.
NO_AXIS = np.empty(0, dtype=np.float64)

#: Geometry kinds passed to the kernels.
UNIFORM = 0
RECTILINEAR = 1


class Geometry:
    """Where the samples of ``values`` sit: uniform or rectilinear.

    Attributes
    ----------
    kind : int
        ``UNIFORM`` or ``RECTILINEAR``.
    origin, spacing, inv_spacing : (d,) float64
        Uniform geometry (``origin`` and ``spacing`` also filled for a
        rectilinear grid with the first coordinate and the mean step, for
        information only).
    axes : tuple of d (n_a,) float64
        Coordinates of the grid lines (rectilinear only; empty arrays for
        uniform geometry).
    """

    __slots__ = ("kind", "origin", "spacing", "inv_spacing", "axes")

    def __init__(self, kind, origin, spacing, axes):
        self.kind = kind
        self.origin = origin
        self.spacing = spacing
        self.inv_spacing = 1.0 / spacing
        self.axes = axes

    def padded_axes(self):
        """The axis arrays padded to three entries with ``NO_AXIS``."""
        axes = tuple(self.axes) if self.kind == RECTILINEAR else ()
        return axes + (NO_AXIS,) * (3 - len(axes))


def as_values(values, ndim, *, name="values", min_size=2):
    """A field of ``ndim`` dimensions (tuple for several), float32/float64, C order.

    The samples are not scanned for NaN or infinity: that would cost a pass
    over the whole volume for every call, however few the points. Non-finite
    samples simply propagate to the results whose stencils touch them.
    """
    return as_array(values, name=name, ndim=ndim, dtype=None, finite=False,
                    min_size=min_size)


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


def _grid_types():
    from volvis_ref.grids import RectilinearGrid, UniformGrid

    return UniformGrid, RectilinearGrid


def as_geometry(shape, spacing, origin, grid, *, allow_rectilinear=True, func="this function"):
    """Resolve ``spacing``/``origin`` or ``grid`` into a :class:`Geometry`.

    ``spacing`` and ``origin`` are ``None`` when the caller did not pass them
    (meaning 1 and 0). Passing ``grid`` together with either is an error.
    """
    d = len(shape)
    if grid is None:
        sp = np.ones(d) if spacing is None else as_vector(spacing, d, name="spacing",
                                                          positive=True)
        org = np.zeros(d) if origin is None else as_vector(origin, d, name="origin")
        return Geometry(UNIFORM, org, sp, ())
    given = [n for n, v in (("spacing", spacing), ("origin", origin)) if v is not None]
    if given:
        raise ValueError(f"pass either grid or {' and '.join(given)}, not both: grid "
                         f"already defines the sample positions (got grid and {', '.join(given)})")
    UniformGrid, RectilinearGrid = _grid_types()
    if isinstance(grid, UniformGrid):
        kind = UNIFORM
    elif isinstance(grid, RectilinearGrid):
        if not allow_rectilinear:
            raise ValueError(f"{func} needs equally spaced samples: grid must be a UniformGrid, "
                             f"got a RectilinearGrid")
        kind = RECTILINEAR
    else:
        raise TypeError(f"grid must be a volvis_ref.grids.UniformGrid or RectilinearGrid, "
                        f"got {describe(grid)}")
    if tuple(grid.shape) != tuple(shape):
        raise ValueError(f"grid has shape {tuple(grid.shape)} but values has shape "
                         f"{tuple(shape)}; they must match")
    if kind == UNIFORM:
        return Geometry(UNIFORM, np.array(grid.origin, dtype=np.float64),
                        np.array(grid.spacing, dtype=np.float64), ())
    axes = tuple(np.ascontiguousarray(a, dtype=np.float64) for a in grid.axes)
    org = np.array([a[0] for a in axes])
    sp = np.array([(a[-1] - a[0]) / (len(a) - 1) for a in axes])
    return Geometry(RECTILINEAR, org, sp, axes)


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
        ``None`` means 1.
    origin : float or (d,) float, optional, keyword-only
        Physical position of the first sample; ``None`` means 0.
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
            allow_rectilinear=True, func="this function"):
    """Validate the arguments of a grid interpolator: ``(values, points, Geometry, fill)``."""
    vals = as_values(values, ndim, min_size=min_size)
    pts = as_query_points(points, vals.ndim)
    geom = as_geometry(vals.shape, spacing, origin, grid, allow_rectilinear=allow_rectilinear,
                       func=func)
    return vals, pts, geom, as_fill(fill_value)


def finish(result, pts, name="points"):
    """Unpack a kernel's ``(out, nbad)``; raise if it saw non-finite coordinates."""
    out, nbad = result
    if nbad:
        raise_bad_points(pts, name)
    return out
