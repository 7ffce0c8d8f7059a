"""octree_dual_contouring: naive twins (QEF, sign tests, leaves, polygons),
closed manifolds, analytic surfaces, sharp features, geometry, bad input."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import volvis_ref as vr
from tests.naive.octree_dc import (
    naive_leaves,
    naive_manifold,
    naive_qef_solve,
    naive_quads,
    naive_topology_safe,
)
from volvis_ref.contour import dual_contouring, octree_dual_contouring
from volvis_ref.contour.octree_dc import MANIFOLD_PATTERN, _shift, _topology_safe, solve_qef
from volvis_ref.field import Field
from volvis_ref.grids import UniformGrid


# ----------------------------------------------------------------- shapes
def box_sdf(p, lo, hi):
    """Exact signed distance (negative inside) to the box [lo, hi] and its gradient."""
    return vr.datasets.box_distance(p, lo, hi)


def box_surface(lo, hi, n):
    """Points of the box's surface on an n x n lattice per face."""
    out = []
    t = np.linspace(0, 1, n)
    for a in range(3):
        u, w = (a + 1) % 3, (a + 2) % 3
        U, W = np.meshgrid(lo[u] + t * (hi[u] - lo[u]), lo[w] + t * (hi[w] - lo[w]),
                           indexing="ij")
        for side in (lo[a], hi[a]):
            p = np.empty(U.shape + (3,))
            p[..., a], p[..., u], p[..., w] = side, U, W
            out.append(p.reshape(-1, 3))
    return np.concatenate(out)


def box_corners(lo, hi):
    return np.array([[(lo, hi)[s][0], (lo, hi)[t][1], (lo, hi)[u][2]]
                     for s, t, u in itertools.product((0, 1), repeat=3)])


N = 33
H = 2.0 / (N - 1)
X = np.linspace(-1, 1, N)
P = np.stack(np.meshgrid(X, X, X, indexing="ij"), -1)
GEOM = dict(spacing=H, origin=-1.0)
# off the grid planes on every side
LO = np.array([-0.61, -0.43, -0.52])
HI = np.array([0.57, 0.49, 0.46])


def _box():
    return -box_sdf(P, LO, HI)[0], lambda q: -box_sdf(q, LO, HI)[1]


def _sphere(r=0.63, c=(0.03, -0.02, 0.05), n=N):
    x = np.linspace(-1, 1, n)
    g = np.stack(np.meshgrid(x, x, x, indexing="ij"), -1)
    return r - np.linalg.norm(g - np.array(c), axis=-1)


def _triangle_set(faces):
    out = set()
    for f in np.asarray(faces).tolist():
        r = int(np.argmin(f))
        out.add(tuple(f[r:] + f[:r]))
    return out


# -------------------------------------------------------------- QEF twins
@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("n_planes", [1, 2, 3, 7])
@pytest.mark.parametrize("svd_tol", [0.1, 0.5])
def test_solve_qef_matches_naive(seed, n_planes, svd_tol):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(n_planes, 3))
    nrm = rng.normal(size=(n_planes, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    if seed % 2:  # nearly parallel normals: the truncation matters
        nrm = nrm[:1] + 0.05 * rng.normal(size=(n_planes, 3))
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    b = np.einsum("ij,ij->i", nrm, pts)
    args = (nrm.T @ nrm, nrm.T @ b, float(b @ b), pts.mean(0))
    lo, hi = pts.mean(0) - 0.3, pts.mean(0) + 0.2
    for box in ((None, None), (lo, hi)):
        x, e = solve_qef(*args, svd_tol=svd_tol, lower=box[0], upper=box[1])
        nx, ne = naive_qef_solve(pts, nrm, svd_tol, *box)
        np.testing.assert_allclose(x, nx, atol=1e-9)
        assert e == pytest.approx(ne, rel=1e-8, abs=1e-10)


def test_solve_qef_corner_of_three_planes_is_exact():
    corner = np.array([0.3, -1.2, 2.5])
    nrm = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [1.0, 0, 0]])
    pts = corner + np.array([[0, 0.1, 0.2], [0.3, 0, -0.1], [0.2, 0.4, 0], [0, -0.3, 0.1]])
    b = np.einsum("ij,ij->i", nrm, pts)
    x, e = solve_qef(nrm.T @ nrm, nrm.T @ b, float(b @ b), pts.mean(0))
    np.testing.assert_allclose(x, corner, atol=1e-12)
    assert e == pytest.approx(0.0, abs=1e-12)


