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


def _step_case(rng, n, angle, min_start=0.0, shift=0.0):
    src = rng.uniform(-1, 1, (n, 3)) * [1.5, 1.0, 0.6]
    true = vr.registration.rotation_about(rng.normal(size=3), angle,
                                          translation=rng.normal(0, 0.05, 3))
    dst = (vr.registration.apply_transform(true, rng.permutation(src))
           + rng.normal(0, 0.01, src.shape))
    if shift:  # a start with a translation (its sign and place in the matrix matter)
        init = vr.registration.rotation_about(rng.normal(size=3), rng.uniform(min_start, 2),
                                              translation=rng.uniform(-shift, shift, 3))
    else:
        init = vr.registration.rotation_about(rng.normal(size=3), rng.uniform(min_start, 2))
    return dict(source=src, target=dst, transform=init)


def _cycle_case(rng, k, error_deg):
    """A cycle of k views with transforms between consecutive ones; the last carries an error."""
    poses = [_random_transform(rng, shift=3.0) for _ in range(k)]
    steps = [np.linalg.inv(poses[(i + 1) % k]) @ poses[i] for i in range(k)]
    steps[-1] = vr.registration.rotation_about(rng.normal(size=3), error_deg) @ steps[-1]
    return dict(transforms=steps)


def _reflection_prone(src, dst):
    """Whether the SVD solution without the det correction is a reflection here."""
    h = (src - src.mean(0)).T @ (dst - dst.mean(0))
    u, _, vt = np.linalg.svd(h)
    return np.linalg.det(vt.T @ u.T) < 0


def _coplanar_case(rng, n=None):
    """A flat scan: points on a plane, moved rigidly (no noise). H has rank 2, and the
    plain SVD solution V Uᵀ comes out a reflection here; the det correction fixes it."""
    while True:
        k = int(rng.integers(4, 30)) if n is None else n
        plane = np.column_stack([rng.uniform(-2, 2, (k, 2)), np.zeros(k)])
        rot = _random_transform(rng, shift=0.0)[:3, :3]
        src = plane @ rot.T + rng.uniform(-1.0, 1.0, 3)
        dst = vr.registration.apply_transform(_random_transform(rng), src)
        if _reflection_prone(src, dst):
            return dict(source=src, target=dst)


_QUARTER_TURNS = [np.array(m) for m in (
    [[0, -1, 0], [1, 0, 0], [0, 0, 1]], [[1, 0, 0], [0, 0, -1], [0, 1, 0]],
    [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], [[0, 1, 0], [0, 0, 1], [1, 0, 0]])]


def _integer_case(rng):
    """Whole-number points in int64 moved by a quarter turn and a whole-number shift:
    the target is exact (convert to float64 before centring)."""
    n = int(rng.integers(5, 20))
    src = rng.integers(-20, 21, (n, 3))
    rot = _QUARTER_TURNS[int(rng.integers(len(_QUARTER_TURNS)))]
    if rng.random() < 0.5:
        rot = rot @ _QUARTER_TURNS[int(rng.integers(len(_QUARTER_TURNS)))]
    return dict(source=src, target=src @ rot.T + rng.integers(-50, 51, 3))


def _float32_fit(rng):
    """float32 clouds far from the origin: centring in float32 loses the translation."""
    case = _fit_case(rng, int(rng.integers(20, 60)), 0.0)
    offset = rng.uniform(200.0, 800.0, 3) * rng.choice([-1.0, 1.0], 3)
    return {k: (v * 10.0 + offset).astype(np.float32) for k, v in case.items()}


def _exact_trials(rng):
    """Inputs where log(1 - confidence) / log(1 - p**3) is a whole number (or within an
    ulp of one) in every usual form (math.log, math.log1p, numpy): ceil, not int() + 1."""
    while True:
        p = float(rng.integers(1, 8)) / 8.0 if rng.random() < 0.7 else float(
            rng.integers(1, 16)) / 16.0
        k = int(2 ** rng.integers(1, 6)) if rng.random() < 0.7 else int(rng.integers(2, 12))
        confidence = 1.0 - (1.0 - p ** 3) ** k
        if not 0.0 < confidence < 1.0:
            continue
        g = p ** 3
        forms = {math.log(1.0 - confidence) / math.log(1.0 - g),
                 math.log1p(-confidence) / math.log1p(-g),
                 float(np.log(1.0 - confidence) / np.log(1.0 - g)),
                 float(np.log1p(-confidence) / np.log1p(-g)),
                 math.log10(1.0 - confidence) / math.log10(1.0 - g)}
        if len(forms) == 1 and abs(forms.pop() - k) <= 4e-15 * k:
            return dict(p=p, confidence=confidence)


