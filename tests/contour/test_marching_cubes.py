"""marching_cubes: naive twin, scikit-image, analytic areas and normals,
the topology of the trilinear interpolant, ties, masks, NaN, bad input."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import volvis_ref as vr
from tests.naive.marching_cubes import naive_marching_cubes
from volvis_ref.contour import MarchingCubesMemoryError, marching_cubes
from volvis_ref.contour import mc_tables as T
from volvis_ref.mesh import Mesh

METHODS = ["lorensen", "asymptotic", "topological"]


def _canonical(vertices, faces, decimals=9):
    """Vertices sorted, faces renumbered, rotated to start at their lowest
    index (orientation kept) and sorted."""
    v = np.round(np.asarray(vertices), decimals)
    order = np.lexsort(v.T[::-1])
    rank = np.empty(len(v), dtype=np.int64)
    rank[order] = np.arange(len(v))
    f = rank[np.asarray(faces)]
    shift = np.argmin(f, axis=1)
    f = np.stack([np.roll(row, -s) for row, s in zip(f, shift)]) if len(f) else f
    f = f[np.lexsort(f.T[::-1])] if len(f) else f
    return v[order], f


def _random_field(rng, shape, border=None):
    f = rng.uniform(-1.0, 1.0, shape)
    if border is not None:
        f[[0, -1], :, :] = border
        f[:, [0, -1], :] = border
        f[:, :, [0, -1]] = border
    return f


# --------------------------------------------------------------------- naive twin
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_kernel_equals_naive_twin(method, seed):
    rng = np.random.default_rng(seed)
    shape = tuple(rng.integers(3, 8, 3))
    f = _random_field(rng, shape)
    spacing, origin = (0.5, 1.0, 2.0), (1.0, -2.0, 0.5)
    mesh = marching_cubes(f, 0.1, method=method, spacing=spacing, origin=origin)
    v, fa = naive_marching_cubes(f, 0.1, method=method, spacing=spacing, origin=origin)
    assert mesh.n_vertices == len(v) and mesh.n_faces == len(fa)
    cv, cf = _canonical(mesh.vertices, mesh.faces)
    nv, nf = _canonical(v, fa)
    np.testing.assert_allclose(cv, nv, atol=1e-9)
    np.testing.assert_array_equal(cf, nf)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_kernel_equals_naive_twin_next_to_constant_rows(method, sign):
    # rows of constant sign next to a few varying ones: the kernel skips
    # constant rows in its per-point pass, and the cubes beside them must
    # still see their corners' signs
    rng = np.random.default_rng(11)
    f = np.full((6, 7, 9), sign)
    f[3, 4, :] = rng.uniform(-1.0, 1.0, 9)
    f[1, 1, 2:5] = -sign
    f[4, 0, :] = -sign
    spacing = (1.0, 0.5, 2.0)
    mesh = marching_cubes(f, 0.05, method=method, spacing=spacing)
    v, fa = naive_marching_cubes(f, 0.05, method=method, spacing=spacing)
    assert len(fa) > 0
    assert mesh.n_vertices == len(v) and mesh.n_faces == len(fa)
    cv, cf = _canonical(mesh.vertices, mesh.faces)
    nv, nf = _canonical(v, fa)
    np.testing.assert_allclose(cv, nv, atol=1e-9)
    np.testing.assert_array_equal(cf, nf)

@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), method=st.sampled_from(METHODS),
       shape=st.tuples(st.integers(2, 6), st.integers(2, 6), st.integers(2, 6)))
def test_kernel_equals_naive_twin_hypothesis(seed, method, shape):
    f = _random_field(np.random.default_rng(seed), shape).astype(np.float32)
    mesh = marching_cubes(f, 0.0, method=method, normals=False)
    v, fa = naive_marching_cubes(f, 0.0, method=method)
    cv, cf = _canonical(mesh.vertices, mesh.faces, decimals=6)
    nv, nf = _canonical(v, fa, decimals=6)
    np.testing.assert_allclose(cv, nv, atol=1e-6)
    np.testing.assert_array_equal(cf, nf)


def test_result_does_not_depend_on_thread_count():
    import numba

    f = vr.datasets.gyroid(shape=(40, 33, 27)).values
    n = numba.get_num_threads()
    a = marching_cubes(f, 0.1)
    numba.set_num_threads(1)
    try:
        b = marching_cubes(f, 0.1)
    finally:
        numba.set_num_threads(n)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)
    np.testing.assert_array_equal(a.normals, b.normals)


# --------------------------------------------------------------------- scikit-image
@pytest.mark.parametrize("seed", [0, 1])
def test_lorensen_counts_equal_scikit_image(seed):
    from skimage import measure

    rng = np.random.default_rng(seed)
    for shape, level in (((9, 11, 7), 0.3), ((12, 8, 10), 0.5), ((6, 6, 6), 0.7)):
        f = rng.random(shape)
        ours = marching_cubes(f, level, method="lorensen")
        v, fa, _, _ = measure.marching_cubes(f, level, method="lorensen")
        assert (ours.n_vertices, ours.n_faces) == (len(v), len(fa))
    f = vr.datasets.phantom(shape=(40, 40, 40), noise=0.05).values.copy()
    ours = marching_cubes(f, 0.5, method="lorensen")
    v, fa, _, _ = measure.marching_cubes(f, 0.5, method="lorensen")
    assert (ours.n_vertices, ours.n_faces) == (len(v), len(fa))


def _cube_polygons(vertices, faces, ids):
    """Per cube (floor of the triangle centroid, in index units), the set of
    its triangles' boundary edges as pairs of vertex ids."""
    out = {}
    tri = vertices[faces]
    cube = np.floor(tri.mean(axis=1) + 1e-9).astype(int)
    for c, f in zip(map(tuple, cube), faces):
        for m in range(3):
            e = frozenset((ids[f[m]], ids[f[(m + 1) % 3]]))
            s = out.setdefault(c, set())
            s ^= {e}
    return out