@given(hnp.arrays(np.float64, (6, 3), elements=st.floats(-3, 3)),
       hnp.arrays(np.float64, (6, 3), elements=st.floats(-1, 1)),
       hnp.arrays(np.float64, (2, 3), elements=st.floats(-2, 2)))
@settings(max_examples=60, deadline=None)
def test_moving_the_frame_keeps_the_qef(points, normals, frames):
    r, r2 = frames
    b = np.einsum("ij,ij->i", normals, points - r)
    qef = np.concatenate([[normals[:, a] @ normals[:, c] for a, c in
                           ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))],
                          normals.T @ b, [b @ b]])[None]
    moved = _shift(qef, (r - r2)[None])[0]
    b2 = np.einsum("ij,ij->i", normals, points - r2)
    np.testing.assert_allclose(moved[6:9], normals.T @ b2, atol=1e-9)
    assert moved[9] == pytest.approx(b2 @ b2, rel=1e-9, abs=1e-9)


# -------------------------------------------------------- sign-test twins
def test_manifold_table_matches_naive():
    for pattern in range(256):
        signs = np.array([(pattern >> c) & 1 for c in range(8)], dtype=bool).reshape(2, 2, 2)
        assert MANIFOLD_PATTERN[pattern] == naive_manifold(signs), pattern
    # the two cube classes: 2 x 2 x 2 all-or-nothing patterns and the diagonals
    assert MANIFOLD_PATTERN[0] and MANIFOLD_PATTERN[255]
    assert not MANIFOLD_PATTERN[0b10000001]  # two opposite corners: two pieces
    assert MANIFOLD_PATTERN.sum() == sum(naive_manifold(
        np.array([(p >> c) & 1 for c in range(8)], dtype=bool).reshape(2, 2, 2))
        for p in range(256))


@pytest.mark.parametrize("seed", range(4))
def test_topology_test_matches_naive(seed):
    rng = np.random.default_rng(seed)
    # blocks of 3 x 3 x 3 signs of one node of size 2, biased towards safe ones
    blocks = []
    for _ in range(400):
        corners = rng.random((2, 2, 2)) < rng.random()
        block = np.zeros((3, 3, 3), bool)
        block[::2, ::2, ::2] = corners
        flip = rng.random((3, 3, 3)) < 0.15
        fill = rng.random((3, 3, 3)) < 0.5
        block = np.where(flip, fill, block)
        blocks.append(block)
    code = np.zeros((3 * len(blocks), 3, 3), np.uint8)
    for n, b in enumerate(blocks):
        code[3 * n:3 * n + 3] = b
    lower = np.array([[3 * n, 0, 0] for n in range(len(blocks))], dtype=np.int64)
    ours = _topology_safe(code, lower, 2)
    theirs = np.array([naive_topology_safe(b) for b in blocks])
    np.testing.assert_array_equal(ours, theirs)
    assert 0 < theirs.sum() < len(blocks)


# --------------------------------------------------- whole-algorithm twins
def _cases():
    rng = np.random.default_rng(11)
    blobs = _sphere(0.55, (0.0, 0.05, -0.04), 9) + 0.1 * rng.standard_normal((9, 9, 9))
    x = np.linspace(-1, 1, 11)
    g = np.stack(np.meshgrid(x, x, x[:8], indexing="ij"), -1)
    box = -box_sdf(g, np.array([-0.52, -0.61, -0.47]), np.array([0.43, 0.38, 0.5]))[0]
    hole = _sphere(0.6, (0.02, 0.0, 0.01), 10)
    hole[2, 3, 4] = np.nan
    x = np.linspace(-1, 1, 18)
    g = np.stack(np.meshgrid(x, x[:6], x[:7], indexing="ij"), -1)
    long = 0.3 - np.abs(np.linalg.norm(g - [0.0, -0.55, -0.5], axis=-1) - 0.5)
    long[9, 2, 3] = np.nan
    x = np.linspace(-1, 1, 12)
    g = np.stack(np.meshgrid(x, x, x, indexing="ij"), -1)
    ball = 0.62 - np.linalg.norm(g - 0.04, axis=-1)
    normals = -(g - 0.04) / np.linalg.norm(g - 0.04, axis=-1, keepdims=True)  # an array
    return {"blobs 9^3": (blobs, 0.0, 0.05, None), "box 11x11x8": (box, 0.0, 0.01, None),
            "sphere 10^3 with a NaN": (hole, 0.0, 0.02, None),
            "shell 18x6x7 with a NaN": (long, 0.0, 0.02, None),
            "ball 12^3, gradient array": (ball, 0.0, 0.02, normals)}


