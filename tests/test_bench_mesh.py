"""The helpers of ``benchmarks/bench_mesh.py`` (the benchmark itself is not run here)."""

import math

import numpy as np
import pytest

from benchmarks.bench_mesh import (
    TORUS_MAJOR,
    TORUS_MINOR,
    box_points,
    chord_error,
    torus,
    torus_distance,
)
from volvis_ref.mesh import Mesh


def test_torus_is_closed_oriented_outward_with_every_vertex_on_the_torus():
    v, f = torus(48, 24)
    assert v.shape == (48 * 24, 3) and f.shape == (2 * 48 * 24, 3)
    mesh = Mesh(v, f)
    assert mesh.is_watertight() and mesh.is_oriented() and mesh.euler_characteristic() == 0
    assert mesh.volume() == pytest.approx(2 * math.pi**2 * TORUS_MAJOR * TORUS_MINOR**2, rel=0.02)
    assert np.abs(torus_distance(v)).max() < 1e-15


@pytest.mark.parametrize("point, expected", [
    ((0.0, 0.0, 0.0), TORUS_MAJOR - TORUS_MINOR),                       # the centre of the hole
    ((TORUS_MAJOR, 0.0, 0.0), TORUS_MINOR),                             # the tube's axis
    ((0.0, -(TORUS_MAJOR + TORUS_MINOR), 0.0), 0.0),                    # on the outer equator
    ((0.0, 0.0, 1.0), math.hypot(TORUS_MAJOR, 1.0) - TORUS_MINOR),      # above the hole
    ((3.0, 4.0, 0.0), 5.0 - TORUS_MAJOR - TORUS_MINOR),
])
def test_torus_distance_at_known_points(point, expected):
    assert torus_distance(np.array([point]))[0] == pytest.approx(expected, abs=1e-15)


def test_mesh_distance_to_the_torus_is_within_the_chord_error():
    v, f = torus(64, 32)
    points = box_points(v, 3000, seed=0)
    bound = chord_error(v, f, 1.0 / min(TORUS_MINOR, TORUS_MAJOR - TORUS_MINOR))
    err = np.abs(Mesh(v, f).distance(points) - torus_distance(points))
    assert 0.0 < err.max() <= bound < 0.05


def test_box_points_fill_the_grown_box():
    v = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 4.0]])
    p = box_points(v, 5000, grow=0.1, seed=3)
    lo, hi = np.array([-0.1, -0.2, -0.4]), np.array([1.1, 2.2, 4.4])
    assert p.shape == (5000, 3) and np.all(p >= lo) and np.all(p <= hi)
    assert np.all(p.min(axis=0) < lo + 0.01 * (hi - lo))
    assert np.all(p.max(axis=0) > hi - 0.01 * (hi - lo))
    np.testing.assert_array_equal(p, box_points(v, 5000, grow=0.1, seed=3))
