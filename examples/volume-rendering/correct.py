"""A correct submission of the "volume-rendering" assignment (NumPy only)."""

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
    tnear = np.maximum(entry.max(axis=1), 0.0)
    tfar = exit_.min(axis=1)
    miss = tnear > tfar
    return np.where(miss, np.nan, tnear), np.where(miss, np.nan, tfar)


def trilinear_sample(volume, point):
    v = np.asarray(volume, dtype=np.float64)
    p = np.asarray(point, dtype=np.float64)
    n = np.array(v.shape)
    if np.any(p < 0) or np.any(p > n - 1):
        return np.nan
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
    color = af * f[..., :3] + (1 - af) * ab * b[..., :3]
    alpha = af + (1 - af) * ab
    return np.concatenate([color, alpha], axis=-1)


def composite_ray(samples_rgba):
    s = np.asarray(samples_rgba, dtype=np.float64)
    color = np.zeros(3)
    alpha = 0.0
    for r, g, b, a in s:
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
    above = s >= level                               # NaN samples are never above
    k = np.argmax(above, axis=1)                     # the first sample at or above
    hit = above.any(axis=1)
    rows = np.arange(s.shape[0])
    out = np.full(s.shape[0], np.nan)
    first = hit & (k == 0)
    out[first] = t[first, 0]
    between = hit & (k > 0)
    r, kk = rows[between], k[between]
    f0, f1 = s[r, kk - 1], s[r, kk]
    out[between] = t[r, kk - 1] + (level - f0) / (f1 - f0) * (t[r, kk] - t[r, kk - 1])
    return out


def ray_mip(samples):
    s = np.asarray(samples, dtype=np.float64)
    valid = ~np.isnan(s)
    out = np.full(s.shape[0], np.nan)
    some = valid.any(axis=1)
    if s.shape[1] > 0:
        out[some] = np.where(valid, s, -np.inf).max(axis=1)[some]
    return out


def ray_average(samples):
    s = np.asarray(samples, dtype=np.float64)
    valid = ~np.isnan(s)
    count = valid.sum(axis=1)
    total = np.where(valid, s, 0.0).sum(axis=1)
    out = np.full(s.shape[0], np.nan)
    out[count > 0] = total[count > 0] / count[count > 0]
    return out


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
    w = np.where(inside, a, 0.0)                     # (n, boxes)
    total = w.sum(axis=1)
    out = np.zeros((len(total), 4))
    some = total > 0
    out[some, :3] = (w @ c)[some] / total[some, None]
    out[:, 3] = np.minimum(1.0, total)
    return out


def correct_opacity(alpha, step, reference_step):
    a = np.asarray(alpha, dtype=np.float64)
    return 1.0 - (1.0 - a) ** (step / reference_step)
