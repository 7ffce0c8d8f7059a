"""Slow, obviously-correct twins of the object-order renderers.

``volvis_ref.render.texture_slices``, ``.shear_warp`` and ``.splat``, one
Python loop iteration per plane, slice, voxel and pixel, straight from each
method's definition: view-aligned planes met by every pixel's ray; sheared
slices composited into an intermediate image that is then warped by
intersecting every pixel's ray with the base plane; Gaussian footprints from
the closed-form line integral (``math.erf``, no table). Lookup tables are
read with ``numpy.interp`` on 1024 entries, as the renderers read theirs.
All return straight RGBA ``(H, W, 4)`` over a transparent background.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from tests.naive.render import naive_rays
from tests.naive.render_extras import naive_trilinear

LUT_SIZE = 1024


def _table(tf, length=None):
    """RGBA entries of the TF at 1024 values; opacities corrected for ``length`` if given."""
    lut, lo, hi = tf.to_lut(LUT_SIZE)
    lut = np.clip(np.array(lut, dtype=float), 0.0, 1.0)
    if length is not None:
        lut[:, 3] = 1.0 - (1.0 - lut[:, 3]) ** (length / tf.reference_step)
    return lut, np.linspace(lo, hi, LUT_SIZE)


def _rgba(table, v):
    lut, xs = table
    return [float(np.interp(v, xs, lut[:, q])) for q in range(4)]


def _straight(color, alpha, h, w):
    out = np.zeros((h, w, 4))
    for p in range(h * w):
        if alpha[p] > 0:
            out[p // w, p % w, :3] = np.asarray(color[p]) / alpha[p]
        out[p // w, p % w, 3] = alpha[p]
    return out


def _inside(u, shape):
    return all(-1e-9 <= u[a] <= shape[a] - 1 + 1e-9 for a in range(3))


def naive_texture_slices(volume, camera, tf, spacing, origin, slice_spacing=0.5):
    """Planes ``depth = m dz`` farthest first; each pixel's ray meets them at ``t = z / cos``."""
    volume = np.asarray(volume, dtype=float)
    spacing = np.asarray(spacing, dtype=float)
    origin = np.asarray(origin, dtype=float)
    dz = slice_spacing * spacing.min()
    fwd = np.asarray(camera.direction, float)
    depths = []
    for corner in np.ndindex(2, 2, 2):
        x = origin + np.array(corner) * (np.array(volume.shape) - 1) * spacing
        depths.append(float((x - camera.position) @ fwd))
    lo, hi = max(min(depths), 0.0), max(depths)
    planes = [m * dz for m in range(int(math.floor(hi / dz)), -1, -1) if lo - 1e-12 <= m * dz]
    perspective = camera.projection == "perspective"
    table = _table(tf, None if perspective else dz)
    origins, directions = naive_rays(camera)
    h, w = camera.image_size
    color = [[0.0, 0.0, 0.0] for _ in range(h * w)]
    alpha = [0.0] * (h * w)
    for z in planes:
        for p in range(h * w):
            o, d = origins[p], directions[p]
            cosine = float(d @ fwd)
            u = (o + z / cosine * d - origin) / spacing
            if not _inside(u, volume.shape):
                continue
            cr, cg, cb, a = _rgba(table, naive_trilinear(volume, u))
            if perspective:
                a = 1 - (1 - a) ** (dz / cosine / tf.reference_step)
            color[p] = [a * c + (1 - a) * old for c, old in zip((cr, cg, cb), color[p])]
            alpha[p] = a + (1 - a) * alpha[p]
    return _straight(color, alpha, h, w)


def _bilinear(img, x, y):
    """Bilinear sample of ``img (m, n, ...)`` at (x, y), zero outside."""
    total = 0.0
    for i in (math.floor(x), math.floor(x) + 1):
        for j in (math.floor(y), math.floor(y) + 1):
            if 0 <= i < img.shape[0] and 0 <= j < img.shape[1]:
                total = total + (1 - abs(x - i)) * (1 - abs(y - j)) * img[i, j]
    return total


