"""Reading and writing volumes: ``.npy``, ``.raw`` with a JSON header, ``.vti``.

The format is chosen by the file's extension.

``.npy``
    The samples in NumPy's own format (``np.save``; read with
    ``allow_pickle=False``). Spacing, origin and name live in a sidecar
    ``<stem>.json`` next to it (``{"spacing": [...], "origin": [...],
    "name": "..."}``), which :func:`save_volume` always writes and
    :func:`load_volume` reads if it is there (every key optional).
``.raw``
    Bare bytes, as scanners and old tools write them, described by a header
    ``<stem>.json``::

        {"shape": [n0, n1, n2], "dtype": "<f4", "spacing": [...],
         "origin": [...], "order": "C"}

    ``shape`` and ``dtype`` are required; ``dtype`` is a NumPy type string
    whose first character gives the byte order (``<`` little-endian, ``>``
    big-endian, ``|`` single bytes). ``order`` ``"C"`` means the last index
    varies fastest in the file, ``"F"`` the first. ``spacing`` and
    ``origin`` default to ones and zeros.
``.vti``
    VTK XML image data, through PyVista. Our axis ``i`` is VTK's x, ``j`` is
    y and ``k`` is z, with no flip: the sample ``values[i, j, k]`` is the VTK
    point at ``origin + (i, j, k) * spacing``. VTK stores x fastest, so the
    samples are flattened in Fortran order. 1D and 2D fields are padded with
    axes of length 1 and remember their dimension in a field-data array
    ``volvis_ndim``.

A ``.npy`` file and a ``.raw`` file with the same stem would share
``<stem>.json``; give them different stems.

Loading always gives a :class:`~volvis_ref.field.Field` (float32 and float64
samples keep their dtype, integers become float64 unless ``dtype`` says
otherwise). Saving keeps the array's dtype, and for ``.raw`` its byte order.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from volvis_ref._validate import as_array, as_vector, describe
from volvis_ref.field import Field

__all__ = ["load_volume", "save_volume", "SUPPORTED_EXTENSIONS"]

#: Extensions understood by :func:`load_volume` and :func:`save_volume`.
SUPPORTED_EXTENSIONS = (".npy", ".raw", ".vti")

_NDIM_KEY = "volvis_ndim"


def _path(path, name="path") -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{name} must be a str or os.PathLike, got {describe(path)}")
    return Path(path)


def _extension(path: Path) -> str:
    ext = path.suffix.lower()
    if ext not in SUPPORTED_EXTENSIONS:
        raise ValueError(
            f"{path}: unknown extension {path.suffix!r}; supported extensions are "
            + ", ".join(SUPPORTED_EXTENSIONS))
    return ext


def _sidecar(path: Path) -> Path:
    return path.with_suffix(".json")


def _out_dtype(dtype):
    if dtype is None:
        return None
    try:
        dt = np.dtype(dtype)
    except TypeError:
        raise TypeError(f"dtype must be None, float32 or float64, got {describe(dtype)}") from None
    if dt not in (np.dtype(np.float32), np.dtype(np.float64)):
        raise ValueError(f"dtype must be None, float32 or float64, got {dt}")
    return dt


# --------------------------------------------------------------------------- loading
def load_volume(path, *, header=None, dtype=None, name=None) -> Field:
    """Read a scalar field from a ``.npy``, ``.raw`` or ``.vti`` file.

    Parameters
    ----------
    path : str or os.PathLike
        The file; its extension chooses the format (see the module notes).
    header : dict or str or os.PathLike, optional
        For ``.raw`` only: the header as a dict, or the path of a JSON header
        file. Default: ``<stem>.json`` next to the raw file.
    dtype : None, float32 or float64
        dtype of the returned samples. None keeps float32/float64 and turns
        integer data into float64.
    name : str, optional
        Name of the field; default the name stored with the file, else the
        file's stem.

    Returns
    -------
    Field
        Samples indexed ``[i, j, k]`` in native byte order, with the file's
        spacing and origin.

    Raises
    ------
    FileNotFoundError
        The file (or the raw file's header) does not exist.
    ValueError
        Unknown extension; a header with missing keys or values of the wrong
        type; a raw file whose size does not match its header (the message
        gives both byte counts); data that are not a 1-3 dimensional array of
        real numbers, or contain infinities (typical of a wrong byte order or
        dtype in the header).
    """
    path = _path(path)
    ext = _extension(path)
    out_dtype = _out_dtype(dtype)
    if name is not None and not isinstance(name, str):
        raise TypeError(f"name must be a str or None, got {describe(name)}")
    if header is not None and ext != ".raw":
        raise ValueError(f"header is only used for .raw files, got it for {path}")
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    if ext == ".npy":
        values, meta = _load_npy(path)
    elif ext == ".raw":
        values, meta = _load_raw(path, header)
    else:
        values, meta = _load_vti(path)
    if values.dtype.kind not in "biuf":
        raise ValueError(f"{path}: samples must be real numbers, got dtype {values.dtype}")
    if not 1 <= values.ndim <= 3:
        raise ValueError(f"{path}: expected a 1, 2 or 3 dimensional array, got shape {values.shape}")
    if values.dtype.byteorder not in "=|":
        values = values.astype(values.dtype.newbyteorder("="))
    if out_dtype is not None:
        values = values.astype(out_dtype)
    elif values.dtype.kind != "f":
        values = values.astype(np.float64)
    if values.dtype.kind == "f" and np.isinf(values).any():
        raise ValueError(
            f"{path}: the samples contain infinite values; if the file is a raw dump, "
            "check the byte order and dtype in its header")
    values = np.ascontiguousarray(values)
    label = name if name is not None else (meta.get("name") or path.stem)
    try:
        return Field._wrap(values, spacing=meta.get("spacing"), origin=meta.get("origin"),
                           name=label)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: {exc}") from None


def _read_json(path: Path, what: str) -> dict:
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: the {what} is not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: the {what} must be a JSON object, got {type(data).__name__}")
    return data


def _meta(data: dict, where, *, ndim: int) -> dict:
    """Validated optional spacing/origin/name of a header or sidecar."""
    out = {}
    for key in ("spacing", "origin"):
        if key in data:
            value = data[key]
            if (not isinstance(value, list)
                    or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                               for v in value)):
                raise ValueError(f"{where}: {key!r} must be a list of numbers, got {value!r}")
            if len(value) != ndim:
                raise ValueError(
                    f"{where}: {key!r} must have {ndim} entries (one per axis), got {len(value)}")
            out[key] = value
    if "name" in data:
        if not isinstance(data["name"], str):
            raise ValueError(f"{where}: 'name' must be a string, got {data['name']!r}")
        out["name"] = data["name"]
    return out


def _load_npy(path: Path):
    try:
        values = np.load(path, allow_pickle=False)
    except ValueError as exc:
        raise ValueError(f"{path}: cannot read as a .npy array ({exc})") from None
    if not isinstance(values, np.ndarray):
        raise ValueError(f"{path}: expected a single array, got {type(values).__name__}")
    side = _sidecar(path)
    meta = _meta(_read_json(side, "sidecar"), side, ndim=values.ndim) if side.is_file() else {}
    return values, meta


def _raw_header(path: Path, header):
    if header is None:
        where = _sidecar(path)
        if not where.is_file():
            raise FileNotFoundError(
                f"{where}: no header for the raw file {path}; write one or pass header=")
        data = _read_json(where, "header")
    elif isinstance(header, dict):
        where, data = f"header of {path}", header
    else:
        where = _path(header, "header")
        if not where.is_file():
            raise FileNotFoundError(f"{where}: no such header file")
        data = _read_json(where, "header")
    missing = [k for k in ("shape", "dtype") if k not in data]
    if missing:
        raise ValueError(f"{where}: the header is missing the key(s) {', '.join(map(repr, missing))}")
    shape = data["shape"]
    if (not isinstance(shape, list) or not shape
            or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 1 for s in shape)):
        raise ValueError(f"{where}: 'shape' must be a list of positive integers, got {shape!r}")
    if not isinstance(data["dtype"], str):
        raise ValueError(f"{where}: 'dtype' must be a string such as '<f4', got {data['dtype']!r}")
    try:
        dt = np.dtype(data["dtype"])
    except TypeError:
        raise ValueError(f"{where}: 'dtype' {data['dtype']!r} is not a NumPy type string") from None
    if dt.kind not in "biuf" or dt.subdtype is not None:
        raise ValueError(f"{where}: 'dtype' must be a real number type, got {data['dtype']!r}")
    order = data.get("order", "C")
    if order not in ("C", "F"):
        raise ValueError(f"{where}: 'order' must be 'C' or 'F', got {order!r}")
    meta = _meta(data, where, ndim=len(shape))
    return tuple(shape), dt, order, meta


def _load_raw(path: Path, header):
    shape, dt, order, meta = _raw_header(path, header)
    expected = int(np.prod(shape)) * dt.itemsize
    actual = path.stat().st_size
    if actual != expected:
        what = "truncated" if actual < expected else "too long"
        raise ValueError(
            f"{path}: file is {what}: the header (shape {list(shape)}, dtype {dt.str}) "
            f"needs {expected} bytes, the file has {actual} bytes")
    flat = np.fromfile(path, dtype=dt)
    return flat.reshape(shape, order=order), meta


def _load_vti(path: Path):
    import pyvista as pv

    try:
        img = pv.read(path)
    except Exception as exc:  # VTK raises several exception types for bad files
        raise ValueError(f"{path}: cannot read as VTK image data ({exc})") from None
    if not isinstance(img, pv.ImageData):
        raise ValueError(f"{path}: expected VTK image data, got {type(img).__name__}")
    if not np.allclose(np.asarray(img.direction_matrix), np.eye(3)):
        raise ValueError(f"{path}: rotated images (non-identity direction matrix) are not supported")
    arrays = [n for n in img.point_data.keys()]
    if not arrays:
        raise ValueError(f"{path}: the image has no point data (cell data is not supported)")
    key = img.point_data.active_scalars_name or arrays[0]
    flat = np.array(img.point_data[key], copy=True)
    if flat.ndim != 1:
        raise ValueError(f"{path}: expected one scalar per point, got an array of shape {flat.shape}")
    dims = tuple(int(d) for d in img.dimensions)
    values = flat.reshape(dims, order="F")
    spacing = [float(s) for s in img.spacing]
    origin = [float(o) for o in img.origin]
    ndim = 3
    if _NDIM_KEY in img.field_data.keys():
        ndim = int(np.asarray(img.field_data[_NDIM_KEY]).ravel()[0])
        if ndim not in (1, 2, 3) or any(d != 1 for d in dims[ndim:]):
            raise ValueError(f"{path}: inconsistent {_NDIM_KEY} {ndim} for dimensions {dims}")
        values = values.reshape(dims[:ndim], order="F")
    meta = {"spacing": spacing[:ndim], "origin": origin[:ndim]}
    if key != "values":
        meta["name"] = key
    return values, meta


# --------------------------------------------------------------------------- saving
def save_volume(path, field_or_array, *, spacing=None, origin=None) -> Path:
    """Write a scalar field to a ``.npy``, ``.raw`` or ``.vti`` file.

    Parameters
    ----------
    path : str or os.PathLike
        The file; its extension chooses the format. ``.npy`` also writes the
        sidecar ``<stem>.json``, ``.raw`` its header ``<stem>.json``
        (overwriting either).
    field_or_array : Field or (n0[, n1[, n2]]) array_like of real numbers
        The samples. An array keeps its dtype (and, for ``.raw``, its byte
        order: a big-endian array gives a big-endian file and a ``">..."``
        dtype in the header). NaN is written as is; infinity is rejected.
    spacing, origin : float or (ndim,) array_like of float, optional
        Geometry to store; default the field's own, or ones and zeros for an
        array.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ValueError
        Unknown extension (nothing is written), bad samples or geometry.
    FileNotFoundError
        The target folder does not exist.
    """
    path = _path(path)
    ext = _extension(path)
    if isinstance(field_or_array, Field):
        values = field_or_array.values
        name = field_or_array.name
        spacing = field_or_array.spacing if spacing is None else spacing
        origin = field_or_array.origin if origin is None else origin
    else:
        as_array(field_or_array, name="field_or_array", ndim=(1, 2, 3), dtype=None,
                 allow_nan=True)
        values = np.asarray(field_or_array)
        name = ""
    nd = values.ndim
    spacing = np.ones(nd) if spacing is None else as_vector(spacing, nd, name="spacing",
                                                             positive=True)
    origin = np.zeros(nd) if origin is None else as_vector(origin, nd, name="origin")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"{path}: the folder {path.parent} does not exist")
    meta = {"spacing": spacing.tolist(), "origin": origin.tolist()}
    if ext == ".npy":
        np.save(path, np.ascontiguousarray(values), allow_pickle=False)
        _write_json(_sidecar(path), {**meta, "name": name} if name else meta)
    elif ext == ".raw":
        arr = np.ascontiguousarray(values)
        arr.tofile(path)
        head = {"shape": list(arr.shape), "dtype": arr.dtype.str, **meta, "order": "C"}
        if name:
            head["name"] = name
        _write_json(_sidecar(path), head)
    else:
        _save_vti(path, values, spacing, origin, name or "values")
    return path


def _write_json(path: Path, data: dict) -> None:
    lines = [f" {json.dumps(key)}: {json.dumps(value)}" for key, value in data.items()]
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("{\n" + ",\n".join(lines) + "\n}\n")


def _save_vti(path: Path, values: np.ndarray, spacing, origin, name: str) -> None:
    import pyvista as pv

    nd = values.ndim
    if values.dtype.byteorder not in "=|":
        values = values.astype(values.dtype.newbyteorder("="))
    if values.dtype == np.bool_:
        values = values.astype(np.uint8)
    dims = tuple(values.shape) + (1,) * (3 - nd)
    img = pv.ImageData(dimensions=dims,
                       spacing=tuple(spacing.tolist()) + (1.0,) * (3 - nd),
                       origin=tuple(origin.tolist()) + (0.0,) * (3 - nd))
    img.point_data[name] = values.reshape(dims).ravel(order="F")
    img.point_data.active_scalars_name = name
    img.field_data[_NDIM_KEY] = np.array([nd], dtype=np.int64)
    img.save(path)

