"""Rigid transforms: least-squares fitting (Kabsch/Umeyama), composition, errors.

A rigid transform is a ``(4, 4)`` float64 homogeneous matrix
``[[R, t], [0, 0, 0, 1]]`` with ``R`` a rotation (``RᵀR = I``, ``det R = +1``).
It maps a point ``p`` (a row of an ``(n, 3)`` array, axes in the library's
``[i, j, k]`` order) to ``R p + t``; :func:`apply_transform` applies it to
many points at once.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_array, as_points, describe

__all__ = [
    "rigid_transform",
    "apply_transform",
    "invert_transform",
    "compose",
    "rotation_angle",
    "transform_error",
    "rotation_about",
    "as_transform",
]

#: Points whose second singular value (of the centred cloud) is below this
#: fraction of the first are treated as collinear.
_COLLINEAR_RTOL = 1e-9


def as_transform(value, *, name: str = "transform", rigid_tol: float | None = 1e-6) -> np.ndarray:
    """Validate a ``(4, 4)`` rigid transform and return a float64 copy.

    Parameters
    ----------
    value : (4, 4) array_like of float
    name : str
        The parameter's name, used in error messages.
    rigid_tol : float or None
        Tolerance on ``RᵀR = I``, ``det R = 1`` and the last row ``0 0 0 1``;
        ``None`` skips the rigidity check.

    Returns
    -------
    (4, 4) float64
    """
    arr = as_array(value, name=name, ndim=2, copy=True)
    if arr.shape != (4, 4):
        raise ValueError(f"{name} must have shape (4, 4), got {describe(arr)}")
    if rigid_tol is not None:
        rot = arr[:3, :3]
        ok = (np.allclose(arr[3], [0.0, 0.0, 0.0, 1.0], atol=rigid_tol)
              and np.allclose(rot.T @ rot, np.eye(3), atol=rigid_tol)
              and np.linalg.det(rot) > 0)
        if not ok:
            raise ValueError(f"{name} must be a rigid transform [[R, t], [0, 0, 0, 1]] with R a "
                             f"rotation (tolerance {rigid_tol:g})")
    return arr


def _check_not_collinear(centred: np.ndarray, name: str) -> None:
    s = np.linalg.svd(centred, compute_uv=False)
    if s[0] == 0.0 or s[1] <= _COLLINEAR_RTOL * s[0]:
        raise ValueError(f"{name} must contain at least 3 points that are not collinear "
                         "(the rotation about their line is undetermined)")


def _kabsch(source: np.ndarray, target: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The weighted least-squares rigid fit of already validated arrays."""
    w = weights / weights.sum()
    cs = w @ source
    ct = w @ target
    h = (source - cs).T @ ((target - ct) * w[:, None])
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    if d == 0.0:
        d = 1.0
    rot = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    out = np.eye(4)
    out[:3, :3] = rot
    out[:3, 3] = ct - rot @ cs
    return out


def rigid_transform(source, target, *, weights=None) -> np.ndarray:
    """The rigid transform that best maps ``source`` onto ``target``.

    Minimises ``sum_i w_i |R source_i + t - target_i|^2`` over rotations ``R``
    (never a reflection) and translations ``t``: the weighted centroids are
    matched, and ``R`` comes from the SVD of the weighted cross-covariance
    ``H = sum_i w_i (s_i - s̄)(t_i - t̄)ᵀ = U S Vᵀ`` as
    ``R = V diag(1, 1, sign det(V Uᵀ)) Uᵀ``.

    Parameters
    ----------
    source, target : (n, 3) array_like of float
        Corresponding points (row ``i`` of one goes with row ``i`` of the
        other), ``n >= 3``, finite, not all on one line.
    weights : (n,) array_like of float, optional
        Non-negative weights (at least three positive); default all ones.

    Returns
    -------
    (4, 4) float64
        ``[[R, t], [0, 0, 0, 1]]`` with ``target ≈ source @ R.T + t``.

    Raises
    ------
    ValueError
        Fewer than 3 points, shapes that differ, NaN or infinite coordinates,
        collinear (or coincident) points, bad weights.

    References
    ----------
    Kabsch, W. "A solution for the best rotation to relate two sets of
    vectors", *Acta Cryst.* A32 (1976) 922-923, DOI 10.1107/S0567739476001873.
    Umeyama, S. "Least-squares estimation of transformation parameters between
    two point patterns", *IEEE TPAMI* 13(4) (1991) 376-380,
    DOI 10.1109/34.88573.
    """
    src = as_points(source, name="source", dim=3, min_points=3)
    dst = as_points(target, name="target", dim=3, min_points=3)
    if src.shape != dst.shape:
        raise ValueError(f"source and target must have the same shape, got {src.shape} "
                         f"and {dst.shape}")
    n = src.shape[0]
    if weights is None:
        w = np.ones(n)
    else:
        w = as_array(weights, name="weights", ndim=1, copy=True)
        if w.shape[0] != n:
            raise ValueError(f"weights must have one entry per point ({n}), got {w.shape[0]}")
        if np.any(w < 0):
            raise ValueError("weights must be non-negative")
        if np.count_nonzero(w) < 3:
            raise ValueError("weights must have at least 3 positive entries")
    keep = w > 0
    ws = w[keep] / w[keep].sum()
    _check_not_collinear(src[keep] - ws @ src[keep], "source")
    _check_not_collinear(dst[keep] - ws @ dst[keep], "target")
    return _kabsch(src, dst, w)


