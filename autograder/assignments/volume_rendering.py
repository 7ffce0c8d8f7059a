"""Assignment "volume-rendering" (lessons 06 and 07): ray-box intersection, trilinear
sampling, the over operator, front-to-back compositing of one ray, and a
piecewise-linear transfer function lookup.

Colours are straight (not premultiplied) RGB in [0, 1] with an opacity, in
RGBA rows ``(..., 4)``; composited results are premultiplied (the seed
lecture's ``c = a_f c_f + (1 - a_f) a_b c_b``).
"""

from __future__ import annotations

import numpy as np

import volvis_ref as vr
from autograder import compare
from autograder.assignments import Assignment, Task, case, random_case, tuple_of


def _ray_box_intersection(origin, direction, lo, hi):
    """Entry and exit parameters of rays ``t >= 0`` in the box; NaN for a miss."""
    from volvis_ref.render.camera import intersect_box

    tnear, tfar = intersect_box(origin, direction, lo, hi)
    tnear = np.maximum(tnear, 0.0)
    miss = ~(tnear <= tfar)
    return np.where(miss, np.nan, tnear), np.where(miss, np.nan, tfar)


def _trilinear_sample(volume, point):
    point = np.asarray(point, dtype=np.float64).reshape(1, 3)
    return np.float64(vr.interpolate.trilinear(volume, point)[0])


def _over(front_rgba, back_rgba):
    f = np.asarray(front_rgba, dtype=np.float64)
    b = np.asarray(back_rgba, dtype=np.float64)
    af, ab = f[..., 3:], b[..., 3:]
    out = np.empty(np.broadcast_shapes(f.shape, b.shape))
    out[..., :3] = af * f[..., :3] + (1.0 - af) * ab * b[..., :3]
    out[..., 3:] = af + (1.0 - af) * ab
    return out


def _composite_ray(samples_rgba):
    s = np.asarray(samples_rgba, dtype=np.float64).reshape(-1, 4)
    alpha = s[:, 3]
    transmittance = np.concatenate([[1.0], np.cumprod(1.0 - alpha)])
    weight = transmittance[:-1] * alpha
    out = np.empty(4)
    out[:3] = weight @ s[:, :3]
    out[3] = 1.0 - transmittance[-1]
    return out


def _tf_lookup(values, points, colors, opacities):
    tf = vr.render.TransferFunction1D(points, colors, opacities)
    return tf(np.asarray(values, dtype=np.float64))


def _rays_at_box(rng, n, lo, hi):
    """Rays from outside a box aimed at random points in and around it."""
    centre = 0.5 * (lo + hi)
    size = hi - lo
    origin = centre + rng.normal(size=(n, 3)) * 3.0 * size
    target = lo + rng.uniform(-0.3, 1.3, size=(n, 3)) * size
    return dict(origin=origin, direction=target - origin, lo=lo, hi=hi)


def _scaled(rng, rays):
    """The same rays with their directions multiplied by random lengths."""
    d = rays["direction"]
    return dict(rays, direction=d * rng.uniform(0.01, 100.0, (len(d), 1)))


_UNIT_LO = np.zeros(3)
_UNIT_HI = np.ones(3)
_CUBE = np.arange(8.0).reshape(2, 2, 2) ** 2
_TF_POINTS = np.array([0.0, 0.3, 0.6, 1.0])
_TF_COLORS = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 1.0, 1.0]])
_TF_ALPHAS = np.array([0.0, 0.2, 0.5, 1.0])


def _rgba(rng, shape):
    return rng.random(tuple(shape) + (4,))


