"""Slow, obviously-correct twins of volvis_ref.render's camera and ray caster.

One Python loop iteration per pixel (and per sample where compositing needs
it); samples come from ``volvis_ref.interpolate.trilinear`` and
``volvis_ref.interpolate.gradient`` at physical points, lookup tables are read
with ``numpy.interp``. No acceleration: no early termination, no empty-space
skipping.
"""

from __future__ import annotations

import math

import numpy as np

import volvis_ref.interpolate as vi


def naive_rays(camera):
    """Origins and unit directions, pixel by pixel, from the camera's definition."""
    h, w = camera.image_size
    fwd = np.asarray(camera.focal_point, float) - np.asarray(camera.position, float)
    fwd = fwd / math.sqrt(float(fwd @ fwd))
    right = np.cross(fwd, np.asarray(camera.view_up, float))
    right = right / math.sqrt(float(right @ right))
    up = np.cross(right, fwd)
    if camera.projection == "perspective":
        half_h = math.tan(math.radians(camera.view_angle) / 2)
    else:
        half_h = camera.parallel_scale
    half_w = half_h * w / h
    origins = []
    directions = []
    for r in range(h):
        for c in range(w):
            x = (2 * (c + 0.5) / w - 1) * half_w
            y = (1 - 2 * (r + 0.5) / h) * half_h
            if camera.projection == "perspective":
                d = fwd + x * right + y * up
                origins.append(np.asarray(camera.position, float))
                directions.append(d / math.sqrt(float(d @ d)))
            else:
                origins.append(np.asarray(camera.position, float) + x * right + y * up)
                directions.append(fwd)
    return np.array(origins), np.array(directions)


def naive_intersect_box(origin, direction, lo, hi):
    """Entry and exit ``t`` of one ray against a box, or ``(inf, -inf)``."""
    t0, t1 = -math.inf, math.inf
    for a in range(3):
        if direction[a] == 0:
            if not lo[a] <= origin[a] <= hi[a]:
                return math.inf, -math.inf
            continue
        ta = (lo[a] - origin[a]) / direction[a]
        tb = (hi[a] - origin[a]) / direction[a]
        t0 = max(t0, min(ta, tb))
        t1 = min(t1, max(ta, tb))
    return (t0, t1) if t0 <= t1 else (math.inf, -math.inf)


def _lookup(table, lo, hi, glo, ghi, v, gm):
    """RGBA of table (nv, ng, 4) at value v and gradient magnitude gm (bilinear, clamped)."""
    nv, ng = table.shape[:2]
    xv = np.linspace(lo, hi, nv) if hi > lo else None
    col = []
    for q in range(ng):
        if xv is None:
            col.append(table[0, q])
        else:
            col.append(np.array([np.interp(v, xv, table[:, q, ch]) for ch in range(4)]))
    if ng == 1:
        return col[0]
    y = np.clip((gm - glo) * (ng - 1) / (ghi - glo), 0, ng - 1)
    q = min(int(y), ng - 2)
    return (1 - (y - q)) * col[q] + (y - q) * col[q + 1]


def _phong(rgb, grad, d, shading):
    norm = float(np.linalg.norm(grad))
    if shading is None or norm == 0:
        return rgb
    n = -grad / norm
    v = -d
    if n @ v < 0:
        n = -n
    if shading.get("light_direction") is None:
        light = v
    else:
        light = np.asarray(shading["light_direction"], float)
        light = light / np.linalg.norm(light)
    ndl = max(float(n @ light), 0.0)
    spec = 0.0
    if ndl > 0 and shading["specular"] > 0:
        rv = float((2 * ndl * n - light) @ v)
        if rv > 0:
            spec = shading["specular"] * rv ** shading["shininess"]
    return np.minimum((shading["ambient"] + shading["diffuse"] * ndl) * rgb + spec, 1.0)


