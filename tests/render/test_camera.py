"""Camera: frame, rays through pixel centres, projection, ray-box intersection, bad input."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.naive.render import naive_intersect_box, naive_rays
from volvis_ref.render import Camera, intersect_box


def _random_camera(rng, projection, size=(5, 7)):
    pos = rng.normal(size=3) * 10
    focal = rng.normal(size=3)
    up = rng.normal(size=3)
    return Camera(pos, focal, up, projection=projection, view_angle=rng.uniform(10, 120),
                  image_size=size)


@pytest.mark.parametrize("projection", ["perspective", "parallel"])
def test_frame_is_orthonormal_and_right_handed(projection):
    cam = _random_camera(np.random.default_rng(1), projection)
    frame = np.stack([cam.right, cam.up, -cam.direction])
    np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(frame) == pytest.approx(1.0)
    assert cam.up @ cam.view_up > 0
    np.testing.assert_allclose(cam.direction * cam.distance, cam.focal_point - cam.position,
                               atol=1e-12)


@pytest.mark.parametrize("projection", ["perspective", "parallel"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rays_match_naive(projection, seed):
    cam = _random_camera(np.random.default_rng(seed), projection, size=(4, 9))
    o, d = cam.rays()
    no, nd = naive_rays(cam)
    assert o.shape == d.shape == (36, 3)
    np.testing.assert_allclose(o, no, atol=1e-12)
    np.testing.assert_allclose(d, nd, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-14)


@pytest.mark.parametrize("projection", ["perspective", "parallel"])
def test_project_inverts_rays(projection):
    cam = _random_camera(np.random.default_rng(3), projection, size=(6, 8))
    o, d = cam.rays()
    pix = cam.project(o + 7.0 * d)
    rows, cols = np.divmod(np.arange(48), 8)
    np.testing.assert_allclose(pix, np.stack([rows, cols], axis=1).astype(float), atol=1e-9)


def test_known_perspective_projection():
    # looking along +axis 2, up = axis 0, so right = axis 1; 90 degrees: half height 1 at depth 1
    cam = Camera((0.0, 0.0, -10.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), view_angle=90.0,
                 image_size=(100, 200))
    np.testing.assert_allclose(cam.right, [0, 1, 0])
    np.testing.assert_allclose(cam.up, [1, 0, 0])
    pts = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [0.0, -5.0, 0.0], [10.0, 20.0, 10.0]])
    # row = (1 - y / 1) * 50 - 0.5 with y = axis0 / depth, col = (x / 2 + 1) * 100 - 0.5
    want = np.array([[49.5, 99.5], [24.5, 99.5], [49.5, 74.5], [49.5 - 25.0, 99.5 + 50.0]])
    np.testing.assert_allclose(cam.project(pts), want, atol=1e-12)
    assert np.isnan(cam.project(np.array([[0.0, 0.0, -20.0]]))).all()
    np.testing.assert_allclose(cam.depth(pts), [10.0, 10.0, 10.0, 20.0])


def test_row_zero_is_at_the_top():
    cam = Camera((0.0, 0.0, -10.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), image_size=(10, 10))
    o, d = cam.rays()
    d = d.reshape(10, 10, 3)
    assert d[0, 5, 0] > 0 > d[-1, 5, 0]  # up (axis 0) at the top rows
    assert d[5, 0, 1] < 0 < d[5, -1, 1]  # right (axis 1) at the last columns


def test_parallel_default_scale_matches_perspective_at_focal_plane():
    per = Camera((0.0, 0.0, -10.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), view_angle=40.0)
    par = Camera((0.0, 0.0, -10.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), view_angle=40.0,
                 projection="parallel")
    assert par.parallel_scale == pytest.approx(10 * math.tan(math.radians(20)))
    pts = np.array([[1.0, 2.0, 0.0], [-3.0, 0.5, 0.0]])
    np.testing.assert_allclose(par.project(pts), per.project(pts), atol=1e-9)


def test_parallel_rays_are_parallel_and_start_on_the_plane():
    cam = Camera((1.0, 2.0, 3.0), (4.0, 2.0, 3.0), (0.0, 0.0, 1.0), projection="parallel",
                 parallel_scale=2.0, image_size=(4, 6))
    o, d = cam.rays()
    np.testing.assert_allclose(d, np.tile([1.0, 0.0, 0.0], (24, 1)))
    np.testing.assert_allclose(o[:, 0], 1.0)
    # the image spans 2 * parallel_scale vertically (axis 2 here) and 1.5 times that across
    assert o[:, 2].max() - o[:, 2].min() == pytest.approx(4.0 - 1.0)
    assert o[:, 1].max() - o[:, 1].min() == pytest.approx(6.0 - 1.0)


def test_repr_and_shape():
    cam = Camera((0, 0, 5), (0, 0, 0), (0, 1, 0), image_size=(3, 4))
    assert cam.shape == (3, 4)
    assert "perspective" in repr(cam)


# --------------------------------------------------------------------------- box


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_intersect_box_matches_naive(seed):
    rng = np.random.default_rng(seed)
    o = rng.normal(size=(20, 3)) * 4
    d = rng.normal(size=(20, 3))
    d[rng.random((20, 3)) < 0.2] = 0.0
    d[np.all(d == 0, axis=1), 0] = 1.0
    lo = rng.normal(size=3)
    hi = lo + rng.uniform(0, 3, size=3)
    tn, tf = intersect_box(o, d, lo, hi)
    for p in range(20):
        a, b = naive_intersect_box(o[p], d[p], lo, hi)
        assert tn[p] == pytest.approx(a, abs=1e-12) and tf[p] == pytest.approx(b, abs=1e-12)
        if a <= b:  # the entry and exit points are on the box
            for t in (a, b):
                x = o[p] + t * d[p]
                assert np.all(x >= lo - 1e-9) and np.all(x <= hi + 1e-9)


def test_intersect_box_axis_parallel_and_grazing():
    o = np.array([[-1.0, 0.0, 0.5], [-1.0, 1.0, 1.0], [-1.0, 1.5, 0.5], [2.0, 0.5, 0.5]])
    d = np.array([[1.0, 0.0, 0.0]] * 3 + [[1.0, 0.0, 0.0]])
    tn, tf = intersect_box(o, d, [0, 0, 0], [1, 1, 1])
    np.testing.assert_array_equal(tn, [1.0, 1.0, np.inf, -2.0])
    np.testing.assert_array_equal(tf, [2.0, 2.0, -np.inf, -1.0])


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("kwargs, name", [
    (dict(position=(0, 0, 0), focal_point=(0, 0, 0)), "focal_point"),
    (dict(view_up=(0, 0, 2)), "view_up"),
    (dict(view_up=(0, 0, 0)), "view_up"),
    (dict(view_angle=0.0), "view_angle"),
    (dict(view_angle=-5.0), "view_angle"),
    (dict(view_angle=180.0), "view_angle"),
    (dict(parallel_scale=0.0, projection="parallel"), "parallel_scale"),
    (dict(parallel_scale=-1.0), "parallel_scale"),
    (dict(image_size=(0, 4)), "image_size"),
    (dict(image_size=(4, -1)), "image_size"),
    (dict(image_size=(4, 4, 4)), "image_size"),
    (dict(projection="fisheye"), "projection"),
    (dict(position=(0, 0, np.nan)), "position"),
    (dict(focal_point=(0, 0)), "focal_point"),
])
def test_bad_camera(kwargs, name):
    args = dict(position=(0, 0, 5), focal_point=(0, 0, 0), view_up=(0, 1, 0))
    args.update(kwargs)
    pos, foc, up = args.pop("position"), args.pop("focal_point"), args.pop("view_up")
    with pytest.raises(ValueError, match=name):
        Camera(pos, foc, up, **args)


def test_bad_types():
    with pytest.raises(TypeError, match="image_size"):
        Camera((0, 0, 5), (0, 0, 0), (0, 1, 0), image_size=(4.5, 4))
    with pytest.raises(TypeError, match="view_angle"):
        Camera((0, 0, 5), (0, 0, 0), (0, 1, 0), view_angle="wide")
    with pytest.raises(TypeError, match="position"):
        Camera("here", (0, 0, 0), (0, 1, 0))


def test_bad_intersect_box():
    o = np.zeros((2, 3))
    d = np.ones((2, 3))
    with pytest.raises(ValueError, match="origins and directions"):
        intersect_box(o, d[:1], [0, 0, 0], [1, 1, 1])
    with pytest.raises(ValueError, match="directions"):
        intersect_box(o, np.zeros((2, 3)), [0, 0, 0], [1, 1, 1])
    with pytest.raises(ValueError, match="hi"):
        intersect_box(o, d, [0, 0, 0], [1, -1, 1])
    with pytest.raises(ValueError, match="origins"):
        intersect_box(np.zeros((2, 2)), d, [0, 0, 0], [1, 1, 1])
    with pytest.raises(ValueError, match="directions"):
        intersect_box(o, np.full((2, 3), np.nan), [0, 0, 0], [1, 1, 1])


def test_inputs_not_modified():
    pos = np.array([0.0, 0.0, 5.0])
    foc = np.zeros(3)
    up = np.array([0.0, 2.0, 0.0])
    cam = Camera(pos, foc, up)
    assert pos.tolist() == [0, 0, 5] and up.tolist() == [0, 2, 0]
    pos[0] = 100.0  # the camera keeps its own copy
    assert cam.position[0] == 0.0
    with pytest.raises(ValueError):
        cam.position[0] = 1.0
    o = np.zeros((1, 3))
    d = np.ones((1, 3))
    intersect_box(o, d, [0, 0, 0], [1, 1, 1])
    assert o.tolist() == [[0, 0, 0]] and d.tolist() == [[1, 1, 1]]
