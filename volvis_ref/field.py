"""A scalar field sampled on a uniform grid of one, two or three dimensions.

:class:`Field` is what :mod:`volvis_ref.datasets` returns and what
:func:`volvis_ref.io.load_volume` reads: an array of samples together with the
geometry that places each sample in space. The sample ``values[i, j, k]`` sits
at the physical point ``origin + (i, j, k) * spacing``, in the same axis order;
nothing is flipped to x/y/z.

Ownership
---------
A ``Field`` never aliases the caller's array: the constructor copies
``values`` (and ``labels``) and marks its copies read-only, so a field cannot
change behind the back of anything that holds it, and writing into the array
you passed in does not change the field. To change the samples, build a new
field with :meth:`Field.replace` (or copy ``field.values`` first). The
``spacing``, ``origin`` and ``bounds`` arrays are read-only too.
"""

from __future__ import annotations

from operator import attrgetter

import numpy as np

from volvis_ref._validate import as_array, as_scalar, as_vector, describe, read_only

__all__ = ["Field"]

_UNSET = object()

#: Field-data array of a VTK image that records the dimension of a padded 1D/2D field.
NDIM_KEY = "volvis_ndim"


class Field:
    """A scalar field sampled at the points of a uniform grid.

    Parameters
    ----------
    values : (n0,) or (n0, n1) or (n0, n1, n2) array_like of float
        The samples, indexed ``[i, j, k]``. float32 and float64 keep their
        precision; integers and booleans become float64. NaN is allowed (it
        marks missing samples); infinity is rejected. The array is copied.
    spacing : float or (ndim,) array_like of float, optional
        Distance between neighbouring samples along each axis, positive.
        Default 1 along every axis.
    origin : float or (ndim,) array_like of float, optional
        Physical position of ``values[0, 0, 0]``. Default 0.
    name : str, optional
        A label used in titles and file names.
    function : callable, optional
        The analytic function the samples were taken from, ``f(points (n, ndim)
        float64) -> (n,) float64``, when one exists.
    level : float, optional
        A natural isovalue of the field (the surface of the object), when one
        exists. Grid points with ``value >= level`` are inside.
    labels : array_like of int, optional
        Integer material labels, one per sample (same shape as ``values``),
        e.g. for the CT phantom. Copied and kept in their integer dtype.

    Attributes
    ----------
    values : ndarray, read-only
    spacing, origin : (ndim,) float64 ndarray, read-only
    shape : tuple of int
    ndim : int
    dtype : numpy.dtype
    name : str
    function : callable or None
    level : float or None
    labels : ndarray of int or None, read-only
    bounds : (ndim, 2) float64 ndarray
        ``bounds[a] = (origin[a], origin[a] + (shape[a] - 1) * spacing[a])``:
        the first and last grid coordinate along axis ``a``.

    Examples
    --------
    >>> f = Field(np.zeros((4, 5)), spacing=(0.5, 2.0), origin=(1.0, 0.0))
    >>> f.points()[-1]
    array([2.5, 8. ])
    """

    __slots__ = ("_values", "_spacing", "_origin", "_name", "_function", "_level",
                 "_labels", "_grid")

    def __init__(self, values, *, spacing=None, origin=None, name: str = "",
                 function=None, level=None, labels=None):
        arr = as_array(values, name="values", ndim=(1, 2, 3), dtype=None, finite=True,
                       allow_nan=True, min_size=1, copy=True)
        self._init(arr, spacing=spacing, origin=origin, name=name, function=function,
                   level=level, labels=labels)

    @classmethod
    def _wrap(cls, values: np.ndarray, **kwargs) -> Field:
        """Build a field around ``values`` without copying it.

        For arrays the library has just created and owns; ``values`` must be
        a C-contiguous float32 or float64 array with 1 to 3 dimensions.
        """
        self = cls.__new__(cls)
        self._init(values, **kwargs)
        return self

    def _init(self, arr, *, spacing=None, origin=None, name="", function=None, level=None,
              labels=None):
        nd = arr.ndim
        self._values = read_only(arr)
        self._spacing = read_only(
            np.ones(nd) if spacing is None
            else as_vector(spacing, nd, name="spacing", positive=True))
        self._origin = read_only(
            np.zeros(nd) if origin is None else as_vector(origin, nd, name="origin"))
        if not isinstance(name, str):
            raise TypeError(f"name must be a str, got {describe(name)}")
        self._name = name
        if function is not None and not callable(function):
            raise TypeError(f"function must be callable or None, got {describe(function)}")
        self._function = function
        self._level = None if level is None else as_scalar(level, name="level")
        self._labels = None if labels is None else self._check_labels(labels, arr.shape)
        self._grid = None

    @staticmethod
    def _check_labels(labels, shape) -> np.ndarray:
        if isinstance(labels, (str, bytes)):
            raise TypeError(f"labels must be an integer array, got {describe(labels)}")
        lab = np.asarray(labels)
        if lab.dtype.kind not in "iu":
            raise TypeError(f"labels must have an integer dtype, got {describe(lab)}")
        if lab.shape != shape:
            raise ValueError(f"labels must have the shape of values {shape}, got {describe(lab)}")
        return read_only(np.array(lab, order="C", copy=True))

    # ------------------------------------------------------------------ data
    values = property(attrgetter("_values"), doc="The samples, read-only, indexed ``[i, j, k]``.")

    spacing = property(attrgetter("_spacing"),
                       doc="(ndim,) float64: the distance between samples along each axis.")

    origin = property(attrgetter("_origin"),
                      doc="(ndim,) float64: the physical position of the first sample.")

    @property
    def shape(self) -> tuple[int, ...]:
        return self._values.shape

    @property
    def ndim(self) -> int:
        return self._values.ndim

    @property
    def dtype(self) -> np.dtype:
        return self._values.dtype

    @property
    def size(self) -> int:
        return self._values.size

    @property
    def name(self) -> str:
        return self._name

    function = property(attrgetter("_function"),
                        doc="The analytic function ``f(points (n, ndim)) -> (n,)``, or None.")

    level = property(attrgetter("_level"),
                     doc="A natural isovalue (inside is ``value >= level``), or None.")

    labels = property(attrgetter("_labels"),
                      doc="Integer material labels of the same shape as ``values``, or None.")

    @property
    def bounds(self) -> np.ndarray:
        """(ndim, 2) float64: first and last grid coordinate along each axis."""
        last = self._origin + (np.asarray(self.shape) - 1) * self._spacing
        return read_only(np.stack([self._origin, last], axis=1))

    # ------------------------------------------------------------- geometry
    def points(self) -> np.ndarray:
        """All grid points, ``(prod(shape), ndim)`` float64, in C order.

        Row ``r`` is the point of the sample ``values.flat[r]`` (the last index
        varies fastest): ``origin + index * spacing``. A 256^3 field gives
        about 400 MB of points; use :attr:`grid` or per-axis coordinates for
        large volumes.
        """
        axes = [self._origin[a] + np.arange(n) * self._spacing[a]
                for a, n in enumerate(self.shape)]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1)

    @property
    def grid(self):
        """The :class:`volvis_ref.grids.UniformGrid` of this field (built on first use)."""
        if self._grid is None:
            from volvis_ref.grids import UniformGrid

            self._grid = UniformGrid(self.shape, spacing=tuple(self._spacing),
                                     origin=tuple(self._origin))
        return self._grid

    # -------------------------------------------------------------- pyvista
    def to_pyvista(self):
        """The field as a ``pyvista.ImageData`` with the same geometry.

        Our axis ``i`` is VTK's x, ``j`` is y and ``k`` is z, with no flip:
        the sample ``values[i, j, k]`` is the VTK point at ``origin + (i, j,
        k) * spacing``. VTK orders points with x fastest, so the samples are
        flattened in Fortran order. A 1D or 2D field is padded with axes of
        one point (spacing 1, origin 0), and its dimension is kept in the
        field-data array ``"volvis_ndim"`` (as the ``.vti`` files of
        :mod:`volvis_ref.io` do) so that :meth:`from_pyvista` gives it back.

        Returns
        -------
        pyvista.ImageData
            ``dimensions`` the field's shape (padded to 3), its ``spacing``
            and ``origin``, identity direction matrix, and one point-data
            array of the samples (a copy, in the field's dtype), named after
            the field or ``"values"`` for an unnamed one and set as the
            active scalars. ``labels``, ``level`` and ``function`` are not
            carried.

        See Also
        --------
        from_pyvista, volvis_ref.io.save_volume
        """
        import pyvista as pv

        pad = 3 - self.ndim
        dims = self.shape + (1,) * pad
        values = self._values
        if values.dtype.byteorder not in "=|":
            values = values.astype(values.dtype.newbyteorder("="))
        image = pv.ImageData(dimensions=dims,
                             spacing=tuple(self._spacing.tolist()) + (1.0,) * pad,
                             origin=tuple(self._origin.tolist()) + (0.0,) * pad)
        key = self._name or "values"
        image.point_data[key] = values.reshape(dims).flatten(order="F")
        image.point_data.active_scalars_name = key
        image.field_data[NDIM_KEY] = np.array([self.ndim], dtype=np.int64)
        return image

    @classmethod
    def from_pyvista(cls, dataset, *, scalars: str | None = None) -> Field:
        """A field from a ``pyvista.ImageData`` or a uniform ``RectilinearGrid``.

        The inverse of :meth:`to_pyvista`: the VTK point ``(x, y, z)`` index
        ``(i, j, k)`` (x fastest in VTK's point order) becomes
        ``values[i, j, k]``, and ``spacing`` and ``origin`` are the grid's.

        Parameters
        ----------
        dataset : pyvista.ImageData or pyvista.RectilinearGrid
            A plain VTK ``vtkImageData``/``vtkRectilinearGrid`` is wrapped.
            An image must have the identity direction matrix (no rotation)
            and positive spacing; its extent may start anywhere (the Field's
            origin is the position of its first point); a rectilinear grid must have increasing,
            uniformly spaced coordinates along each axis (to ``1e-6`` of the
            spacing, plus the rounding error of the coordinates' dtype).
        scalars : str, optional
            The name of the point-data array to take. Default: the active
            scalars, or the only point-data array if there is exactly one.
            The array must hold one component per point.

        Returns
        -------
        Field
            Three-dimensional, unless the dataset carries the field-data
            array ``"volvis_ndim"`` written by :meth:`to_pyvista` (then the
            padded axes are dropped again). float32 and float64 samples keep
            their dtype, integers become float64. Named after the array,
            except that ``"values"`` gives an unnamed field. The samples are
            copied.

        Raises
        ------
        TypeError
            ``dataset`` is neither an image nor a rectilinear grid, or
            ``scalars`` is not a string.
        ValueError
            A rotated image (direction matrix not the identity), non-uniform
            or decreasing coordinates, no suitable point-data array, an
            array with several components per point, or infinite samples.
        """
        import pyvista as pv
        from vtkmodules.vtkCommonDataModel import vtkImageData, vtkRectilinearGrid

        if isinstance(dataset, (vtkImageData, vtkRectilinearGrid)) and not isinstance(
                dataset, pv.DataSet):
            dataset = pv.wrap(dataset)
        if isinstance(dataset, pv.ImageData):
            # VTK < 9.2 images have no direction matrix: they are never rotated
            direction = np.asarray(getattr(dataset, "direction_matrix", np.eye(3)),
                                   dtype=np.float64)
            if not np.allclose(direction, np.eye(3), rtol=0.0, atol=1e-12):
                raise ValueError("dataset must have the identity direction matrix (a Field "
                                 f"is not rotated), got {direction.tolist()}")
            dims = tuple(int(d) for d in dataset.dimensions)
            spacing = np.array(dataset.spacing, dtype=np.float64)
            # the first point sits at origin + extent_min * spacing
            first_index = np.array(dataset.extent[::2], dtype=np.float64)
            origin = np.array(dataset.origin, dtype=np.float64) + first_index * spacing
            if np.any(spacing <= 0):
                raise ValueError(f"dataset must have positive spacing, got {spacing.tolist()}")
        elif isinstance(dataset, pv.RectilinearGrid):
            axes = [np.asarray(c) for c in (dataset.x, dataset.y, dataset.z)]
            dims = tuple(int(c.shape[0]) for c in axes)
            spacing, origin = np.ones(3), np.zeros(3)
            for a, (label, coords) in enumerate(zip("xyz", axes)):
                origin[a], spacing[a] = _uniform_axis(coords, name=f"dataset.{label}")
        else:
            raise TypeError("dataset must be a pyvista.ImageData or pyvista.RectilinearGrid, "
                            f"got {describe(dataset)}")
        key = _pick_point_array(dataset, scalars)
        flat = np.asarray(dataset.point_data[key])
        if flat.ndim != 1:
            raise ValueError(
                f"the point array {key!r} of dataset has {flat.shape[1]} components per "
                "point; a Field holds one scalar per point (pick another array with scalars=)")
        values = flat.reshape(dims, order="F")
        ndim = 3
        if NDIM_KEY in dataset.field_data.keys():
            ndim = int(np.asarray(dataset.field_data[NDIM_KEY]).ravel()[0])
            if ndim not in (1, 2, 3) or any(d != 1 for d in dims[ndim:]):
                raise ValueError(f"dataset has an inconsistent {NDIM_KEY!r} {ndim} for "
                                 f"dimensions {dims}")
            values = values.reshape(dims[:ndim], order="F")
        return cls(values, spacing=spacing[:ndim], origin=origin[:ndim],
                   name="" if key == "values" else key)

    # -------------------------------------------------------------- helpers
    def replace(self, *, values=_UNSET, spacing=_UNSET, origin=_UNSET, name=_UNSET,
                function=_UNSET, level=_UNSET, labels=_UNSET) -> Field:
        """A new field with some attributes changed (the rest are kept).

        Passing ``values`` of another shape drops ``labels`` unless new labels
        are given too. Like the constructor, new values are copied.
        """
        new_values = self._values if values is _UNSET else values
        if labels is _UNSET:
            labels = self._labels
            if labels is not None and np.shape(new_values) != self.shape:
                labels = None
        kwargs = dict(
            spacing=self._spacing if spacing is _UNSET else spacing,
            origin=self._origin if origin is _UNSET else origin,
            name=self._name if name is _UNSET else name,
            function=self._function if function is _UNSET else function,
            level=self._level if level is _UNSET else level,
            labels=labels,
        )
        if values is _UNSET:
            return Field._wrap(self._values, **kwargs)
        return Field(new_values, **kwargs)

    def __array__(self, dtype=None, copy=None):
        if dtype is None or np.dtype(dtype) == self._values.dtype:
            return self._values.copy() if copy else self._values
        if copy is False:
            raise ValueError(
                f"cannot convert a {self._values.dtype} Field to {np.dtype(dtype)} without a copy")
        return self._values.astype(dtype)

    def __len__(self) -> int:
        return self.shape[0]

    def __repr__(self) -> str:
        parts = [f"shape={self.shape}", f"dtype={self.dtype}",
                 f"spacing={tuple(float(s) for s in self._spacing)}",
                 f"origin={tuple(float(o) for o in self._origin)}"]
        if self._name:
            parts.insert(0, f"name={self._name!r}")
        if self._level is not None:
            parts.append(f"level={self._level:g}")
        if self._labels is not None:
            parts.append("labels=...")
        return f"Field({', '.join(parts)})"


