"""Reading and writing volumes in the formats of scanners, microscopes and VTK.

The format is chosen by the file's extension (``.nii.gz`` counts as one
extension); a folder is read as a DICOM series, or as a stack of single-page
TIFF files when it holds ``.tif``/``.tiff`` files.

=======================  =====  =====  ===============================================
format                   read   write  through; where the geometry comes from
=======================  =====  =====  ===============================================
``.npy``                 yes    yes    NumPy; spacing/origin/name in ``<stem>.json``
``.raw``                 yes    yes    bare bytes, JSON header ``<stem>.json``
``.vti``                 yes    yes    PyVista (VTK XML image data): origin, spacing,
                                       direction matrix, extent
``.vtk``                 yes    no     PyVista (legacy ``STRUCTURED_POINTS``)
``.nii``, ``.nii.gz``    yes    yes    nibabel: its affine (sform, else qform), RAS+
                                       mm; ``scl_slope``/``scl_inter`` applied
``.nrrd``, ``.nhdr``     yes    .nrrd  pynrrd: ``space directions``, ``space origin``
                                       in the declared ``space``
``.mha``, ``.mhd``       yes    no     our reader: ``ElementSpacing``, ``Offset``,
                                       ``TransformMatrix`` (see below)
DICOM series (a folder)  yes    no     pydicom: ``ImagePositionPatient``,
                                       ``ImageOrientationPatient``, ``PixelSpacing``,
                                       LPS; ``RescaleSlope``/``RescaleIntercept``
``.tif``, ``.tiff``,     yes    no     tifffile: ImageJ ``spacing`` (z) and
a folder of ``.tif``                   X/YResolution (x, y), else 1
=======================  =====  =====  ===============================================

NIfTI, NRRD, DICOM and TIFF need the optional packages of the ``io`` extra
(``pip install "volvis[io]"``); without them those formats raise an
``ImportError`` that says so.

Axis order
----------
One convention for every format: array axis ``a`` of the returned
:class:`~volvis_ref.field.Field` runs along axis ``a`` of the file's own world
space, in the positive direction, so that the sample ``values[i, j, k]`` sits
at the world point ``origin + (i, j, k) * spacing`` with positive spacing:

* NIfTI: scanner RAS+ (x towards the subject's Right, y to
  Anterior, z to Superior), from the affine;
* DICOM: the LPS patient coordinates of ``ImagePositionPatient`` (x to the
  Left, y to Posterior, z to Superior);
* NRRD: the declared ``space`` (for example ``left-posterior-superior``), or
  the index space scaled by ``spacings`` when there is none;
* MetaImage: the world of ``Offset`` and ``TransformMatrix`` (ITK's reading:
  the ``n`` numbers starting at ``n * a`` are the direction of array axis
  ``a``, so ``world = Offset + sum_a direction_a * spacing_a * index_a``);
* VTK: VTK's x, y, z (``vti`` with its direction matrix);
* TIFF: x along the image columns, y along the rows (downwards), z along the
  pages: a ``(pages, rows, columns)`` stack becomes ``values[x, y, z]``.

A DICOM axial series therefore comes back as ``values[x, y, z]`` (columns,
rows, slices), not in the ``(slice, row, column)`` order of its pixel arrays.

An orientation whose index axes are a permutation of the world axes, each
possibly reversed, is handled exactly: the array is transposed and flipped (no
resampling) and the origin moved to the new first sample. A direction counts
as axis-aligned when its off-axis components are at most 1e-5 times its
length (the rounding noise of a NIfTI quaternion). Any other (oblique)
orientation raises a ``ValueError`` unless ``oblique="resample"``: the volume
is then resampled by :func:`volvis_ref.interpolate.trilinear` (bilinear in 2D)
onto an axis-aligned grid that covers the bounding box of its voxel centres,
with the smallest voxel size of the file as the spacing along every axis;
grid points outside the original volume are NaN.

When a file's samples have fewer than three dimensions (a 2D NIfTI or NRRD
image placed in 3D space), length-1 axes added for the world's extra
dimensions are dropped again if they end up last, so an image in the x-y
plane stays 2D.

Values
------
Loading always gives a Field with samples in native byte order: float64 data
stay float64; float32, float16 and integer data become float32 when float32
holds every value exactly (all 8- and 16-bit integers, wider ones whose values
lie within +-2**24), else float64 -- unless ``dtype`` says otherwise. Slopes
and intercepts (NIfTI ``scl_slope``/``scl_inter``, DICOM
``RescaleSlope``/``RescaleIntercept``, applied per slice) are applied in that
dtype. Infinite samples are rejected (they usually mean a wrong byte order or
dtype in a hand-written header).

Format notes
------------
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
``.vti`` and ``.vtk``
    Our axis ``i`` is VTK's x, ``j`` is y and ``k`` is z: VTK stores x
    fastest, so the samples are flattened in Fortran order. 1D and 2D fields
    are padded with axes of length 1 and remember their dimension in a
    field-data array ``volvis_ndim``. Only point data with one component is
    read (the active scalars, else the first array).
``.nii``/``.nii.gz``
    4D files are accepted when their extra axes have length 1. The field's
    name is the file's stem (NIfTI has no field for it).
``.nrrd``/``.nhdr``
    Axes whose ``space directions`` entry is ``none`` (vector, list or time
    axes) must have length 1. The name is the ``content`` field, if any.
``.mha``/``.mhd``
    A text header (``Key = Value`` lines up to ``ElementDataFile``) followed
    by the data (``ElementDataFile = LOCAL``) or naming a data file next to
    the header (with ``HeaderSize`` bytes to skip, ``-1`` for "the data are
    the last bytes"). Binary data only; ``ElementType`` ``MET_UCHAR``,
    ``MET_CHAR``, ``MET_SHORT``, ``MET_USHORT``, ``MET_INT``, ``MET_UINT``,
    ``MET_LONG_LONG``, ``MET_ULONG_LONG``, ``MET_FLOAT``, ``MET_DOUBLE``; byte
    order from ``BinaryDataByteOrderMSB`` (or ``ElementByteOrderMSB``);
    ``CompressedData = True`` is zlib. One channel per element. Lists of
    slice files (``LIST``, ``%d`` patterns) are not supported.
    ``TransformMatrix`` is read as ITK (and so 3D Slicer) reads and writes
    it: its first ``n`` numbers are the direction of array axis 0. VTK's
    ``vtkMetaImageWriter``/``Reader`` (9.x) store the transpose (the rows of
    VTK's direction matrix); the two agree for symmetric direction matrices
    (identity, axis swaps, flips) and differ for other rotations.
DICOM folder
    Every file of the folder that pydicom recognises as DICOM (a ``DICM``
    preamble) and holds pixel data is a slice. All must belong to one series
    and share ``Rows``, ``Columns``, ``PixelSpacing`` and
    ``ImageOrientationPatient``. Slices are sorted by their position along
    the slice normal ``n = row cosines x column cosines``; the slice spacing
    is the step between those positions, which must be even (within 1e-3 of
    the mean step, relative); in-plane spacing is ``PixelSpacing`` (row
    spacing, column spacing). Before orientation the volume is
    ``(slice, row, column)``, with steps ``n * step``, ``column_cosines *
    row_spacing`` and ``row_cosines * column_spacing``, and origin the
    ``ImagePositionPatient`` of the first slice. Multi-frame files are not
    supported. The name is the folder's name.
``.tif``/``.tiff``
    The first series of the file; axes of length 1 are dropped, and what
    remains must be pages (``Z``, ``I`` or ``Q``), rows and columns: several
    channels, frames or samples per pixel raise a ``ValueError``. Spacing
    comes from ImageJ metadata only (``spacing`` for z, the X/YResolution
    tags, pixels per unit, for x and y); files without ImageJ metadata get
    spacing 1 (the resolution tags of other writers are usually a print
    resolution). Origin 0. A folder of single-page files is stacked in the
    natural order of the file names (``img2`` before ``img10``), with the
    spacing of its first file.

A ``.npy`` file and a ``.raw`` file with the same stem would share
``<stem>.json``; give them different stems.
"""

