"""Assignment "volume-rendering" (lessons 06 and 07): ray-box intersection, trilinear
sampling, the over operator, front-to-back compositing of one ray, the
projections along rays (first hit, maximum intensity, average), and transfer
functions: a piecewise-linear lookup, a log histogram, a 2D transfer function
of rectangles and opacity correction.

The projections take the samples of ``n`` rays as an ``(n, m)`` array, NaN
where a ray has left the volume (rays through a box have different lengths),
and follow ``volvis_ref.render.raycast``'s modes: ``"mip"`` and ``"average"``
are the maximum and the mean of a ray's samples, ``"first_hit"`` the ray
parameter of the first sample at or above the level, placed between it and
the sample before by linear interpolation (raycast refines the bracket by
bisection first, on the trilinear field; here the samples are all there is).
A ray without samples (or without a hit) gives NaN.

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


def _valid(samples):
    s = np.asarray(samples, dtype=np.float64)
    return s, ~np.isnan(s)


def _ray_mip(samples):
    s, ok = _valid(samples)
    out = np.full(s.shape[0], np.nan)
    some = ok.any(axis=1)
    if s.shape[1]:
        out[some] = np.where(ok, s, -np.inf).max(axis=1)[some]
    return out


def _ray_average(samples):
    s, ok = _valid(samples)
    count = ok.sum(axis=1)
    total = np.where(ok, s, 0.0).sum(axis=1)
    out = np.full(s.shape[0], np.nan)
    out[count > 0] = total[count > 0] / count[count > 0]
    return out


def _ray_first_hit(samples, t, level):
    s, _ = _valid(samples)
    t = np.asarray(t, dtype=np.float64)
    out = np.full(s.shape[0], np.nan)
    for r in range(s.shape[0]):
        above = np.flatnonzero(s[r] >= level)
        if above.size == 0:
            continue
        k = above[0]
        if k == 0:
            out[r] = t[r, 0]
        else:
            f0, f1 = s[r, k - 1], s[r, k]
            out[r] = t[r, k - 1] + (level - f0) / (f1 - f0) * (t[r, k] - t[r, k - 1])
    return out


def _log_histogram(values, bins, lo, hi):
    counts, _ = vr.render.histogram(np.asarray(values, dtype=np.float64), int(bins),
                                    value_range=(float(lo), float(hi)), log=True)
    return counts


def _tf2d_rectangles(values, gradients, boxes, colors, opacities):
    v = np.asarray(values, dtype=np.float64)
    g = np.asarray(gradients, dtype=np.float64)
    weights = [vr.render.RectangleWidget((b[0], b[1]), (b[2], b[3]), c, a).weight(v, g)
               for b, c, a in zip(np.asarray(boxes, dtype=np.float64),
                                  np.asarray(colors, dtype=np.float64),
                                  np.asarray(opacities, dtype=np.float64))]
    w = np.array(weights).reshape(len(weights), v.size)
    total = w.sum(axis=0)
    out = np.zeros((v.size, 4))
    some = total > 0
    out[some, :3] = (w.T @ np.asarray(colors, dtype=np.float64))[some] / total[some, None]
    out[:, 3] = np.minimum(1.0, total)
    return out


def _correct_opacity(alpha, step, reference_step):
    return vr.render.correct_opacity(np.asarray(alpha, dtype=np.float64), step=float(step),
                                     reference_step=float(reference_step))


def _padded_rays(rng, n, m, *, low=0.0, high=1.0):
    """n rays of up to m samples, NaN after each ray's exit (some rays empty)."""
    s = rng.uniform(low, high, (n, m))
    length = rng.integers(0, m + 1, n)
    length[: max(1, n // 4)] = m
    s[np.arange(m)[None, :] >= length[:, None]] = np.nan
    return s[rng.permutation(n)]


def _first_hit_rays(rng, n, m, level):
    """Smooth rays (a bump along each) crossing the level between samples, or not."""
    t0 = rng.uniform(0.0, 2.0, (n, 1))
    dt = rng.uniform(0.1, 0.6, (n, 1))
    t = t0 + dt * np.arange(m)[None, :]
    centre = rng.uniform(0.2, 0.9, (n, 1)) * (t[:, -1:] - t0) + t0
    height = level + rng.uniform(-1.0, 2.0, (n, 1))
    s = height * np.exp(-((t - centre) / rng.uniform(0.5, 2.0, (n, 1))) ** 2)
    cut = rng.integers(m // 2, m + 1, n)
    gone = np.arange(m)[None, :] >= cut[:, None]
    return dict(samples=np.where(gone, np.nan, s), t=np.where(gone, np.nan, t), level=level)


def _float32_rays(rng, n, m, level):
    """Smooth rays as float32 samples and ray parameters: float32 arithmetic loses digits."""
    rays = _first_hit_rays(rng, n, m, level)
    return dict(samples=rays["samples"].astype(np.float32), t=rays["t"].astype(np.float32),
                level=level)


def _first_hit_ties(rng):
    """Samples exactly at the level (binary fractions): the hit is that sample's t."""
    n, m = 6, 8
    level = float(rng.integers(-8, 9)) / 4.0
    s = level - rng.integers(1, 8, (n, m)) / 4.0
    k = rng.integers(0, m - 1, n)
    s[np.arange(n), k] = level
    s[np.arange(n), k + 1] = level + 0.5
    t = np.cumsum(rng.integers(1, 4, (n, m)) / 8.0, axis=1)
    return dict(samples=s, t=t, level=level)


def _skewed_volume(rng):
    """Mostly air (-1000), a little tissue: counts over orders of magnitude."""
    values = np.concatenate([np.full(int(rng.integers(500, 2000)), -1000.0),
                             rng.normal(40.0, 30.0, int(rng.integers(50, 200)))])
    return dict(values=values, bins=int(rng.integers(20, 60)), lo=-1100.0, hi=1100.0)


def _random_boxes(rng, k):
    v0 = rng.uniform(-100.0, 80.0, k)
    g0 = rng.uniform(0.0, 20.0, k)
    boxes = np.column_stack([v0, v0 + rng.uniform(5.0, 80.0, k),
                             g0, g0 + rng.uniform(2.0, 30.0, k)])
    return dict(boxes=boxes, colors=rng.random((k, 3)), opacities=rng.uniform(0.05, 0.9, k))


def _tf2d_points(rng, n, boxes):
    """Points inside, outside and on the borders of the boxes."""
    b = boxes["boxes"]
    pick = rng.integers(0, len(b), n)
    v = rng.uniform(b[pick, 0] - 10, b[pick, 1] + 10)
    g = rng.uniform(np.maximum(b[pick, 2] - 5, 0.0), b[pick, 3] + 5)
    edge = rng.random(n) < 0.25
    v[edge] = np.where(rng.random(int(edge.sum())) < 0.5, b[pick[edge], 0], b[pick[edge], 1])
    return dict(boxes, values=v, gradients=g)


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
    "volume-rendering", lesson="06",
    title="Volume rendering: rays, samples, compositing and transfer functions", tasks=[
        Task("ray_box_intersection(origin, direction, lo, hi)", reference=_ray_box_intersection,
             compare=tuple_of(compare.arrays(rtol=1e-9, atol=1e-12),
                              compare.arrays(rtol=1e-9, atol=1e-12)), points=2.0, cases=[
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
        ], hint="slab method: per axis t = (lo - o) / d and (hi - o) / d, sorted; tnear = "
                "max of the entries (and of 0), tfar = min of the exits; a zero direction "
                "component misses unless lo <= o <= hi on that axis; NaN when tnear > tfar"),
        Task("trilinear_sample(volume, point)", reference=_trilinear_sample,
             compare=compare.ROUNDING, cases=[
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
        ], hint="cell i = min(floor(p), n - 2) per axis, t = p - i; blend the 8 corners"),
        Task("over(front_rgba, back_rgba)", reference=_over, compare=compare.ROUNDING, cases=[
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
        ], hint="c = a_f c_f + (1 - a_f) a_b c_b and a = a_f + (1 - a_f) a_b, on the last axis"),
        Task("composite_ray(samples_rgba)", reference=_composite_ray,
             compare=compare.arrays(rtol=1e-10, atol=1e-12), cases=[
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
        ], hint="front to back: C += (1 - A) a c, A += (1 - A) a, starting from 0"),
        Task("tf_lookup(values, points, colors, opacities)", reference=_tf_lookup,
             compare=compare.ROUNDING, cases=[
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
        ], hint="per channel np.interp(values, points, channel); np.interp clamps outside"),
        Task("ray_first_hit(samples, t, level)", reference=_ray_first_hit, compare=compare.ROUNDING,
             cases=[
            case("a crossing between two samples", samples=[[0.0, 0.5, 1.5, 2.0]],
                 t=[[0.0, 1.0, 2.0, 3.0]], level=1.0),
            case("inside at the first sample: its t", samples=[[2.0, 1.0, 0.0]],
                 t=[[0.5, 1.0, 1.5]], level=1.0),
            case("never reaches the level -> NaN", samples=[[0.0, 0.9, 0.2], [0.1, 0.2, 0.3]],
                 t=[[0.0, 1.0, 2.0], [0.0, 0.5, 1.0]], level=1.0),
            case("a sample exactly at the level (inside)", samples=[[0.0, 1.0, 3.0]],
                 t=[[1.0, 1.25, 1.5]], level=1.0),
            case("the first crossing, not the largest sample",
                 samples=[[0.0, 2.0, 0.0, 9.0, 0.0]], t=[[0.0, 1.0, 2.0, 3.0, 4.0]],
                 level=1.5),
            case("rays of different lengths (NaN after the exit), falling values",
                 samples=[[3.0, 1.0, np.nan, np.nan], [np.nan] * 4, [-1.0, 0.0, 2.0, np.nan]],
                 t=[[2.0, 2.5, np.nan, np.nan], [np.nan] * 4, [0.0, 0.3, 0.6, np.nan]],
                 level=1.0),
            random_case("random smooth rays", seed=71,
                        make=lambda rng: _first_hit_rays(rng, 20, 12, 0.5)),
            random_case("float32 rays (interpolate in float64)", seed=79,
                        make=lambda rng: _float32_rays(rng, 20, 12, 0.3)),
            hidden_case("smooth rays, another level", make=lambda rng: _first_hit_rays(
                rng, int(rng.integers(20, 40)), int(rng.integers(8, 20)),
                float(rng.uniform(-1.0, 1.0)))),
            hidden_case("samples exactly at the level", make=_first_hit_ties),
            hidden_case("float32 rays", make=lambda rng: _float32_rays(
                rng, 15, 10, float(rng.uniform(-0.5, 0.5)))),
        ], hint="per ray: k = the first index with samples >= level (NaN samples never are); "
                "k = 0 gives t[0]; else t[k-1] + (level - s[k-1]) / (s[k] - s[k-1]) * "
                "(t[k] - t[k-1]); no such k: NaN"),
        Task("ray_mip(samples)", reference=_ray_mip, compare=compare.ROUNDING, cases=[
            case("one ray", samples=[[0.1, 0.5, 0.3]]),
            case("rays of different lengths (NaN after the exit)",
                 samples=[[1.0, 2.0, np.nan], [3.0, np.nan, np.nan], [0.5, 0.2, 0.9]]),
            case("negative values, and a ray that misses -> NaN",
                 samples=[[np.nan, np.nan], [-1.0, -2.0]]),
            case("no samples at all (m = 0)", samples=np.zeros((3, 0))),
            random_case("random rays", seed=72,
                        make=lambda rng: dict(samples=_padded_rays(rng, 30, 16))),
            hidden_case("negative values", make=lambda rng: dict(
                samples=_padded_rays(rng, 25, 20, low=-1000.0, high=-10.0))),
            hidden_case("long rays", make=lambda rng: dict(
                samples=_padded_rays(rng, 10, int(rng.integers(100, 300)), high=255.0))),
            hidden_case("float32 rays", make=lambda rng: dict(
                samples=_padded_rays(rng, 12, 9).astype(np.float32))),
        ], hint="the largest sample of each row that is not NaN (np.nanmax, or np.where(valid, "
                "s, -inf).max(axis=1)); NaN for a row without samples"),
        Task("ray_average(samples)", reference=_ray_average, compare=compare.ROUNDING, cases=[
            case("one ray", samples=[[0.1, 0.5, 0.3]]),
            case("rays of different lengths: the mean of the samples there",
                 samples=[[1.0, 2.0, np.nan], [3.0, np.nan, np.nan], [0.5, 0.2, 0.9]]),
            case("a ray that misses -> NaN", samples=[[np.nan, np.nan], [-1.0, -2.0]]),
            case("no samples at all (m = 0)", samples=np.zeros((2, 0))),
            random_case("random rays", seed=74,
                        make=lambda rng: dict(samples=_padded_rays(rng, 30, 16))),
            random_case("float32 samples (average in float64)", seed=76,
                        make=lambda rng: dict(
                            samples=_padded_rays(rng, 8, 50, high=1000.0).astype(np.float32))),
            hidden_case("long rays", make=lambda rng: dict(
                samples=_padded_rays(rng, 10, int(rng.integers(100, 300)), high=255.0))),
            hidden_case("negative values", make=lambda rng: dict(
                samples=_padded_rays(rng, 25, 20, low=-1000.0, high=-10.0))),
        ], hint="the mean of the samples of each row that are not NaN (divide by how many "
                "there are, not by m); NaN for a row without samples"),
        Task("log_histogram(values, bins, lo, hi)", reference=_log_histogram,
             compare=compare.ROUNDING, cases=[
            case("a few values", values=[0.0, 0.5, 1.0, 1.0, 2.5, 4.0], bins=5, lo=0.0, hi=5.0),
            case("the last bin includes hi", values=[0.0, 1.0, 2.0, 2.0], bins=2, lo=0.0,
                 hi=2.0),
            case("values outside [lo, hi] are not counted",
                 values=[-1.0, 0.5, 3.0, 1.5, 2.1], bins=4, lo=0.0, hi=2.0),
            case("NaN samples are skipped", values=[np.nan, 0.2, 0.4, np.nan], bins=2,
                 lo=0.0, hi=1.0),
            random_case("a volume (any shape)", seed=75, make=lambda rng: dict(
                values=rng.normal(0.0, 300.0, (12, 10, 8)), bins=40, lo=-1000.0, hi=1000.0)),
            hidden_case("a uint8 volume, 256 bins", make=lambda rng: dict(
                values=rng.integers(0, 256, (10, 9, 11)).astype(np.uint8), bins=256,
                lo=0.0, hi=256.0)),
            hidden_case("a skewed volume: counts over orders of magnitude",
                        make=_skewed_volume),
            hidden_case("samples on the bin edges", make=lambda rng: (lambda bins: dict(
                values=rng.integers(0, bins + 1, 60) * 0.25, bins=bins, lo=0.0,
                hi=bins * 0.25))(int(rng.integers(3, 12)))),
        ], hint="numpy.histogram of the samples that are not NaN with bins equal bins over "
                "range=(lo, hi) (the last bin includes hi), then log10(1 + counts)"),
        Task("tf2d_rectangles(values, gradients, boxes, colors, opacities)",
             reference=_tf2d_rectangles, compare=compare.ROUNDING, cases=[
            case("inside one box", values=[5.0], gradients=[1.0], boxes=[[0.0, 10.0, 0.0, 2.0]],
                 colors=[[0.2, 0.5, 1.0]], opacities=[0.8]),
            case("outside every box: black and transparent", values=[5.0, 20.0],
                 gradients=[3.0, 1.0], boxes=[[0.0, 10.0, 0.0, 2.0]],
                 colors=[[0.2, 0.5, 1.0]], opacities=[0.8]),
            case("on the border: inside (closed boxes)", values=[0.0, 10.0, 4.0, 4.0],
                 gradients=[1.0, 1.0, 0.0, 2.0], boxes=[[0.0, 10.0, 0.0, 2.0]],
                 colors=[[0.2, 0.5, 1.0]], opacities=[0.8]),
            case("two boxes overlap: opacities add, colours weighted by opacity",
                 values=[5.0, 5.0, 12.0], gradients=[1.0, 3.0, 1.0],
                 boxes=[[0.0, 10.0, 0.0, 4.0], [4.0, 15.0, 0.0, 2.0]],
                 colors=[[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], opacities=[0.3, 0.1]),
            case("the opacity is at most 1", values=[1.0], gradients=[1.0],
                 boxes=[[0.0, 2.0, 0.0, 2.0], [0.5, 3.0, 0.5, 3.0]],
                 colors=[[1.0, 1.0, 0.0], [0.0, 1.0, 1.0]], opacities=[0.7, 0.6]),
            random_case("random boxes", seed=77,
                        make=lambda rng: _tf2d_points(rng, 60, _random_boxes(rng, 4))),
            hidden_case("many boxes", make=lambda rng: _tf2d_points(
                rng, 200, _random_boxes(rng, int(rng.integers(3, 8))))),
            hidden_case("one box, points on its border", make=lambda rng: _tf2d_points(
                rng, 40, _random_boxes(rng, 1))),
        ], hint="box w holds (v, g) when v0 <= v <= v1 and g0 <= g <= g1; sum the opacities a_w "
                "of the boxes that hold a point: its opacity is min(1, sum), its colour "
                "sum(a_w c_w) / sum(a_w) (black where the sum is 0)"),
        Task("correct_opacity(alpha, step, reference_step)", reference=_correct_opacity,
             compare=compare.ROUNDING, cases=[
            case("step = reference_step: unchanged", alpha=[0.0, 0.3, 1.0], step=0.5,
                 reference_step=0.5),
            case("half a step", alpha=[0.19, 0.75], step=0.5, reference_step=1.0),
            case("a longer step is more opaque", alpha=[0.1, 0.5], step=3.0,
                 reference_step=1.0),
            case("transparent and opaque stay so", alpha=[0.0, 1.0], step=0.1,
                 reference_step=2.0),
            random_case("random opacities and steps", seed=78, make=lambda rng: dict(
                alpha=rng.random(50), step=float(rng.uniform(0.05, 2.0)),
                reference_step=float(rng.uniform(0.05, 2.0)))),
            hidden_case("a lookup table of opacities", make=lambda rng: dict(
                alpha=rng.random((int(rng.integers(64, 257)),)) ** 3,
                step=float(rng.uniform(0.1, 1.0)),
                reference_step=float(rng.uniform(0.01, 0.2)))),
            hidden_case("float32 opacities", make=lambda rng: dict(
                alpha=rng.random(30).astype(np.float32), step=float(rng.uniform(0.1, 1.0)),
                reference_step=float(rng.uniform(0.5, 3.0)))),
        ], hint="1 - (1 - alpha) ** (step / reference_step), in float64: transmittances "
                "multiply along the ray"),
    ],
)
