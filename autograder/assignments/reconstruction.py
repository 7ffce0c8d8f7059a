"""Assignment "reconstruction" (lesson 09): normals, orientation, divergence, poles, MLS.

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
- ``mls_step(points, normals, queries, h)``: one step of the projection onto
  the point-set (MLS) surface of Amenta and Kil. For each ``(m, 3)`` query
  ``x``: the samples with ``|x - p| <= 3 h`` get weights
  ``w = exp(-|x - p|^2 / h^2)``; ``a`` is their weighted centroid and ``n``
  the weighted sum of their normals, normalised to unit length; the result is
  ``x - ((x - a) . n) n``. A query with no sample within ``3 h`` (or whose
  weighted normals cancel) gives a row of NaN. The reference is
  :func:`volvis_ref.reconstruct.mls_project` stopped after one iteration.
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


def _mls_step(points, normals, queries, h):
    return vr.reconstruct.mls_project(points, normals, queries, h=float(h), max_iter=1,
                                      tol=1e300)


def _noisy_sphere(rng, n, m, *, scale=1.0):
    """Noisy unit-sphere samples with their normals (times ``scale``) and queries near it."""
    p, nrm = vr.datasets.sample_sphere(n, rng=int(rng.integers(1 << 30)))
    p = p + 0.02 * rng.standard_normal(p.shape)
    q = vr.datasets.sample_sphere(m, rng=int(rng.integers(1 << 30)))[0]
    q = q * rng.uniform(0.8, 1.2, (m, 1))
    return dict(points=p, normals=nrm * scale, queries=q, h=float(rng.uniform(0.12, 0.25)))


def _wavy_curve(rng):
    """Samples of a noisy curve in the plane k = 0 (normals in that plane), queries beside it."""
    t = np.sort(rng.uniform(0.0, 2.0 * np.pi, int(rng.integers(80, 160))))
    r = 1.0 + 0.15 * np.cos(3.0 * t)
    dr = -0.45 * np.sin(3.0 * t)
    p = np.c_[r * np.cos(t), r * np.sin(t), np.zeros_like(t)]
    tangent = np.c_[dr * np.cos(t) - r * np.sin(t), dr * np.sin(t) + r * np.cos(t), 0.0 * t]
    nrm = np.c_[tangent[:, 1], -tangent[:, 0], 0.0 * t]
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    p[:, :2] += 0.02 * rng.standard_normal((len(t), 2))
    s = rng.uniform(0.0, 2.0 * np.pi, 20)
    q = np.c_[np.cos(s), np.sin(s), 0.0 * s] * rng.uniform(0.8, 1.25, (20, 1))
    return dict(points=p, normals=nrm, queries=q, h=0.2)


def _with_far_queries(rng):
    """Sphere samples; some queries farther than ``3 h`` from every sample (NaN rows)."""
    d = _noisy_sphere(rng, 300, 12)
    far = rng.normal(size=(4, 3))
    far *= (1.0 + 3.0 * d["h"] + rng.uniform(0.1, 1.0, (4, 1))) / np.linalg.norm(far, axis=1,
                                                                                 keepdims=True)
    d["queries"] = np.vstack([d["queries"], far])[rng.permutation(16)]
    return d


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


def _raw_normal(neighbours):
    """The eigenvector the reference starts from, before its sign is fixed."""
    p = np.asarray(neighbours, dtype=np.float64)
    centred = p - p.mean(axis=0)
    return np.linalg.eigh(centred.T @ centred)[1][:, 0]


def _sign_trap(rng, rule):
    """A noisy plane patch whose raw eigenvector gets the wrong sign from a wrong rule.

    ``rule="largest"``: the raw vector's component of largest magnitude is negative
    and another is positive, so "make the largest (signed) component positive" keeps
    the wrong sign (as does no rule at all). ``rule="first"``: the first component
    is not the largest in magnitude and has the other sign, so "make the first
    component positive" flips it wrongly.
    """
    while True:
        normal = rng.normal(size=3)
        patch = _plane_patch(rng, int(rng.integers(8, 30)), normal)
        raw = _raw_normal(patch)
        k = int(np.argmax(np.abs(raw)))
        if np.sort(np.abs(raw))[-2] > 0.9 * abs(raw[k]):
            continue  # keep the largest component clear of the runner-up
        if rule == "largest" and raw[k] < 0 < raw.max():
            return dict(neighbours=patch)
        if rule == "first" and k != 0 and raw[0] * raw[k] < 0 and abs(raw[0]) > 0.1:
            return dict(neighbours=patch)
        if rule == "sum" and raw.sum() * raw[k] < 0 and abs(raw.sum()) > 0.05:
            return dict(neighbours=patch)


def _lattice_plane(rng):
    """Whole-number points exactly on a plane a x + b y + c z = d, as int64."""
    while True:  # a single component of largest magnitude (no tie for the sign rule)
        normal = rng.integers(-3, 4, 3)
        size = np.sort(np.abs(normal))
        if np.count_nonzero(normal) >= 2 and size[2] > size[1]:
            break
    u = np.cross(normal, [1, 0, 0] if normal[1] or normal[2] else [0, 1, 0])
    v = np.cross(normal, u)
    k = int(rng.integers(6, 15))
    a, b = rng.integers(-3, 4, (2, k))
    return dict(neighbours=rng.integers(-10, 11, 3) + a[:, None] * u + b[:, None] * v)


def _perpendicular_normals(rng):
    """Whole numbers (exact in any order of operations); a third of the normals are
    exactly perpendicular to their line of sight: kept."""
    n = int(rng.integers(12, 30))
    points = rng.integers(-5, 6, (n, 3)).astype(np.float64)
    viewpoint = rng.integers(-5, 6, 3).astype(np.float64)
    normals = rng.integers(-3, 4, (n, 3)).astype(np.float64)
    sight = viewpoint - points
    for i in range(0, n, 3):
        w = rng.integers(-3, 4, 3)
        normals[i] = np.cross(sight[i], w)  # perpendicular (or zero)
    return dict(normals=normals, viewpoint=viewpoint, points=points)


def _tangent_poles(rng):
    """Whole-number samples, normals and poles; some poles exactly on the tangent plane
    of their sample, ``(pole - sample) . normal = 0``: not inside."""
    n = int(rng.integers(10, 30))
    samples = rng.integers(-5, 6, (n, 3)).astype(np.float64)
    normals = rng.integers(-3, 4, (n, 3)).astype(np.float64)
    normals[np.all(normals == 0, axis=1), 2] = 1.0
    offsets = rng.integers(-4, 5, (n, 3)).astype(np.float64)
    flat = rng.random(n) < 0.4
    offsets[flat] = np.cross(normals[flat], rng.integers(-3, 4, (int(flat.sum()), 3)))
    return dict(poles=samples + offsets, samples=samples, normals=normals)


_FIELD = np.stack(np.meshgrid(*[np.linspace(0, 1, 5)] * 3, indexing="ij"), axis=-1) ** 2

ASSIGNMENT = Assignment(
    "reconstruction", lesson="09",
    title=("Surface reconstruction: normals, orientation, Poisson's divergence, poles, "
           "MLS projection"),
    allowed=("numpy", "numba", "scipy"),  # scipy.spatial for neighbour search
    tasks=[
        Task("pca_normal(neighbours)", reference=_pca_normal,
             compare=compare.arrays(rtol=1e-6, atol=1e-8), points=1, cases=[
            case("plane z = 0", neighbours=[[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]),
            case("plane x = 2, sign", neighbours=[[2, 0, 0], [2, 1, 0], [2, 0, 1],
                                                  [2, 1, 1], [2, 3, 2]]),
            random_case("tilted noisy patch", seed=1,
                        make=lambda rng: dict(neighbours=_plane_patch(rng, 30, [1, 2, -3]))),
            random_case("sign: largest |component|, not largest component", seed=11,
                        make=lambda rng: _sign_trap(rng, "largest")),
            random_case("sign: largest |component|, not the first", seed=12,
                        make=lambda rng: _sign_trap(rng, "first")),
            random_case("sign: largest |component|, not the sum", seed=20,
                        make=lambda rng: _sign_trap(rng, "sum")),
            random_case("integer points on a plane", seed=13, make=_lattice_plane),
            random_case("float32 points", seed=14, make=lambda rng: dict(
                neighbours=_plane_patch(rng, 20, [-2, 1, 0.5]).astype(np.float32))),
            hidden_case("patch, negative dominant", make=lambda rng: dict(
                neighbours=_plane_patch(rng, int(rng.integers(10, 30)),
                                        _negative_dominant(rng)))),
            hidden_case("sign trap: largest component", make=lambda rng: _sign_trap(
                rng, "largest")),
            hidden_case("sign trap: first component", make=lambda rng: _sign_trap(
                rng, "first")),
            hidden_case("integer lattice plane", make=_lattice_plane),
        ], hint="work in float64 on a copy (integer and float32 points too); the eigenvector "
                "of the smallest eigenvalue, negated when its component of largest "
                "magnitude (np.argmax(np.abs(n))) is negative"),
        Task("orient_towards(normals, viewpoint, points)", reference=_orient_towards,
             compare=compare.EXACT, points=1, cases=[
            case("two points", normals=[[0, 0, 1], [0, 0, 1]], viewpoint=[0, 0, 5],
                 points=[[0, 0, 0], [0, 0, 10]]),
            case("perpendicular keeps", normals=[[1, 0, 0]], viewpoint=[0, 0, 5],
                 points=[[0, 0, 0]]),
            random_case("random", seed=3, make=lambda rng: dict(
                normals=rng.standard_normal((50, 3)), viewpoint=rng.uniform(-3, 3, 3),
                points=rng.standard_normal((50, 3)))),
            random_case("exactly perpendicular: kept", seed=15, make=_perpendicular_normals),
            case("integer normals", normals=np.array([[0, 0, 1], [0, 1, 0], [1, 0, 0],
                                                      [0, 0, -2]]),
                 viewpoint=[0.0, 0.0, -5.0], points=[[0, 0, 0], [0, 0, 0], [1, 1, 1],
                                                     [2, 2, 2]]),
            hidden_case("scanner far away", make=lambda rng: dict(
                normals=rng.standard_normal((40, 3)), viewpoint=_far_viewpoint(rng),
                points=rng.standard_normal((40, 3)))),
            hidden_case("perpendicular normals, whole numbers", make=_perpendicular_normals),
            hidden_case("integer normals, random", make=lambda rng: dict(
                normals=rng.integers(-3, 4, (30, 3)), viewpoint=rng.uniform(-3, 3, 3),
                points=rng.standard_normal((30, 3)))),
        ], hint="a new float64 array (never change the caller's normals in place); negate "
                "where (viewpoint - p) . n < 0, keep where it is 0"),
        Task("divergence(field, spacing)", reference=_divergence,
             compare=compare.arrays(rtol=1e-9, atol=1e-12), points=1, cases=[
            case("x^2 + y^2 + z^2 components", field=_FIELD, spacing=(0.25, 0.25, 0.25)),
            random_case("random, anisotropic", seed=5, make=lambda rng: dict(
                field=rng.standard_normal((4, 5, 6, 3)), spacing=(0.5, 1.0, 2.0))),
            random_case("two samples along k", seed=16, make=lambda rng: dict(
                field=rng.standard_normal((4, 3, 2, 3)), spacing=(0.5, 2.0, 0.25))),
            random_case("float32 field", seed=17, make=lambda rng: dict(
                field=rng.standard_normal((3, 4, 5, 3)).astype(np.float32),
                spacing=(1.0, 0.5, 0.25))),
            random_case("integer field, whole-number spacing", seed=18, make=lambda rng: dict(
                field=rng.integers(-5, 6, (4, 4, 3, 3)), spacing=(1, 2, 3))),
            hidden_case("two samples along an axis", make=lambda rng: (lambda shape: dict(
                field=rng.standard_normal(shape + (3,)), spacing=_distinct_spacings(rng)))(
                    tuple(np.where(np.arange(3) == rng.integers(0, 3), 2,
                                   rng.integers(3, 7, 3)).tolist()))),
            hidden_case("float32 field, anisotropic", make=lambda rng: dict(
                field=rng.standard_normal(tuple(rng.integers(2, 6, 3)) + (3,)).astype(
                    np.float32), spacing=_distinct_spacings(rng))),
        ], hint="float64 (np.asarray(field, dtype=np.float64)); spacing[a] along axis a; "
                "one-sided differences at the borders, as np.gradient"),
        Task("pole_is_inside(poles, samples, normals)", reference=_pole_is_inside,
             compare=compare.EXACT, points=1, cases=[
            case("one in, one out", poles=[[0, 0, 0], [0, 0, 3]],
                 samples=[[0, 0, 1], [0, 0, 1]], normals=[[0, 0, 1], [0, 0, 1]]),
            random_case("sphere", seed=7, make=lambda rng: _sphere_poles(rng, 60)),
            case("pole on the tangent plane: not inside", poles=[[1, 0, 1], [0, 2, 0]],
                 samples=[[0, 0, 1], [0, 0, 0]], normals=[[0, 0, 1], [1, 0, 0]]),
            random_case("whole numbers, some on the tangent plane", seed=19,
                        make=_tangent_poles),
            hidden_case("sphere, many", make=lambda rng: _sphere_poles(
                rng, int(rng.integers(200, 400)))),
            hidden_case("on the tangent plane", make=_tangent_poles),
        ], hint="d = poles - samples, one dot product per row with its normal; strictly "
                "negative is inside (a pole on the tangent plane, product 0, is not)"),
        Task("mls_step(points, normals, queries, h)", reference=_mls_step,
             compare=compare.arrays(rtol=1e-9, atol=1e-9), points=2, cases=[
            case("flat patch z = 0, queries above and below",
                 points=np.array([[i, j, 0.0] for i in np.linspace(-1, 1, 9)
                                  for j in np.linspace(-1, 1, 9)]),
                 normals=np.tile([0.0, 0.0, 1.0], (81, 1)),
                 queries=[[0.1, 0.2, 0.5], [-0.3, 0.0, -0.25]], h=0.5),
            random_case("noisy sphere", seed=21, make=lambda rng: _noisy_sphere(rng, 400, 15)),
            random_case("noisy curve in the plane k = 0", seed=22, make=_wavy_curve),
            random_case("queries with no sample within 3 h: NaN", seed=23,
                        make=_with_far_queries),
            random_case("normals of length 2: normalise the mean normal", seed=24,
                        make=lambda rng: _noisy_sphere(rng, 300, 10, scale=2.0)),
            hidden_case("noisy sphere, many queries", make=lambda rng: _noisy_sphere(
                rng, int(rng.integers(300, 600)), int(rng.integers(20, 40)))),
            hidden_case("far queries", make=_with_far_queries),
            hidden_case("curve", make=_wavy_curve),
        ], hint="for one query x: d2 = ((points - x)**2).sum(1); keep d2 <= (3 h)**2; "
                "w = exp(-d2 / h**2); a = (w[:, None] * p).sum(0) / w.sum(); "
                "n = (w[:, None] * normals).sum(0), then n / |n|; return x - ((x - a) @ n) * n. "
                "Loop over the queries; a row of NaN where no sample is kept"),
    ],
)
