"""Object-order volume rendering: a stack of textured slices, composited back to front.

The image-order ray caster (:func:`volvis_ref.render.raycast`) loops over
pixels and walks along each pixel's ray. This renderer turns the loops
around, as texture-based GPU renderers do: it loops over the **slices** of
the volume, the grid planes perpendicular to the grid axis most parallel to
the viewing direction, from the farthest to the nearest, and "draws" each
slice into the image with the over operator. Drawing a slice means, for every
pixel, finding where the pixel's ray crosses the slice's plane, sampling the
slice bilinearly there (a 2D texture lookup), classifying the value with the
transfer function, and blending it over what the farther slices left.

Along a ray of unit direction ``d`` consecutive planes perpendicular to axis
``a`` are ``spacing[a] / |d[a]|`` apart, so each slice's opacity is
corrected for that length (:func:`volvis_ref.render.transfer.correct_opacity`):
``1 - (1 - alpha) ** (spacing[a] / |d[a]| / reference_step)``. The samples a
ray meets are then exactly the ones a ray caster would take at the crossings
with the grid planes, and the two images agree closely (see
:func:`render_slices`). What object order cannot do is stop early: the
nearest slice comes last.

References
----------
.. [1] B. Cabral, N. Cam and J. Foran, "Accelerated volume rendering and
   tomographic reconstruction using texture mapping hardware", Proc. 1994
   Symposium on Volume Visualization, 91-98. :doi:`10.1145/197938.197972`
.. [2] T. Porter and T. Duff, "Compositing digital images", SIGGRAPH '84,
   253-259. :doi:`10.1145/800031.808606`
"""

from __future__ import annotations

import numpy as np

from volvis_ref._geometry import TOLERANCE, resolve
from volvis_ref._jit import parallel_kernel, prange
from volvis_ref._validate import as_int, describe

__all__ = ["render_slices"]


@parallel_kernel
def _slice_stack_kernel(vol, grid, axis, order, rays, table, color, alpha):
    """Composite the grid planes perpendicular to ``axis`` in the order ``order``.

    Parameters
    ----------
    vol : (n0, n1, n2) float32 or float64
    grid : ((3,) float64, (3,) float64)
        ``(origin, spacing)`` of the samples.
    axis : int
        0, 1 or 2.
    order : (m,) int64
        Plane indices along ``axis``, farthest first.
    rays : ((P, 3) float64, (P, 3) float64)
        ``(ray_o, ray_d)``: ray origins and unit directions, one per pixel.
    table : ((n, 4) float64, float, float, float)
        ``(lut, lo, hi, reference_step)``: RGBA over ``[lo, hi]`` (linear
        between entries, clamped outside), entries clipped to [0, 1], and the
        length its opacities are for.
    color : (P, 3) float64
        Premultiplied accumulated colour, updated in place (start at 0).
    alpha : (P,) float64
        Accumulated opacity, updated in place (start at 0).

    Each plane is one pass over the pixels (``prange``); a pixel's slot is
    written only by its own iteration. Per pixel and plane: ``t`` where the
    ray meets the plane, skipped if ``t < 0`` or the crossing is outside the
    plane's grid; bilinear sample of the plane, skipped if NaN; LUT lookup;
    opacity corrected for ``spacing[axis] / |d[axis]|``; then
    ``C = a c + (1 - a) C``, ``A = a + (1 - a) A`` (over, back to front).
    """
    origin, spacing = grid
    ray_o, ray_d = rays
    lut, lo, hi, reference_step = table
    shape = vol.shape
    b = 1 if axis == 0 else 0
    c = 2 if axis != 2 else 1
    nb = shape[b]
    nc = shape[c]
    nl = lut.shape[0]
    scale = (nl - 1) / (hi - lo)
    npix = ray_o.shape[0]
    for m in range(order.shape[0]):
        k = order[m]
        plane = origin[axis] + k * spacing[axis]
        for p in prange(npix):
            da = ray_d[p, axis]
            if da == 0.0:
                continue
            t = (plane - ray_o[p, axis]) / da
            if t < 0.0:
                continue
            u = (ray_o[p, b] + t * ray_d[p, b] - origin[b]) / spacing[b]
            v = (ray_o[p, c] + t * ray_d[p, c] - origin[c]) / spacing[c]
            if (u < -TOLERANCE or u > nb - 1 + TOLERANCE or v < -TOLERANCE
                    or v > nc - 1 + TOLERANCE):
                continue
            u = min(max(u, 0.0), nb - 1.0)
            v = min(max(v, 0.0), nc - 1.0)
            i = min(int(u), nb - 2)
            j = min(int(v), nc - 2)
            fu = u - i
            fv = v - j
            if axis == 0:
                f00 = vol[k, i, j]
                f01 = vol[k, i, j + 1]
                f10 = vol[k, i + 1, j]
                f11 = vol[k, i + 1, j + 1]
            elif axis == 1:
                f00 = vol[i, k, j]
                f01 = vol[i, k, j + 1]
                f10 = vol[i + 1, k, j]
                f11 = vol[i + 1, k, j + 1]
            else:
                f00 = vol[i, j, k]
                f01 = vol[i, j + 1, k]
                f10 = vol[i + 1, j, k]
                f11 = vol[i + 1, j + 1, k]
            a0 = (1.0 - fv) * f00 + fv * f01
            a1 = (1.0 - fv) * f10 + fv * f11
            value = (1.0 - fu) * a0 + fu * a1
            if value != value:
                continue
            x = (value - lo) * scale
            x = min(max(x, 0.0), nl - 1.0)
            e = min(int(x), nl - 2)
            w = x - e
            a0 = lut[e, 3]
            a1 = lut[e + 1, 3]
            if a0 <= 0.0 and a1 <= 0.0:
                continue
            power = spacing[axis] / abs(da) / reference_step
            a0 = 1.0 - (1.0 - a0) ** power
            a1 = 1.0 - (1.0 - a1) ** power
            a = (1.0 - w) * a0 + w * a1
            for q in range(3):
                cq = (1.0 - w) * lut[e, q] + w * lut[e + 1, q]
                color[p, q] = a * cq + (1.0 - a) * color[p, q]
            alpha[p] = a + (1.0 - a) * alpha[p]


