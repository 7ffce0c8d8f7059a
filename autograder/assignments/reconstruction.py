"""Assignment "reconstruction" (lesson 09): normals, orientation, divergence, poles.

- ``pca_normal(neighbours)``: unit normal of the least-squares plane through
  ``(k, 3)`` points (the eigenvector of the smallest eigenvalue of their
  covariance), signed so that its component of largest magnitude is positive.
- ``orient_towards(normals, viewpoint, points)``: each normal negated where it
  points away from the viewpoint, i.e. where ``(viewpoint - p) . n < 0``
  (``= 0`` keeps it).
- ``divergence(field, spacing)``: ``(ni, nj, nk, 3)`` vector field ->
  ``(ni, nj, nk)``: ``sum_a d field[..., a] / d x_a`` by central differences
  inside and one-sided first-order differences at the borders (as
  ``np.gradient``).
- ``pole_is_inside(poles, samples, normals)``: ``(n,)`` bool, True where the
  pole lies on the inner side of its sample's outward normal,
  ``(pole - sample) . normal < 0``.
"""

from __future__ import annotations

import numpy as np

import volvis_ref as vr
from autograder import compare
from autograder.assignments import Assignment, Task, case, hidden_case, random_case


def _pca_normal(neighbours):
    p = np.asarray(neighbours, dtype=np.float64)
    centred = p - p.mean(axis=0)
    _, vecs = np.linalg.eigh(centred.T @ centred)
    n = vecs[:, 0]
    n = n / np.linalg.norm(n)
    return n if n[np.argmax(np.abs(n))] > 0 else -n


def _orient_towards(normals, viewpoint, points):
    n = np.asarray(normals, dtype=np.float64)
    facing = np.einsum("ij,ij->i", np.asarray(viewpoint, float)[None, :] - points, n)
    return np.where(facing[:, None] < 0, -n, n)


def _divergence(field, spacing):
    f = np.asarray(field, dtype=np.float64)
    return sum(np.gradient(f[..., a], float(spacing[a]), axis=a) for a in range(3))


def _pole_is_inside(poles, samples, normals):
    return np.einsum("ij,ij->i", np.asarray(poles) - samples, normals) < 0


def _plane_patch(rng, k, normal):
    normal = np.asarray(normal, float) / np.linalg.norm(normal)
    u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    a, b = rng.uniform(-1, 1, (2, k))
    return (rng.uniform(-5, 5, 3) + a[:, None] * u + b[:, None] * v
            + 0.01 * rng.standard_normal(k)[:, None] * normal)


def _sphere_poles(rng, n):
    p, nrm = vr.datasets.sample_sphere(n, rng=int(rng.integers(1 << 30)))
    inside = rng.random(n) < 0.5
    poles = np.where(inside[:, None], p * rng.uniform(0.0, 0.9, (n, 1)),
                     p * rng.uniform(1.5, 9.0, (n, 1)))
    return dict(poles=poles, samples=p, normals=nrm)


def _negative_dominant(rng):
    """A random normal whose component of largest magnitude is negative."""
    n = rng.normal(size=3)
    k = int(np.argmax(np.abs(n)))
    n[k] = -abs(n[k]) - 0.3
    return n


def _distinct_spacings(rng):
    """Spacings that differ from axis to axis (using one for all shows)."""
    return tuple(rng.uniform(0.2, 1.0, 3) * np.array([1.0, 2.0, 4.0])[rng.permutation(3)])


def _far_viewpoint(rng):
    d = rng.normal(size=3)
    return d / np.linalg.norm(d) * rng.uniform(50.0, 500.0)


_FIELD = np.stack(np.meshgrid(*[np.linspace(0, 1, 5)] * 3, indexing="ij"), axis=-1) ** 2

ASSIGNMENT = Assignment(
    "reconstruction",
    title="Surface reconstruction: normals, orientation, Poisson's divergence, poles",
    lesson="09",
    allowed=("numpy", "numba", "scipy"),  # scipy.spatial for neighbour search
    tasks=[
        Task(
            "pca_normal(neighbours)",
            reference=_pca_normal,
            cases=[
                case("plane z = 0", neighbours=[[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]),
                case("plane x = 2, sign", neighbours=[[2, 0, 0], [2, 1, 0], [2, 0, 1],
                                                      [2, 1, 1], [2, 3, 2]]),
                random_case("tilted noisy patch", seed=1,
                            make=lambda rng: dict(neighbours=_plane_patch(rng, 30, [1, 2, -3]))),
                hidden_case("patch, negative dominant", make=lambda rng: dict(
                    neighbours=_plane_patch(rng, int(rng.integers(10, 30)),
                                            _negative_dominant(rng)))),
            ],
            compare=compare.arrays(rtol=1e-6, atol=1e-8),
            points=1,
        ),
        Task(
            "orient_towards(normals, viewpoint, points)",
            reference=_orient_towards,
            cases=[
                case("two points", normals=[[0, 0, 1], [0, 0, 1]], viewpoint=[0, 0, 5],
                     points=[[0, 0, 0], [0, 0, 10]]),
                case("perpendicular keeps", normals=[[1, 0, 0]], viewpoint=[0, 0, 5],
                     points=[[0, 0, 0]]),
                random_case("random", seed=3, make=lambda rng: dict(
                    normals=rng.standard_normal((50, 3)), viewpoint=rng.uniform(-3, 3, 3),
                    points=rng.standard_normal((50, 3)))),
                hidden_case("scanner far away", make=lambda rng: dict(
                    normals=rng.standard_normal((40, 3)), viewpoint=_far_viewpoint(rng),
                    points=rng.standard_normal((40, 3)))),
            ],
            compare=compare.arrays(rtol=0, atol=0),
            points=1,
        ),
        Task(
            "divergence(field, spacing)",
            reference=_divergence,
            cases=[
                case("x^2 + y^2 + z^2 components", field=_FIELD, spacing=(0.25, 0.25, 0.25)),
                random_case("random, anisotropic", seed=5, make=lambda rng: dict(
                    field=rng.standard_normal((4, 5, 6, 3)), spacing=(0.5, 1.0, 2.0))),
                hidden_case("two samples along an axis", make=lambda rng: (lambda shape: dict(
                    field=rng.standard_normal(shape + (3,)), spacing=_distinct_spacings(rng)))(
                        tuple(np.where(np.arange(3) == rng.integers(0, 3), 2,
                                       rng.integers(3, 7, 3)).tolist()))),
            ],
            compare=compare.arrays(rtol=1e-9, atol=1e-12),
            points=1,
        ),
        Task(
            "pole_is_inside(poles, samples, normals)",
            reference=_pole_is_inside,
            cases=[
                case("one in, one out", poles=[[0, 0, 0], [0, 0, 3]],
                     samples=[[0, 0, 1], [0, 0, 1]], normals=[[0, 0, 1], [0, 0, 1]]),
                random_case("sphere", seed=7, make=lambda rng: _sphere_poles(rng, 60)),
                hidden_case("sphere, many", make=lambda rng: _sphere_poles(
                    rng, int(rng.integers(200, 400)))),
            ],
            compare=compare.arrays(rtol=0, atol=0),
            points=1,
        ),
    ],
)
