"""vr.contour.qef_vertex: the QEF minimiser of one cell, against a naive NumPy
twin (full SVD, truncated pseudo-inverse) and against known answers."""

from __future__ import annotations

import numpy as np
import pytest

from volvis_ref.contour import qef_vertex


def naive_qef(points, normals, svd_tol=0.1):
    p = np.asarray(points, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(length > 0, n / np.where(length > 0, length, 1.0), 0.0)
    c = p.mean(axis=0)
    b = np.einsum("ij,ij->i", n, p - c)
    u, s, vt = np.linalg.svd(n, full_matrices=False)
    if s[0] == 0:
        return c
    keep = s >= svd_tol * s[0]
    return c + vt[keep].T @ ((u[:, keep].T @ b) / s[keep])


def test_three_planes_meet_at_the_corner():
    rng = np.random.default_rng(1)
    corner = rng.random(3)
    normals = np.eye(3)[rng.permutation(3)] * rng.choice([-1.0, 1.0], (3, 1)) * 3.0
    tangents = np.cross(normals, rng.normal(size=(3, 3)))
    points = corner + 0.2 * tangents          # on the planes, away from the corner
    assert np.allclose(qef_vertex(points, normals), corner, atol=1e-12)


def test_one_plane_gives_the_mass_point():
    rng = np.random.default_rng(2)
    normal = rng.normal(size=3)
    u = np.cross(normal, rng.normal(size=3))
    v = np.cross(normal, u)
    a, b = rng.random((2, 6))
    points = rng.random(3) + a[:, None] * u + b[:, None] * v
    got = qef_vertex(points, np.tile(normal, (6, 1)))
    assert np.allclose(got, points.mean(axis=0), atol=1e-12)


def test_no_plane_at_all_gives_the_mass_point():
    points = np.array([[0.2, 0.4, 0.6], [0.8, 0.0, 0.1]])
    assert np.array_equal(qef_vertex(points, np.zeros((2, 3))), points.mean(axis=0))


@pytest.mark.parametrize("svd_tol", [0.01, 0.1, 0.5])
def test_matches_the_naive_twin(svd_tol):
    rng = np.random.default_rng(3)
    for _ in range(200):
        m = int(rng.integers(1, 12))
        points = rng.random((m, 3))
        normals = rng.normal(size=(m, 3))
        normals[rng.random(m) < 0.2] = 0.0
        if rng.random() < 0.3:                # nearly coplanar: small singular values
            normals = normals[:1] + 1e-3 * rng.normal(size=(m, 3))
        want = naive_qef(points, normals, svd_tol)
        got = qef_vertex(points, normals, svd_tol=svd_tol)
        assert np.allclose(got, want, rtol=0, atol=1e-9), (points, normals)


def test_integer_and_float32_inputs_are_read_in_float64_and_not_modified():
    points = np.array([[0, 1, 2], [3, 1, 0], [1, 1, 1], [2, 0, 3]], dtype=np.int64)
    normals = np.array([[1, 0, 0], [0, 2, 0], [0, 0, 3], [1, 1, 0]], dtype=np.int64)
    before = points.copy(), normals.copy()
    got = qef_vertex(points, normals)
    assert got.dtype == np.float64
    assert np.allclose(got, naive_qef(points, normals), atol=1e-12)
    assert np.array_equal(points, before[0]) and np.array_equal(normals, before[1])
    f32 = qef_vertex(points.astype(np.float32), normals.astype(np.float32))
    assert np.allclose(f32, got, atol=1e-12)


def test_bad_input_names_the_parameter():
    p = np.zeros((3, 3))
    with pytest.raises(ValueError, match="normals"):
        qef_vertex(p, np.zeros((2, 3)))
    with pytest.raises(ValueError, match="points"):
        qef_vertex(np.zeros((0, 3)), np.zeros((0, 3)))
    with pytest.raises(ValueError, match="points"):
        qef_vertex(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="points"):
        qef_vertex([[np.nan, 0, 0]], [[1, 0, 0]])
    with pytest.raises(ValueError, match="svd_tol"):
        qef_vertex(p, np.eye(3), svd_tol=1.5)
