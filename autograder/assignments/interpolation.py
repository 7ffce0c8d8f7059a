"""Assignment "interpolation" (lesson 02): nearest, linear, bilinear, trilinear,
Catmull-Rom cubic, inverse-distance weighting and gradients.

Unit spacing and origin 0 unless a task says otherwise; points outside the
domain give NaN.
"""

from __future__ import annotations

import numpy as np

import volvis_ref as vr
from autograder import compare
from autograder.assignments import Assignment, Task, case, random_case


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


def _with_nan_image(seed):
    rng = np.random.default_rng(seed)
    img = rng.random((5, 6))
    img[2, 3] = np.nan
    return img


_NAN_IMAGE = _with_nan_image(30)

ASSIGNMENT = Assignment(
    "interpolation",
    title="Interpolation: nearest, linear, cubic, scattered and gradients",
    lesson="02",
    blocked=("volvis_ref.interpolate",),
    tasks=[
        Task(
            "lerp(f0, f1, t)",
            reference=_lerp,
            cases=[
                case("ends and middle", f0=[0.0, 0.0, 2.0], f1=[1.0, 1.0, 4.0],
                     t=[0.0, 1.0, 0.5]),
                random_case("random", seed=31, make=lambda rng: dict(
                    f0=rng.normal(size=50), f1=rng.normal(size=50), t=rng.random(50))),
                random_case("2D arrays", hidden=True, seed=32, make=lambda rng: dict(
                    f0=rng.normal(size=(4, 5)), f1=rng.normal(size=(4, 5)),
                    t=rng.random((4, 5)))),
                case("extrapolation t outside [0, 1]", hidden=True, f0=[1.0, 1.0],
                     f1=[3.0, 3.0], t=[-0.5, 2.0]),
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="(1 - t) * f0 + t * f1",
        ),
        Task(
            "nearest_1d(values, x)",
            reference=_nearest_1d,
            cases=[
                case("at and between samples", values=_RAMP, x=[0.0, 2.0, 2.2, 3.7, 5.0]),
                case("ties round up", values=_RAMP, x=[0.5, 1.5, 4.5]),
                case("outside -> NaN", values=_RAMP, x=[-0.1, 5.2, -3.0, 5.0, 4.6]),
                random_case("random", hidden=True, seed=33, make=lambda rng: dict(
                    values=rng.normal(size=20), x=rng.uniform(-1, 20, 100))),
                case("NaN x", hidden=True, values=_RAMP, x=[np.nan, 1.0]),
            ],
            compare=compare.arrays(rtol=0.0, atol=0.0),
            hint="index floor(x + 0.5); NaN where x < 0 or x > n - 1",
        ),
        Task(
            "linear_1d(values, x)",
            reference=_linear_1d,
            cases=[
                case("at samples", values=_RAMP, x=[0.0, 1.0, 4.0, 5.0]),
                case("between samples", values=_RAMP, x=[0.5, 2.25, 4.75]),
                case("outside -> NaN", values=_RAMP, x=[-0.5, 5.5, 2.0]),
                random_case("random", hidden=True, seed=34, make=lambda rng: dict(
                    values=rng.normal(size=30), x=rng.uniform(-1, 30, 200))),
                case("NaN in the data", hidden=True,
                     values=np.array([0.0, 1.0, np.nan, 3.0, 4.0]), x=[0.5, 1.5, 3.5]),
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="i = floor(x) clipped to n - 2, t = x - i, (1 - t) v[i] + t v[i + 1]",
        ),
        Task(
            "bilinear(image, points)",
            reference=lambda image, points: vr.interpolate.bilinear(image, points),
            cases=[
                case("grid points", image=_IMAGE, points=[[0.0, 0.0], [1.0, 2.0], [2.0, 3.0]]),
                case("cell centres and edges", image=_IMAGE,
                     points=[[0.5, 0.5], [1.5, 2.5], [0.0, 1.5], [2.0, 0.25], [1.25, 3.0]]),
                case("outside -> NaN", image=_IMAGE,
                     points=[[-0.5, 1.0], [1.0, 3.5], [2.5, 2.5], [1.0, 1.0]]),
                random_case("random", hidden=True, seed=35, make=lambda rng: dict(
                    image=rng.random((7, 9)), points=rng.uniform(-0.5, 8.5, (100, 2)))),
                case("NaN in the image", hidden=True, image=_NAN_IMAGE,
                     points=[[1.5, 2.5], [2.5, 3.5], [0.5, 0.5], [3.5, 4.5]]),
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="interpolate along axis 0 on both rows of the cell, then along axis 1; "
                 "clip the cell index so the last row/column is inside",
        ),
        Task(
            "trilinear(volume, points)",
            reference=lambda volume, points: vr.interpolate.trilinear(volume, points),
            points=2.0,
            cases=[
                case("corners and centre", volume=_CUBE,
                     points=[[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.5, 0.5, 0.5], [1.0, 0.0, 1.0]]),
                random_case("random inside", seed=36, make=lambda rng: dict(
                    volume=rng.random((4, 5, 6)), points=rng.uniform(0, 3, (50, 3)))),
                case("outside -> NaN", volume=_CUBE,
                     points=[[-0.5, 0.5, 0.5], [0.5, 1.5, 0.5], [0.5, 0.5, 0.5]]),
                random_case("faces of the volume", hidden=True, seed=37, make=lambda rng: dict(
                    volume=rng.random((3, 4, 5)),
                    points=np.concatenate([
                        np.column_stack([np.full(10, 2.0), rng.uniform(0, 3, 10),
                                         rng.uniform(0, 4, 10)]),
                        np.column_stack([rng.uniform(0, 2, 10), np.zeros(10),
                                         np.full(10, 4.0)])]))),
                random_case("random with outside points", hidden=True, seed=38,
                            make=lambda rng: dict(volume=rng.normal(size=(6, 6, 6)),
                                                  points=rng.uniform(-1, 6, (200, 3)))),
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="eight corners of the cell around floor(p) (clipped to n - 2), weights "
                 "products of (1 - t) and t per axis",
        ),
        Task(
            "trilinear_physical(volume, points, spacing, origin)",
            reference=lambda volume, points, spacing, origin: vr.interpolate.trilinear(
                volume, points, spacing=spacing, origin=origin),
            cases=[
                case("unit spacing, shifted origin", volume=_CUBE, spacing=(1.0, 1.0, 1.0),
                     origin=(10.0, 20.0, 30.0), points=[[10.5, 20.5, 30.5], [11.0, 20.0, 30.0]]),
                random_case("anisotropic", seed=39, make=lambda rng: dict(
                    volume=rng.random((4, 5, 6)), spacing=(0.5, 2.0, 0.25),
                    origin=(-1.0, 0.5, 2.0),
                    points=np.column_stack([rng.uniform(-1.0, 0.5, 30), rng.uniform(0.5, 8.5, 30),
                                            rng.uniform(2.0, 3.25, 30)]))),
                case("outside -> NaN", volume=_CUBE, spacing=(2.0, 2.0, 2.0),
                     origin=(0.0, 0.0, 0.0), points=[[2.5, 1.0, 1.0], [1.0, 1.0, 1.0]]),
                random_case("random with outside points", hidden=True, seed=40,
                            make=lambda rng: dict(
                                volume=rng.random((5, 4, 3)), spacing=(0.5, 0.25, 4.0),
                                origin=(1.0, -1.0, 0.0),
                                points=rng.uniform(-2.0, 9.0, (100, 3)))),
                case("far corner", hidden=True, volume=np.arange(27.0).reshape(3, 3, 3),
                     spacing=(0.5, 0.5, 0.5), origin=(-0.5, -0.5, -0.5),
                     points=[[0.5, 0.5, 0.5], [-0.5, -0.5, -0.5]]),
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="index coordinates = (points - origin) / spacing, then trilinear",
        ),
        Task(
            "catmull_rom_weights(t)",
            reference=_catmull_rom_weights,
            cases=[
                case("t = 0, 1/2, 1", t=[0.0, 0.5, 1.0]),
                random_case("random t", seed=41, make=lambda rng: dict(t=rng.random(20))),
                random_case("many t", hidden=True, seed=42,
                            make=lambda rng: dict(t=rng.random(500))),
                case("no t", hidden=True, t=np.zeros(0)),
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="at t = 0 the weights are (0, 1, 0, 0), at t = 1/2 (-1, 9, 9, -1) / 16",
        ),
        Task(
            "cubic_1d(values, x)",
            reference=_cubic_1d,
            cases=[
                case("at samples", values=_RAMP, x=[0.0, 2.0, 5.0]),
                case("between samples", values=_RAMP, x=[1.5, 2.25, 3.75]),
                case("near the ends (clamped)", values=_RAMP, x=[0.25, 4.5, 4.9]),
                case("outside -> NaN", values=_RAMP, x=[-0.1, 5.1]),
                random_case("random", hidden=True, seed=43, make=lambda rng: dict(
                    values=rng.normal(size=12), x=rng.uniform(-1, 12, 100))),
                case("two samples", hidden=True, values=np.array([1.0, 3.0]),
                     x=[0.0, 0.5, 1.0]),
            ],
            compare=compare.arrays(rtol=1e-11, atol=1e-12),
            hint="samples i - 1, i, i + 1, i + 2 with indices clamped to [0, n - 1], "
                 "weighted by catmull_rom_weights(x - i)",
        ),
        Task(
            "idw(samples, values, queries, power)",
            reference=lambda samples, values, queries, power: vr.interpolate.idw(
                values, queries, samples=samples, power=power),
            cases=[
                case("queries on samples", samples=[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
                     values=[1.0, 2.0, 3.0], queries=[[1.0, 0.0], [0.0, 1.0]], power=2.0),
                case("between samples", samples=[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
                     values=[1.0, 2.0, 3.0], queries=[[0.5, 0.5], [0.25, 0.0]], power=2.0),
                random_case("random 2D, power 1", seed=44, make=lambda rng: dict(
                    samples=rng.random((20, 2)), values=rng.normal(size=20),
                    queries=rng.random((30, 2)), power=1.0)),
                random_case("random 3D, power 3", hidden=True, seed=45, make=lambda rng: dict(
                    samples=rng.random((40, 3)), values=rng.normal(size=40),
                    queries=rng.random((50, 3)), power=3.0)),
                random_case("queries coincide with samples", hidden=True, seed=46,
                            make=lambda rng: (lambda s: dict(
                                samples=s, values=rng.normal(size=15),
                                queries=np.concatenate([s[:5], rng.random((5, 2))]),
                                power=2.0))(rng.random((15, 2)))),
            ],
            compare=compare.arrays(rtol=1e-10, atol=1e-12),
            hint="weights 1 / distance ** power over all samples, normalised; "
                 "return the sample's value where a distance is 0",
        ),
        Task(
            "gradient(volume, spacing)",
            reference=_gradient,
            cases=[
                case("linear ramp", volume=np.add.outer(np.add.outer(np.arange(4.0),
                                                                     2 * np.arange(5.0)),
                                                        -np.arange(3.0)),
                     spacing=(1.0, 1.0, 1.0)),
                random_case("random, unit spacing", seed=47, make=lambda rng: dict(
                    volume=rng.random((4, 5, 6)), spacing=(1.0, 1.0, 1.0))),
                random_case("anisotropic spacing", seed=48, make=lambda rng: dict(
                    volume=rng.random((5, 4, 3)), spacing=(0.5, 2.0, 1.5))),
                random_case("two samples along an axis", hidden=True, seed=49,
                            make=lambda rng: dict(volume=rng.random((2, 6, 5)),
                                                  spacing=(1.0, 0.25, 3.0))),
                case("quadratic", hidden=True,
                     volume=np.fromfunction(lambda i, j, k: i * i + j * k, (6, 5, 4)),
                     spacing=(1.0, 1.0, 1.0)),
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="central differences (f[i+1] - f[i-1]) / (2 h) inside, one-sided "
                 "(f[1] - f[0]) / h at the borders; stack the three into (*shape, 3)",
        ),
    ],
)
