"""Input checks shared by every public function of volvis_ref.

Each helper takes the user's value and the parameter's ``name``, and either
returns a normalised array (C-contiguous, of the requested dtype, never a view
that aliases a buffer the caller could see being written) or raises
``TypeError``/``ValueError`` whose message names the parameter, says what was
expected and what was given. Public functions call these first and hand only
the normalised values to their private kernels.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence

import numpy as np

__all__ = [
    "as_array",
    "as_volume",
    "as_image",
    "as_field",
    "as_points",
    "as_vector",
    "as_scalar",
    "as_int",
    "as_choice",
    "as_rng",
    "as_shape",
    "describe",
    "read_only",
]


def describe(value) -> str:
    """A short description of ``value`` for error messages."""
    if isinstance(value, np.ndarray):
        return f"array of shape {value.shape} and dtype {value.dtype}"
    if isinstance(value, (list, tuple)):
        return f"{type(value).__name__} of length {len(value)}"
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{type(value).__name__} {text}"


def _to_numeric_array(value, name: str) -> np.ndarray:
    if value is None:
        raise TypeError(f"{name} must be an array of numbers, got None")
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be an array of numbers, got {describe(value)}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:  # ragged nested lists
        raise ValueError(f"{name} must be a rectangular array of numbers: {exc}") from None
    if arr.dtype == object:
        try:
            arr = arr.astype(np.float64)
        except (ValueError, TypeError):
            raise TypeError(
                f"{name} must be an array of numbers, got {describe(value)} "
                "with non-numeric elements"
            ) from None
    if arr.dtype.kind == "c":
        raise TypeError(f"{name} must be real, got complex dtype {arr.dtype}")
    if arr.dtype.kind not in "biuf":
        raise TypeError(f"{name} must be an array of numbers, got dtype {arr.dtype}")
    return arr


def as_array(
    value,
    *,
    name: str,
    ndim: int | Sequence[int] | None = None,
    dtype=np.float64,
    finite: bool = True,
    allow_nan: bool = False,
    min_size: int = 1,
    copy: bool = False,
) -> np.ndarray:
    """Validate a numeric array and return it C-contiguous with ``dtype``.

    Parameters
    ----------
    value : array_like
        What the user passed.
    name : str
        The parameter's name, used in error messages.
    ndim : int or sequence of int, optional
        Accepted numbers of dimensions.
    dtype : numpy dtype or None
        Result dtype; ``None`` keeps a floating dtype as is and turns integers
        and booleans into float64.
    finite : bool
        Reject infinities (and NaN unless ``allow_nan``).
    allow_nan : bool
        Let NaN through (the function documents what it does with them).
    min_size : int
        Minimum number of elements along every axis.
    copy : bool
        Always return a new array, even when no conversion was needed.

    Returns
    -------
    numpy.ndarray
        With ``copy``, a new array of the caller's own; otherwise a read-only
        array, possibly a view of the caller's buffer.
    """
    arr = _to_numeric_array(value, name)
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, numbers.Integral) else tuple(ndim)
        if arr.ndim not in allowed:
            want = " or ".join(str(d) for d in allowed)
            raise ValueError(f"{name} must have {want} dimensions, got {describe(arr)}")
    if arr.size == 0 or any(s < min_size for s in arr.shape):
        raise ValueError(
            f"{name} must have at least {min_size} element(s) along every axis, "
            f"got {describe(arr)}"
        )
    if dtype is None:
        target = arr.dtype if arr.dtype.kind == "f" else np.dtype(np.float64)
    else:
        target = np.dtype(dtype)
    if finite and arr.dtype.kind == "f":
        _reject_non_finite(arr, name, allow_nan, "values")
    out = np.ascontiguousarray(arr, dtype=target)
    if copy:
        return out.copy() if np.shares_memory(out, arr) else out
    return read_only(out)


def read_only(arr: np.ndarray, *, in_place: bool = False) -> np.ndarray:
    """``arr`` itself if it is read-only, else a read-only view of it (no copy).

    The validators return their arrays read-only, whether or not they are the
    caller's buffer: nothing can write to the caller's data by mistake, and
    the kernels meet one array type. numba compiles a kernel again for each
    writeable flag it meets (the datasets' fields are read-only, a user's own
    arrays are not), and the two compilations may round differently in the
    last bit.

    With ``in_place=True`` the array itself is made read-only and returned:
    only for an array the package owns (a table, a cached dataset), whose
    data must not change under the caches keyed by it.
    """
    if not arr.flags.writeable:
        return arr
    if in_place:
        arr.flags.writeable = False
        return arr
    view = arr.view()
    view.flags.writeable = False
    return view


def as_float_dtype(dtype, *, name: str = "dtype", allow_none: bool = False):
    """``dtype`` as ``numpy.dtype`` float32 or float64 (``None`` kept when ``allow_none``)."""
    if dtype is None and allow_none:
        return None
    choices = "None, float32 or float64" if allow_none else "float32 or float64"
    try:
        dt = np.dtype(dtype)
    except TypeError:
        raise TypeError(f"{name} must be {choices}, got {describe(dtype)}") from None
    if dt not in (np.dtype(np.float32), np.dtype(np.float64)):
        raise ValueError(f"{name} must be {choices}, got {dt}")
    return dt


def _reject_non_finite(arr: np.ndarray, name: str, allow_nan: bool, noun: str) -> None:
    """Raise if ``arr`` holds infinities (or NaN, unless ``allow_nan``), naming the first.

    ``noun`` is ``"values"`` (the first is given by its index) or
    ``"coordinates"`` (by its row).
    """
    bad = ~np.isfinite(arr)
    if allow_nan:
        bad &= ~np.isnan(arr)
    if bad.any():
        what = f"infinite {noun}" if allow_nan else f"NaN or infinite {noun}"
        where = f"row {int(np.argwhere(bad)[0][0])}" if noun == "coordinates" else \
            f"index {_first(bad)}"
        raise ValueError(f"{name} contains {what} (first at {where})")


def _first(mask: np.ndarray):
    idx = np.argwhere(mask)[0]
    return tuple(int(i) for i in idx) if mask.ndim > 1 else int(idx[0])


def as_field(value, *, name: str, ndim: int, min_size: int = 2, allow_nan: bool = True,
             dtype=None) -> np.ndarray:
    """A scalar field sampled on a grid of ``ndim`` dimensions.

    Floating data keeps its precision (float32 stays float32); integers and
    booleans become float64. NaN is allowed by default (functions document
    how they treat it); infinity is rejected.
    """
    return as_array(value, name=name, ndim=ndim, dtype=dtype, finite=True,
                    allow_nan=allow_nan, min_size=min_size)


def as_volume(value, *, name: str = "volume", min_size: int = 2, allow_nan: bool = True,
              dtype=None) -> np.ndarray:
    """A 3D scalar field, indexed ``[i, j, k]``."""
    return as_field(value, name=name, ndim=3, min_size=min_size, allow_nan=allow_nan,
                    dtype=dtype)


def as_image(value, *, name: str = "image", min_size: int = 2, allow_nan: bool = True,
             dtype=None) -> np.ndarray:
    """A 2D scalar field, indexed ``[i, j]``."""
    return as_field(value, name=name, ndim=2, min_size=min_size, allow_nan=allow_nan,
                    dtype=dtype)


def as_points(value, *, name: str = "points", dim: int | None = None,
              allow_nan: bool = False, min_points: int = 1) -> np.ndarray:
    """Points as an ``(n, dim)`` float64 array.

    A single point of shape ``(dim,)`` is rejected rather than guessed at;
    for ``dim == 1`` a flat ``(n,)`` array is accepted and reshaped.
    """
    arr = _to_numeric_array(value, name)
    if dim == 1 and arr.ndim == 1:
        arr = arr.reshape(-1, 1)
    if arr.ndim != 2:
        want = f"(n, {dim})" if dim is not None else "(n, d)"
        raise ValueError(f"{name} must have shape {want}, got {describe(arr)}")
    if dim is not None and arr.shape[1] != dim:
        raise ValueError(f"{name} must have shape (n, {dim}), got {describe(arr)}")
    if arr.shape[0] < min_points:
        raise ValueError(f"{name} must hold at least {min_points} point(s), got {arr.shape[0]}")
    if arr.shape[1] == 0:
        raise ValueError(f"{name} must have at least one coordinate, got {describe(arr)}")
    out = np.ascontiguousarray(arr, dtype=np.float64)
    if out.size:
        _reject_non_finite(out, name, allow_nan, "coordinates")
    return read_only(out)


def as_vector(value, n: int, *, name: str, positive: bool = False,
              nonnegative: bool = False) -> np.ndarray:
    """A length-``n`` float64 vector; a scalar is broadcast to all ``n`` entries."""
    arr = _to_numeric_array(value, name)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.ndim != 1 or arr.shape[0] != n:
        raise ValueError(f"{name} must be a scalar or a sequence of {n} numbers, "
                         f"got {describe(value)}")
    out = np.array(arr, dtype=np.float64)
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{name} must be finite, got {out.tolist()}")
    if positive and np.any(out <= 0):
        raise ValueError(f"{name} must be positive, got {out.tolist()}")
    if nonnegative and np.any(out < 0):
        raise ValueError(f"{name} must be non-negative, got {out.tolist()}")
    return out


def as_scalar(value, *, name: str, positive: bool = False, nonnegative: bool = False,
              allow_nan: bool = False, low: float | None = None,
              high: float | None = None) -> float:
    """A real number as a Python float, with optional range checks."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.ndarray)):
        raise TypeError(f"{name} must be a real number, got {describe(value)}")
    if isinstance(value, np.ndarray):
        if value.ndim != 0 or value.dtype.kind not in "iuf":
            raise TypeError(f"{name} must be a real number, got {describe(value)}")
        value = value.item()
    out = float(value)
    if np.isnan(out):
        if allow_nan:
            return out
        raise ValueError(f"{name} must not be NaN")
    if np.isinf(out):
        raise ValueError(f"{name} must be finite, got {out}")
    if positive and out <= 0:
        raise ValueError(f"{name} must be positive, got {out}")
    if nonnegative and out < 0:
        raise ValueError(f"{name} must be non-negative, got {out}")
    if low is not None and out < low:
        raise ValueError(f"{name} must be >= {low}, got {out}")
    if high is not None and out > high:
        raise ValueError(f"{name} must be <= {high}, got {out}")
    return out


