"""Where the samples of a grid sit: the one module of volvis_ref that decides it.

Every public function that takes samples on a grid (the interpolators,
gradients, marching squares and cubes, dual contouring, surface nets, ray
casting, slicing, the transfer-function histograms, ``io.save_volume`` and the
grid types) turns its arguments into a :class:`Samples` through
:func:`resolve`, so they all accept the same three ways of saying where the
samples are, with the same defaults and the same errors:

1. **values with explicit geometry**: an array and ``spacing=`` / ``origin=``
   (each a scalar for every axis or one number per axis; ``None`` means 1
   and 0). The sample ``values[i, j, k]`` sits at
   ``origin + (i, j, k) * spacing``, in the same axis order: nothing is
   flipped to x/y/z.
2. **a** :class:`~volvis_ref.field.Field`: its own ``spacing`` and ``origin``.
   An explicit ``spacing`` or ``origin`` passed as well must agree with the
   field's (to :data:`TOLERANCE` of a cell); one that does not is a
   ``ValueError`` naming both values.
3. **a grid object**, ``grid=``: a :class:`~volvis_ref.grids.UniformGrid`, or a
   :class:`~volvis_ref.grids.RectilinearGrid` where the function handles
   unequal spacing. Its ``shape`` must equal the values'; passing it together
   with ``spacing``/``origin`` is an error (it already says where the
   samples are), and with a ``Field`` it must describe the field's own grid.

The tolerance
-------------
:data:`TOLERANCE` (``1e-9``) is measured in cell widths, everywhere: a point
at most that far outside the first or last grid line is snapped onto it (so
``origin + (n - 1) * spacing`` is inside despite rounding), and two
geometries that differ by less than that agree.

The cell rule
-------------
Along an axis with grid lines ``x_0 < x_1 < ... < x_{n-1}``, the point ``x``
belongs to cell ``c = max{c : x_c <= x}`` clamped to ``[0, n - 2]``: cells are
half-open, ``[x_c, x_{c+1})``, and the last one is closed. A point on an
interior grid line therefore belongs to the cell *above* it (local
coordinate 0), a point on the last line to the last cell (local coordinate
1). For uniform axes this is ``min(floor(u), n - 2)`` with ``u`` the
fractional index. The interpolators, the ray caster and the grids'
``locate`` use this rule, and the grids with explicit cells use its
generalisation (a point on a face shared by several cells belongs to the
one of highest id, which is the same cell on a structured grid of the same
lattice).

Memory layout
-------------
With ``fortran=True`` a Fortran-ordered array (what nibabel returns) is not
copied: :func:`resolve` hands back its transpose, a C-ordered view, with the
geometry reversed to match (``Samples.transposed`` is then True). A kernel
that runs on the transpose must reverse the axes of what it reads and
writes: ``trilinear`` passes the strides instead, ``raycast`` reverses its
camera vectors, ``marching_cubes`` writes through reversed-column views.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_array, as_vector, describe

__all__ = ["TOLERANCE", "UNIFORM", "RECTILINEAR", "Samples", "resolve", "place",
           "geometry_of", "same_geometry"]

#: Grid tolerance in cell widths (see the module docstring).
TOLERANCE = 1e-9

#: Geometry kinds (the values are those the kernels expect).
UNIFORM = 0
RECTILINEAR = 1

#: Handed to kernels in place of unused axis arrays (writeable, as the kernels'
#: other arrays are: one compiled specialization).
_NO_AXIS = np.empty(0, dtype=np.float64)


class Samples:
    """Validated samples and where they sit.

    Attributes
    ----------
    values : ndarray
        C-contiguous float32 or float64 samples, read-only (possibly a view
        of the caller's buffer; never written). With ``transposed``, the
        transpose of what the caller passed.
    kind : int
        :data:`UNIFORM` or :data:`RECTILINEAR`.
    origin, spacing, inv_spacing : (d,) float64
        Per axis of ``values``. For a rectilinear grid, ``origin`` is the
        first coordinate and ``spacing`` the mean step, for information only.
    axes : tuple of (n_a,) float64
        The grid lines of a rectilinear grid; empty for a uniform one.
    field : Field or None
        The field the samples came from, if any (for its name and level).
    transposed : bool
        ``values`` (and the geometry) are the reverse-axis view of a
        Fortran-ordered input.
    """

    __slots__ = ("values", "kind", "origin", "spacing", "inv_spacing", "axes", "field",
                 "transposed")

    def __init__(self, values, kind, origin, spacing, axes=(), field=None, transposed=False):
        self.values = values
        self.kind = kind
        # fresh writeable float64 arrays: the kernels are compiled for writeable
        # (n,) float64 geometry, and a read-only one would compile (and cache) another
        # specialization, whose floating-point contractions may differ in the last bit
        self.origin = np.array(origin, dtype=np.float64)
        self.spacing = np.array(spacing, dtype=np.float64)
        self.inv_spacing = 1.0 / self.spacing
        self.axes = tuple(axes)
        self.field = field
        self.transposed = transposed

    @property
    def ndim(self) -> int:
        return self.values.ndim

    @property
    def shape(self) -> tuple[int, ...]:
        return self.values.shape

    def padded_axes(self, n: int = 3):
        """The rectilinear axis arrays padded to ``n`` entries with empty arrays."""
        axes = self.axes if self.kind == RECTILINEAR else ()
        return tuple(axes) + (_NO_AXIS,) * (n - len(axes))

    def kernel_args(self) -> tuple:
        """``(kind, origin, inv_spacing, axes)``: the geometry as the per-point kernels take it.

        ``axes`` holds three float64 arrays (the rectilinear coordinates,
        padded with empty arrays; all empty on a uniform grid), so a kernel
        reads axis ``a`` as ``axes[a]``.
        """
        return (self.kind, self.origin, self.inv_spacing, self.padded_axes())


def _grid_types():
    from volvis_ref.grids import RectilinearGrid, UniformGrid

    return UniformGrid, RectilinearGrid


def _fmt(vec) -> str:
    return "(" + ", ".join(f"{float(x):g}" for x in np.atleast_1d(vec)) + ")"


def _agree(given, own, scale) -> bool:
    return bool(np.all(np.abs(np.asarray(given) - np.asarray(own)) <= TOLERANCE * scale))


def geometry_of(grid, shape, *, rectilinear=True, func="this function", name="values"):
    """``(kind, origin, spacing, axes)`` of a grid object whose shape must be ``shape``."""
    UniformGrid, RectilinearGrid = _grid_types()
    if isinstance(grid, UniformGrid):
        kind = UNIFORM
    elif isinstance(grid, RectilinearGrid):
        if not rectilinear:
            raise ValueError(f"{func} needs equally spaced samples: grid must be a UniformGrid, "
                             f"got a RectilinearGrid")
        kind = RECTILINEAR
    else:
        raise TypeError(f"grid must be a volvis_ref.grids.UniformGrid"
                        f"{' or RectilinearGrid' if rectilinear else ''}, got {describe(grid)}")
    if tuple(grid.shape) != tuple(shape):
        raise ValueError(f"grid has shape {tuple(grid.shape)} but {name} has shape "
                         f"{tuple(shape)}; they must match")
    if kind == UNIFORM:
        return (UNIFORM, np.array(grid.origin, dtype=np.float64),
                np.array(grid.spacing, dtype=np.float64), ())
    axes = tuple(np.ascontiguousarray(a, dtype=np.float64) for a in grid.axes)
    org = np.array([a[0] for a in axes])
    sp = np.array([(a[-1] - a[0]) / (len(a) - 1) for a in axes])
    return RECTILINEAR, org, sp, axes


def same_geometry(a: Samples, b: Samples) -> bool:
    """True when two geometries place the same grid points (to ``TOLERANCE``)."""
    if a.shape != b.shape or a.kind != b.kind:
        return False
    if a.kind == RECTILINEAR:
        return all(np.allclose(x, y, rtol=0, atol=TOLERANCE * np.min(np.diff(x)))
                   for x, y in zip(a.axes, b.axes))
    return _agree(a.spacing, b.spacing, a.spacing) and _agree(a.origin, b.origin, a.spacing)


def _values(arr, *, name, ndim, dtype, finite, allow_nan, min_size):
    out = as_array(arr, name=name, ndim=ndim, dtype=dtype, finite=finite, allow_nan=allow_nan,
                   min_size=min_size)
    if dtype is None and out.dtype not in (np.float32, np.float64):
        # float16 and long double: the kernels are compiled for float32/float64
        out = as_array(out, name=name, ndim=ndim, dtype=np.float64, finite=False,
                       min_size=min_size)
    return out


def _place(field, shape, spacing, origin, grid, *, name, rectilinear, func):
    """``(kind, origin, spacing, axes)`` of ``shape`` samples (of ``field``, if given)."""
    d = len(shape)

    given_sp = None if spacing is None else as_vector(spacing, d, name="spacing", positive=True)
    given_org = None if origin is None else as_vector(origin, d, name="origin")
    if grid is not None:
        given = [n for n, v in (("spacing", spacing), ("origin", origin)) if v is not None]
        if given:
            raise ValueError(f"pass either grid or {' and '.join(given)}, not both: grid "
                             f"already defines the sample positions (got grid and "
                             f"{', '.join(given)})")
        kind, org, sp, axes = geometry_of(grid, shape, rectilinear=rectilinear, func=func,
                                          name=name)
        if field is not None:
            shell = np.broadcast_to(np.float64(0.0), shape)      # shape only, no data
            own = Samples(shell, UNIFORM, field.origin, field.spacing)
            other = Samples(shell, kind, org, sp, axes)
            if not same_geometry(own, other):
                raise ValueError(f"grid {grid!r} does not describe the grid of the Field "
                                 f"{name} (spacing {_fmt(field.spacing)}, origin "
                                 f"{_fmt(field.origin)}); pass one or the other")
    else:
        kind, axes = UNIFORM, ()
        if field is not None:
            sp, org = field.spacing, field.origin
            if given_sp is not None and not _agree(given_sp, sp, sp):
                raise ValueError(f"spacing={_fmt(given_sp)} conflicts with the spacing "
                                 f"{_fmt(sp)} of the Field passed as {name}; pass one or "
                                 f"the other (or make them agree)")
            if given_org is not None and not _agree(given_org, org, sp):
                raise ValueError(f"origin={_fmt(given_org)} conflicts with the origin "
                                 f"{_fmt(org)} of the Field passed as {name}; pass one or "
                                 f"the other (or make them agree)")
        else:
            sp = np.ones(d) if given_sp is None else given_sp
            org = np.zeros(d) if given_org is None else given_org
    return kind, org, sp, axes


def place(data, *, spacing=None, origin=None, grid=None, name="values", rectilinear=False,
          func="this function") -> Samples:
    """Where the samples of ``data`` (an array or a Field) sit, without converting them.

    For functions that keep the caller's dtype (``io.save_volume`` writes
    uint8 as uint8): the same rules as :func:`resolve`, and ``Samples.values``
    is ``data``'s own array (not validated, not copied).
    """
    from volvis_ref.field import Field

    field = data if isinstance(data, Field) else None
    values = field.values if field is not None else np.asarray(data)
    kind, org, sp, axes = _place(field, values.shape, spacing, origin, grid, name=name,
                                 rectilinear=rectilinear, func=func)
    return Samples(values, kind, org, sp, axes, field=field)


def resolve(data, *, ndim, name="values", spacing=None, origin=None, grid=None, dtype=None,
            finite=False, allow_nan=True, min_size=2, rectilinear=False, fortran=False,
            func="this function") -> Samples:
    """Validate samples and decide where they sit (see the module docstring).

    Parameters
    ----------
    data : array_like or Field
        The samples.
    ndim : int or tuple of int
        Accepted numbers of dimensions.
    name : str
        The parameter's name in error messages.
    spacing, origin : float or (d,) float or None
        Explicit geometry; ``None`` means the field's, or 1 and 0.
    grid : UniformGrid or RectilinearGrid, optional
        Geometry as a grid object.
    dtype : numpy dtype or None
        ``None`` keeps float32 and float64 and makes everything else float64.
    finite, allow_nan : bool
        Scan the samples for infinity (and NaN unless ``allow_nan``); off by
        default (the kernels that care count non-finite samples themselves).
    min_size : int
        Minimum number of samples along every axis.
    rectilinear : bool
        Accept a RectilinearGrid as ``grid``.
    fortran : bool
        Return a Fortran-ordered array as its transposed C-ordered view
        instead of copying it (the caller handles ``Samples.transposed``).
    func : str
        The calling function's name, for error messages.
    """
    from volvis_ref.field import Field

    field = data if isinstance(data, Field) else None
    if field is not None:
        arr = field.values
        allowed = (ndim,) if isinstance(ndim, int) else tuple(ndim)
        if arr.ndim not in allowed:
            want = " or ".join(str(d) for d in allowed)
            raise ValueError(f"{name} must have {want} dimensions, got a {arr.ndim}D Field "
                             f"of shape {arr.shape}")
    else:
        arr = data
    transposed = False
    if fortran and field is None and isinstance(arr, np.ndarray) and arr.ndim >= 2 \
            and arr.flags.f_contiguous and not arr.flags.c_contiguous:
        arr = arr.T
        transposed = True
    values = _values(arr, name=name, ndim=ndim, dtype=dtype, finite=finite,
                     allow_nan=allow_nan, min_size=min_size)
    shape = values.shape[::-1] if transposed else values.shape
    kind, org, sp, axes = _place(field, shape, spacing, origin, grid, name=name,
                                 rectilinear=rectilinear, func=func)
    if transposed:
        sp, org, axes = np.asarray(sp)[::-1], np.asarray(org)[::-1], tuple(axes)[::-1]
    return Samples(values, kind, org, sp, axes, field=field, transposed=transposed)