from __future__ import annotations

import importlib
import json
import os
import re
import zlib
from pathlib import Path

import numpy as np

from volvis_ref import _geometry
from volvis_ref._mesh_io import SUPPORTED_MESH_EXTENSIONS, load_mesh, save_mesh
from volvis_ref._validate import as_array, as_choice, as_float_dtype, as_vector, describe
from volvis_ref.field import NDIM_KEY, Field

__all__ = ["load_volume", "save_volume", "load_mesh", "save_mesh", "SUPPORTED_EXTENSIONS",
           "WRITABLE_EXTENSIONS", "SUPPORTED_MESH_EXTENSIONS"]

#: Extensions understood by :func:`load_volume` (a folder is a DICOM series
#: or a TIFF stack).
SUPPORTED_EXTENSIONS = (".npy", ".raw", ".vti", ".vtk", ".nii", ".nii.gz", ".nrrd", ".nhdr",
                        ".mha", ".mhd", ".tif", ".tiff")
#: Extensions :func:`save_volume` writes.
WRITABLE_EXTENSIONS = (".npy", ".raw", ".vti", ".nrrd", ".nii", ".nii.gz")

_EXTRA_HINT = 'pip install "volvis[io]"'
#: Off-axis components up to this fraction of a direction's length count as zero.
_ALIGNED_TOL = 1e-5
_TIFF_SUFFIXES = (".tif", ".tiff")


def _path(path, name="path") -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{name} must be a str or os.PathLike, got {describe(path)}")
    return Path(path)


def _suffix(path: Path) -> str:
    name = path.name.lower()
    return ".nii.gz" if name.endswith(".nii.gz") else path.suffix.lower()


def _stem(path: Path) -> str:
    return path.name[: -len(".nii.gz")] if path.name.lower().endswith(".nii.gz") else path.stem


def _extension(path: Path, allowed=SUPPORTED_EXTENSIONS, verb="read") -> str:
    ext = _suffix(path)
    if ext not in allowed:
        folder = " (or a folder holding a DICOM series or TIFF slices)" if verb == "read" else ""
        raise ValueError(
            f"{path}: unknown extension {ext or path.suffix!r} for {verb}ing; supported "
            f"extensions are {', '.join(allowed)}{folder}")
    return ext


def _sidecar(path: Path) -> Path:
    return path.with_suffix(".json")


