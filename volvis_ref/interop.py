"""Point clouds to and from PyVista and Open3D.

A point cloud here is what :mod:`volvis_ref.registration` and
:mod:`volvis_ref.reconstruct` take: ``points`` (n, 3) float64 and, where there
are any, ``normals`` (n, 3) float64 with one row per point; optionally
``colors`` (n, 3) float64 RGB in [0, 1]. A
:class:`volvis_ref.grids.ScatteredPoints` of three coordinates is accepted
wherever ``points`` is. The ``from`` functions return the ``(points,
normals)`` pair that the samplers of :mod:`volvis_ref.datasets` return and
the registration and reconstruction functions take. Coordinates are passed
as they are: our ``[i, j, k]`` axes are the other library's x, y, z.

>>> from volvis_ref.datasets import sample_sphere
>>> points, normals = points_from_pyvista(points_to_pyvista(*sample_sphere(100)))
>>> points.shape, normals.shape
((100, 3), (100, 3))

Every function copies: the object returned never shares memory with the
arrays or the object passed in, so changing one does not change the other.

PyVista keeps normals in the point-data array ``"Normals"`` (set as the
active normals) and colours in ``"RGB"``. Open3D is optional (install it
with ``pip install open3d``, or the ``volvis[bench]`` extra); the Open3D
functions raise ``ImportError`` saying so when it is missing.
"""

from __future__ import annotations

import sys

import numpy as np

from volvis_ref._validate import as_points, describe

__all__ = [
    "points_to_pyvista", "points_from_pyvista", "colors_from_pyvista",
    "points_to_open3d", "points_from_open3d", "colors_from_open3d",
]

_NORMALS = "Normals"
_COLORS = "RGB"


# --------------------------------------------------------------------------- checks
def _cloud(points, *, name: str = "points") -> np.ndarray:
    """(n, 3) float64 finite copy of ``points`` (an array or ScatteredPoints)."""
    from volvis_ref.grids import ScatteredPoints

    if isinstance(points, ScatteredPoints):
        if points.ndim != 3:
            raise ValueError(f"{name} must have 3 coordinates, got a ScatteredPoints with "
                             f"{points.ndim}")
        points = points.points
    return np.array(as_points(points, name=name, dim=3, min_points=0), copy=True)


def _per_point(values, n: int, *, name: str) -> np.ndarray | None:
    """(n, 3) float64 finite copy of ``values``, or None."""
    if values is None:
        return None
    arr = np.array(as_points(values, name=name, dim=3, min_points=0), copy=True)
    if arr.shape[0] != n:
        raise ValueError(f"{name} must have one row per point ({n}), got {arr.shape[0]} rows")
    return arr


def _colors(colors, n: int) -> np.ndarray | None:
    arr = _per_point(colors, n, name="colors")
    if arr is not None and arr.size and (arr.min() < 0.0 or arr.max() > 1.0):
        raise ValueError("colors must be RGB values in [0, 1], got values in "
                         f"[{arr.min():g}, {arr.max():g}]")
    return arr


def _checked_cloud(points, normals, colors):
    """``(points, normals, colors)`` as the ``to`` functions take them, checked and copied."""
    pts = _cloud(points)
    return pts, _per_point(normals, pts.shape[0], name="normals"), _colors(colors, pts.shape[0])


def _settle_numba_threads() -> None:
    """Let numba choose its threading layer before Open3D is loaded.

    Open3D bundles its own (older) ``libtbb``. Once that library is in the
    process, numba's first parallel kernel tries it, emits a
    ``NumbaWarning`` ("The TBB threading layer requires TBB version 2021
    update 6 or later") and falls back to OpenMP. Starting numba's threads
    first makes it choose as it would without Open3D, silently.
    """
    if "open3d" in sys.modules:
        return
    try:
        from numba.np.ufunc import parallel
    except ImportError:
        return
    launch = getattr(parallel, "_launch_threads", None)
    if launch is not None:
        launch()


def _open3d():
    _settle_numba_threads()
    try:
        import open3d
    except ImportError:
        raise ImportError("this function needs Open3D, which is not installed: "
                          "pip install open3d (or pip install 'volvis[bench]')") from None
    return open3d


# --------------------------------------------------------------------------- pyvista
def points_to_pyvista(points, normals=None, *, colors=None):
    """A point cloud as a ``pyvista.PolyData`` of vertex cells.

    Parameters
    ----------
    points : (n, 3) array_like of float or ScatteredPoints
        Finite positions; ``n`` may be 0.
    normals : (n, 3) array_like of float, optional
        Finite, one per point; stored as the active normals ``"Normals"``.
    colors : (n, 3) array_like of float, optional, keyword-only
        RGB in [0, 1], stored as the float64 point array ``"RGB"`` (plot
        with ``rgb=True``).

    Returns
    -------
    pyvista.PolyData
        ``n`` points (float64 copies) and one vertex cell per point.

    Raises
    ------
    TypeError, ValueError
        Not (n, 3), non-finite values, rows that do not match, colours
        outside [0, 1].
    """
    import pyvista as pv

    pts, nrm, rgb = _checked_cloud(points, normals, colors)
    cloud = pv.PolyData(pts) if pts.shape[0] else pv.PolyData()
    if nrm is not None and pts.shape[0]:
        cloud.point_data[_NORMALS] = nrm
        cloud.GetPointData().SetActiveNormals(_NORMALS)
    if rgb is not None and pts.shape[0]:
        cloud.point_data[_COLORS] = rgb
    return cloud


