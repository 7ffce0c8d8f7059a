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

import numpy as np

from volvis_ref._validate import as_array, as_scalar, as_vector, describe

__all__ = ["Field"]

_UNSET = object()


def _read_only(arr: np.ndarray) -> np.ndarray:
    arr.flags.writeable = False
    return arr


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
        self._values = _read_only(arr)
        self._spacing = _read_only(
            np.ones(nd) if spacing is None
            else as_vector(spacing, nd, name="spacing", positive=True))
        self._origin = _read_only(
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
        return _read_only(np.array(lab, order="C", copy=True))

    # ------------------------------------------------------------------ data
    @property
    def values(self) -> np.ndarray:
        """The samples, read-only, indexed ``[i, j, k]``."""
        return self._values

    @property
    def spacing(self) -> np.ndarray:
        """(ndim,) float64: the distance between samples along each axis."""
        return self._spacing

    @property
    def origin(self) -> np.ndarray:
        """(ndim,) float64: the physical position of the first sample."""
        return self._origin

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

    @property
    def function(self):
        """The analytic function ``f(points (n, ndim)) -> (n,)``, or None."""
        return self._function

    @property
    def level(self) -> float | None:
        """A natural isovalue (inside is ``value >= level``), or None."""
        return self._level

    @property
    def labels(self) -> np.ndarray | None:
        """Integer material labels of the same shape as ``values``, or None."""
        return self._labels

    @property
    def bounds(self) -> np.ndarray:
        """(ndim, 2) float64: first and last grid coordinate along each axis."""
        last = self._origin + (np.asarray(self.shape) - 1) * self._spacing
        return _read_only(np.stack([self._origin, last], axis=1))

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

