"""volvis_ref.mesh: Mesh topology and measures, Hausdorff distance, Polylines."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.naive.mesh import (
    naive_area,
    naive_boundary_loops,
    naive_distance,
    naive_edges,
    naive_euler_characteristic,
    naive_hausdorff,
    naive_is_manifold,
    naive_is_oriented,
    naive_n_components,
    naive_sampled_hausdorff,
    naive_volume,
)
from volvis_ref.mesh import Mesh, Polylines, hausdorff  # noqa: E402

pv = pytest.importorskip("pyvista")


# --------------------------------------------------------------------------- #
# shapes                                                                      #
# --------------------------------------------------------------------------- #

def tetrahedron():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    return v, f


def cube():
    return Mesh.from_pyvista(pv.Cube())


def icosphere(radius=1.0, nsub=3, center=(0.0, 0.0, 0.0)):
    return Mesh.from_pyvista(pv.Icosphere(radius=radius, nsub=nsub, center=center))


def torus():
    return Mesh.from_pyvista(pv.ParametricTorus().triangulate().clean())


def grid_torus(nu, nv, big=3.0, small=1.0):
    u = np.arange(nu) * 2 * np.pi / nu
    w = np.arange(nv) * 2 * np.pi / nv
    U, W = np.meshgrid(u, w, indexing="ij")
    pts = np.stack([(big + small * np.cos(W)) * np.cos(U), (big + small * np.cos(W)) * np.sin(U),
                    small * np.sin(W)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = i * nv + j
    b = ((i + 1) % nu) * nv + j
    c = ((i + 1) % nu) * nv + (j + 1) % nv
    d = i * nv + (j + 1) % nv
    f = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                        np.stack([a, c, d], -1).reshape(-1, 3)])
    return pts, f


def disc(n=12):
    t = np.arange(n) * 2 * np.pi / n
    v = np.concatenate([[[0.0, 0.0, 0.0]], np.stack([np.cos(t), np.sin(t), 0 * t], 1)])
    f = np.array([[0, 1 + k, 1 + (k + 1) % n] for k in range(n)])
    return v, f


def random_sheet(seed, n=5, keep=0.7, flip=0.0):
    """Faces of a triangulated n x n grid (random diagonals, random subset,
    random orientation flips), lifted to 3D with random heights."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    v = np.stack([i.ravel(), j.ravel(), rng.random(n * n)], 1).astype(float)
    faces = []
    for a in range(n - 1):
        for b in range(n - 1):
            p, q, r, s = a * n + b, (a + 1) * n + b, (a + 1) * n + b + 1, a * n + b + 1
            if rng.random() < 0.5:
                faces += [[p, q, r], [p, r, s]]
            else:
                faces += [[p, q, s], [q, r, s]]
    faces = np.array(faces)
    faces = faces[rng.random(len(faces)) < keep]
    flipped = rng.random(len(faces)) < flip
    faces[flipped] = faces[flipped][:, ::-1]
    return v, faces.reshape(-1, 3)


def random_soup(seed, n_vertices=7, n_faces=9):
    """Random non-degenerate faces on few vertices: non-manifold edges and
    vertices galore."""
    rng = np.random.default_rng(seed)
    v = rng.random((n_vertices, 3))
    faces = np.array([rng.choice(n_vertices, 3, replace=False) for _ in range(n_faces)])
    return v, faces


# --------------------------------------------------------------------------- #
# topology truths                                                             #
# --------------------------------------------------------------------------- #

@pytest.mark.parametrize("make, chi", [
    (lambda: cube(), 2),
    (lambda: Mesh(*tetrahedron()), 2),
    (lambda: icosphere(nsub=3), 2),
    (lambda: torus(), 0),
    (lambda: Mesh(*grid_torus(30, 20)), 0),
])
def test_closed_surfaces(make, chi):
    m = make()
    assert m.euler_characteristic() == chi
    assert m.n_components() == 1
    assert m.boundary_loops() == []
    assert m.is_manifold() and m.is_edge_manifold()
    assert m.is_oriented()
    assert m.is_watertight()