def naive_shear_warp(volume, camera, tf, spacing, origin):
    """Intermediate image one pixel per voxel on slice 0 of the principal axis; then warp."""
    volume = np.asarray(volume, dtype=float)
    spacing = np.asarray(spacing, dtype=float)
    origin = np.asarray(origin, dtype=float)
    d = np.asarray(camera.direction, float)
    e = d / spacing
    axis = int(np.argmax(np.abs(e)))
    b, c = [a for a in range(3) if a != axis]
    table = _table(tf, spacing[axis] / abs(d[axis]))
    n = volume.shape
    sb, sc = e[b] / e[axis], e[c] / e[axis]
    kmax = n[axis] - 1
    lo_b, lo_c = min(0.0, -kmax * sb), min(0.0, -kmax * sc)
    mb = int(math.floor(n[b] - 1 + abs(kmax * sb) + 1e-9)) + 1
    mc = int(math.floor(n[c] - 1 + abs(kmax * sc) + 1e-9)) + 1
    slices = sorted(range(n[axis]), key=lambda k: k * e[axis])      # nearest first
    inter = np.zeros((mb, mc, 4))
    for ib in range(mb):
        for ic in range(mc):
            for k in slices:
                u = [0.0, 0.0, 0.0]
                u[axis], u[b], u[c] = k, lo_b + ib + k * sb, lo_c + ic + k * sc
                if not _inside(u, n):
                    continue
                if float((origin + np.array(u) * spacing - camera.position) @ d) < 0:
                    continue
                if inter[ib, ic, 3] >= 0.99:
                    break
                cr, cg, cb, a = _rgba(table, naive_trilinear(volume, u))
                weight = (1 - inter[ib, ic, 3]) * a
                inter[ib, ic] += weight * np.array([cr, cg, cb, 1.0])
    origins, _ = naive_rays(camera)
    h, w = camera.image_size
    color, alpha = [], []
    for o in origins:
        u = (o - origin) / spacing
        t = -u[axis] / e[axis]                     # where the pixel's ray meets slice 0
        px = _bilinear(inter, u[b] + t * e[b] - lo_b, u[c] + t * e[c] - lo_c)
        px = np.zeros(4) if np.isscalar(px) else px
        color.append(px[:3])
        alpha.append(px[3])
    return _straight(color, alpha, h, w)


@functools.cache
def _kernel_norm(radius):
    """The kernel's integral over space, by the radial integral (midpoint rule)."""
    s = radius / 3.0
    edge = math.exp(-radius ** 2 / (2 * s * s))
    m = 20000
    return sum((math.exp(-r * r / (2 * s * s)) - edge) * 4 * math.pi * r * r * radius / m
               for r in ((i + 0.5) * radius / m for i in range(m)))


def naive_footprint(q, radius):
    """Line integral of the normalised truncated Gaussian at squared distance ``q``."""
    s = radius / 3.0
    if q >= radius * radius:
        return 0.0
    edge = math.exp(-radius ** 2 / (2 * s * s))
    norm = _kernel_norm(radius)
    half = math.sqrt(radius * radius - q)
    line = (math.exp(-q / (2 * s * s)) * math.sqrt(2 * math.pi) * s
            * math.erf(half / (math.sqrt(2) * s)) - 2 * edge * half)
    return line / norm


def naive_splat(volume, camera, tf, spacing, origin, radius=2.0):
    """Parallel projection: voxels in back-to-front slice order; each covers every pixel near
    its ray."""
    volume = np.asarray(volume, dtype=float)
    spacing = np.asarray(spacing, dtype=float)
    origin = np.asarray(origin, dtype=float)
    d = np.asarray(camera.direction, float)
    e = d / spacing
    elen = math.sqrt(float(e @ e))
    table = _table(tf)
    axis = int(np.argmax(np.abs(e)))
    others = [a for a in range(3) if a != axis]
    voxels = []
    for idx in np.ndindex(volume.shape):
        x = origin + np.array(idx) * spacing
        if float((x - camera.position) @ d) >= 0:
            # farthest slice of the principal axis first, then rows, then columns from the back
            key = tuple(-math.copysign(1.0, e[a]) * idx[a] if e[a] != 0 else idx[a]
                        for a in [axis] + others)
            voxels.append((key, idx))
    voxels.sort()
    origins, _ = naive_rays(camera)
    h, w = camera.image_size
    color = [[0.0, 0.0, 0.0] for _ in range(h * w)]
    alpha = [0.0] * (h * w)
    for _, idx in voxels:
        cr, cg, cb, a = _rgba(table, volume[idx])
        if a <= 0:
            continue
        sigma = -math.log(max(1 - a, 1e-12)) / tf.reference_step
        for p in range(h * w):
            g = (origins[p] - origin) / spacing - np.array(idx)
            q = float(g @ g) - float(g @ e) ** 2 / elen ** 2
            if q >= radius * radius:
                continue
            ap = 1 - math.exp(-sigma * naive_footprint(q, radius) / elen)
            color[p] = [ap * ch + (1 - ap) * old for ch, old in zip((cr, cg, cb), color[p])]
            alpha[p] = ap + (1 - ap) * alpha[p]
    return _straight(color, alpha, h, w)


# ----------------------------------------------------------------- scenes the tests share

BLOB_N = 64