def test_lorensen_matches_scikit_image_on_an_unambiguous_sphere():
    from scipy.spatial import cKDTree
    from skimage import measure

    f = vr.datasets.sphere(shape=(30, 30, 30), radius=0.75, dtype=np.float64).values.copy()
    cases = np.zeros(tuple(n - 1 for n in f.shape), dtype=int)
    for c, (di, dj, dk) in enumerate(T.CORNERS):
        cases |= (f[di:di + 29, dj:dj + 29, dk:dk + 29] >= 0).astype(int) << c
    assert not T.AMBIGUOUS_FACES[cases].any()
    assert not np.isin(T.CLASS_OF_CASE[cases], [4, 6, 7, 10, 12, 13]).any()
    ours = marching_cubes(f, 0.0, method="lorensen")
    v, fa, _, _ = measure.marching_cubes(f, 0.0, method="lorensen")
    assert (ours.n_vertices, ours.n_faces) == (len(v), len(fa))
    dist, idx = cKDTree(v).query(ours.vertices)
    assert dist.max() < 1e-6 and len(np.unique(idx)) == len(v)
    ours_ids = idx                      # our vertex -> skimage's vertex
    a = _cube_polygons(ours.vertices, ours.faces, ours_ids)
    b = _cube_polygons(v, fa, np.arange(len(v)))
    assert a == b                       # the same polygon in every cube
    # the same triangles up to order and orientation wherever the polygon
    # is a triangle; larger polygons may use other diagonals (the tables are
    # derived, not copied), with the same number of triangles per cube
    ours_tris = {frozenset(ours_ids[t]) for t in ours.faces}
    cube = np.floor(v[fa].mean(axis=1)).astype(int)
    single = [frozenset(t) for t, c in zip(fa, map(tuple, cube)) if len(b[c]) == 3]
    assert len(single) > 100 and set(single) <= ours_tris
    def cube_of(verts, faces):
        return np.floor(verts[faces].mean(axis=1)).astype(int)

    ca = np.unique(cube_of(ours.vertices, ours.faces), axis=0, return_counts=True)
    cb = np.unique(cube_of(v, fa), axis=0, return_counts=True)
    np.testing.assert_array_equal(ca[0], cb[0])
    np.testing.assert_array_equal(ca[1], cb[1])


# --------------------------------------------------------------------- analytic truths
def _ellipsoid_area(a, b, c):
    """Exact area (Legendre's form with incomplete elliptic integrals)."""
    from scipy.special import ellipeinc, ellipkinc

    a, b, c = sorted((a, b, c), reverse=True)
    phi = np.arccos(c / a)
    m = a * a * (b * b - c * c) / (b * b * (a * a - c * c))
    s = np.sin(phi)
    return 2 * np.pi * c * c + 2 * np.pi * a * b / s * (
        ellipeinc(phi, m) * s * s + ellipkinc(phi, m) * np.cos(phi) ** 2)


