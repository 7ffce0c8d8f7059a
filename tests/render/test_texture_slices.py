"""volvis_ref.render.texture_slices: hand-computed stacks, the naive twin, the ray caster."""

import math

import numpy as np
import pytest

from tests.naive import renderers as nr
from volvis_ref.render import Camera
from volvis_ref.render.texture_slices import texture_slices
from volvis_ref.render.transfer import TransferFunction1D

RED = [1.0, 0.0, 0.0]


def _flat_tf(opacity, reference_step=1.0):
    return TransferFunction1D([0.0, 1.0], [RED, RED], [opacity, opacity],
                              reference_step=reference_step)


def _along_axis0(eye=-10.0, size=(3, 3), projection="parallel", scale=0.9, centre=1.0):
    return Camera((eye, centre, centre), (eye + 1.0, centre, centre), (0.0, 1.0, 0.0),
                  projection=projection, parallel_scale=scale, view_angle=20.0,
                  image_size=size)


@pytest.mark.parametrize("reference_step", [1.0, 0.5, 2.0])
def test_constant_volume_is_one_minus_transmittance_to_the_number_of_planes(reference_step):
    # box depth 10..14, planes every 1: five planes, each of opacity corrected for length 1
    vol = np.ones((5, 3, 3))
    img = texture_slices(vol, _along_axis0(), transfer_function=_flat_tf(0.5, reference_step),
                         slice_spacing=1.0)
    np.testing.assert_allclose(img[..., 3], 1.0 - 0.5 ** (5.0 / reference_step), rtol=1e-12)
    np.testing.assert_allclose(img[..., :3], np.broadcast_to(RED, (3, 3, 3)), atol=1e-12)


def test_two_slabs_compose_with_the_over_operator():
    # near slab value 0.5 (purple, opacity 0.4), far slab value 1 (red, 0.8), two planes each
    vol = np.zeros((9, 3, 3))
    vol[2:4] = 0.5
    vol[5:7] = 1.0
    tf = TransferFunction1D([0.0, 1.0], [[0, 0, 1], RED], [0.0, 0.8])
    img = texture_slices(vol, _along_axis0(), transfer_function=tf, slice_spacing=1.0)
    color = 0.64 * np.array([0.5, 0.0, 0.5]) + 0.36 * 0.96 * np.array(RED)
    alpha = 0.64 + 0.36 * 0.96
    np.testing.assert_allclose(img[..., 3], alpha, atol=1e-9)
    np.testing.assert_allclose(img[1, 1, :3], color / alpha, atol=1e-9)
    # seen from the other side the red slab is in front
    back = Camera((20.0, 1.0, 1.0), (0.0, 1.0, 1.0), (0.0, 1.0, 0.0), projection="parallel",
                  parallel_scale=0.9, image_size=(3, 3))
    img = texture_slices(vol, back, transfer_function=tf, slice_spacing=1.0)
    color = 0.96 * np.array(RED) + 0.04 * 0.64 * np.array([0.5, 0.0, 0.5])
    alpha = 0.96 + 0.04 * 0.64
    np.testing.assert_allclose(img[1, 1, :3], color / alpha, atol=1e-9)


@pytest.mark.parametrize("n_slices", [1, 3, 8])
def test_n_slices_spread_over_the_depth_range_give_the_box_thickness(n_slices):
    vol = np.ones((5, 3, 3))
    img = texture_slices(vol, _along_axis0(), transfer_function=_flat_tf(0.3, 0.7),
                         n_slices=n_slices)
    np.testing.assert_allclose(img[..., 3], 1.0 - 0.7 ** (4.0 / 0.7), rtol=1e-12)


