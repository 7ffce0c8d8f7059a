"""A buggy submission of the "volume-rendering" assignment, with known mistakes.

Expected score 6.3994 / 12 (= 1 + 1.4 + 0.7 + 1/7 + 0.4 + 4/11 + 3/8 + 3/8 + 1 + 0.5
+ 1/7):
- tf_lookup: correct (1 point).
- log_histogram: correct (1 point).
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
- ray_first_hit: returns the t of the first sample at or above the level, not
  interpolated between it and the sample before: passes only "inside at the
  first sample: its t", "never reaches the level -> NaN", "a sample exactly at
  the level (inside)" and "samples exactly at the level" (4/11 of 1 point).
- ray_mip: ``s.max(axis=1)`` without skipping the NaN after a ray's exit:
  passes only "one ray", "negative values, and a ray that misses -> NaN" and
  "no samples at all (m = 0)" (3/8 of 1 point).
- ray_average: divides every ray's sum by m, not by its number of samples:
  passes only "one ray", "a ray that misses -> NaN" and "no samples at all
  (m = 0)" (3/8 of 1 point).
- tf2d_rectangles: the colour where boxes overlap is the plain mean of their
  colours, not weighted by opacity: passes the cases without overlaps, "inside
  one box", "outside every box: black and transparent", "on the border: inside
  (closed boxes)" and "one box, points on its border" (4/8 of 1 point).
- correct_opacity: ``alpha * step / reference_step`` (linear in the step):
  passes only "step = reference_step: unchanged" (1/7 of 1 point).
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


def ray_first_hit(samples, t, level):
    s = np.asarray(samples, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    above = s >= level
    k = np.argmax(above, axis=1)
    out = t[np.arange(s.shape[0]), k]                # BUG: the sample's t, not interpolated
    return np.where(above.any(axis=1), out, np.nan)


def ray_mip(samples):
    s = np.asarray(samples, dtype=np.float64)
    if s.shape[1] == 0:
        return np.full(s.shape[0], np.nan)
    return s.max(axis=1)                             # BUG: a NaN sample makes the ray NaN


def ray_average(samples):
    s = np.asarray(samples, dtype=np.float64)
    valid = ~np.isnan(s)
    total = np.where(valid, s, 0.0).sum(axis=1)
    out = total / max(s.shape[1], 1)                 # BUG: divides by m, not by the samples
    return np.where(valid.any(axis=1), out, np.nan)


def log_histogram(values, bins, lo, hi):
    v = np.asarray(values, dtype=np.float64).ravel()
    counts, _ = np.histogram(v[~np.isnan(v)], bins=bins, range=(lo, hi))
    return np.log10(1.0 + counts)


def tf2d_rectangles(values, gradients, boxes, colors, opacities):
    v = np.asarray(values, dtype=np.float64)[:, None]
    g = np.asarray(gradients, dtype=np.float64)[:, None]
    b = np.asarray(boxes, dtype=np.float64)
    c = np.asarray(colors, dtype=np.float64)
    a = np.asarray(opacities, dtype=np.float64)
    inside = (v >= b[:, 0]) & (v <= b[:, 1]) & (g >= b[:, 2]) & (g <= b[:, 3])
    w = np.where(inside, a, 0.0)
    n_in = inside.sum(axis=1)
    out = np.zeros((len(w), 4))
    some = n_in > 0
    out[some, :3] = (inside.astype(float) @ c)[some] / n_in[some, None]   # BUG: plain mean
    out[:, 3] = np.minimum(1.0, w.sum(axis=1))
    return out


def correct_opacity(alpha, step, reference_step):
    a = np.asarray(alpha, dtype=np.float64)
    return np.minimum(1.0, a * step / reference_step)   # BUG: linear in the step
