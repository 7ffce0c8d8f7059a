"""dual_contouring in 3D: naive twin, closed surfaces, sharp features, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tests.naive.dual_contouring import naive_dual_contouring, naive_triangles
from volvis_ref import datasets
from volvis_ref.contour import dual_contouring
from volvis_ref.mesh import Mesh, hausdorff


# ----------------------------------------------------------------- shapes
def box_sdf(p, lo, hi):
    """Exact signed distance (negative inside) to the box [lo, hi]."""
    c, a = (lo + hi) / 2, (hi - lo) / 2
    d = np.abs(p - c) - a
    return np.linalg.norm(np.maximum(d, 0), axis=-1) + np.minimum(d.max(-1), 0)


def box_sdf_gradient(p, lo, hi):
    c, a = (lo + hi) / 2, (hi - lo) / 2
    d = np.abs(p - c) - a
    dp = np.maximum(d, 0)
    norm = np.linalg.norm(dp, axis=-1, keepdims=True)
    outside = dp / np.where(norm > 0, norm, 1.0)
    inside = np.zeros_like(p)
    np.put_along_axis(inside, d.argmax(-1)[..., None], 1.0, -1)
    return np.where((d > 0).any(-1, keepdims=True), outside, inside) * np.sign(p - c)


def box_corners(lo, hi):
    return np.array([[(lo, hi)[s][0], (lo, hi)[t][1], (lo, hi)[u][2]]
                     for s in (0, 1) for t in (0, 1) for u in (0, 1)])


def box_mesh(lo, hi):
    """The box's surface as 12 outward triangles."""
    v = box_corners(lo, hi)  # corner index 4 s + 2 t + u
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4),
             (1, 5, 7, 3)]
    faces = [tri for a, b, c, d in quads for tri in ((a, b, c), (a, c, d))]
    return Mesh(v, faces)


H = 1.0 / 8
# faces a quarter cell beyond grid planes, the same on every side, so that the
# linearly interpolated crossings of the exact distance lie on the faces
LO = (np.array([4, 5, 3]) - 0.25) * H
HI = (np.array([15, 13, 16]) + 0.25) * H


def _grid(n):
    x = np.arange(n) * H
    return np.stack(np.meshgrid(x, x, x, indexing="ij"), -1)


def _cube_field():
    p = _grid(20)
    return -box_sdf(p, LO, HI), lambda q: -box_sdf_gradient(q, LO, HI)


