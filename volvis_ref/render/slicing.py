"""Slices of a volume: axis-aligned planes, oblique planes, multi-planar reformatting.

A slice is a 2D image sampled on a plane through the volume, together with
the plane's geometry (:class:`Slice`): pixel ``[r, c]`` of the image sits at
the physical point ``corner + r * row_step + c * col_step``.

* Axis-aligned slices (``axis`` and ``index``) are the grid's own samples,
  ``volume[index]`` along ``axis``: exact, no interpolation. Through a
  physical ``point`` that falls between two grid planes, the two planes are
  blended linearly (the trilinear interpolant on that plane).
* Oblique slices (``point`` and ``normal``) are resampled on a regular grid
  of pixels in the plane with :func:`volvis_ref.interpolate.trilinear`
  (``order="linear"``), ``nearest`` or ``cubic``; pixels outside the volume
  get ``fill_value``.
* :func:`mpr` gives the three axis-aligned slices through one point, the
  "multi-planar reformatting" view of medical viewers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from volvis_ref._geometry import TOLERANCE, resolve
from volvis_ref._validate import (
    as_choice,
    as_int,
    as_scalar,
    as_shape,
    as_vector,
)

__all__ = ["Slice", "slice_volume", "mpr"]


@dataclass(frozen=True)
class Slice:
    """A 2D image sampled on a plane in a volume, with the plane's geometry.

    Attributes
    ----------
    image : (h, w) float64 ndarray
        The samples; NaN (or the ``fill_value`` asked for) outside the volume.
    corner : (3,) float64
        Physical position of pixel ``[0, 0]``.
    row_step : (3,) float64
        Physical displacement from pixel ``[r, c]`` to ``[r + 1, c]``.
    col_step : (3,) float64
        Physical displacement from pixel ``[r, c]`` to ``[r, c + 1]``.
    normal : (3,) float64
        Unit normal of the plane.
    axis : int or None
        The grid axis the plane is perpendicular to, for axis-aligned slices.
    index : float or None
        Its position along ``axis`` in index units (an integer for a grid plane).
    """

    image: np.ndarray
    corner: np.ndarray
    row_step: np.ndarray
    col_step: np.ndarray
    normal: np.ndarray
    axis: int | None = None
    index: float | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return self.image.shape

    @property
    def corners(self) -> np.ndarray:
        """(4, 3) float64: pixels ``[0, 0]``, ``[h-1, 0]``, ``[h-1, w-1]``, ``[0, w-1]``."""
        h, w = self.image.shape
        r = (h - 1) * self.row_step
        c = (w - 1) * self.col_step
        return np.array([self.corner, self.corner + r, self.corner + r + c, self.corner + c])

    @property
    def center(self) -> np.ndarray:
        """(3,) float64: the centre of the image on the plane."""
        h, w = self.image.shape
        return self.corner + 0.5 * (h - 1) * self.row_step + 0.5 * (w - 1) * self.col_step

    def points(self) -> np.ndarray:
        """(h, w, 3) float64: the physical position of every pixel."""
        h, w = self.image.shape
        r = np.arange(h, dtype=np.float64)[:, None, None]
        c = np.arange(w, dtype=np.float64)[None, :, None]
        return self.corner + r * self.row_step + c * self.col_step

    def extent(self) -> tuple[float, float, float, float]:
        """``(left, right, bottom, top)`` in plane units for ``matplotlib.imshow``.

        Columns run along ``col_step`` from 0, rows along ``row_step`` from 0
        (top of the picture, ``origin="upper"``), half a pixel beyond the
        first and last pixel centres.
        """
        h, w = self.image.shape
        du = float(np.linalg.norm(self.col_step)) or 1.0
        dv = float(np.linalg.norm(self.row_step)) or 1.0
        return (-0.5 * du, (w - 0.5) * du, (h - 0.5) * dv, -0.5 * dv)


def _samples(volume, spacing, origin, grid, func):
    """``(values, spacing, origin)``: see :func:`volvis_ref._geometry.resolve`."""
    samples = resolve(volume, ndim=3, name="volume", spacing=spacing, origin=origin, grid=grid,
                      finite=True, allow_nan=True, func=func)
    return samples.values, samples.spacing, samples.origin


def _unit(v, name):
    n = float(np.linalg.norm(v))
    if n == 0.0:
        raise ValueError(f"{name} must be a non-zero vector, got {v.tolist()}")
    return v / n


def _axis_geometry(axis, position, spacing, origin):
    """corner, row_step, col_step, normal of the plane ``index = position`` along ``axis``."""
    a, b = [c for c in range(3) if c != axis]
    corner = origin.copy()
    corner[axis] = origin[axis] + position * spacing[axis]
    row, col, normal = np.zeros(3), np.zeros(3), np.zeros(3)
    row[a] = spacing[a]
    col[b] = spacing[b]
    normal[axis] = 1.0
    return corner, row, col, normal


def _axis_slice(vol, axis, position, spacing, origin, name):
    """The plane ``index = position`` (index units) perpendicular to ``axis``."""
    n = vol.shape[axis]
    if not (-TOLERANCE <= position <= n - 1 + TOLERANCE):
        raise ValueError(f"{name} is outside the volume: index {position:g} along axis {axis} "
                         f"(valid 0 to {n - 1})")
    position = min(max(position, 0.0), n - 1.0)
    i = min(int(np.floor(position)), n - 2)
    t = position - i
    a = np.take(vol, i, axis=axis).astype(np.float64)
    b = np.take(vol, i + 1, axis=axis).astype(np.float64)
    if t == 0.0:
        image = a
    elif t == 1.0:
        image = b
    else:
        image = (1.0 - t) * a + t * b
    geometry = _axis_geometry(axis, position, spacing, origin)
    return Slice(np.ascontiguousarray(image), *geometry, axis, float(position))


def slice_volume(volume, *, spacing=None, origin=None, axis=None, index=None, point=None,
                 normal=None, up=None, size=None, resolution=None, order="linear",
                 fill_value=np.nan, grid=None) -> Slice:
    """A planar slice of a volume, axis-aligned or oblique.

    Parameters
    ----------
    volume : (n0, n1, n2) array_like of float, or Field
        Samples indexed ``[i, j, k]`` at ``origin + (i, j, k) * spacing``.
    spacing, origin : float or (3,) float, optional, keyword-only
        Grid geometry (defaults: the Field's, or 1 and 0; with a Field, an
        explicit value must agree with the field's).
    axis : {0, 1, 2}, optional, keyword-only
        An axis-aligned slice perpendicular to this axis. The image is
        ``volume`` with that axis removed: ``image[a, b]`` with ``a``, ``b``
        the remaining axes in increasing order.
    index : int, optional, keyword-only
        With ``axis``: the grid plane; the image is exactly
        ``volume[index]`` along ``axis`` (as float64). Default the middle
        plane ``n // 2``, unless ``point`` is given.
    point : (3,) float, optional, keyword-only
        With ``axis``: the plane through this physical point (its other
        coordinates are ignored); between two grid planes the two are blended
        linearly. With ``normal``: a point on the plane, which is also the
        centre of the image (default the centre of the volume).
    normal : (3,) float, optional, keyword-only
        An oblique plane with this normal (any length but 0), in the axis
        order of the volume.
    up : (3,) float, optional, keyword-only
        With ``normal``: the direction that points to the top of the image
        (its component along ``normal`` is removed). Default: the grid axis
        least aligned with ``normal`` (the first one on ties). Columns run
        along ``right = up x normal``, so the image is the plane seen from
        the side ``normal`` points to.
    size : float or (2,) float, optional, keyword-only
        With ``normal``: physical (height, width) of the image, between the
        centres of its first and last pixels. Default: for both, the length of
        the volume's diagonal (the whole cross-section always fits).
    resolution : int or (2,) int, optional, keyword-only
        With ``normal``: (h, w) pixels, each >= 2. Default: ``size`` divided
        by the smallest grid spacing, plus one (about one pixel per voxel).
    order : {"linear", "nearest", "cubic"}, keyword-only
        With ``normal``: the interpolation (:mod:`volvis_ref.interpolate`).
    fill_value : float, keyword-only
        With ``normal``: the value of pixels outside the volume (default NaN).
    grid : volvis_ref.grids.UniformGrid, optional, keyword-only
        Where the samples sit, instead of ``spacing``/``origin``.

    Returns
    -------
    Slice
        ``image`` (h, w) float64 and the plane's geometry (``corner``,
        ``row_step``, ``col_step``, ``normal``, ``corners``, ``points()``).
        For an oblique slice, pixel ``[r, c]`` is at ``point + (c - (w-1)/2)
        du right + ((h-1)/2 - r) dv up`` with ``du = width / (w - 1)``,
        ``dv = height / (h - 1)``.

    Raises
    ------
    ValueError, TypeError
        Bad shapes or values, neither or both of ``axis`` and ``normal``,
        ``index``/``point`` outside the volume, options that do not belong to
        the kind of slice asked for; the message names the parameter.

    Notes
    -----
    The volume is never modified. NaN samples propagate to the pixels whose
    interpolation stencil reads them (even with weight 0, for oblique slices).

    Examples
    --------
    >>> v = np.arange(24.0).reshape(2, 3, 4)
    >>> s = slice_volume(v, axis=1, index=2)
    >>> np.array_equal(s.image, v[:, 2, :])
    True
    """
    vol, spacing, origin = _samples(volume, spacing, origin, grid, "slice_volume")
    if (axis is None) == (normal is None):
        raise ValueError("give exactly one of axis (an axis-aligned slice) and normal "
                         "(an oblique slice)")
    if axis is not None:
        axis = as_int(axis, name="axis", low=0, high=2)
        for name, value in (("up", up), ("size", size), ("resolution", resolution)):
            if value is not None:
                raise ValueError(f"{name} is only used for oblique slices (with normal)")
        if index is not None and point is not None:
            raise ValueError("give index or point for an axis-aligned slice, not both")
        if point is not None:
            p = as_vector(point, 3, name="point")
            position = (p[axis] - origin[axis]) / spacing[axis]
            return _axis_slice(vol, axis, float(position), spacing, origin, "point")
        n = vol.shape[axis]
        index = n // 2 if index is None else as_int(index, name="index", low=-n, high=n - 1)
        index = index % n
        image = np.ascontiguousarray(np.take(vol, index, axis=axis), dtype=np.float64)
        geometry = _axis_geometry(axis, float(index), spacing, origin)
        return Slice(image, *geometry, axis, float(index))

    if index is not None:
        raise ValueError("index is only used for axis-aligned slices (with axis)")
    n_vec = _unit(as_vector(normal, 3, name="normal"), "normal")
    shape = np.asarray(vol.shape, dtype=np.float64)
    extent = (shape - 1) * spacing
    center = origin + 0.5 * extent if point is None else as_vector(point, 3, name="point")
    if up is None:
        up = np.zeros(3)
        up[int(np.argmin(np.abs(n_vec)))] = 1.0
    else:
        up = as_vector(up, 3, name="up")
    up = up - np.dot(up, n_vec) * n_vec
    if np.linalg.norm(up) < 1e-12 * max(1.0, float(np.linalg.norm(up))):
        raise ValueError("up must not be parallel to normal")
    up = _unit(up, "up")
    right = np.cross(up, n_vec)
    if size is None:
        diag = float(np.linalg.norm(extent))
        height = width = diag
    else:
        hw = as_vector(size, 2, name="size", positive=True)
        height, width = float(hw[0]), float(hw[1])
    if resolution is None:
        h = max(2, int(np.ceil(height / spacing.min() - 1e-9)) + 1)
        w = max(2, int(np.ceil(width / spacing.min() - 1e-9)) + 1)
    else:
        hw = as_shape(resolution, name="resolution", ndim=(1, 2), min_size=2)
        h, w = hw if len(hw) == 2 else hw * 2
    order = as_choice(order, ("linear", "nearest", "cubic"), name="order")
    fill = as_scalar(fill_value, name="fill_value", allow_nan=True)
    dv = height / (h - 1)
    du = width / (w - 1)
    row_step = -dv * up
    col_step = du * right
    corner = center + 0.5 * height * up - 0.5 * width * right
    rr = np.arange(h, dtype=np.float64)[:, None, None]
    cc = np.arange(w, dtype=np.float64)[None, :, None]
    pts = (corner + rr * row_step + cc * col_step).reshape(-1, 3)
    from volvis_ref import interpolate

    sampler = {"linear": interpolate.trilinear, "nearest": interpolate.nearest,
               "cubic": interpolate.cubic}[order]
    image = sampler(vol, pts, spacing=spacing, origin=origin, fill_value=fill).reshape(h, w)
    return Slice(np.ascontiguousarray(image, dtype=np.float64), corner, row_step, col_step,
                 n_vec, None, None)


def mpr(volume, point=None, *, spacing=None, origin=None, grid=None) -> tuple[Slice, Slice, Slice]:
    """Multi-planar reformatting: the three axis-aligned slices through a point.

    Parameters
    ----------
    volume : (n0, n1, n2) array_like of float, or Field
    point : (3,) float, optional
        Physical point the three planes pass through; default the centre of
        the volume.
    spacing, origin : float or (3,) float, optional, keyword-only
        As :func:`slice_volume`.
    grid : volvis_ref.grids.UniformGrid, optional, keyword-only

    Returns
    -------
    (Slice, Slice, Slice)
        Perpendicular to axes 0, 1 and 2, as :func:`slice_volume` with
        ``axis=a, point=point`` (exact grid samples when the point lies on
        grid planes, linear blends of the two nearest planes otherwise).
    """
    vol, spacing, origin = _samples(volume, spacing, origin, grid, "mpr")
    if point is None:
        p = origin + 0.5 * (np.asarray(vol.shape) - 1) * spacing
    else:
        p = as_vector(point, 3, name="point")
    return tuple(slice_volume(vol, spacing=spacing, origin=origin, axis=a, point=p)
                 for a in range(3))