def _as_dataset(dataset):
    import pyvista as pv
    from vtkmodules.vtkCommonDataModel import vtkDataSet

    if isinstance(dataset, vtkDataSet) and not isinstance(dataset, pv.DataSet):
        dataset = pv.wrap(dataset)
    if not isinstance(dataset, pv.DataSet):
        raise TypeError(f"dataset must be a pyvista dataset, got {describe(dataset)}")
    return dataset


def points_from_pyvista(dataset) -> tuple[np.ndarray, np.ndarray | None]:
    """The points of a pyvista dataset, and their normals if it has any.

    Parameters
    ----------
    dataset : pyvista.DataSet
        Any dataset (``PolyData``, a grid, ...); its points are taken, its
        cells ignored. A plain VTK dataset is wrapped.

    Returns
    -------
    points : (n, 3) float64
        A copy of ``dataset.points``.
    normals : (n, 3) float64 or None
        A copy of the active point normals, or else of the point array
        ``"Normals"``; None when there is neither.

    Raises
    ------
    TypeError
        ``dataset`` is not a dataset.
    ValueError
        Non-finite points or normals.
    """
    dataset = _as_dataset(dataset)
    pts = _cloud(np.asarray(dataset.points).reshape(-1, 3), name="dataset.points")
    array = dataset.GetPointData().GetNormals()
    key = array.GetName() if array is not None else None
    if key is None and _NORMALS in dataset.point_data.keys():
        key = _NORMALS
    if key is None:
        return pts, None
    return pts, _per_point(np.asarray(dataset.point_data[key]), pts.shape[0],
                           name=f"dataset.point_data[{key!r}]")


def colors_from_pyvista(dataset) -> np.ndarray | None:
    """(n, 3) float64 RGB in [0, 1] from the point array ``"RGB"`` (or
    ``"RGBA"``, alpha dropped), or None. uint8 colours are divided by 255."""
    dataset = _as_dataset(dataset)
    for key in (_COLORS, "RGBA"):
        if key in dataset.point_data.keys():
            arr = np.asarray(dataset.point_data[key])
            if arr.ndim != 2 or arr.shape[1] < 3:
                raise ValueError(f"dataset.point_data[{key!r}] must have 3 or 4 components, "
                                 f"got {describe(arr)}")
            rgb = arr[:, :3].astype(np.float64)
            if arr.dtype == np.uint8:
                rgb /= 255.0
            return _colors(rgb, dataset.n_points)
    return None


# --------------------------------------------------------------------------- open3d
def points_to_open3d(points, normals=None, *, colors=None):
    """A point cloud as an ``open3d.geometry.PointCloud``.

    The arguments and their checks are those of :func:`points_to_pyvista`.

    Returns
    -------
    open3d.geometry.PointCloud
        Holding copies of the arrays (Open3D stores float64).

    Raises
    ------
    ImportError
        Open3D is not installed.
    TypeError, ValueError
        As :func:`points_to_pyvista`.
    """
    pts, nrm, rgb = _checked_cloud(points, normals, colors)
    o3d = _open3d()
    vectors = o3d.utility.Vector3dVector
    cloud = o3d.geometry.PointCloud()
    cloud.points = vectors(pts)
    if nrm is not None:
        cloud.normals = vectors(nrm)
    if rgb is not None:
        cloud.colors = vectors(rgb)
    return cloud


def _as_open3d_cloud(pcd):
    o3d = _open3d()
    if not isinstance(pcd, o3d.geometry.PointCloud):
        raise TypeError(f"pcd must be an open3d.geometry.PointCloud, got {describe(pcd)}")
    return pcd


def points_from_open3d(pcd) -> tuple[np.ndarray, np.ndarray | None]:
    """The points of an ``open3d.geometry.PointCloud``, and its normals if it has any.

    Returns
    -------
    points : (n, 3) float64
        A copy (Open3D's own buffer is never exposed).
    normals : (n, 3) float64 or None
        A copy, or None when ``pcd.has_normals()`` is false.

    Raises
    ------
    ImportError
        Open3D is not installed.
    TypeError
        ``pcd`` is not a point cloud.
    ValueError
        Non-finite points or normals.
    """
    pcd = _as_open3d_cloud(pcd)
    pts = _cloud(np.asarray(pcd.points), name="pcd.points")
    if not pcd.has_normals():
        return pts, None
    return pts, _per_point(np.asarray(pcd.normals), pts.shape[0], name="pcd.normals")


def colors_from_open3d(pcd) -> np.ndarray | None:
    """(n, 3) float64 RGB in [0, 1] of a point cloud (a copy), or None."""
    pcd = _as_open3d_cloud(pcd)
    if not pcd.has_colors():
        return None
    return _colors(np.asarray(pcd.colors), len(pcd.points))
