import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.naive.registration import naive_rigid_transform
from tests.registration.cases import random_transform
from volvis_ref.registration import (
    apply_transform,
    compose,
    invert_transform,
    rigid_transform,
    rotation_about,
    rotation_angle,
    transform_error,
)


def _is_rotation(r):
    return np.allclose(r.T @ r, np.eye(3), atol=1e-12) and np.linalg.det(r) > 0


@pytest.mark.parametrize("seed", range(5))
def test_recovers_known_transform_with_noise(seed):
    rng = np.random.default_rng(seed)
    src = rng.uniform(-1, 1, (2000, 3))  # object size ~ 3.5
    truth = random_transform(rng)
    dst = apply_transform(truth, src) + rng.normal(0, 0.002, src.shape)
    est = rigid_transform(src, dst)
    angle, dist = transform_error(est, truth)
    assert angle < 0.05 and dist < 1e-3 * 3.5
    assert np.array_equal(est[3], [0, 0, 0, 1]) and _is_rotation(est[:3, :3])


def test_exact_recovery_without_noise():
    rng = np.random.default_rng(1)
    src = rng.normal(size=(10, 3))
    truth = random_transform(rng)
    est = rigid_transform(src, apply_transform(truth, src))
    np.testing.assert_allclose(est, truth, atol=1e-12)


def test_never_a_reflection():
    rng = np.random.default_rng(2)
    src = rng.normal(size=(50, 3))
    mirrored = src * np.array([1.0, 1.0, -1.0])  # the best orthogonal map is a reflection
    est = rigid_transform(src, mirrored)
    assert _is_rotation(est[:3, :3])
    # Planar points: the reflection and a rotation fit equally; a rotation is returned.
    planar = src.copy()
    planar[:, 2] = 0
    est = rigid_transform(planar, planar * np.array([1.0, -1.0, 1.0]))
    assert _is_rotation(est[:3, :3])


def test_three_points_minimum():
    src = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    truth = rotation_about([1, 1, 0], 40, translation=[1, 2, 3])
    np.testing.assert_allclose(rigid_transform(src, apply_transform(truth, src)), truth,
                               atol=1e-12)


def test_weights_select_points():
    rng = np.random.default_rng(3)
    src = rng.normal(size=(30, 3))
    truth = random_transform(rng)
    dst = apply_transform(truth, src)
    dst[20:] += 5.0  # garbage with zero weight
    w = np.r_[np.ones(20), np.zeros(10)]
    np.testing.assert_allclose(rigid_transform(src, dst, weights=w), truth, atol=1e-10)
    # integer weights = repeated points
    w2 = rng.integers(1, 4, 20)
    rep = np.repeat(np.arange(20), w2)
    noisy = dst[:20] + rng.normal(0, 0.05, (20, 3))
    np.testing.assert_allclose(rigid_transform(src[:20], noisy, weights=w2),
                               rigid_transform(src[rep], noisy[rep]), atol=1e-10)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 40), noise=st.floats(0, 0.5))
def test_matches_horn_quaternions(seed, n, noise):
    rng = np.random.default_rng(seed)
    src = rng.normal(size=(n, 3))
    dst = apply_transform(random_transform(rng), src) + rng.normal(0, noise, (n, 3)) * (noise > 0)
    w = rng.uniform(0.1, 2.0, n)
    s = np.linalg.svd(src - src.mean(0), compute_uv=False)
    if s[1] < 1e-3 * s[0]:
        return
    ours = rigid_transform(src, dst, weights=w)
    horn = naive_rigid_transform(src, dst, w)
    # Both minimise the same objective; compare the objective (unique unless degenerate).
    def cost(t):
        return float(np.sum(w * np.sum((apply_transform(t, src) - dst) ** 2, axis=1)))
    assert cost(ours) <= cost(horn) * (1 + 1e-9) + 1e-12
    if s[2] > 1e-2 * s[0]:
        np.testing.assert_allclose(ours, horn, atol=1e-6)


def test_inputs_not_modified():
    rng = np.random.default_rng(4)
    src, dst, w = rng.normal(size=(8, 3)), rng.normal(size=(8, 3)), rng.random(8) + 0.1
    copies = [a.copy() for a in (src, dst, w)]
    rigid_transform(src, dst, weights=w)
    for a, c in zip((src, dst, w), copies):
        assert np.array_equal(a, c)


@pytest.mark.parametrize("src,dst,match", [
    (np.zeros((2, 3)), np.zeros((2, 3)), "at least 3"),
    (np.zeros((4, 3)), np.zeros((5, 3)), "same shape"),
    (np.zeros((4, 2)), np.zeros((4, 2)), r"\(n, 3\)"),
    (np.zeros(12), np.zeros(12), r"\(n, 3\)"),
    (np.array([[0.0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]]),
     np.random.default_rng(0).normal(size=(4, 3)), "collinear"),
    (np.ones((4, 3)), np.ones((4, 3)), "collinear"),
    (np.array([[np.nan, 0, 0], [1, 0, 0], [0, 1, 0]]), np.eye(3), "NaN"),
    (np.eye(3), np.array([[np.inf, 0, 0], [1, 0, 0], [0, 1, 0]]), "NaN or infinite"),
])
def test_bad_input(src, dst, match):
    with pytest.raises(ValueError, match=match):
        rigid_transform(src, dst)


def test_bad_weights_and_types():
    p = np.eye(3)
    with pytest.raises(ValueError, match="weights"):
        rigid_transform(p, p, weights=[1, 1])
    with pytest.raises(ValueError, match="non-negative"):
        rigid_transform(p, p, weights=[1, -1, 1])
    with pytest.raises(ValueError, match="3 positive"):
        rigid_transform(p, p, weights=[1, 0, 1])
    with pytest.raises(TypeError, match="source"):
        rigid_transform("abc", p)
    with pytest.raises(TypeError, match="target"):
        rigid_transform(p, np.array([["a"] * 3] * 3))


def test_helpers_compose_and_invert():
    rng = np.random.default_rng(5)
    a, b = random_transform(rng), random_transform(rng)
    p = rng.normal(size=(5, 3))
    np.testing.assert_allclose(apply_transform(compose(a, b), p),
                               apply_transform(a, apply_transform(b, p)), atol=1e-12)
    np.testing.assert_allclose(compose(a, invert_transform(a)), np.eye(4), atol=1e-12)
    assert rotation_angle(rotation_about([0, 0, 1], 33.0)) == pytest.approx(33.0)
    assert transform_error(a, a) == pytest.approx((0.0, 0.0), abs=1e-6)
    with pytest.raises(ValueError, match="rigid"):
        invert_transform(np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match=r"\(4, 4\)"):
        apply_transform(np.eye(3), p)
    with pytest.raises(ValueError, match="zero vector"):
        rotation_about([0, 0, 0], 10)


@pytest.mark.parametrize("degrees", [1e-9, 1e-6, 1e-3, 0.5, 45.0, 90.0, 179.0, 179.9999,
                                     180.0 - 1e-7])
def test_rotation_angle_is_exact_for_tiny_and_near_half_turns(degrees):
    """Rodrigues' matrix about a tilted axis, built from the angle itself: the angle comes back
    to 1e-9 relative, where arccos of the trace alone returned 0 for 1e-6 degrees."""
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    theta = np.radians(degrees)
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    r = np.eye(3) + np.sin(theta) * k + (1.0 - np.cos(theta)) * (k @ k)
    assert rotation_angle(r) == pytest.approx(degrees, rel=1e-9)
    assert rotation_angle(np.eye(3)) == 0.0