def test_perspective_corrects_each_sample_for_the_ray_obliquity():
    vol = np.ones((5, 9, 9))
    tf = _flat_tf(0.25, 0.5)
    cam = _along_axis0(size=(5, 5), projection="perspective", centre=4.0)
    img = texture_slices(vol, cam, transfer_function=tf, slice_spacing=1.0)
    origins, directions = cam.rays()
    for p in range(25):
        d = directions[p]
        cosine = float(d @ cam.direction)
        hits = 0
        for z in range(10, 15):                      # the planes of depth 10 .. 14
            x = origins[p] + z / cosine * d
            hits += bool(np.all(x >= -1e-9) and np.all(x <= np.array([4, 8, 8]) + 1e-9))
        expected = 1.0 - 0.75 ** (hits * 1.0 / cosine / 0.5)
        assert img.reshape(-1, 4)[p, 3] == pytest.approx(expected, rel=1e-12)
    assert img[2, 2, 3] == pytest.approx(1.0 - 0.75 ** 10, rel=1e-12)


def test_nothing_behind_the_camera_is_drawn():
    # eye in the middle of a 9-long box: planes at depths 0 .. 4 only
    vol = np.ones((9, 3, 3))
    cam = _along_axis0(eye=4.0, size=(1, 1), projection="perspective")
    img = texture_slices(vol, cam, transfer_function=_flat_tf(0.5), slice_spacing=1.0)
    assert img[0, 0, 3] == pytest.approx(1.0 - 0.5 ** 5, rel=1e-12)


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("projection", ["parallel", "perspective"])
def test_matches_naive_twin(seed, projection):
    vol, spacing, origin, tf, cam = nr.small_scene(seed)
    if projection == "perspective":
        cam = Camera(cam.position, cam.focal_point, cam.view_up, view_angle=40.0,
                     image_size=cam.image_size)
    step = 0.5 + 0.2 * seed
    ours = texture_slices(vol, cam, transfer_function=tf, spacing=spacing, origin=origin,
                          slice_spacing=step)
    naive = nr.naive_texture_slices(vol, cam, tf, spacing, origin, slice_spacing=step)
    assert ours[..., 3].max() > 0.3
    np.testing.assert_allclose(ours, naive, atol=1e-12)


# Measured mean |premultiplied RGB| differences from raycast (64^3 blob, 64 x 64):
# 0.00047 along an axis, 0.00057 oblique, 0.00051 perspective.
@pytest.mark.parametrize("view", ["axis", "oblique", "perspective"])
def test_close_to_the_ray_caster_on_a_smooth_blob(view):
    nr.check_close_to_raycast(texture_slices, view, 0.002)


def test_finer_slices_converge():
    vol, spacing, origin, tf = nr.blob_scene(24)
    cam = nr.blob_cameras((24, 24))["oblique"]
    fine = texture_slices(vol, cam, transfer_function=tf, spacing=spacing, origin=origin,
                          slice_spacing=0.05)
    errors = [np.abs(nr.premultiplied(texture_slices(
        vol, cam, transfer_function=tf, spacing=spacing, origin=origin, slice_spacing=s))
        - nr.premultiplied(fine)).mean() for s in (1.0, 0.5, 0.25)]
    assert errors[0] > errors[1] > errors[2]


@pytest.mark.parametrize("check", nr.CONTRACT_CHECKS, ids=lambda c: c.__name__)
def test_renderer_contract(check):
    # Field == explicit geometry, inputs untouched, background, row 0 on top, bad inputs
    check(texture_slices)


def test_bad_options():
    vol, spacing, origin, tf, cam = nr.small_scene(0)
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="slice_spacing"):
            texture_slices(vol, cam, slice_spacing=bad)
    with pytest.raises(TypeError, match="slice_spacing"):
        texture_slices(vol, cam, slice_spacing="fine")
    with pytest.raises(ValueError, match="n_slices"):
        texture_slices(vol, cam, n_slices=0)
    with pytest.raises(TypeError, match="n_slices"):
        texture_slices(vol, cam, n_slices=2.5)
    with pytest.raises(ValueError, match="slice_spacing or n_slices"):
        texture_slices(vol, cam, n_slices=4, slice_spacing=0.5)