def _as_background(background) -> np.ndarray:
    bg = np.asarray(background, dtype=np.float64) if not isinstance(background, np.ndarray) \
        else background.astype(np.float64)
    if bg.ndim == 0:
        bg = np.array([float(bg)] * 3 + [1.0])
    if bg.shape == (3,):
        bg = np.append(bg, 1.0)
    if bg.shape != (4,) or not np.all(np.isfinite(bg)) or np.any((bg < 0) | (bg > 1)):
        raise ValueError(f"background must be a grey level, RGB or RGBA in [0, 1], "
                         f"got {describe(background)}")
    return bg


def render_slices(volume, camera, *, transfer_function, spacing=None, origin=None,
                  axis=None, lut_size: int = 1024, background=(0.0, 0.0, 0.0, 0.0), grid=None):
    """Render a volume by compositing its axis-aligned slices back to front.

    Parameters
    ----------
    volume : (n0, n1, n2) array_like of float, or Field
        Samples indexed ``[i, j, k]``; NaN samples are transparent.
    camera : volvis_ref.render.Camera
        Any object with ``rays() -> (origins (H*W, 3), directions (H*W, 3))``,
        ``image_size = (H, W)`` and ``direction`` (3,).
    transfer_function : TransferFunction1D, keyword-only
        Anything with ``ndim == 1``, ``reference_step`` and
        ``to_lut(n) -> (lut (n, 4), lo, hi)``.
    spacing, origin : float or (3,) float, optional, keyword-only
        Grid geometry (defaults: the Field's, or 1 and 0; with a Field, an
        explicit value must agree with the field's).
    grid : volvis_ref.grids.UniformGrid, optional, keyword-only
        Where the samples sit, instead of ``spacing``/``origin``.
    axis : {0, 1, 2}, optional, keyword-only
        The slicing axis; default the axis along which ``camera.direction``
        has its largest component (the slices most perpendicular to the view).
        Slices are drawn from the farthest to the nearest along that axis.
    lut_size : int, keyword-only
        Entries of the lookup table sampled from the transfer function.
    background : float or (3,) or (4,) float in [0, 1], keyword-only
        Colour behind the volume (default transparent black).

    Returns
    -------
    (H, W, 4) float64
        Straight (not premultiplied) RGBA, row 0 at the top, like
        :func:`~volvis_ref.render.raycast`. With ``C`` the accumulated
        (premultiplied) colour and ``A`` the accumulated opacity of a pixel
        and ``b`` the background, the volume is laid over the background:
        ``alpha = A + (1 - A) b_alpha`` and ``rgb = (C + (1 - A) b_alpha
        b_rgb) / alpha`` (0 where ``alpha`` is 0).

    Notes
    -----
    Agreement with :func:`volvis_ref.render.raycast` (``mode="composite"``,
    no shading, no jitter): for a parallel camera looking along a grid axis
    with ``step = spacing[axis]`` both take the same samples (one per grid
    plane) and agree to a few 1e-3 on a smooth volume (the tests state the
    tolerance). For other views the slices sample each ray at a spacing
    ``spacing[axis] / |d[axis]|`` that varies with the direction; the
    difference is a sampling difference and shrinks with finer grids.

    Raises
    ------
    ValueError, TypeError
        Bad volume, geometry, camera, transfer function or background.
    """
    samples = resolve(volume, ndim=3, name="volume", spacing=spacing, origin=origin, grid=grid,
                      finite=True, allow_nan=True, func="render_slices")
    vol, spacing, origin = samples.values, samples.spacing, samples.origin
    for attr in ("rays", "image_size", "direction"):
        if not hasattr(camera, attr):
            raise TypeError(f"camera must be a volvis_ref.render.Camera, got {describe(camera)}")
    tf = transfer_function
    if getattr(tf, "ndim", None) != 1 or not hasattr(tf, "to_lut"):
        raise TypeError("transfer_function must be a 1D transfer function (ndim == 1 with "
                        f"to_lut), got {describe(tf)}")
    lut_size = as_int(lut_size, name="lut_size", low=2)
    bg = _as_background(background)
    lut, lo, hi = tf.to_lut(lut_size)
    lut = np.asarray(lut, dtype=np.float64)
    if lut.ndim != 2 or lut.shape[1] != 4 or not np.all(np.isfinite(lut)):
        raise ValueError(f"transfer_function.to_lut() must return a finite (n, 4) table, "
                         f"got {describe(lut)}")
    lut = np.ascontiguousarray(np.clip(lut, 0.0, 1.0))
    lo, hi = float(lo), float(hi)
    if not hi > lo:
        raise ValueError(f"transfer_function.to_lut gave an empty range [{lo}, {hi}]")
    direction = np.asarray(camera.direction, dtype=np.float64)
    if axis is None:
        axis = int(np.argmax(np.abs(direction)))
    else:
        axis = as_int(axis, name="axis", low=0, high=2)
    n = vol.shape[axis]
    order = np.arange(n, dtype=np.int64)
    if direction[axis] > 0:
        order = order[::-1].copy()
    ray_o, ray_d = camera.rays()
    ray_o = np.ascontiguousarray(ray_o, dtype=np.float64)
    ray_d = np.ascontiguousarray(ray_d, dtype=np.float64)
    ray_d = ray_d / np.linalg.norm(ray_d, axis=1, keepdims=True)
    color = np.zeros((ray_o.shape[0], 3))
    alpha = np.zeros(ray_o.shape[0])
    _slice_stack_kernel(vol, (origin, spacing), axis, order, (ray_o, ray_d),
                        (lut, lo, hi, float(tf.reference_step)), color, alpha)
    h, w = camera.image_size
    ba = (1.0 - alpha) * bg[3]
    total = alpha + ba
    premult = color + ba[:, None] * bg[:3]
    out = np.zeros((h * w, 4))
    seen = total > 0.0
    out[seen, :3] = premult[seen] / total[seen, None]
    out[:, 3] = total
    return out.reshape(h, w, 4)