@pytest.mark.parametrize("name", list(_cases()))
@pytest.mark.parametrize("scale", [0.0, 0.3, 1.0, 30.0])
def test_leaves_and_faces_match_the_naive_twins(name, scale):
    f, level, base_error, gradient = _cases()[name]
    h = 2.0 / (f.shape[0] - 1)
    geom = dict(spacing=(h, 1.1 * h, 0.9 * h), origin=(-1.0, 0.5, 0.2))
    max_error = scale * base_error * h * h
    mesh, leaves = octree_dual_contouring(f, level, max_error=max_error, return_leaves=True,
                                          gradient=gradient, **geom)
    naive = naive_leaves(f, level, gradient=gradient, max_error=max_error, **geom)
    assert {tuple(row) for row in leaves.tolist()} == set(naive)
    for row, v in zip(leaves.tolist(), mesh.vertices):
        np.testing.assert_allclose(v, naive[tuple(row)], atol=1e-9)
    polys = naive_quads(f, level, leaves)
    faces = _triangle_set(mesh.faces)
    assert len(faces) == mesh.n_faces
    used = set()
    v = mesh.vertices
    for poly in polys:
        if len(poly) == 3:
            split = {poly}
        else:
            a, b, c, d = poly
            first = _triangle_set([(a, b, c), (a, c, d)])
            second = _triangle_set([(a, b, d), (b, c, d)])
            d02, d13 = np.sum((v[c] - v[a]) ** 2), np.sum((v[d] - v[b]) ** 2)
            if abs(d02 - d13) > 1e-9 * (d02 + d13):  # the shorter diagonal, off ties
                split = first if d02 < d13 else second
            else:
                split = first if first <= faces else second
        assert split <= faces, poly
        used |= split
    assert used == faces
    if scale >= 1.0:
        assert leaves[:, 3].max() > 1  # something was merged


@given(hnp.arrays(np.float64, hnp.array_shapes(min_dims=3, max_dims=3, min_side=2, max_side=9),
                  elements=st.floats(-1, 1, width=16)),
       st.floats(1e-6, 2.0), st.sampled_from([0.1, 0.4]))
@settings(max_examples=40, deadline=None)
def test_random_volumes_match_the_naive_twins(f, max_error, svd_tol):
    mesh, leaves = octree_dual_contouring(f, 0.0, max_error=max_error, svd_tol=svd_tol,
                                          return_leaves=True)
    naive = naive_leaves(f, 0.0, gradient=None, spacing=np.ones(3), origin=np.zeros(3),
                         max_error=max_error, svd_tol=svd_tol)
    assert {tuple(row) for row in leaves.tolist()} == set(naive)
    for row, v in zip(leaves.tolist(), mesh.vertices):
        np.testing.assert_allclose(v, naive[tuple(row)], atol=1e-9)
    polys = naive_quads(f, 0.0, leaves)
    assert sum(len(p) - 2 for p in polys) == mesh.n_faces
    edges = {frozenset(e) for p in polys for e in zip(p, p[1:] + p[:1])}
    assert {frozenset(e) for e in mesh.edges().tolist()} >= edges


def test_max_error_zero_is_uniform_dual_contouring():
    f = _sphere()
    uniform = dual_contouring(f, 0.0, **GEOM)
    octree, leaves = octree_dual_contouring(f, 0.0, max_error=0.0, return_leaves=True, **GEOM)
    assert np.all(leaves[:, 3] == 1)
    np.testing.assert_array_equal(octree.vertices, uniform.vertices)
    assert _triangle_set(octree.faces) == _triangle_set(uniform.faces)


# ------------------------------------------------------------ truths
@pytest.mark.parametrize("max_error", [1e-3, 1e-2, 1e-1])
def test_sphere_is_a_closed_oriented_manifold_near_the_sphere(max_error):
    f = _sphere()
    mesh = octree_dual_contouring(f, 0.0, max_error=max_error * H * H, **GEOM)
    assert mesh.is_watertight() and mesh.is_manifold() and mesh.is_oriented()
    assert mesh.euler_characteristic() == 2 and mesh.n_components() == 1
    assert mesh.volume() > 0  # faces towards the lower values: outwards
    radius = np.linalg.norm(mesh.vertices - [0.03, -0.02, 0.05], axis=1)
    assert np.abs(radius - 0.63).max() < 0.1 * H
    assert mesh.volume() == pytest.approx(4 / 3 * np.pi * 0.63 ** 3, rel=0.02)


