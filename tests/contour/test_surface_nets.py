"""surface_nets: naive twin, shared topology with dual contouring, truths, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tests.contour.test_dual_contouring_3d import (
    HI,
    LO,
    H,
    _cube_field,
    _sign_changing_cells,
    box_corners,
    box_mesh,
)
from tests.naive.dual_contouring import naive_surface_nets, naive_triangles
from volvis_ref import datasets
from volvis_ref.contour import dual_contouring, surface_nets
from volvis_ref.mesh import hausdorff


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("smooth", [0, 1, 4])
def test_matches_naive_twin(seed, smooth):
    rng = np.random.default_rng(seed)
    shape = tuple(int(s) for s in rng.integers(2, 8, size=3))
    f = rng.random(shape)
    mask = rng.random(shape) > 0.15 if seed % 2 else None
    geometry = dict(spacing=(0.5, 1.0, 2.0), origin=(0.0, 1.0, -1.0))
    mesh, quads = surface_nets(f, 0.5, mask=mask, smooth=smooth, return_quads=True,
                               **geometry)
    v, q, _ = naive_surface_nets(f, 0.5, mask=mask, smooth=smooth, **geometry)
    np.testing.assert_allclose(mesh.vertices, v, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(quads, q)
    np.testing.assert_array_equal(mesh.faces, naive_triangles(v, q))


@settings(max_examples=25, deadline=None)
@given(f=hnp.arrays(np.float64, st.tuples(st.integers(2, 5), st.integers(2, 5),
                                          st.integers(2, 5)),
                    elements=st.sampled_from([0.0, 1.0, 2.0, np.nan])),
       smooth=st.integers(0, 2))
def test_matches_naive_twin_with_ties_and_nan(f, smooth):
    mesh, quads = surface_nets(f, 1.0, smooth=smooth, return_quads=True)
    v, q, _ = naive_surface_nets(f, 1.0, smooth=smooth)
    np.testing.assert_allclose(mesh.vertices, v, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(quads, q)


def test_same_topology_as_dual_contouring_and_vertices_in_cells():
    rng = np.random.default_rng(3)
    f = rng.random((8, 9, 7))
    spacing, origin = np.array([1.0, 0.5, 2.0]), np.array([0.0, 0.0, 1.0])
    dc = dual_contouring(f, 0.4, spacing=spacing, origin=origin)
    cells = _sign_changing_cells(f, 0.4)
    lo = origin + cells * spacing
    for smooth in (0, 3):
        sn, quads = surface_nets(f, 0.4, spacing=spacing, origin=origin, smooth=smooth,
                                 return_quads=True)
        _, dc_quads = dual_contouring(f, 0.4, spacing=spacing, origin=origin,
                                      return_quads=True)
        np.testing.assert_array_equal(quads, dc_quads)
        assert sn.n_vertices == dc.n_vertices == cells.shape[0]
        assert np.all(sn.vertices >= lo - 1e-12) and np.all(sn.vertices <= lo + spacing + 1e-12)


def test_mass_point_of_a_single_corner():
    f = np.zeros((2, 2, 2))
    f[0, 0, 0] = 1.0
    mesh = surface_nets(f, 0.25)
    np.testing.assert_allclose(mesh.vertices, [[0.25, 0.25, 0.25]])
    assert mesh.n_faces == 0  # border edges make no quads


def test_sphere_and_torus():
    ball = datasets.sphere(shape=(40, 40, 40), radius=0.7, dtype=np.float64)
    for smooth in (0, 2):
        mesh = surface_nets(ball.values, 0.0, spacing=ball.spacing, origin=ball.origin,
                            smooth=smooth)
        assert mesh.is_watertight() and mesh.euler_characteristic() == 2
        assert mesh.area() == pytest.approx(4 * np.pi * 0.49, rel=0.02)
        assert mesh.volume() > 0
    t = datasets.torus(shape=(40, 40, 40), dtype=np.float64)
    mesh = surface_nets(t.values, 0.0, spacing=t.spacing, origin=t.origin)
    assert mesh.is_watertight() and mesh.euler_characteristic() == 0


def test_cube_is_rounded():
    f, grad = _cube_field()
    sn = surface_nets(f, 0.0, spacing=(H, H, H))
    dc = dual_contouring(f, 0.0, gradient=grad, spacing=(H, H, H))
    corners = box_corners(LO, HI)
    miss = np.abs(sn.vertices[:, None] - corners[None]).max(-1).min(0)
    assert miss.min() > 0.1 * H
    assert hausdorff(sn, box_mesh(LO, HI), level=3) > 0.1 * H
    assert hausdorff(dc, box_mesh(LO, HI), level=3) < 1e-9


def test_inputs_not_modified():
    rng = np.random.default_rng(8)
    f = rng.random((5, 6, 7))
    mask = rng.random(f.shape) > 0.1
    copies = [a.copy() for a in (f, mask)]
    surface_nets(f, 0.5, mask=mask, smooth=2)
    for a, b in zip((f, mask), copies):
        np.testing.assert_array_equal(a, b)


def test_bad_input():
    f = np.zeros((3, 3, 3))
    with pytest.raises(ValueError, match="volume must have 3 dimensions"):
        surface_nets(np.zeros((3, 3)), 0.5)
    with pytest.raises(ValueError, match="volume must have 3 dimensions"):
        surface_nets(np.zeros((3, 3, 3, 3)), 0.5)
    with pytest.raises(ValueError, match="at least 2"):
        surface_nets(np.zeros((3, 1, 3)), 0.5)
    with pytest.raises(ValueError, match="volume contains infinite"):
        surface_nets(np.full((2, 2, 2), -np.inf), 0.5)
    with pytest.raises(ValueError, match="level must not be NaN"):
        surface_nets(f, np.nan)
    with pytest.raises(ValueError, match="spacing"):
        surface_nets(f, 0.5, spacing=(1, 1, 1, 1))
    with pytest.raises(ValueError, match="smooth must be >= 0"):
        surface_nets(f, 0.5, smooth=-1)
    with pytest.raises(TypeError, match="smooth must be an integer"):
        surface_nets(f, 0.5, smooth=1.5)
    with pytest.raises(ValueError, match="mask must have the shape"):
        surface_nets(f, 0.5, mask=np.ones((3, 3), dtype=bool))
