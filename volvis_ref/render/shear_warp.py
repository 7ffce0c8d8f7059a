"""Shear-warp volume rendering (Lacroute and Levoy's factorisation), parallel projection.

A parallel view of a volume factors into a **shear** of object space and a
**2D warp** of an image [1]_. In index coordinates ``u = (x - origin) /
spacing`` every ray has the direction ``e = d / spacing`` (``d`` the unit
view direction). The *principal axis* ``a`` is the one with the largest
``|e[a]|``; the grid planes ``u[a] = k`` (the slices) are the ones most
perpendicular to the rays. Between slice ``0`` and slice ``k`` a ray moves
by ``k * (e[b] / e[a], e[c] / e[a])`` along the other two axes ``b < c``:
translating slice ``k`` by minus that amount (the shear; the same 2D
translation for every voxel of the slice) lines up, pixel by pixel, the
samples of one ray across all slices. So:

1. **shear and composite**: the *intermediate image* lives on the base
   plane (slice 0) with one pixel per voxel (``intermediate_scale`` pixels
   per voxel on request); the slices are visited **front to back**, each is
   resampled bilinearly at the translated pixel positions (with parallel
   projection the four bilinear weights are the same for every pixel of a
   slice), classified through the transfer function, and composited into
   the intermediate image with ``C <- C + (1 - A) a c``, ``A <- A + (1 - A)
   a``; pixels that reach ``early_termination`` are skipped from then on
   (Lacroute's opaque-pixel skipping);
2. **warp**: each final pixel's ray meets the base plane at a point that is
   an affine function of the pixel's row and column; the intermediate image
   is sampled there bilinearly (premultiplied colour and opacity) and laid
   over the background.

Only **parallel projection** is implemented: a perspective camera is a
``ValueError`` (the perspective factorisation also scales each slice).

Lacroute and Levoy classify the voxels before resampling (run-length
encoded, pre-classified volumes); here the scalar is resampled and then
classified (post-classification), as :func:`~volvis_ref.render.raycast`
does, so that the two images can be compared sample for sample. The
distance between consecutive slices along a ray is ``spacing[a] / |d[a]|``
and the opacities are corrected for it.

References
----------
.. [1] P. Lacroute and M. Levoy, "Fast volume rendering using a shear-warp
   factorization of the viewing transformation", SIGGRAPH '94, 451-458.
   :doi:`10.1145/192161.192283`
.. [2] T. Porter and T. Duff, "Compositing digital images", SIGGRAPH '84,
   253-259. :doi:`10.1145/800031.808606`
"""

from __future__ import annotations

import numpy as np

from volvis_ref._geometry import TOLERANCE
from volvis_ref._jit import parallel_kernel, prange
from volvis_ref._validate import as_int, as_scalar
from volvis_ref.render import _raycast_kernels
from volvis_ref.render.texture_slices import _corrected, _prepare, _with_common_doc

__all__ = ["shear_warp"]