def test_fewer_faces_as_max_error_grows():
    f = _sphere()
    counts = [octree_dual_contouring(f, 0.0, max_error=e * H * H, **GEOM).n_faces
              for e in (0.0, 1e-2, 1e-1, 1.0)]
    assert counts == sorted(counts, reverse=True) and counts[-1] < counts[0] / 3


@pytest.mark.parametrize("seed", [9, 10, 12, 23, 25, 29])   # seeds whose uniform mesh is closed
def test_merging_keeps_the_topology_of_the_fine_contour(seed):
    # random smooth blobs, closed inside the grid: whatever max_error allows, the
    # topology test keeps the uniform mesh's pieces, genus and closedness
    from scipy import ndimage

    rng = np.random.default_rng(seed)
    f = ndimage.gaussian_filter(rng.standard_normal((22, 22, 22)), sigma=2.5)
    f[[0, -1]] = f[:, [0, -1]] = f[:, :, [0, -1]] = -1.0
    level = float(np.quantile(f[1:-1, 1:-1, 1:-1], 0.8))
    uniform = dual_contouring(f, level)
    assert uniform.is_watertight()
    for max_error in (0.01, 1.0, 1e6):
        mesh = octree_dual_contouring(f, level, max_error=max_error)
        assert mesh.is_watertight() and mesh.is_oriented()
        assert mesh.euler_characteristic() == uniform.euler_characteristic()
        assert mesh.n_components() == uniform.n_components()
        assert mesh.volume() == pytest.approx(uniform.volume(), rel=0.3)
    assert mesh.n_faces < 0.6 * uniform.n_faces


def test_torus_has_euler_characteristic_zero():
    R, r = 0.55, 0.25
    q = np.sqrt(P[..., 0] ** 2 + P[..., 1] ** 2) - R
    f = r - np.sqrt(q ** 2 + P[..., 2] ** 2)
    mesh = octree_dual_contouring(f, 0.0, max_error=0.05 * H * H, **GEOM)
    assert mesh.is_watertight() and mesh.euler_characteristic() == 0


def test_box_keeps_corners_and_faces_with_far_fewer_triangles():
    # faces a quarter of a cell beyond grid planes: the linearly interpolated
    # crossings of the exact distance lie on the faces, so corners are exact
    lo = -1.0 + (np.array([5, 7, 4]) - 0.25) * H
    hi = -1.0 + (np.array([27, 22, 25]) + 0.25) * H
    f = -box_sdf(P, lo, hi)[0]
    grad = lambda q: -box_sdf(q, lo, hi)[1]  # noqa: E731
    uniform = dual_contouring(f, 0.0, gradient=grad, **GEOM)
    mesh, leaves = octree_dual_contouring(f, 0.0, gradient=grad, max_error=1e-3 * H * H,
                                          return_leaves=True, **GEOM)
    assert mesh.is_watertight() and mesh.is_oriented() and mesh.euler_characteristic() == 2
    assert mesh.n_faces * 5 <= uniform.n_faces
    assert leaves[:, 3].max() >= 4
    assert np.abs(box_sdf(mesh.vertices, lo, hi)[0]).max() < 1e-9
    miss = np.linalg.norm(mesh.vertices[:, None] - box_corners(lo, hi)[None], axis=-1).min(0)
    assert miss.max() < 1e-9
    assert mesh.distance(box_surface(lo, hi, 80)).max() < 1e-9
    assert mesh.volume() == pytest.approx(np.prod(hi - lo), rel=1e-9)
    # every plane fits exactly: even max_error=0 merges down to the eight corners
    exact = octree_dual_contouring(f, 0.0, gradient=grad, max_error=0.0, **GEOM)
    assert exact.n_vertices == 8 and exact.n_faces == 12 and exact.is_watertight()
    np.testing.assert_allclose(np.sort(exact.vertices, axis=0),
                               np.sort(box_corners(lo, hi), axis=0), atol=1e-12)