def test_disc_has_one_boundary_loop():
    v, f = disc(12)
    m = Mesh(v, f)
    assert m.euler_characteristic() == 1
    loops = m.boundary_loops()
    assert len(loops) == 1
    loop = loops[0]
    assert loop[0] == loop[-1] and len(loop) == 13
    assert sorted(loop[:-1].tolist()) == list(range(1, 13))
    # runs in the faces' direction: each step is a face edge (a, b) as traversed
    face_edges = {(int(a), int(b)) for face in f for a, b in zip(face, np.roll(face, -1))}
    assert all((int(a), int(b)) in face_edges for a, b in zip(loop[:-1], loop[1:]))
    assert m.is_manifold() and m.is_oriented() and not m.is_watertight()


def test_annulus_has_two_loops():
    m = Mesh.from_pyvista(pv.Disc(inner=0.5, outer=1.0, c_res=16))
    assert m.euler_characteristic() == 0
    assert len(m.boundary_loops()) == 2


def test_two_disjoint_spheres():
    a = icosphere(nsub=2)
    b = icosphere(nsub=2, center=(5.0, 0.0, 0.0))
    m = Mesh(np.concatenate([a.vertices, b.vertices]),
             np.concatenate([a.faces, b.faces + a.n_vertices]))
    assert m.n_components() == 2
    assert m.euler_characteristic() == 4
    assert m.is_watertight()


def test_bow_tie_is_not_vertex_manifold():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], dtype=float)
    m = Mesh(v, [[0, 1, 2], [0, 3, 4]])
    assert m.is_edge_manifold()
    assert not m.is_manifold()
    assert not m.is_watertight()
    assert m.n_components() == 1
    assert [loop.tolist() for loop in m.boundary_loops()] == [[0, 1, 2, 0], [0, 3, 4, 0]]


