"""Screened Poisson on the adaptive octree: kernels against dense twins, meshes against truths."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import volvis_ref as vr
import volvis_ref.reconstruct.poisson  # noqa: F401  (the module, shadowed by the function)
from volvis_ref.reconstruct import _octree_kernels, _poisson_kernels, poisson
from volvis_ref.reconstruct import _octree_poisson as OP

P = sys.modules["volvis_ref.reconstruct.poisson"]
B = _octree_kernels.B


def _knot(n=20000, rng=0):
    return vr.datasets.sample_knot_tube(n, tube_radius=0.4, rng=rng)


def _solve(pts, nrm, depth, dense_depth, **kw):
    p, n = P._check_inputs(pts, nrm)
    area = P._sample_areas(p)
    opts = dict(scale=1.1, screening=4.0, samples_per_node=1.5, max_cycles=20, tol=1e-2)
    opts.update(kw)
    levels, origin, level, dense = OP.octree_indicator(p, n, area, depth=depth,
                                                       dense_depth=dense_depth, **opts)
    return p, n, area, levels, origin, level


def _dense_finest(levels):
    """The finest level's indicator on its full grid, by the definition (slow twin).

    Level by level: the trilinear prolongation of the coarser grid, then the
    stored values of the active bricks written over it.
    """
    grid = None
    for lev in levels:
        n = tuple(int(v) for v in lev.n)
        if grid is None:
            grid = np.zeros(n)
        else:
            fine = np.zeros(n)
            _poisson_kernels._prolong_add(grid, fine, False)
            grid = fine
        for q, c in enumerate(lev.coords):
            lo = c * B
            hi = np.minimum(lo + B, n)
            grid[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]] = \
                lev.x[q][:hi[0] - lo[0], :hi[1] - lo[1], :hi[2] - lo[2]]
    return grid


# --------------------------------------------------------------------- kernels vs dense twins
def _full_level(shape, rng):
    nb = tuple(-(-n // B) for n in shape)
    lev = OP._Level(0.1, shape, np.ones(nb, dtype=bool))
    dense = np.zeros(shape)
    dense[1:-1, 1:-1, 1:-1] = rng.random(tuple(n - 2 for n in shape))
    return lev, dense


def _to_bricks(lev, dense):
    return OP._dense_level(dense.astype(np.float32), lev.h).x


def test_splat_rhs_matches_dense_divergence_of_staggered_splat():
    rng = np.random.default_rng(0)
    shape = (19, 17, 21)
    lev, _ = _full_level(shape, rng)
    u = rng.uniform(2.5, 14.5, size=(40, 3))
    nrm = rng.normal(size=(40, 3))
    width = rng.uniform(1.0, 2.5, size=40)
    screen = rng.uniform(0.5, 2.0, size=40)
    h = 0.1
    rhs = np.zeros((lev.n_bricks, B, B, B), dtype=np.float32)
    s = np.zeros_like(rhs)
    _octree_kernels._splat_rhs(u, np.ascontiguousarray(nrm / h), width, screen, lev.idx, lev.n,
                               rhs, s)
    v = []
    for a in range(3):
        sh = np.array(shape, dtype=np.int64)
        sh[a] -= 1
        v.append(_poisson_kernels._splat_staggered(u, np.ascontiguousarray(nrm[:, a]), width, a,
                                                   sh))
    div = np.empty(shape)
    _poisson_kernels._divergence(v[0], v[1], v[2], h, div)
    sd = np.zeros(shape)
    _poisson_kernels._splat_trilinear_add(u, screen, sd)
    sd[[0, -1], :, :] = 0
    sd[:, [0, -1], :] = 0
    sd[:, :, [0, -1]] = 0
    np.testing.assert_allclose(_dense_finest([_with_x(lev, rhs)]), div + 0.5 * sd,
                               rtol=1e-4, atol=1e-4 * np.abs(div).max())
    np.testing.assert_allclose(_dense_finest([_with_x(lev, s)]), sd, rtol=1e-5, atol=1e-6)


def _with_x(lev, x):
    lev.x = x
    return lev


def test_bricked_gauss_seidel_equals_dense_red_black():
    rng = np.random.default_rng(1)
    shape = (18, 20, 17)
    lev, x0 = _full_level(shape, rng)
    b = rng.normal(size=shape)
    sdiag = rng.uniform(0, 3, size=shape)
    h2 = 0.01
    xb = _to_bricks(lev, x0)
    bb = _to_bricks(lev, b)
    ssb = _to_bricks(lev, sdiag)
    nbr = lev.neighbours()
    gslot = np.full((lev.n_bricks, 6), -1, dtype=np.int32)
    free = nbr < 0
    gslot[free] = np.arange(int(free.sum()), dtype=np.int32)
    gvals = np.zeros((int(free.sum()), B, B), dtype=np.float32)
    _octree_kernels._rbgs_bricks(xb, bb, ssb, h2, lev.coords, nbr, gslot, gvals, lev.n, 3)
    xd = x0.copy()
    dinv = 1.0 / (6.0 + h2 * sdiag)
    _poisson_kernels._rbgs(xd, b, dinv, h2, 3, False, False)
    np.testing.assert_allclose(_dense_finest([_with_x(lev, xb)]), xd, rtol=2e-5, atol=2e-5)


def test_screen_defect_is_lumped_minus_exact_screening():
    rng = np.random.default_rng(2)
    shape = (17, 17, 17)
    lev, x = _full_level(shape, rng)
    u = rng.uniform(1.5, 14.5, size=(30, 3))
    screen = rng.uniform(0.5, 2.0, size=30)
    out = np.zeros((lev.n_bricks, B, B, B), dtype=np.float32)
    _octree_kernels._screen_defect(u, screen, lev.idx, lev.n, _to_bricks(lev, x), out)
    lumped = np.zeros(shape)
    _poisson_kernels._splat_trilinear_add(u, screen, lumped)
    exact = np.zeros(shape)
    at_samples = _poisson_kernels._interp_trilinear(x, u)
    _poisson_kernels._splat_trilinear_add(u, screen * at_samples, exact)
    want = lumped * x - exact
    for a in range(3):
        idx = [slice(None)] * 3
        idx[a] = [0, -1]
        want[tuple(idx)] = 0
    np.testing.assert_allclose(_dense_finest([_with_x(lev, out)]), want, rtol=1e-4, atol=1e-5)


# --------------------------------------------------------------------- the octree
@pytest.fixture(scope="module")
def knot_octree():
    pts, nrm, dist = _knot()
    out = _solve(pts, nrm, depth=7, dense_depth=5)
    return pts, nrm, dist, out


def test_bands_are_closed_and_shrink_towards_the_finest_level(knot_octree):
    *_, (p, n, area, levels, origin, level) = knot_octree
    assert len(levels) == 3
    for lev in levels:
        assert np.isfinite(lev.x).all()
    # every level's band covers a smaller part of its grid than the one above
    fractions = [lev.n_bricks / lev.mask.size for lev in levels]
    assert fractions[0] == 1.0 and fractions[2] < fractions[1] < 1.0
    for coarse, fine in zip(levels[1:-1], levels[2:]):
        need = np.zeros_like(coarse.mask)
        OP._close(fine.mask, need)
        assert not (need & ~coarse.mask).any()
    # the relaxation brought each band's residual well below its right-hand side
    for lev in levels[1:]:
        assert lev.residual < 0.05


def test_descend_blocks_are_the_finest_interpolant(knot_octree):
    *_, (p, n, area, levels, origin, level) = knot_octree
    dense = _dense_finest(levels)
    coords, blocks = OP._descend(levels, level)
    assert len(coords) > 0
    for c, blk in zip(coords[::7], blocks[::7]):
        lo = c * B
        hi = np.minimum(lo + B + 1, dense.shape)
        sub = dense[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
        np.testing.assert_allclose(blk[:sub.shape[0], :sub.shape[1], :sub.shape[2]], sub,
                                   rtol=1e-5, atol=1e-6)
    # every cell of the finest grid that the level crosses lies in a returned block
    inside = dense.astype(np.float32) >= OP._band(level)[0]
    crossing = np.zeros(tuple(s - 1 for s in dense.shape), dtype=bool)
    for d in np.ndindex(2, 2, 2):
        sl = tuple(slice(d[a], d[a] + crossing.shape[a]) for a in range(3))
        crossing |= inside[sl] != inside[:-1, :-1, :-1]
    covered = np.zeros_like(crossing)
    for c in coords:
        lo = c * B
        covered[lo[0]:lo[0] + B, lo[1]:lo[1] + B, lo[2]:lo[2] + B] = True
    assert not (crossing & ~covered).any()


def test_extracted_mesh_is_marching_cubes_of_the_finest_interpolant(knot_octree):
    *_, (p, n, area, levels, origin, level) = knot_octree
    vertices, faces = OP.extract(levels, origin, level)
    mesh = vr.mesh.Mesh(vertices, faces)
    dense = _dense_finest(levels).astype(np.float32)
    lo, hi = OP._band(level)
    dense[(dense >= lo) & (dense < hi)] = hi
    h = levels[-1].h
    ref = vr.contour.marching_cubes(dense.astype(np.float32), level, spacing=h, origin=origin,
                                    normals=False)
    assert mesh.n_vertices == ref.n_vertices
    assert mesh.n_faces == ref.n_faces
    assert mesh.area() == pytest.approx(ref.area(), rel=1e-6)
    assert mesh.is_watertight() and mesh.is_manifold()
    np.testing.assert_allclose(np.sort(vertices[:, 0]), np.sort(ref.vertices[:, 0]), atol=1e-9)


def test_octree_matches_the_regular_grid_at_the_same_depth(knot_octree):
    pts, nrm, dist, _ = knot_octree
    oct_mesh, _ = poisson(pts, nrm, depth=7)
    grid_mesh, _ = poisson(pts, nrm, depth=7, method="grid")
    assert oct_mesh.is_watertight() and oct_mesh.euler_characteristic() == 0
    # same quality against the analytic tube
    e_oct = np.abs(dist(oct_mesh.vertices)).mean()
    e_grid = np.abs(dist(grid_mesh.vertices)).mean()
    assert e_oct < 1.2 * e_grid
    # and the octree's own finest band levels (dense only down to depth 5) agree
    p, n, area, levels, origin, level = knot_octree[3]
    v, f = OP.extract(levels, origin, level)
    band = vr.mesh.Mesh(v, f)
    h = levels[-1].h
    assert band.hausdorff(grid_mesh) < 0.5 * h
    assert np.abs(dist(band.vertices)).mean() < 1.2 * e_grid


def test_sphere_radius_and_closed_surface_over_a_hole():
    # dense enough that the octree refines to depth 8 (kernel sqrt(1.5 area) under 2 cells)
    pts, nrm = vr.datasets.sample_sphere(80000, rng=3)
    mesh, dens = poisson(pts, nrm, depth=8)
    r = np.linalg.norm(mesh.vertices, axis=1)
    h = 1.1 * 2.0 / 2 ** 8
    assert np.abs(r - 1.0).mean() < 0.1 * h
    assert mesh.is_watertight() and mesh.euler_characteristic() == 2
    assert np.all(dens > 0)
    # a cap without samples: the surface closes over it through coarser levels, no cracks
    keep = (pts[:, 2] < 0.7)
    holed, hdens = poisson(pts[keep], nrm[keep], depth=8)
    assert holed.is_watertight() and holed.is_manifold()
    assert holed.euler_characteristic() == 2
    # the part that spans the hole: above the cut, away from the rim
    v = holed.vertices
    cap = (v[:, 2] > 0.5) & (np.hypot(v[:, 0], v[:, 1]) < 0.5)
    assert cap.any()
    # densities are low over the hole, where no sample is near
    assert np.median(hdens[cap]) < 0.1 * np.median(hdens[~cap])
    trimmed, tdens = poisson(pts[keep], nrm[keep], depth=8, trim=0.3)
    assert trimmed.n_vertices < holed.n_vertices and not trimmed.is_watertight()


def test_normals_point_outwards():
    pts, nrm = vr.datasets.sample_sphere(4000, rng=4)
    mesh, _ = poisson(pts, nrm, depth=8)
    radial = mesh.vertices / np.linalg.norm(mesh.vertices, axis=1)[:, None]
    assert np.einsum("ij,ij->i", mesh.normals, radial).min() > 0.9
    assert mesh.volume() > 0


def test_inputs_not_modified_and_deterministic():
    pts, nrm, _ = _knot(3000, rng=5)
    p0, n0 = pts.copy(), nrm.copy()
    a, da = poisson(pts, nrm, depth=8)
    b, db = poisson(pts, nrm, depth=8)
    np.testing.assert_array_equal(pts, p0)
    np.testing.assert_array_equal(nrm, n0)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)
    np.testing.assert_array_equal(da, db)


def test_refinement_stops_where_the_samples_are_too_sparse():
    pts, nrm, _ = _knot(20000, rng=7)
    p, n, area, levels, origin, level = _solve(pts, nrm, depth=11, dense_depth=5)
    # the median kernel sqrt(1.5 area) is about 1.4 cells at depth 7, 2.7 at depth 8
    deepest = 5 + len(levels) - 1
    assert deepest == 7
    h = levels[-1].h
    kernel = np.sqrt(1.5 * area)
    assert np.mean(kernel <= OP.REFINE_WIDTH * h) >= OP.REFINE_FRACTION
    assert np.mean(kernel <= OP.REFINE_WIDTH * h / 2) < OP.REFINE_FRACTION
    deep = OP.extract(levels, origin, level)
    same = OP.extract(*_solve(pts, nrm, depth=deepest, dense_depth=5)[3:])
    np.testing.assert_array_equal(deep[0], same[0])
    np.testing.assert_array_equal(deep[1], same[1])
    # a lower samples_per_node asks for more samples per node: one level deeper
    finer = _solve(pts, nrm, depth=11, dense_depth=5, samples_per_node=0.3)[3]
    assert len(finer) > len(levels)


@pytest.mark.parametrize("kwargs, exc, word", [
    (dict(method="tree"), ValueError, "method"),
    (dict(depth=13), ValueError, "depth"),
    (dict(depth=11, method="grid"), ValueError, "depth"),
    (dict(resolution=100), ValueError, "resolution"),
    (dict(depth=8.0), TypeError, "depth"),
])
def test_bad_options_name_the_parameter(kwargs, exc, word):
    pts, nrm = vr.datasets.sample_sphere(200, rng=6)
    with pytest.raises(exc, match=word):
        poisson(pts, nrm, **kwargs)


@pytest.mark.parametrize("offset", [-5e-6, 0.0, 5e-6])
def test_a_node_on_the_level_at_a_brick_corner_is_closed(offset):
    # node (8, 8, 8) is a corner of eight bricks; a value within EPS of the level must be
    # classified the same way in all of them, or the surface around it has a hole
    level = 0.5
    chi = np.full((17, 17, 17), 0.2, dtype=np.float32)
    chi[8, 8, 8] = np.float32(level + offset)
    lev = OP._dense_level(chi, 1.0)
    v, f = OP.extract([lev], np.zeros(3), level)
    mesh = vr.mesh.Mesh(v, f)
    assert mesh.n_faces > 0
    assert mesh.is_watertight() and mesh.euler_characteristic() == 2
    assert np.abs(v - 8.0).max() < 1e-3
