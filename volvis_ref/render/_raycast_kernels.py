"""Numba kernels of the ray caster (private; :func:`volvis_ref.render.raycast` is the API).

Conventions shared by every kernel
----------------------------------
* The volume is passed flat (``values.ravel()``, C order) with its shape
  ``(n0, n1, n2)``; sample ``(i, j, k)`` is at flat offset
  ``i * n1 * n2 + j * n2 + k`` and at the physical point
  ``vorigin + (i, j, k) * spacing``.
* Ray ``p`` (pixel row ``p // w``, column ``p % w``) is ``o + t * d`` with
  the origin ``o`` and unit direction ``d`` of :func:`pixel_ray` (``t`` in
  physical units). Its samples are at ``t = t0 + m * step`` for
  ``m = 0 .. nsamples - 1``, where ``t0`` is where the ray enters the box of
  grid points (clamped to ``t >= 0``, plus ``offsets[p] * step`` of jitter)
  and the last sample is the last one not past the exit.
* Sample ``m`` of a ray is at the index coordinates ``u0 + m * du`` with
  ``u0 = (o + t0 * d - vorigin) / spacing`` and
  ``du = d * step / spacing`` (physical position
  ``o + (t0 + m * step) * d`` up to rounding). It is
  trilinear in the cell model with the formula of
  :func:`volvis_ref.interpolate.trilinear`: ``u`` clamped to ``[0, n - 1]``,
  cell ``min(floor(u), n - 2)``, four lerps along axis 2, two along axis 1,
  one along axis 0.
* Transfer function tables are ``lut (nv, ng, 4)`` RGBA over value x gradient
  magnitude (``ng == 1`` for a 1D table), sampled bilinearly between entries
  with the coordinates clamped to the table (``vscale = (nv - 1) / (hi -
  lo)``). Opacities in the table are already corrected for the step.
* Colours are composited premultiplied (associated): a sample of straight
  colour ``c`` and opacity ``a`` contributes ``a * c``. The pixel is finally
  laid over the (straight) ``background`` and written as straight RGBA.
* Pixels are processed in 8 x 8 tiles, tiles visited in the order
  ``tile = (q * tile_stride) % ntiles`` (``tile_stride`` coprime with
  ``ntiles``) so that the threads' shares of the image are spread over it;
  every pixel writes only its own row of ``out`` and ``scalar``. Compositing
  and projections take each ray of a tile in turn, in runs of up to ``RUN``
  samples that are first all interpolated, then classified and combined
  (:func:`sample_run`): the interpolations of a run do not depend on each
  other, so the processor overlaps them. First hit lets the rays of a tile
  advance together, ``CHUNK`` samples per ray per round.
* Bricks for empty-space skipping cover 8 cells per axis: brick ``(a, b, c)``
  holds cells ``8a .. 8a + 7`` (grid points ``8a .. 8a + 8``) along axis 0,
  and so on; a sample belongs to the brick of its cell. Super-bricks group
  4 x 4 x 4 bricks (32 cells per axis) for a coarser first test. A skip
  jumps to the first sample of the ray's lattice past the (super-)brick, so
  the samples that are taken do not move.
* The parallel kernels take their inputs grouped in the named tuples below
  (:class:`Volume`, :class:`View`, :class:`Table`, :class:`Lighting`,
  :class:`Image`, :class:`Skip`, :class:`Ranges`) and unpack them once, at
  the top; the packed arrays ``cam``, ``shade`` and the 1D ``ramp`` are read
  through the slot constants ``CAM_*``, ``SHADE_*`` and ``RAMP_*``.
* Each parallel kernel allocates its per-tile buffers itself and writes its
  brick tests out, on purpose: an inline helper that allocates and returns the
  buffers, and a shared brick-test helper, both measured slower in the
  compositing loops (the code LLVM makes of them changes).
* The hot loops keep their own flat-index trilinear blend
  (:func:`trilinear_at`, :func:`sample_run`) rather than
  :func:`volvis_ref._stencil.trilinear`: they blend ``(1 - t) a + t b`` (the
  formula of :func:`volvis_ref.interpolate.trilinear`, which the tests compare
  with bit for bit) where the stencil blends ``a + t (b - a)``, and address the
  volume by unsigned flat offsets.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from volvis_ref._jit import inline_kernel, kernel, parallel_kernel, prange
from volvis_ref.render import camera

#: log2 of the brick edge in cells.
BRICK_SHIFT = 3
BRICK = 1 << BRICK_SHIFT
#: log2 of the edge, in cells, of a super-brick (4 x 4 x 4 bricks), the coarse level of skipping.
SUPER_SHIFT = BRICK_SHIFT + 2
TILE = 8

#: Samples each ray of a tile takes before the next ray of the tile has its turn (first hit).
CHUNK = 8

#: Most samples a ray interpolates in one run before classifying them (see :func:`sample_run`).
RUN = 32

#: Stride, in samples, of the first pass of MIP and MinIP that bounds the result.
COARSE = 8

#: Slack, in samples, on the last sample of a ray, so that a sample that
#: lands on the exit face up to rounding is kept.
_SLACK = 1e-9

# Slots of the packed camera ``cam (CAM_SIZE,)`` (``raycast._camera_array``): three
# floats each for the position, the view direction, right and up, then one each.
CAM_POSITION = 0
CAM_DIRECTION = 3
CAM_RIGHT = 6
CAM_UP = 9
#: Half height and half width of the image plane (at unit distance for perspective).
CAM_HALF_HEIGHT = 12
CAM_HALF_WIDTH = 13
#: 1.0 for perspective, 0.0 for parallel projection.
CAM_PERSPECTIVE = 14
CAM_SIZE = 15

# Slots of the packed shading ``shade (SHADE_SIZE,)`` (``raycast.Shading``), see :func:`phong`.
SHADE_AMBIENT = 0
SHADE_DIFFUSE = 1
SHADE_SPECULAR = 2
SHADE_SHININESS = 3
#: Non-zero: the light sits at the eye (``light`` is not read).
SHADE_HEADLIGHT = 4
#: Non-zero: every sample is shaded.
SHADE_ON = 5
SHADE_SIZE = 6

# Layout of the 1D table of :func:`composite_1d_kernel`: entry ``c`` is the
# ``RAMP_ENTRY`` floats from ``c * RAMP_ENTRY``: straight RGBA at the table's
# entry ``c``, then the differences to entry ``c + 1``.
RAMP_R = 0
RAMP_G = 1
RAMP_B = 2
RAMP_A = 3
RAMP_DR = 4
RAMP_DG = 5
RAMP_DB = 6
RAMP_DA = 7
RAMP_ENTRY = 8

# What :func:`projection_kernel` makes of the samples of a ray.
PROJECT_MAX = 0
PROJECT_MIN = 1
PROJECT_MEAN = 2


class Volume(NamedTuple):
    """The samples and where they sit."""

    values: np.ndarray   # (n0, n1, n2) float32 or float64, C-contiguous
    origin: np.ndarray   # (3,) float64, the point of sample (0, 0, 0)
    spacing: np.ndarray  # (3,) float64


class View(NamedTuple):
    """The rays: camera, image, sampling distance, order of the tiles."""

    cam: np.ndarray      # (CAM_SIZE,) float64, slots CAM_*
    offsets: np.ndarray  # (h * w,) float64, jitter of each ray's first sample, in steps
    step: float          # distance between samples, physical units
    height: int
    width: int
    tile_stride: int     # coprime with the number of tiles (see the module docs)


class Table(NamedTuple):
    """The lookup table of the transfer function and its value and gradient axes."""

    lut: np.ndarray      # (nv, ng, 4) float64 straight RGBA, opacity corrected for the step
    vlo: float           # value of entry 0
    vscale: float        # entries per unit of value
    glo: float           # gradient magnitude of entry 0
    gscale: float        # entries per unit of gradient magnitude


class Lighting(NamedTuple):
    """Phong shading (:func:`phong`)."""

    shade: np.ndarray    # (SHADE_SIZE,) float64, slots SHADE_*
    light: np.ndarray    # (3,) float64, unit vector towards the light


class Image(NamedTuple):
    """The background and the outputs, one row per pixel."""

    background: np.ndarray  # (4,) float64 straight RGBA
    out: np.ndarray         # (h * w, 4) float64, written
    scalar: np.ndarray      # (h * w,) float64, written


class Skip(NamedTuple):
    """Empty-space skipping of compositing: the bricks whose samples are all transparent."""

    enabled: bool
    bricks: np.ndarray   # (m0, m1, m2) uint8, 1 where a brick is transparent
    supers: np.ndarray   # the same per super-brick


class Ranges(NamedTuple):
    """Value ranges of the bricks and of the volume (projections, first hit)."""

    enabled: bool        # skip bricks
    bmin: np.ndarray     # (m0, m1, m2) float64, minimum of each brick's grid points
    bmax: np.ndarray     # (m0, m1, m2) float64, maximum
    bmin2: np.ndarray    # the same per super-brick
    bmax2: np.ndarray
    vmin: float          # of the whole volume
    vmax: float


@kernel
def _lerp(a, b, t):
    return (1.0 - t) * a + t * b


@kernel
def ray_span(o0, o1, o2, d0, d1, d2, lo, hi, step, offset):
    """First sample ``t0`` and number of samples of a ray in the box ``[lo, hi]``.

    Slab method (see :func:`volvis_ref.render.camera.intersect_box`); a
    missed box, or one entirely behind the ray origin, gives 0 samples.
    """
    t_in = -np.inf
    t_out = np.inf
    for a in range(3):
        if a == 0:
            o = o0
            d = d0
        elif a == 1:
            o = o1
            d = d1
        else:
            o = o2
            d = d2
        inside, t_in, t_out = camera.slab(o, d, lo[a], hi[a], t_in, t_out)
        if not inside:
            return 0.0, 0
    if not t_in <= t_out:
        return 0.0, 0
    t0 = max(t_in, 0.0) + offset * step
    if t0 > t_out:
        return t0, 0
    return t0, int(np.floor((t_out - t0) / step + _SLACK)) + 1


@kernel
def trilinear_at(flat, b, s0, s1, t, s, r):
    """Trilinear value in the cell with lowest corner at flat offset ``b``.

    Offsets are made unsigned so that the loads need no negative-index
    wrap-around. Kept beside :func:`volvis_ref._stencil.trilinear` for its
    blend order and flat offsets (see the module docs).
    """
    ub = np.uint64(b)
    u1 = np.uint64(s1)
    u0 = np.uint64(s0)
    one = np.uint64(1)
    c00 = _lerp(flat[ub], flat[ub + one], r)
    c01 = _lerp(flat[ub + u1], flat[ub + u1 + one], r)
    c10 = _lerp(flat[ub + u0], flat[ub + u0 + one], r)
    c11 = _lerp(flat[ub + u0 + u1], flat[ub + u0 + u1 + one], r)
    return _lerp(_lerp(c00, c01, s), _lerp(c10, c11, s), t)


@kernel
def gradient_at(grad, b, s0, s1, t, s, r):
    """Trilinear gradient (three components) from the interleaved gradient table ``grad``."""
    g0 = 0.0
    g1 = 0.0
    g2 = 0.0
    for a in range(3):
        c00 = _lerp(grad[3 * b + a], grad[3 * (b + 1) + a], r)
        c01 = _lerp(grad[3 * (b + s1) + a], grad[3 * (b + s1 + 1) + a], r)
        c10 = _lerp(grad[3 * (b + s0) + a], grad[3 * (b + s0 + 1) + a], r)
        c11 = _lerp(grad[3 * (b + s0 + s1) + a], grad[3 * (b + s0 + s1 + 1) + a], r)
        g = _lerp(_lerp(c00, c01, s), _lerp(c10, c11, s), t)
        if a == 0:
            g0 = g
        elif a == 1:
            g1 = g
        else:
            g2 = g
    return g0, g1, g2


@kernel
def lut_lookup(lut, v, vlo, vscale, gm, glo, gscale):
    """Bilinear lookup of RGBA in ``lut (nv, ng, 4)`` at value ``v`` and gradient magnitude ``gm``.

    The opacity is read first; a zero opacity returns black without reading
    the colours.
    """
    nv = lut.shape[0]
    ng = lut.shape[1]
    x = (v - vlo) * vscale
    x = min(max(x, 0.0), nv - 1.0)
    m = np.uint64(min(int(x), nv - 2))
    f = x - m
    one = np.uint64(1)
    z = np.uint64(0)
    if ng == 1:
        a = _lerp(lut[m, z, 3], lut[m + one, z, 3], f)
        if not a > 0.0:
            return 0.0, 0.0, 0.0, 0.0
        return (_lerp(lut[m, z, 0], lut[m + one, z, 0], f),
                _lerp(lut[m, z, 1], lut[m + one, z, 1], f),
                _lerp(lut[m, z, 2], lut[m + one, z, 2], f), a)
    y = (gm - glo) * gscale
    y = min(max(y, 0.0), ng - 1.0)
    q = np.uint64(min(int(y), ng - 2))
    e = y - q
    c3 = _lerp(_lerp(lut[m, q, 3], lut[m, q + one, 3], e),
               _lerp(lut[m + one, q, 3], lut[m + one, q + one, 3], e), f)
    if not c3 > 0.0:
        return 0.0, 0.0, 0.0, 0.0
    c0 = _lerp(_lerp(lut[m, q, 0], lut[m, q + one, 0], e),
               _lerp(lut[m + one, q, 0], lut[m + one, q + one, 0], e), f)
    c1 = _lerp(_lerp(lut[m, q, 1], lut[m, q + one, 1], e),
               _lerp(lut[m + one, q, 1], lut[m + one, q + one, 1], e), f)
    c2 = _lerp(_lerp(lut[m, q, 2], lut[m, q + one, 2], e),
               _lerp(lut[m + one, q, 2], lut[m + one, q + one, 2], e), f)
    return c0, c1, c2, c3


@kernel
def phong(r, g, b, g0, g1, g2, d0, d1, d2, light, shade):
    """Phong-shaded straight colour of a sample with gradient ``g`` seen along ray direction ``d``.

    ``shade`` holds the weights in the slots ``SHADE_AMBIENT``,
    ``SHADE_DIFFUSE``, ``SHADE_SPECULAR`` and the exponent in
    ``SHADE_SHININESS``; the light comes from ``light`` (a unit vector
    towards the light) or, with ``shade[SHADE_HEADLIGHT] != 0``, from the eye
    (``-d``). The normal is ``-g / |g|``,
    flipped to face the viewer (two-sided lighting); a zero gradient leaves
    the colour unshaded. White specular; the result is clamped to 1.
    """
    norm = np.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
    if not norm > 0.0:
        return r, g, b
    n0 = -g0 / norm
    n1 = -g1 / norm
    n2 = -g2 / norm
    ndv = -(n0 * d0 + n1 * d1 + n2 * d2)
    if ndv < 0.0:
        n0 = -n0
        n1 = -n1
        n2 = -n2
        ndv = -ndv
    if shade[SHADE_HEADLIGHT] != 0.0:
        l0 = -d0
        l1 = -d1
        l2 = -d2
    else:
        l0 = light[0]
        l1 = light[1]
        l2 = light[2]
    ndl = n0 * l0 + n1 * l1 + n2 * l2
    if ndl < 0.0:
        ndl = 0.0
    spec = 0.0
    if ndl > 0.0 and shade[SHADE_SPECULAR] > 0.0:
        # reflection of the light direction about the normal, dotted with the view vector -d
        rdv = -((2.0 * ndl * n0 - l0) * d0 + (2.0 * ndl * n1 - l1) * d1
                + (2.0 * ndl * n2 - l2) * d2)
        if rdv > 0.0:
            spec = shade[SHADE_SPECULAR] * rdv ** shade[SHADE_SHININESS]
    k = shade[SHADE_AMBIENT] + shade[SHADE_DIFFUSE] * ndl
    return min(k * r + spec, 1.0), min(k * g + spec, 1.0), min(k * b + spec, 1.0)


@kernel
def finish_pixel(out, p, cr, cg, cb, ca, background):
    """Lay premultiplied ``(cr, cg, cb, ca)`` over the straight ``background``, as straight RGBA."""
    ba = background[3] * (1.0 - ca)
    fr = cr + ba * background[0]
    fg = cg + ba * background[1]
    fb = cb + ba * background[2]
    fa = ca + ba
    if fa > 0.0:
        out[p, 0] = fr / fa
        out[p, 1] = fg / fa
        out[p, 2] = fb / fa
    else:
        out[p, 0] = 0.0
        out[p, 1] = 0.0
        out[p, 2] = 0.0
    out[p, 3] = fa


@kernel
def tile_pixel(q, e, tile_stride, ntiles, tiles_w, h, w):
    """Pixel index of element ``e`` of work item ``q`` (-1 past the image border)."""
    tile = (q * tile_stride) % ntiles
    ty = tile // tiles_w
    tx = tile - ty * tiles_w
    row = ty * TILE + e // TILE
    col = tx * TILE + e % TILE
    if row >= h or col >= w:
        return -1
    return row * w + col


# --------------------------------------------------------------------------- preparation

@parallel_kernel
def brick_ranges(values):
    """Minimum and maximum of the grid points of every brick, and whether a sample is not finite.

    Returns ``(bmin, bmax, nbad)`` with ``bmin``, ``bmax`` of shape
    ``(ceil((n0 - 1) / 8), ceil((n1 - 1) / 8), ceil((n2 - 1) / 8))`` float64;
    brick ``(a, b, c)`` spans grid points ``8a .. min(8a + 8, n0 - 1)`` and so
    on. ``nbad`` counts the grid rows ``values[i, j, :]`` holding a NaN or an
    infinity (once per column of bricks that reads them); the ranges are
    only meaningful when it is 0 (``0 * x`` is 0 for every finite ``x`` and
    NaN otherwise, so one sum per row finds them).

    One work item per column of bricks ``(a, b)``: the 9 x 9 grid rows of the
    column are folded element by element into a row minimum and maximum
    (long loops that vectorise), which are then reduced over each brick's
    nine points along axis 2.
    """
    n0, n1, n2 = values.shape
    m0 = (n0 - 2) // BRICK + 1
    m1 = (n1 - 2) // BRICK + 1
    m2 = (n2 - 2) // BRICK + 1
    bmin = np.empty((m0, m1, m2))
    bmax = np.empty((m0, m1, m2))
    bad = np.zeros(m0 * m1, np.int64)
    for ab in prange(m0 * m1):
        a = ab // m1
        b = ab - a * m1
        lo = np.empty(n2, values.dtype)
        hi = np.empty(n2, values.dtype)
        first = True
        nbad = 0
        for i in range(a * BRICK, min(a * BRICK + BRICK, n0 - 1) + 1):
            for j in range(b * BRICK, min(b * BRICK + BRICK, n1 - 1) + 1):
                row = values[i, j]
                zero = 0.0
                for k in range(n2):
                    zero += 0.0 * row[k]
                if zero != 0.0:
                    nbad += 1
                    continue
                if first:
                    lo[:] = row
                    hi[:] = row
                    first = False
                else:
                    for k in range(n2):
                        lo[k] = min(lo[k], row[k])
                        hi[k] = max(hi[k], row[k])
        bad[ab] = nbad
        for c in range(m2):
            k0 = c * BRICK
            x = np.float64(lo[k0])
            y = np.float64(hi[k0])
            for k in range(k0 + 1, min(k0 + BRICK, n2 - 1) + 1):
                x = min(x, np.float64(lo[k]))
                y = max(y, np.float64(hi[k]))
            bmin[a, b, c] = x if not first else np.inf
            bmax[a, b, c] = y if not first else -np.inf
    return bmin, bmax, bad.sum()


@parallel_kernel
def gradient_table(values, spacing):
    """Finite-difference gradient at every grid point, interleaved ``(n0 * n1 * n2 * 3,)``.

    Central differences inside, first-order one-sided differences on the
    border, in physical units: the formulas of
    :func:`volvis_ref.interpolate.gradient` on a uniform grid. Stored in the
    dtype of ``values``.
    """
    n0, n1, n2 = values.shape
    out = np.empty(n0 * n1 * n2 * 3, dtype=values.dtype)
    # not _stencil.derivative(..., NAN_PROPAGATE): the same formula, but measured slower
    # here, and it rounds float64 differently in the last bit
    for i in prange(n0):
        ia = max(i - 1, 0)
        ib = min(i + 1, n0 - 1)
        for j in range(n1):
            ja = max(j - 1, 0)
            jb = min(j + 1, n1 - 1)
            for k in range(n2):
                ka = max(k - 1, 0)
                kb = min(k + 1, n2 - 1)
                p = 3 * ((i * n1 + j) * n2 + k)
                out[p] = ((np.float64(values[ib, j, k]) - np.float64(values[ia, j, k]))
                          / ((ib - ia) * spacing[0]))
                out[p + 1] = ((np.float64(values[i, jb, k]) - np.float64(values[i, ja, k]))
                              / ((jb - ja) * spacing[1]))
                out[p + 2] = ((np.float64(values[i, j, kb]) - np.float64(values[i, j, ka]))
                              / ((kb - ka) * spacing[2]))
    return out


@kernel
def exit_sample(u0, du, cell, shift):
    """Fractional sample index where the ray leaves, along one axis, the block of ``cell``.

    Blocks are ``2 ** shift`` cells wide. The ray's samples are at
    ``u0 + m * du`` (index coordinates along one axis). Returns ``inf`` when
    the ray does not move along this axis.
    """
    if du == 0.0:
        return np.inf
    first = (cell >> shift) << shift
    if du > 0.0:
        return (first + (1 << shift) - u0) / du
    return (first - u0) / du


@kernel
def skip_to(m, ray, i, j, k, shift):
    """Index of the first sample past the block (``2 ** shift`` cells) of cell ``(i, j, k)``.

    At least ``m + 1``. The ray's samples are at index coordinates
    ``(a0, a1, a2) + m * (b0, b1, b2)``, ``ray = (a0, a1, a2, b0, b1, b2)``.
    """
    a0, a1, a2, b0, b1, b2 = ray
    e = min(exit_sample(a0, b0, i, shift), exit_sample(a1, b1, j, shift),
            exit_sample(a2, b2, k, shift))
    nxt = np.ceil(e)
    if not nxt > m:
        return m + 1
    if nxt > 4.0e18:
        return np.int64(4e18)
    return np.int64(nxt)


@kernel
def cell_at(u, n):
    """Cell and local coordinate of the clamped index coordinate ``u`` on an axis of n points."""
    u = min(max(u, 0.0), n - 1.0)
    c = min(int(u), n - 2)
    return c, u - c


@inline_kernel
def camera_vector(cam, slot):
    """The three floats of the packed camera's vector at ``slot`` (``CAM_POSITION``, ...)."""
    return cam[slot], cam[slot + 1], cam[slot + 2]