def _near_whole_trials(rng, above=True):
    """A ratio log(1 - confidence) / log(1 - p**3) = k ± 1e-10: just above a whole number
    (rounded up to k + 1; no tolerance) or just below (k), the same in every usual form
    (math.log, math.log1p, numpy)."""
    while True:
        p = float(rng.uniform(0.2, 0.9))
        k = int(rng.integers(2, 40))
        ratio = k + (1e-10 if above else -1e-10)
        confidence = -math.expm1(ratio * math.log1p(-p ** 3))
        if not 0.0 < confidence <= 0.99:
            continue
        g = p ** 3
        forms = (math.log(1.0 - confidence) / math.log(1.0 - g),
                 math.log1p(-confidence) / math.log1p(-g),
                 float(np.log(1.0 - confidence) / np.log(1.0 - g)))
        if all(math.ceil(x) == (k + 1 if above else k) for x in forms):
            return dict(p=p, confidence=confidence)


def _flat_step_case(rng):
    """ICP on a flat cloud (all points on a plane): the fit to the closest points is
    reflection-prone, so the det correction matters in the step too."""
    while True:
        n = int(rng.integers(40, 80))
        src = rng.uniform(-1, 1, (n, 3)) * [1.5, 1.0, 0.0]
        true = vr.registration.rotation_about(rng.normal(size=3), rng.uniform(3.0, 10.0),
                                              translation=rng.normal(0, 0.05, 3))
        dst = vr.registration.apply_transform(true, rng.permutation(src))
        init = vr.registration.rotation_about(rng.normal(size=3), rng.uniform(0.0, 2.0))
        moved = vr.registration.apply_transform(init, src)
        _, idx = vr.registration.nearest_neighbors(dst, moved)
        if _reflection_prone(moved, dst[idx]):
            return dict(source=src, target=dst, transform=init)


def _integer_cycle(rng, k):
    """Quarter turns with whole-number shifts, as int64 matrices: the product is exact."""
    out = []
    for _ in range(k):
        t = np.eye(4, dtype=np.int64)
        t[:3, :3] = _QUARTER_TURNS[int(rng.integers(len(_QUARTER_TURNS)))]
        t[:3, 3] = rng.integers(-5, 6, 3)
        out.append(t)
    return dict(transforms=out)


_TRANSFORMS = compare.transforms(max_angle_deg=1e-4, max_translation=1e-6)

