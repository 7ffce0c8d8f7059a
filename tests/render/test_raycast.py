"""Ray casting: exact projections along axes, compositing orders, opacity correction,
accelerations, first hit on an analytic sphere, the naive twin, bad input."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import volvis_ref as vr
from tests.naive.render import naive_raycast
from volvis_ref.render import Camera, Shading, raycast
from volvis_ref.render.raycast import LUT_SIZE, LUT_SIZE_2D

TOL = 1.0 / 255.0


class RampTF:
    """A tiny 1D transfer function: colour and opacity ramps over [lo, hi]."""

    ndim = 1

    def __init__(self, lo, hi, *, reference_step=1.0, alpha=0.3, start=0.0):
        self.lo, self.hi, self.reference_step = lo, hi, reference_step
        self.alpha, self.start = alpha, start

    def to_lut(self, n=256):
        x = np.linspace(0.0, 1.0, n)
        a = self.alpha * np.clip((x - self.start) / (1.0 - self.start), 0.0, 1.0)
        return np.stack([x, x**2, 1.0 - x, a], axis=1), self.lo, self.hi


class BoxTF2D:
    """A tiny 2D transfer function: opaque-ish where value and gradient magnitude are high."""

    ndim = 2
    reference_step = 1.0

    def __init__(self, lo, hi, glo, ghi):
        self.range = (lo, hi, glo, ghi)

    def to_lut(self, n_value=128, n_gradient=64):
        v = np.linspace(0, 1, n_value)[:, None]
        g = np.linspace(0, 1, n_gradient)[None, :]
        lut = np.empty((n_value, n_gradient, 4))
        lut[..., 0] = v + 0 * g
        lut[..., 1] = g + 0 * v
        lut[..., 2] = 0.5
        lut[..., 3] = 0.4 * v * g
        return (lut,) + self.range


def axis_camera(shape, axis, spacing=(1.0, 1.0, 1.0)):
    """A parallel camera looking along +axis whose rays pass through the grid points.

    Image rows run along axis (axis + 1) % 3 (row 0 at its far end), columns
    along (axis + 2) % 3.
    """
    a1, a2 = (axis + 1) % 3, (axis + 2) % 3
    sp = np.asarray(spacing, float)
    centre = (np.asarray(shape) - 1) / 2 * sp
    pos = centre.copy()
    pos[axis] = -5.0 * sp[axis]
    up = np.zeros(3)
    up[a1] = 1.0
    cam = Camera(pos, centre, up, projection="parallel", parallel_scale=shape[a1] * sp[a1] / 2,
                 image_size=(shape[a1], shape[a2]))
    return cam


def axis_reduce(vol, axis, fn):
    a1, a2 = (axis + 1) % 3, (axis + 2) % 3
    red = fn(vol, axis=axis)
    if a1 > a2:
        red = red.T
    return red[::-1, :]


def blob(n=24, dtype=np.float64):
    x = np.linspace(-1, 1, n)
    xx, yy, zz = np.meshgrid(x, x, x, indexing="ij")
    return np.exp(-3.0 * ((xx - 0.1) ** 2 + 1.5 * yy**2 + 0.7 * (zz + 0.1) ** 2)).astype(dtype)


def perspective(n, size=(24, 24), distance=2.5, up=(1.0, 0.0, 0.0), view_angle=40.0):
    c = np.full(3, (n - 1) / 2)
    pos = c + np.array([0.3, -0.4, -1.0]) / np.linalg.norm([0.3, -0.4, -1.0]) * distance * n
    return Camera(pos, c, up, view_angle=view_angle, image_size=size)


# --------------------------------------------------------------------------- projections


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("mode, fn", [("mip", np.max), ("minip", np.min)])
def test_mip_minip_along_axis_are_exact(axis, mode, fn):
    vol = np.random.default_rng(axis).random((5, 6, 7))
    cam = axis_camera(vol.shape, axis)
    got = raycast(vol, cam, mode=mode, step=1.0, output="scalar")
    np.testing.assert_array_equal(got, axis_reduce(vol, axis, fn))
    got_ess = raycast(vol, cam, mode=mode, step=1.0, output="scalar", empty_space_skipping=False)
    np.testing.assert_array_equal(got_ess, got)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_average_along_axis_is_mean(axis):
    vol = np.random.default_rng(10 + axis).random((5, 6, 7)).astype(np.float32)
    cam = axis_camera(vol.shape, axis)
    got = raycast(vol, cam, mode="average", step=1.0, output="scalar")
    np.testing.assert_allclose(got, axis_reduce(vol.astype(np.float64), axis, np.mean),
                               rtol=1e-12)


def test_anisotropic_spacing_and_field():
    vol = np.random.default_rng(5).random((9, 6, 7))
    sp = (0.5, 1.0, 1.0)  # step is in units of min(spacing) = 0.5: step 1 hits every grid point
    cam = axis_camera(vol.shape, 0, spacing=sp)
    got = raycast(vol, cam, mode="mip", step=1.0, spacing=sp, output="scalar")
    np.testing.assert_array_equal(got, axis_reduce(vol, 0, np.max))
    field = vr.Field(vol, spacing=sp, origin=(0.0, 0.0, 0.0))
    np.testing.assert_array_equal(raycast(field, cam, mode="mip", step=1.0, output="scalar"), got)
    shifted = vr.Field(vol, spacing=sp, origin=(0.0, 0.0, 100.0))  # rays now miss the volume
    assert np.isnan(raycast(shifted, cam, mode="mip", output="scalar")).all()


def test_projection_rgba_uses_the_grey_ramp_and_background():
    vol = np.random.default_rng(6).random((5, 6, 7))
    cam = axis_camera(vol.shape, 2)
    img = raycast(vol, cam, mode="mip", step=1.0)
    want = (axis_reduce(vol, 2, np.max) - vol.min()) / (vol.max() - vol.min())
    np.testing.assert_allclose(img[..., 0], want, atol=1e-12)
    np.testing.assert_array_equal(img[..., 3], 1.0)
    wide = Camera(cam.position, cam.focal_point, cam.view_up, projection="parallel",
                  parallel_scale=20.0, image_size=(8, 8))
    img = raycast(vol, wide, mode="mip", background=(0.2, 0.4, 0.6, 1.0))
    np.testing.assert_allclose(img[0, 0], [0.2, 0.4, 0.6, 1.0])


# --------------------------------------------------------------------------- composite


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_front_to_back_equals_back_to_front(dtype):
    vol = blob(24, dtype)
    cam = perspective(24)
    for tf, shade in ((None, None), (RampTF(0.0, 1.0, alpha=0.6), Shading()),
                      (BoxTF2D(0.0, 1.0, 0.0, 4.0), None)):
        f2b = raycast(vol, cam, transfer_function=tf, shading=shade, early_termination=1.0,
                      background=(0.1, 0.2, 0.3, 0.5))
        b2f = raycast(vol, cam, transfer_function=tf, shading=shade,
                      mode="composite_back_to_front", background=(0.1, 0.2, 0.3, 0.5))
        np.testing.assert_allclose(f2b, b2f, atol=1e-6)
        assert f2b[..., 3].max() > 0.5


def test_opacity_correction_makes_the_image_step_independent():
    vol = blob(32)
    cam = perspective(32, size=(32, 32))
    tf = RampTF(0.0, 1.0, alpha=0.3, reference_step=1.0)
    coarse = raycast(vol, cam, transfer_function=tf, step=0.5, early_termination=1.0)
    fine = raycast(vol, cam, transfer_function=tf, step=0.25, early_termination=1.0)
    assert coarse[..., 3].max() > 0.5
    assert np.abs(coarse - fine).max() <= TOL
    # without correction (the TF's opacity used per sample, whatever the step) it changes a lot
    raw_coarse = raycast(vol, cam, transfer_function=RampTF(0, 1, alpha=0.3, reference_step=0.5),
                         step=0.5, early_termination=1.0)
    raw_fine = raycast(vol, cam, transfer_function=RampTF(0, 1, alpha=0.3, reference_step=0.25),
                       step=0.25, early_termination=1.0)
    assert np.abs(raw_coarse[..., 3] - raw_fine[..., 3]).max() > 0.1


def test_early_termination_bound():
    vol = blob(32)
    cam = perspective(32, size=(32, 32))
    tf = RampTF(0.0, 1.0, alpha=0.9, reference_step=1.0)
    full = raycast(vol, cam, transfer_function=tf, early_termination=1.0)
    assert (full[..., 3] > 0.99).sum() > 50  # enough rays do terminate early
    for early, bound in ((0.99, 0.01), (0.997, TOL)):
        cut = raycast(vol, cam, transfer_function=tf, early_termination=early)
        assert 0 < np.abs(cut - full).max() <= bound


@pytest.mark.parametrize("mode, kwargs", [
    ("composite", dict(transfer_function=RampTF(0.0, 1.0, alpha=0.5, start=0.5))),
    ("composite", dict(transfer_function=RampTF(0.0, 1.0, alpha=0.5, start=0.5),
                       shading=Shading(light_direction=(1.0, 1.0, 0.0)))),
    ("mip", {}),
    ("minip", {}),
    ("first_hit", dict(level=0.6)),
])
def test_empty_space_skipping_does_not_change_the_image(mode, kwargs):
    vol = blob(40)
    cam = perspective(40, size=(40, 40))
    on = raycast(vol, cam, mode=mode, **kwargs)
    off = raycast(vol, cam, mode=mode, empty_space_skipping=False, **kwargs)
    np.testing.assert_allclose(on, off, atol=1e-12)
    assert on[..., 3].max() > 0.3


def test_jitter_is_seeded():
    vol = blob(24)
    cam = perspective(24)
    a = raycast(vol, cam, jitter=True, rng=3)
    b = raycast(vol, cam, jitter=True, rng=np.random.default_rng(3))
    c = raycast(vol, cam, jitter=True, rng=4)
    plain = raycast(vol, cam)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0
    assert np.abs(a - plain).max() <= 0.05  # noise, not a different picture


# --------------------------------------------------------------------------- geometry truths


def _sphere_volume(n=48, radius=14.0):
    c = (n - 1) / 2
    x = np.arange(n) - c
    xx, yy, zz = np.meshgrid(x, x, x, indexing="ij")
    return radius - np.sqrt(xx**2 + yy**2 + zz**2), np.full(3, c), radius


@pytest.mark.parametrize("projection", ["perspective", "parallel"])
def test_first_hit_lies_on_the_sphere(projection):
    vol, c, radius = _sphere_volume()
    cam = Camera(c + np.array([-60.0, 20.0, 30.0]), c, (0.0, 0.0, 1.0), projection=projection,
                 view_angle=30.0, image_size=(40, 40))
    depth = raycast(vol, cam, mode="first_hit", level=0.0, output="scalar")
    o, d = cam.rays()
    t = depth.ravel()
    hit = np.isfinite(t)
    assert hit.sum() > 300
    x = o[hit] + t[hit, None] * d[hit]
    np.testing.assert_allclose(np.linalg.norm(x - c, axis=1), radius, atol=0.02)
    # analytic ray-sphere depth: |o + t d - c| = R, smaller root
    oc = o - c
    b = np.einsum("ij,ij->i", oc, d)
    disc = b**2 - (np.einsum("ij,ij->i", oc, oc) - radius**2)
    inside = disc > 0.25 * radius**2  # incidence under 60 degrees: depth error <= 2 x radial
    want = -b - np.sqrt(np.maximum(disc, 0.0))
    np.testing.assert_allclose(t[inside & hit], want[inside & hit], atol=0.05)
    assert np.array_equal(hit[disc > 4.0], np.ones((disc > 4.0).sum(), bool))
    img = raycast(vol, cam, mode="first_hit", level=0.0)
    assert np.all(img[..., 3].ravel()[hit] == 1.0) and np.all(img[..., 3].ravel()[~hit] == 0.0)
    # headlight: the centre of the disc faces the eye, brighter than the rim
    rgb = img[..., 0].ravel()
    assert rgb[hit & (disc > 0.9 * radius**2)].min() > rgb[hit & (disc < 0.2 * radius**2)].max()


def test_perspective_sphere_silhouette_radius():
    vol, c, radius = _sphere_volume(48, 14.0)
    dist, angle, size = 80.0, 30.0, 96
    cam = Camera(c - np.array([0.0, 0.0, dist]), c, (1.0, 0.0, 0.0), view_angle=angle,
                 image_size=(size, size))
    covered = raycast(vol, cam, mode="mip", output="scalar") >= 0.0
    # silhouette: half angle asin(R / D), radius in pixels tan(.) / tan(angle / 2) * size / 2
    r_px = math.tan(math.asin(radius / dist)) / math.tan(math.radians(angle / 2)) * size / 2
    assert covered.sum() == pytest.approx(math.pi * r_px**2, rel=0.03)
    rows, cols = np.nonzero(covered)
    assert rows.mean() == pytest.approx((size - 1) / 2, abs=0.1)
    assert cols.mean() == pytest.approx((size - 1) / 2, abs=0.1)
    # and the camera's own projection of the sphere's rim agrees
    # tangent point of the silhouette cone on the side of axis 0
    rim = c + np.array([radius * math.sqrt(1 - (radius / dist) ** 2), 0.0, -radius**2 / dist])
    assert cam.project(rim[None])[0, 0] == pytest.approx((size - 1) / 2 - r_px, abs=1e-9)


# --------------------------------------------------------------------------- naive twin


def _default_table(vol, mode, extent):
    ramp = np.linspace(0, 1, 256)
    t = np.stack([ramp, ramp, ramp, 0.95 * ramp], axis=1)[:, None, :]
    if mode in ("mip", "minip", "average"):
        t[..., 3] = 1.0
    if mode == "first_hit":
        t[...] = 1.0
    return t, float(vol.min()), float(vol.max()), 0.0, 1.0, extent


def _tables(tf, vol, mode, extent):
    if tf is None:
        return _default_table(vol, mode, extent)
    if tf.ndim == 1:
        lut, lo, hi = tf.to_lut(LUT_SIZE)
        return lut[:, None, :], lo, hi, 0.0, 1.0, tf.reference_step
    lut, lo, hi, glo, ghi = tf.to_lut(*LUT_SIZE_2D)
    return lut, lo, hi, glo, ghi, tf.reference_step


CASES = [
    ("mip", None, None),
    ("minip", None, None),
    ("average", RampTF(0.0, 1.0, alpha=0.7), None),
    ("composite", None, None),
    ("composite", RampTF(0.1, 0.9, alpha=0.5), dict(ambient=0.3, diffuse=0.6, specular=0.4,
                                                   shininess=8.0, light_direction=None)),
    ("composite_back_to_front", RampTF(0.0, 1.0, alpha=0.5),
     dict(ambient=0.1, diffuse=0.8, specular=0.2, shininess=5.0, light_direction=(1, 2, 3))),
    ("composite", BoxTF2D(0.0, 1.0, 0.0, 3.0), None),
    ("first_hit", None, dict(ambient=0.2, diffuse=0.7, specular=0.3, shininess=20.0,
                             light_direction=None)),
    ("first_hit", RampTF(0.0, 1.0), dict(ambient=0.0, diffuse=1.0, specular=0.0, shininess=1.0,
                                         light_direction=(0, 1, 0))),
]


def _compare_with_naive(vol, cam, mode, tf, shading, spacing, origin, step, jitter_seed, bg):
    kwargs = dict(mode=mode, transfer_function=tf, step=step, spacing=spacing, origin=origin,
                  early_termination=1.0, background=bg)
    if mode == "first_hit":
        kwargs["level"] = 0.5 * (vol.min() + vol.max())
    if shading is not None:
        kwargs["shading"] = dict(shading)
    if jitter_seed is not None:
        kwargs.update(jitter=True, rng=jitter_seed)
    img = raycast(vol, cam, **kwargs)
    sc = raycast(vol, cam, output="scalar", **kwargs)
    extent = float(np.max((np.array(vol.shape) - 1) * np.asarray(spacing)))
    table, lo, hi, glo, ghi, ref = _tables(tf, vol, mode, extent)
    offsets = None
    if jitter_seed is not None:
        offsets = np.random.default_rng(jitter_seed).random(cam.image_size[0] * cam.image_size[1])
    nshade = shading
    if mode == "first_hit" and shading is None:
        nshade = dict(ambient=0.2, diffuse=0.7, specular=0.3, shininess=20.0,
                      light_direction=None)
    want, want_sc = naive_raycast(vol, cam, table=table, lo=lo, hi=hi, glo=glo, ghi=ghi,
                                  reference_step=ref, mode=mode,
                                  step=step * float(np.min(spacing)), spacing=spacing,
                                  origin=origin, level=kwargs.get("level"), shading=nshade,
                                  background=bg, offsets=offsets)
    np.testing.assert_allclose(img, want, atol=1e-9)
    np.testing.assert_allclose(sc, want_sc, atol=1e-9)
    return img


@pytest.mark.parametrize("mode, tf, shading", CASES)
@pytest.mark.parametrize("projection", ["perspective", "parallel"])
def test_matches_naive(mode, tf, shading, projection):
    vol = blob(10)
    c = np.array([4.5, 4.0, 5.0])
    cam = Camera(c + np.array([-14.0, 6.0, -9.0]), c, (0.0, 1.0, 0.0), projection=projection,
                 view_angle=35.0, parallel_scale=6.0, image_size=(5, 6))
    img = _compare_with_naive(vol, cam, mode, tf, shading, (1.0, 1.0, 1.0), (0.0, 0.0, 0.0), 0.7,
                              None, (0.0, 0.0, 0.0, 0.0))
    assert img[..., 3].max() > 0


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), case=st.sampled_from(CASES),
       projection=st.sampled_from(["perspective", "parallel"]), jitter=st.booleans())
def test_matches_naive_random(seed, case, projection, jitter):
    rng = np.random.default_rng(seed)
    shape = tuple(rng.integers(2, 8, size=3))
    vol = rng.random(shape)
    spacing = tuple(rng.uniform(0.5, 2.0, size=3))
    origin = tuple(rng.normal(size=3))
    centre = np.asarray(origin) + (np.array(shape) - 1) * np.asarray(spacing) / 2
    pos = centre + rng.normal(size=3) * 3 * max(shape) * max(spacing)
    cam = Camera(pos, centre + rng.normal(size=3) * 0.3, rng.normal(size=3),
                 projection=projection, view_angle=rng.uniform(20, 60),
                 parallel_scale=max(shape) * max(spacing), image_size=(4, 5))
    mode, tf, shading = case
    bg = tuple(rng.random(4))
    _compare_with_naive(vol, cam, mode, tf, shading, spacing, origin, float(rng.uniform(0.3, 1.5)),
                        seed if jitter else None, bg)


def test_with_the_course_transfer_functions():
    tfmod = pytest.importorskip("volvis_ref.render.transfer")
    ph = vr.datasets.phantom(shape=(32, 32, 32))
    tf = tfmod.TransferFunction1D.preset(tfmod.PRESETS[0]
                                         if isinstance(tfmod.PRESETS, (list, tuple))
                                         else next(iter(tfmod.PRESETS)),
                                         reference_step=float(ph.spacing[0]))
    c = ph.origin + (np.array(ph.shape) - 1) * ph.spacing / 2
    cam = Camera(c + np.array([0.0, -4.0, 1.0]), c, (1.0, 0.0, 0.0), image_size=(16, 16))
    img = raycast(ph, cam, transfer_function=tf)
    b2f = raycast(ph, cam, transfer_function=tf, mode="composite_back_to_front")
    assert img.shape == (16, 16, 4) and img[..., 3].max() > 0.1
    np.testing.assert_allclose(img, b2f, atol=0.01)  # early termination at 0.99


# --------------------------------------------------------------------------- bad input


def _small():
    vol = blob(8)
    return vol, perspective(8, size=(4, 4))


def test_bad_volume():
    vol, cam = _small()
    with pytest.raises(ValueError, match="volume"):
        raycast(vol[0], cam)
    with pytest.raises(ValueError, match="volume"):
        raycast(np.zeros((1, 4, 4)), cam)
    with pytest.raises(ValueError, match="volume"):
        raycast(np.zeros((0, 4, 4)), cam)
    bad = vol.copy()
    bad[2, 3, 4] = np.nan
    with pytest.raises(ValueError, match=r"volume contains NaN.*\(2, 3, 4\)"):
        raycast(bad, cam)
    bad[2, 3, 4] = np.inf
    with pytest.raises(ValueError, match="volume contains NaN or infinite"):
        raycast(bad, cam, mode="mip")
    with pytest.raises(TypeError, match="volume"):
        raycast(vol.astype(complex), cam)
    with pytest.raises(ValueError, match="volume"):
        raycast(vr.Field(np.zeros((4, 4))), cam)


def test_integer_volumes_are_accepted():
    vol, cam = _small()
    as_int = (vol * 1000).astype(np.int16)
    got = raycast(as_int, cam, mode="mip", output="scalar")
    want = raycast(as_int.astype(np.float32), cam, mode="mip", output="scalar")
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("kwargs, exc, name", [
    (dict(step=0.0), ValueError, "step"),
    (dict(step=-1.0), ValueError, "step"),
    (dict(step=np.nan), ValueError, "step"),
    (dict(mode="xray"), ValueError, "mode must be one of 'composite', 'composite_back_to_front'"),
    (dict(mode="first_hit"), ValueError, "level"),
    (dict(mode="first_hit", level=np.nan), ValueError, "level"),
    (dict(spacing=(1.0, 0.0, 1.0)), ValueError, "spacing"),
    (dict(spacing=(1.0, 1.0)), ValueError, "spacing"),
    (dict(origin=(0.0, np.inf, 0.0)), ValueError, "origin"),
    (dict(early_termination=0.0), ValueError, "early_termination"),
    (dict(early_termination=1.5), ValueError, "early_termination"),
    (dict(background=(0.0, 0.0, 2.0, 1.0)), ValueError, "background"),
    (dict(background=(0.0, 0.0, 0.0)), ValueError, "background"),
    (dict(output="png"), ValueError, "output"),
    (dict(shading=dict(ambient=0.1, glossy=3)), ValueError, "shading"),
    (dict(shading=dict(ambient=-0.1)), ValueError, "shading.ambient"),
    (dict(shading=Shading(shininess=0.0)), ValueError, "shading.shininess"),
    (dict(shading=Shading(light_direction=(0, 0, 0))), ValueError, "shading.light_direction"),
    (dict(shading="phong"), TypeError, "shading"),
    (dict(jitter=1), TypeError, "jitter"),
    (dict(empty_space_skipping="yes"), TypeError, "empty_space_skipping"),
    (dict(jitter=True, rng="seed"), TypeError, "rng"),
    (dict(transfer_function="bone"), TypeError, "transfer_function"),
    (dict(transfer_function=np.zeros((256, 4))), TypeError, "transfer_function"),
    (dict(transfer_function=BoxTF2D(0, 1, 0, 1), mode="mip"), TypeError, "one-dimensional"),
])
def test_bad_options(kwargs, exc, name):
    vol, cam = _small()
    with pytest.raises(exc, match=name):
        raycast(vol, cam, **kwargs)


def test_bad_camera_and_lut():
    vol, cam = _small()
    with pytest.raises(TypeError, match="camera"):
        raycast(vol, (0, 0, 0))

    class Broken(RampTF):
        def to_lut(self, n=256):
            return np.zeros((n, 3)), 0.0, 1.0

    with pytest.raises(ValueError, match=r"\(n, 4\)"):
        raycast(vol, cam, transfer_function=Broken(0, 1))

    class NaNLut(RampTF):
        def to_lut(self, n=256):
            lut, lo, hi = super().to_lut(n)
            lut[3, 3] = np.nan
            return lut, lo, hi

    with pytest.raises(ValueError, match="NaN"):
        raycast(vol, cam, transfer_function=NaNLut(0, 1))
    with pytest.raises(ValueError, match="reference_step"):
        raycast(vol, cam, transfer_function=RampTF(0, 1, reference_step=0.0))


def test_inputs_not_modified():
    vol, cam = _small()
    vol32 = vol.astype(np.float32)
    before = vol32.copy()
    pos = cam.position.copy()
    for mode in ("composite", "mip", "first_hit"):
        raycast(vol32, cam, mode=mode, level=0.5, shading=Shading(), jitter=True, rng=0)
    np.testing.assert_array_equal(vol32, before)
    np.testing.assert_array_equal(cam.position, pos)