def _sign_changing_cells(f, level):
    c = np.stack([f[i:f.shape[0] - 1 + i, j:f.shape[1] - 1 + j, k:f.shape[2] - 1 + k]
                  for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    pos = (c >= level).sum(0)
    return np.argwhere((pos > 0) & (pos < 8) & ~np.isnan(c).any(0))


# -------------------------------------------------------------- naive twin
GRADIENTS = ["central", "array", "callable"]


def _gradient(kind, shape, rng):
    if kind == "array":
        return rng.normal(size=shape + (3,))
    if kind == "callable":
        return lambda p: np.stack([np.sin(3 * p[:, 0]), np.cos(2 * p[:, 1]) + 0.5,
                                   p[:, 2] - 1.0], axis=1)
    return None


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("kind", GRADIENTS)
@pytest.mark.parametrize("with_mask", [False, True])
def test_matches_naive_twin(seed, kind, with_mask):
    rng = np.random.default_rng(seed)
    shape = tuple(int(s) for s in rng.integers(2, 8, size=3))
    f = rng.random(shape)
    mask = rng.random(shape) > 0.15 if with_mask else None
    g = _gradient(kind, shape, rng)
    geometry = dict(spacing=(1.0, 2.0, 0.5), origin=(1.0, -2.0, 3.0))
    mesh, quads = dual_contouring(f, 0.5, gradient=g, mask=mask, return_quads=True, **geometry)
    v, q, _ = naive_dual_contouring(f, 0.5, gradient=g, mask=mask, **geometry)
    np.testing.assert_allclose(mesh.vertices, v, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(quads, q)
    np.testing.assert_array_equal(mesh.faces, naive_triangles(v, q))


@settings(max_examples=30, deadline=None)
@given(f=hnp.arrays(np.float64, st.tuples(st.integers(2, 5), st.integers(2, 5),
                                          st.integers(2, 5)),
                    elements=st.sampled_from([0.0, 1.0, 2.0, 0.25, np.nan])),
       svd_tol=st.sampled_from([0.05, 0.5]))
def test_matches_naive_twin_with_ties_and_nan(f, svd_tol):
    mesh, quads = dual_contouring(f, 1.0, svd_tol=svd_tol, return_quads=True)
    v, q, _ = naive_dual_contouring(f, 1.0, svd_tol=svd_tol)
    np.testing.assert_allclose(mesh.vertices, v, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(quads, q)


# ------------------------------------------------------------------ truths
@pytest.fixture(scope="module")
def ball():
    return datasets.sphere(shape=(40, 40, 40), radius=0.7, dtype=np.float64)


def test_sphere_is_a_closed_outward_manifold_of_the_right_size(ball):
    mesh = dual_contouring(ball.values, 0.0, spacing=ball.spacing, origin=ball.origin)
    assert mesh.is_watertight() and mesh.is_oriented()
    assert mesh.euler_characteristic() == 2 and mesh.n_components() == 1
    r = 0.7
    assert mesh.area() == pytest.approx(4 * np.pi * r ** 2, rel=0.01)
    assert mesh.volume() == pytest.approx(4 / 3 * np.pi * r ** 3, rel=0.01)
    radius = np.linalg.norm(mesh.vertices, axis=1)
    assert np.abs(radius - r).max() < 0.1 * ball.spacing[0]


def test_orientation_faces_lower_values(ball):
    out = dual_contouring(ball.values, 0.0, spacing=ball.spacing, origin=ball.origin)
    inv = dual_contouring(-ball.values, 0.0, spacing=ball.spacing, origin=ball.origin)
    assert out.volume() > 0 and inv.volume() < 0
    # face normals point away from the centre, along the decreasing field
    tri = out.vertices[out.faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(np.einsum("ij,ij->i", normal, tri.mean(1)) > 0)


def test_torus_has_euler_characteristic_zero():
    t = datasets.torus(shape=(40, 40, 40), dtype=np.float64)
    mesh = dual_contouring(t.values, 0.0, spacing=t.spacing, origin=t.origin)
    assert mesh.is_watertight() and mesh.euler_characteristic() == 0
    assert mesh.volume() == pytest.approx(2 * np.pi ** 2 * 0.6 * 0.25 ** 2, rel=0.02)


def test_every_vertex_is_in_its_cell():
    rng = np.random.default_rng(4)
    f = rng.random((9, 8, 7))
    spacing, origin = np.array([0.5, 1.0, 2.0]), np.array([1.0, 0.0, -1.0])
    g = rng.normal(size=f.shape + (3,)) * 10
    mesh = dual_contouring(f, 0.5, gradient=g, spacing=spacing, origin=origin, svd_tol=0.01)
    cells = _sign_changing_cells(f, 0.5)
    assert mesh.n_vertices == cells.shape[0]
    lo = origin + cells * spacing
    assert np.all(mesh.vertices >= lo) and np.all(mesh.vertices <= lo + spacing)


def test_one_quad_per_bipolar_edge_away_from_the_border():
    rng = np.random.default_rng(5)
    f = rng.random((7, 8, 9))
    _, quads = dual_contouring(f, 0.5, return_quads=True)
    pos = f >= 0.5
    interior = 0
    for a in range(3):
        d = pos.take(range(1, f.shape[a]), axis=a) != pos.take(range(f.shape[a] - 1), axis=a)
        inner = [slice(None)] * 3
        for b in range(3):
            if b != a:
                inner[b] = slice(1, f.shape[b] - 1)
        interior += int(d[tuple(inner)].sum())
    assert quads.shape == (interior, 4)
    # triangles: two per quad, along the shorter diagonal, orientation kept
    mesh = dual_contouring(f, 0.5)
    assert mesh.n_faces == 2 * interior


def test_cube_corners_and_faces_are_exact_with_exact_normals():
    f, grad = _cube_field()
    mesh = dual_contouring(f, 0.0, gradient=grad, spacing=(H, H, H))
    assert mesh.is_watertight() and mesh.euler_characteristic() == 2
    corners = box_corners(LO, HI)
    nearest = np.abs(mesh.vertices[:, None] - corners[None]).max(-1).min(0)
    assert nearest.max() < 1e-6
    assert hausdorff(mesh, box_mesh(LO, HI), level=3) < 1e-9
    assert mesh.volume() == pytest.approx(np.prod(HI - LO), rel=1e-12)


def test_cube_with_sampled_gradients_is_close_but_not_exact():
    # gradients sampled on the grid (or central differences) are wrong near the
    # edges of the box, so corners move by a fraction of a cell
    f, _ = _cube_field()
    for grad in (None, -box_sdf_gradient(_grid(20), LO, HI)):
        mesh = dual_contouring(f, 0.0, gradient=grad, spacing=(H, H, H))
        d = hausdorff(mesh, box_mesh(LO, HI), level=3)
        assert 1e-6 < d < 0.5 * H


def test_union_of_boxes_keeps_convex_and_concave_features():
    lo2 = (np.array([11, 9, 10]) - 0.25) * H
    hi2 = (np.array([19, 18, 20]) + 0.25) * H
    p = _grid(24)

    def field(q):
        return -np.minimum(box_sdf(q, LO, HI), box_sdf(q, lo2, hi2))

    def grad(q):
        first = box_sdf(q, LO, HI) <= box_sdf(q, lo2, hi2)
        return -np.where(first[:, None], box_sdf_gradient(q, LO, HI),
                         box_sdf_gradient(q, lo2, hi2))

    f = field(p)
    mesh = dual_contouring(f, 0.0, gradient=grad, spacing=(H, H, H))
    assert mesh.is_watertight() and mesh.euler_characteristic() == 2
    # every vertex on the surface, edges and corners included
    assert np.abs(field(mesh.vertices)).max() < 1e-9
    corners = np.concatenate([box_corners(LO, HI), box_corners(lo2, hi2)])
    on_surface = corners[np.abs(field(corners)) < 1e-12]
    assert on_surface.shape[0] >= 12
    nearest = np.abs(mesh.vertices[:, None] - on_surface[None]).max(-1).min(0)
    assert nearest.max() < 1e-6


def test_ambiguous_cell_gives_a_non_manifold_vertex():
    # two blobs touching a cell at opposite corners: marching cubes may separate
    # them, dual contouring gives that cell one vertex shared by both surfaces
    f = np.zeros((4, 4, 4))
    f[1, 1, 1] = f[2, 2, 2] = 1.0
    mesh = dual_contouring(f, 0.5)
    assert mesh.n_vertices == 15  # 8 + 8 cells, one shared
    assert mesh.is_edge_manifold() and mesh.is_oriented()
    assert not mesh.is_manifold()
    assert mesh.n_components() == 1 and mesh.euler_characteristic() == 3


def test_spacing_and_origin_map_vertices():
    rng = np.random.default_rng(6)
    f = rng.random((6, 7, 5))
    base = dual_contouring(f, 0.5)
    moved = dual_contouring(f, 0.5, spacing=(2.0, 2.0, 2.0), origin=(1.0, -1.0, 0.5))
    np.testing.assert_allclose(moved.vertices, base.vertices * 2 + [1, -1, 0.5], atol=1e-12)
    np.testing.assert_array_equal(moved.faces, base.faces)


def test_levels_float32_and_truncation():
    rng = np.random.default_rng(7)
    f = rng.random((6, 6, 6)).astype(np.float32)
    many = dual_contouring(f, [0.3, 0.6])
    assert isinstance(many, list) and len(many) == 2
    one = dual_contouring(f.astype(np.float64), 0.6)
    np.testing.assert_array_equal(many[1].vertices, one.vertices)
    # a tolerance close to 1 keeps only the dominant direction: vertices move
    loose = dual_contouring(f, 0.6, svd_tol=0.99)
    assert loose.n_vertices == one.n_vertices
    assert not np.allclose(loose.vertices, one.vertices)


def test_level_outside_the_range_gives_an_empty_mesh():
    mesh = dual_contouring(np.zeros((3, 4, 5)), 1.0)
    assert mesh.n_vertices == 0 and mesh.n_faces == 0


def test_a_2d_image_gives_polylines():
    img = np.zeros((3, 3))
    img[1, 1] = 2.0
    lines = dual_contouring(img, 1.0)
    assert len(lines) == 1 and lines.closed[0]


def test_inputs_not_modified():
    rng = np.random.default_rng(8)
    f = rng.random((5, 6, 7))
    g = rng.normal(size=f.shape + (3,))
    mask = rng.random(f.shape) > 0.1
    copies = [a.copy() for a in (f, g, mask)]
    dual_contouring(f, 0.5, gradient=g, mask=mask)
    for a, b in zip((f, g, mask), copies):
        np.testing.assert_array_equal(a, b)
    seen = []
    dual_contouring(f, 0.5, gradient=lambda p: (seen.append(p), p * 0 + 1.0)[1])
    seen[0][:] = 0.0  # the callable gets a copy; writing to it changes nothing
    np.testing.assert_array_equal(f, copies[0])


def test_bad_input():
    f = np.zeros((3, 3, 3))
    with pytest.raises(ValueError, match="volume must have 3 dimensions"):
        dual_contouring(np.zeros((3, 3, 3, 3)), 0.5)
    with pytest.raises(ValueError, match="volume must have 3 dimensions"):
        dual_contouring(np.zeros(5), 0.5)
    with pytest.raises(ValueError, match="at least 2"):
        dual_contouring(np.zeros((1, 3, 3)), 0.5)
    with pytest.raises(ValueError, match="at least 2"):
        dual_contouring(np.zeros((0, 3, 3)), 0.5)
    with pytest.raises(TypeError, match="volume"):
        dual_contouring(np.full((2, 2, 2), "x"), 0.5)
    with pytest.raises(ValueError, match="volume contains infinite"):
        dual_contouring(np.full((2, 2, 2), np.inf), 0.5)
    with pytest.raises(ValueError, match="level must not be NaN"):
        dual_contouring(f, np.nan)
    with pytest.raises(ValueError, match="gradient must have shape"):
        dual_contouring(f, 0.5, gradient=np.zeros((3, 3, 3, 2)))
    with pytest.raises(ValueError, match="gradient must have 4 dimensions"):
        dual_contouring(f, 0.5, gradient=np.zeros((3, 3, 3)))
    with pytest.raises(ValueError, match="gradient contains infinite"):
        dual_contouring(f, 0.5, gradient=np.full((3, 3, 3, 3), np.inf))
    with pytest.raises(ValueError, match=r"gradient\(points\) must return"):
        dual_contouring(np.arange(27.0).reshape(3, 3, 3), 5.0,
                        gradient=lambda p: np.zeros((len(p), 2)))
    with pytest.raises(ValueError, match="spacing"):
        dual_contouring(f, 0.5, spacing=(1, 1))
    with pytest.raises(ValueError, match="spacing must be positive"):
        dual_contouring(f, 0.5, spacing=(1, 0, 1))
    with pytest.raises(ValueError, match="origin"):
        dual_contouring(f, 0.5, origin=(0, 0, np.nan))
    with pytest.raises(ValueError, match="svd_tol"):
        dual_contouring(f, 0.5, svd_tol=0.0)
    with pytest.raises(ValueError, match="mask must have the shape"):
        dual_contouring(f, 0.5, mask=np.ones((2, 2, 2), dtype=bool))
    with pytest.raises(TypeError, match="mask must be an array of bool"):
        dual_contouring(f, 0.5, mask=np.ones((3, 3, 3)))
    with pytest.raises(TypeError, match="return_quads"):
        dual_contouring(f, 0.5, return_quads=1)
    with pytest.raises(TypeError, match="grid must be a volvis_ref.grids.UniformGrid"):
        dual_contouring(f, 0.5, grid=object())
    from volvis_ref.grids import RectilinearGrid
    with pytest.raises(ValueError, match="needs equally spaced samples"):
        dual_contouring(f, 0.5, grid=RectilinearGrid([[0.0, 1.0, 3.0]] * 3))
    with pytest.raises(ValueError, match="decider is only used for 2D"):
        dual_contouring(f, 0.5, decider="asymptotic")
    with pytest.raises(ValueError, match="return_quads is for 3D"):
        dual_contouring(np.zeros((3, 3)), 0.5, return_quads=True)
