"""A buggy submission of the "volume-rendering" assignment, with known mistakes.

Expected score 3.6429 / 6 (= 1 + 1.4 + 0.7 + 1/7 + 0.4):
- tf_lookup: correct (1 point).
- ray_box_intersection: treats the ray as a whole line (tnear not clamped to 0),
  so a box behind the ray is "hit" and a ray starting inside gets a negative
  tnear: fails "misses and a box behind the ray -> NaN", "origin inside the
  box: tnear = 0" and "random rays, many" (a few of its origins are inside the
  box) (7/10 of 2 points).
- trilinear_sample: clamps points outside the volume onto it instead of
  returning NaN: fails "outside -> NaN", "just outside, below 0 -> NaN (no
  wrap-around)" and "just outside, negative" (7/10 of 1 point).
- over: forgets the back's opacity in the colour (c = a_f c_f + (1 - a_f) c_b):
  passes only "opaque front hides the back" (1/7 of 1 point).
- composite_ray: composites in the wrong order (the last sample in front):
  passes only "one sample", "no samples (m = 0)", "fully transparent" and "short
  rays, float32" (a hidden case of rays with at most 2 samples; the variant of
  the identity "buggy" has fewer than 2) (4/10 of 1 point).
"""

import numpy as np


def ray_box_intersection(origin, direction, lo, hi):
    o = np.asarray(origin, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - o) / d
        t2 = (hi - o) / d
    entry = np.minimum(t1, t2)
    exit_ = np.maximum(t1, t2)
    parallel = d == 0.0
    in_slab = (o >= lo) & (o <= hi)
    entry = np.where(parallel, np.where(in_slab, -np.inf, np.inf), entry)
    exit_ = np.where(parallel, np.where(in_slab, np.inf, -np.inf), exit_)
    tnear = entry.max(axis=1)                      # BUG: not clamped to t >= 0
    tfar = exit_.min(axis=1)
    miss = tnear > tfar
    return np.where(miss, np.nan, tnear), np.where(miss, np.nan, tfar)


def trilinear_sample(volume, point):
    v = np.asarray(volume, dtype=np.float64)
    n = np.array(v.shape)
    p = np.clip(np.asarray(point, dtype=np.float64), 0, n - 1)   # BUG: no NaN outside
    i = np.minimum(np.floor(p).astype(int), n - 2)
    t = p - i
    out = 0.0
    for a in (0, 1):
        for b in (0, 1):
            for c in (0, 1):
                w = ((t[0] if a else 1 - t[0]) * (t[1] if b else 1 - t[1])
                     * (t[2] if c else 1 - t[2]))
                out += w * v[i[0] + a, i[1] + b, i[2] + c]
    return out


def over(front_rgba, back_rgba):
    f = np.asarray(front_rgba, dtype=np.float64)
    b = np.asarray(back_rgba, dtype=np.float64)
    af, ab = f[..., 3:], b[..., 3:]
    color = af * f[..., :3] + (1 - af) * b[..., :3]          # BUG: missing a_b
    alpha = af + (1 - af) * ab
    return np.concatenate([color, alpha], axis=-1)


def composite_ray(samples_rgba):
    s = np.asarray(samples_rgba, dtype=np.float64)
    color = np.zeros(3)
    alpha = 0.0
    for r, g, b, a in s[::-1]:                                 # BUG: back sample first
        color += (1 - alpha) * a * np.array([r, g, b])
        alpha += (1 - alpha) * a
    return np.array([color[0], color[1], color[2], alpha])


def tf_lookup(values, points, colors, opacities):
    x = np.asarray(values, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    c = np.asarray(colors, dtype=np.float64)
    a = np.asarray(opacities, dtype=np.float64)
    out = np.empty(x.shape + (4,))
    for k in range(3):
        out[..., k] = np.interp(x, p, c[:, k])
    out[..., 3] = np.interp(x, p, a)
    return out
