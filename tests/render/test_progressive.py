"""Progressive ray casting: a preview at a fraction of the size and a longer step, then the full
image."""

import numpy as np
import pytest

import volvis_ref as vr
from volvis_ref.render import Camera, ProgressiveRenderer, progressive, raycast, scaled_camera
from volvis_ref.render.progressive import _enlarge


@pytest.fixture(scope="module")
def scene():
    x = np.linspace(-1.0, 1.0, 41)
    g = np.meshgrid(x, x, x, indexing="ij")
    blob = np.exp(-3.0 * ((g[0] - 0.2) ** 2 + g[1] ** 2 + 2.0 * (g[2] + 0.1) ** 2))
    vol = vr.Field(blob.astype(np.float32), spacing=x[1] - x[0], origin=-1.0)
    cam = Camera((0.3, -0.4, -4.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), image_size=(96, 128))
    return vol, cam


def test_preview_then_the_exact_full_image(scene):
    vol, cam = scene
    images = list(progressive(vol, cam, preview_scale=4, preview_step=2.0, step=0.5))
    assert [q for _, q in images] == ["preview", "full"]
    (preview, _), (full, _) = images
    np.testing.assert_array_equal(full, raycast(vol, cam, step=0.5))
    # the preview: the half-resolution volume (2x2x2 block means at the blocks' centres)
    v = vol.values[:40, :40, :40]
    half = sum(v[a::2, b::2, c::2] for a in (0, 1) for b in (0, 1) for c in (0, 1)) / 8
    small = raycast(half, scaled_camera(cam, 4), step=1.0, spacing=2 * vol.spacing,
                    origin=vol.origin + 0.5 * vol.spacing)
    assert small.shape == (24, 32, 4)
    np.testing.assert_allclose(preview, _enlarge(small, (96, 128)), atol=1e-5)
    # same view, coarser: close to the full image on a smooth volume
    assert preview.shape == full.shape
    assert np.mean(np.abs(preview - full)) < 0.05


def test_scaled_camera_keeps_the_view():
    for projection in ("perspective", "parallel"):
        cam = Camera((1.0, 2.0, -5.0), (0.0, 0.5, 0.0), (0.0, 1.0, 0.0), projection=projection,
                     image_size=(90, 121))
        small = scaled_camera(cam, 4)
        assert small.image_size == (23, 31)
        assert small.projection == projection and small.parallel_scale == cam.parallel_scale
        np.testing.assert_allclose(small.direction, cam.direction)
        # the centre of the image looks at the same point
        np.testing.assert_allclose(small.project(np.array([cam.focal_point]))[0],
                                   [(23 - 1) / 2, (31 - 1) / 2], atol=1e-9)
        assert scaled_camera(cam, 1000).image_size == (1, 1)


def test_enlarge_is_bilinear():
    const = np.full((3, 4, 2), 0.25)
    np.testing.assert_allclose(_enlarge(const, (9, 16)), 0.25)
    img = np.random.default_rng(0).random((5, 6, 3))
    np.testing.assert_allclose(_enlarge(img, (5, 6)), img)
    ramp = np.broadcast_to(np.arange(8.0)[None, :, None], (2, 8, 1))
    big = _enlarge(ramp, (2, 32))[0, :, 0]
    inner = big[2:-2]                      # away from the clamped borders: a straight line
    assert np.allclose(np.diff(inner), np.diff(inner)[0])


def test_options_and_bad_input(scene):
    vol, cam = scene
    images = list(progressive(vol, cam, mode="mip", background=(1.0, 1.0, 1.0, 1.0)))
    np.testing.assert_array_equal(images[1][0], raycast(vol, cam, mode="mip",
                                                        background=(1.0, 1.0, 1.0, 1.0)))
    with pytest.raises(ValueError, match="preview_scale"):
        next(progressive(vol, cam, preview_scale=0))
    with pytest.raises(ValueError, match="preview_step"):
        next(progressive(vol, cam, step=1.0, preview_step=0.5))
    with pytest.raises(TypeError, match="camera"):
        next(progressive(vol, "camera"))
    with pytest.raises(TypeError, match="camera"):
        scaled_camera(None, 2)


def test_renderer_reuses_its_half_volume_for_many_views(scene):
    vol, cam = scene
    renderer = ProgressiveRenderer(vol, preview_scale=2, preview_step=1.0)
    assert renderer.coarse.shape == (20, 20, 20)
    before = vol.values.copy()
    for angle in (0.0, 20.0, 40.0):
        a = np.radians(angle)
        moved = Camera((4 * np.sin(a), 0.0, -4 * np.cos(a)), (0, 0, 0), (0, 1, 0),
                       image_size=(32, 40))
        (p, q1), (f, q2) = list(renderer.frames(moved))
        assert (q1, q2) == ("preview", "full") and p.shape == f.shape == (32, 40, 4)
        np.testing.assert_array_equal(f, raycast(vol, moved, step=0.5))
        assert np.mean(np.abs(p - f)) < 0.06
    np.testing.assert_array_equal(vol.values, before)
    tiny = ProgressiveRenderer(np.random.default_rng(0).random((3, 5, 6)))
    assert tiny.coarse.shape == (3, 5, 6)        # too small to halve: used as it is
    with pytest.raises(TypeError, match="camera"):
        ProgressiveRenderer(vol, camera=cam)