def blob_scene(n=BLOB_N):
    """A smooth volume: an anisotropic Gaussian blob on [-1, 1]^3, with the "hot" preset.

    Returns ``(volume (n, n, n) float64, spacing, origin, tf)``.
    """
    from volvis_ref.render.transfer import TransferFunction1D

    x = np.linspace(-1.0, 1.0, n)
    xx, yy, zz = np.meshgrid(x, x, x, indexing="ij", sparse=True)
    vol = np.exp(-((xx - 0.1) ** 2 + 1.5 * yy ** 2 + 0.7 * zz ** 2) / (2 * 0.3 ** 2))
    spacing = np.full(3, 2.0 / (n - 1))
    tf = TransferFunction1D.preset("hot", 0.0, 1.0, reference_step=float(spacing[0]))
    return vol, spacing, np.full(3, -1.0), tf


def blob_cameras(size=(64, 64)):
    """Cameras on the blob: parallel along grid axis 2 and oblique, perspective oblique."""
    from volvis_ref.render import Camera

    return {"axis": Camera((0.0, 0.0, -5.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0),
                           projection="parallel", parallel_scale=1.1, image_size=size),
            "oblique": Camera((2.0, -3.0, 2.5), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0),
                              projection="parallel", parallel_scale=1.1, image_size=size),
            "perspective": Camera((2.0, -3.0, 2.5), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0),
                                  view_angle=30.0, image_size=size)}


def premultiplied(img):
    """RGB times alpha: the image over transparent black."""
    return img[..., :3] * img[..., 3:]


def check_close_to_raycast(render, view, measured_bound, alpha_bound=0.005, **options):
    """Mean |premultiplied RGB| difference from raycast's composite on the blob, asserted.

    Below 0.03 (the tolerance every renderer states) and below
    ``measured_bound`` (what it measures, with margin); the mean opacity
    difference below ``alpha_bound``. Returns the measured difference.
    """
    from volvis_ref.render import raycast

    vol, spacing, origin, tf = blob_scene()
    camera = blob_cameras()[view]
    ours = render(vol, camera, transfer_function=tf, spacing=spacing, origin=origin, **options)
    ref = raycast(vol, camera, transfer_function=tf, spacing=spacing, origin=origin,
                  mode="composite")
    diff = float(np.abs(premultiplied(ours) - premultiplied(ref)).mean())
    assert ref[..., 3].max() > 0.9
    assert diff < 0.03
    assert diff < measured_bound
    assert np.abs(ours[..., 3] - ref[..., 3]).mean() < alpha_bound
    return diff


# ----------------------------------------------------------------- checks every renderer passes

def small_scene(seed=0):
    """A random 6 x 7 x 5 volume, anisotropic geometry, a TF and an oblique parallel camera."""
    from volvis_ref.render import Camera
    from volvis_ref.render.transfer import TransferFunction1D

    rng = np.random.default_rng(seed)
    vol = rng.random((6, 7, 5))
    spacing = rng.uniform(0.6, 1.4, 3)
    origin = rng.normal(size=3)
    centre = origin + (np.array(vol.shape) - 1) * spacing / 2
    cam = Camera(centre + np.array([4.0, -3.0, 5.0]), centre, (1.0, 0.0, 0.0),
                 projection="parallel", parallel_scale=4.0, image_size=(9, 11))
    tf = TransferFunction1D([0.0, 0.5, 1.0], [[0, 0, 1], [1, 0, 0], [1, 1, 0]],
                            [0.0, 0.2, 0.6], reference_step=0.8)
    return vol, spacing, origin, tf, cam


def check_field_matches_explicit(render):
    """A Field (and a UniformGrid) give the very image of the array with explicit geometry."""
    import volvis_ref as vr
    from volvis_ref.grids import UniformGrid

    vol, spacing, origin, tf, cam = small_scene(1)
    explicit = render(vol, cam, transfer_function=tf, spacing=spacing, origin=origin)
    field = render(vr.Field(vol, spacing=spacing, origin=origin), cam, transfer_function=tf)
    agreeing = render(vr.Field(vol, spacing=spacing, origin=origin), cam, transfer_function=tf,
                      spacing=spacing)
    grid = render(vol, cam, transfer_function=tf,
                  grid=UniformGrid(vol.shape, spacing=spacing, origin=origin))
    assert explicit[..., 3].max() > 0.2
    np.testing.assert_array_equal(field, explicit)
    np.testing.assert_array_equal(agreeing, explicit)
    np.testing.assert_array_equal(grid, explicit)


