"""volvis_ref.render.splat: the footprint's integrals, one voxel, the naive twin, the ray caster."""

import math

import numpy as np
import pytest
from scipy import integrate

from tests.naive import renderers as nr
from volvis_ref.render import Camera
from volvis_ref.render.splat import footprint_table, splat
from volvis_ref.render.transfer import TransferFunction1D

RED = [1.0, 0.0, 0.0]
# value 1: red, opacity 0.8 per unit length; value 0: transparent
TF = TransferFunction1D([0.0, 1.0], [[0, 0, 1], RED], [0.0, 0.8])


def _kernel(r2, radius):
    """The unnormalised truncated Gaussian of the module docs at squared radius ``r2``."""
    s = radius / 3.0
    return max(math.exp(-r2 / (2 * s * s)) - math.exp(-radius ** 2 / (2 * s * s)), 0.0)


@pytest.mark.parametrize("radius", [1.0, 2.0, 3.5])
def test_footprint_table_is_the_normalised_line_integral_of_the_kernel(radius):
    table = footprint_table(radius, 257)
    norm = integrate.quad(lambda r: 4 * math.pi * r * r * _kernel(r * r, radius), 0, radius)[0]
    for m in (0, 40, 128, 200):
        q = m * radius ** 2 / 256
        half = math.sqrt(radius ** 2 - q)
        line = integrate.quad(lambda t: _kernel(q + t * t, radius), -half, half)[0] / norm
        assert table[m] == pytest.approx(line, rel=1e-9, abs=1e-12)
    assert table[-1] == 0.0
    # over the plane (2 pi r dr = pi dq) the footprint integrates to the kernel's integral: 1
    area = math.pi * np.trapezoid(table, np.linspace(0.0, radius ** 2, 257))
    assert area == pytest.approx(1.0, abs=2e-4)


@pytest.mark.parametrize("spacing", [(1.0, 1.0, 1.0), (0.5, 1.0, 2.0)])
def test_one_voxel_splats_its_closed_form_footprint(spacing):
    sp = np.array(spacing)
    vol = np.zeros((5, 5, 5))
    vol[2, 2, 2] = 1.0
    centre = 2 * sp
    cam = Camera(centre - (10.0, 0, 0), centre, (0.0, 1.0, 0.0), projection="parallel",
                 parallel_scale=3.0, image_size=(15, 15))
    img = splat(vol, cam, transfer_function=TF, spacing=sp)
    sigma = -math.log(0.2)                    # extinction of opacity 0.8 per unit length
    origins, _ = cam.rays()
    for p in range(15 * 15):
        off = (origins[p] - centre) / sp       # index-space offset, perpendicular to axis 0
        q = off[1] ** 2 + off[2] ** 2
        expected = 1.0 - math.exp(-sigma * nr.naive_footprint(q, 2.0) * sp[0])
        assert img.reshape(-1, 4)[p, 3] == pytest.approx(expected, rel=1e-4, abs=1e-7)
    assert img[7, 7, 3] > 0.2
    np.testing.assert_allclose(img[img[..., 3] > 0, :3], np.broadcast_to(RED, (
        int((img[..., 3] > 0).sum()), 3)), atol=1e-12)


def test_constant_volume_splats_to_its_thickness():
    # kernels sum to 1 (within 0.8 %), every voxel is a cell of material: thickness n * spacing
    n = 16
    vol = np.full((n, n, n), 0.5)
    tf = TransferFunction1D([0.0, 1.0], [RED, RED], [0.04, 0.04], reference_step=1.0)
    c = (n - 1) / 2
    cam = Camera((-30.0, c, c), (c, c, c), (0.0, 1.0, 0.0), projection="parallel",
                 parallel_scale=2.0, image_size=(8, 8))
    img = splat(vol, cam, transfer_function=tf)
    depth = -np.log1p(-img[..., 3])
    np.testing.assert_allclose(depth, -math.log(0.96) * n, rtol=0.01)


