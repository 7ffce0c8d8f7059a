"""volvis_ref.render.object_order: slice stacking against the naive twin and the ray caster."""

import numpy as np
import pytest

import volvis_ref as vr
from tests.naive.render_extras import naive_render_slices
from volvis_ref.render.camera import Camera
from volvis_ref.render.object_order import render_slices
from volvis_ref.render.transfer import (
    RectangleWidget,
    TransferFunction1D,
    TransferFunction2D,
)

SPACING = np.array([0.05, 0.04, 0.06])
SHAPE = (24, 30, 20)
ORIGIN = -0.5 * (np.array(SHAPE) - 1) * SPACING


def _blob():
    """A smooth volume: two overlapping Gaussian blobs, values in [0, ~1.2]."""
    axes = [ORIGIN[a] + np.arange(SHAPE[a]) * SPACING[a] for a in range(3)]
    x, y, z = np.meshgrid(*axes, indexing="ij")
    return (np.exp(-((x - 0.1) ** 2 + y ** 2 + z ** 2) / 0.08)
            + 0.5 * np.exp(-((x + 0.2) ** 2 + (y - 0.2) ** 2 + z ** 2) / 0.03))


TF = TransferFunction1D([0.0, 0.2, 0.6, 1.2], [[0, 0, 0], [0.2, 0.4, 1.0], [1.0, 0.5, 0.1],
                                               [1, 1, 1]], [0.0, 0.05, 0.3, 0.8],
                        reference_step=0.05)


def _premultiplied(img):
    return img[..., :3] * img[..., 3:]


def _axis_camera(axis, sign, size=(20, 24)):
    d = np.zeros(3)
    d[axis] = sign
    up = np.zeros(3)
    up[(axis + 1) % 3] = 1.0
    return Camera(-3.0 * d, np.zeros(3), up, projection="parallel", parallel_scale=0.7,
                  image_size=size)


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_parallel_view_along_an_axis_equals_the_ray_caster(axis, sign):
    vol = _blob()
    cam = _axis_camera(axis, sign)
    ours = render_slices(vol, cam, transfer_function=TF, spacing=SPACING, origin=ORIGIN)
    step = SPACING[axis] / SPACING.min()        # one sample per grid plane
    ref = vr.render.raycast(vol, cam, transfer_function=TF, spacing=SPACING, origin=ORIGIN,
                            step=step, early_termination=1.0)
    assert ours.shape == ref.shape == (20, 24, 4)
    assert ours[..., 3].max() > 0.3
    # The same samples: equal up to rounding (straight colour and opacity).
    np.testing.assert_allclose(ours, ref, atol=1e-9)


def test_oblique_perspective_view_close_to_the_ray_caster():
    vol = _blob()
    cam = Camera((1.5, 1.0, 2.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), image_size=(32, 32),
                 view_angle=35.0)
    ours = render_slices(vol, cam, transfer_function=TF, spacing=SPACING, origin=ORIGIN)
    ref = vr.render.raycast(vol, cam, transfer_function=TF, spacing=SPACING, origin=ORIGIN,
                            step=0.25, early_termination=1.0)
    # Stated tolerance: premultiplied colour and opacity within 0.03 everywhere,
    # 0.005 on average (straight colour is ill-conditioned where the opacity is tiny).
    diff = np.abs(_premultiplied(ours) - _premultiplied(ref))
    assert diff.max() < 0.03 and diff.mean() < 0.005
    da = np.abs(ours[..., 3] - ref[..., 3])
    assert da.max() < 0.03 and da.mean() < 0.005
    assert ours[..., 3].max() > 0.3


@pytest.mark.parametrize("seed", range(3))
def test_matches_naive_twin(seed):
    rng = np.random.default_rng(seed)
    vol = rng.random((5, 6, 4))
    spacing = rng.uniform(0.5, 1.5, 3)
    origin = rng.normal(size=3)
    centre = origin + 0.5 * (np.array(vol.shape) - 1) * spacing
    eye = centre + rng.normal(size=3) * 6
    cam = Camera(eye, centre, rng.normal(size=3), image_size=(7, 9), view_angle=40.0,
                 projection="perspective" if seed != 1 else "parallel")
    tf = TransferFunction1D([0.0, 0.5, 1.0], rng.random((3, 3)), [0.1, 0.6, 0.3])
    lut, lo, hi = tf.to_lut(64)
    got = render_slices(vol, cam, transfer_function=tf, spacing=spacing, origin=origin,
                        lut_size=64)
    axis = int(np.argmax(np.abs(cam.direction)))
    o, d = cam.rays()
    color, alpha = naive_render_slices(vol, o, d, axis, lut, lo, hi, spacing, origin, 1.0)
    np.testing.assert_allclose(got[..., 3].ravel(), alpha, atol=1e-12)
    np.testing.assert_allclose(_premultiplied(got).reshape(-1, 3), color, atol=1e-12)