def test_exact_ellipsoid_area_formula_against_a_sphere_and_quadrature():
    assert np.isclose(_ellipsoid_area(1, 1, 1 - 1e-9), 4 * np.pi, rtol=1e-6)
    from scipy.integrate import dblquad

    a, b, c = 0.9, 0.6, 0.4

    def integrand(phi, theta):
        st, ct, sp, cp = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
        n = np.array([b * c * st * st * cp, a * c * st * st * sp, a * b * st * ct])
        return np.linalg.norm(n)

    num, _ = dblquad(integrand, 0, np.pi, 0, 2 * np.pi)
    assert np.isclose(num, _ellipsoid_area(a, b, c), rtol=1e-7)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("spacing,rtol", [(None, 0.01), ((0.02, 0.035, 0.05), 0.015)])
def test_ellipsoid_area(method, spacing, rtol):
    semi = (0.9, 0.6, 0.4)
    shape = (64, 64, 64) if spacing is None else tuple(
        int(np.ceil(2.0 / s)) + 1 for s in spacing)
    field = vr.datasets.ellipsoid(shape=shape, semi_axes=semi, spacing=spacing,
                                  dtype=np.float64)
    mesh = marching_cubes(field.values, 0.0, spacing=field.spacing, origin=field.origin,
                          method=method)
    truth = _ellipsoid_area(*semi)
    assert mesh.is_watertight() and mesh.euler_characteristic() == 2
    assert truth * (1 - rtol) < mesh.area() < truth
    assert np.isclose(mesh.volume(), 4 / 3 * np.pi * np.prod(semi), rtol=0.02)


def test_normals_on_an_anisotropic_ellipsoid():
    semi = np.array([0.9, 0.6, 0.4])
    field = vr.datasets.ellipsoid(shape=(50, 70, 25), semi_axes=semi,
                                  spacing=(0.04, 0.03, 0.09), dtype=np.float64)
    mesh = marching_cubes(field.values, 0.0, spacing=field.spacing, origin=field.origin)
    x = mesh.vertices
    truth = x / semi ** 2
    truth /= np.linalg.norm(truth, axis=1, keepdims=True)
    cos = np.sum(truth * mesh.normals, axis=1)
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0)
    angle = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    assert np.median(angle) < 1.0 and angle.max() < 10.0
    # face orientation agrees with the vertex normals (outwards)
    tri = x[mesh.faces]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    vn = mesh.normals[mesh.faces].sum(axis=1)
    assert np.mean(np.sum(fn * vn, axis=1) > 0) > 0.999
    # skimage-style index-space gradients scaled afterwards would be off by degrees
    assert np.mean(angle) < 0.5


# --------------------------------------------------------------------- trilinear topology
def _embed(values, pad=1):
    grid = -np.ones((2 + 2 * pad,) * 3)
    for c, (di, dj, dk) in enumerate(T.CORNERS):
        grid[pad + di, pad + dj, pad + dk] = values[c]
    return grid


def _trilinear_truth(grid, level, n=12):
    """Components and Euler characteristic of the trilinear interpolant's
    level set, from a fine resampling contoured with lorensen; None if that
    fine surface is not closed (then the sample is not decisive)."""
    m = grid.shape[0]
    for k in (n, n + 1):            # a second, staggered sampling if the first is not decisive
        u = np.linspace(0, m - 1, (m - 1) * k + 1)
        pts = np.stack(np.meshgrid(u, u, u, indexing="ij"), axis=-1).reshape(-1, 3)
        fine = vr.interpolate.trilinear(grid, pts).reshape((len(u),) * 3)
        if np.any(fine == level):
            continue
        mesh = marching_cubes(fine, level, method="lorensen", normals=False)
        if mesh.is_watertight():
            return mesh.n_components(), mesh.euler_characteristic()
    return None


def _topology(grid, method):
    mesh = marching_cubes(grid, 0.0, method=method, normals=False)
    assert mesh.is_watertight() and mesh.is_manifold() and mesh.is_oriented()
    assert len(mesh.boundary_loops()) == 0
    return mesh.n_components(), mesh.euler_characteristic()


