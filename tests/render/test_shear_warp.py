"""volvis_ref.render.shear_warp: exact axis-aligned cases, the naive twin, the ray caster."""

import numpy as np
import pytest

from tests.naive import renderers as nr
from volvis_ref.render import Camera
from volvis_ref.render.shear_warp import shear_warp
from volvis_ref.render.transfer import TransferFunction1D

RED = np.array([1.0, 0.0, 0.0])
PURPLE = np.array([0.5, 0.0, 0.5])
# value 0.5: purple, opacity 0.4; value 1: red, opacity 0.8 (per unit length = slice distance)
TF = TransferFunction1D([0.0, 1.0], [[0, 0, 1], [1, 0, 0]], [0.0, 0.8])


def _pixel_per_voxel(sign=1.0, n=3):
    """Parallel camera along axis 0 whose pixel centres lie on the voxel columns of (., n, n)."""
    c = (n - 1) / 2
    return Camera((c - sign * 20.0, c, c), (c, c, c), (0.0, 1.0, 0.0), projection="parallel",
                  parallel_scale=n / 2, image_size=(n, n))


@pytest.mark.parametrize("scale", [1, 2, 3])
def test_two_slabs_are_composited_front_to_back(scale):
    vol = np.zeros((9, 3, 3))
    vol[2:4] = 0.5
    vol[5:7] = 1.0
    img = shear_warp(vol, _pixel_per_voxel(), transfer_function=TF, intermediate_scale=scale)
    color = 0.64 * PURPLE + 0.36 * 0.96 * RED          # two purple slices, then two red
    alpha = 0.64 + 0.36 * 0.96
    np.testing.assert_allclose(img[..., 3], alpha, atol=1e-12)
    np.testing.assert_allclose(img[..., :3], np.broadcast_to(color / alpha, (3, 3, 3)),
                               atol=1e-12)
    back = shear_warp(vol, _pixel_per_voxel(-1.0), transfer_function=TF,
                      intermediate_scale=scale)
    color = 0.96 * RED + 0.04 * 0.64 * PURPLE
    alpha = 0.96 + 0.04 * 0.64
    np.testing.assert_allclose(back[..., 3], alpha, atol=1e-12)
    np.testing.assert_allclose(back[1, 1, :3], color / alpha, atol=1e-12)


@pytest.mark.parametrize("voxel", [(2, 1, 1), (3, 0, 2), (1, 2, 1)])
def test_one_voxel_shows_in_its_own_pixel_only(voxel):
    vol = np.zeros((5, 3, 3))
    vol[voxel] = 1.0
    cam = _pixel_per_voxel()
    img = shear_warp(vol, cam, transfer_function=TF)
    r, c = np.rint(cam.project(np.array([voxel], dtype=float))[0]).astype(int)
    expected = np.zeros((3, 3))
    expected[r, c] = 0.8
    np.testing.assert_allclose(img[..., 3], expected, atol=1e-12)
    np.testing.assert_allclose(img[r, c, :3], RED, atol=1e-12)


def test_slice_distance_along_an_oblique_ray_corrects_the_opacity():
    # constant volume seen at 45 degrees in the (0, 1) plane: slices sqrt(2) apart along a ray
    vol = np.full((6, 6, 3), 1.0)
    tf = TransferFunction1D([0.0, 1.0], [RED, RED], [0.1, 0.1])
    cam = Camera((-20.0, -20.0, 1.0), (2.5, 2.5, 1.0), (0.0, 0.0, 1.0), projection="parallel",
                 parallel_scale=0.5, image_size=(1, 1))
    img = shear_warp(vol, cam, transfer_function=tf, early_termination=1.0)
    # the centre ray passes through the box's corner points (0, 0) and (5, 5): six slices
    assert img[0, 0, 3] == pytest.approx(1.0 - 0.9 ** (6 * np.sqrt(2.0)), rel=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_matches_naive_twin(seed):
    vol, spacing, origin, tf, cam = nr.small_scene(seed)
    ours = shear_warp(vol, cam, transfer_function=tf, spacing=spacing, origin=origin)
    naive = nr.naive_shear_warp(vol, cam, tf, spacing, origin)
    assert ours[..., 3].max() > 0.3
    np.testing.assert_allclose(ours, naive, atol=1e-12)


# Measured mean |premultiplied RGB| differences from raycast (64^3 blob, 64 x 64):
# 0.00009 along an axis, 0.00026 oblique (intermediate_scale 1).
@pytest.mark.parametrize("view", ["axis", "oblique"])
@pytest.mark.parametrize("scale", [1, 2])
def test_close_to_the_ray_caster_on_a_smooth_blob(view, scale):
    nr.check_close_to_raycast(shear_warp, view, 0.001, intermediate_scale=scale)


def test_early_termination_changes_colour_by_at_most_its_complement():
    vol, spacing, origin, tf = nr.blob_scene(32)
    cam = nr.blob_cameras((32, 32))["oblique"]
    full = shear_warp(vol, cam, transfer_function=tf.with_reference_step(0.01), spacing=spacing,
                      origin=origin, early_termination=1.0)
    early = shear_warp(vol, cam, transfer_function=tf.with_reference_step(0.01),
                       spacing=spacing, origin=origin, early_termination=0.9)
    assert full[..., 3].max() > 0.99
    assert not np.array_equal(full, early)
    assert np.abs(nr.premultiplied(full) - nr.premultiplied(early)).max() <= 0.1 + 1e-12


@pytest.mark.parametrize("check", nr.CONTRACT_CHECKS, ids=lambda c: c.__name__)
def test_renderer_contract(check):
    # Field == explicit geometry, inputs untouched, background, row 0 on top, bad inputs
    check(shear_warp)


def test_bad_options():
    vol, spacing, origin, tf, cam = nr.small_scene(0)
    persp = Camera(cam.position, cam.focal_point, cam.view_up, image_size=(4, 4))
    with pytest.raises(ValueError, match="camera.projection must be 'parallel'"):
        shear_warp(vol, persp)
    for bad in (0, -2):
        with pytest.raises(ValueError, match="intermediate_scale"):
            shear_warp(vol, cam, intermediate_scale=bad)
    with pytest.raises(TypeError, match="intermediate_scale"):
        shear_warp(vol, cam, intermediate_scale=1.5)
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match="early_termination"):
            shear_warp(vol, cam, early_termination=bad)
