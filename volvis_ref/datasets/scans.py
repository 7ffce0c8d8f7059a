"""Synthetic range scans of non-symmetric objects, seen from several viewpoints.

The data of registration: each view keeps only the side its camera sees
(a z-buffer, self-occlusion included), in the camera's own frame, with
noise and outliers if asked, and the pose that maps it back.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_int, as_rng, as_scalar, describe
from volvis_ref.datasets import _zbuffer, samples

__all__ = ["SCAN_SHAPES", "scan_surface", "scan_views"]

#: Shapes :func:`scan_views` can scan.
SCAN_SHAPES = ("bunny-like", "torus")

# "bunny-like": a star-shaped blob r(u) = 1 + sum a exp((u . c - 1) / w^2) over
# unit directions u, stretched by _BUNNY_STRETCH: a body, a head, two ears and
# a tail at fixed places, so no rotation maps it onto itself.
_BUNNY_STRETCH = np.array([1.0, 0.72, 0.62])
_BUNNY_BUMPS = (  # direction, amplitude, width
    ((0.75, 0.15, 0.64), 0.45, 0.45),
    ((0.45, 0.32, 0.83), 0.55, 0.16),
    ((0.52, -0.05, 0.85), 0.48, 0.14),
    ((-0.95, 0.0, 0.3), 0.25, 0.25),
    ((0.1, -0.7, -0.7), 0.18, 0.5),
)
# "torus": the torus R = 0.9, r = 0.3 around axis k with bumps along its normals
# (centre, amplitude, width), which break its rotational symmetry.
_TORUS_BUMPS = (
    ((0.9, 0.0, 0.3), 0.25, 0.2),
    ((-0.45, 0.78, 0.0), 0.18, 0.25),
    ((-0.2, -0.9, -0.25), 0.12, 0.15),
)


def _bunny_radius(u: np.ndarray) -> np.ndarray:
    r = np.ones(u.shape[0])
    for c, a, w in _BUNNY_BUMPS:
        c = np.asarray(c) / np.linalg.norm(c)
        r += a * np.exp((u @ c - 1.0) / (w * w))
    return r


def _bumps(points: np.ndarray, bumps) -> np.ndarray:
    h = np.zeros(points.shape[0])
    for c, a, w in bumps:
        h += a * np.exp(-np.sum((points - np.asarray(c)) ** 2, axis=1) / (w * w))
    return h


def scan_surface(shape: str = "bunny-like", n: int = 100_000, *, rng=0) -> np.ndarray:
    """Dense samples of one of the surfaces of :func:`scan_views`, in its model frame.

    Parameters
    ----------
    shape : {"bunny-like", "torus"}
        ``"bunny-like"``: a blob with a head, two ears and a tail, about
        2.5 x 1.5 x 1.65 across (bounding-box diagonal about 3.3).
        ``"torus"``: a torus (radii 0.9 and 0.3 around axis k) with three
        bumps that break its symmetry.
    n : int
        Number of samples, >= 1. Their density is roughly (not exactly)
        uniform over the area.
    rng : numpy.random.Generator or int or None

    Returns
    -------
    (n, 3) float64
    """
    shape = _as_scan_shape(shape)
    n = as_int(n, name="n", low=1)
    gen = as_rng(rng, name="rng")
    return _surface(shape, n, gen)


def _as_scan_shape(shape):
    if not isinstance(shape, str) or shape not in SCAN_SHAPES:
        raise ValueError(f"shape must be one of {', '.join(map(repr, SCAN_SHAPES))}, "
                         f"got {describe(shape)}")
    return shape


def _surface(shape: str, n: int, gen: np.random.Generator) -> np.ndarray:
    if shape == "torus":
        pts, normals = samples.sample_torus(n, R=0.9, r=0.3, rng=gen)
        return pts + _bumps(pts, _TORUS_BUMPS)[:, None] * normals
    # Uniform directions, thinned towards uniform area: the area element of
    # the star surface r(u) u is about r^2 dOmega (ignoring the slope).
    out = np.empty((0, 3))
    while out.shape[0] < n:
        m = 2 * (n - out.shape[0]) + 64
        u = gen.standard_normal((m, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        r = _bunny_radius(u)
        keep = gen.uniform(0.0, 1.0, m) * (1.0 + sum(a for _, a, _ in _BUNNY_BUMPS)) ** 2 < r * r
        out = np.concatenate([out, (r[:, None] * u * _BUNNY_STRETCH)[keep]])
    return out[:n]


def _scan(shape: str, n: int, gen: np.random.Generator, pose: np.ndarray,
          pixel: float) -> np.ndarray:
    """The points of a fresh dense sample (``n``) that the camera at ``pose`` sees, in its frame."""
    local = (_surface(shape, n, gen) - pose[:3, 3]) @ pose[:3, :3]
    return local[_zbuffer.visible(local, pixel)]


def scan_views(shape: str = "bunny-like", n_views: int = 6, *, points_per_view: int = 5000,
               noise: float = 0.0, outliers: float = 0.0, distance: float = 4.0,
               elevation: float = 20.0, rng=0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Synthetic range scans of a non-symmetric object from several viewpoints.

    The cameras sit on a circle of radius ``distance`` around axis k of the
    object's model frame, ``360 / n_views`` degrees apart (plus a random jitter
    of up to 5 degrees), alternately ``elevation`` degrees above and below the
    equator, each looking at the origin. For every view a fresh dense sample
    of the surface (:func:`scan_surface`) goes through a z-buffer, so only the
    side the camera sees is kept (self-occlusion included); then
    ``points_per_view`` of the visible points are drawn, Gaussian noise is
    added and a fraction of them is replaced by outliers.

    Points are returned in the camera's own frame: the camera at the origin,
    looking along axis 2 (so every point has a positive coordinate 2, its
    depth). A normal oriented towards the scanner has ``n · p < 0``.

    Parameters
    ----------
    shape : {"bunny-like", "torus"}
        See :func:`scan_surface`; the bunny-like object's bounding-box
        diagonal is about 3.3 model units, the torus's about 3.5.
    n_views : int
        >= 1.
    points_per_view : int
        >= 1.
    noise : float
        Standard deviation of the Gaussian noise added to each coordinate, in
        model units, >= 0.
    outliers : float
        Fraction in [0, 1) of each view's points replaced by points drawn
        uniformly in the bounding box of that view (enlarged by 10 %).
    distance : float
        Distance of the cameras from the origin, > 1.5 (outside the object).
    elevation : float
        Degrees, in [0, 80].
    rng : numpy.random.Generator or int or None
        Default seed 0: the same arguments give the same scans.

    Returns
    -------
    list of (points, pose)
        ``points`` (points_per_view, 3) float64 in the view's frame; ``pose``
        (4, 4) float64, the rigid transform that maps the view's frame into
        the model frame (``model = points @ R.T + t``). The transform that
        maps view ``i`` into view ``j``'s frame is ``inv(pose_j) @ pose_i``.
    """
    shape = _as_scan_shape(shape)
    n_views = as_int(n_views, name="n_views", low=1)
    points_per_view = as_int(points_per_view, name="points_per_view", low=1)
    noise = as_scalar(noise, name="noise", nonnegative=True)
    outliers = as_scalar(outliers, name="outliers", low=0.0)
    if outliers >= 1.0:
        raise ValueError(f"outliers must be a fraction in [0, 1), got {outliers}")
    distance = as_scalar(distance, name="distance", low=1.5)
    if distance == 1.5:
        raise ValueError("distance must be > 1.5 (the cameras must be outside the object)")
    elevation = as_scalar(elevation, name="elevation", low=0.0, high=80.0)
    gen = as_rng(rng, name="rng")
    n_dense = max(60_000, 12 * points_per_view)
    area = 12.0 if shape == "bunny-like" else 11.0
    spacing = np.sqrt(area / n_dense)
    views = []
    for v in range(n_views):
        azimuth = 2.0 * np.pi * v / n_views + np.radians(gen.uniform(-5.0, 5.0))
        elev = np.radians(elevation * (1.0 if v % 2 == 0 else -1.0))
        eye = distance * np.array([np.cos(azimuth) * np.cos(elev),
                                   np.sin(azimuth) * np.cos(elev), np.sin(elev)])
        pose = _zbuffer.look_at(eye)
        seen = _scan(shape, n_dense, gen, pose, 2.0 * spacing / distance)
        while seen.shape[0] < points_per_view:  # very many points per view: sample more
            seen = np.concatenate([seen, _scan(shape, n_dense, gen, pose,
                                               2.0 * spacing / distance)])
        pts = seen[gen.choice(seen.shape[0], points_per_view, replace=False)]
        if noise > 0:
            pts = pts + gen.normal(0.0, noise, pts.shape)
        n_out = int(round(outliers * points_per_view))
        if n_out:
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            pad = 0.05 * (hi - lo)
            which = gen.choice(points_per_view, n_out, replace=False)
            pts[which] = gen.uniform(lo - pad, hi + pad, (n_out, 3))
        views.append((np.ascontiguousarray(pts), pose))
    return views