def test_three_faces_on_one_edge_are_not_edge_manifold():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=float)
    m = Mesh(v, [[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    assert not m.is_edge_manifold()
    assert not m.is_manifold()
    assert not m.is_oriented()
    assert m.edge_valence().max() == 3
    loops = m.boundary_loops()
    covered = sorted(tuple(sorted(e)) for loop in loops for e in zip(loop[:-1], loop[1:]))
    assert covered == [(0, 2), (0, 3), (0, 4), (1, 2), (1, 3), (1, 4)]


def test_flipped_face_breaks_orientation_only():
    v, f = tetrahedron()
    f = f.copy()
    f[0] = f[0][::-1]
    m = Mesh(v, f)
    assert m.is_manifold() and m.is_watertight()
    assert not m.is_oriented()
    with pytest.raises(ValueError, match="oriented"):
        m.volume()


def test_holes_pinched_at_a_vertex():
    # a 4 x 4 grid of quad cells with cells (1, 1) and (2, 2) removed: the two
    # holes touch at vertex (2, 2), which then has two fans, each bordering
    # both holes; split there, the surface is an annulus whose inner boundary
    # runs around both holes
    n = 5
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    v = np.stack([i.ravel(), j.ravel(), 0 * i.ravel()], 1).astype(float)
    faces = []
    for a in range(n - 1):
        for b in range(n - 1):
            if (a, b) in ((1, 1), (2, 2)):
                continue
            p, q, r, t = a * n + b, (a + 1) * n + b, (a + 1) * n + b + 1, a * n + b + 1
            faces += [[p, q, r], [p, r, t]]
    m = Mesh(v, faces)
    loops = m.boundary_loops()
    assert len(loops) == 2
    assert all(loop[0] == loop[-1] for loop in loops)
    assert sorted(len(loop) - 1 for loop in loops) == [8, 16]
    assert (loops[1] == 12).sum() == 2
    assert m.is_edge_manifold() and not m.is_manifold()
    assert m.euler_characteristic() == -1


def test_degenerate_faces():
    v, f = tetrahedron()
    m = Mesh(v, np.concatenate([f, [[0, 0, 1]]]))
    assert m.has_degenerate_faces()
    assert not m.is_manifold()
    clean = m.remove_degenerate()
    assert clean.n_faces == 4 and clean.is_watertight()
    np.testing.assert_array_equal(clean.vertices, v)


def test_empty_mesh():
    m = Mesh(np.empty((0, 3)), np.empty((0, 3), dtype=np.int64))
    assert m.n_vertices == 0 and m.n_faces == 0
    assert m.edges().shape == (0, 2)
    assert m.euler_characteristic() == 0
    assert m.n_components() == 0
    assert m.boundary_loops() == []
    assert m.is_manifold() and m.is_oriented() and m.is_watertight()
    assert m.area() == 0.0 and m.volume() == 0.0
    assert hausdorff(m, m) == 0.0
    assert hausdorff(m, Mesh(*tetrahedron())) == math.inf
    assert Mesh([], []).n_faces == 0
    assert np.all(np.isinf(m.distance(np.zeros((2, 3)))))


def test_unused_vertices_do_not_count():
    v, f = tetrahedron()
    m = Mesh(np.concatenate([v, [[9.0, 9, 9]]]), f)
    assert m.euler_characteristic() == 2
    assert m.n_components() == 1
    assert m.is_manifold()
    assert hausdorff(m, Mesh(v, f)) == 0.0


# --------------------------------------------------------------------------- #
# naive twins                                                                 #
# --------------------------------------------------------------------------- #

def _check_topology_against_naive(v, f):
    m = Mesh(v, f)
    np.testing.assert_array_equal(m.edges(), naive_edges(f))
    assert m.euler_characteristic() == naive_euler_characteristic(f)
    assert m.n_components() == naive_n_components(f)
    assert m.is_manifold() == naive_is_manifold(f)
    assert m.is_oriented() == naive_is_oriented(f)
    assert [loop.tolist() for loop in m.boundary_loops()] == naive_boundary_loops(f)
    assert m.area() == pytest.approx(naive_area(v, f), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("keep, flip", [(1.0, 0.0), (0.7, 0.0), (0.5, 0.3)])
def test_topology_matches_naive_on_sheets(seed, keep, flip):
    _check_topology_against_naive(*random_sheet(seed, n=6, keep=keep, flip=flip))


@pytest.mark.parametrize("seed", range(20))
def test_topology_matches_naive_on_soups(seed):
    _check_topology_against_naive(*random_soup(seed))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), n=st.integers(2, 7), keep=st.floats(0.1, 1.0),
       flip=st.floats(0.0, 0.5))
def test_topology_matches_naive_hypothesis(seed, n, keep, flip):
    _check_topology_against_naive(*random_sheet(seed, n=n, keep=keep, flip=flip))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), nv=st.integers(3, 9), nf=st.integers(1, 14))
def test_topology_matches_naive_on_soups_hypothesis(seed, nv, nf):
    _check_topology_against_naive(*random_soup(seed, nv, nf))


def test_volume_matches_naive():
    m = icosphere(nsub=2, center=(1.0, 2.0, 3.0))
    assert m.volume() == pytest.approx(naive_volume(m.vertices, m.faces), rel=1e-12)


# --------------------------------------------------------------------------- #
# measures                                                                    #
# --------------------------------------------------------------------------- #

def test_area_and_volume_of_a_fine_icosphere():
    r = 1.7
    m = icosphere(radius=r, nsub=5)
    assert m.area() == pytest.approx(4 * np.pi * r**2, rel=5e-3)
    assert m.volume() == pytest.approx(4 / 3 * np.pi * r**3, rel=5e-3)


def test_volume_sign_and_translation():
    v, f = tetrahedron()
    assert Mesh(v, f).volume() == pytest.approx(1 / 6)
    assert Mesh(v, f[:, ::-1]).volume() == pytest.approx(-1 / 6)
    assert Mesh(v + 100.0, f).volume() == pytest.approx(1 / 6, rel=1e-10)
    assert cube().volume() == pytest.approx(1.0)
    assert cube().area() == pytest.approx(6.0)


