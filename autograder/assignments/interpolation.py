"""Assignment "interpolation" (lesson 02): nearest, linear, bilinear, trilinear,
Catmull-Rom cubic, inverse-distance weighting and gradients.

Unit spacing and origin 0 unless a task says otherwise; points outside the
domain give NaN.
"""

from __future__ import annotations

import numpy as np

import volvis_ref as vr
from autograder import compare
from autograder.assignments import Assignment, Task, case, hidden_case, random_case


def _lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1


def _on_finite(interpolate, values, x):
    """``interpolate`` at the finite ``x``; NaN at NaN ``x`` (volvis_ref rejects those)."""
    x = np.asarray(x, dtype=np.float64)
    out = np.full(x.shape, np.nan)
    finite = np.isfinite(x)
    if np.any(finite):
        out[finite] = interpolate(values, x[finite])
    return out


def _nearest_1d(values, x):
    return _on_finite(vr.interpolate.nearest, values, x)


def _linear_1d(values, x):
    return _on_finite(vr.interpolate.linear, values, x)


def _cubic_1d(values, x):
    return _on_finite(vr.interpolate.cubic, values, x)


def _catmull_rom_weights(t):
    """Weights of the samples at offsets -1, 0, 1, 2 (Catmull & Rom 1974, tension 1/2)."""
    t = np.asarray(t, dtype=np.float64)
    t2, t3 = t * t, t * t * t
    return np.stack([(-t3 + 2.0 * t2 - t) / 2.0,
                     (3.0 * t3 - 5.0 * t2 + 2.0) / 2.0,
                     (-3.0 * t3 + 4.0 * t2 + t) / 2.0,
                     (t3 - t2) / 2.0], axis=1)


def _gradient(volume, spacing):
    return vr.interpolate.gradient(volume, spacing=spacing)


_RAMP = np.array([0.0, 1.0, 4.0, 9.0, 16.0, 25.0])
_IMAGE = np.arange(12.0).reshape(3, 4) ** 1.5
_CUBE = np.arange(8.0).reshape(2, 2, 2) ** 2


def _shape(rng, low, high, ndim=3):
    return tuple(int(n) for n in rng.integers(low, high + 1, ndim))


def _outside(rng, shape, n):
    """``n`` index-space points just outside the box ``[0, shape - 1]``, each on a random side."""
    top = np.array(shape, dtype=np.float64) - 1.0
    points = rng.uniform(0.0, 1.0, (n, len(shape))) * top
    axis = rng.integers(0, len(shape), n)
    beyond = rng.uniform(0.01, 1.5, n)
    low = rng.random(n) < 0.5
    points[np.arange(n), axis] = np.where(low, -beyond, top[axis] + beyond)
    return points


def _on_faces(rng, shape, n):
    """``n`` points on the faces of the box ``[0, shape - 1]`` (random faces, inside)."""
    top = np.array(shape, dtype=np.float64) - 1.0
    points = rng.uniform(0.0, 1.0, (n, len(shape))) * top
    axis = rng.integers(0, len(shape), n)
    points[np.arange(n), axis] = np.where(rng.random(n) < 0.5, 0.0, top[axis])
    return points


def _inside_and_outside(rng, shape, n_inside, n_outside):
    top = np.array(shape, dtype=np.float64) - 1.0
    points = np.concatenate([rng.uniform(0.0, 1.0, (n_inside, len(shape))) * top,
                             _outside(rng, shape, n_outside)])
    return points[rng.permutation(len(points))]


def _nan_x(rng):
    n = int(rng.integers(4, 20))
    x = rng.uniform(0.0, n - 1.0, int(rng.integers(4, 12)))
    x[rng.choice(len(x), int(rng.integers(1, 4)), replace=False)] = np.nan
    return dict(values=rng.normal(size=n), x=x)


def _nan_in_the_data(rng):
    """One NaN sample: NaN on the two intervals beside it, numbers elsewhere."""
    n = int(rng.integers(5, 13))
    k = int(rng.integers(1, n - 1))
    values = rng.normal(size=n)
    values[k] = np.nan
    others = [i for i in range(n - 1) if i not in (k - 1, k)]
    intervals = np.concatenate([[k - 1, k], rng.choice(others, min(len(others), 3),
                                                       replace=False)])
    x = intervals + rng.uniform(0.05, 0.95, len(intervals))
    return dict(values=values, x=x[rng.permutation(len(x))])


