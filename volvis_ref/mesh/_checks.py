"""Validation of a mesh's vertex and face arrays: what :class:`~volvis_ref.mesh.Mesh` accepts.

Both helpers copy (a mesh never aliases its caller's arrays) and accept an
empty list or tuple as an empty mesh; errors name the parameter.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_points, describe

__all__ = ["as_vertices", "as_faces"]


def _is_empty_sequence(value) -> bool:
    return isinstance(value, (list, tuple)) and len(value) == 0


def as_vertices(value, *, name: str) -> np.ndarray:
    """(n, 3) float64 finite copy; n may be 0 (an empty mesh)."""
    if _is_empty_sequence(value):
        return np.empty((0, 3), dtype=np.float64)
    arr = as_points(value, name=name, dim=3, min_points=0)
    return np.array(arr, dtype=np.float64, order="C", copy=True)


def as_faces(value, n_vertices: int, *, name: str = "faces") -> np.ndarray:
    """(m, 3) int64 copy with every index in [0, n_vertices)."""
    if _is_empty_sequence(value):
        return np.empty((0, 3), dtype=np.int64)
    if value is None or isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be an (m, 3) array of integers, got {describe(value)}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{name} must be a rectangular (m, 3) array of integers: {exc}") from None
    if arr.dtype.kind not in "iu":
        raise TypeError(f"{name} must be an (m, 3) array of integers, got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (m, 3), got {describe(arr)}")
    if arr.size:
        lo, hi = arr.min(), arr.max()
        if lo < 0 or hi >= n_vertices:
            bad = int(np.argwhere((arr < 0) | (arr >= n_vertices))[0][0])
            raise ValueError(
                f"{name} must index vertices 0..{n_vertices - 1}; row {bad} is "
                f"{arr[bad].tolist()}"
            )
    return np.array(arr, dtype=np.int64, order="C", copy=True)