def test_volume_of_open_mesh_raises():
    with pytest.raises(ValueError, match="watertight"):
        Mesh(*disc()).volume()


# --------------------------------------------------------------------------- #
# distances                                                                   #
# --------------------------------------------------------------------------- #

def test_hausdorff_of_a_mesh_with_itself_is_zero():
    m = icosphere(nsub=3)
    assert hausdorff(m, m) == pytest.approx(0.0, abs=1e-12)
    assert m.hausdorff(Mesh(m.vertices, m.faces[::-1])) == pytest.approx(0.0, abs=1e-12)


def test_hausdorff_of_concentric_spheres():
    a = icosphere(radius=1.0, nsub=4)
    b = icosphere(radius=1.5, nsub=4)
    h = hausdorff(a, b)
    assert h == pytest.approx(0.5, abs=5e-3)
    assert h >= 0.5 - 1e-12  # the outer vertices are 0.5 from the inner sphere at least
    assert hausdorff(b, a) == h


def test_hausdorff_uses_point_to_triangle_distance():
    # a flat square and the same square shifted within its plane by half a
    # vertex spacing: vertex-to-vertex distance 0.5, surface distance 0 inside
    i, j = np.meshgrid(np.arange(5.0), np.arange(5.0), indexing="ij")
    v = np.stack([i.ravel(), j.ravel(), 0 * i.ravel()], 1)
    _, f = random_sheet(3, n=5, keep=1.0)
    a = Mesh(v, f)
    b = Mesh(v * [1.0, 1.0, 0.0] + [0.0, 0.0, 0.25], f)
    assert hausdorff(a, b) == pytest.approx(0.25, abs=1e-12)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("level", [1, 2, 3])
def test_hausdorff_matches_naive_lattice(seed, level):
    va, fa = random_sheet(seed, n=4, keep=0.8)
    vb, fb = random_sheet(seed + 100, n=4, keep=0.8)
    assert hausdorff((va, fa), (vb, fb), level=level) == pytest.approx(
        naive_hausdorff(va, fa, vb, fb, level), rel=1e-10, abs=1e-12)


def test_hausdorff_bounds_against_dense_sampling_and_scipy():
    from scipy.spatial.distance import directed_hausdorff

    rng = np.random.default_rng(7)
    va, fa = random_sheet(1, n=5, keep=1.0)
    vb, fb = random_sheet(2, n=5, keep=1.0)
    level = 4
    h = hausdorff((va, fa), (vb, fb), level=level)
    dense = naive_sampled_hausdorff(va, fa, vb, fb, 3000, rng)
    longest = max(np.linalg.norm(v[f] - v[np.roll(f, -1, axis=1)], axis=2).max()
                  for v, f in ((va, fa), (vb, fb)))
    # dense sampling of both sides sits within the sampling errors of the exact value
    assert h <= dense + 0.05 and dense <= h + longest / level + 0.05
    # vertex-to-vertex distances can only overestimate the vertex-to-surface ones
    vertex_only = max(directed_hausdorff(va, vb)[0], directed_hausdorff(vb, va)[0])
    assert hausdorff((va, fa), (vb, fb), level=1) <= vertex_only + 1e-12


@pytest.mark.parametrize("seed", range(5))
def test_distance_matches_naive(seed):
    rng = np.random.default_rng(seed)
    v, f = random_soup(seed, n_vertices=8, n_faces=12)
    # add a degenerate (collinear) triangle and a zero-length one
    v = np.concatenate([v, [[0, 0, 0], [1, 1, 1], [2, 2, 2], [0.5, 0.5, 0.5]]])
    f = np.concatenate([f, [[8, 9, 10]], [[11, 11, 11]]])
    pts = rng.normal(size=(60, 3)) * 1.5
    pts = np.concatenate([pts, v])
    np.testing.assert_allclose(Mesh(v, f).distance(pts), naive_distance(pts, v, f),
                               rtol=1e-10, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), scale=st.floats(1e-3, 1e3))