def check_inputs_untouched(render):
    """Volume and arguments are not modified; read-only and float32 inputs work."""
    vol, spacing, origin, tf, cam = small_scene(2)
    copies = [a.copy() for a in (vol, spacing, origin)]
    bg = np.array([0.1, 0.2, 0.3, 0.5])
    bg_copy = bg.copy()
    first = render(vol, cam, transfer_function=tf, spacing=spacing, origin=origin, background=bg)
    for a, b in zip((vol, spacing, origin), copies):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(bg, bg_copy)
    frozen = vol.copy()
    frozen.flags.writeable = False
    again = render(frozen, cam, transfer_function=tf, spacing=spacing, origin=origin,
                   background=bg)
    np.testing.assert_array_equal(again, first)
    single = render(vol.astype(np.float32), cam, transfer_function=tf, spacing=spacing,
                    origin=origin, background=bg)
    np.testing.assert_allclose(single, first, atol=1e-5)


def check_background_and_orientation(render):
    """Opaque background under the volume as raycast lays it; row 0 at the top; default TF."""
    from volvis_ref.render import Camera, raycast

    vol, spacing, origin, tf, cam = small_scene(3)
    clear = render(vol, cam, transfer_function=tf, spacing=spacing, origin=origin)
    bg = np.array([0.2, 0.4, 0.9, 1.0])
    over = render(vol, cam, transfer_function=tf, spacing=spacing, origin=origin, background=bg)
    a = clear[..., 3:]
    expected = clear[..., :3] * a + (1 - a) * bg[:3]
    np.testing.assert_allclose(over[..., :3], expected, atol=1e-12)
    np.testing.assert_allclose(over[..., 3], 1.0, atol=1e-12)
    assert np.all(clear[clear[..., 3] == 0, :3] == 0)
    # a bright block at large index 0, camera up = +axis 0: it shows in the top rows
    block = np.zeros((12, 12, 12))
    block[8:11, 4:8, 4:8] = 1.0
    top = Camera((5.5, 5.5, -20.0), (5.5, 5.5, 5.5), (1.0, 0.0, 0.0), projection="parallel",
                 parallel_scale=6.0, image_size=(12, 12))
    img = render(block, top)
    rows = np.flatnonzero(img[..., 3].max(axis=1) > 0.05)
    assert rows.size and rows.max() < 6
    ref = raycast(block, top)
    assert np.abs(premultiplied(img) - premultiplied(ref)).mean() < 0.03
    # the volume entirely behind the camera: background only
    away = Camera((5.5, 5.5, -20.0), (5.5, 5.5, -40.0), (1.0, 0.0, 0.0), projection="parallel",
                  parallel_scale=6.0, image_size=(5, 4))
    np.testing.assert_array_equal(render(block, away, background=bg),
                                  np.broadcast_to(bg, (5, 4, 4)))


def check_common_bad_inputs(render):
    """Clear errors naming the parameter; nothing half-done."""
    import pytest

    import volvis_ref as vr
    from volvis_ref.render.transfer import RectangleWidget, TransferFunction2D

    vol, spacing, origin, tf, cam = small_scene(4)
    with pytest.raises(ValueError, match="volume"):
        render(np.zeros((4, 4)), cam)
    with pytest.raises(ValueError, match="volume"):
        render(np.zeros((1, 4, 4)), cam)
    bad = vol.copy()
    bad[1, 2, 3] = np.nan
    with pytest.raises(ValueError, match="volume"):
        render(bad, cam, transfer_function=tf)
    bad[1, 2, 3] = np.inf
    with pytest.raises(ValueError, match="volume"):
        render(bad, cam, transfer_function=tf)
    with pytest.raises((TypeError, ValueError), match="volume"):
        render(np.full((3, 3, 3), "a"), cam)
    with pytest.raises(TypeError, match="camera"):
        render(vol, "camera")
    with pytest.raises(ValueError, match="spacing"):
        render(vol, cam, spacing=(1.0, -1.0, 1.0))
    with pytest.raises(ValueError, match="spacing"):
        render(vol, cam, spacing=(1.0, 1.0))
    with pytest.raises(ValueError, match="origin"):
        render(vr.Field(vol, spacing=1.0, origin=0.0), cam, origin=(5.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="background"):
        render(vol, cam, background=(0.0, 0.0, 2.0, 1.0))
    with pytest.raises(ValueError, match="background"):
        render(vol, cam, background=(0.0, 0.0, 0.0))
    with pytest.raises(TypeError, match="transfer_function"):
        render(vol, cam, transfer_function="hot")
    tf2 = TransferFunction2D([RectangleWidget((0.2, 0.8), (0.0, 1.0), (1, 0, 0), 0.5)],
                             value_range=(0.0, 1.0), gradient_range=(0.0, 1.0))
    with pytest.raises(TypeError, match="transfer_function"):
        render(vol, cam, transfer_function=tf2)


#: The checks above, for ``pytest.mark.parametrize``.
CONTRACT_CHECKS = [check_field_matches_explicit, check_inputs_untouched,
                   check_background_and_orientation, check_common_bad_inputs]