def test_off_grid_box_is_as_close_as_uniform_with_a_third_of_the_triangles():
    f, grad = _box()
    uniform = dual_contouring(f, 0.0, gradient=grad, **GEOM)
    mesh = octree_dual_contouring(f, 0.0, gradient=grad, max_error=1e-3 * H * H, **GEOM)
    assert mesh.is_watertight() and mesh.is_oriented() and mesh.euler_characteristic() == 2
    assert mesh.n_faces * 3 <= uniform.n_faces
    corners = box_corners(LO, HI)
    dense = box_surface(LO, HI, 80)
    errors = []
    for m in (uniform, mesh):
        on = np.abs(box_sdf(m.vertices, LO, HI)[0]).max()
        miss = np.linalg.norm(m.vertices[:, None] - corners[None], axis=-1).min(0).max()
        back = m.distance(dense).max()
        errors.append((on, miss, back))
    (u_on, u_miss, u_back), (o_on, o_miss, o_back) = errors
    # the crossings near the edges are off (linear interpolation of the
    # distance), the same in both; the octree adds (almost) nothing
    assert o_on <= u_on + 0.01 * H and o_on < 0.15 * H
    assert o_miss <= u_miss + 0.01 * H and o_miss < 0.3 * H
    assert o_back <= u_back + 0.01 * H


def test_every_vertex_is_in_its_leaf():
    f = _sphere() + 0.02 * np.sin(9 * P[..., 0])
    mesh, leaves = octree_dual_contouring(f, 0.0, max_error=0.3 * H * H, return_leaves=True,
                                          **GEOM)
    lo = -1.0 + leaves[:, :3] * H
    hi = lo + leaves[:, 3:] * H
    assert np.all(mesh.vertices >= lo - 1e-12) and np.all(mesh.vertices <= hi + 1e-12)
    assert mesh.n_vertices == leaves.shape[0]
    # merged leaves are inside the grid and hold the surface
    assert np.all(leaves[:, :3] + leaves[:, 3:] <= N - 1)


# -------------------------------------------------------------- geometry
def test_field_spacing_origin_and_grid_agree():
    f = _sphere()
    sp, org = np.array([0.5, 0.25, 1.0]), np.array([1.0, -2.0, 0.5])
    base = octree_dual_contouring(f, 0.0, max_error=0.01)
    moved = octree_dual_contouring(f, 0.0, spacing=sp, origin=org, max_error=0.01 * 0.25 ** 2)
    field = octree_dual_contouring(Field(f, spacing=sp, origin=org), 0.0,
                                   max_error=0.01 * 0.25 ** 2)
    np.testing.assert_array_equal(field.vertices, moved.vertices)
    np.testing.assert_array_equal(field.faces, moved.faces)
    grid = octree_dual_contouring(f, 0.0, grid=UniformGrid(f.shape, spacing=sp, origin=org),
                                  max_error=0.01 * 0.25 ** 2)
    np.testing.assert_array_equal(grid.vertices, moved.vertices)
    # uniform scaling scales everything, max_error with the square
    scaled = octree_dual_contouring(f, 0.0, spacing=3.0, origin=org, max_error=0.09)
    np.testing.assert_allclose(scaled.vertices, base.vertices * 3 + org, atol=1e-9)
    np.testing.assert_array_equal(scaled.faces, base.faces)


def test_levels_and_default_max_error():
    f = _sphere()
    many = octree_dual_contouring(f, [0.0, 0.1], **GEOM)
    assert isinstance(many, list) and len(many) == 2
    one = octree_dual_contouring(f, 0.1, max_error=1e-2 * H * H, **GEOM)
    np.testing.assert_array_equal(many[1].vertices, one.vertices)


def test_empty_and_tiny_volumes():
    mesh = octree_dual_contouring(np.zeros((3, 4, 5)), 1.0)
    assert mesh.n_vertices == 0 and mesh.n_faces == 0
    mesh, leaves = octree_dual_contouring(np.arange(8.0).reshape(2, 2, 2), 3.5,
                                          return_leaves=True)
    assert mesh.n_vertices == 1 and mesh.n_faces == 0  # no inner edge: open, like uniform
    np.testing.assert_array_equal(leaves, [[0, 0, 0, 1]])


def test_nan_and_mask_block_merging():
    f = _sphere()
    hole = f.copy()
    hole[16, 16, 4:7] = np.nan  # on the surface of the ball
    mask = ~np.isnan(hole)
    a = octree_dual_contouring(hole, 0.0, max_error=1.0 * H * H, **GEOM)
    b = octree_dual_contouring(f, 0.0, mask=mask, max_error=1.0 * H * H, **GEOM)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)
    assert not a.is_watertight() and a.is_manifold()