def test_distance_matches_naive_hypothesis(seed, scale):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(9, 3)) * scale
    f = np.array([rng.choice(9, 3, replace=False) for _ in range(6)])
    pts = rng.normal(size=(20, 3)) * scale * 2
    np.testing.assert_allclose(Mesh(v, f).distance(pts), naive_distance(pts, v, f),
                               rtol=1e-9, atol=1e-12 * scale)


def test_distance_on_a_larger_mesh_matches_brute_force():
    m = icosphere(radius=1.0, nsub=3)
    rng = np.random.default_rng(3)
    pts = np.concatenate([rng.normal(size=(8, 3)) * 2.0, rng.normal(size=(4, 3)) * 1e-3])
    np.testing.assert_allclose(m.distance(pts), naive_distance(pts, m.vertices, m.faces),
                               rtol=1e-10, atol=1e-12)


def test_distance_with_stacked_and_clustered_faces():
    # many copies of one face (equal centroids) and exponentially spaced
    # faces stress the hierarchy's split rules
    rng = np.random.default_rng(5)
    tri = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    scales = 2.0 ** -np.arange(30)
    v = np.concatenate([tri] * 40 + [tri * s + [3, 0, 0] for s in scales])
    f = np.arange(v.shape[0]).reshape(-1, 3)
    pts = np.concatenate([rng.normal(size=(15, 3)), [[3.0, 0, 1e-9], [3.1, 0.05, 0.2]]])
    np.testing.assert_allclose(Mesh(v, f).distance(pts), naive_distance(pts, v, f),
                               rtol=1e-10, atol=1e-15)


# --------------------------------------------------------------------------- #
# editing and pyvista                                                         #
# --------------------------------------------------------------------------- #

def test_weld_a_triangle_soup():
    m = icosphere(nsub=2)
    soup = Mesh(m.vertices[m.faces].reshape(-1, 3), np.arange(3 * m.n_faces).reshape(-1, 3))
    assert not soup.is_watertight() and soup.n_components() == m.n_faces
    welded = soup.weld()
    assert welded.n_vertices == m.n_vertices and welded.is_watertight()
    assert welded.euler_characteristic() == 2
    rng = np.random.default_rng(0)
    jittered = Mesh(soup.vertices + rng.normal(scale=1e-9, size=soup.vertices.shape), soup.faces)
    assert jittered.weld(tol=1e-6).is_watertight()
    assert jittered.weld().n_vertices == soup.n_vertices


def test_weld_drops_collapsed_faces():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1e-12, 0, 0]])
    m = Mesh(v, [[0, 1, 2], [0, 3, 2]]).weld(tol=1e-9)
    assert m.n_faces == 1 and m.n_vertices == 3


def test_pyvista_round_trip():
    m = icosphere(nsub=2)
    poly = m.to_pyvista()
    assert poly.n_points == m.n_vertices and poly.n_cells == m.n_faces
    back = Mesh.from_pyvista(poly)
    np.testing.assert_array_equal(back.vertices, m.vertices)
    np.testing.assert_array_equal(back.faces, m.faces)
    n = Mesh(m.vertices, m.faces, normals=m.vertices).to_pyvista()
    np.testing.assert_array_equal(Mesh.from_pyvista(n).normals, m.vertices)


def test_from_pyvista_triangulates_quads():
    plane = pv.Plane(i_resolution=3, j_resolution=2)
    m = Mesh.from_pyvista(plane)
    assert m.n_faces == 12
    assert m.area() == pytest.approx(1.0)
    assert len(m.boundary_loops()) == 1
    with pytest.raises(TypeError, match="dataset"):
        Mesh.from_pyvista(np.zeros((3, 3)))


# --------------------------------------------------------------------------- #
# bad input, no aliasing                                                      #
# --------------------------------------------------------------------------- #