def _nan_in_the_image(rng):
    """One NaN pixel: NaN in the four cells around it, numbers in cells away from it."""
    ni, nj = _shape(rng, 5, 8, 2)
    r, c = int(rng.integers(1, ni - 1)), int(rng.integers(1, nj - 1))
    image = rng.random((ni, nj))
    image[r, c] = np.nan
    near = [(r - 1, c - 1), (r - 1, c), (r, c - 1), (r, c)]
    far = [(i, j) for i in range(ni - 1) for j in range(nj - 1)
           if not (i in (r - 1, r) and j in (c - 1, c))]
    cells = np.array(near + [far[k] for k in rng.choice(len(far), 4, replace=False)], float)
    points = cells + rng.uniform(0.05, 0.95, cells.shape)
    return dict(image=image, points=points[rng.permutation(len(points))])


def _trilinear_physical_outside(rng):
    shape = _shape(rng, 3, 6)
    spacing = rng.uniform(0.25, 4.0, 3)
    origin = rng.uniform(1.0, 10.0, 3) * rng.choice([-1.0, 1.0], 3)
    index = (rng.uniform(-1.0, 1.0, (100, 3)) * 0.2
             + rng.uniform(0.0, 1.0, (100, 3)) * np.array(shape))
    return dict(volume=rng.random(shape), spacing=tuple(spacing), origin=tuple(origin),
                points=origin + index * spacing)


def _far_corner(rng):
    """The origin and the far corner, in exact binary fractions (so exactly on the corners)."""
    shape = _shape(rng, 2, 5)
    spacing = rng.integers(1, 13, 3) / 4.0
    origin = -rng.integers(1, 41, 3) / 4.0
    far = origin + (np.array(shape) - 1) * spacing
    points = np.array([far, origin]) if rng.random() < 0.5 else np.array([origin, far])
    return dict(volume=rng.random(shape), spacing=tuple(spacing), origin=tuple(origin),
                points=points)


def _nan_planes_far_faces(rng):
    """NaN on the planes j = 0 and k = 0, points on the far faces j = n1 - 1 and
    k = n2 - 1 (and the far face i = n0 - 1) away from the NaN: the cells of those
    points hold no NaN, but the cells one step beyond them do (through the memory
    layout: [i, n1, k] is [i + 1, 0, k]), so a cell index that is not clipped to n - 2
    shows even where reading past the array is not checked."""
    shape = _shape(rng, 3, 6)
    volume = rng.normal(size=shape)
    volume[:, 0, :] = np.nan
    volume[:, :, 0] = np.nan
    top = np.array(shape, dtype=np.float64) - 1.0
    n = int(rng.integers(12, 25))
    points = np.column_stack([rng.uniform(0.0, top[0], n), rng.uniform(1.0, top[1], n),
                              rng.uniform(1.0, top[2], n)])
    face = rng.integers(0, 3, n)
    points[np.arange(n), face] = top[face]
    return dict(volume=volume, points=points)


def _nan_planes_far_faces_physical(rng):
    """:func:`_nan_planes_far_faces` in physical coordinates (binary fractions, exact)."""
    inputs = _nan_planes_far_faces(rng)
    spacing = rng.integers(1, 13, 3) / 4.0
    origin = rng.integers(-40, 41, 3) / 4.0
    index = np.round(inputs["points"] * 8.0) / 8.0
    index[:, 1:] = np.maximum(index[:, 1:], 1.0)
    return dict(volume=inputs["volume"], spacing=tuple(spacing), origin=tuple(origin),
                points=origin + index * spacing)


def _cubic_random(rng):
    """Random samples, with points in the first and the last intervals (clamped taps)."""
    n = int(rng.integers(8, 17))
    x = np.concatenate([rng.uniform(-1.0, n, 90), rng.uniform(0.0, 1.0, 5),
                        rng.uniform(n - 2.0, n - 1.0, 5)])
    return dict(values=rng.normal(size=n), x=x[rng.permutation(len(x))])