def _require(module: str, what: str):
    """Import an optional dependency, or say which extra installs it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        package = {"nrrd": "pynrrd"}.get(module, module)
        raise ImportError(
            f"{what} files need the optional package {package!r}; install the io extra: "
            f"{_EXTRA_HINT}") from None


class _Volume:
    """What a format reader found: samples, geometry and scaling, before conversion.

    ``matrix[:, a]`` is the world step of array axis ``a`` (its direction
    times its spacing), ``origin`` the world point of the first sample;
    ``data_ndim`` the number of axes the file's samples really have (padded
    length-1 axes beyond it may be dropped after orientation).
    """

    __slots__ = ("values", "matrix", "origin", "slope", "inter", "name", "data_ndim")

    def __init__(self, values, matrix=None, origin=None, *, slope=1.0, inter=0.0, name=None,
                 data_ndim=None):
        nd = values.ndim
        self.values = values
        self.matrix = np.eye(nd) if matrix is None else np.asarray(matrix, dtype=np.float64)
        self.origin = np.zeros(nd) if origin is None else np.asarray(origin, dtype=np.float64)
        self.slope = float(slope)
        self.inter = float(inter)
        self.name = name
        self.data_ndim = nd if data_ndim is None else data_ndim


# --------------------------------------------------------------------------- loading
def load_volume(path, *, header=None, dtype=None, name=None, oblique="refuse") -> Field:
    """Read a scalar field from a volume file or a folder of slices.

    Parameters
    ----------
    path : str or os.PathLike
        The file, whose extension chooses the format (see the module notes
        for the list), or a folder holding a DICOM series or single-page TIFF
        files.
    header : dict or str or os.PathLike, optional
        For ``.raw`` only: the header as a dict, or the path of a JSON header
        file. Default: ``<stem>.json`` next to the raw file.
    dtype : None, float32 or float64
        dtype of the returned samples. None keeps float64, and gives float32
        for float32 and integer data where float32 is exact (see the module
        notes).
    name : str, optional
        Name of the field; default the name stored with the file, else the
        file's stem (the folder's name for a series).
    oblique : {"refuse", "resample"}
        What to do with a volume whose axes are not aligned with the world
        axes (up to permutation and reversal): ``"refuse"`` raises a
        ``ValueError``; ``"resample"`` interpolates it trilinearly onto an
        axis-aligned grid covering its bounding box (NaN outside the volume).

    Returns
    -------
    Field
        Samples in native byte order, indexed ``[i, j, k]`` along the file's
        world axes: ``values[i, j, k]`` sits at ``origin + (i, j, k) *
        spacing`` (module notes, "Axis order").

    Raises
    ------
    FileNotFoundError
        The file, the raw file's header or a data file named by a header does
        not exist.
    ImportError
        The package that reads the format is not installed (the message names
        the ``volvis[io]`` extra).
    ValueError
        Unknown extension; a header with missing keys or values of the wrong
        type; data whose size does not match the header (the message gives
        both byte counts where they are known); a folder without DICOM or
        TIFF files, or a DICOM series with mixed series, inconsistent slice
        sizes or uneven spacing; an oblique orientation with
        ``oblique="refuse"``; data that are not a 1-3 dimensional array of
        real numbers, or contain infinities. Every message names the path.

    Examples
    --------
    >>> ct = load_volume("ct_series/")                  # doctest: +SKIP
    >>> mri = load_volume("t1.nii.gz", oblique="resample")  # doctest: +SKIP
    """
    path = _path(path)
    out_dtype = as_float_dtype(dtype, allow_none=True)
    if name is not None and not isinstance(name, str):
        raise TypeError(f"name must be a str or None, got {describe(name)}")
    oblique = as_choice(oblique, ("refuse", "resample"), name="oblique")
    if path.is_dir():
        if header is not None:
            raise ValueError(f"header is only used for .raw files, got it for the folder {path}")
        tiffs = _tiff_files(path)
        if tiffs and not _has_dicom_file(path):
            vol = _load_tiff_folder(path, tiffs)
        else:
            vol = _load_dicom(path)
    else:
        if not path.exists() and not path.suffix:
            raise FileNotFoundError(f"{path}: no such file or folder")
        ext = _extension(path)
        if header is not None and ext != ".raw":
            raise ValueError(f"header is only used for .raw files, got it for {path}")
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such file")
        vol = _READERS[ext](path, header) if ext == ".raw" else _READERS[ext](path)
    return _finish(vol, path, out_dtype, name, oblique)


def _finish(vol: _Volume, path: Path, out_dtype, name, oblique) -> Field:
    values = vol.values
    if values.dtype.kind not in "biuf" or values.dtype.names is not None:
        raise ValueError(f"{path}: samples must be real numbers, got dtype {values.dtype}")
    if not 1 <= values.ndim <= 3:
        raise ValueError(
            f"{path}: expected a 1, 2 or 3 dimensional array, got shape {values.shape}")
    if values.size == 0:
        raise ValueError(f"{path}: the volume has no samples (shape {values.shape})")
    values, spacing, origin = _orient(values, vol.matrix, vol.origin, path, oblique)
    if values is None:  # oblique, to be resampled: interpolate the converted samples
        converted = _to_float(vol.values, vol.slope, vol.inter, out_dtype)
        _check_finite(converted, path)
        values, spacing, origin = _resample_oblique(converted, vol.matrix, vol.origin, path)
    else:  # transposed/flipped views of the file's samples: one C-order copy, converted
        while values.ndim > vol.data_ndim and values.shape[-1] == 1:
            values, spacing, origin = values[..., 0], spacing[:-1], origin[:-1]
        values = _to_float(values, vol.slope, vol.inter, out_dtype)
        _check_finite(values, path)
    label = name if name is not None else (vol.name or _stem(path))
    try:
        return Field._wrap(values, spacing=spacing, origin=origin, name=label)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: {exc}") from None


def _check_finite(values: np.ndarray, path) -> None:
    if np.isinf(values).any():
        raise ValueError(
            f"{path}: the samples contain infinite values; if the file is a raw dump, "
            "check the byte order and dtype in its header")


def _float_dtype(values: np.ndarray) -> np.dtype:
    """float32 where it holds every sample exactly, else float64."""
    if values.dtype.kind == "f" and values.dtype.itemsize >= 8:
        return np.dtype(np.float64)
    if values.dtype.kind == "f" or values.dtype.itemsize <= 2:
        return np.dtype(np.float32)
    limit = 2 ** 24
    if int(values.min()) >= -limit and int(values.max()) <= limit:
        return np.dtype(np.float32)
    return np.dtype(np.float64)


def _to_float(values: np.ndarray, slope: float, inter: float, out_dtype) -> np.ndarray:
    """A new C-contiguous, native float array of ``values * slope + inter``."""
    target = out_dtype if out_dtype is not None else _float_dtype(values)
    out = values.astype(target, order="C")
    if slope != 1.0:
        out *= target.type(slope)
    if inter != 0.0:
        out += target.type(inter)
    return out


# --------------------------------------------------------------------------- orientation
def _orient(values: np.ndarray, matrix: np.ndarray, origin: np.ndarray, path: Path, oblique: str):
    """Transpose and flip ``values`` so that axis ``a`` runs along world axis ``a``.

    Returns ``(values, spacing, origin)`` with views of ``values`` where the
    orientation is a signed permutation, ``(None, None, None)`` for an oblique
    one that ``oblique="resample"`` lets through.
    """
    nd = values.ndim
    m = np.asarray(matrix, dtype=np.float64)
    if m.shape != (nd, nd) or not np.all(np.isfinite(m)) or not np.all(np.isfinite(origin)):
        raise ValueError(f"{path}: the header's axis directions or origin are missing or not "
                         f"finite (directions {m.tolist()}, origin {np.asarray(origin).tolist()})")
    lengths = np.linalg.norm(m, axis=0)
    if np.any(lengths == 0) or abs(np.linalg.det(m)) <= 1e-12 * np.prod(lengths):
        raise ValueError(f"{path}: the axis directions {m.tolist()} are degenerate (zero length "
                         "or not independent)")
    dominant = np.argmax(np.abs(m), axis=0)
    off_axis = np.abs(m).copy()
    off_axis[dominant, np.arange(nd)] = 0.0
    aligned = (len(set(dominant.tolist())) == nd
               and np.all(off_axis.max(axis=0) <= _ALIGNED_TOL * lengths))
    if not aligned:
        if oblique == "refuse":
            raise ValueError(
                f"{path}: the volume is oblique (axis directions {np.round(m, 6).tolist()} are "
                "not a permutation of the world axes); pass oblique=\"resample\" to resample "
                "it onto an axis-aligned grid")
        return None, None, None
    steps = m[dominant, np.arange(nd)]
    flips = steps < 0
    first = np.where(flips, np.asarray(values.shape) - 1, 0)
    new_origin = np.asarray(origin, dtype=np.float64) + m @ first
    out = values[tuple(slice(None, None, -1) if f else slice(None) for f in flips)]
    perm = np.empty(nd, dtype=np.int64)
    perm[dominant] = np.arange(nd)
    return out.transpose(perm), np.abs(steps)[perm], new_origin


def _resample_oblique(values: np.ndarray, m: np.ndarray, origin, path: Path):
    from volvis_ref.interpolate import bilinear, trilinear

    nd = values.ndim
    shape = np.asarray(values.shape)
    if np.any(shape < 2):
        raise ValueError(f"{path}: cannot resample an oblique volume of shape {tuple(shape)}; "
                         "every axis needs at least 2 samples")
    corners = np.array(np.meshgrid(*[[0, n - 1] for n in shape], indexing="ij"))
    corners = corners.reshape(nd, -1)
    world = np.asarray(origin, dtype=np.float64)[:, None] + m @ corners
    low, high = world.min(axis=1), world.max(axis=1)
    step = float(np.linalg.norm(m, axis=0).min())
    out_shape = tuple(int(s) for s in np.floor((high - low) / step * (1 + 1e-12)) + 1)
    to_index = np.linalg.inv(m)
    sample = trilinear if nd == 3 else bilinear  # a 1D direction is always axis-aligned
    out = np.empty(out_shape, dtype=np.float64)
    axes = [low[a] + np.arange(n) * step for a, n in enumerate(out_shape)]
    for i0 in range(out_shape[0]):  # one slab of the output at a time bounds the memory
        grid = np.meshgrid(axes[0][i0:i0 + 1], *axes[1:], indexing="ij")
        points = np.stack([g.ravel() for g in grid], axis=1)
        index = (points - np.asarray(origin)) @ to_index.T
        out[i0] = sample(values, index, spacing=np.ones(nd), origin=np.zeros(nd),
                         fill_value=np.nan).reshape(out_shape[1:])
    return out.astype(values.dtype, copy=False), np.full(nd, step), low


def _complete_directions(m: np.ndarray) -> np.ndarray:
    """Extend a (space_dim, k) set of axis steps with unit normals to a square matrix."""
    dim, k = m.shape
    if k == dim:
        return m
    _, _, vt = np.linalg.svd(m.T)
    extra = vt[k:].T.copy()
    for c in range(extra.shape[1]):  # each new axis points into the positive half-space
        big = np.argmax(np.abs(extra[:, c]))
        extra[np.abs(extra[:, c]) < 1e-12, c] = 0.0
        if extra[big, c] < 0:
            extra[:, c] = -extra[:, c]
    return np.concatenate([m, extra], axis=1)


# --------------------------------------------------------------------------- npy and raw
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


def _volume_from_meta(values: np.ndarray, meta: dict, where) -> _Volume:
    """A volume on an axis-aligned grid described by a sidecar or raw header."""
    nd = values.ndim
    if not 1 <= nd <= 3:
        return _Volume(values)  # rejected with the path in _finish
    try:
        spacing = (np.ones(nd) if "spacing" not in meta
                   else as_vector(meta["spacing"], nd, name="spacing", positive=True))
        origin = (np.zeros(nd) if "origin" not in meta
                  else as_vector(meta["origin"], nd, name="origin"))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None
    return _Volume(values, np.diag(spacing), origin, name=meta.get("name"))


def _load_npy(path: Path) -> _Volume:
    try:
        values = np.load(path, allow_pickle=False)
    except ValueError as exc:
        raise ValueError(f"{path}: cannot read as a .npy array ({exc})") from None
    if not isinstance(values, np.ndarray):
        raise ValueError(f"{path}: expected a single array, got {type(values).__name__}")
    side = _sidecar(path)
    meta = _meta(_read_json(side, "sidecar"), side, ndim=values.ndim) if side.is_file() else {}
    return _volume_from_meta(values, meta, side)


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
        raise ValueError(
            f"{where}: the header is missing the key(s) {', '.join(map(repr, missing))}")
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
    return tuple(shape), dt, order, meta, where


def _check_size(path, actual: int, expected: int, what: str) -> None:
    if actual != expected:
        word = "truncated" if actual < expected else "too long"
        raise ValueError(
            f"{path}: file is {word}: the header ({what}) needs {expected} bytes, "
            f"the file has {actual} bytes")


def _load_raw(path: Path, header) -> _Volume:
    shape, dt, order, meta, where = _raw_header(path, header)
    expected = int(np.prod(shape)) * dt.itemsize
    _check_size(path, path.stat().st_size, expected, f"shape {list(shape)}, dtype {dt.str}")
    flat = np.fromfile(path, dtype=dt)
    return _volume_from_meta(flat.reshape(shape, order=order), meta, where)


# --------------------------------------------------------------------------- VTK
def _load_vtk_image(path: Path) -> _Volume:
    import pyvista as pv

    try:
        img = pv.read(path)
    except Exception as exc:  # noqa: BLE001 - VTK raises several exception types for bad files
        raise ValueError(f"{path}: cannot read as VTK image data ({exc})") from None
    if not isinstance(img, pv.ImageData):
        raise ValueError(f"{path}: expected VTK image data (STRUCTURED_POINTS), got "
                         f"{type(img).__name__}")
    arrays = list(img.point_data.keys())
    if not arrays:
        raise ValueError(f"{path}: the image has no point data (cell data is not supported)")
    key = img.point_data.active_scalars_name or arrays[0]
    flat = np.array(img.point_data[key], copy=True)
    if flat.ndim != 1:
        raise ValueError(
            f"{path}: expected one scalar per point, got an array of shape {flat.shape}")
    dims = tuple(int(d) for d in img.dimensions)
    if flat.size != int(np.prod(dims)):
        raise ValueError(f"{path}: {flat.size} point values for dimensions {dims}")
    values = flat.reshape(dims, order="F")
    direction = np.asarray(img.direction_matrix, dtype=np.float64)
    matrix = direction * np.asarray(img.spacing, dtype=np.float64)[None, :]
    first = np.asarray(img.extent[::2], dtype=np.float64)  # an extent may start anywhere
    origin = np.asarray(img.origin, dtype=np.float64) + matrix @ first
    if NDIM_KEY in img.field_data.keys():
        ndim = int(np.asarray(img.field_data[NDIM_KEY]).ravel()[0])
        if ndim not in (1, 2, 3) or any(d != 1 for d in dims[ndim:]):
            raise ValueError(f"{path}: inconsistent {NDIM_KEY} {ndim} for dimensions {dims}")
        if ndim < 3:
            if not np.array_equal(direction, np.eye(3)):
                raise ValueError(f"{path}: a {ndim}D field with a rotated direction matrix")
            values = values.reshape(dims[:ndim], order="F")
            matrix, origin = matrix[:ndim, :ndim], origin[:ndim]
    return _Volume(values, matrix, origin, name=key if key != "values" else None)


# --------------------------------------------------------------------------- NIfTI
def _load_nifti(path: Path) -> _Volume:
    nib = _require("nibabel", "NIfTI")
    try:
        img = nib.load(str(path), mmap=False)
        if not isinstance(img, (nib.Nifti1Image, nib.Nifti2Image)):
            raise ValueError(f"not a NIfTI image but {type(img).__name__}")
        proxy = img.dataobj
        raw = np.asanyarray(proxy.get_unscaled())
        slope, inter = float(proxy.slope), float(proxy.inter)
        affine = np.asarray(img.affine, dtype=np.float64)
    except Exception as exc:  # noqa: BLE001 - nibabel, gzip and numpy raise many kinds
        raise ValueError(f"{path}: cannot read as NIfTI ({type(exc).__name__}: {exc})") from None
    while raw.ndim > 3 and raw.shape[-1] == 1:
        raw = raw[..., 0]
    if raw.ndim > 3:
        raise ValueError(f"{path}: a {raw.ndim}D NIfTI image of shape {raw.shape}; only 1-3 "
                         "dimensional volumes (or 4D with one volume) are supported")
    data_ndim = raw.ndim
    raw = raw.reshape(raw.shape + (1,) * (3 - raw.ndim))
    return _Volume(raw, affine[:3, :3], affine[:3, 3], slope=slope, inter=inter,
                   data_ndim=data_ndim)


# --------------------------------------------------------------------------- NRRD
def _load_nrrd(path: Path) -> _Volume:
    nrrd = _require("nrrd", "NRRD")
    try:
        data, head = nrrd.read(str(path), index_order="F")
    except FileNotFoundError as exc:
        raise FileNotFoundError(f"{path}: the data file {exc.filename or ''} named by the "
                                "header does not exist") from None
    except Exception as exc:  # noqa: BLE001 - pynrrd and numpy raise many kinds for bad files
        raise ValueError(f"{path}: cannot read as NRRD ({type(exc).__name__}: {exc})") from None
    if data.ndim == 0 or data.size == 0:
        raise ValueError(f"{path}: the NRRD file holds no samples")
    directions = head.get("space directions")
    if directions is None:
        spacings = np.asarray(head.get("spacings", np.ones(data.ndim)), dtype=np.float64)
        spacings = np.where(np.isfinite(spacings), spacings, 1.0)
        spatial = np.ones(data.ndim, dtype=bool)
        matrix = np.diag(spacings)
        space_dim = data.ndim
    else:
        directions = np.asarray(directions, dtype=np.float64)
        spatial = np.all(np.isfinite(directions), axis=1)
        matrix = directions[spatial].T
        space_dim = directions.shape[1]
    for axis in np.flatnonzero(~spatial):
        if data.shape[axis] != 1:
            kinds = head.get("kinds", ["?"] * data.ndim)
            raise ValueError(
                f"{path}: axis {axis} ({kinds[axis]}, {data.shape[axis]} entries) has no space "
                "direction; only one scalar per sample is supported")
    values = data[tuple(slice(None) if s else 0 for s in spatial)]
    if values.ndim > space_dim:
        raise ValueError(f"{path}: {values.ndim} spatial axes in a {space_dim}D space")
    origin = np.asarray(head.get("space origin", np.zeros(space_dim)), dtype=np.float64)
    data_ndim = values.ndim
    if values.ndim < space_dim:
        matrix = _complete_directions(matrix)
        values = values.reshape(values.shape + (1,) * (space_dim - values.ndim))
    content = head.get("content")
    return _Volume(values, matrix, origin, name=content if isinstance(content, str) else None,
                   data_ndim=data_ndim)


# --------------------------------------------------------------------------- MetaImage
_MET_TYPES = {
    "MET_UCHAR": "u1", "MET_CHAR": "i1", "MET_SHORT": "i2", "MET_USHORT": "u2",
    "MET_INT": "i4", "MET_UINT": "u4", "MET_LONG_LONG": "i8", "MET_ULONG_LONG": "u8",
    "MET_FLOAT": "f4", "MET_DOUBLE": "f8",
}
_MET_HEADER_LIMIT = 1 << 16


def _met_header(path: Path, blob: bytes):
    """The ``Key = Value`` lines of a MetaImage header and where they end."""
    fields: dict[str, str] = {}
    pos = 0
    while True:
        end = blob.find(b"\n", pos)
        if end < 0:
            end = len(blob)
        if pos >= len(blob) or pos > _MET_HEADER_LIMIT:
            raise ValueError(f"{path}: not a MetaImage header (no 'ElementDataFile' line)")
        try:
            line = blob[pos:end].decode("ascii").strip()
        except UnicodeDecodeError:
            raise ValueError(f"{path}: not a MetaImage header (binary bytes before "
                             "'ElementDataFile')") from None
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, sep, value = line.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"{path}: not a MetaImage header line: {line[:60]!r}")
        fields[key.strip().lower()] = value.strip()
        if key.strip().lower() == "elementdatafile":
            return fields, pos


def _met_numbers(path, fields, keys, count, kind=float, default=None):
    for key in keys:
        if key.lower() in fields:
            text = fields[key.lower()]
            try:
                values = [kind(v) for v in text.split()]
            except ValueError:
                raise ValueError(f"{path}: {key} must be {count} numbers, got {text!r}") from None
            if len(values) != count:
                raise ValueError(f"{path}: {key} must have {count} numbers, got {text!r}")
            return np.asarray(values, dtype=np.float64 if kind is float else np.int64)
    if default is None:
        raise ValueError(f"{path}: the MetaImage header has no {keys[0]}")
    return default


def _met_bool(path, fields, keys, default=False):
    for key in keys:
        if key.lower() in fields:
            text = fields[key.lower()].lower()
            if text not in ("true", "false", "1", "0"):
                raise ValueError(f"{path}: {key} must be True or False, got {text!r}")
            return text in ("true", "1")
    return default


def _load_metaimage(path: Path) -> _Volume:
    with open(path, "rb") as fh:
        blob = fh.read()
    fields, data_start = _met_header(path, blob)
    kind = fields.get("objecttype", "Image")
    if kind.lower() != "image":
        raise ValueError(f"{path}: ObjectType is {kind!r}, expected Image")
    try:
        ndims = int(fields["ndims"])
    except KeyError:
        raise ValueError(f"{path}: the MetaImage header has no NDims") from None
    except ValueError:
        raise ValueError(f"{path}: NDims must be an integer, got {fields['ndims']!r}") from None
    if not 1 <= ndims <= 3:
        raise ValueError(f"{path}: NDims is {ndims}; 1, 2 or 3 dimensional images are supported")
    dims = _met_numbers(path, fields, ["DimSize"], ndims, kind=int)
    if np.any(dims < 1):
        raise ValueError(f"{path}: DimSize must be positive, got {dims.tolist()}")
    element = fields.get("elementtype")
    if element not in _MET_TYPES:
        raise ValueError(f"{path}: ElementType {element!r} is not supported; expected one of "
                         f"{', '.join(_MET_TYPES)}")
    channels = fields.get("elementnumberofchannels", "1")
    if channels != "1":
        raise ValueError(f"{path}: ElementNumberOfChannels is {channels}; only one scalar per "
                         "sample is supported")
    if not _met_bool(path, fields, ["BinaryData"], default=True):
        raise ValueError(f"{path}: ASCII MetaImage data (BinaryData = False) is not supported")
    msb = _met_bool(path, fields, ["BinaryDataByteOrderMSB", "ElementByteOrderMSB"])
    dt = np.dtype((">" if msb else "<") + _MET_TYPES[element])
    spacing = _met_numbers(path, fields, ["ElementSpacing", "ElementSize"], ndims,
                           default=np.ones(ndims))
    if np.any(~np.isfinite(spacing)) or np.any(spacing <= 0):
        raise ValueError(f"{path}: ElementSpacing must be positive, got {spacing.tolist()}")
    origin = _met_numbers(path, fields, ["Offset", "Position", "Origin"], ndims,
                          default=np.zeros(ndims))
    transform = _met_numbers(path, fields, ["TransformMatrix", "Rotation", "Orientation"],
                             ndims * ndims, default=np.eye(ndims).ravel())
    directions = transform.reshape(ndims, ndims).T  # column a: the direction of axis a
    raw = _met_data(path, fields, blob, data_start)
    expected = int(np.prod(dims)) * dt.itemsize
    what = f"DimSize {dims.tolist()}, {element}"
    if _met_bool(path, fields, ["CompressedData"]):
        size = fields.get("compresseddatasize")
        if size is not None:
            try:
                raw = raw[: int(size)]
            except ValueError:
                raise ValueError(f"{path}: CompressedDataSize must be an integer, got "
                                 f"{size!r}") from None
        try:
            raw = zlib.decompressobj(wbits=47).decompress(raw, expected + 1)
        except zlib.error as exc:
            raise ValueError(f"{path}: the compressed data are corrupt ({exc})") from None
        if len(raw) != expected:
            word = "truncated" if len(raw) < expected else "too long"
            raise ValueError(f"{path}: the compressed data are {word}: the header ({what}) "
                             f"needs {expected} bytes, they hold {len(raw)} bytes")
    else:
        at_end = fields.get("headersize", "0").strip() == "-1"  # data are the last bytes
        if at_end and fields["elementdatafile"].upper() != "LOCAL" and len(raw) > expected:
            raw = raw[len(raw) - expected:]
        _check_size(path if fields["elementdatafile"].upper() == "LOCAL"
                    else f"{path} (data {fields['elementdatafile']})", len(raw), expected, what)
    values = np.frombuffer(raw, dtype=dt).reshape(tuple(dims.tolist()), order="F")
    return _Volume(values, directions * spacing[None, :], origin)


def _met_data(path: Path, fields, blob: bytes, data_start: int) -> bytes:
    target = fields["elementdatafile"]
    if target.upper() == "LOCAL":
        return blob[data_start:]
    if target.upper().startswith("LIST") or "%" in target or len(target.split()) > 1:
        raise ValueError(f"{path}: ElementDataFile {target!r} (a list of slice files) is not "
                         "supported; only LOCAL or a single data file")
    data_path = Path(target) if Path(target).is_absolute() else path.parent / target
    if not data_path.is_file():
        raise FileNotFoundError(f"{path}: the data file {data_path} does not exist")
    skip_text = fields.get("headersize", "0")
    try:
        skip = int(skip_text)
    except ValueError:
        raise ValueError(f"{path}: HeaderSize must be an integer, got {skip_text!r}") from None
    data = data_path.read_bytes()
    return data[skip:] if skip > 0 else data


# --------------------------------------------------------------------------- DICOM
def _dicom_float(ds, keyword, where, count=None, default=None):
    value = getattr(ds, keyword, None)
    if value is None or value == "":
        if default is not None:
            return default
        raise ValueError(f"{where}: the DICOM file has no {keyword}")
    try:
        out = np.asarray([float(v) for v in value] if count else float(value), dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: {keyword} must be numbers, got {value!r}") from None
    if count and out.size != count:
        raise ValueError(f"{where}: {keyword} must have {count} numbers, got {value!r}")
    return out


def _has_dicom_file(folder: Path) -> bool:
    """Whether a file of the folder starts like DICOM (the ``DICM`` tag after 128 bytes)."""
    for file in folder.iterdir():
        if file.is_file() and file.suffix.lower() not in _TIFF_SUFFIXES:
            with open(file, "rb") as fh:
                if fh.read(132)[128:] == b"DICM":
                    return True
    return False


def _load_dicom(folder: Path) -> _Volume:
    pydicom = _require("pydicom", "DICOM")
    from pydicom.errors import InvalidDicomError

    slices = []
    for file in sorted(p for p in folder.iterdir() if p.is_file()):
        try:
            ds = pydicom.dcmread(file)
        except InvalidDicomError:
            continue  # not a DICOM file: notes, thumbnails, .DS_Store
        except Exception as exc:  # noqa: BLE001 - pydicom raises many kinds for broken files
            raise ValueError(
                f"{file}: cannot read as DICOM ({type(exc).__name__}: {exc})") from None
        if "PixelData" in ds:
            slices.append((file, ds))
    if not slices:
        raise ValueError(f"{folder}: no DICOM image files (nor .tif/.tiff files) in this folder")
    series = {}
    for file, ds in slices:
        series.setdefault(str(getattr(ds, "SeriesInstanceUID", "")), []).append(file.name)
    if len(series) > 1:
        parts = "; ".join(f"{uid or '(none)'}: {len(names)} files, e.g. {names[0]}"
                          for uid, names in series.items())
        raise ValueError(f"{folder}: mixed series: the folder holds {len(series)} DICOM series "
                         f"({parts}); put each series in its own folder")
    first_file, first = slices[0]
    rows, cols = int(first.Rows), int(first.Columns)
    orientation = _dicom_float(first, "ImageOrientationPatient", first_file, 6)
    pixel = _dicom_float(first, "PixelSpacing", first_file, 2)
    positions, stack, slopes, inters = [], [], [], []
    for file, ds in slices:
        if int(getattr(ds, "NumberOfFrames", 1) or 1) != 1:
            raise ValueError(f"{file}: multi-frame DICOM files are not supported")
        if int(getattr(ds, "SamplesPerPixel", 1)) != 1:
            raise ValueError(f"{file}: colour DICOM images are not supported")
        if (int(ds.Rows), int(ds.Columns)) != (rows, cols):
            raise ValueError(f"{folder}: inconsistent slice sizes: {first_file.name} is "
                             f"{rows}x{cols}, {file.name} is {int(ds.Rows)}x{int(ds.Columns)}")
        if not np.allclose(_dicom_float(ds, "ImageOrientationPatient", file, 6), orientation,
                           atol=1e-4):
            raise ValueError(f"{folder}: inconsistent ImageOrientationPatient between "
                             f"{first_file.name} and {file.name}")
        if not np.allclose(_dicom_float(ds, "PixelSpacing", file, 2), pixel, rtol=1e-5,
                           atol=0):
            raise ValueError(f"{folder}: inconsistent PixelSpacing between {first_file.name} "
                             f"and {file.name}")
        positions.append(_dicom_float(ds, "ImagePositionPatient", file, 3))
        slopes.append(float(_dicom_float(ds, "RescaleSlope", file, default=1.0)))
        inters.append(float(_dicom_float(ds, "RescaleIntercept", file, default=0.0)))
        try:
            stack.append(np.asarray(ds.pixel_array))
        except Exception as exc:  # noqa: BLE001 - each pixel-data handler raises its own kinds
            raise ValueError(f"{file}: cannot decode the pixel data "
                             f"({type(exc).__name__}: {exc})") from None
        if stack[-1].shape != (rows, cols):
            raise ValueError(f"{file}: pixel data of shape {stack[-1].shape}, expected "
                             f"({rows}, {cols})")
    row_dir, col_dir = orientation[:3], orientation[3:]
    normal = np.cross(row_dir, col_dir)
    if not np.isclose(np.linalg.norm(normal), 1.0, atol=1e-3):
        raise ValueError(f"{first_file}: ImageOrientationPatient {orientation.tolist()} is not "
                         "two orthogonal unit vectors")
    positions = np.asarray(positions)
    along = positions @ normal
    order = np.argsort(along, kind="stable")
    along, positions = along[order], positions[order]
    names = [slices[i][0].name for i in order]
    in_plane = positions - along[:, None] * normal[None, :]
    if np.max(np.linalg.norm(in_plane - in_plane[0], axis=1)) > 1e-3 * max(pixel.max(), 1.0):
        raise ValueError(f"{folder}: the slices do not line up along the slice normal "
                         f"{normal.tolist()} (ImagePositionPatient moves within the plane)")
    if len(slices) > 1:
        steps = np.diff(along)
        if np.any(steps <= 1e-6 * max(abs(along).max(), 1.0)):
            k = int(np.argmin(steps))
            raise ValueError(f"{folder}: two slices at the same position: {names[k]} and "
                             f"{names[k + 1]}")
        step = float(steps.mean())
        if np.max(np.abs(steps - step)) > 1e-3 * step:
            raise ValueError(f"{folder}: uneven slice spacing: steps between consecutive slices "
                             f"range from {steps.min():g} to {steps.max():g} mm "
                             "(missing or duplicated slices?)")
    else:
        step = float(_dicom_float(first, "SpacingBetweenSlices", first_file,
                                  default=_dicom_float(first, "SliceThickness", first_file,
                                                       default=1.0)))
    raw = np.stack([stack[i] for i in order])
    slopes, inters = np.asarray(slopes)[order], np.asarray(inters)[order]
    slope, inter = 1.0, 0.0
    if np.all(slopes == slopes[0]) and np.all(inters == inters[0]):
        slope, inter = slopes[0], inters[0]
    else:
        target = np.dtype(np.float64) if raw.dtype == np.float64 else np.dtype(np.float32)
        raw = (raw.astype(target) * slopes[:, None, None].astype(target)
               + inters[:, None, None].astype(target))
    matrix = np.stack([normal * step, col_dir * pixel[0], row_dir * pixel[1]], axis=1)
    return _Volume(raw, matrix, positions[0], slope=slope, inter=inter, name=folder.name)


# --------------------------------------------------------------------------- TIFF
def _natural_key(path: Path):
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", path.name)]


def _tiff_files(folder: Path) -> list:
    files = [p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in _TIFF_SUFFIXES]
    return sorted(files, key=_natural_key)


def _tiff_read(path: Path, tifffile):
    """(samples as (pages, rows, columns) or (rows, columns), spacing (z, y, x))."""
    try:
        with tifffile.TiffFile(path) as tif:
            series = tif.series[0]
            data = series.asarray()
            axes = series.axes
            imagej = tif.imagej_metadata
            tags = tif.pages[0].tags
            resolution = [tags[k].value if k in tags else None
                          for k in ("YResolution", "XResolution")]
    except Exception as exc:  # noqa: BLE001 - tifffile raises many kinds for bad files
        raise ValueError(f"{path}: cannot read as TIFF ({type(exc).__name__}: {exc})") from None
    keep = []
    for axis, (letter, n) in enumerate(zip(axes, data.shape)):
        if letter in "YX":
            keep.append(axis)
        elif n != 1:
            if letter not in "ZIQ" or any(axes[k] in "ZIQ" for k in keep):
                what = {"C": "channels", "T": "time points", "S": "samples per pixel (colour)"}
                raise ValueError(f"{path}: the image has {n} {what.get(letter, letter)} (axes "
                                 f"{axes!r}, shape {data.shape}); only one scalar volume is "
                                 "supported")
            keep.append(axis)
    data = data.reshape(tuple(data.shape[k] for k in keep))
    spacing = np.ones(3)
    if imagej is not None:
        z = imagej.get("spacing", 1.0)
        spacing[0] = float(z) if isinstance(z, (int, float)) and z > 0 else 1.0
        for a, value in zip((1, 2), resolution):
            if value is not None and value[0] > 0 and value[1] > 0:
                spacing[a] = value[1] / value[0]
    return data, spacing


def _tiff_volume(data: np.ndarray, spacing: np.ndarray, name=None) -> _Volume:
    if data.ndim == 3:
        return _Volume(data.transpose(2, 1, 0), np.diag(spacing[::-1]), name=name)
    return _Volume(data.transpose(1, 0), np.diag(spacing[:0:-1]), name=name)


def _load_tiff(path: Path) -> _Volume:
    tifffile = _require("tifffile", "TIFF")
    return _tiff_volume(*_tiff_read(path, tifffile))


def _load_tiff_folder(folder: Path, files: list) -> _Volume:
    tifffile = _require("tifffile", "TIFF")
    pages, spacing = [], None
    for file in files:
        data, sp = _tiff_read(file, tifffile)
        if data.ndim != 2:
            raise ValueError(f"{file}: a folder of TIFF slices needs single-page files, this one "
                             f"has shape {data.shape}")
        if pages and (data.shape != pages[0].shape or data.dtype != pages[0].dtype):
            raise ValueError(f"{folder}: inconsistent slice sizes: {files[0].name} is "
                             f"{pages[0].shape} {pages[0].dtype}, {file.name} is {data.shape} "
                             f"{data.dtype}")
        pages.append(data)
        spacing = sp if spacing is None else spacing
    return _tiff_volume(np.stack(pages), spacing, name=folder.name)


_READERS = {
    ".npy": _load_npy, ".raw": _load_raw, ".vti": _load_vtk_image, ".vtk": _load_vtk_image,
    ".nii": _load_nifti, ".nii.gz": _load_nifti, ".nrrd": _load_nrrd, ".nhdr": _load_nrrd,
    ".mha": _load_metaimage, ".mhd": _load_metaimage, ".tif": _load_tiff, ".tiff": _load_tiff,
}


# --------------------------------------------------------------------------- saving
_SPACES = {"LPS": "left-posterior-superior", "RAS": "right-anterior-superior"}


def save_volume(path, field_or_array, *, spacing=None, origin=None, space=None) -> Path:
    """Write a scalar field to a ``.npy``, ``.raw``, ``.vti``, ``.nrrd`` or NIfTI file.

    Parameters
    ----------
    path : str or os.PathLike
        The file; its extension chooses the format (:data:`WRITABLE_EXTENSIONS`).
        ``.npy`` also writes the sidecar ``<stem>.json``, ``.raw`` its header
        ``<stem>.json`` (overwriting either).
    field_or_array : Field or (n0[, n1[, n2]]) array_like of real numbers
        The samples, ``values[i, j, k]`` at ``origin + (i, j, k) * spacing``.
        An array keeps its dtype (and, for ``.raw``, its byte order: a
        big-endian array gives a big-endian file and a ``">..."`` dtype in the
        header); NRRD and NIfTI get native byte order, booleans as uint8, and
        NIfTI 64-bit integers as int32 when they fit, else float64. NaN is
        written as is; infinity is rejected.
    spacing, origin : float or (ndim,) array_like of float, optional
        Geometry to store; default the field's own, or ones and zeros for an
        array.
    space : {None, "LPS", "RAS"}
        The world the coordinates are in, for NRRD and NIfTI only. NRRD writes
        it as its ``space`` (default ``"LPS"``, ``left-posterior-superior``,
        what DICOM, 3D Slicer and ITK use; a 1D or 2D field gets a plain
        ``space dimension`` instead). NIfTI is always RAS (default): with
        ``"LPS"`` the x and y rows of the affine are negated, so the file
        places every sample at the same anatomical point.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ValueError
        Unknown or read-only extension (nothing is written), bad samples or
        geometry, ``space`` given for a format without one.
    FileNotFoundError
        The target folder does not exist.
    ImportError
        pynrrd is not installed (the message names the ``volvis[io]`` extra).

    Notes
    -----
    NRRD files carry ``space``, ``space directions`` (diagonal, the spacing)
    and ``space origin``, gzip-encoded, with the field's name as
    ``content``; NIfTI files carry the affine ``diag(spacing)`` plus
    ``origin`` as both sform and qform (code 1, scanner), without a name.
    """
    path = _path(path)
    ext = _extension(path, WRITABLE_EXTENSIONS, verb="writ")
    if space is not None:
        space = as_choice(space, tuple(_SPACES), name="space")
        if ext not in (".nrrd", ".nii", ".nii.gz"):
            raise ValueError(f"space is only used for .nrrd and NIfTI files, got it for {path}")
    if not isinstance(field_or_array, Field):
        as_array(field_or_array, name="field_or_array", ndim=(1, 2, 3), dtype=None,
                 allow_nan=True)
    # the samples keep their dtype (uint8 is written as uint8); where they sit is
    # decided as everywhere else (a Field's own geometry, which an explicit one must match)
    samples = _geometry.place(field_or_array, spacing=spacing, origin=origin,
                              name="field_or_array", func="save_volume")
    values, spacing, origin = samples.values, samples.spacing, samples.origin
    name = field_or_array.name if isinstance(field_or_array, Field) else ""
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
    elif ext == ".vti":
        _save_vti(path, values, spacing, origin, name or "values")
    elif ext == ".nrrd":
        _save_nrrd(path, values, spacing, origin, name, space or "LPS")
    else:
        _save_nifti(path, values, spacing, origin, space or "RAS")
    return path


def _write_json(path: Path, data: dict) -> None:
    lines = [f" {json.dumps(key)}: {json.dumps(value)}" for key, value in data.items()]
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("{\n" + ",\n".join(lines) + "\n}\n")


def _native(values: np.ndarray) -> np.ndarray:
    if values.dtype.byteorder not in "=|":
        values = values.astype(values.dtype.newbyteorder("="))
    if values.dtype == np.bool_:
        values = values.astype(np.uint8)
    if values.dtype == np.float16:
        values = values.astype(np.float32)
    return values


def _save_vti(path: Path, values: np.ndarray, spacing, origin, name: str) -> None:
    import pyvista as pv

    nd = values.ndim
    values = _native(values)
    dims = tuple(values.shape) + (1,) * (3 - nd)
    img = pv.ImageData(dimensions=dims,
                       spacing=tuple(spacing.tolist()) + (1.0,) * (3 - nd),
                       origin=tuple(origin.tolist()) + (0.0,) * (3 - nd))
    img.point_data[name] = values.reshape(dims).ravel(order="F")
    img.point_data.active_scalars_name = name
    img.field_data[NDIM_KEY] = np.array([nd], dtype=np.int64)
    img.save(path)


def _save_nrrd(path: Path, values: np.ndarray, spacing, origin, name: str, space: str) -> None:
    nrrd = _require("nrrd", "NRRD")
    nd = values.ndim
    head = {"space directions": np.diag(spacing), "space origin": np.asarray(origin),
            "kinds": ["domain"] * nd, "encoding": "gzip"}
    if nd == 3:
        head["space"] = _SPACES[space]
    else:
        head["space dimension"] = nd
    if name:
        head["content"] = name
    nrrd.write(str(path), np.asfortranarray(_native(values)), head, index_order="F")


def _save_nifti(path: Path, values: np.ndarray, spacing, origin, space: str) -> None:
    nib = _require("nibabel", "NIfTI")
    nd = values.ndim
    arr = _native(values)
    if arr.dtype.kind in "iu" and arr.dtype.itemsize == 8:
        info = np.iinfo(np.int32)
        fits = arr.size == 0 or (int(arr.min()) >= info.min and int(arr.max()) <= info.max)
        arr = arr.astype(np.int32 if fits else np.float64)
    affine = np.eye(4)
    affine[:nd, :nd] = np.diag(spacing)
    affine[:nd, 3] = origin
    if space == "LPS":
        affine[:2] *= -1.0
    img = nib.Nifti1Image(np.ascontiguousarray(arr), affine)
    img.set_sform(affine, code=1)
    img.set_qform(affine, code=1)
    nib.save(img, str(path))