def test_inputs_not_modified():
    rng = np.random.default_rng(8)
    f = rng.random((9, 8, 7))
    g = rng.normal(size=f.shape + (3,))
    mask = rng.random(f.shape) > 0.1
    copies = [a.copy() for a in (f, g, mask)]
    octree_dual_contouring(f, 0.5, gradient=g, mask=mask, max_error=1.0)
    for a, b in zip((f, g, mask), copies):
        np.testing.assert_array_equal(a, b)
    seen = []
    octree_dual_contouring(f, 0.5, gradient=lambda p: (seen.append(p), p * 0 + 1.0)[1])
    seen[0][:] = 0.0
    np.testing.assert_array_equal(f, copies[0])
    ata = np.eye(3)
    atb = np.ones(3)
    solve_qef(ata, atb, 3.0, atb)
    np.testing.assert_array_equal(ata, np.eye(3))


def test_bad_input():
    f = np.zeros((3, 3, 3))
    with pytest.raises(ValueError, match="volume must have 3 dimensions"):
        octree_dual_contouring(np.zeros((3, 3)), 0.5)
    with pytest.raises(ValueError, match="at least 2"):
        octree_dual_contouring(np.zeros((1, 3, 3)), 0.5)
    with pytest.raises(TypeError, match="volume"):
        octree_dual_contouring(np.full((2, 2, 2), "x"), 0.5)
    with pytest.raises(ValueError, match="volume contains infinite"):
        octree_dual_contouring(np.full((2, 2, 2), np.inf), 0.5)
    with pytest.raises(ValueError, match="level must not be NaN"):
        octree_dual_contouring(f, np.nan)
    with pytest.raises(ValueError, match="max_error must be non-negative"):
        octree_dual_contouring(f, 0.5, max_error=-1.0)
    with pytest.raises(TypeError, match="max_error must be a real number"):
        octree_dual_contouring(f, 0.5, max_error="big")
    with pytest.raises(ValueError, match="max_error must be finite"):
        octree_dual_contouring(f, 0.5, max_error=np.inf)
    with pytest.raises(ValueError, match=r"svd_tol must be in \(0, 1\)"):
        octree_dual_contouring(f, 0.5, svd_tol=1.0)
    with pytest.raises(TypeError, match="return_leaves must be True or False"):
        octree_dual_contouring(f, 0.5, return_leaves=1)
    with pytest.raises(ValueError, match="gradient must have shape"):
        octree_dual_contouring(f, 0.5, gradient=np.zeros((3, 3, 3, 2)))
    with pytest.raises(ValueError, match=r"gradient\(points\) must return"):
        octree_dual_contouring(np.arange(27.0).reshape(3, 3, 3), 13.5,
                               gradient=lambda p: np.zeros((1, 3)))
    with pytest.raises(ValueError, match="mask must have the shape"):
        octree_dual_contouring(f, 0.5, mask=np.ones((2, 2, 2), bool))
    with pytest.raises(ValueError, match="spacing"):
        octree_dual_contouring(f, 0.5, spacing=(1.0, -1.0, 1.0))
    with pytest.raises(ValueError, match="conflicts"):
        octree_dual_contouring(Field(f, spacing=2.0), 0.5, spacing=1.0)
    with pytest.raises(ValueError, match="ata must have shape"):
        solve_qef(np.eye(2), np.zeros(3), 0.0, np.zeros(3))
    with pytest.raises(ValueError, match="ata must be symmetric"):
        solve_qef(np.triu(np.ones((3, 3))), np.zeros(3), 0.0, np.zeros(3))
    with pytest.raises(ValueError, match="btb must be non-negative"):
        solve_qef(np.eye(3), np.zeros(3), -1.0, np.zeros(3))
    with pytest.raises(ValueError, match="both lower and upper"):
        solve_qef(np.eye(3), np.zeros(3), 0.0, np.zeros(3), lower=np.zeros(3))
    with pytest.raises(ValueError, match="upper must be >= lower"):
        solve_qef(np.eye(3), np.zeros(3), 0.0, np.zeros(3), lower=np.ones(3),
                  upper=np.zeros(3))
    with pytest.raises(ValueError, match="ata"):
        solve_qef(np.full((3, 3), np.nan), np.zeros(3), 0.0, np.zeros(3))
    with pytest.raises(TypeError, match="btb must be a real number"):
        solve_qef(np.eye(3), np.zeros(3), "0", np.zeros(3))
    with pytest.raises(ValueError, match="mass_point"):
        solve_qef(np.eye(3), np.zeros(3), 0.0, np.zeros(4))
