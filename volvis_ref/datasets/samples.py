"""Point clouds sampled uniformly by area on closed surfaces, with their normals.

A sphere, a torus and a tube around a trefoil knot: the inputs of
registration and surface reconstruction, whose true surfaces are known
(the knot tube comes with its exact signed distance).
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_int, as_points, as_rng, as_scalar, as_vector
from volvis_ref.datasets import _grid, analytic

__all__ = ["sample_sphere", "sample_torus", "sample_knot_tube", "KnotTubeDistance"]


@_grid.with_docs
def sample_sphere(n: int, *, radius: float = 1.0, center=(0.0, 0.0, 0.0), rng=0):
    """Points uniformly distributed over the area of a sphere, with normals.

    Directions are normalised standard Gaussian vectors, which are uniform on
    the sphere because the Gaussian is rotation invariant.

    Parameters
    ----------
    n : int
        Number of points, >= 1.
    radius : float
        Positive radius.
    center : (3,) array_like of float
    %(rng)s

    Returns
    -------
    points : (n, 3) float64
        ``center + radius * normals``, on the sphere up to rounding.
    normals : (n, 3) float64
        Unit outward normals.
    """
    n = as_int(n, name="n", low=1)
    radius = as_scalar(radius, name="radius", positive=True)
    center = as_vector(center, 3, name="center")
    gen = as_rng(rng, name="rng")
    u = gen.standard_normal((n, 3))
    norm = np.linalg.norm(u, axis=1)
    while np.any(norm < 1e-12):  # practically never; keeps the division safe
        bad = norm < 1e-12
        u[bad] = gen.standard_normal((int(bad.sum()), 3))
        norm = np.linalg.norm(u, axis=1)
    normals = u / norm[:, None]
    return center + radius * normals, normals


@_grid.with_docs
def sample_torus(n: int, *, R: float = 1.0, r: float = 0.25, center=(0.0, 0.0, 0.0), rng=0):
    """Points uniformly distributed over the area of a torus, with normals.

    The torus is the one of :func:`torus` (around the k axis)::

        p = ((R + r cos phi) cos theta, (R + r cos phi) sin theta, r sin phi)

    Its area element is ``r (R + r cos phi) dphi dtheta``, so ``theta`` is
    uniform and ``phi`` is drawn by rejection with acceptance probability
    ``(R + r cos phi) / (R + r)``: exactly uniform by area.

    Parameters
    ----------
    n : int
        Number of points, >= 1.
    R, r : float
        Major and minor radius, ``0 < r < R``.
    center : (3,) array_like of float
    %(rng)s

    Returns
    -------
    points : (n, 3) float64
    normals : (n, 3) float64
        Unit outward normals ``(cos phi cos theta, cos phi sin theta, sin phi)``.
    """
    n = as_int(n, name="n", low=1)
    R, r = analytic.torus_radii(R, r)
    center = as_vector(center, 3, name="center")
    gen = as_rng(rng, name="rng")
    phi = np.empty(0)
    while phi.size < n:
        m = 2 * (n - phi.size) + 16
        cand = gen.uniform(0.0, 2.0 * np.pi, m)
        keep = gen.uniform(0.0, R + r, m) < R + r * np.cos(cand)
        phi = np.concatenate([phi, cand[keep]])
    phi = phi[:n]
    theta = gen.uniform(0.0, 2.0 * np.pi, n)
    cp, sp, ct, st = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
    normals = np.stack([cp * ct, cp * st, sp], axis=1)
    ring = np.stack([R * ct, R * st, np.zeros(n)], axis=1)
    return center + ring + r * normals, normals


def _trefoil(t):
    """Trefoil curve ``c(t)`` and its first two derivatives, each (n, 3)."""
    s1, c1, s2, c2, s3, c3 = (np.sin(t), np.cos(t), np.sin(2 * t), np.cos(2 * t),
                              np.sin(3 * t), np.cos(3 * t))
    c = np.stack([s1 + 2 * s2, c1 - 2 * c2, -s3], axis=1)
    d1 = np.stack([c1 + 4 * c2, -s1 + 4 * s2, -3 * c3], axis=1)
    d2 = np.stack([-s1 - 8 * s2, -c1 + 8 * c2, 9 * s3], axis=1)
    return c, d1, d2


def _trefoil_frame(t):
    """Points, speed, curvature and the Frenet normal and binormal of the trefoil."""
    c, d1, d2 = _trefoil(t)
    speed = np.linalg.norm(d1, axis=1)
    tangent = d1 / speed[:, None]
    cross = np.cross(d1, d2)
    cross_norm = np.linalg.norm(cross, axis=1)
    binormal = cross / cross_norm[:, None]
    normal = np.cross(binormal, tangent)
    curvature = cross_norm / speed ** 3
    return c, speed, curvature, normal, binormal


class KnotTubeDistance:
    """Signed distance to the trefoil-knot tube of :func:`sample_knot_tube`.

    ``distance(points (n, 3)) -> (n,) float64``: ``tube_radius - d(x, curve)``,
    positive inside the tube, zero on its surface, negative outside (the
    library's convention, values >= 0 inside). ``abs()`` of it is the
    Euclidean distance to the tube surface wherever the tube's normal lines do
    not cross (everywhere within ``1 / max curvature - tube_radius`` of it).
    The curve is evaluated as a polyline of ``n_curve`` points and the
    nearest point refined on the two segments next to the nearest vertex:
    the error is below ``1e-6`` for the default ``n_curve``.
    """

    def __init__(self, tube_radius: float, n_curve: int = 40000):
        from scipy.spatial import cKDTree

        self.tube_radius = float(tube_radius)
        t = np.linspace(0.0, 2.0 * np.pi, n_curve, endpoint=False)
        self.curve = _trefoil(t)[0]
        self._tree = cKDTree(self.curve)

    def __call__(self, points) -> np.ndarray:
        p = as_points(points, name="points", dim=3)
        _, j = self._tree.query(p)
        m = self.curve.shape[0]
        best = np.full(p.shape[0], np.inf)
        for step in (-1, 1):
            a = self.curve[j]
            b = self.curve[(j + step) % m]
            ab = b - a
            u = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
            d = np.linalg.norm(p - (a + u[:, None] * ab), axis=1)
            best = np.minimum(best, d)
        return self.tube_radius - best

    def __repr__(self) -> str:
        return f"<signed distance to a trefoil tube of radius {self.tube_radius}>"


@_grid.with_docs
def sample_knot_tube(n: int, *, tube_radius: float = 0.4, rng=0):
    """Points uniformly distributed over a tube around a trefoil knot, with normals.

    The knot is ``c(t) = (sin t + 2 sin 2t, cos t - 2 cos 2t, -sin 3t)``,
    ``t`` in ``[0, 2 pi)`` (coordinates along axes i, j, k), of length about
    28.8, curvature between 0.21 and 0.78 and strands at least 1.21 apart.
    The tube is ``x = c(t) + r (cos a N(t) + sin a B(t))`` with the Frenet
    normal ``N`` and binormal ``B``; its area element is
    ``r |c'(t)| (1 - r kappa(t) cos a) dt da``, which the sampler follows
    exactly by rejection. The surface has genus 1 (Euler characteristic 0).

    Parameters
    ----------
    n : int
        Number of points, >= 1.
    tube_radius : float
        Radius of the tube, in ``(0, 0.6)`` so that the tube neither
        self-intersects nor folds.
    %(rng)s

    Returns
    -------
    points : (n, 3) float64
    normals : (n, 3) float64
        Unit outward normals ``cos a N + sin a B``.
    distance : KnotTubeDistance
        ``distance(points (m, 3)) -> (m,)``: signed distance to the tube
        surface, positive inside.
    """
    n = as_int(n, name="n", low=1)
    r = as_scalar(tube_radius, name="tube_radius", positive=True)
    if r >= 0.6:
        raise ValueError(f"tube_radius must be smaller than 0.6 (the tube would "
                         f"self-intersect), got {r}")
    gen = as_rng(rng, name="rng")
    bound = 5.84 * (1.0 + 0.78 * r)  # >= max of the area density; max |c'| = sqrt(34)
    ts = np.empty(0)
    angles = np.empty(0)
    while ts.size < n:
        m = 3 * (n - ts.size) + 16
        t = gen.uniform(0.0, 2.0 * np.pi, m)
        a = gen.uniform(0.0, 2.0 * np.pi, m)
        _, speed, kappa, _, _ = _trefoil_frame(t)
        keep = gen.uniform(0.0, bound, m) < speed * (1.0 - r * kappa * np.cos(a))
        ts = np.concatenate([ts, t[keep]])
        angles = np.concatenate([angles, a[keep]])
    ts, angles = ts[:n], angles[:n]
    c, _, _, normal, binormal = _trefoil_frame(ts)
    normals = np.cos(angles)[:, None] * normal + np.sin(angles)[:, None] * binormal
    return c + r * normals, normals, KnotTubeDistance(r)
