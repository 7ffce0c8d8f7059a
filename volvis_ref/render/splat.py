"""Footprint splatting (Westover): every voxel throws its footprint onto the image.

Object order, voxel by voxel [1]_ [2]_. The volume is reconstructed as a sum
of kernels, one per voxel, ``f(x) = sum_v f_v h(u(x) - n_v)`` (``u`` the
index coordinates, ``n_v`` the voxel's index). Integrated along a ray, a
kernel becomes a 2D *footprint*: how much of the voxel the ray passes
through, a function of the ray's distance from the voxel only. The same
footprint, scaled and placed at the voxel's projection, serves every voxel,
so it is tabulated once (the *footprint table*) and looked up.

Kernel
------
A truncated Gaussian in index space, continuous at its edge:
``h(u) = (exp(-|u|^2 / (2 s^2)) - exp(-R^2 / (2 s^2))) / N`` for ``|u| < R``
and 0 beyond, with ``R = radius`` (in voxels), ``s = R / 3`` and ``N`` its
integral over space, so the kernels of a lattice sum to 1 on average (within
0.8 % everywhere for the default ``R = 2``): a constant volume splats to a
constant. Its line integral at squared distance ``q`` from the centre is

    F(q) = (exp(-q / (2 s^2)) sqrt(2 pi) s erf(sqrt((R^2 - q) / 2) / s)
            - 2 exp(-R^2 / (2 s^2)) sqrt(R^2 - q)) / N,

tabulated at ``footprint_size`` values of ``q`` in ``[0, R^2]`` and read
with linear interpolation.

Classification and compositing
------------------------------
Each voxel is classified through the transfer function (pre-classification,
as in the paper): colour ``c_v``, opacity ``a_v`` per ``reference_step``,
i.e. the extinction ``sigma_v = -ln(1 - a_v) / reference_step`` per unit
length. A ray whose index-space direction is ``e = d / spacing`` and which
passes at squared (index-space) distance ``q`` from the voxel picks up the
optical depth ``sigma_v F(q) / |e|`` (``F`` is per index-space length), so
the voxel covers that pixel with opacity ``1 - exp(-sigma_v F(q) / |e|)``.
The screen offset to ``q`` is a quadratic form (an ellipse on screen for an
anisotropic grid or an oblique view), computed per voxel.

Voxels are composited **back to front in voxel order**, each splat laid
over the image with the over operator. With parallel projection the order
is the paper's traversal: slice by slice along the principal axis (the one
with the largest ``|d[a]| / spacing[a]``), starting with the farthest
slice, and within a slice rows and columns from their far ends; for the
voxel cells this is a visibility order, and it reads the volume in memory
order. With perspective projection the voxels are sorted by depth along
the view. (Westover's sheet buffers, which composite whole slabs of voxels
into a sheet first, are not implemented.) Voxels that the transfer function makes
transparent are skipped (``skip_transparent``), which changes nothing but
the time.

References
----------
.. [1] L. Westover, "Footprint evaluation for volume rendering", SIGGRAPH
   '90, Computer Graphics 24(4), 367-376. :doi:`10.1145/97880.97919`
.. [2] L. Westover, "Interactive volume rendering", Proc. Chapel Hill
   Workshop on Volume Visualization, 9-16, 1989. :doi:`10.1145/329129.329138`
.. [3] T. Porter and T. Duff, "Compositing digital images", SIGGRAPH '84,
   253-259. :doi:`10.1145/800031.808606`
"""

from __future__ import annotations

import math

import numba
import numpy as np

from volvis_ref._jit import parallel_kernel, prange
from volvis_ref._validate import as_int, as_scalar, describe
from volvis_ref.render import _raycast_kernels
from volvis_ref.render.texture_slices import _finish, _prepare, _with_common_doc

__all__ = ["splat", "footprint_table"]

#: The Gaussian's standard deviation is ``radius / SIGMAS`` (voxels).
SIGMAS = 3.0

#: Opacities are clipped to ``1 - OPAQUE`` before the logarithm (finite extinction).
OPAQUE = 1e-12


def _kernel_integral(radius: float, s: float) -> float:
    """``N``: the integral over space of the unnormalised truncated kernel."""
    edge = math.exp(-radius * radius / (2.0 * s * s))
    gauss = (2.0 * math.pi) ** 1.5 * s ** 3 * (
        math.erf(radius / (math.sqrt(2.0) * s))
        - math.sqrt(2.0 / math.pi) * (radius / s) * edge)
    return gauss - edge * 4.0 / 3.0 * math.pi * radius ** 3