@parallel_kernel
def _shear_composite_kernel(values, axis, order, sheared, lut, classify, early, depth, inter):
    """Composite the sheared slices, front to back, into the intermediate image.

    Parameters
    ----------
    values : (n0, n1, n2) float32 or float64
    axis : int
        The principal axis ``a``; ``b < c`` are the other two.
    order : (n_a,) int64
        Slice indices, nearest first.
    sheared : ((2,) float64, (2,) float64, float)
        ``(shear, base, inv_scale)``: ``shear = (e[b] / e[a], e[c] / e[a])``,
        how far a ray moves along ``b`` and ``c`` (in cells) from one slice
        to the next; ``base``, the base-plane coordinates (cells along
        ``b``, ``c``) of intermediate pixel ``(0, 0)``; ``inv_scale``, cells
        per intermediate pixel.
    lut : (n, 1, 4) float64
        Straight RGBA, opacities corrected for the slice distance.
    classify : (float, float)
        ``(lo, vscale)``: value of LUT entry 0 and entries per unit value.
    early : float
        Pixels with accumulated opacity >= ``early`` take no more samples.
    depth : (float, (3,) float64)
        ``(depth0, depth_step)``: depth (along the view, from the image
        plane) of index point ``(0, 0, 0)`` and its derivatives along ``a``,
        ``b``, ``c``; a sample's depth is ``depth0 + u_a depth_step[0] + u_b
        depth_step[1] + u_c depth_step[2]``, and samples at negative depth
        (behind the image plane) are skipped.
    inter : (mb, mc, 4) float64
        Premultiplied RGB and opacity, updated in place (start at 0).

    One ``prange`` iteration per intermediate scanline (fixed ``b``); it
    visits every slice and writes only its own row.
    """
    shape = values.shape
    b = 1 if axis == 0 else 0
    c = 2 if axis != 2 else 1
    na = shape[axis]
    nb = shape[b]
    nc = shape[c]
    n0, n1, n2 = shape
    flat = values.ravel()
    shear, base, inv_scale = sheared
    lo, vscale = classify
    depth0, depth_step = depth
    mb = inter.shape[0]
    mc = inter.shape[1]
    for ib in prange(mb):
        pb = base[0] + ib * inv_scale
        for m in range(order.shape[0]):
            k = order[m]
            qb = pb + k * shear[0]
            if qb < -TOLERANCE or qb > nb - 1 + TOLERANCE:
                continue
            i, fb = _raycast_kernels.cell_at(qb, nb)
            ka, fa = _raycast_kernels.cell_at(k, na)
            for ic in range(mc):
                if inter[ib, ic, 3] >= early:
                    continue
                qc = base[1] + ic * inv_scale + k * shear[1]
                if qc < -TOLERANCE or qc > nc - 1 + TOLERANCE:
                    continue
                if depth0 + k * depth_step[0] + qb * depth_step[1] + qc * depth_step[2] < 0.0:
                    continue
                j, fc = _raycast_kernels.cell_at(qc, nc)
                # bilinear in the slice: trilinear with weight 0 or 1 along the principal axis
                if axis == 0:
                    v = _raycast_kernels.trilinear_at(flat, (ka * n1 + i) * n2 + j, n1 * n2, n2,
                                                      fa, fb, fc)
                elif axis == 1:
                    v = _raycast_kernels.trilinear_at(flat, (i * n1 + ka) * n2 + j, n1 * n2, n2,
                                                      fb, fa, fc)
                else:
                    v = _raycast_kernels.trilinear_at(flat, (i * n1 + j) * n2 + ka, n1 * n2, n2,
                                                      fb, fc, fa)
                cr, cg, cb, a = _raycast_kernels.lut_lookup(lut, v, lo, vscale, 0.0, 0.0, 0.0)
                if not a > 0.0:
                    continue
                weight = (1.0 - inter[ib, ic, 3]) * a
                inter[ib, ic, 0] += weight * cr
                inter[ib, ic, 1] += weight * cg
                inter[ib, ic, 2] += weight * cb
                inter[ib, ic, 3] += weight


@parallel_kernel
def _warp_kernel(inter, warp, h, w, background, out):
    """The 2D warp: bilinear samples of the intermediate image at affine pixel positions.

    Parameters
    ----------
    inter : (mb, mc, 4) float64
        Premultiplied intermediate image; outside it everything is 0.
    warp : (2, 3) float64
        Intermediate coordinates of pixel ``(r, col)``: ``warp @ (r, col, 1)``.
    h, w : int
    background : (4,) float64
    out : (H*W, 4) float64
        Straight RGBA over the background, written in full.
    """
    mb = inter.shape[0]
    mc = inter.shape[1]
    for p in prange(h * w):
        r = p // w
        col = p - r * w
        x = warp[0, 0] * r + warp[0, 1] * col + warp[0, 2]
        y = warp[1, 0] * r + warp[1, 1] * col + warp[1, 2]
        i0 = int(np.floor(x))
        j0 = int(np.floor(y))
        fx = x - i0
        fy = y - j0
        acc0 = 0.0
        acc1 = 0.0
        acc2 = 0.0
        acc3 = 0.0
        for di in range(2):
            ii = i0 + di
            if ii < 0 or ii >= mb:
                continue
            wi = fx if di == 1 else 1.0 - fx
            for dj in range(2):
                jj = j0 + dj
                if jj < 0 or jj >= mc:
                    continue
                wgt = wi * (fy if dj == 1 else 1.0 - fy)
                acc0 += wgt * inter[ii, jj, 0]
                acc1 += wgt * inter[ii, jj, 1]
                acc2 += wgt * inter[ii, jj, 2]
                acc3 += wgt * inter[ii, jj, 3]
        _raycast_kernels.finish_pixel(out, p, acc0, acc1, acc2, acc3, background)


def _base_plane(points, origin, spacing, e, axis, others):
    """Base-plane coordinates ``(n, 2)`` where the rays through ``points (n, 3)`` meet slice 0."""
    u = (points - origin) / spacing
    t = -u[:, axis] / e[axis]
    return u[:, others] + t[:, None] * e[others]


