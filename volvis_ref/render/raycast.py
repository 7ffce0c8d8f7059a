"""Direct volume rendering by ray casting (image order).

For every pixel a ray leaves the camera (:class:`~volvis_ref.render.Camera`),
enters the box spanned by the volume's grid points, and samples the volume
trilinearly at regular intervals until it leaves the box. The samples along
a ray become one pixel by a *compositing* rule:

===========================  ===================================================
``mode``                     pixel
===========================  ===================================================
``"composite"``              emission-absorption through the transfer function,
                             front to back (early termination, empty-space
                             skipping)
``"composite_back_to_front"``  the same integral with the over operator applied
                             from the back (the textbook order; no acceleration)
``"mip"``                    maximum intensity projection (angiography)
``"minip"``                  minimum intensity projection (airways)
``"average"``                mean of the samples: a synthetic X-ray
``"first_hit"``              the first crossing of ``level`` (an isosurface),
                             refined between samples and Phong-shaded
===========================  ===================================================

Compositing
-----------
A sample of straight colour ``c`` and opacity ``a`` lies *over* what is
behind it (``f`` front, ``b`` back):

    C = a_f c_f + (1 - a_f) a_b c_b,    A = a_f + (1 - a_f) a_b

(colours not premultiplied; the result ``C`` is premultiplied, i.e. already
weighted by its opacity). Back to front that is ``C <- a c + (1 - a) C``,
``A <- a + (1 - a) A``; front to back, equivalently, ``C <- C + (1 - A) a c``,
``A <- A + (1 - A) a``, which lets a ray stop once ``A`` is close to 1 (early
ray termination). Both orders give the same image up to rounding.

Opacity correction
------------------
A transfer function gives the opacity ``a`` of a ray segment of length
``reference_step``. A sample stands for a segment of length ``step`` and
gets ``a' = 1 - (1 - a) ** (step / reference_step)``, so the image does not
depend on the sampling distance (up to the sampling error itself). The
correction is applied to the entries of the lookup table; between entries
the corrected opacity is interpolated linearly.

References
----------
.. [1] M. Levoy, "Display of surfaces from volume data", IEEE Computer
   Graphics and Applications 8(3), 29-37, 1988. :doi:`10.1109/38.511`
.. [2] N. Max, "Optical models for direct volume rendering", IEEE TVCG 1(2),
   99-108, 1995. :doi:`10.1109/2945.468400`
.. [3] T. Porter and T. Duff, "Compositing digital images", SIGGRAPH Computer
   Graphics 18(3), 253-259, 1984. :doi:`10.1145/964965.808606`
.. [4] B. T. Phong, "Illumination for computer generated pictures", Comm.
   ACM 18(6), 311-317, 1975. :doi:`10.1145/360825.360839`
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from volvis_ref._geometry import resolve
from volvis_ref._validate import as_choice, as_rng, as_scalar, as_vector, describe, read_only
from volvis_ref.render import _raycast_kernels
from volvis_ref.render.camera import Camera

__all__ = ["raycast", "Shading", "MODES"]

#: The compositing modes of :func:`raycast`.
MODES = ("composite", "composite_back_to_front", "mip", "minip", "average", "first_hit")

_OUTPUTS = ("rgba", "scalar")

#: What ``projection_kernel`` computes for each projection mode.
_PROJECTIONS = {"mip": _raycast_kernels.PROJECT_MAX,
                "minip": _raycast_kernels.PROJECT_MIN,
                "average": _raycast_kernels.PROJECT_MEAN}

#: Entries of the lookup tables read from transfer functions.
LUT_SIZE = 1024
LUT_SIZE_2D = (256, 128)

#: Bisection steps that refine a first-hit crossing between two samples.
REFINE_STEPS = 12

#: Opacity, per reference length, of the brightest value under the default transfer function.
_DEFAULT_MAX_OPACITY = 0.95


@dataclass(frozen=True)
class Shading:
    """Phong lighting parameters of :func:`raycast`.

    A shaded sample of colour ``c`` becomes
    ``min(1, (ambient + diffuse * max(0, n.l)) * c + specular * max(0, r.v) ** shininess)``
    with ``n = -grad / |grad|`` flipped towards the viewer (two-sided
    lighting), ``l`` the unit vector towards the light, ``v`` towards the eye
    and ``r`` the reflection of ``l`` about ``n``. Samples with a zero
    gradient are left unshaded.

    Parameters
    ----------
    ambient, diffuse, specular : float
        Non-negative weights.
    shininess : float
        Phong exponent, positive.
    light_direction : (3,) tuple of float or None
        Direction *towards* the light, in the volume's axis order (it is
        normalised). ``None``: a headlight, the light sits at the eye
        (``l = v`` for every ray).
    """

    ambient: float = 0.2
    diffuse: float = 0.7
    specular: float = 0.3
    shininess: float = 20.0
    light_direction: tuple | None = None

    def _arrays(self):
        """``(shade, light)`` for the kernels (slots ``_raycast_kernels.SHADE_*``)."""
        slots = {"ambient": _raycast_kernels.SHADE_AMBIENT,
                 "diffuse": _raycast_kernels.SHADE_DIFFUSE,
                 "specular": _raycast_kernels.SHADE_SPECULAR}
        shade = np.zeros(_raycast_kernels.SHADE_SIZE)
        for name, slot in slots.items():
            shade[slot] = as_scalar(getattr(self, name), name=f"shading.{name}", nonnegative=True)
        shade[_raycast_kernels.SHADE_SHININESS] = as_scalar(self.shininess,
                                                            name="shading.shininess", positive=True)
        shade[_raycast_kernels.SHADE_HEADLIGHT] = 1.0 if self.light_direction is None else 0.0
        shade[_raycast_kernels.SHADE_ON] = 1.0
        if self.light_direction is None:
            light = np.zeros(3)
        else:
            light = as_vector(self.light_direction, 3, name="shading.light_direction")
            norm = np.linalg.norm(light)
            if not norm > 0.0:
                raise ValueError("shading.light_direction must be a non-zero vector, "
                                 f"got {light.tolist()}")
            light = light / norm
        return shade, light


_NO_SHADING = np.zeros(_raycast_kernels.SHADE_SIZE)


def _as_shading(shading, *, default: bool):
    if shading is None:
        return Shading()._arrays() if default else (_NO_SHADING, np.zeros(3))
    if isinstance(shading, dict):
        try:
            shading = Shading(**shading)
        except TypeError as exc:
            raise ValueError(
                f"shading has unknown keys {sorted(shading)}: allowed are ambient, diffuse, "
                f"specular, shininess, light_direction ({exc})") from None
    if not isinstance(shading, Shading):
        raise TypeError(f"shading must be None, a dict or a Shading, got {describe(shading)}")
    return shading._arrays()


def _as_samples(volume, spacing, origin, grid):
    """The volume and its geometry (:func:`volvis_ref._geometry.resolve`).

    Samples as a C-contiguous float32/float64 array; small integers (8 and 16
    bits, as CT and MRI scans store them) become float32. A Fortran-ordered
    array is read as its transposed view (``Samples.transposed``).
    """
    src = getattr(volume, "values", volume)
    kind = getattr(getattr(src, "dtype", None), "kind", "")
    small_int = kind in ("b", "i", "u") and src.dtype.itemsize <= 2
    return resolve(volume, ndim=3, name="volume", spacing=spacing, origin=origin, grid=grid,
                   dtype=np.float32 if small_int else None, fortran=True, func="raycast")


#: The slots of the camera's vectors in the packed camera, each three floats.
_CAM_VECTORS = {"position": _raycast_kernels.CAM_POSITION,
                "direction": _raycast_kernels.CAM_DIRECTION,
                "right": _raycast_kernels.CAM_RIGHT, "up": _raycast_kernels.CAM_UP}


def _camera_array(camera, *, reverse_axes: bool = False) -> np.ndarray:
    """The camera packed for the kernels, ``(CAM_SIZE,)`` float64 (slots ``CAM_*``).

    ``reverse_axes``: the vectors with their axes reversed, for a volume read
    as its transpose.
    """
    cam = np.empty(_raycast_kernels.CAM_SIZE)
    for name, slot in _CAM_VECTORS.items():
        vector = getattr(camera, name)
        cam[slot:slot + 3] = vector[::-1] if reverse_axes else vector
    half_h, half_w = camera._half_extent()
    cam[_raycast_kernels.CAM_HALF_HEIGHT] = half_h
    cam[_raycast_kernels.CAM_HALF_WIDTH] = half_w
    cam[_raycast_kernels.CAM_PERSPECTIVE] = float(camera.projection == "perspective")
    return cam


def _tile_stride(ntiles: int) -> int:
    """A stride coprime with ``ntiles`` near the golden section, to spread work items."""
    s = max(1, int(ntiles * 0.6180339887))
    while math.gcd(s, ntiles) != 1:
        s += 1
    return s


def _lut_tables(tf, mode, vmin, vmax, extent):
    """``(lut (nv, ng, 4), lo, hi, glo, ghi, reference_step, ndim)`` from a TF or the default."""
    if tf is None:
        n = 256
        ramp = np.linspace(0.0, 1.0, n)
        lut = np.empty((n, 1, 4))
        lut[:, 0, 0] = ramp
        lut[:, 0, 1] = ramp
        lut[:, 0, 2] = ramp
        if mode in ("mip", "minip", "average"):
            lut[:, 0, 3] = 1.0
        elif mode == "first_hit":
            lut[:, 0, :] = 1.0
        else:
            lut[:, 0, 3] = _DEFAULT_MAX_OPACITY * ramp
        return lut, vmin, vmax, 0.0, 1.0, extent, 1
    ndim = getattr(tf, "ndim", None)
    if not hasattr(tf, "to_lut") or ndim not in (1, 2):
        raise TypeError("transfer_function must be None or a transfer function (an object with "
                        f"ndim 1 or 2 and to_lut(), e.g. TransferFunction1D), got {describe(tf)}")
    if ndim == 2 and mode in ("mip", "minip", "average"):
        raise TypeError(f"transfer_function must be one-dimensional for mode {mode!r}, "
                        "got a 2D (value x gradient) transfer function")
    if ndim == 1:
        lut, lo, hi = tf.to_lut(LUT_SIZE)
        glo, ghi = 0.0, 1.0
        lut = np.asarray(lut, dtype=np.float64)
        if lut.ndim != 2 or lut.shape[1] != 4 or lut.shape[0] < 2:
            raise ValueError(f"transfer_function.to_lut() must return an (n, 4) table, "
                             f"got {describe(lut)}")
        lut = lut[:, None, :]
    else:
        lut, lo, hi, glo, ghi = tf.to_lut(n_value=LUT_SIZE_2D[0], n_gradient=LUT_SIZE_2D[1])
        lut = np.asarray(lut, dtype=np.float64)
        if lut.ndim != 3 or lut.shape[2] != 4 or min(lut.shape[:2]) < 2:
            raise ValueError(f"transfer_function.to_lut() must return an (nv, ng, 4) table, "
                             f"got {describe(lut)}")
    if not np.all(np.isfinite(lut)):
        raise ValueError("transfer_function's lookup table contains NaN or infinite values")
    lut = np.clip(lut, 0.0, 1.0)
    ref = as_scalar(getattr(tf, "reference_step", 1.0), name="transfer_function.reference_step",
                    positive=True)
    return (np.ascontiguousarray(lut), float(lo), float(hi), float(glo), float(ghi), ref, ndim)


def _scale(lo, hi, n):
    return (n - 1) / (hi - lo) if hi > lo else 0.0


def _skip_flags(bmin, bmax, alpha, lo, vscale):
    """Bricks whose value range maps to zero opacity everywhere: ``(m0, m1, m2)`` uint8."""
    nv = alpha.shape[0]
    visible = (alpha.max(axis=1) > 0.0).astype(np.int64)
    count = np.concatenate([[0], np.cumsum(visible)])
    with np.errstate(invalid="ignore"):
        a = np.clip(np.floor((bmin - lo) * vscale), 0, nv - 1)
        b = np.clip(np.ceil((bmax - lo) * vscale), 0, nv - 1)
    finite = np.isfinite(bmin)
    a = np.where(finite, a, 0).astype(np.int64)
    b = np.where(finite, b, 0).astype(np.int64)
    empty = (count[b + 1] - count[a]) == 0
    return np.ascontiguousarray(empty & finite | ~finite, dtype=np.uint8)


def _coarsen(blocks, fill, reduce):
    """Reduce 4 x 4 x 4 groups of bricks to super-bricks (padding with ``fill``)."""
    m = [-(-n // 4) * 4 for n in blocks.shape]
    padded = np.full(m, fill, dtype=blocks.dtype)
    padded[:blocks.shape[0], :blocks.shape[1], :blocks.shape[2]] = blocks
    grouped = padded.reshape(m[0] // 4, 4, m[1] // 4, 4, m[2] // 4, 4)
    return np.ascontiguousarray(reduce(grouped, axis=(1, 3, 5)))


#: Brick ranges of read-only arrays owned by the package (the half-size volume of a
#: ProgressiveRenderer), computed once: id -> (weak reference, ranges).
_FROZEN: dict = {}


def _freeze(values: np.ndarray) -> None:
    """Make ``values`` read-only and remember its brick ranges for every later call.

    Only for arrays the package owns and never hands out writeable: the cache
    is keyed by the array object, so a change to the data would go unseen.
    """
    import weakref

    read_only(values, in_place=True)
    key = id(values)
    _FROZEN[key] = (weakref.ref(values, lambda _ref: _FROZEN.pop(key, None)),
                    _raycast_kernels.brick_ranges(values))


def _brick_ranges(values: np.ndarray):
    entry = _FROZEN.get(id(values))
    if entry is not None and entry[0]() is values:
        return entry[1]
    return _raycast_kernels.brick_ranges(values)


def raycast(volume, camera, *, transfer_function=None, mode="composite", step=0.5, spacing=None,
            origin=None, level=None, shading=None, early_termination=0.99,
            empty_space_skipping=True, jitter=False, rng=None, background=(0.0, 0.0, 0.0, 0.0),
            output="rgba", grid=None) -> np.ndarray:
    """Render a volume by casting one ray per pixel.

    Parameters
    ----------
    volume : (n0, n1, n2) array_like of float, or Field
        Samples indexed ``[i, j, k]`` at the points ``origin + (i, j, k) *
        spacing``, at least 2 along each axis. float32 and float64 keep their
        precision, 8- and 16-bit integers become float32, other numbers
        float64. A :class:`~volvis_ref.Field` brings its own spacing and
        origin. NaN and infinity are rejected (``ValueError``): fill missing
        samples with a value the transfer function makes transparent.
    camera : Camera
        Viewpoint, projection and image size; rays start at the camera
        (perspective) or on its image plane (parallel), so what lies behind
        it is not drawn.
    transfer_function : TransferFunction1D or TransferFunction2D or None, keyword-only
        Any object with ``ndim`` (1 or 2), ``reference_step`` and ``to_lut``
        (see :mod:`volvis_ref.render.transfer`). ``None`` means a grey ramp
        over the volume's value range ``[min, max]``: colour ``(v - min) /
        (max - min)``; in the composite modes the opacity is
        ``0.95 * (v - min) / (max - min)`` per ``reference_step`` equal to
        the largest extent of the volume's box (so a ray through the whole
        box at the maximum value reaches opacity 0.95, whatever the
        resolution); in mip, minip and average the pixel is opaque wherever
        the ray meets the volume; in first_hit the surface is white.
        The projections (mip, minip, average) need a 1D transfer function:
        their single value per ray is looked up as is (no opacity
        correction), which is what VTK does.
    mode : str, keyword-only
        One of ``"composite"``, ``"composite_back_to_front"``, ``"mip"``,
        ``"minip"``, ``"average"``, ``"first_hit"`` (see the module docs).
    step : float, keyword-only
        Distance between samples along a ray, **in units of the smallest
        voxel spacing** ``min(spacing)`` (0.5 = two samples per voxel), positive.
    spacing : float or (3,) array_like of float, optional, keyword-only
        Default: the Field's, or 1.
    origin : float or (3,) array_like of float, optional, keyword-only
        Default: the Field's, or 0. With a Field, an explicit spacing or
        origin must agree with the field's (else ``ValueError`` naming both).
    grid : volvis_ref.grids.UniformGrid, optional, keyword-only
        Where the samples sit, instead of ``spacing``/``origin``.
    level : float, keyword-only
        The isovalue of ``first_hit`` (required there, ignored elsewhere):
        samples with ``value >= level`` are inside.
    shading : None or dict or Shading, keyword-only
        Phong lighting with the gradient (central differences) as normal. A
        dict holds :class:`Shading`'s fields. ``None``: no shading in the
        composite modes, default :class:`Shading` for ``first_hit``.
    early_termination : float, keyword-only
        Front-to-back compositing stops once the accumulated opacity reaches
        this, in ``(0, 1]`` (1: only a fully opaque ray stops). The colour of
        a pixel changes by at most ``1 - early_termination``.
    empty_space_skipping : bool, keyword-only
        Jump over 8^3-cell bricks (and 32^3-cell super-bricks) that cannot
        change the pixel, using the minimum and maximum of each brick's
        grid points (composite: zero opacity for every value of the brick's
        range; mip/minip: the brick's maximum/minimum is no better than what
        the ray has, and a ray stops once it has met the volume's
        maximum/minimum; first_hit: the brick's maximum is below ``level``).
        The samples that are taken stay where they were, so the image is
        the same.
    jitter : bool, keyword-only
        Shift each ray's first sample by a random fraction of ``step`` (from
        ``rng``), trading wood-grain artefacts for noise.
    rng : numpy.random.Generator or int or None, keyword-only
        Source of the jitter; a seed gives the same image every time.
    background : (4,) array_like of float, keyword-only
        Straight RGBA in ``[0, 1]`` under the volume.
    output : {"rgba", "scalar"}, keyword-only
        ``"scalar"`` returns, instead of the image, one number per pixel:
        the projected value (mip, minip, average), the ray parameter of the
        hit, i.e. the distance from the ray's origin (first_hit), or the
        accumulated opacity before the background (composite modes); NaN
        where the ray meets no sample or no surface.

    Returns
    -------
    (H, W, 4) float64, or (H, W) float64 for ``output="scalar"``
        Straight (not premultiplied) RGBA in ``[0, 1]``, row 0 at the top,
        ``image_size = (H, W)`` of the camera. Pixels whose accumulated
        opacity is 0 have colour 0.

    Examples
    --------
    >>> vol = np.zeros((16, 16, 16)); vol[4:12, 4:12, 4:12] = 1.0
    >>> cam = Camera((7.5, 7.5, -40.0), (7.5, 7.5, 7.5), (1.0, 0.0, 0.0),
    ...              projection="parallel", parallel_scale=8.0, image_size=(16, 16))
    >>> float(raycast(vol, cam, mode="mip", output="scalar")[8, 8])
    1.0
    """
    samples = _as_samples(volume, spacing, origin, grid)
    values, sp, org = samples.values, samples.spacing, samples.origin
    if not isinstance(camera, Camera):
        raise TypeError(f"camera must be a volvis_ref.render.Camera, got {describe(camera)}")
    mode = as_choice(mode, MODES, name="mode")
    output = as_choice(output, _OUTPUTS, name="output")
    step = as_scalar(step, name="step", positive=True)
    if mode == "first_hit":
        if level is None:
            raise ValueError("level must be given for mode 'first_hit'")
        level = as_scalar(level, name="level")
    early = as_scalar(early_termination, name="early_termination", positive=True, high=1.0)
    for flag, name in ((empty_space_skipping, "empty_space_skipping"), (jitter, "jitter")):
        if not isinstance(flag, (bool, np.bool_)):
            raise TypeError(f"{name} must be True or False, got {describe(flag)}")
    bg = as_vector(background, 4, name="background")
    if np.any(bg < 0.0) or np.any(bg > 1.0):
        raise ValueError(f"background must hold RGBA values in [0, 1], got {bg.tolist()}")
    shade, light = _as_shading(shading, default=(mode == "first_hit"))
    # a Fortran-ordered volume is read as its transpose: every world-space vector
    # the kernels see (eye, view, right, up, light) gets its axes reversed too
    cam = _camera_array(camera, reverse_axes=samples.transposed)
    if samples.transposed:
        light = light[::-1].copy()

    bmin, bmax, nbad = _brick_ranges(values)
    if nbad:
        bad = np.argwhere(~np.isfinite(values))[0]
        raise ValueError(f"volume contains NaN or infinite values (first at index "
                         f"{tuple(int(i) for i in bad)}); replace them by a value the transfer "
                         "function makes transparent")
    vmin = float(bmin.min())
    vmax = float(bmax.max())
    extent = float(np.max((np.array(values.shape) - 1) * sp))
    lut, lo, hi, glo, ghi, ref, tf_ndim = _lut_tables(transfer_function, mode, vmin, vmax, extent)
    vscale = _scale(lo, hi, lut.shape[0])
    gscale = _scale(glo, ghi, lut.shape[1])
    dstep = step * float(sp.min())

    h, w = camera.image_size
    npix = h * w
    if jitter:
        offsets = as_rng(rng, name="rng").random(npix)
    else:
        offsets = np.zeros(npix)
    tile = _raycast_kernels.TILE
    tiles = ((h + tile - 1) // tile) * ((w + tile - 1) // tile)
    stride = _tile_stride(tiles)
    out = np.empty((npix, 4))
    scalar = np.empty(npix)
    empty_grad = np.empty(0, dtype=values.dtype)
    vol = _raycast_kernels.Volume(values, org, sp)
    view = _raycast_kernels.View(cam, offsets, dstep, h, w, stride)
    image = _raycast_kernels.Image(bg, out, scalar)
    lighting = _raycast_kernels.Lighting(shade, light)
    skipping = bool(empty_space_skipping)

    if mode in ("composite", "composite_back_to_front"):
        alpha = lut[..., 3]
        lut = lut.copy()
        lut[..., 3] = 1.0 - np.power(1.0 - alpha, dstep / ref)
        use_grad = tf_ndim == 2 or shade[_raycast_kernels.SHADE_ON] != 0.0
        grad = _raycast_kernels.gradient_table(values, sp) if use_grad else empty_grad
        bricks = _skip_flags(bmin, bmax, lut[..., 3], lo, vscale)
        skip = _raycast_kernels.Skip(skipping, bricks, _coarsen(bricks, 1, np.min))
        if mode == "composite" and not use_grad and lut.shape[1] == 1:
            # entry c: RGBA, then the step to entry c + 1 (``_raycast_kernels.RAMP_*``)
            table = lut[:, 0, :]
            ramp = np.concatenate([table[:-1], np.diff(table, axis=0)], axis=1).ravel()
            _raycast_kernels.composite_1d_kernel(vol, view, ramp, lo, vscale, early, skip, image)
        else:
            table = _raycast_kernels.Table(lut, lo, vscale, glo, gscale)
            _raycast_kernels.composite_kernel(vol, grad, view, table, lighting, int(use_grad),
                                              early, skip, mode == "composite_back_to_front",
                                              image)
    else:
        ranges = _raycast_kernels.Ranges(skipping, bmin, bmax, _coarsen(bmin, np.inf, np.min),
                                         _coarsen(bmax, -np.inf, np.max), vmin, vmax)
        if mode == "first_hit":
            grad = _raycast_kernels.gradient_table(values, sp)
            table = _raycast_kernels.Table(lut, lo, vscale, glo, gscale)
            _raycast_kernels.first_hit_kernel(vol, grad, view, level, REFINE_STEPS, ranges, table,
                                              lighting, image)
        else:
            _raycast_kernels.projection_kernel(vol, view, _PROJECTIONS[mode], ranges, scalar)
            if output == "rgba":
                _color_projection(scalar, lut, lo, vscale, bg, out)
    if output == "scalar":
        return scalar.reshape(h, w)
    return out.reshape(h, w, 4)


def _color_projection(scalar, lut, lo, vscale, bg, out):
    """RGBA of projected values through a 1D table, laid over the background (NumPy)."""
    table = lut[:, 0, :]
    nv = table.shape[0]
    hit = np.isfinite(scalar)
    x = np.clip((np.where(hit, scalar, lo) - lo) * vscale, 0.0, nv - 1.0)
    m = np.minimum(x.astype(np.int64), nv - 2)
    f = (x - m)[:, None]
    rgba = (1.0 - f) * table[m] + f * table[m + 1]
    a = np.where(hit, rgba[:, 3], 0.0)
    ba = bg[3] * (1.0 - a)
    fa = a + ba
    premult = a[:, None] * rgba[:, :3] + ba[:, None] * bg[:3]
    with np.errstate(invalid="ignore", divide="ignore"):
        out[:, :3] = np.where(fa[:, None] > 0.0, premult / np.where(fa > 0.0, fa, 1.0)[:, None],
                              0.0)
    out[:, 3] = fa