def test_explicit_axis_and_background():
    vol = _blob()
    cam = _axis_camera(2, 1.0)
    a = render_slices(vol, cam, transfer_function=TF, spacing=SPACING, origin=ORIGIN)
    b = render_slices(vol, cam, transfer_function=TF, spacing=SPACING, origin=ORIGIN, axis=2)
    np.testing.assert_array_equal(a, b)
    white = render_slices(vol, cam, transfer_function=TF, spacing=SPACING, origin=ORIGIN,
                          background=(1.0, 1.0, 1.0, 1.0))
    np.testing.assert_allclose(white[..., 3], 1.0)
    corner = white[0, 0]                           # outside the volume: the background
    np.testing.assert_allclose(corner, [1, 1, 1, 1])
    expected = _premultiplied(a) + (1 - a[..., 3:])
    np.testing.assert_allclose(white[..., :3], expected, atol=1e-12)


def test_nan_samples_are_transparent():
    vol = _blob()
    vol[:, :, :10] = np.nan
    cam = _axis_camera(0, 1.0)
    img = render_slices(vol, cam, transfer_function=TF, spacing=SPACING, origin=ORIGIN)
    assert np.all(np.isfinite(img))


def test_order_matters_back_to_front():
    """A red opaque-ish slab in front of a blue one: the nearer colour dominates."""
    vol = np.zeros((4, 4, 4))
    vol[:2] = 1.0          # low i: red
    vol[2:] = 2.0          # high i: blue
    tf = TransferFunction1D([0.0, 1.0, 2.0], [[0, 0, 0], [1, 0, 0], [0, 0, 1]],
                            [0.0, 0.7, 0.7])
    near_low = Camera((-10.0, 1.5, 1.5), (1.5, 1.5, 1.5), (0, 1, 0), projection="parallel",
                      parallel_scale=1.0, image_size=(3, 3))
    near_high = Camera((10.0, 1.5, 1.5), (1.5, 1.5, 1.5), (0, 1, 0), projection="parallel",
                       parallel_scale=1.0, image_size=(3, 3))
    a = render_slices(vol, near_low, transfer_function=tf)[1, 1]
    b = render_slices(vol, near_high, transfer_function=tf)[1, 1]
    assert a[0] > a[2] and b[2] > b[0]


@pytest.mark.parametrize("kwargs, exc, word", [
    (dict(transfer_function=None), TypeError, "transfer_function"),
    (dict(transfer_function=TransferFunction2D(
        [RectangleWidget((0, 1), (0, 1), (1, 0, 0), 0.5)], value_range=(0, 1),
        gradient_range=(0, 1))), TypeError, "transfer_function"),
    (dict(transfer_function=TF, axis=3), ValueError, "axis"),
    (dict(transfer_function=TF, spacing=(1, 0, 1)), ValueError, "spacing"),
    (dict(transfer_function=TF, origin=(0, 0)), ValueError, "origin"),
    (dict(transfer_function=TF, lut_size=1), ValueError, "lut_size"),
    (dict(transfer_function=TF, background=(2, 0, 0, 1)), ValueError, "background"),
])
def test_bad_input(kwargs, exc, word):
    cam = _axis_camera(0, 1.0, size=(4, 4))
    with pytest.raises(exc, match=word):
        render_slices(_blob(), cam, **kwargs)


def test_bad_volume_and_camera():
    cam = _axis_camera(0, 1.0, size=(4, 4))
    with pytest.raises(ValueError, match="volume"):
        render_slices(np.zeros((4, 4)), cam, transfer_function=TF)
    with pytest.raises(ValueError, match="volume"):
        render_slices(np.full((3, 3, 3), np.inf), cam, transfer_function=TF)
    with pytest.raises(TypeError, match="volume"):
        render_slices(np.array([[["x"]]]), cam, transfer_function=TF)
    with pytest.raises(TypeError, match="camera"):
        render_slices(_blob(), "camera", transfer_function=TF)


def test_inputs_not_modified():
    vol = _blob().astype(np.float32)
    c = vol.copy()
    sp, org = SPACING.copy(), ORIGIN.copy()
    render_slices(vol, _axis_camera(1, -1.0, size=(6, 6)), transfer_function=TF, spacing=sp,
                  origin=org)
    np.testing.assert_array_equal(vol, c)
    np.testing.assert_array_equal(sp, SPACING)
    np.testing.assert_array_equal(org, ORIGIN)
