import numpy as np
import pytest

from volvis_ref import datasets
from volvis_ref.registration import apply_transform, nearest_neighbors


@pytest.mark.parametrize("shape", datasets.SCAN_SHAPES)
def test_views_lie_on_the_surface_and_face_the_camera(shape):
    views = datasets.scan_views(shape, n_views=4, points_per_view=2000, rng=1)
    dense = datasets.scan_surface(shape, 300_000, rng=2)
    assert len(views) == 4
    for points, pose in views:
        assert points.shape == (2000, 3) and points.dtype == np.float64
        r = pose[:3, :3]
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) > 0 and np.array_equal(pose[3], [0, 0, 0, 1])
        assert np.all(points[:, 2] > 0)  # in front of the camera
        world = apply_transform(pose, points)
        dist, _ = nearest_neighbors(dense, world)
        assert np.quantile(dist, 0.99) < 0.02
        # the visible side: the camera sees the near half of the object
        camera = pose[:3, 3]
        toward = world - camera
        assert np.median(toward @ (-camera / np.linalg.norm(camera))) < np.linalg.norm(camera)


def test_reproducible_noise_and_outliers():
    a = datasets.scan_views(n_views=2, points_per_view=500, noise=0.01, outliers=0.1, rng=3)
    b = datasets.scan_views(n_views=2, points_per_view=500, noise=0.01, outliers=0.1, rng=3)
    for (pa, ta), (pb, tb) in zip(a, b):
        assert np.array_equal(pa, pb) and np.array_equal(ta, tb)
    clean = datasets.scan_views(n_views=1, points_per_view=2000, rng=4)[0]
    dirty = datasets.scan_views(n_views=1, points_per_view=2000, outliers=0.2, rng=4)[0]
    dense = datasets.scan_surface(n=200_000, rng=5)
    far = nearest_neighbors(dense, apply_transform(dirty[1], dirty[0]))[0] > 0.05
    assert 0.1 < far.mean() <= 0.2
    assert np.array_equal(clean[1], dirty[1])


def test_bad_input():
    with pytest.raises(ValueError, match="shape"):
        datasets.scan_views("cube")
    with pytest.raises(ValueError, match="n_views"):
        datasets.scan_views(n_views=0)
    with pytest.raises(ValueError, match="outliers"):
        datasets.scan_views(outliers=1.0)
    with pytest.raises(ValueError, match="noise"):
        datasets.scan_views(noise=-1)
    with pytest.raises(ValueError, match="distance"):
        datasets.scan_views(distance=1.0)
    with pytest.raises(TypeError, match="points_per_view"):
        datasets.scan_views(points_per_view=10.5)