def test_voxels_are_composited_back_to_front():
    vol = np.zeros((9, 3, 3))
    vol[2, 1, 1] = 0.5                          # near: purple, opacity 0.4
    vol[6, 1, 1] = 1.0                          # far: red, opacity 0.8
    cam = Camera((-20.0, 1.0, 1.0), (1.0, 1.0, 1.0), (0.0, 1.0, 0.0), projection="parallel",
                 parallel_scale=1.5, image_size=(3, 3))
    img = splat(vol, cam, transfer_function=TF)
    a_near = 1 - math.exp(math.log(0.6) * nr.naive_footprint(0.0, 2.0))
    a_far = 1 - math.exp(math.log(0.2) * nr.naive_footprint(0.0, 2.0))
    color = a_near * np.array([0.5, 0, 0.5]) + (1 - a_near) * a_far * np.array(RED)
    alpha = a_near + (1 - a_near) * a_far
    np.testing.assert_allclose(img[1, 1, 3], alpha, rtol=1e-6)
    np.testing.assert_allclose(img[1, 1, :3], color / alpha, rtol=1e-6)


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("radius", [1.5, 2.0])
def test_matches_naive_twin(seed, radius):
    vol, spacing, origin, tf, cam = nr.small_scene(seed)
    # a fine footprint table: what is left is its linear interpolation, below 1e-7
    ours = splat(vol, cam, transfer_function=tf, spacing=spacing, origin=origin, radius=radius,
                 footprint_size=1 << 14)
    naive = nr.naive_splat(vol, cam, tf, spacing, origin, radius=radius)
    assert ours[..., 3].max() > 0.3
    np.testing.assert_allclose(ours, naive, atol=1e-7)


def test_skipping_transparent_voxels_changes_nothing():
    vol, spacing, origin, tf = nr.blob_scene(20)
    tf = TransferFunction1D([0.0, 0.3, 1.0], [[0, 0, 0], [1, 0, 0], [1, 1, 0]], [0.0, 0.0, 0.5],
                            reference_step=0.1)
    cam = nr.blob_cameras((20, 20))["oblique"]
    a = splat(vol, cam, transfer_function=tf, spacing=spacing, origin=origin)
    b = splat(vol, cam, transfer_function=tf, spacing=spacing, origin=origin,
              skip_transparent=False)
    assert a[..., 3].max() > 0.3
    np.testing.assert_array_equal(a, b)


# Measured mean |premultiplied RGB| differences from raycast (64^3 blob, 64 x 64):
# 0.00088 along an axis, 0.00105 oblique, 0.00093 perspective (radius 2).
@pytest.mark.parametrize("view", ["axis", "oblique", "perspective"])
@pytest.mark.parametrize("radius", [2.0, 3.0])
def test_close_to_the_ray_caster_on_a_smooth_blob(view, radius):
    nr.check_close_to_raycast(splat, view, 0.003, alpha_bound=0.006, radius=radius)


@pytest.mark.parametrize("check", nr.CONTRACT_CHECKS, ids=lambda c: c.__name__)
def test_renderer_contract(check):
    # Field == explicit geometry, inputs untouched, background, row 0 on top, bad inputs
    check(splat)


@pytest.mark.parametrize("options, error, name", [
    ({"radius": 0.5}, ValueError, "radius"),
    ({"radius": -1.0}, ValueError, "radius"),
    ({"radius": math.nan}, ValueError, "radius"),
    ({"radius": "wide"}, TypeError, "radius"),
    ({"footprint_size": 1}, ValueError, "footprint_size"),
    ({"footprint_size": 2.0}, TypeError, "footprint_size"),
    ({"skip_transparent": "yes"}, TypeError, "skip_transparent"),
])
def test_bad_options(options, error, name):
    vol, spacing, origin, tf, cam = nr.small_scene(0)
    with pytest.raises(error, match=name):
        splat(vol, cam, **options)


def test_bad_footprint_table_arguments():
    with pytest.raises(ValueError, match="radius"):
        footprint_table(0.0)
    with pytest.raises(ValueError, match="size"):
        footprint_table(2.0, 1)
