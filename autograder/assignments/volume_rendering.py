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
from autograder.assignments import Assignment, Task, case, hidden_case, random_case, tuple_of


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


def _line_enters_behind(origin, direction, lo, hi):
    """Rays whose whole line meets the box at some ``t < 0`` (origin inside, or box behind)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - origin) / direction
        t2 = (hi - origin) / direction
    entry = np.nanmax(np.minimum(t1, t2), axis=1)
    exit_ = np.nanmin(np.maximum(t1, t2), axis=1)
    return (entry <= exit_) & (entry < 0)


def _random_box(rng):
    lo = rng.uniform(-3.0, 3.0, 3)
    return lo, lo + rng.uniform(0.5, 4.0, 3)


def _rays_some_inside(rng):
    """Many rays at a random box, a few of them starting inside it."""
    lo, hi = _random_box(rng)
    rays = _rays_at_box(rng, int(rng.integers(200, 400)), lo, hi)
    k = int(rng.integers(3, 10))
    rays["origin"][:k] = lo + rng.uniform(0.05, 0.95, (k, 3)) * (hi - lo)
    order = rng.permutation(len(rays["origin"]))
    return dict(rays, origin=rays["origin"][order], direction=rays["direction"][order])


def _rays_ahead_of_any_length(rng):
    """Rays from outside a box that is not behind them, directions of random lengths."""
    lo, hi = _random_box(rng)
    rays = _rays_at_box(rng, 80, lo, hi)
    keep = ~_line_enters_behind(rays["origin"], rays["direction"], lo, hi)
    rays = dict(rays, origin=rays["origin"][keep][:50], direction=rays["direction"][keep][:50])
    return _scaled(rng, rays)


def _parallel_to_a_face(rng):
    """Rays along one axis, from in front of the box: inside the slab, outside, on its face."""
    lo, hi = _random_box(rng)
    axis = int(rng.integers(0, 3))
    others = [a for a in range(3) if a != axis]
    n = 6
    origin = lo + rng.uniform(0.05, 0.95, (n, 3)) * (hi - lo)
    towards = np.where(rng.random(n) < 0.5, 1.0, -1.0)
    origin[:, axis] = np.where(towards > 0, lo[axis] - rng.uniform(0.5, 2.0, n),
                               hi[axis] + rng.uniform(0.5, 2.0, n))
    b = others[int(rng.integers(0, 2))]
    origin[1, b] = hi[b] + rng.uniform(0.1, 1.0)   # outside the slab: a miss
    origin[2, b] = lo[b] - rng.uniform(0.1, 1.0)
    origin[3, b] = hi[b]                           # on the face's plane: touches it
    origin[4, b] = lo[b]
    direction = np.zeros((n, 3))
    direction[:, axis] = towards * rng.uniform(0.1, 3.0, n)
    order = rng.permutation(n)
    return dict(origin=origin[order], direction=direction[order], lo=lo, hi=hi)


def _just_outside_negative(rng):
    shape = tuple(int(n) for n in rng.integers(2, 6, 3))
    point = rng.uniform(0.0, 1.0, 3) * (np.array(shape) - 1)
    point[int(rng.integers(0, 3))] = -rng.uniform(0.001, 0.1)
    return dict(volume=rng.random(shape), point=point)


def _far_corner_float32(rng):
    shape = tuple(int(n) for n in rng.integers(2, 6, 3))
    return dict(volume=rng.random(shape).astype(np.float32),
                point=np.array(shape, dtype=np.float64) - 1.0)


def _random_tf(rng, n):
    points = np.sort(rng.choice(np.arange(-100.0, 100.0, 0.5), n, replace=False))
    return dict(points=points, colors=rng.random((n, 3)), opacities=rng.random(n))


def _tf_on_the_ends(rng):
    tf = _random_tf(rng, int(rng.integers(3, 7)))
    values = rng.choice([tf["points"][0], tf["points"][-1]], int(rng.integers(3, 8)))
    values[:2] = [tf["points"][-1], tf["points"][0]]
    return dict(tf, values=values[rng.permutation(len(values))])


def _tf_two_points(rng):
    tf = _random_tf(rng, 2)
    lo, hi = tf["points"]
    values = np.concatenate([[lo, hi], rng.uniform(lo, hi, int(rng.integers(1, 6)))])
    return dict(tf, values=values[rng.permutation(len(values))])


def _transparent_ray(rng):
    samples = _rgba(rng, (int(rng.integers(2, 10)),))
    samples[:, 3] = 0.0
    return dict(samples_rgba=samples)


def _opaque_first(rng):
    samples = _rgba(rng, (int(rng.integers(2, 7)),))
    samples[0, 3] = 1.0
    samples[1:, 3] = rng.uniform(0.1, 0.9, len(samples) - 1)
    return dict(samples_rgba=samples)


ASSIGNMENT = Assignment(
    "volume-rendering",
    title="Volume rendering: rays, samples, compositing and transfer functions",
    lesson="06",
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
                case("d = 0 on a slab face (a hit) and off the slab (a miss)",
                     origin=[[0.0, 0.5, -1.0], [1.0, 0.5, -1.0], [1.5, 0.5, -1.0],
                             [-0.5, 0.5, -1.0], [0.5, 0.5, -1.0], [0.5, 1.0, 2.0],
                             [0.0, 0.0, 0.5], [0.5, -1.0, 0.0]],
                     direction=[[0.0, 0.0, 1.0], [0.0, 0.0, 2.0], [0.0, 0.0, 1.0],
                                [0.0, 0.0, 1.0], [0.0, 0.0, 0.5], [0.0, 0.0, -1.0],
                                [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
                     lo=_UNIT_LO, hi=_UNIT_HI),
                case("a box that is not a cube, integer inputs",
                     origin=np.array([[-2, 1, 1], [1, -3, 2], [0, 0, 0]]),
                     direction=np.array([[1, 0, 0], [0, 2, 0], [1, 2, 3]]),
                     lo=np.array([-1, 0, 1]), hi=np.array([3, 2, 4])),
                random_case("random rays, a shifted box", seed=61, make=lambda rng: _rays_at_box(
                    rng, 40, np.array([-1.0, 0.5, 2.0]), np.array([1.0, 2.0, 2.5]))),
                hidden_case("parallel to a face: inside and outside the slab",
                            make=_parallel_to_a_face),
                hidden_case("random rays, many", make=_rays_some_inside),
                hidden_case("directions of any length", make=_rays_ahead_of_any_length),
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
                case("just outside, below 0 -> NaN (no wrap-around)",
                     volume=np.arange(24.0).reshape(2, 3, 4), point=[0.5, -0.25, 1.5]),
                case("a float32 volume, not a cube", volume=(np.arange(60.0).reshape(3, 4, 5) ** 1.5
                                                           / 7.0).astype(np.float32),
                     point=[1.25, 2.5, 0.75]),
                random_case("random point", seed=63, make=lambda rng: dict(
                    volume=rng.random((4, 5, 6)), point=rng.uniform(0, 3, 3))),
                hidden_case("random point, bigger volume", make=lambda rng: (lambda shape: dict(
                    volume=rng.normal(size=shape),
                    point=rng.uniform(0.0, 1.0, 3) * (np.array(shape) - 1)))(
                        tuple(int(n) for n in rng.integers(3, 9, 3)))),
                hidden_case("just outside, negative", make=_just_outside_negative),
                hidden_case("the far corner of a float32 volume", make=_far_corner_float32),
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
                random_case("float32 rows", seed=66, make=lambda rng: dict(
                    front_rgba=_rgba(rng, (7,)).astype(np.float32),
                    back_rgba=_rgba(rng, (7,)).astype(np.float32))),
                hidden_case("a float32 image", make=lambda rng: (lambda shape: dict(
                    front_rgba=_rgba(rng, shape).astype(np.float32),
                    back_rgba=_rgba(rng, shape).astype(np.float32)))(
                        tuple(int(n) for n in rng.integers(2, 6, 2)))),
                hidden_case("an image of pixels", make=lambda rng: (lambda shape: dict(
                    front_rgba=_rgba(rng, shape), back_rgba=_rgba(rng, shape)))(
                        tuple(int(n) for n in rng.integers(2, 9, 2)))),
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="c = a_f c_f + (1 - a_f) a_b c_b and a = a_f + (1 - a_f) a_b, on the last axis",
        ),
        Task(
            "composite_ray(samples_rgba)",
            reference=_composite_ray,
            cases=[
                case("one sample", samples_rgba=[[0.2, 0.4, 0.6, 0.5]]),
                case("no samples (m = 0)", samples_rgba=np.zeros((0, 4))),
                case("two samples: front over back",
                     samples_rgba=[[1.0, 0.0, 0.0, 0.5], [0.0, 0.0, 1.0, 0.5]]),
                case("an opaque sample hides the rest",
                     samples_rgba=[[0.0, 1.0, 0.0, 0.2], [1.0, 1.0, 1.0, 1.0],
                                   [1.0, 0.0, 0.0, 0.9]]),
                random_case("random ray", seed=67, make=lambda rng: dict(
                    samples_rgba=_rgba(rng, (30,)) * [1.0, 1.0, 1.0, 0.2])),
                hidden_case("long ray", make=lambda rng: dict(
                    samples_rgba=_rgba(rng, (int(rng.integers(300, 700)),))
                    * [1.0, 1.0, 1.0, 0.02])),
                hidden_case("fully transparent", make=_transparent_ray),
                case("nearly opaque samples",
                     samples_rgba=[[1.0, 0.0, 0.0, 0.9], [0.0, 1.0, 0.0, 0.9],
                                   [0.0, 0.0, 1.0, 0.9], [1.0, 1.0, 1.0, 0.9]]),
                hidden_case("an opaque first sample", make=_opaque_first),
                hidden_case("short rays, float32", make=lambda rng: dict(
                    samples_rgba=_rgba(rng, (int(rng.integers(0, 3)),)).astype(np.float32))),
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
                hidden_case("many values, uneven points", make=lambda rng: dict(
                    values=rng.normal(0, 2, 400),
                    points=np.cumsum(rng.uniform(0.05, 1.0, 9)) - rng.uniform(1.0, 3.0),
                    colors=rng.random((9, 3)), opacities=rng.random(9))),
                case("a single value", values=[0.5], points=_TF_POINTS, colors=_TF_COLORS,
                     opacities=_TF_ALPHAS),
                hidden_case("values exactly on the ends", make=_tf_on_the_ends),
                hidden_case("two control points", make=_tf_two_points),
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="per channel np.interp(values, points, channel); np.interp clamps outside",
        ),
    ],
)