def apply_transform(transform, points) -> np.ndarray:
    """``points @ R.T + t``: the points moved by a ``(4, 4)`` transform.

    Parameters
    ----------
    transform : (4, 4) array_like of float
    points : (n, 3) array_like of float

    Returns
    -------
    (n, 3) float64
    """
    t = as_transform(transform, name="transform", rigid_tol=None)
    p = as_points(points, name="points", dim=3)
    return p @ t[:3, :3].T + t[:3, 3]


def invert_transform(transform) -> np.ndarray:
    """The inverse ``[[Rᵀ, -Rᵀ t], [0, 1]]`` of a rigid transform.

    Parameters
    ----------
    transform : (4, 4) array_like of float

    Returns
    -------
    (4, 4) float64
    """
    t = as_transform(transform, name="transform")
    out = np.eye(4)
    out[:3, :3] = t[:3, :3].T
    out[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return out


def compose(*transforms) -> np.ndarray:
    """The product ``T_1 @ T_2 @ ... @ T_k`` (``T_k`` is applied first).

    Parameters
    ----------
    *transforms : (4, 4) array_like of float
        At least one.

    Returns
    -------
    (4, 4) float64
    """
    if not transforms:
        raise ValueError("compose needs at least one transform")
    out = np.eye(4)
    for k, t in enumerate(transforms):
        out = out @ as_transform(t, name=f"transforms[{k}]", rigid_tol=None)
    return out


def rotation_angle(rotation) -> float:
    """The angle in degrees of a rotation matrix (``(3, 3)``, or a ``(4, 4)`` transform).

    ``atan2(sin, cos)`` with ``cos = (trace R - 1) / 2`` and ``sin`` the length
    of the axial vector of ``(R - Rᵀ) / 2``: exact to rounding for tiny angles
    and near 180° alike, where ``arccos`` of the trace alone loses every digit
    (a rotation of 1e-6° would come out as 0).
    """
    r = as_array(rotation, name="rotation", ndim=2)
    if r.shape not in ((3, 3), (4, 4)):
        raise ValueError(f"rotation must have shape (3, 3) or (4, 4), got {describe(r)}")
    m = r[:3, :3]
    c = (m[0, 0] + m[1, 1] + m[2, 2] - 1.0) / 2.0
    s = 0.5 * np.sqrt((m[2, 1] - m[1, 2]) ** 2 + (m[0, 2] - m[2, 0]) ** 2
                      + (m[1, 0] - m[0, 1]) ** 2)
    return float(np.degrees(np.arctan2(s, c)))


def transform_error(estimate, truth) -> tuple[float, float]:
    """Rotation error (degrees) and translation error between two transforms.

    Parameters
    ----------
    estimate, truth : (4, 4) array_like of float

    Returns
    -------
    angle : float
        Angle of ``R_estimate R_truthᵀ`` in degrees.
    distance : float
        ``|t_estimate - t_truth|``.
    """
    a = as_transform(estimate, name="estimate", rigid_tol=None)
    b = as_transform(truth, name="truth", rigid_tol=None)
    return rotation_angle(a[:3, :3] @ b[:3, :3].T), float(np.linalg.norm(a[:3, 3] - b[:3, 3]))


def rotation_about(axis, angle_deg: float, *, translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    """A ``(4, 4)`` transform rotating by ``angle_deg`` degrees about ``axis``, then translating.

    Rodrigues' formula ``R = I + sin a K + (1 - cos a) K²`` with ``K`` the
    cross-product matrix of the unit axis.
    """
    ax = np.asarray(as_array(axis, name="axis", ndim=1), dtype=np.float64)
    if ax.shape != (3,):
        raise ValueError(f"axis must have 3 entries, got {describe(ax)}")
    norm = np.linalg.norm(ax)
    if norm == 0.0:
        raise ValueError("axis must not be the zero vector")
    tr = as_array(translation, name="translation", ndim=1)
    if tr.shape != (3,):
        raise ValueError(f"translation must have 3 entries, got {describe(tr)}")
    out = np.eye(4)
    out[:3, :3] = _rodrigues(ax / norm * np.radians(float(angle_deg)))
    out[:3, 3] = tr
    return out


def _rodrigues(rotvec: np.ndarray) -> np.ndarray:
    """The rotation matrix of a rotation vector (axis times angle in radians)."""
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-300:
        return np.eye(3)
    k = rotvec / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * (kx @ kx)


def _project_rotation(m: np.ndarray) -> np.ndarray:
    """The rotation nearest to a 3x3 matrix in the Frobenius norm."""
    u, _, vt = np.linalg.svd(m)
    d = np.sign(np.linalg.det(u @ vt)) or 1.0
    return u @ np.diag([1.0, 1.0, d]) @ vt