def _uniform_axis(coords: np.ndarray, *, name: str) -> tuple[float, float]:
    """``(origin, spacing)`` of increasing, uniformly spaced coordinates."""
    x = np.asarray(coords, dtype=np.float64)
    n = x.shape[0]
    if n == 0 or not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must hold finite coordinates, got {describe(x)}")
    if n == 1:
        return float(x[0]), 1.0
    step = (x[-1] - x[0]) / (n - 1)
    if step <= 0:
        raise ValueError(f"{name} must be increasing, got {x[0]} ... {x[-1]}")
    eps = np.finfo(coords.dtype).eps if np.asarray(coords).dtype.kind == "f" else 0.0
    deviation = np.abs(x - (x[0] + step * np.arange(n))).max()
    if deviation > 1e-6 * step + 4.0 * eps * np.abs(x).max():
        raise ValueError(f"{name} must be uniformly spaced (a Field is a uniform grid); "
                         f"it is {deviation:.3g} away from a spacing of {step:.6g}")
    return float(x[0]), float(step)


def _pick_point_array(dataset, scalars) -> str:
    """The name of the point-data array :meth:`Field.from_pyvista` reads."""
    names = list(dataset.point_data.keys())
    if scalars is not None:
        if not isinstance(scalars, str):
            raise TypeError(f"scalars must be a str or None, got {describe(scalars)}")
        if scalars not in names:
            where = (" (it is cell data; a Field holds point samples)"
                     if scalars in dataset.cell_data.keys() else "")
            raise ValueError(f"scalars: dataset has no point array {scalars!r}{where}; "
                             f"its point arrays are {names}")
        return scalars
    active = dataset.point_data.active_scalars_name
    if active is not None:
        return active
    if len(names) == 1:
        return names[0]
    if not names:
        raise ValueError("dataset has no point-data array (cell data is not supported)")
    raise ValueError(f"dataset has several point arrays {names} and no active scalars; "
                     "choose one with scalars=")