ASSIGNMENT = Assignment(
    "volume-rendering",
    title="Volume rendering: rays, samples, compositing and transfer functions",
    lesson="06",
    blocked=("volvis_ref.render",),
    tasks=[
        Task(
            "ray_box_intersection(origin, direction, lo, hi)",
            reference=_ray_box_intersection,
            points=2.0,
            cases=[
                case("straight through the unit cube",
                     origin=[[-1.0, 0.5, 0.5], [0.5, 3.0, 0.5], [0.5, 0.5, 2.0]],
                     direction=[[1.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, -0.5]],
                     lo=_UNIT_LO, hi=_UNIT_HI),
                case("misses and a box behind the ray -> NaN",
                     origin=[[-1.0, 2.0, 0.5], [2.0, 0.5, 0.5], [-1.0, -1.0, -1.0]],
                     direction=[[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 5.0]],
                     lo=_UNIT_LO, hi=_UNIT_HI),
                case("origin inside the box: tnear = 0",
                     origin=[[0.5, 0.5, 0.5], [0.25, 0.75, 0.5]],
                     direction=[[1.0, 1.0, 0.0], [-1.0, 0.0, 0.0]],
                     lo=_UNIT_LO, hi=_UNIT_HI),
                case("touching an edge: tnear = tfar",
                     origin=[[-0.5, 0.5, 0.5]], direction=[[1.0, 1.0, 0.0]],
                     lo=_UNIT_LO, hi=_UNIT_HI),
                random_case("random rays, a shifted box", seed=61, make=lambda rng: _rays_at_box(
                    rng, 40, np.array([-1.0, 0.5, 2.0]), np.array([1.0, 2.0, 2.5]))),
                case("parallel to a face: inside and outside the slab", hidden=True,
                     origin=[[-1.0, 0.5, 0.5], [-1.0, 1.5, 0.5], [-1.0, 1.0, 0.5]],
                     direction=[[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
                     lo=_UNIT_LO, hi=_UNIT_HI),
                random_case("random rays, many", hidden=True, seed=62, make=lambda rng:
                            _rays_at_box(rng, 300, np.array([0.0, 0.0, 0.0]),
                                         np.array([3.0, 1.0, 2.0]))),
                random_case("directions of any length", hidden=True, seed=71,
                            make=lambda rng: _scaled(rng, _rays_at_box(
                                rng, 50, np.array([-2.0, -1.0, 0.0]), np.array([2.0, 1.0, 0.5])))),
            ],
            compare=tuple_of(compare.arrays(rtol=1e-9, atol=1e-12),
                             compare.arrays(rtol=1e-9, atol=1e-12)),
            hint="slab method: per axis t = (lo - o) / d and (hi - o) / d, sorted; tnear = "
                 "max of the entries (and of 0), tfar = min of the exits; a zero direction "
                 "component misses unless lo <= o <= hi on that axis; NaN when tnear > tfar",
        ),
        Task(
            "trilinear_sample(volume, point)",
            reference=_trilinear_sample,
            cases=[
                case("a grid point", volume=_CUBE, point=[1.0, 0.0, 1.0]),
                case("the cell centre", volume=_CUBE, point=[0.5, 0.5, 0.5]),
                case("on the far faces", volume=np.arange(24.0).reshape(2, 3, 4),
                     point=[1.0, 2.0, 3.0]),
                case("outside -> NaN", volume=_CUBE, point=[0.5, 1.2, 0.5]),
                random_case("random point", seed=63, make=lambda rng: dict(
                    volume=rng.random((4, 5, 6)), point=rng.uniform(0, 3, 3))),
                random_case("random point, bigger volume", hidden=True, seed=64,
                            make=lambda rng: dict(volume=rng.normal(size=(7, 3, 5)),
                                                  point=rng.uniform(0, 2, 3))),
                case("just outside, negative", hidden=True, volume=_CUBE,
                     point=[-0.01, 0.5, 0.5]),
                case("the far corner of a float32 volume", hidden=True,
                     volume=np.arange(60.0, dtype=np.float32).reshape(3, 4, 5) ** 0.5,
                     point=[2.0, 3.0, 4.0]),
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="cell i = min(floor(p), n - 2) per axis, t = p - i; blend the 8 corners",
        ),
        Task(
            "over(front_rgba, back_rgba)",
            reference=_over,
            cases=[
                case("opaque front hides the back", front_rgba=[1.0, 0.0, 0.0, 1.0],
                     back_rgba=[0.0, 0.0, 1.0, 1.0]),
                case("transparent front shows the back", front_rgba=[1.0, 0.0, 0.0, 0.0],
                     back_rgba=[0.0, 0.0, 1.0, 0.5]),
                case("half and half", front_rgba=[1.0, 0.0, 0.0, 0.5],
                     back_rgba=[0.0, 0.0, 1.0, 0.5]),
                random_case("random rows", seed=65, make=lambda rng: dict(
                    front_rgba=_rgba(rng, (20,)), back_rgba=_rgba(rng, (20,)))),
                random_case("an image of pixels", hidden=True, seed=66, make=lambda rng: dict(
                    front_rgba=_rgba(rng, (6, 7)), back_rgba=_rgba(rng, (6, 7)))),
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="c = a_f c_f + (1 - a_f) a_b c_b and a = a_f + (1 - a_f) a_b, on the last axis",
        ),
        Task(
            "composite_ray(samples_rgba)",
            reference=_composite_ray,
            cases=[
                case("one sample", samples_rgba=[[0.2, 0.4, 0.6, 0.5]]),
                case("two samples: front over back",
                     samples_rgba=[[1.0, 0.0, 0.0, 0.5], [0.0, 0.0, 1.0, 0.5]]),
                case("an opaque sample hides the rest",
                     samples_rgba=[[0.0, 1.0, 0.0, 0.2], [1.0, 1.0, 1.0, 1.0],
                                   [1.0, 0.0, 0.0, 0.9]]),
                random_case("random ray", seed=67, make=lambda rng: dict(
                    samples_rgba=_rgba(rng, (30,)) * [1.0, 1.0, 1.0, 0.2])),
                random_case("long ray", hidden=True, seed=68, make=lambda rng: dict(
                    samples_rgba=_rgba(rng, (500,)) * [1.0, 1.0, 1.0, 0.02])),
                case("fully transparent", hidden=True, samples_rgba=np.zeros((5, 4))),
                case("nearly opaque samples",
                     samples_rgba=[[1.0, 0.0, 0.0, 0.9], [0.0, 1.0, 0.0, 0.9],
                                   [0.0, 0.0, 1.0, 0.9], [1.0, 1.0, 1.0, 0.9]]),
                case("an opaque first sample", hidden=True,
                     samples_rgba=[[0.3, 0.6, 0.9, 1.0], [0.0, 1.0, 0.0, 0.5]]),
            ],
            compare=compare.arrays(rtol=1e-10, atol=1e-12),
            hint="front to back: C += (1 - A) a c, A += (1 - A) a, starting from 0",
        ),
        Task(
            "tf_lookup(values, points, colors, opacities)",
            reference=_tf_lookup,
            cases=[
                case("at the control points", values=_TF_POINTS, points=_TF_POINTS,
                     colors=_TF_COLORS, opacities=_TF_ALPHAS),
                case("between control points", values=[0.15, 0.45, 0.8], points=_TF_POINTS,
                     colors=_TF_COLORS, opacities=_TF_ALPHAS),
                case("outside: clamped", values=[-1.0, 2.0], points=_TF_POINTS,
                     colors=_TF_COLORS, opacities=_TF_ALPHAS),
                random_case("random transfer function", seed=69, make=lambda rng: dict(
                    values=rng.uniform(-100, 1100, 50),
                    points=np.sort(rng.choice(np.arange(0.0, 1000.0, 10.0), 6, replace=False)),
                    colors=rng.random((6, 3)), opacities=rng.random(6))),
                random_case("many values, uneven points", hidden=True, seed=70,
                            make=lambda rng: dict(
                                values=rng.normal(0, 2, 400),
                                points=np.cumsum(rng.uniform(0.05, 1.0, 9)) - 2.0,
                                colors=rng.random((9, 3)), opacities=rng.random(9))),
                case("a single value", values=[0.5], points=_TF_POINTS, colors=_TF_COLORS,
                     opacities=_TF_ALPHAS),
                case("values exactly on the ends", hidden=True, values=[1.0, 0.0, 1.0],
                     points=_TF_POINTS, colors=_TF_COLORS, opacities=_TF_ALPHAS),
                case("two control points", hidden=True, values=[0.0, 0.25, 1.0],
                     points=[0.0, 1.0], colors=[[0.0, 0.5, 1.0], [1.0, 0.5, 0.0]],
                     opacities=[1.0, 0.0]),
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="per channel np.interp(values, points, channel); np.interp clamps outside",
        ),
    ],
)