@_with_common_doc
def shear_warp(volume, camera, *, transfer_function=None, spacing=None, origin=None, grid=None,
               background=(0.0, 0.0, 0.0, 0.0), intermediate_scale=1,
               early_termination=0.99) -> np.ndarray:
    """Render a volume by the shear-warp factorisation (parallel projection).

    Parameters
    ----------
    %(volume)s
    camera : Camera
        Must have ``projection="parallel"`` (perspective is a
        ``ValueError``: only the parallel factorisation is implemented).
        Samples behind the image plane through ``camera.position`` are not
        drawn, as in raycast.
    %(transfer_function)s
    %(geometry)s
    intermediate_scale : int, keyword-only
        Intermediate-image pixels per voxel along each slice axis (1, the
        paper's choice: one pixel per voxel; more gives a sharper warp for
        images larger than the volume).
    early_termination : float, keyword-only
        In ``(0, 1]``: an intermediate pixel whose opacity reaches this takes
        no more slices (1: only fully opaque pixels stop).

    %(returns)s

    Notes
    -----
    See the module docs for the factorisation. The samples of a ray are the
    crossings with the grid planes of the principal axis (one per slice, the
    same samples as :func:`~volvis_ref.render.render_slices` takes); what
    the warp adds is a second, 2D bilinear resampling of the composited
    image, which blurs by up to a voxel when the image has more pixels than
    the volume has voxels across (use ``intermediate_scale``).

    Agreement with ``raycast(..., mode="composite")`` (its defaults: step
    0.5 voxel, early termination 0.99), as ``tests/render/test_shear_warp.py``
    measures it on a 64^3 Gaussian blob with a 64 x 64 parallel view: mean
    |difference| of the premultiplied RGB images 0.0001 along a grid axis
    and 0.0003 from an oblique direction (asserted: < 0.03, and < 0.001).

    Raises
    ------
    ValueError, TypeError
        Bad volume, geometry, camera (perspective), transfer function,
        options or background; each message names the parameter.

    References
    ----------
    .. [1] P. Lacroute and M. Levoy, "Fast volume rendering using a
       shear-warp factorization of the viewing transformation", SIGGRAPH
       '94, 451-458. :doi:`10.1145/192161.192283`
    """
    scene = _prepare(volume, camera, transfer_function, spacing, origin, grid, background,
                     "shear_warp")
    if camera.projection != "parallel":
        raise ValueError("camera.projection must be 'parallel' for shear_warp (only the "
                         "parallel-projection factorisation is implemented), got "
                         f"{camera.projection!r}")
    scale = as_int(intermediate_scale, name="intermediate_scale", low=1)
    early = as_scalar(early_termination, name="early_termination", positive=True, high=1.0)
    values, sp, org = scene.values, scene.spacing, scene.origin
    d = np.asarray(camera.direction, dtype=np.float64)
    e = d / sp
    axis = int(np.argmax(np.abs(e)))
    others = [a for a in range(3) if a != axis]
    shear = e[others] / e[axis]
    na = values.shape[axis]
    order = np.arange(na, dtype=np.int64)
    if e[axis] < 0:
        order = order[::-1].copy()
    # the base plane covers every sheared slice: slice k's cell (q_b, q_c) is at q - k * shear
    n_other = np.array([values.shape[a] for a in others], dtype=np.float64)
    low = np.minimum(0.0, -(na - 1) * shear)
    high = n_other - 1 + np.maximum(0.0, -(na - 1) * shear)
    size = np.floor((high - low) * scale + TOLERANCE).astype(np.int64) + 1
    inter = np.zeros((int(size[0]), int(size[1]), 4))
    depth_step = sp[[axis] + others] * d[[axis] + others]
    depth0 = float((org - camera.position) @ d)
    _shear_composite_kernel(values, axis, order,
                            (np.ascontiguousarray(shear), low, 1.0 / scale),
                            _corrected(scene, float(sp[axis] / abs(d[axis]))),
                            (scene.lo, scene.vscale), early,
                            (depth0, np.ascontiguousarray(depth_step)), inter)
    # the warp: pixel (r, col) -> intermediate pixel, affine; fitted on three pixels
    h, w = camera.image_size
    half_h, half_w = camera._half_extent()
    rc = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    x = (2.0 * rc[:, 1] + (1.0 - w)) * half_w / w
    y = ((h - 1.0) - 2.0 * rc[:, 0]) * half_h / h
    points = camera.position + x[:, None] * camera.right + y[:, None] * camera.up
    q = (_base_plane(points, org, sp, e, axis, others) - low) * scale
    warp = np.empty((2, 3))
    warp[:, 0] = q[1] - q[0]
    warp[:, 1] = q[2] - q[0]
    warp[:, 2] = q[0]
    out = np.empty((h * w, 4))
    _warp_kernel(inter, warp, h, w, scene.background, out)
    return out.reshape(h, w, 4)