@kernel
def pixel_ray(p, h, w, cam):
    """Origin and unit direction of the ray of pixel ``p`` (row ``p // w``), as six floats.

    ``cam`` packs the camera in the slots ``CAM_*`` (see
    :func:`volvis_ref.render.raycast._camera_array`). The formulas are those
    of :meth:`volvis_ref.render.Camera.rays`.
    """
    r = p // w
    c = p - r * w
    x = (2.0 * c + (1.0 - w)) * cam[CAM_HALF_WIDTH] / w
    y = ((h - 1.0) - 2.0 * r) * cam[CAM_HALF_HEIGHT] / h
    # written out with the slots in place: the same arithmetic with the vectors first
    # read into locals compiles to other roundings
    if cam[CAM_PERSPECTIVE] != 0.0:
        d0 = cam[CAM_DIRECTION] + x * cam[CAM_RIGHT] + y * cam[CAM_UP]
        d1 = cam[CAM_DIRECTION + 1] + x * cam[CAM_RIGHT + 1] + y * cam[CAM_UP + 1]
        d2 = cam[CAM_DIRECTION + 2] + x * cam[CAM_RIGHT + 2] + y * cam[CAM_UP + 2]
        norm = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        return (cam[CAM_POSITION], cam[CAM_POSITION + 1], cam[CAM_POSITION + 2],
                d0 / norm, d1 / norm, d2 / norm)
    return (cam[CAM_POSITION] + x * cam[CAM_RIGHT] + y * cam[CAM_UP],
            cam[CAM_POSITION + 1] + x * cam[CAM_RIGHT + 1] + y * cam[CAM_UP + 1],
            cam[CAM_POSITION + 2] + x * cam[CAM_RIGHT + 2] + y * cam[CAM_UP + 2],
            cam[CAM_DIRECTION], cam[CAM_DIRECTION + 1], cam[CAM_DIRECTION + 2])