@pytest.mark.parametrize("vertices, faces, exc, words", [
    (np.zeros((4, 2)), [[0, 1, 2]], ValueError, "vertices"),
    (np.zeros(12), [[0, 1, 2]], ValueError, "vertices"),
    ([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], ValueError, "vertices"),
    ([[0, 0, np.inf], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], ValueError, "vertices"),
    (np.array([["a", "b", "c"]] * 3), [[0, 1, 2]], TypeError, "vertices"),
    (None, [[0, 1, 2]], TypeError, "vertices"),
    (np.zeros((3, 3)), np.array([[0.0, 1.0, 2.0]]), TypeError, "faces"),
    (np.zeros((3, 3)), np.array([[True, False, True]]), TypeError, "faces"),
    (np.zeros((3, 3)), [[0, 1, 3]], ValueError, "faces"),
    (np.zeros((3, 3)), [[0, -1, 2]], ValueError, "faces"),
    (np.zeros((3, 3)), [[0, 1, 2, 0]], ValueError, "faces"),
    (np.zeros((3, 3)), [0, 1, 2], ValueError, "faces"),
    (np.zeros((3, 3)), [[0, 1, 2], [0, 1]], ValueError, "faces"),
    (np.zeros((3, 3)), "012", TypeError, "faces"),
    (np.zeros((3, 3)), None, TypeError, "faces"),
])
def test_bad_mesh_input(vertices, faces, exc, words):
    with pytest.raises(exc, match=words):
        Mesh(vertices, faces)


def test_bad_normals_and_options():
    v, f = tetrahedron()
    with pytest.raises(ValueError, match="normals"):
        Mesh(v, f, normals=np.ones((3, 3)))
    with pytest.raises(ValueError, match="normals"):
        Mesh(v, f, normals=np.full((4, 3), np.nan))
    m = Mesh(v, f)
    with pytest.raises(ValueError, match="level"):
        hausdorff(m, m, level=0)
    with pytest.raises(TypeError, match="level"):
        hausdorff(m, m, level=1.5)
    with pytest.raises(TypeError, match="b"):
        hausdorff(m, "mesh")
    with pytest.raises(ValueError, match="tol"):
        m.weld(tol=-1.0)
    with pytest.raises(ValueError, match="points"):
        m.distance(np.zeros((2, 2)))


def test_mesh_never_aliases_its_inputs():
    v, f = tetrahedron()
    nrm = v.copy()
    v0, f0, n0 = v.copy(), f.copy(), nrm.copy()
    m = Mesh(v, f, normals=nrm)
    m.euler_characteristic(), m.boundary_loops(), m.area(), m.volume(), hausdorff(m, m)
    m.weld(), m.remove_degenerate(), m.to_pyvista()
    np.testing.assert_array_equal(v, v0)
    np.testing.assert_array_equal(f, f0)
    np.testing.assert_array_equal(nrm, n0)
    v[0, 0] = 99.0
    f[0, 0] = 3
    assert m.vertices[0, 0] == 0.0 and m.faces[0, 0] == 0
    for arr in (m.vertices, m.faces, m.normals, m.edges()):
        assert not arr.flags.writeable
    loops = Mesh(*disc()).boundary_loops()
    loops[0] = None  # the returned list is the caller's own


# --------------------------------------------------------------------------- #
# Polylines                                                                   #
# --------------------------------------------------------------------------- #

SQUARE = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], dtype=float)


def test_polylines_basics():
    open_line = np.array([[0, 0], [3, 4]], dtype=float)
    lines = Polylines([SQUARE, open_line])
    assert len(lines) == 2 and lines.dim == 2
    np.testing.assert_array_equal(lines.closed, [True, False])
    assert lines.n_points == 7
    assert lines.segments.shape == (5, 2, 2)
    np.testing.assert_array_equal(lines.segments[3], [[0, 1], [0, 0]])
    np.testing.assert_array_equal(lines.segments[4], [[0, 0], [3, 4]])
    assert lines.length() == pytest.approx(9.0)
    np.testing.assert_allclose(lines.length(per_line=True), [4.0, 5.0])
    np.testing.assert_array_equal(lines[0], SQUARE)
    assert [a.shape for a in lines] == [(5, 2), (2, 2)]
    sub = lines[1:]
    assert isinstance(sub, Polylines) and len(sub) == 1 and not sub.closed[0]
    assert "2 lines" in repr(lines)