def naive_raycast(volume, camera, *, table, lo, hi, glo=0.0, ghi=1.0, reference_step=1.0,
                  mode="composite", step=0.5, spacing=(1, 1, 1), origin=(0, 0, 0), level=None,
                  shading=None, background=(0, 0, 0, 0), offsets=None, refine=12):
    """A per-ray loop of every compositing mode; ``step`` is physical here.

    ``table`` is the lookup table ``(nv, ng, 4)`` (already the default one
    when testing ``transfer_function=None``). Returns ``(rgba (H, W, 4),
    scalar (H, W))`` with the conventions of ``raycast``.
    """
    volume = np.asarray(volume, dtype=np.float64)
    spacing = np.asarray(spacing, float)
    origin = np.asarray(origin, float)
    shape = np.array(volume.shape)
    lo_box, hi_box = origin, origin + (shape - 1) * spacing
    h, w = camera.image_size
    table = np.asarray(table, float)
    if mode.startswith("composite"):
        table = table.copy()
        table[..., 3] = 1 - (1 - table[..., 3]) ** (step / reference_step)
    origins, directions = naive_rays(camera)
    bg = np.asarray(background, float)
    rgba = np.zeros((h * w, 4))
    scalar = np.full(h * w, np.nan)
    for p in range(h * w):
        o, d = origins[p], directions[p]
        t_in, t_out = naive_intersect_box(o, d, lo_box, hi_box)
        ts = []
        if t_in <= t_out:
            t0 = max(t_in, 0.0) + (0.0 if offsets is None else offsets[p] * step)
            m = 0
            while t0 + m * step <= t_out + 1e-9 * step:
                ts.append(t0 + m * step)
                m += 1
        pts = np.array([o + t * d for t in ts]).reshape(-1, 3)
        vals = vi.trilinear(volume, pts, spacing=spacing, origin=origin) if len(ts) else []
        color = np.zeros(3)
        alpha = 0.0
        if mode in ("mip", "minip", "average") and len(ts):
            scalar[p] = {"mip": np.max, "minip": np.min, "average": np.mean}[mode](vals)
            c = _lookup(table, lo, hi, glo, ghi, scalar[p], 0.0)
            color, alpha = c[3] * c[:3], c[3]
        elif mode == "composite_back_to_front" or mode == "composite":
            order = range(len(ts)) if mode == "composite" else range(len(ts) - 1, -1, -1)
            for m in order:
                grad = np.zeros(3)
                if table.shape[1] > 1 or shading is not None:
                    grad = vi.gradient(volume, spacing=spacing, origin=origin,
                                       points=pts[m:m + 1])[0]
                c = _lookup(table, lo, hi, glo, ghi, vals[m], float(np.linalg.norm(grad)))
                a = c[3]
                if a <= 0:
                    continue
                rgb = _phong(c[:3], grad, d, shading)
                if mode == "composite":
                    color = color + (1 - alpha) * a * rgb
                    alpha = alpha + (1 - alpha) * a
                else:
                    color = a * rgb + (1 - a) * color
                    alpha = a + (1 - a) * alpha
            scalar[p] = alpha
        elif mode == "first_hit":
            inside = [m for m in range(len(ts)) if vals[m] >= level]
            if inside:
                m = inside[0]
                if m == 0:
                    th = ts[0]
                else:
                    def f(t):
                        return vi.trilinear(volume, (o + t * d)[None], spacing=spacing,
                                            origin=origin)[0] - level
                    ta, tb = ts[m - 1], ts[m]
                    fa, fb = f(ta), f(tb)
                    for _ in range(refine):
                        tm = 0.5 * (ta + tb)
                        fm = f(tm)
                        if fm >= 0:
                            tb, fb = tm, fm
                        else:
                            ta, fa = tm, fm
                    th = ta + (tb - ta) * (-fa / (fb - fa)) if fb > fa else tb
                x = o + th * d
                grad = vi.gradient(volume, spacing=spacing, origin=origin, points=x[None])[0]
                c = _lookup(table, lo, hi, glo, ghi, level, float(np.linalg.norm(grad)))
                color, alpha = _phong(c[:3], grad, d, shading), 1.0
                scalar[p] = th
        ba = bg[3] * (1 - alpha)
        fa = alpha + ba
        rgba[p, :3] = (color + ba * bg[:3]) / fa if fa > 0 else 0.0
        rgba[p, 3] = fa
    return rgba.reshape(h, w, 4), scalar.reshape(h, w)