@pytest.mark.parametrize("neg,expected", [(-0.1, (1, 2)), (-1.0, (2, 4))])
def test_body_diagonal_tunnel(neg, expected):
    """Case 4: corners 0 and 7 positive. The interpolant joins them through the
    centre when its value there (the mean of the corners) is positive."""
    v = [neg] * 8
    v[0] = v[7] = 1.0
    grid = _embed(v)
    assert _topology(grid, "topological") == expected
    assert _topology(grid, "asymptotic") == (2, 4)
    assert _trilinear_truth(grid, 0.0) == expected


def _stable_ambiguous_cells(rng, count, eps=0.03):
    """Random cells with an ambiguity whose topological configuration does
    not change under perturbations of size eps (so a fine resampling
    resolves them)."""
    out = []
    while len(out) < count:
        v = rng.uniform(-1, 1, 8)
        case = sum(1 << c for c in range(8) if v[c] >= 0)
        if not (T.AMBIGUOUS_FACES[case].any()
                or T.CLASS_OF_CASE[case] in (4, 6, 7, 10, 12, 13)):
            continue
        cfg = T.cell_config(v, "topological")
        if all(T.cell_config(v + rng.uniform(-eps, eps, 8), "topological") == cfg
               for _ in range(8)):
            out.append(v)
    return out


def test_topological_matches_trilinear_interpolant_on_random_ambiguous_cells():
    rng = np.random.default_rng(7)
    decisive = 0
    for v in _stable_ambiguous_cells(rng, 30):
        grid = _embed(v)
        truth = _trilinear_truth(grid, 0.0, n=10)
        topo = _topology(grid, "topological")
        _topology(grid, "asymptotic")
        if truth is None:
            continue
        decisive += 1
        assert topo == truth, (v.tolist(), topo, truth)
    assert decisive >= 25


def test_every_ambiguous_class_and_face_pattern_against_the_interpolant():
    """For each ambiguous class and each pattern of joined faces that random
    cells realise: components and Euler characteristic for both methods,
    the topological one equal to the interpolant's."""
    rng = np.random.default_rng(11)
    seen = {}
    for _ in range(4000):
        v = rng.uniform(-1, 1, 8)
        case = sum(1 << c for c in range(8) if v[c] >= 0)
        cls = int(T.CLASS_OF_CASE[case])
        if cls not in (3, 4, 6, 7, 10, 12, 13):
            continue
        cfg = T.cell_config(v, "topological")
        key = (cls, T.cell_config(v, "asymptotic") - 0, cfg)
        if key in seen:
            continue
        if not all(T.cell_config(v + rng.uniform(-0.03, 0.03, 8), "topological") == cfg
                   for _ in range(6)):
            continue
        seen[key] = v
    classes = {k[0] for k in seen}
    assert classes == {3, 4, 6, 7, 10, 12, 13}
    checked = 0
    tunnels = 0
    keys = list(seen)
    # every configuration whose interior differs from the asymptotic one, and a
    # random selection of the others
    interior = [k for k in keys if T.config_triangles(k[1]) != T.config_triangles(k[2])]
    others = [k for k in keys if k not in interior]
    rng2 = np.random.default_rng(0)
    picked = interior + [others[i] for i in rng2.permutation(len(others))[:30]]
    for key in picked:
        v = seen[key]
        grid = _embed(v)
        truth = _trilinear_truth(grid, 0.0, n=10)
        topo = _topology(grid, "topological")
        asym = _topology(grid, "asymptotic")
        if truth is not None:
            checked += 1
            assert topo == truth, (key, v.tolist())
            tunnels += asym != truth
    assert checked >= 0.9 * len(picked)
    assert len(interior) >= 5 and tunnels >= 5


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1),
       shape=st.tuples(st.integers(3, 9), st.integers(3, 9), st.integers(3, 9)),
       method=st.sampled_from(["asymptotic", "topological"]))
def test_random_fields_negative_on_the_border_give_closed_manifolds(seed, shape, method):
    f = _random_field(np.random.default_rng(seed), shape, border=-0.5)
    mesh = marching_cubes(f, 0.0, method=method, normals=False)
    assert mesh.is_watertight() and mesh.is_manifold() and mesh.is_oriented()
    if mesh.n_faces:
        assert mesh.volume() > 0


def test_lorensen_has_holes_where_the_others_are_closed():
    rng = np.random.default_rng(5)
    holes = 0
    for _ in range(20):
        f = _random_field(rng, (8, 8, 8), border=-0.5)
        holes += len(marching_cubes(f, 0.0, method="lorensen").boundary_loops())
        assert marching_cubes(f, 0.0, method="asymptotic").is_watertight()
    assert holes > 0