def as_int(value, *, name: str, low: int | None = None, high: int | None = None) -> int:
    """An integer (bools rejected), with optional inclusive bounds."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {describe(value)}")
    out = int(value)
    if low is not None and out < low:
        raise ValueError(f"{name} must be >= {low}, got {out}")
    if high is not None and out > high:
        raise ValueError(f"{name} must be <= {high}, got {out}")
    return out


def as_shape(value, *, name: str = "shape", ndim: int | Sequence[int] | None = None,
             min_size: int = 1) -> tuple[int, ...]:
    """A grid shape: a tuple of integers, each at least ``min_size``."""
    if isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)):
        value = (value,)
    if not isinstance(value, (Sequence, np.ndarray)) or isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be a sequence of integers, got {describe(value)}")
    out = []
    for i, s in enumerate(value):
        if isinstance(s, (bool, np.bool_)) or not isinstance(s, numbers.Integral):
            raise TypeError(f"{name}[{i}] must be an integer, got {describe(s)}")
        if s < min_size:
            raise ValueError(f"{name}[{i}] must be >= {min_size}, got {int(s)}")
        out.append(int(s))
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, numbers.Integral) else tuple(ndim)
        if len(out) not in allowed:
            want = " or ".join(str(d) for d in allowed)
            raise ValueError(f"{name} must have {want} entries, got {len(out)}")
    return tuple(out)


def as_choice(value, choices: Sequence[str], *, name: str) -> str:
    """One of a fixed set of strings."""
    if not isinstance(value, str) or value not in choices:
        options = ", ".join(repr(c) for c in choices)
        raise ValueError(f"{name} must be one of {options}, got {describe(value)}")
    return value


def as_rng(rng, *, name: str = "rng") -> np.random.Generator:
    """A ``numpy.random.Generator`` from a Generator, an integer seed or None.

    ``None`` gives a freshly seeded generator (non-reproducible, as NumPy
    does); pass a seed for reproducible results.
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        return np.random.default_rng()
    if isinstance(rng, (bool, np.bool_)):
        raise TypeError(f"{name} must be a numpy.random.Generator, an integer seed or None, "
                        f"got {rng!r}")
    if isinstance(rng, (numbers.Integral, np.random.SeedSequence)):
        return np.random.default_rng(rng)
    raise TypeError(
        f"{name} must be a numpy.random.Generator, an integer seed or None, got {describe(rng)}"
    )