def _two_samples(rng):
    """Two samples, at t = 0, 1/2 and 1 (there clamped and wrapped taps agree)."""
    x = np.concatenate([[0.0, 0.5, 1.0], rng.choice([0.0, 0.5, 1.0], int(rng.integers(0, 6)))])
    return dict(values=rng.normal(0.0, 3.0, 2), x=x[rng.permutation(len(x))])


def _not_one(rng, n):
    """``n`` spacings away from 1 (so forgetting the spacing shows)."""
    return tuple(np.where(rng.random(n) < 0.5, rng.uniform(0.2, 0.8, n), rng.uniform(1.3, 3.0, n)))


def _two_samples_along_an_axis(rng):
    shape = list(_shape(rng, 3, 7))
    shape[int(rng.integers(0, 3))] = 2
    return dict(volume=rng.random(tuple(shape)), spacing=_not_one(rng, 3))


def _quadratic(rng):
    a, b, c, d, e = rng.normal(size=5)
    return dict(volume=np.fromfunction(lambda i, j, k: a * i * i + b * j * k + c * k * k
                                       + d * i + e, _shape(rng, 4, 7)),
                spacing=(1.0, 1.0, 1.0))

ASSIGNMENT = Assignment(
    "interpolation", lesson="02",
    title="Interpolation: nearest, linear, cubic, scattered and gradients", tasks=[
        Task("lerp(f0, f1, t)", reference=_lerp, compare=compare.ROUNDING, cases=[
            case("ends and middle", f0=[0.0, 0.0, 2.0], f1=[1.0, 1.0, 4.0],
                 t=[0.0, 1.0, 0.5]),
            random_case("random", seed=31, make=lambda rng: dict(
                f0=rng.normal(size=50), f1=rng.normal(size=50), t=rng.random(50))),
            case("exact ends at large magnitudes", f0=[1e20, -3e18, 1.0, 5e15],
                 f1=[1.0, 2.0, -1e19, -5e15], t=[1.0, 1.0, 0.0, 1.0]),
            case("integers", f0=np.array([0, 2, -3, 7]), f1=np.array([4, 6, 1, 7]),
                 t=np.array([0, 1, 2, -1])),
            hidden_case("2D arrays", make=lambda rng: (lambda shape: dict(
                f0=rng.normal(size=shape), f1=rng.normal(size=shape),
                t=rng.random(shape)))(_shape(rng, 2, 8, 2))),
            hidden_case("exact ends, large magnitudes", make=lambda rng: (lambda n: dict(
                f0=rng.normal(size=n) * 10.0 ** rng.integers(14, 21, n),
                f1=rng.normal(size=n), t=rng.choice([0.0, 1.0], n)))(
                    int(rng.integers(4, 12)))),
            hidden_case("extrapolation t outside [0, 1]", make=lambda rng: dict(
                f0=rng.normal(size=6), f1=rng.normal(size=6),
                t=np.concatenate([-rng.uniform(0.01, 2.0, 3), 1.0 + rng.uniform(0.01, 2.0, 3)]))),
        ], hint="(1 - t) * f0 + t * f1"),
        Task("nearest_1d(values, x)", reference=_nearest_1d, compare=compare.EXACT, cases=[
            case("at and between samples", values=_RAMP, x=[0.0, 2.0, 2.2, 3.7, 5.0]),
            case("ties round up", values=_RAMP, x=[0.5, 1.5, 4.5]),
            case("outside -> NaN", values=_RAMP, x=[-0.1, 5.2, -3.0, 5.0, 4.6]),
            hidden_case("random", make=lambda rng: (lambda n: dict(
                values=rng.normal(size=n), x=rng.uniform(-1, n, 100)))(
                    int(rng.integers(10, 30)))),
            hidden_case("NaN x", make=_nan_x),
        ], hint="index floor(x + 0.5); NaN where x < 0 or x > n - 1"),
        Task("linear_1d(values, x)", reference=_linear_1d, compare=compare.ROUNDING, cases=[
            case("at samples", values=_RAMP, x=[0.0, 1.0, 4.0, 5.0]),
            case("between samples", values=_RAMP, x=[0.5, 2.25, 4.75]),
            case("outside -> NaN", values=_RAMP, x=[-0.5, 5.5, 2.0]),
            hidden_case("random", make=lambda rng: (lambda n: dict(
                values=rng.normal(size=n), x=rng.uniform(-1, n, 200)))(
                    int(rng.integers(15, 40)))),
            hidden_case("NaN in the data", make=_nan_in_the_data),
        ], hint="i = floor(x) clipped to n - 2, t = x - i, (1 - t) v[i] + t v[i + 1]"),
        Task("bilinear(image, points)",
             reference=lambda image, points: vr.interpolate.bilinear(image, points),
             compare=compare.ROUNDING, cases=[
            case("grid points", image=_IMAGE, points=[[0.0, 0.0], [1.0, 2.0], [2.0, 3.0]]),
            case("cell centres and edges", image=_IMAGE,
                 points=[[0.5, 0.5], [1.5, 2.5], [0.0, 1.5], [2.0, 0.25], [1.25, 3.0]]),
            case("outside -> NaN", image=_IMAGE,
                 points=[[-0.5, 1.0], [1.0, 3.5], [2.5, 2.5], [1.0, 1.0]]),
            hidden_case("random", make=lambda rng: (lambda shape: dict(
                image=rng.random(shape), points=_inside_and_outside(rng, shape, 80, 20)))(
                    _shape(rng, 4, 10, 2))),
            hidden_case("NaN in the image", make=_nan_in_the_image),
        ], hint="interpolate along axis 0 on both rows of the cell, then along axis 1; "
                "clip the cell index so the last row/column is inside"),
        Task("trilinear(volume, points)",
             reference=lambda volume, points: vr.interpolate.trilinear(volume, points),
             compare=compare.ROUNDING, points=2.0, cases=[
            case("corners and centre", volume=_CUBE,
                 points=[[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.5, 0.5, 0.5], [1.0, 0.0, 1.0]]),
            random_case("random inside", seed=36, make=lambda rng: dict(
                volume=rng.random((4, 5, 6)), points=rng.uniform(0, 3, (50, 3)))),
            case("outside -> NaN", volume=_CUBE,
                 points=[[-0.5, 0.5, 0.5], [0.5, 1.5, 0.5], [0.5, 0.5, 0.5]]),
            random_case("far faces, NaN beyond them", seed=37, make=_nan_planes_far_faces),
            hidden_case("far faces next to NaN", make=_nan_planes_far_faces),
            hidden_case("faces of the volume", make=lambda rng: (lambda shape: dict(
                volume=rng.random(shape), points=_on_faces(rng, shape, 30)))(
                    _shape(rng, 2, 6))),
            hidden_case("random with outside points", make=lambda rng: (lambda shape: dict(
                volume=rng.normal(size=shape),
                points=_inside_and_outside(rng, shape, 150, 50)))(_shape(rng, 3, 7))),
        ], hint="eight corners of the cell around floor(p) (clipped to n - 2), weights "
                "products of (1 - t) and t per axis"),
        Task("trilinear_physical(volume, points, spacing, origin)",
             reference=lambda volume, points, spacing, origin: vr.interpolate.trilinear(
                 volume, points, spacing=spacing, origin=origin), compare=compare.ROUNDING, cases=[
            case("unit spacing, shifted origin", volume=_CUBE, spacing=(1.0, 1.0, 1.0),
                 origin=(10.0, 20.0, 30.0), points=[[10.5, 20.5, 30.5], [11.0, 20.0, 30.0]]),
            random_case("anisotropic", seed=39, make=lambda rng: dict(
                volume=rng.random((4, 5, 6)), spacing=(0.5, 2.0, 0.25),
                origin=(-1.0, 0.5, 2.0),
                points=np.column_stack([rng.uniform(-1.0, 0.5, 30), rng.uniform(0.5, 8.5, 30),
                                        rng.uniform(2.0, 3.25, 30)]))),
            case("outside -> NaN", volume=_CUBE, spacing=(2.0, 2.0, 2.0),
                 origin=(0.0, 0.0, 0.0), points=[[2.5, 1.0, 1.0], [1.0, 1.0, 1.0]]),
            hidden_case("random with outside points", make=_trilinear_physical_outside),
            hidden_case("far corner", make=_far_corner),
            random_case("far faces, NaN beyond them", seed=40,
                        make=_nan_planes_far_faces_physical),
            hidden_case("far faces next to NaN", make=_nan_planes_far_faces_physical),
        ], hint="index coordinates = (points - origin) / spacing, then trilinear"),
        Task("catmull_rom_weights(t)", reference=_catmull_rom_weights, compare=compare.ROUNDING,
             cases=[
            case("t = 0, 1/2, 1", t=[0.0, 0.5, 1.0]),
            random_case("random t", seed=41, make=lambda rng: dict(t=rng.random(20))),
            # the empty input's answer is no secret: a visible case
            case("no t", t=np.zeros(0)),
            hidden_case("many t", make=lambda rng: dict(
                t=rng.random(int(rng.integers(300, 700))))),
        ], hint="at t = 0 the weights are (0, 1, 0, 0), at t = 1/2 (-1, 9, 9, -1) / 16"),
        Task("cubic_1d(values, x)", reference=_cubic_1d,
             compare=compare.arrays(rtol=1e-11, atol=1e-12), cases=[
            case("at samples", values=_RAMP, x=[0.0, 2.0, 5.0]),
            case("between samples", values=_RAMP, x=[1.5, 2.25, 3.75]),
            case("near the ends (clamped)", values=_RAMP, x=[0.25, 4.5, 4.9]),
            case("outside -> NaN", values=_RAMP, x=[-0.1, 5.1]),
            hidden_case("random", make=_cubic_random),
            hidden_case("two samples", make=_two_samples),
        ], hint="samples i - 1, i, i + 1, i + 2 with indices clamped to [0, n - 1], "
                "weighted by catmull_rom_weights(x - i)"),
        Task("idw(samples, values, queries, power)",
             reference=lambda samples, values, queries, power: vr.interpolate.idw(
                 values, queries, samples=samples, power=power),
             compare=compare.arrays(rtol=1e-10, atol=1e-12), cases=[
            case("queries on samples", samples=[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
                 values=[1.0, 2.0, 3.0], queries=[[1.0, 0.0], [0.0, 1.0]], power=2.0),
            case("between samples", samples=[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
                 values=[1.0, 2.0, 3.0], queries=[[0.5, 0.5], [0.25, 0.0]], power=2.0),
            random_case("random 2D, power 1", seed=44, make=lambda rng: dict(
                samples=rng.random((20, 2)), values=rng.normal(size=20),
                queries=rng.random((30, 2)), power=1.0)),
            hidden_case("random 3D, power 3", make=lambda rng: (lambda n: dict(
                samples=rng.random((n, 3)), values=rng.normal(size=n),
                queries=rng.random((50, 3)), power=3.0))(int(rng.integers(20, 60)))),
            hidden_case("queries coincide with samples", make=lambda rng: (lambda s: dict(
                samples=s, values=rng.normal(size=len(s)),
                queries=np.concatenate([s[rng.choice(len(s), 5, replace=False)],
                                        rng.random((5, 2))])[rng.permutation(10)],
                power=float(rng.uniform(1.0, 3.0))))(rng.random((int(rng.integers(8, 25)), 2)))),
        ], hint="weights 1 / distance ** power over all samples, normalised; "
                "return the sample's value where a distance is 0"),
        Task("gradient(volume, spacing)", reference=_gradient, compare=compare.ROUNDING, cases=[
            case("linear ramp", volume=np.add.outer(np.add.outer(np.arange(4.0),
                                                                 2 * np.arange(5.0)),
                                                    -np.arange(3.0)),
                 spacing=(1.0, 1.0, 1.0)),
            random_case("random, unit spacing", seed=47, make=lambda rng: dict(
                volume=rng.random((4, 5, 6)), spacing=(1.0, 1.0, 1.0))),
            random_case("anisotropic spacing", seed=48, make=lambda rng: dict(
                volume=rng.random((5, 4, 3)), spacing=(0.5, 2.0, 1.5))),
            hidden_case("two samples along an axis", make=_two_samples_along_an_axis),
            hidden_case("quadratic", make=_quadratic),
        ], hint="central differences (f[i+1] - f[i-1]) / (2 h) inside, one-sided "
                "(f[1] - f[0]) / h at the borders; stack the three into (*shape, 3)"),
    ],
)