# --------------------------------------------------------------------- ties
@pytest.mark.parametrize("method", ["asymptotic", "topological"])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_level_equal_to_data_values_gives_a_closed_surface(method, seed):
    rng = np.random.default_rng(seed)
    f = rng.integers(0, 3, (9, 8, 10)).astype(np.int16)
    f[[0, -1]] = 0
    f[:, [0, -1]] = 0
    f[:, :, [0, -1]] = 0
    mesh = marching_cubes(f, 1, method=method)
    assert mesh.is_watertight() and mesh.is_manifold()
    key = np.sort(mesh.faces, axis=1)
    assert len(np.unique(key, axis=0)) == len(key)         # no duplicate faces
    assert np.all(np.isfinite(mesh.normals))
    # vertices on grid points at the level lie exactly on them
    on_grid = np.all(mesh.vertices == np.round(mesh.vertices), axis=1)
    assert on_grid.any()


# --------------------------------------------------------------------- mask, NaN, sizes
def test_mask_per_cube_and_per_point():
    f = vr.datasets.sphere(shape=(20, 20, 20)).values
    full = marching_cubes(f, 0.0)
    same = marching_cubes(f, 0.0, mask=np.ones((19, 19, 19), dtype=bool))
    np.testing.assert_array_equal(full.faces, same.faces)
    cubes = np.ones((19, 19, 19), dtype=bool)
    cubes[:10] = False
    half = marching_cubes(f, 0.0, mask=cubes)
    assert 0 < half.n_faces < full.n_faces
    assert half.vertices[:, 0].min() >= -1 + 10 * 2 / 19 - 1e-9
    assert half.n_vertices == len(np.unique(half.faces))   # no unused vertices
    points = np.ones(f.shape, dtype=bool)
    points[10] = False       # cubes 9 and 10 along i touch this slice
    cut = marching_cubes(f, 0.0, mask=points)
    assert len(cut.boundary_loops()) == 2


def _gradient_nan_aware(f, spacing):
    """np.gradient(f, *spacing) (central inside, one-sided at the border),
    also one-sided next to NaN and 0 where both neighbours are NaN."""
    out = []
    for a in range(3):
        g = np.zeros(f.shape)
        x = np.moveaxis(f, a, 0)
        y = np.moveaxis(g, a, 0)
        n, h = x.shape[0], spacing[a]
        for i in range(n):
            lo = x[i - 1] if i > 0 else np.full(x.shape[1:], np.nan)
            hi = x[i + 1] if i < n - 1 else np.full(x.shape[1:], np.nan)
            ok_lo, ok_hi = ~np.isnan(lo), ~np.isnan(hi)
            y[i] = np.where(ok_lo & ok_hi, (hi - lo) / (2 * h),
                            np.where(ok_hi, (hi - x[i]) / h,
                                     np.where(ok_lo, (x[i] - lo) / h, 0.0)))
        out.append(g)
    return np.stack(out, axis=-1)


def _expected_normals(f, level, vertices, spacing, origin):
    """-grad f / |grad f| interpolated along each vertex's grid edge."""
    u = (vertices - np.asarray(origin)) / np.asarray(spacing)
    base = np.floor(u + 1e-9).astype(int)
    frac = u - base
    axis = np.argmax(frac, axis=1)
    t = frac[np.arange(len(u)), axis]
    end = base.copy()
    end[np.arange(len(u)), axis] += 1
    end = np.minimum(end, np.array(f.shape) - 1)
    g = _gradient_nan_aware(f, spacing)
    gi = g[tuple(base.T)] * (1 - t)[:, None] + g[tuple(end.T)] * t[:, None]
    n = -gi / np.linalg.norm(gi, axis=1, keepdims=True)
    return n


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_normals_are_the_interpolated_physical_gradient(method, dtype):
    rng = np.random.default_rng(7)
    f = rng.uniform(-1.0, 1.0, (9, 11, 8)).astype(dtype)
    spacing, origin = (0.5, 1.5, 0.8), (1.0, -2.0, 0.5)
    level = 0.0123                      # no sample equals it: no vertex on a grid point
    mesh = marching_cubes(f, level, method=method, spacing=spacing, origin=origin)
    # interior (centroid) vertices of the topological tables have no single edge
    u = (mesh.vertices - np.asarray(origin)) / np.asarray(spacing)
    on_edge = np.sum(np.abs(u - np.round(u)) > 1e-9, axis=1) == 1
    assert on_edge.sum() > 100
    n = _expected_normals(f.astype(np.float64), level, mesh.vertices[on_edge], spacing,
                          origin)
    np.testing.assert_allclose(mesh.normals[on_edge], n, atol=1e-9)