# --------------------------------------------------------------------------- tiles

@inline_kernel
def volume_box(values, origin, spacing):
    """``(origin, 1 / spacing, lo, hi)``: the samples' origin and inverse spacing, and the
    corners of the box of grid points (what :func:`setup_tile` takes as ``box``)."""
    n0, n1, n2 = values.shape
    hi = origin + (np.array([n0, n1, n2]) - 1.0) * spacing
    return origin, 1.0 / spacing, origin, hi


@inline_kernel
def tile_count(h, w):
    """``(tiles_w, ntiles)``: tiles per image row, and in all."""
    tiles_w = (w + TILE - 1) // TILE
    return tiles_w, tiles_w * ((h + TILE - 1) // TILE)


@inline_kernel
def ray_at(u0, du, e):
    """Ray ``e`` of a tile as ``(a0, a1, a2, b0, b1, b2)``: first sample and step, index space."""
    return u0[e, 0], u0[e, 1], u0[e, 2], du[e, 0], du[e, 1], du[e, 2]


@kernel
def setup_tile(q, view, box, pix, nsamp, t0s, u0, du, dirs):
    """The rays of work item ``q``: pixel, sample count, first ``t``, index-space start and step.

    ``view`` is the :class:`View`, ``box`` the one of :func:`volume_box`;
    the other arguments are the tile's buffers, of ``TILE * TILE`` rows.
    Sample ``m`` of ray ``e`` is at index coordinates ``u0[e] + m * du[e]``
    (``u0`` the first sample, ``du = direction * step / spacing``), i.e. at
    ``t = t0s[e] + m * step``; ``dirs[e]`` is its unit direction. Returns
    the number of rays in the tile.
    """
    cam, offsets, step, h, w, tile_stride = view
    vorigin, inv, lo, hi = box
    tiles_w, ntiles = tile_count(h, w)
    cnt = 0
    for e in range(TILE * TILE):
        p = tile_pixel(q, e, tile_stride, ntiles, tiles_w, h, w)
        if p < 0:
            continue
        o0, o1, o2, d0, d1, d2 = pixel_ray(p, h, w, cam)
        t0, ns = ray_span(o0, o1, o2, d0, d1, d2, lo, hi, step, offsets[p])
        pix[cnt] = p
        nsamp[cnt] = ns
        t0s[cnt] = t0
        dirs[cnt, 0] = d0
        dirs[cnt, 1] = d1
        dirs[cnt, 2] = d2
        u0[cnt, 0] = (o0 + t0 * d0 - vorigin[0]) * inv[0]
        u0[cnt, 1] = (o1 + t0 * d1 - vorigin[1]) * inv[1]
        u0[cnt, 2] = (o2 + t0 * d2 - vorigin[2]) * inv[2]
        for a in range(3):
            du[cnt, a] = dirs[cnt, a] * step * inv[a]
        cnt += 1
    return cnt


# --------------------------------------------------------------------------- runs of samples

@kernel
def sample_run(flat, shape, ray, m, count, sign, vals, cells, fracs, keep):
    """Trilinear values of ``count`` consecutive samples of a ray, into ``vals[:count]``.

    The samples are ``m, m + sign, m + 2 sign, ...`` (``sign`` is 1 or -1)
    at the index coordinates ``a + s * b``, ``ray = (a0, a1, a2, b0, b1,
    b2)`` (formula of the module docstring, so a sample's value does not
    depend on the run it is taken in). With ``keep``, the flat offset of each
    sample's cell goes to ``cells`` and its local coordinates to ``fracs
    (count, 3)``, for the gradient. The loop has no dependence between
    samples, so the processor overlaps their loads; classification and
    compositing come after it.
    """
    n0, n1, n2 = shape
    a0, a1, a2, b0, b1, b2 = ray
    s0 = np.uint64(n1 * n2)
    s1 = np.uint64(n2)
    one = np.uint64(1)
    top0 = n0 - 1.0
    top1 = n1 - 1.0
    top2 = n2 - 1.0
    last0 = np.uint64(n0 - 2)
    last1 = np.uint64(n1 - 2)
    last2 = np.uint64(n2 - 2)
    fm = np.float64(m)
    fs = np.float64(sign)
    for e in range(count):
        u = min(max(a0 + fm * b0, 0.0), top0)
        i = min(np.uint64(u), last0)
        ti = u - np.float64(i)
        u = min(max(a1 + fm * b1, 0.0), top1)
        j = min(np.uint64(u), last1)
        si = u - np.float64(j)
        u = min(max(a2 + fm * b2, 0.0), top2)
        k = min(np.uint64(u), last2)
        ri = u - np.float64(k)
        fm += fs
        b = i * s0 + j * s1 + k
        # trilinear_at written out, with its unsigned strides made once per run
        c00 = _lerp(np.float64(flat[b]), np.float64(flat[b + one]), ri)
        c01 = _lerp(np.float64(flat[b + s1]), np.float64(flat[b + s1 + one]), ri)
        c10 = _lerp(np.float64(flat[b + s0]), np.float64(flat[b + s0 + one]), ri)
        c11 = _lerp(np.float64(flat[b + s0 + s1]), np.float64(flat[b + s0 + s1 + one]), ri)
        vals[e] = _lerp(_lerp(c00, c01, si), _lerp(c10, c11, si), ti)
        if keep:
            cells[e] = np.int64(b)
            fracs[e, 0] = ti
            fracs[e, 1] = si
            fracs[e, 2] = ri


@kernel
def cell_of(m, ray, shape):
    """Cell ``(i, j, k)`` of sample ``m`` of ``ray = (a0, a1, a2, b0, b1, b2)``."""
    a0, a1, a2, b0, b1, b2 = ray
    i, _ = cell_at(a0 + m * b0, shape[0])
    j, _ = cell_at(a1 + m * b1, shape[1])
    k, _ = cell_at(a2 + m * b2, shape[2])
    return i, j, k


# --------------------------------------------------------------------------- composite

@parallel_kernel
def composite_kernel(volume, grad, view, table, lighting, use_grad, early, skip, back_to_front,
                     image):
    """Emission-absorption compositing along every ray.

    Inputs: :class:`Volume`, ``grad`` (:func:`gradient_table`, or empty
    without ``use_grad``), :class:`View`, :class:`Table`, :class:`Lighting`,
    :class:`Skip`, :class:`Image`. Front to back (``back_to_front`` false)::

        C += (1 - A) a c,   A += (1 - A) a,   stop once A >= early

    jumping over the super-bricks and bricks flagged in ``skip`` when
    ``skip.enabled`` (their samples have zero opacity, so the result does
    not change). Back to front, the over operator ``C = a c + (1 - a) C``,
    ``A = a + (1 - a) A`` from the last sample to the first, with neither
    skipping nor early termination. ``use_grad`` (0/1) samples the gradient
    (2D tables, shading); ``shade[SHADE_ON] != 0`` shades every sample (see
    :func:`phong`).

    A ray is taken in runs of at most ``RUN`` samples that stay inside one
    brick (front to back with skipping): :func:`sample_run` interpolates the
    run, then its samples are classified and composited in order. The brick
    tests are made once per brick the ray enters. Writes ``image.out (n,
    4)`` (straight RGBA over the background) and ``image.scalar (n,)``
    (accumulated opacity before the background).
    """
    values, vorigin, spacing = volume
    flat = values.ravel()
    shape = values.shape
    box = volume_box(values, vorigin, spacing)
    s0 = shape[1] * shape[2]
    s1 = shape[2]
    lut, vlo, vscale, glo, gscale = table
    shade, light = lighting
    use_skip, bricks, supers = skip
    background, out, scalar = image
    ntiles = tile_count(view.height, view.width)[1]
    nt = TILE * TILE
    do_shade = shade[SHADE_ON] != 0.0
    skipping = use_skip and not back_to_front
    sign = -1 if back_to_front else 1
    for q in prange(ntiles):
        pix = np.empty(nt, np.int64)
        nsamp = np.empty(nt, np.int64)
        t0s = np.empty(nt)
        u0 = np.empty((nt, 3))
        du = np.empty((nt, 3))
        dirs = np.empty((nt, 3))
        vals = np.empty(RUN)
        cells = np.empty(RUN, np.int64)
        fracs = np.empty((RUN, 3))
        cnt = setup_tile(q, view, box, pix, nsamp, t0s, u0, du, dirs)
        for e in range(cnt):
            ns = nsamp[e]
            ray = ray_at(u0, du, e)
            p = pix[e]
            d0 = dirs[e, 0]
            d1 = dirs[e, 1]
            d2 = dirs[e, 2]
            cr = 0.0
            cg = 0.0
            cb = 0.0
            ca = 0.0
            m = ns - 1 if back_to_front else 0
            left = ns
            while left > 0:
                count = min(RUN, left)
                if skipping:
                    i, j, k = cell_of(m, ray, shape)
                    if supers[i >> SUPER_SHIFT, j >> SUPER_SHIFT, k >> SUPER_SHIFT]:
                        m = min(skip_to(m, ray, i, j, k, SUPER_SHIFT), ns)
                        left = ns - m
                        continue
                    if bricks[i >> BRICK_SHIFT, j >> BRICK_SHIFT, k >> BRICK_SHIFT]:
                        m = min(skip_to(m, ray, i, j, k, BRICK_SHIFT), ns)
                        left = ns - m
                        continue
                sample_run(flat, shape, ray, m, count, sign, vals, cells, fracs, use_grad)
                m += sign * count
                left -= count
                for r in range(count):
                    g0 = 0.0
                    g1 = 0.0
                    g2 = 0.0
                    gm = 0.0
                    if use_grad:
                        g0, g1, g2 = gradient_at(grad, cells[r], s0, s1, fracs[r, 0], fracs[r, 1],
                                                 fracs[r, 2])
                        gm = np.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
                    rr, gg, bl, a = lut_lookup(lut, vals[r], vlo, vscale, gm, glo, gscale)
                    if a > 0.0:
                        if do_shade:
                            rr, gg, bl = phong(rr, gg, bl, g0, g1, g2, d0, d1, d2, light, shade)
                        if back_to_front:
                            cr = a * rr + (1.0 - a) * cr
                            cg = a * gg + (1.0 - a) * cg
                            cb = a * bl + (1.0 - a) * cb
                            ca = a + (1.0 - a) * ca
                        else:
                            wgt = (1.0 - ca) * a
                            cr += wgt * rr
                            cg += wgt * gg
                            cb += wgt * bl
                            ca += wgt
                            if ca >= early:
                                left = 0
                                break
            scalar[p] = ca
            finish_pixel(out, p, cr, cg, cb, ca, background)


@parallel_kernel
def composite_1d_kernel(volume, view, ramp, vlo, vscale, early, skip, image):
    """Front-to-back compositing through a 1D table, unshaded: the common case on its own.

    The result of :func:`composite_kernel` with ``back_to_front`` false,
    ``use_grad == 0`` and no shading, in the transmittance form of the
    front-to-back rule (``C += T a c``, ``T *= 1 - a``, ``A = 1 - T``: one
    multiplication links a sample to the next) and with the table as
    ``ramp ((nv - 1) * RAMP_ENTRY,)`` (slots ``RAMP_*``): entry ``c`` holds
    ``rgba[c]`` then ``rgba[c + 1] - rgba[c]``, one cache line. ``vlo`` and
    ``vscale`` place values on the table as :class:`Table` does. A kernel of
    its own, so that its few live values stay in registers.
    """
    values, vorigin, spacing = volume
    flat = values.ravel()
    shape = values.shape
    box = volume_box(values, vorigin, spacing)
    use_skip, bricks, supers = skip
    background, out, scalar = image
    ntiles = tile_count(view.height, view.width)[1]
    nt = TILE * TILE
    clear = 1.0 - early
    vtop = ramp.shape[0] // RAMP_ENTRY * 1.0
    vlast = np.uint64(ramp.shape[0] // RAMP_ENTRY - 1)
    entry = np.uint64(RAMP_ENTRY)
    for q in prange(ntiles):
        pix = np.empty(nt, np.int64)
        nsamp = np.empty(nt, np.int64)
        t0s = np.empty(nt)
        u0 = np.empty((nt, 3))
        du = np.empty((nt, 3))
        dirs = np.empty((nt, 3))
        vals = np.empty(RUN)
        cells = np.empty(RUN, np.int64)
        fracs = np.empty((RUN, 3))
        cnt = setup_tile(q, view, box, pix, nsamp, t0s, u0, du, dirs)
        for e in range(cnt):
            ns = nsamp[e]
            ray = ray_at(u0, du, e)
            cr = 0.0
            cg = 0.0
            cb = 0.0
            tr = 1.0
            m = 0
            while m < ns:
                if use_skip:
                    i, j, k = cell_of(m, ray, shape)
                    if supers[i >> SUPER_SHIFT, j >> SUPER_SHIFT, k >> SUPER_SHIFT]:
                        m = skip_to(m, ray, i, j, k, SUPER_SHIFT)
                        continue
                    if bricks[i >> BRICK_SHIFT, j >> BRICK_SHIFT, k >> BRICK_SHIFT]:
                        m = skip_to(m, ray, i, j, k, BRICK_SHIFT)
                        continue
                count = min(RUN, ns - m)
                sample_run(flat, shape, ray, m, count, 1, vals, cells, fracs, False)
                m += count
                for r in range(count):
                    x = min(max((vals[r] - vlo) * vscale, 0.0), vtop)
                    c = min(np.uint64(x), vlast)
                    f = x - np.float64(c)
                    c *= entry
                    a = ramp[c + np.uint64(RAMP_A)] + f * ramp[c + np.uint64(RAMP_DA)]
                    if a > 0.0:
                        wgt = tr * a
                        cr += wgt * (ramp[c + np.uint64(RAMP_R)] + f * ramp[c + np.uint64(RAMP_DR)])
                        cg += wgt * (ramp[c + np.uint64(RAMP_G)] + f * ramp[c + np.uint64(RAMP_DG)])
                        cb += wgt * (ramp[c + np.uint64(RAMP_B)] + f * ramp[c + np.uint64(RAMP_DB)])
                        tr *= 1.0 - a
                        if tr <= clear:
                            m = ns
                            break
            p = pix[e]
            scalar[p] = 1.0 - tr
            finish_pixel(out, p, cr, cg, cb, 1.0 - tr, background)


# --------------------------------------------------------------------------- projections

@parallel_kernel
def projection_kernel(volume, view, kind, ranges, scalar):
    """Maximum (``kind == PROJECT_MAX``), minimum (``PROJECT_MIN``) or mean (``PROJECT_MEAN``)
    of the samples along every ray.

    Inputs: :class:`Volume`, :class:`View`, :class:`Ranges`. With
    ``ranges.enabled``, MIP (MinIP) first takes every ``COARSE``-th sample
    of the ray (and its last): their maximum (minimum) is a bound the
    result cannot be below (above). The ray is then marched in runs inside
    one brick, jumping over super-bricks (``bmax2``, ``bmin2``) and bricks
    whose maximum does not exceed the bound (whose minimum is not below
    it), and stops once it has met the volume's maximum ``vmax`` (minimum
    ``vmin``). Skipped samples cannot change a maximum that already
    reaches their brick's maximum, so the result is that of every sample.
    Writes ``scalar (n,)``, NaN for rays without samples.
    """
    values, vorigin, spacing = volume
    flat = values.ravel()
    shape = values.shape
    box = volume_box(values, vorigin, spacing)
    use_skip, bmin, bmax, bmin2, bmax2, vmin, vmax = ranges
    ntiles = tile_count(view.height, view.width)[1]
    nt = TILE * TILE
    skipping = use_skip and kind != PROJECT_MEAN
    upper = kind == PROJECT_MAX
    for q in prange(ntiles):
        pix = np.empty(nt, np.int64)
        nsamp = np.empty(nt, np.int64)
        t0s = np.empty(nt)
        u0 = np.empty((nt, 3))
        du = np.empty((nt, 3))
        dirs = np.empty((nt, 3))
        vals = np.empty(RUN)
        cells = np.empty(0, np.int64)
        fracs = np.empty((0, 3))
        cnt = setup_tile(q, view, box, pix, nsamp, t0s, u0, du, dirs)
        for e in range(cnt):
            ns = nsamp[e]
            p = pix[e]
            if ns == 0:
                scalar[p] = np.nan
                continue
            ray = ray_at(u0, du, e)
            if kind == PROJECT_MAX:
                x = -np.inf
            elif kind == PROJECT_MIN:
                x = np.inf
            else:
                x = 0.0
            # with skipping, a first pass over every COARSE-th sample raises the bound x
            for sweep in range(2 if skipping else 1):
                stride = COARSE if skipping and sweep == 0 else 1
                m = 0
                while m < ns:
                    if skipping:
                        if (x >= vmax) if upper else (x <= vmin):
                            break
                        i, j, k = cell_of(m, ray, shape)
                        bi = i >> SUPER_SHIFT
                        bj = j >> SUPER_SHIFT
                        bk = k >> SUPER_SHIFT
                        if (bmax2[bi, bj, bk] <= x) if upper else (bmin2[bi, bj, bk] >= x):
                            m = skip_to(m, ray, i, j, k, SUPER_SHIFT)
                            continue
                        bi = i >> BRICK_SHIFT
                        bj = j >> BRICK_SHIFT
                        bk = k >> BRICK_SHIFT
                        if (bmax[bi, bj, bk] <= x) if upper else (bmin[bi, bj, bk] >= x):
                            m = skip_to(m, ray, i, j, k, BRICK_SHIFT)
                            continue
                    if stride > 1:
                        v = value_at(flat, shape, ray, np.float64(m))
                        x = max(x, v) if upper else min(x, v)
                        m += stride
                        continue
                    count = min(RUN, ns - m)
                    sample_run(flat, shape, ray, m, count, 1, vals, cells, fracs, False)
                    m += count
                    if kind == PROJECT_MAX:
                        for r in range(count):
                            x = max(x, vals[r])
                    elif kind == PROJECT_MIN:
                        for r in range(count):
                            x = min(x, vals[r])
                    else:
                        for r in range(count):
                            x += vals[r]
            scalar[p] = x / ns if kind == PROJECT_MEAN else x


# --------------------------------------------------------------------------- first hit

@kernel
def value_at(flat, shape, ray, s):
    """Trilinear value at the (fractional) sample index ``s`` of ``ray``."""
    n0, n1, n2 = shape
    a0, a1, a2, b0, b1, b2 = ray
    i, ti = cell_at(a0 + s * b0, n0)
    j, si = cell_at(a1 + s * b1, n1)
    k, ri = cell_at(a2 + s * b2, n2)
    return trilinear_at(flat, (i * n1 + j) * n2 + k, n1 * n2, n2, ti, si, ri)


@parallel_kernel
def first_hit_kernel(volume, grad, view, level, refine, ranges, table, lighting, image):
    """The first crossing of ``level`` along every ray, refined, shaded.

    Inputs: :class:`Volume`, ``grad`` (:func:`gradient_table`),
    :class:`View`, :class:`Ranges`, :class:`Table`, :class:`Lighting`,
    :class:`Image`. Marches the samples until one has ``value >= level``;
    the crossing lies between it and the sample before (or is the entry
    point if the very first sample is inside). ``refine`` bisection steps
    shrink that bracket, and a final linear interpolation (regula falsi) of
    the bracket's values places the hit. With ``ranges.enabled``,
    super-bricks and bricks whose maximum is below ``level`` are skipped
    (they hold no crossing). The hit is coloured from the table at ``level``
    (and the gradient magnitude there), Phong-shaded with the normal ``-grad
    / |grad|``, and opaque. Writes ``image.out (n, 4)`` and ``image.scalar
    (n,)`` (the ray parameter of the hit, NaN for no hit).
    """
    values, vorigin, spacing = volume
    flat = values.ravel()
    shape = values.shape
    box = volume_box(values, vorigin, spacing)
    n0, n1, n2 = shape
    s0 = n1 * n2
    s1 = n2
    step = view.step
    use_skip, bmax, bmax2 = ranges.enabled, ranges.bmax, ranges.bmax2
    lut, vlo, vscale, glo, gscale = table
    shade, light = lighting
    background, out, scalar = image
    ntiles = tile_count(view.height, view.width)[1]
    nt = TILE * TILE
    for q in prange(ntiles):
        pix = np.empty(nt, np.int64)
        nsamp = np.empty(nt, np.int64)
        t0s = np.empty(nt)
        u0 = np.empty((nt, 3))
        du = np.empty((nt, 3))
        dirs = np.empty((nt, 3))
        pos = np.zeros(nt, np.int64)
        hits = np.full(nt, -1, np.int64)
        segment = np.zeros(nt, np.int64)
        cnt = setup_tile(q, view, box, pix, nsamp, t0s, u0, du, dirs)
        active = cnt
        while active > 0:
            active = 0
            for e in range(cnt):
                m = pos[e]
                ns = nsamp[e]
                if m >= ns:
                    continue
                active += 1
                end = min(m + CHUNK, ns)
                ray = ray_at(u0, du, e)
                a0, a1, a2, b0, b1, b2 = ray
                seg = segment[e]
                while m < end:
                    i, ti = cell_at(a0 + m * b0, n0)
                    j, si = cell_at(a1 + m * b1, n1)
                    k, ri = cell_at(a2 + m * b2, n2)
                    if use_skip and m >= seg:
                        if bmax2[i >> SUPER_SHIFT, j >> SUPER_SHIFT, k >> SUPER_SHIFT] < level:
                            m = skip_to(m, ray, i, j, k, SUPER_SHIFT)
                            continue
                        if bmax[i >> BRICK_SHIFT, j >> BRICK_SHIFT, k >> BRICK_SHIFT] < level:
                            m = skip_to(m, ray, i, j, k, BRICK_SHIFT)
                            continue
                        seg = skip_to(m, ray, i, j, k, BRICK_SHIFT)
                    v = trilinear_at(flat, (i * n1 + j) * n2 + k, s0, s1, ti, si, ri)
                    if v >= level:
                        hits[e] = m
                        m = ns
                        break
                    m += 1
                pos[e] = m
                segment[e] = seg
        for e in range(cnt):
            p = pix[e]
            hit = hits[e]
            if hit < 0:
                scalar[p] = np.nan
                finish_pixel(out, p, 0.0, 0.0, 0.0, 0.0, background)
                continue
            ray = ray_at(u0, du, e)
            a0, a1, a2, b0, b1, b2 = ray
            sb = float(hit)
            if hit == 0:
                sh = sb
            else:
                sa = sb - 1.0
                fa = value_at(flat, shape, ray, sa) - level
                fb = value_at(flat, shape, ray, sb) - level
                for _ in range(refine):
                    sm = 0.5 * (sa + sb)
                    fm = value_at(flat, shape, ray, sm) - level
                    if fm >= 0.0:
                        sb = sm
                        fb = fm
                    else:
                        sa = sm
                        fa = fm
                sh = sa + (sb - sa) * (-fa / (fb - fa)) if fb > fa else sb
            i, ti = cell_at(a0 + sh * b0, n0)
            j, si = cell_at(a1 + sh * b1, n1)
            k, ri = cell_at(a2 + sh * b2, n2)
            g0, g1, g2 = gradient_at(grad, (i * n1 + j) * n2 + k, s0, s1, ti, si, ri)
            gm = np.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
            d0 = dirs[e, 0]
            d1 = dirs[e, 1]
            d2 = dirs[e, 2]
            r, g, bl, _a = lut_lookup(lut, level, vlo, vscale, gm, glo, gscale)
            r, g, bl = phong(r, g, bl, g0, g1, g2, d0, d1, d2, light, shade)
            scalar[p] = t0s[e] + sh * step
            finish_pixel(out, p, r, g, bl, 1.0, background)
