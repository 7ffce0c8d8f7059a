"""The bounded nearest-neighbour grid and ICP's fused passes (registration._nn_kernels)."""

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from tests.naive.nn_grid import naive_nearest_within, naive_plane_sums
from tests.registration.cases import scan_pair
from volvis_ref.reconstruct import estimate_normals
from volvis_ref.registration import _nn_kernels, icp, neighbors, rotation_about
from volvis_ref.registration.icp import (
    _interleaved_blocks,
    _plane_step_from_sums,
    _point_step_from_sums,
)
from volvis_ref.registration.neighbors import _RadiusGrid, _spatial_order
from volvis_ref.registration.rigid import _kabsch


def _surface(n, rng):
    """Points on a wavy sheet (a 2-D distribution, as ICP's scans)."""
    u = rng.uniform(-1, 1, (n, 2))
    return np.c_[u, 0.2 * np.sin(3 * u[:, 0]) * np.cos(2 * u[:, 1])]


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 150), m=st.integers(1, 60),
       bound=st.sampled_from([0.01, 0.05, 0.2, 0.7, 5.0]), flat=st.booleans())
def test_grid_query_matches_brute_force(seed, n, m, bound, flat):
    rng = np.random.default_rng(seed)
    pts = _surface(n, rng) if flat else rng.normal(size=(n, 3))
    k = min(n, m // 2)
    q = np.r_[pts[:k] + rng.normal(scale=bound, size=(k, 3)),
              rng.normal(scale=2.0, size=(m - k, 3))]
    grid = _RadiusGrid.build(pts, bound)
    if grid is None:  # too many cells for so few points: ICP uses the tree
        cells = np.prod(np.floor(np.ptp(pts, axis=0) * neighbors._SPLIT / bound) + 1)
        assert cells > max(neighbors._MIN_CELLS, neighbors._CELLS_PER_POINT * n)
        return
    dist, idx = grid.query(q)
    nd, ni = naive_nearest_within(pts, q, bound)
    assert np.array_equal(idx, ni)
    np.testing.assert_allclose(dist, nd, rtol=1e-14)
    td, ti = cKDTree(pts).query(q, distance_upper_bound=bound)
    assert np.array_equal(idx, ti)


@pytest.mark.parametrize("split", [1, 2, 3])
def test_grid_query_matches_tree_on_scans(monkeypatch, split):
    monkeypatch.setattr(neighbors, "_SPLIT", split)  # w = split cells searched on each side
    a, b, truth = scan_pair(points=3000, noise=0.002, rng=4, views=(0, 1))
    moved = a @ truth[:3, :3].T + truth[:3, 3]
    tree = cKDTree(b)
    assert _RadiusGrid.build(b, 0.003) is None  # would need cells of ~0.0035 for 3,000 points
    for bound in (0.05 * split, 0.3):
        grid = _RadiusGrid.build(b, bound)
        if bound < 0.3:
            assert grid.cells.w == split
        dist, idx = grid.query(moved)
        td, ti = tree.query(moved, distance_upper_bound=bound)
        assert np.array_equal(idx, ti)
        np.testing.assert_allclose(dist, td, rtol=1e-14)


def test_ties_go_to_the_smallest_index_and_the_bound_is_strict():
    # a lattice: every squared distance below is exact in floating point
    g = np.arange(4.0)
    pts = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    order = np.random.default_rng(0).permutation(len(pts))
    pts = pts[order]
    q = np.array([[0.5, 0.5, 0.5], [1.5, 1.0, 2.0], [1.0, 1.0, 1.0], [3.5, 3.5, 3.5]])
    for bound in (0.5, 0.8660254037844386 + 1e-9, 1.0, 1.5):
        dist, idx = _RadiusGrid.build(pts, bound).query(q)
        nd, ni = naive_nearest_within(pts, q, bound)
        assert np.array_equal(idx, ni) and np.array_equal(dist, nd)
    # exactly at the bound: not a neighbour (as cKDTree's distance_upper_bound)
    dist, idx = _RadiusGrid.build(pts, 0.5).query(np.array([[0.5, 0.0, 0.0]]))
    assert idx[0] == len(pts) and dist[0] == np.inf
    dist, idx = _RadiusGrid.build(pts, 0.5000001).query(np.array([[0.5, 0.0, 0.0]]))
    tied = [np.flatnonzero((pts == c).all(axis=1))[0] for c in ([0, 0, 0], [1, 0, 0])]
    assert idx[0] == min(tied) and dist[0] == 0.5


@pytest.mark.parametrize("split", [1, 2])
def test_lower_bound_is_valid_for_every_query(monkeypatch, split):
    """sqrt(best2) never exceeds the true distance to the nearest point (it drives skipping)."""
    monkeypatch.setattr(neighbors, "_SPLIT", split)
    rng = np.random.default_rng(3)
    pts = _surface(400, rng)
    q = np.r_[rng.uniform(-3, 3, (300, 3)), pts[:100] + rng.normal(scale=0.05, size=(100, 3)),
              [[1e6, 0, 0], [0, -1e5, 3]]]
    true = cKDTree(pts).query(q)[0]
    for bound in (0.02, 0.1, 0.5):
        grid = _RadiusGrid.build(pts, bound)
        for i, (x, y, z) in enumerate(q):
            slot, best2, _ = _nn_kernels._nearest_in_block(x, y, z, grid.cells, -1)
            assert np.sqrt(best2) <= true[i] * (1 + 1e-12)
            if slot >= 0:
                assert np.sqrt(best2) == pytest.approx(true[i], rel=1e-14)
            if true[i] < bound:
                assert slot >= 0


def test_large_offsets_and_degenerate_extents():
    rng = np.random.default_rng(4)
    for offset, shape in ((1e6, (300, 3)), (-3e4, (300, 3))):
        pts = rng.normal(size=shape) + offset
        q = pts + rng.normal(scale=0.05, size=shape)
        dist, idx = _RadiusGrid.build(pts, 0.1).query(q)
        td, ti = cKDTree(pts).query(q, distance_upper_bound=0.1)
        assert np.array_equal(idx, ti)
    line = np.c_[np.linspace(0, 1, 50), np.zeros(50), np.zeros(50)]  # two axes of zero extent
    q = line + [0.01, 0.02, -0.01]
    dist, idx = _RadiusGrid.build(line, 0.05).query(q)
    assert np.array_equal(idx, naive_nearest_within(line, q, 0.05)[1])
    one = np.array([[1.0, 2.0, 3.0]])
    assert _RadiusGrid.build(one, 1.0).query(np.array([[1.0, 2.0, 3.5]]))[1].tolist() == [0]


def test_grid_is_not_built_when_it_would_be_too_coarse():
    pts = np.array([[0.0, 0, 0], [1e4, 1e4, 1e4], [5e3, 0, 1e4]])
    assert _RadiusGrid.build(pts, 1e-3) is None
    assert _RadiusGrid.build(pts, np.inf) is None
    grid = _RadiusGrid.build(pts, 200.0)  # cells grown, still exact
    assert grid.cells.h > 200.0 / neighbors._SPLIT and grid.cells.h * grid.cells.w > 200.0
    q = np.r_[pts + 100.0, pts - 150.0, pts * 0.5]
    assert np.array_equal(grid.query(q)[1], naive_nearest_within(pts, q, 200.0)[1])


def test_spatial_order_is_a_permutation():
    rng = np.random.default_rng(5)
    pts = rng.normal(size=(1000, 3))
    order = _spatial_order(pts, 0.1)
    assert np.array_equal(np.sort(order), np.arange(1000))


def _fresh_state(n):
    """The per-point state of the ICP passes before their first call."""
    return _nn_kernels.MatchState(moved=np.empty((n, 3)), far=np.zeros(n),
                                  hint=np.full(n, -1, dtype=np.int64), margin=np.empty(n))


def _plane_fit(normals_in_slot_order):
    return _nn_kernels.Fit(_nn_kernels.POINT_TO_PLANE,
                           np.ascontiguousarray(normals_in_slot_order), np.zeros(3))


def _motion(k):
    return rotation_about([1.0, -0.5, 0.3], 0.7 * k, translation=[0.01 * k, -0.004 * k, 0.0])


@pytest.mark.parametrize("split", [1, 2])
def test_query_pass_with_skipping_equals_plain_queries(monkeypatch, split):
    monkeypatch.setattr(neighbors, "_SPLIT", split)
    a, b, truth = scan_pair(points=2000, noise=0.002, rng=6, views=(0, 1))
    grid = _RadiusGrid.build(b, 0.05)
    tree = cKDTree(b)
    state = _fresh_state(len(a))
    for k in range(8):
        t = _motion(k % 5) @ truth
        rot, tr = np.ascontiguousarray(t[:3, :3]), t[:3, 3].copy()
        dist, idx = _nn_kernels._query_pass(a, rot, tr, grid.cells, 0.05, state, k > 0)
        expected = a @ rot.T + tr
        np.testing.assert_allclose(state.moved, expected, atol=1e-12)
        td, ti = tree.query(expected, distance_upper_bound=0.05)
        assert np.array_equal(idx, ti)
        np.testing.assert_allclose(dist, td, rtol=1e-12)
        assert np.all(state.far <= tree.query(expected)[0] * (1 + 1e-12))


def test_fit_pass_plane_sums_match_naive_and_do_not_depend_on_threads():
    a, b, truth = scan_pair(points=3000, noise=0.002, rng=7, views=(0, 1))
    normals = estimate_normals(b)
    grid = _RadiusGrid.build(b, 0.05)
    fit = _plane_fit(normals[grid.cells.order])
    perm = _interleaved_blocks(-(-len(a) // _nn_kernels.BLOCK))
    assert np.array_equal(np.sort(perm), np.arange(len(perm)))
    tree = cKDTree(b)
    threads = numba.get_num_threads()
    try:
        for k in range(4):
            t = _motion(k) @ truth
            rot, tr = np.ascontiguousarray(t[:3, :3]), t[:3, 3].copy()
            out = []
            for nt in sorted({1, threads}):
                numba.set_num_threads(nt)
                out.append(_nn_kernels._fit_pass(a, rot, tr, grid.cells, 0.05,
                                                 _fresh_state(len(a)), False, fit, perm))
            assert np.array_equal(out[0], out[-1])
            sums = out[0].sum(axis=0)
            p = a @ rot.T + tr
            d, i = tree.query(p, distance_upper_bound=0.05)
            ok = np.isfinite(d)
            ata, atb = naive_plane_sums(p[ok], b[i[ok]], normals[i[ok]])
            iu = np.triu_indices(6)
            ata0, atb0 = _nn_kernels.PLANE_ATA, _nn_kernels.PLANE_ATB
            np.testing.assert_allclose(sums[ata0:ata0 + 21], ata[iu], rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(sums[atb0:atb0 + 6], atb, rtol=1e-9, atol=1e-12)
            assert sums.shape == (_nn_kernels.NSUMS_PLANE,)
            assert sums[_nn_kernels.PLANE_COUNT] == ok.sum()
            assert sums[_nn_kernels.PLANE_D2] == pytest.approx(np.sum(d[ok] ** 2), rel=1e-12)
            step = _plane_step_from_sums(sums)
            from volvis_ref.registration.icp import point_to_plane_step

            np.testing.assert_allclose(step, point_to_plane_step(p[ok], b[i[ok]], normals[i[ok]]),
                                       atol=1e-12)
    finally:
        numba.set_num_threads(threads)


def test_fit_pass_point_sums_give_the_kabsch_fit_and_do_not_depend_on_threads():
    a, b, truth = scan_pair(points=3000, noise=0.002, rng=7, views=(0, 1))
    grid = _RadiusGrid.build(b, 0.05)
    perm = _interleaved_blocks(-(-len(a) // _nn_kernels.BLOCK))
    centre = b.mean(axis=0)
    fit = _nn_kernels.Fit(_nn_kernels.POINT_TO_POINT, np.empty((0, 3)), centre)
    tree = cKDTree(b)
    threads = numba.get_num_threads()
    try:
        for k in range(4):
            t = _motion(k) @ truth
            rot, tr = np.ascontiguousarray(t[:3, :3]), t[:3, 3].copy()
            out = []
            for nt in sorted({1, threads}):
                numba.set_num_threads(nt)
                out.append(_nn_kernels._fit_pass(a, rot, tr, grid.cells, 0.05,
                                                 _fresh_state(len(a)), False, fit, perm))
            assert np.array_equal(out[0], out[-1])
            sums = out[0].sum(axis=0)
            p = a @ rot.T + tr
            d, i = tree.query(p, distance_upper_bound=0.05)
            ok = np.isfinite(d)
            pp, qq = p[ok] - centre, b[i[ok]] - centre
            p0, q0, pq0 = _nn_kernels.POINT_P, _nn_kernels.POINT_Q, _nn_kernels.POINT_PQ
            assert sums.shape == (_nn_kernels.NSUMS_POINT,)
            np.testing.assert_allclose(sums[p0:p0 + 3], pp.sum(axis=0), rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(sums[q0:q0 + 3], qq.sum(axis=0), rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(sums[pq0:pq0 + 9], (pp.T @ qq).ravel(), rtol=1e-9,
                                       atol=1e-9)
            np.testing.assert_allclose(sums[_nn_kernels.POINT_PP], np.sum(pp ** 2), rtol=1e-9)
            np.testing.assert_allclose(sums[_nn_kernels.POINT_QQ], np.sum(qq ** 2), rtol=1e-9)
            assert sums[_nn_kernels.POINT_COUNT] == ok.sum()
            assert sums[_nn_kernels.POINT_D2] == pytest.approx(np.sum(d[ok] ** 2), rel=1e-12)
            step, mse = _point_step_from_sums(sums, centre)
            np.testing.assert_allclose(step, _kabsch(p[ok], b[i[ok]], np.ones(ok.sum())),
                                       atol=1e-10)
            fitted = p[ok] @ step[:3, :3].T + step[:3, 3]
            assert mse == pytest.approx(np.mean(np.sum((fitted - b[i[ok]]) ** 2, axis=1)),
                                        rel=1e-6)
    finally:
        numba.set_num_threads(threads)


@pytest.mark.parametrize("method,trim", [("point_to_plane", None), ("point_to_point", None),
                                         ("point_to_plane", 0.8), ("point_to_point", 0.9)])
def test_icp_with_the_grid_equals_icp_with_the_tree(monkeypatch, method, trim):
    a, b, truth = scan_pair(points=3000, noise=0.002, rng=8, views=(0, 1))
    normals = estimate_normals(b)
    init = rotation_about([0.3, 1, -0.2], 3.0, translation=[0.03, 0, 0]) @ truth
    kw = dict(method=method, init=init, max_distance=0.05, trim=trim, max_iterations=25,
              target_normals=normals)
    fast = icp(a, b, **kw)
    monkeypatch.setattr(_RadiusGrid, "build", classmethod(lambda cls, points, bound: None))
    slow = icp(a, b, **kw)
    np.testing.assert_allclose(fast.transform, slow.transform, atol=1e-10)
    assert fast.iterations == slow.iterations and fast.converged == slow.converged
    assert fast.fitness == slow.fitness
    np.testing.assert_allclose(fast.history, slow.history, rtol=1e-9)


@pytest.mark.parametrize("split", [1, 2])
def test_certified_matches_stay_exact_along_a_random_walk(monkeypatch, split):
    """Small steps reuse certified matches (margin), larger ones search again: always exact."""
    monkeypatch.setattr(neighbors, "_SPLIT", split)
    a, b, truth = scan_pair(points=2000, noise=0.002, rng=9, views=(0, 1))
    normals = estimate_normals(b)
    grid = _RadiusGrid.build(b, 0.05)
    fit = _plane_fit(normals[grid.cells.order])
    perm = _interleaved_blocks(-(-len(a) // _nn_kernels.BLOCK))
    tree = cKDTree(b)
    rng = np.random.default_rng(10)
    state_q = _fresh_state(len(a))
    state_p = _fresh_state(len(a))
    t = truth.copy()
    reused = 0
    for k in range(30):
        scale = [1e-5, 1e-4, 1e-3, 3e-3, 1e-2][k % 5]
        t = rotation_about(rng.normal(size=3), np.degrees(scale), translation=rng.normal(
            scale=scale, size=3)) @ t
        rot, tr = np.ascontiguousarray(t[:3, :3]), t[:3, 3].copy()
        before = state_q.hint.copy(), state_q.margin.copy()
        dist, idx = _nn_kernels._query_pass(a, rot, tr, grid.cells, 0.05, state_q, k > 0)
        if k:
            reused += np.sum((state_q.margin < before[1]) & (state_q.hint == before[0]))
        moved = a @ rot.T + tr
        td, ti = tree.query(moved, distance_upper_bound=0.05)
        assert np.array_equal(idx, ti)
        np.testing.assert_allclose(dist, td, rtol=1e-12)
        sums = _nn_kernels._fit_pass(a, rot, tr, grid.cells, 0.05, state_p, k > 0, fit, perm)
        fresh = _nn_kernels._fit_pass(a, rot, tr, grid.cells, 0.05, _fresh_state(len(a)), False,
                                      fit, perm)
        count = _nn_kernels.PLANE_COUNT
        assert np.array_equal(sums[:, count], fresh[:, count])
        np.testing.assert_allclose(sums, fresh, rtol=1e-12, atol=1e-15)
    assert reused > 5 * len(a)  # the certified path was taken often


def test_icp_on_tiny_clouds_and_inputs_untouched(monkeypatch):
    rng = np.random.default_rng(11)
    for n in (3, 7, 40):
        src = rng.normal(size=(n, 3))
        dst = src @ rotation_about([0, 0, 1], 2.0)[:3, :3].T + 0.01
        normals = rng.normal(size=(n, 3))
        copies = [x.copy() for x in (src, dst, normals)]
        kw = dict(method="point_to_plane", max_distance=0.5, target_normals=normals,
                  max_iterations=10)
        fast = icp(src, dst, **kw)
        for x, c in zip((src, dst, normals), copies):
            assert np.array_equal(x, c)
        with monkeypatch.context() as m:
            m.setattr(_RadiusGrid, "build", classmethod(lambda cls, points, bound: None))
            slow = icp(src, dst, **kw)
        np.testing.assert_allclose(fast.transform, slow.transform, atol=1e-10)
        assert fast.iterations == slow.iterations and fast.fitness == slow.fitness
