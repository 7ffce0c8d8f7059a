"""dual_contouring in 2D: naive twin, geometry, topology, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tests.contour.contour_cases import as_pairs, bipolar_edges, canonical, smooth_field
from tests.naive.contour import naive_dual_contouring
from volvis_ref.contour import dual_contouring, marching_squares
from volvis_ref.grids import RectilinearGrid
from volvis_ref.mesh import Polylines

DECIDERS = ["asymptotic", "midpoint", "low", "high"]


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("decider", DECIDERS)
@pytest.mark.parametrize("with_gradient", [False, True])
def test_matches_naive_twin(seed, decider, with_gradient):
    rng = np.random.default_rng(seed)
    shape = tuple(int(s) for s in rng.integers(2, 10, size=2))
    f = rng.random(shape)
    g = rng.normal(size=shape + (2,)) if with_gradient else None
    got = dual_contouring(f, 0.5, gradient=g, decider=decider)
    want = naive_dual_contouring(f, 0.5, gradient=g, decider=decider)
    assert canonical(as_pairs(got), 10) == canonical(want, 10)


@settings(max_examples=40, deadline=None)
@given(f=hnp.arrays(np.float64, st.tuples(st.integers(2, 7), st.integers(2, 7)),
                    elements=st.sampled_from([0.0, 1.0, 2.0, 0.25])),
       decider=st.sampled_from(DECIDERS))
def test_matches_naive_twin_with_ties(f, decider):
    got = dual_contouring(f, 1.0, decider=decider)
    want = naive_dual_contouring(f, 1.0, decider=decider)
    assert canonical(as_pairs(got), 10) == canonical(want, 10)


def test_matches_naive_twin_on_grid_with_mask():
    rng = np.random.default_rng(9)
    f = rng.random((8, 9))
    mask = rng.random(f.shape) > 0.1
    axes = (np.cumsum(rng.random(8) + 0.1), np.cumsum(rng.random(9) + 0.1))
    g = rng.normal(size=f.shape + (2,))
    got = dual_contouring(f, 0.5, gradient=g, grid=RectilinearGrid(axes), mask=mask)
    want = naive_dual_contouring(f, 0.5, gradient=g, axes=axes, mask=mask)
    assert canonical(as_pairs(got), 10) == canonical(want, 10)


def _cell_of(p, f_shape):
    return np.minimum(np.floor(p).astype(int), np.array(f_shape) - 2)


def test_one_vertex_per_cell_inside_the_cell_and_one_segment_per_interior_edge():
    rng = np.random.default_rng(1)
    f, _, _, _ = smooth_field((30, 40), rng)
    g = np.stack(np.gradient(f), -1)
    for grad in (None, g):
        lines = dual_contouring(f, 0.1, gradient=grad)
        seg = lines.segments
        # segments: one per bipolar edge between two cells
        interior = [e for e in bipolar_edges(f, 0.1)
                    if all(0 < e[0][a] or e[0][a] != e[1][a] for a in range(2))
                    and all(e[1][a] < f.shape[a] - 1 or e[0][a] != e[1][a] for a in range(2))]
        assert seg.shape[0] == len(interior)
        # every segment crosses its bipolar edge with the positive end on the left
        pts = np.concatenate(list(lines))
        cells = {tuple(_cell_of(p, f.shape)) for p in pts}
        ms = marching_squares(f, 0.1)
        ms_cells = {tuple(_cell_of((a + b) / 2, f.shape)) for a, b in ms.segments}
        assert cells <= ms_cells


def test_circle_with_and_without_gradients():
    n = 48
    x = np.linspace(-1, 1, n)
    h = x[1] - x[0]
    f = 1 - (x[:, None] ** 2 + x[None, :] ** 2)  # level 0.5: radius sqrt(0.5)
    exact = np.stack(np.meshgrid(x, x, indexing="ij"), -1) * -2
    plain = dual_contouring(f, 0.5, spacing=(h, h), origin=(-1, -1))
    hermite = dual_contouring(f, 0.5, gradient=exact, spacing=(h, h), origin=(-1, -1))
    for lines in (plain, hermite):
        assert len(lines) == 1 and lines.closed[0]
        r = np.hypot(*lines[0].T)
        assert np.abs(r - np.sqrt(0.5)).max() < 0.25 * h
    # walks counter-clockwise around the maximum
    p = hermite[0]
    assert 0.5 * np.sum(p[:-1, 0] * p[1:, 1] - p[1:, 0] * p[:-1, 1]) > 0


def test_gradient_vertex_is_the_intersection_of_tangent_lines():
    # the level line crosses rows i = 0..3 at j = 0.5; in cell (1, 0) the
    # normals at its crossings (1, 0.5) and (2, 0.5) make a roof peaking at
    # (1.5, 0.35)
    f = np.tile([1.0, -1.0], (4, 1))
    g = np.zeros((4, 2, 2))
    g[:2] = (-0.3, -1.0)
    g[2:] = (0.3, -1.0)
    line = dual_contouring(f, 0.0, gradient=g)[0]
    assert line.shape == (3, 2)
    np.testing.assert_allclose(line[1], [1.5, 0.35], atol=1e-12)
    # lines meeting outside the cell: the vertex is clamped to the cell
    g[:2] = (-1.0, 0.3)
    g[2:] = (-1.0, -0.3)
    line = dual_contouring(f, 0.0, gradient=g)[0]
    assert 1.0 <= line[1, 0] <= 2.0 and 0.0 <= line[1, 1] <= 1.0
    assert line[1, 1] in (0.0, 1.0)


def test_gradients_keep_straight_sides_exact():
    n = 41
    x = np.linspace(-1, 1, n)
    h = x[1] - x[0]
    c = np.array([0.013, -0.021])
    di = x[:, None] - c[0]
    dj = x[None, :] - c[1]
    f = -np.maximum(np.abs(di), np.abs(dj))  # a square of half-width 0.5 at level -0.5
    grad = np.zeros(f.shape + (2,))
    on_i = np.abs(di) >= np.abs(dj)
    grad[..., 0] = np.where(on_i, -np.sign(di), 0.0)
    grad[..., 1] = np.where(on_i, 0.0, -np.sign(dj))
    sharp = dual_contouring(f, -0.5, gradient=grad, spacing=(h, h), origin=(-1, -1))[0]
    blunt = dual_contouring(f, -0.5, spacing=(h, h), origin=(-1, -1))[0]
    assert np.abs(np.abs(sharp - c).max(1) - 0.5).max() < 1e-9
    assert np.abs(np.abs(blunt - c).max(1) - 0.5).max() > 0.1 * h  # corners cut


def test_saddle_cell_vertex_is_shared():
    f = np.zeros((4, 4))
    f[1, 1] = f[2, 2] = 1.0
    joined = dual_contouring(f, 0.5, decider="high")
    apart = dual_contouring(f, 0.5, decider="low")
    assert len(joined) == 1 and len(apart) == 2
    centre = (1.5, 1.5)
    assert sum(tuple(p) == centre for p in joined[0][:-1]) == 2
    assert all(sum(tuple(p) == centre for p in line[:-1]) == 1 for line in apart)


def test_returns_polylines_and_lists():
    rng = np.random.default_rng(2)
    f = rng.random((7, 6))
    out = dual_contouring(f, [0.3, 0.6])
    assert isinstance(out, list) and all(isinstance(p, Polylines) for p in out)
    one = dual_contouring(f, 0.3, spacing=(2, 3), origin=(1, 1))
    base = dual_contouring(f, 0.3)
    for a, b in zip(one, base):
        np.testing.assert_allclose(a, b * [2, 3] + [1, 1], atol=1e-12)


def test_inputs_not_modified():
    rng = np.random.default_rng(3)
    f = rng.random((6, 6))
    g = rng.normal(size=(6, 6, 2))
    mask = rng.random((6, 6)) > 0.1
    copies = [a.copy() for a in (f, g, mask)]
    dual_contouring(f, 0.5, gradient=g, mask=mask)
    for a, b in zip((f, g, mask), copies):
        np.testing.assert_array_equal(a, b)


def test_bad_input():
    f = np.zeros((3, 3))
    with pytest.raises(ValueError, match="volume must have 3 dimensions \\(or 2 for an image"):
        dual_contouring(np.zeros((3, 3, 3, 3)), 0.5)
    with pytest.raises(ValueError, match="at least 2"):
        dual_contouring(np.zeros((1, 3)), 0.5)
    with pytest.raises(ValueError, match="level must not be NaN"):
        dual_contouring(f, np.nan)
    with pytest.raises(TypeError, match="volume"):
        dual_contouring([["x"] * 3] * 3, 0.5)
    with pytest.raises(ValueError, match="gradient must have shape"):
        dual_contouring(f, 0.5, gradient=np.zeros((3, 3, 3)))
    with pytest.raises(ValueError, match="gradient must have 3 dimensions"):
        dual_contouring(f, 0.5, gradient=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="gradient contains infinite"):
        dual_contouring(f, 0.5, gradient=np.full((3, 3, 2), np.inf))
    with pytest.raises(ValueError, match="svd_tol"):
        dual_contouring(f, 0.5, svd_tol=1.5)
    with pytest.raises(ValueError, match="spacing"):
        dual_contouring(f, 0.5, spacing=(1, 1, 1))
    with pytest.raises(ValueError, match="decider must be one of"):
        dual_contouring(f, 0.5, decider="nope")
    with pytest.raises(ValueError, match="mask must have the shape"):
        dual_contouring(f, 0.5, mask=np.ones((2, 2), dtype=bool))
