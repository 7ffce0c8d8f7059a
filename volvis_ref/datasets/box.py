"""The exact signed distance to a box, and its gradient: a test surface with sharp edges.

Dual contouring, given this gradient, places vertices on the box's edges and
corners; the tests and benchmarks of the octree contouring measure that.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_vector

__all__ = ["box_distance"]


def box_distance(points, lo, hi, *, rotation=None):
    """Exact signed distance to a box (negative inside) and its gradient.

    The box is ``[lo, hi]`` in its own frame; with ``rotation`` (a 3 x 3
    rotation matrix ``R``) it is turned about its centre, a point ``p`` of
    space being ``centre + R q`` for ``q`` in the box's frame. The gradient is
    the unit direction of steepest increase (at a point equidistant from two
    faces inside, the one of the first axis).

    Parameters
    ----------
    points : (..., 3) array_like of float
    lo, hi : (3,) array_like of float
        Opposite corners, ``lo < hi``.
    rotation : (3, 3) array_like of float, optional

    Returns
    -------
    value : (...) float64
    gradient : (..., 3) float64
    """
    p = np.asarray(points, dtype=np.float64)
    if p.shape[-1:] != (3,):
        raise ValueError(f"points must have 3 coordinates in the last axis, got {p.shape}")
    lo = as_vector(lo, 3, name="lo")
    hi = as_vector(hi, 3, name="hi")
    if not np.all(lo < hi):
        raise ValueError(f"lo must be below hi on every axis, got lo={lo}, hi={hi}")
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    rot = np.eye(3) if rotation is None else np.asarray(rotation, dtype=np.float64)
    if rot.shape != (3, 3):
        raise ValueError(f"rotation must be a 3 x 3 matrix, got shape {rot.shape}")
    q = (p - centre) @ rot
    d = np.abs(q) - half
    dp = np.maximum(d, 0)
    norm = np.linalg.norm(dp, axis=-1, keepdims=True)
    value = norm[..., 0] + np.minimum(d.max(-1), 0)
    inside = np.zeros_like(q)
    np.put_along_axis(inside, d.argmax(-1)[..., None], 1.0, -1)
    grad = np.where((d > 0).any(-1, keepdims=True), dp / np.where(norm > 0, norm, 1.0), inside)
    return value, (grad * np.sign(q)) @ rot.T
