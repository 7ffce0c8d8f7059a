"""A pinhole (perspective) or parallel camera that turns pixels into rays.

The camera follows VTK's conventions and names: it sits at ``position``,
looks at ``focal_point``, and ``view_up`` says which way is up on the screen
(it is made orthogonal to the view direction). All points and directions are
in the volume's physical coordinates, in the volume's axis order
``(axis 0, axis 1, axis 2)``: a sample ``values[i, j, k]`` sits at
``origin + (i, j, k) * spacing``. Nothing is renamed to x/y/z.

Screen geometry
---------------
The camera frame is orthonormal: ``direction`` (from the position towards
the focal point), ``right = direction x up`` and ``up = right x direction``.
An image of ``image_size = (H, W)`` pixels has row 0 at the top and column 0
at the left; pixel ``(r, c)`` has its centre at the screen coordinates

    x = (2 (c + 0.5) / W - 1) * half_width,   y = (1 - 2 (r + 0.5) / H) * half_height

with ``half_width = half_height * W / H`` (square pixels).

* ``projection="perspective"``: ``half_height = tan(view_angle / 2)`` on the
  plane at unit distance in front of the camera; every ray starts at
  ``position`` and goes through ``position + direction + x right + y up``.
  ``view_angle`` is the full vertical angle of the view, in degrees.
* ``projection="parallel"``: ``half_height = parallel_scale`` (world units);
  rays start on the plane through ``position`` at ``position + x right + y up``
  and all go along ``direction``. The default ``parallel_scale`` is the half
  height that the perspective view has at the focal point,
  ``distance * tan(view_angle / 2)``.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import inline_kernel, parallel_kernel, prange
from volvis_ref._validate import (
    as_choice,
    as_points,
    as_scalar,
    as_shape,
    as_vector,
    describe,
    read_only,
)

__all__ = ["Camera", "intersect_box"]

_PROJECTIONS = ("perspective", "parallel")

#: view_up is rejected when the sine of its angle with the view direction is below this.
_PARALLEL_TOLERANCE = 1e-9


class Camera:
    """Where the viewer is, where it looks, and the image it makes.

    Parameters
    ----------
    position : (3,) array_like of float
        The eye (perspective) or the centre of the image plane (parallel), in
        physical coordinates, axis order of the volume.
    focal_point : (3,) array_like of float
        The point looked at; it projects to the centre of the image.
    view_up : (3,) array_like of float
        The direction that points up on the screen; only its component
        orthogonal to the view direction is used. It must not be parallel to
        ``focal_point - position``.
    projection : {"perspective", "parallel"}, keyword-only
    view_angle : float, keyword-only
        Full vertical view angle in degrees, in ``(0, 180)`` (perspective;
        also sets the default ``parallel_scale``). Default 30, as in VTK.
    parallel_scale : float, optional, keyword-only
        Half the height of the view in world units (parallel projection),
        positive. Default ``distance * tan(view_angle / 2)``.
    image_size : (2,) tuple of int, keyword-only
        ``(H, W)``: rows and columns of the image, each at least 1.

    Attributes
    ----------
    position, focal_point : (3,) float64 ndarray, read-only
    direction, right, up : (3,) float64 ndarray, read-only
        The orthonormal camera frame (unit vectors).
    distance : float
        ``|focal_point - position|``.
    projection : str
    view_angle : float
    parallel_scale : float
    image_size : tuple of int
    shape : tuple of int
        Same as ``image_size``.

    Examples
    --------
    >>> cam = Camera((0.0, 0.0, -10.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), image_size=(4, 6))
    >>> origins, directions = cam.rays()
    >>> origins.shape, directions.shape
    ((24, 3), (24, 3))
    """

    def __init__(self, position, focal_point, view_up, *, projection="perspective",
                 view_angle=30.0, parallel_scale=None, image_size=(256, 256)):
        position = as_vector(position, 3, name="position")
        focal_point = as_vector(focal_point, 3, name="focal_point")
        view_up = as_vector(view_up, 3, name="view_up")
        projection = as_choice(projection, _PROJECTIONS, name="projection")
        view_angle = as_scalar(view_angle, name="view_angle", positive=True)
        if not view_angle < 180.0:
            raise ValueError(f"view_angle must be in (0, 180) degrees, got {view_angle}")
        size = as_shape(image_size, name="image_size", ndim=2, min_size=1)
        offset = focal_point - position
        distance = float(np.linalg.norm(offset))
        if not distance > 0.0:
            raise ValueError(
                f"focal_point must differ from position, both are {position.tolist()}")
        direction = offset / distance
        up_norm = float(np.linalg.norm(view_up))
        if not up_norm > 0.0:
            raise ValueError(f"view_up must be a non-zero vector, got {view_up.tolist()}")
        right = np.cross(direction, view_up / up_norm)
        sine = float(np.linalg.norm(right))
        if sine < _PARALLEL_TOLERANCE:
            raise ValueError(
                f"view_up must not be parallel to the view direction "
                f"focal_point - position = {offset.tolist()}, got {view_up.tolist()}")
        right = right / sine
        up = np.cross(right, direction)
        up = up / np.linalg.norm(up)
        if parallel_scale is None:
            parallel_scale = distance * np.tan(np.radians(view_angle) / 2.0)
        else:
            parallel_scale = as_scalar(parallel_scale, name="parallel_scale", positive=True)
        self.position = read_only(position)
        self.focal_point = read_only(focal_point)
        self.view_up = read_only(view_up)
        self.direction = read_only(direction)
        self.right = read_only(right)
        self.up = read_only(up)
        self.distance = distance
        self.projection = projection
        self.view_angle = view_angle
        self.parallel_scale = float(parallel_scale)
        self.image_size = size

    # ----------------------------------------------------------------- geometry
    @property
    def shape(self) -> tuple[int, int]:
        return self.image_size

    def _half_extent(self) -> tuple[float, float]:
        h, w = self.image_size
        if self.projection == "perspective":
            half_h = float(np.tan(np.radians(self.view_angle) / 2.0))
        else:
            half_h = self.parallel_scale
        return half_h, half_h * w / h

    def screen_coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        """Screen coordinates ``(y, x)`` of the pixel centres, each ``(H, W)`` float64.

        ``x`` along ``right``, ``y`` along ``up``, in units of the plane at
        unit distance (perspective) or world units (parallel).
        """
        h, w = self.image_size
        half_h, half_w = self._half_extent()
        # (2 c + 1 - W) * half_width / W: exact when the pixel centres fall on a grid
        x = (2.0 * np.arange(w) + (1.0 - w)) * half_w / w
        y = ((h - 1.0) - 2.0 * np.arange(h)) * half_h / h
        yy, xx = np.meshgrid(y, x, indexing="ij")
        return yy, xx

    def rays(self) -> tuple[np.ndarray, np.ndarray]:
        """One ray through the centre of every pixel, row by row from the top.

        Returns
        -------
        origins : (H * W, 3) float64
            Start of each ray: ``position`` (perspective) or the pixel's
            point on the image plane through ``position`` (parallel).
        directions : (H * W, 3) float64
            Unit directions. Ray ``r * W + c`` belongs to pixel ``(r, c)``.
        """
        yy, xx = self.screen_coordinates()
        x = xx.reshape(-1, 1)
        y = yy.reshape(-1, 1)
        n = x.shape[0]
        if self.projection == "perspective":
            directions = self.direction + x * self.right + y * self.up
            directions /= np.linalg.norm(directions, axis=1, keepdims=True)
            origins = np.repeat(self.position.reshape(1, 3), n, axis=0)
        else:
            origins = self.position + x * self.right + y * self.up
            directions = np.repeat(self.direction.reshape(1, 3), n, axis=0)
        return np.ascontiguousarray(origins), np.ascontiguousarray(directions)

    def project(self, points) -> np.ndarray:
        """Pixel coordinates of physical points (the inverse of :meth:`rays`).

        Parameters
        ----------
        points : (n, 3) array_like of float

        Returns
        -------
        (n, 2) float64
            ``(row, column)`` in continuous pixel units: pixel ``(r, c)``'s
            centre is at ``(r, c)``, the image covers ``[-0.5, H - 0.5] x
            [-0.5, W - 0.5]``. Points that are not in front of a perspective
            camera (depth <= 0) get NaN.
        """
        pts = as_points(points, name="points", dim=3)
        rel = pts - self.position
        x = rel @ self.right
        y = rel @ self.up
        if self.projection == "perspective":
            depth = rel @ self.direction
            with np.errstate(divide="ignore", invalid="ignore"):
                front = depth > 0.0
                x = np.where(front, x / np.where(front, depth, 1.0), np.nan)
                y = np.where(front, y / np.where(front, depth, 1.0), np.nan)
        h, w = self.image_size
        half_h, half_w = self._half_extent()
        col = (x / half_w + 1.0) * (w / 2.0) - 0.5
        row = (1.0 - y / half_h) * (h / 2.0) - 0.5
        return np.stack([row, col], axis=1)

    def depth(self, points) -> np.ndarray:
        """Signed distance of physical points (n, 3) in front of the camera plane, (n,) float64."""
        pts = as_points(points, name="points", dim=3)
        return (pts - self.position) @ self.direction

    def __repr__(self) -> str:
        extra = (f"view_angle={self.view_angle:g}" if self.projection == "perspective"
                 else f"parallel_scale={self.parallel_scale:g}")
        return (f"Camera(position={self.position.tolist()}, "
                f"focal_point={self.focal_point.tolist()}, "
                f"view_up={self.view_up.tolist()}, projection={self.projection!r}, {extra}, "
                f"image_size={self.image_size})")


# --------------------------------------------------------------------------- ray-box
@inline_kernel
def slab(o, d, lo, hi, t_in, t_out):
    """Clip a ray's interval ``[t_in, t_out]`` to one axis' slab ``lo <= o + t d <= hi``.

    Returns ``(inside, t_in, t_out)``. A ray parallel to the slab (``d == 0``)
    keeps its interval and is ``inside`` where ``lo <= o <= hi``, boundaries
    included; otherwise the interval is cut to where the ray is between the
    two planes. Shared by :func:`intersect_box` and the ray caster.
    """
    if d == 0.0:
        return not (o < lo or o > hi), t_in, t_out
    inv = 1.0 / d
    ta = (lo - o) * inv
    tb = (hi - o) * inv
    if ta > tb:
        ta, tb = tb, ta
    return True, max(t_in, ta), min(t_out, tb)


@parallel_kernel
def _intersect_box_kernel(origins, directions, lo, hi, tnear, tfar):
    """Slab method: entry and exit parameters of rays against an axis-aligned box.

    For each ray ``o + t d`` and each axis ``a`` the box's slab
    ``lo[a] <= x <= hi[a]`` is crossed for ``t`` between
    ``(lo[a] - o[a]) / d[a]`` and ``(hi[a] - o[a]) / d[a]``; the ray is in
    the box where it is inside all three slabs, ``tnear = max`` of the
    entries and ``tfar = min`` of the exits. An axis with ``d[a] == 0``
    constrains nothing when ``lo[a] <= o[a] <= hi[a]`` (boundaries included)
    and excludes the ray otherwise. Misses get ``tnear = inf``,
    ``tfar = -inf``.

    Parameters
    ----------
    origins, directions : (n, 3) float64
    lo, hi : (3,) float64
    tnear, tfar : (n,) float64, written in full
    """
    n = origins.shape[0]
    for p in prange(n):
        t0 = -np.inf
        t1 = np.inf
        hit = True
        for a in range(3):
            inside, t0, t1 = slab(origins[p, a], directions[p, a], lo[a], hi[a], t0, t1)
            hit = hit and inside
        if hit and t0 <= t1:
            tnear[p] = t0
            tfar[p] = t1
        else:
            tnear[p] = np.inf
            tfar[p] = -np.inf


def intersect_box(origins, directions, lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """Where rays enter and leave an axis-aligned box (slab method).

    Parameters
    ----------
    origins : (n, 3) array_like of float
    directions : (n, 3) array_like of float
        Need not be unit vectors (``t`` is in units of ``|d|``); a zero
        component means the ray is parallel to that pair of faces.
    lo, hi : (3,) array_like of float
        Opposite corners of the box, ``lo <= hi`` on every axis.

    Returns
    -------
    tnear, tfar : (n,) float64
        The ray ``origins + t * directions`` is inside the box (faces
        included) for ``tnear <= t <= tfar``; ``t`` may be negative (the box
        is behind the origin). A ray that misses gets ``tnear = inf`` and
        ``tfar = -inf``.

    References
    ----------
    Kay, T. L., Kajiya, J. T. (1986). Ray tracing complex scenes. SIGGRAPH
    Computer Graphics 20(4), 269-278. https://doi.org/10.1145/15886.15916
    """
    o = as_points(origins, name="origins", dim=3)
    d = as_points(directions, name="directions", dim=3)
    if o.shape[0] != d.shape[0]:
        raise ValueError(f"origins and directions must hold as many rows, got {o.shape[0]} "
                         f"and {d.shape[0]}")
    if not np.all(np.any(d != 0.0, axis=1)):
        raise ValueError(f"directions must be non-zero vectors, row "
                         f"{int(np.argwhere(~np.any(d != 0.0, axis=1))[0][0])} is zero")
    lo = as_vector(lo, 3, name="lo")
    hi = as_vector(hi, 3, name="hi")
    if np.any(hi < lo):
        raise ValueError(f"hi must be >= lo on every axis, got lo={lo.tolist()}, "
                         f"hi={hi.tolist()} ({describe(hi)})")
    tnear = np.empty(o.shape[0])
    tfar = np.empty(o.shape[0])
    _intersect_box_kernel(o, d, lo, hi, tnear, tfar)
    return tnear, tfar
