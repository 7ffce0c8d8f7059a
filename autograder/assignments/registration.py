"""Assignment "registration" (lesson 08): rigid fitting, one ICP step, RANSAC trial
counts and composing transforms around a cycle of views.

Transforms are (4, 4) float64 rigid matrices ``[[R, t], [0, 0, 0, 1]]`` acting
on (n, 3) points as ``points @ R.T + t``.
"""

from __future__ import annotations

import math

import numpy as np

import volvis_ref as vr
from autograder import compare
from autograder.assignments import Assignment, Task, case, hidden_case, random_case


def _rigid_fit(source, target):
    return vr.registration.rigid_transform(source, target)


def _icp_step(source, target, transform):
    """The point-to-point step from ``transform``: fit the moved source to its closest targets."""
    moved = vr.registration.apply_transform(transform, source)
    _, idx = vr.registration.nearest_neighbors(target, moved)
    return vr.registration.rigid_transform(moved, target[idx]) @ transform


def _ransac_trials(p, confidence):
    return np.int64(vr.registration.ransac_trials(p, confidence))


def _compose_cycle(transforms):
    out = np.eye(4)
    for t in transforms:
        out = t @ out
    return out


def _random_transform(rng, max_angle=180.0, shift=1.0):
    return vr.registration.rotation_about(rng.normal(size=3), rng.uniform(0, max_angle),
                                          translation=rng.uniform(-shift, shift, 3))


def _fit_case(rng, n, noise):
    src = rng.normal(size=(n, 3))
    dst = vr.registration.apply_transform(_random_transform(rng), src)
    return dict(source=src, target=dst + rng.normal(0.0, noise, dst.shape))


def _mirror_case(rng):
    """The target is the source mirrored in a random plane: the best rotation is no reflection."""
    src = rng.normal(size=(int(rng.integers(15, 40)), 3)) * rng.uniform(0.5, 2.0, 3)
    normal = rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    mirror = np.eye(3) - 2.0 * np.outer(normal, normal)
    return dict(source=src, target=src @ mirror.T + rng.uniform(-2.0, 2.0, 3))


def _trials_case(rng, p, confidence):
    return dict(p=float(rng.uniform(*p)), confidence=float(rng.uniform(*confidence)))


def _step_case(rng, n, angle, min_start=0.0):
    src = rng.uniform(-1, 1, (n, 3)) * [1.5, 1.0, 0.6]
    true = vr.registration.rotation_about(rng.normal(size=3), angle,
                                          translation=rng.normal(0, 0.05, 3))
    dst = vr.registration.apply_transform(true, rng.permutation(src)) + rng.normal(0, 0.01, src.shape)
    init = vr.registration.rotation_about(rng.normal(size=3), rng.uniform(min_start, 2))
    return dict(source=src, target=dst, transform=init)


def _cycle_case(rng, k, error_deg):
    """A cycle of k views with transforms between consecutive ones; the last carries an error."""
    poses = [_random_transform(rng, shift=3.0) for _ in range(k)]
    steps = [np.linalg.inv(poses[(i + 1) % k]) @ poses[i] for i in range(k)]
    steps[-1] = vr.registration.rotation_about(rng.normal(size=3), error_deg) @ steps[-1]
    return dict(transforms=steps)


_TRANSFORMS = compare.transforms(max_angle_deg=1e-4, max_translation=1e-6)

ASSIGNMENT = Assignment(
    "registration",
    title="Registration: rigid fits, ICP, RANSAC and loop consistency",
    lesson="08",
    allowed=("numpy", "numba", "scipy"),  # scipy.spatial for neighbour search
    tasks=[
        Task(
            "rigid_fit(source, target)",
            reference=_rigid_fit,
            cases=[
                case("three points", source=[[0.0, 0, 0], [1, 0, 0], [0, 1, 0]],
                     target=[[1.0, 2, 3], [1, 3, 3], [0, 2, 3]]),
                random_case("exact, 10 points", seed=80, make=lambda rng: _fit_case(rng, 10, 0.0)),
                random_case("noisy, 200 points", seed=82,
                            make=lambda rng: _fit_case(rng, 200, 0.05)),
                hidden_case("mirror image: still a rotation", make=_mirror_case),
                hidden_case("large offsets", make=lambda rng: (lambda offset: {
                    k: v + offset for k, v in _fit_case(rng, 50, 0.01).items()})(
                        rng.uniform(500.0, 2000.0, 3) * rng.choice([-1.0, 1.0], 3))),
            ],
            compare=_TRANSFORMS,
            points=2.0,
            hint="centre both clouds, H = sum (s - s̄)(t - t̄)ᵀ = U S Vᵀ, "
                 "R = V diag(1, 1, det(V Uᵀ)) Uᵀ, t = t̄ - R s̄",
        ),
        Task(
            "icp_step(source, target, transform)",
            reference=_icp_step,
            cases=[
                random_case("small rotation", seed=84, make=lambda rng: _step_case(rng, 60, 5.0)),
                random_case("identity start, 300 points", seed=85,
                            make=lambda rng: {**_step_case(rng, 300, 10.0),
                                              "transform": np.eye(4)}),
                hidden_case("larger rotation", make=lambda rng: _step_case(
                    rng, int(rng.integers(150, 250)), rng.uniform(20.0, 30.0), min_start=0.5)),
            ],
            compare=_TRANSFORMS,
            points=2.0,
            hint="move the source by transform, pair each moved point with its nearest target "
                 "point, fit a rigid transform to the pairs and return fit @ transform",
        ),
        Task(
            "ransac_trials(p, confidence)",
            reference=_ransac_trials,
            cases=[
                case("half inliers", p=0.5, confidence=0.99),
                case("few inliers", p=0.1, confidence=0.999),
                case("many inliers", p=0.9, confidence=0.95),
                hidden_case("almost all inliers", make=lambda rng: _trials_case(
                    rng, (0.99, 0.9999), (0.1, 0.6))),
                hidden_case("very few inliers", make=lambda rng: _trials_case(
                    rng, (0.01, 0.05), (0.99, 0.9999))),
            ],
            compare=compare.arrays(rtol=0.0, atol=0.0),
            dtype=False,
            hint="N = ceil(log(1 - confidence) / log(1 - p**3)), at least 1",
        ),
        Task(
            "compose_cycle(transforms)",
            reference=_compose_cycle,
            cases=[
                random_case("consistent triangle", seed=87,
                            make=lambda rng: _cycle_case(rng, 3, 0.0)),
                random_case("inconsistent square", seed=88,
                            make=lambda rng: _cycle_case(rng, 4, 12.0)),
                hidden_case("long cycle", make=lambda rng: _cycle_case(
                    rng, int(rng.integers(6, 10)), rng.uniform(1.0, 5.0))),
            ],
            compare=_TRANSFORMS,
            hint="transforms[0] is applied first: T_k @ ... @ T_2 @ T_1",
        ),
    ],
)