def footprint_table(radius: float = 2.0, size: int = 1024) -> np.ndarray:
    """The footprint of the splatting kernel at ``size`` squared distances in ``[0, radius^2]``.

    Parameters
    ----------
    radius : float
        Kernel radius in voxels (index units), positive.
    size : int
        Number of entries, ``>= 2``.

    Returns
    -------
    (size,) float64
        ``F(q_m)`` for ``q_m = m * radius^2 / (size - 1)``: the integral of
        the kernel along a line at squared distance ``q_m`` from its centre
        (see the module docs); the last entry is 0.
    """
    radius = as_scalar(radius, name="radius", positive=True)
    size = as_int(size, name="size", low=2)
    s = radius / SIGMAS
    r2 = radius * radius
    q = np.linspace(0.0, r2, size)
    half = np.sqrt(np.maximum(r2 - q, 0.0))
    erf = np.array([math.erf(x) for x in half / (math.sqrt(2.0) * s)])
    f = (np.exp(-q / (2.0 * s * s)) * math.sqrt(2.0 * math.pi) * s * erf
         - 2.0 * math.exp(-r2 / (2.0 * s * s)) * half)
    f[-1] = 0.0
    return np.maximum(f, 0.0) / _kernel_integral(radius, s)


@parallel_kernel
def _visible_depths(values, lut, lo, vscale, cam, origin, spacing, skip, depth, keep):
    """Depth of every voxel along the view and whether it is splatted.

    ``depth (n,)`` and ``keep (n,) uint8`` over the flat voxel index, written
    in full. A voxel is kept if its centre is in front of the camera (depth
    >= 0, and > 0 for perspective) and, when ``skip`` is set, its classified
    opacity is positive.
    """
    n0, n1, n2 = values.shape
    flat = values.ravel()
    perspective = cam[_raycast_kernels.CAM_PERSPECTIVE] != 0.0
    eye0, eye1, eye2 = _raycast_kernels.camera_vector(cam, _raycast_kernels.CAM_POSITION)
    view0, view1, view2 = _raycast_kernels.camera_vector(cam, _raycast_kernels.CAM_DIRECTION)
    for f in prange(flat.shape[0]):
        i = f // (n1 * n2)
        j = (f // n2) % n1
        k = f % n2
        z = ((origin[0] + i * spacing[0] - eye0) * view0
             + (origin[1] + j * spacing[1] - eye1) * view1
             + (origin[2] + k * spacing[2] - eye2) * view2)
        depth[f] = z
        ok = z > 0.0 if perspective else z >= 0.0
        if ok and skip:
            _, _, _, a = _raycast_kernels.lut_lookup(lut, flat[f], lo, vscale, 0.0, 0.0, 0.0)
            ok = a > 0.0
        keep[f] = 1 if ok else 0


@parallel_kernel
def _splat_kernel(values, order, lut, classify, cam, image, grid, footprint, nbands, color,
                  alpha):
    """Lay the footprints of the voxels ``order`` (farthest first) over the image.

    Parameters
    ----------
    values : (n0, n1, n2) float32 or float64
    order : (m,) int64
        Flat voxel indices, back to front.
    lut : (n, 1, 4) float64
        Straight RGBA, opacity per ``reference_step``.
    classify : (float, float, float)
        ``(lo, vscale, reference_step)``: value of LUT entry 0, entries per
        unit value, the TF's reference length.
    cam : (CAM_SIZE,) float64
        Packed camera (slots ``_raycast_kernels.CAM_*``).
    image : (int, int)
        ``(h, w)``.
    grid : (2, 3) float64
        ``origin`` and ``spacing`` of the samples.
    footprint : ((t,) float64, float)
        ``(table, radius)``: the footprint ``F`` at ``t`` squared distances
        evenly spread over ``[0, radius^2]``.
    nbands : int
        Work items: band ``b`` owns the image rows ``r`` with ``r % nbands
        == b`` and goes through all voxels, in order, for its rows only.
    color : (H*W, 3) float64, alpha : (H*W,) float64
        Premultiplied colour and opacity, updated in place (start at 0).

    Per voxel: classify, project the centre to ``(row, col)``, build the
    quadratic form ``q = g_rr dr^2 + 2 g_rc dr dc + g_cc dc^2`` that maps a
    pixel offset to the squared index-space distance of that pixel's ray
    from the voxel, and for each pixel of its bounding box with ``q <
    radius^2``: ``a = 1 - exp(-sigma F(q) / |e|)``, ``C = a c + (1 - a) C``,
    ``A = a + (1 - a) A``.
    """
    n0, n1, n2 = values.shape
    flat = values.ravel()
    perspective = cam[_raycast_kernels.CAM_PERSPECTIVE] != 0.0
    eye0, eye1, eye2 = _raycast_kernels.camera_vector(cam, _raycast_kernels.CAM_POSITION)
    view0, view1, view2 = _raycast_kernels.camera_vector(cam, _raycast_kernels.CAM_DIRECTION)
    right0, right1, right2 = _raycast_kernels.camera_vector(cam, _raycast_kernels.CAM_RIGHT)
    up0, up1, up2 = _raycast_kernels.camera_vector(cam, _raycast_kernels.CAM_UP)
    lo, vscale, reference_step = classify
    h, w = image
    origin = grid[0]
    spacing = grid[1]
    table, radius = footprint
    half_h = cam[_raycast_kernels.CAM_HALF_HEIGHT]
    half_w = cam[_raycast_kernels.CAM_HALF_WIDTH]
    r2 = radius * radius
    nt = table.shape[0]
    tscale = (nt - 1) / r2
    for band in prange(nbands):
        for m in range(order.shape[0]):
            f = order[m]
            cr, cg, cb, a = _raycast_kernels.lut_lookup(lut, flat[f], lo, vscale, 0.0, 0.0, 0.0)
            if not a > 0.0:
                continue
            sigma = -np.log(max(1.0 - a, OPAQUE)) / reference_step
            i = f // (n1 * n2)
            j = (f // n2) % n1
            k = f % n2
            x0 = origin[0] + i * spacing[0] - eye0
            x1 = origin[1] + j * spacing[1] - eye1
            x2 = origin[2] + k * spacing[2] - eye2
            z = x0 * view0 + x1 * view1 + x2 * view2
            sx = x0 * right0 + x1 * right1 + x2 * right2
            sy = x0 * up0 + x1 * up1 + x2 * up2
            if perspective:
                norm = np.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
                d0 = x0 / norm
                d1 = x1 / norm
                d2 = x2 / norm
                sx /= z
                sy /= z
                world = z
            else:
                d0 = view0
                d1 = view1
                d2 = view2
                world = 1.0
            row = (1.0 - sy / half_h) * (h / 2.0) - 0.5
            col = (sx / half_w + 1.0) * (w / 2.0) - 0.5
            # index-space direction of the ray, and index-space steps of one pixel
            e0 = d0 / spacing[0]
            e1 = d1 / spacing[1]
            e2 = d2 / spacing[2]
            elen = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
            e0 /= elen
            e1 /= elen
            e2 /= elen
            down = -2.0 * half_h / h * world
            across = 2.0 * half_w / w * world
            r0 = down * up0 / spacing[0]
            r1 = down * up1 / spacing[1]
            r2_ = down * up2 / spacing[2]
            c0 = across * right0 / spacing[0]
            c1 = across * right1 / spacing[1]
            c2 = across * right2 / spacing[2]
            re = r0 * e0 + r1 * e1 + r2_ * e2
            ce = c0 * e0 + c1 * e1 + c2 * e2
            g_rr = r0 * r0 + r1 * r1 + r2_ * r2_ - re * re
            g_cc = c0 * c0 + c1 * c1 + c2 * c2 - ce * ce
            g_rc = r0 * c0 + r1 * c1 + r2_ * c2 - re * ce
            det = g_rr * g_cc - g_rc * g_rc
            if not det > 0.0:
                continue
            ext_r = radius * np.sqrt(g_cc / det)
            ext_c = radius * np.sqrt(g_rr / det)
            rlo = max(int(np.ceil(row - ext_r)), 0)
            rhi = min(int(np.floor(row + ext_r)), h - 1)
            clo = max(int(np.ceil(col - ext_c)), 0)
            chi = min(int(np.floor(col + ext_c)), w - 1)
            if rlo > rhi or clo > chi:
                continue
            first = rlo + (band - rlo) % nbands
            depth_scale = sigma / elen
            for r in range(first, rhi + 1, nbands):
                dr = r - row
                for c in range(clo, chi + 1):
                    dc = c - col
                    q = g_rr * dr * dr + 2.0 * g_rc * dr * dc + g_cc * dc * dc
                    if not q < r2:
                        continue
                    t = q * tscale
                    e = min(int(t), nt - 2)
                    u = t - e
                    fp = (1.0 - u) * table[e] + u * table[e + 1]
                    ap = 1.0 - np.exp(-depth_scale * fp)
                    p = r * w + c
                    color[p, 0] = ap * cr + (1.0 - ap) * color[p, 0]
                    color[p, 1] = ap * cg + (1.0 - ap) * color[p, 1]
                    color[p, 2] = ap * cb + (1.0 - ap) * color[p, 2]
                    alpha[p] = ap + (1.0 - ap) * alpha[p]


def _back_to_front(shape, spacing, camera, depth, keep) -> np.ndarray:
    """Flat indices of the kept voxels, farthest first (see the module docs)."""
    if camera.projection == "perspective":
        visible = np.flatnonzero(keep)
        return visible[np.argsort(-depth[visible], kind="stable")]
    e = np.asarray(camera.direction) / spacing
    axis = int(np.argmax(np.abs(e)))
    index = np.arange(int(np.prod(shape)), dtype=np.int64).reshape(shape)
    for a in range(3):
        if e[a] > 0.0:                 # depth grows with the index: start at the far end
            index = np.flip(index, a)
    order = index.transpose([axis] + [a for a in range(3) if a != axis]).ravel()
    return order[keep.view(bool)[order]]


@_with_common_doc
def splat(volume, camera, *, transfer_function=None, spacing=None, origin=None, grid=None,
          background=(0.0, 0.0, 0.0, 0.0), radius=2.0, footprint_size=1024,
          skip_transparent=True) -> np.ndarray:
    """Render a volume by footprint splatting, voxels composited back to front.

    Parameters
    ----------
    %(volume)s
    camera : Camera
        Parallel or perspective. Voxels whose centre is behind the camera
        (depth < 0; <= 0 for perspective) are not drawn. For perspective
        each footprint is the parallel one of the ray through the voxel's
        centre, scaled by the voxel's depth (Westover's approximation).
    %(transfer_function)s
    %(geometry)s
    radius : float, keyword-only
        Kernel radius in voxels, at least 1 (the Gaussian's standard
        deviation is ``radius / 3``).
    footprint_size : int, keyword-only
        Entries of the footprint table (:func:`footprint_table`), ``>= 2``.
    skip_transparent : bool, keyword-only
        Do not splat voxels of classified opacity 0 (the image is the same).

    %(returns)s

    Notes
    -----
    See the module docs. Differences from a ray caster are those of the
    model: voxels are classified before reconstruction, the Gaussian blurs
    by about ``radius / 3`` voxels, and each voxel stands for a whole cell
    of material, so the box is in effect half a voxel larger on every side
    (a constant volume of ``n`` voxels along a ray has optical thickness
    ``n * spacing``, not ``(n - 1) * spacing``).

    Test figures (``tests/render/test_splat.py``: 64^3 Gaussian blob, 64 x
    64 image, radius 2): compared with ``raycast(..., mode="composite")``,
    premultiplied RGB differs by 0.0009 on average for a parallel view
    along a grid axis, 0.0011 for an oblique parallel view and 0.0009 for
    an oblique perspective view; the test requires < 0.03 (and < 0.003).

    Raises
    ------
    TypeError, ValueError
        A wrong type or value of any argument (the message names it).

    References
    ----------
    .. [1] L. Westover, "Footprint evaluation for volume rendering",
       SIGGRAPH '90, Computer Graphics 24(4), 367-376. :doi:`10.1145/97880.97919`
    """
    scene = _prepare(volume, camera, transfer_function, spacing, origin, grid, background,
                     "splat")
    radius = as_scalar(radius, name="radius", low=1.0)
    size = as_int(footprint_size, name="footprint_size", low=2)
    if not isinstance(skip_transparent, (bool, np.bool_)):
        raise TypeError(f"skip_transparent must be True or False, got {describe(skip_transparent)}")
    table = footprint_table(radius, size)
    values = scene.values
    depth = np.empty(values.size)
    keep = np.empty(values.size, dtype=np.uint8)
    _visible_depths(values, scene.lut, scene.lo, scene.vscale, scene.cam, scene.origin,
                    scene.spacing, bool(skip_transparent), depth, keep)
    order = _back_to_front(values.shape, scene.spacing, camera, depth, keep)
    h, w = camera.image_size
    color = np.zeros((h * w, 3))
    alpha = np.zeros(h * w)
    nbands = max(1, min(h, numba.get_num_threads()))
    _splat_kernel(values, np.ascontiguousarray(order, dtype=np.int64), scene.lut,
                  (scene.lo, scene.vscale, scene.reference_step), scene.cam, (h, w),
                  np.stack([scene.origin, scene.spacing]), (table, radius), nbands, color, alpha)
    return _finish(color, alpha, scene, h, w)