def test_polylines_closing_and_flags():
    lines = Polylines([SQUARE[:-1]], closed=True)
    np.testing.assert_array_equal(lines[0], SQUARE)
    assert Polylines([SQUARE], closed=[False]).closed.tolist() == [False]
    assert Polylines([SQUARE], closed=np.array([True])).n_points == 5
    assert Polylines([SQUARE[:-1]]).closed.tolist() == [False]


def test_polylines_3d_empty_and_copy():
    line = np.array([[0, 0, 0], [0, 0, 2.0]])
    lines = Polylines([line])
    assert lines.dim == 3 and lines.length() == 2.0
    empty = Polylines([])
    assert len(empty) == 0 and empty.segments.shape == (0, 2, 2) and empty.length() == 0.0
    assert Polylines([], dim=3).segments.shape == (0, 2, 3)
    assert len(Polylines(lines)) == 1


def test_polylines_to_pyvista():
    lines = Polylines([SQUARE, np.array([[0, 0], [3, 4.0]])])
    poly = lines.to_pyvista()
    assert poly.n_points == 6 and poly.n_lines == 2
    np.testing.assert_array_equal(poly.points[:, 2], 0.0)
    assert poly.lines.tolist() == [5, 0, 1, 2, 3, 0, 2, 4, 5]
    assert Polylines([]).to_pyvista().n_points == 0


@pytest.mark.parametrize("lines, kwargs, exc, words", [
    (SQUARE, {}, TypeError, "list"),
    (None, {}, TypeError, "lines"),
    ([SQUARE, np.zeros((3, 3))], {}, ValueError, "columns"),
    ([np.zeros((3, 4))], {}, ValueError, "columns"),
    ([np.zeros((1, 2))], {}, ValueError, "at least 2"),
    ([np.zeros((2, 2))], {"closed": True}, ValueError, "at least 3"),
    ([np.array([[0, 0], [np.nan, 1]])], {}, ValueError, "lines\\[0\\]"),
    ([np.array([[0, 0], [np.inf, 1]])], {}, ValueError, "lines\\[0\\]"),
    ([np.array([["a", "b"], ["c", "d"]])], {}, TypeError, "lines\\[0\\]"),
    ([np.zeros(4)], {}, ValueError, "lines\\[0\\]"),
    ([SQUARE], {"closed": [True, False]}, ValueError, "closed"),
    ([SQUARE], {"closed": [1]}, ValueError, "closed"),
    ([], {"dim": 4}, ValueError, "dim"),
])
def test_bad_polylines_input(lines, kwargs, exc, words):
    with pytest.raises(exc, match=words):
        Polylines(lines, **kwargs)


def test_polylines_never_alias_inputs():
    square = SQUARE.copy()
    lines = Polylines([square])
    _ = lines.segments, lines.length(), lines.to_pyvista()
    np.testing.assert_array_equal(square, SQUARE)
    square[0, 0] = 7.0
    assert lines[0][0, 0] == 0.0
    assert not lines[0].flags.writeable and not lines.closed.flags.writeable
    with pytest.raises(TypeError, match="index"):
        lines["a"]


def test_mesh_from_kernel_wraps_without_copies_and_freezes():
    v = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    f = np.array([[0, 1, 2]], dtype=np.int64)
    mesh = Mesh._from_kernel(v, f)
    # read-only views of the kernel's own arrays (volvis_ref._validate.read_only), no copies
    assert mesh.vertices.base is v and mesh.faces.base is f and mesh.normals is None
    assert not mesh.vertices.flags.writeable and not mesh.faces.flags.writeable
    assert mesh.area() == pytest.approx(0.5)