def test_normals_next_to_nan_are_one_sided():
    rng = np.random.default_rng(3)
    f = rng.uniform(-1.0, 1.0, (10, 9, 12))
    f[rng.random(f.shape) < 0.08] = np.nan
    spacing = (1.0, 0.7, 1.3)
    mesh = marching_cubes(f, 0.0123, method="lorensen", spacing=spacing)
    assert mesh.n_vertices > 100
    n = _expected_normals(f, 0.0123, mesh.vertices, spacing, (0.0, 0.0, 0.0))
    ok = np.all(np.isfinite(n), axis=1)            # a zero interpolated gradient: no truth
    assert ok.mean() > 0.95
    np.testing.assert_allclose(mesh.normals[ok], n[ok], atol=1e-9)


def test_nan_cells_are_skipped():
    f = vr.datasets.sphere(shape=(24, 24, 24), dtype=np.float64).values.copy()
    f[12, 12, 0:5] = np.nan
    f[5, 12, 12] = np.nan
    mesh = marching_cubes(f, 0.0)
    assert np.all(np.isfinite(mesh.vertices)) and np.all(np.isfinite(mesh.normals))
    assert mesh.n_faces > 0 and len(mesh.boundary_loops()) >= 1
    assert mesh.n_vertices == len(np.unique(mesh.faces))


def test_empty_result_and_float32():
    f = np.zeros((4, 5, 6), dtype=np.float32)
    mesh = marching_cubes(f, 1.0)
    assert mesh.n_faces == 0 and mesh.n_vertices == 0
    assert mesh.vertices.dtype == np.float64 and mesh.faces.dtype == np.int64


def test_memory_error_is_catchable_and_says_the_size():
    from volvis_ref.contour.marching_cubes import _allocate

    with pytest.raises(MemoryError) as info:
        _allocate((2 ** 45, 3), np.float64, "the vertices")
    assert isinstance(info.value, MarchingCubesMemoryError)
    assert info.value.nbytes == 2 ** 45 * 24
    assert "MiB" in str(info.value)


# --------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs,exc,word", [
    (dict(volume=np.zeros((4, 4))), ValueError, "volume"),
    (dict(volume=np.zeros((1, 4, 4))), ValueError, "volume"),
    (dict(volume=np.zeros((4, 4, 4, 4))), ValueError, "volume"),
    (dict(volume=np.full((3, 3, 3), np.inf)), ValueError, "volume"),
    (dict(volume=np.array([[["a"]]])), TypeError, "volume"),
    (dict(level=np.nan), ValueError, "level"),
    (dict(level=np.inf), ValueError, "level"),
    (dict(level="0"), TypeError, "level"),
    (dict(spacing=(1, 1)), ValueError, "spacing"),
    (dict(spacing=(1, 0, 1)), ValueError, "spacing"),
    (dict(origin=(0, 0, 0, 0)), ValueError, "origin"),
    (dict(method="lewiner"), ValueError, "method"),
    (dict(normals=1), TypeError, "normals"),
    (dict(mask=np.ones((3, 3, 3))), TypeError, "mask"),
    (dict(mask=np.ones((2, 3, 3), dtype=bool)), ValueError, "mask"),
])
def test_bad_input(kwargs, exc, word):
    args = dict(volume=np.zeros((3, 3, 3)), level=0.0)
    args.update(kwargs)
    volume, level = args.pop("volume"), args.pop("level")
    with pytest.raises(exc, match=word):
        marching_cubes(volume, level, **args)


def test_inputs_not_modified():
    rng = np.random.default_rng(0)
    f = rng.uniform(-1, 1, (6, 7, 5)).astype(np.float32)
    mask = rng.random((5, 6, 4)) > 0.2
    spacing = np.array([1.0, 2.0, 0.5])
    origin = np.array([0.0, 1.0, 2.0])
    copies = [a.copy() for a in (f, mask, spacing, origin)]
    mesh = marching_cubes(f, 0.0, spacing=spacing, origin=origin, mask=mask)
    for a, b in zip((f, mask, spacing, origin), copies):
        np.testing.assert_array_equal(a, b)
    assert not mesh.vertices.flags.writeable
    assert isinstance(mesh, Mesh)