ASSIGNMENT = Assignment(
    "registration", lesson="08", title="Registration: rigid fits, ICP, RANSAC and loop consistency",
    allowed=("numpy", "numba", "scipy"),  # scipy.spatial for neighbour search
    tasks=[
        Task("rigid_fit(source, target)", reference=_rigid_fit, compare=_TRANSFORMS, points=2.0,
             cases=[
            case("three points", source=[[0.0, 0, 0], [1, 0, 0], [0, 1, 0]],
                 target=[[1.0, 2, 3], [1, 3, 3], [0, 2, 3]]),
            random_case("exact, 10 points", seed=80, make=lambda rng: _fit_case(rng, 10, 0.0)),
            random_case("noisy, 200 points", seed=82,
                        make=lambda rng: _fit_case(rng, 200, 0.05)),
            random_case("coplanar points (a flat scan)", seed=83, make=_coplanar_case),
            random_case("integer coordinates", seed=89, make=_integer_case),
            random_case("float32 points", seed=90, make=_float32_fit),
            hidden_case("mirror image: still a rotation", make=_mirror_case),
            hidden_case("coplanar points", make=_coplanar_case),
            hidden_case("three coplanar points", make=lambda rng: _coplanar_case(rng, 3)),
            hidden_case("integer coordinates, another turn", make=_integer_case),
            hidden_case("float32 points, another motion", make=_float32_fit),
            hidden_case("large offsets", make=lambda rng: (lambda offset: {
                k: v + offset for k, v in _fit_case(rng, 50, 0.01).items()})(
                    rng.uniform(500.0, 2000.0, 3) * rng.choice([-1.0, 1.0], 3))),
        ], hint="convert to float64 first (integer and float32 points too); "
                "centre both clouds, H = sum (s - s̄)(t - t̄)ᵀ = U S Vᵀ, "
                "R = V diag(1, 1, det(V Uᵀ)) Uᵀ, t = t̄ - R s̄"),
        Task("icp_step(source, target, transform)", reference=_icp_step, compare=_TRANSFORMS,
             points=2.0, cases=[
            random_case("small rotation", seed=84, make=lambda rng: _step_case(rng, 60, 5.0)),
            random_case("identity start, 300 points", seed=85,
                        make=lambda rng: {**_step_case(rng, 300, 10.0),
                                          "transform": np.eye(4)}),
            random_case("flat cloud (det correction)", seed=86, make=_flat_step_case),
            random_case("a start with a translation", seed=96,
                        make=lambda rng: _step_case(rng, 80, 6.0, shift=0.1)),
            hidden_case("a start with a translation, another cloud", make=lambda rng:
                        _step_case(rng, int(rng.integers(60, 120)), rng.uniform(3.0, 8.0),
                                   shift=0.1)),
            hidden_case("flat cloud", make=_flat_step_case),
            hidden_case("larger rotation", make=lambda rng: _step_case(
                rng, int(rng.integers(150, 250)), rng.uniform(20.0, 30.0), min_start=0.5)),
        ], hint="move the source by transform, pair each moved point with its nearest target "
                "point, fit a rigid transform to the pairs and return fit @ transform"),
        Task("ransac_trials(p, confidence)", reference=_ransac_trials, compare=compare.EXACT,
             dtype=False, cases=[
            case("half inliers", p=0.5, confidence=0.99),
            case("few inliers", p=0.1, confidence=0.999),
            case("many inliers", p=0.9, confidence=0.95),
            case("a whole number of trials: 2", p=0.5, confidence=0.234375),
            case("a whole number of trials: 16", p=0.25, confidence=0.22273482905658715),
            case("tiny confidence: at least 1", p=0.5, confidence=1e-20),
            random_case("just above a whole number: rounded up", seed=94,
                        make=_near_whole_trials),
            random_case("just below a whole number", seed=95,
                        make=lambda rng: _near_whole_trials(rng, above=False)),
            hidden_case("almost all inliers", make=lambda rng: _trials_case(
                rng, (0.99, 0.9999), (0.1, 0.6))),
            hidden_case("very few inliers", make=lambda rng: _trials_case(
                rng, (0.01, 0.05), (0.99, 0.9999))),
            hidden_case("a whole number of trials", make=_exact_trials),
            hidden_case("just above a whole number", make=_near_whole_trials),
            hidden_case("middling", make=lambda rng: _trials_case(
                rng, (0.2, 0.8), (0.5, 0.99))),
        ], hint="N = ceil(log(1 - confidence) / log(1 - p**3)), at least 1 (math.ceil: a "
                "whole-number ratio is not rounded up further)"),
        Task("compose_cycle(transforms)", reference=_compose_cycle, compare=_TRANSFORMS, cases=[
            random_case("consistent triangle", seed=87,
                        make=lambda rng: _cycle_case(rng, 3, 0.0)),
            random_case("inconsistent square", seed=88,
                        make=lambda rng: _cycle_case(rng, 4, 12.0)),
            random_case("two views", seed=91, make=lambda rng: _cycle_case(rng, 2, 7.0)),
            random_case("one view: the transform itself", seed=92,
                        make=lambda rng: dict(transforms=[_random_transform(rng)])),
            random_case("integer matrices", seed=93, make=lambda rng: _integer_cycle(rng, 4)),
            hidden_case("long cycle", make=lambda rng: _cycle_case(
                rng, int(rng.integers(6, 10)), rng.uniform(1.0, 5.0))),
            hidden_case("integer matrices, longer", make=lambda rng: _integer_cycle(
                rng, int(rng.integers(3, 8)))),
        ], hint="transforms[0] is applied first: T_k @ ... @ T_2 @ T_1, as float64 "
                "(start from np.eye(4); the matrices may hold integers)"),
    ],
)
