"""marching_squares: naive twin, scikit-image oracle, properties, bad input."""

import numba
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tests.contour.contour_cases import (
    as_pairs,
    bipolar_edges,
    canonical,
    skimage_pairs,
    smooth_field,
)
from tests.naive.contour import naive_marching_squares
from volvis_ref.contour import marching_squares
from volvis_ref.grids import RectilinearGrid
from volvis_ref.mesh import Polylines

DECIDERS = ["asymptotic", "midpoint", "low", "high"]


def _random_field(rng, shape, kind):
    if kind == "float":
        return rng.random(shape), 0.5
    if kind == "ties":  # many values exactly at the level, many saddles
        return rng.integers(0, 3, size=shape).astype(float), 1.0
    return rng.choice([0.0, 2.0], size=shape), 1.0  # binary: saddles everywhere


# --- the naive twin ---------------------------------------------------------

@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("kind", ["float", "ties", "binary"])
@pytest.mark.parametrize("decider", DECIDERS)
def test_matches_naive_twin(seed, kind, decider):
    rng = np.random.default_rng(seed)
    shape = tuple(int(s) for s in rng.integers(2, 12, size=2))
    f, level = _random_field(rng, shape, kind)
    got = canonical(as_pairs(marching_squares(f, level, decider=decider)))
    want = canonical(naive_marching_squares(f, level, decider=decider))
    assert got == want


@settings(max_examples=60, deadline=None)
@given(f=hnp.arrays(np.float64, hnp.array_shapes(min_dims=2, max_dims=2, min_side=2,
                                                 max_side=7),
                    elements=st.sampled_from([-1.0, 0.0, 0.5, 1.0, 2.0, 3.5])),
       level=st.sampled_from([0.0, 0.5, 1.0, 1.25]),
       decider=st.sampled_from(DECIDERS))
def test_matches_naive_twin_hypothesis(f, level, decider):
    got = canonical(as_pairs(marching_squares(f, level, decider=decider)))
    assert got == canonical(naive_marching_squares(f, level, decider=decider))


@pytest.mark.parametrize("seed", range(4))
def test_matches_naive_twin_with_nan_mask_and_grid(seed):
    rng = np.random.default_rng(100 + seed)
    f = rng.random((9, 11))
    f[rng.random(f.shape) < 0.1] = np.nan
    mask = rng.random(f.shape) > 0.1
    axes = (np.cumsum(rng.random(9) + 0.1), np.cumsum(rng.random(11) + 0.1) - 3.0)
    got = marching_squares(f, 0.5, grid=RectilinearGrid(axes), mask=mask)
    want = naive_marching_squares(f, 0.5, axes=axes, mask=mask)
    assert canonical(as_pairs(got), 12) == canonical(want, 12)


# --- scikit-image as the oracle ---------------------------------------------

@pytest.mark.parametrize("seed", range(5))
def test_same_vertices_as_skimage_on_unambiguous_data(seed):
    from skimage import measure

    rng = np.random.default_rng(seed)
    # a smooth field on a fine grid: random levels avoid exact ties
    f, _, _, _ = smooth_field((40, 50), rng)
    level = float(rng.uniform(-0.3, 0.3))
    ours = marching_squares(f, level)
    theirs = measure.find_contours(f, level)
    a = np.unique(np.round(np.concatenate(list(ours)), 9), axis=0)
    b = np.unique(np.round(np.concatenate(theirs), 9), axis=0)
    assert a.shape == b.shape
    np.testing.assert_allclose(a, b, atol=1e-9, rtol=0)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("decider", ["low", "high"])
def test_low_high_match_skimage_fully_connected(seed, decider):
    from skimage import measure

    rng = np.random.default_rng(seed)
    f = rng.random((12, 10))  # random data: many saddle cells
    ours = canonical(as_pairs(marching_squares(f, 0.5, decider=decider)), 9)
    theirs = measure.find_contours(f, 0.5, fully_connected=decider,
                                   positive_orientation="high")
    assert ours == canonical(skimage_pairs(theirs), 9)


def test_skimage_connection_semantics_on_one_saddle():
    # corners (0, 0) and (1, 1) high: "high" joins them, "low" separates them
    from skimage import measure

    f = np.array([[1.0, 0.0], [0.0, 1.0]])
    for decider, n_lines in (("low", 2), ("high", 2)):
        assert len(marching_squares(f, 0.5, decider=decider)) == n_lines
    f = np.zeros((4, 4))
    f[1, 1] = f[2, 2] = 1.0
    high = marching_squares(f, 0.5, decider="high")
    low = marching_squares(f, 0.5, decider="low")
    assert len(high) == 1 and len(low) == 2
    assert len(measure.find_contours(f, 0.5, fully_connected="high")) == 1
    assert len(measure.find_contours(f, 0.5, fully_connected="low")) == 2


def test_with_mask_and_nan_matches_skimage():
    from skimage import measure

    rng = np.random.default_rng(3)
    f = rng.random((15, 13))
    mask = rng.random(f.shape) > 0.15
    ours = canonical(as_pairs(marching_squares(f, 0.5, decider="low", mask=mask)), 9)
    theirs = measure.find_contours(f, 0.5, mask=mask, positive_orientation="high")
    assert ours == canonical(skimage_pairs(theirs), 9)
    g = np.where(mask, f, np.nan)
    ours = canonical(as_pairs(marching_squares(g, 0.5, decider="low")), 9)
    assert ours == canonical(skimage_pairs(theirs), 9)


# --- properties (seed lecture, properties 1-4) -------------------------------

def _edge_points(f, level):
    """The crossing point of each bipolar edge, keyed by edge."""
    out = {}
    for (p, q) in bipolar_edges(f, level):
        t = (level - f[p]) / (f[q] - f[p])
        axis = 0 if p[0] != q[0] else 1
        point = [float(p[0]), float(p[1])]
        point[axis] = (1 - t) * p[axis] + t * q[axis]
        out[(p, q)] = tuple(point)
    return out


@settings(max_examples=50, deadline=None)
@given(f=hnp.arrays(np.float64, st.tuples(st.integers(2, 8), st.integers(2, 8)),
                    elements=st.floats(-1, 1, allow_nan=False, width=32)),
       level=st.floats(-0.9, 0.9),
       decider=st.sampled_from(DECIDERS))
def test_crosses_every_bipolar_edge_exactly_once(f, level, decider):
    # vertices on (or rounding onto) grid points are tested separately
    assume(np.all(np.abs(f - level) > 1e-6))
    lines = marching_squares(f, level, decider=decider)
    pts = [tuple(p) for line, c in zip(lines, lines.closed) for p in (line[:-1] if c else line)]
    expected = _edge_points(f, level)
    assert len(pts) == len(expected)
    got = np.array(sorted(pts)).reshape(-1, 2)
    want = np.array(sorted(expected.values())).reshape(-1, 2)
    np.testing.assert_allclose(got, want, atol=1e-12)
    # maximal lines: every vertex has two segments except at the grid border
    last = np.array(f.shape) - 1
    for line, closed in zip(lines, lines.closed):
        if not closed:
            for end in (line[0], line[-1]):
                assert np.any(end == 0) or np.any(end == last)
    # every segment lies in one cell that has both signs
    for a, b in lines.segments:
        cell = np.floor(np.minimum(a, b) + 1e-9).astype(int)
        cell = np.minimum(cell, np.array(f.shape) - 2)
        assert np.all(np.maximum(a, b) <= cell + 1 + 1e-12)
        corners = f[cell[0]:cell[0] + 2, cell[1]:cell[1] + 2] >= level
        assert corners.any() and not corners.all()


@settings(max_examples=40, deadline=None)
@given(inner=hnp.arrays(np.float64, st.tuples(st.integers(1, 7), st.integers(1, 7)),
                        elements=st.sampled_from([-1.0, 0.0, 1.0, 2.0])),
       decider=st.sampled_from(DECIDERS))
def test_field_negative_on_border_gives_closed_lines(inner, decider):
    f = np.full((inner.shape[0] + 2, inner.shape[1] + 2), -1.0)
    f[1:-1, 1:-1] = inner
    lines = marching_squares(f, 0.0, decider=decider)
    assert np.all(lines.closed)
    if np.any(inner > 0):  # (a lone point exactly at the level gives nothing)
        assert len(lines) >= 1


@settings(max_examples=60, deadline=None)
@given(f=hnp.arrays(np.float64, st.tuples(st.integers(2, 8), st.integers(2, 8)),
                    elements=st.sampled_from([0.0, 1.0, 2.0])),
       decider=st.sampled_from(DECIDERS))
def test_level_on_grid_values_no_zero_segments_no_gaps(f, decider):
    lines = marching_squares(f, 1.0, decider=decider)
    seg = lines.segments
    length = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)
    assert np.all(length > 0)
    # consecutive points lie in one cell: no jump across the grid
    assert np.all(np.abs(seg[:, 1] - seg[:, 0]).max(axis=1) <= 1.0)
    shape = np.array(f.shape) - 1
    for line, closed in zip(lines, lines.closed):
        if not closed:  # open lines end on the border of the grid
            for end in (line[0], line[-1]):
                assert np.any(end == 0) or np.any(end == shape)
    # every vertex lies on a grid edge whose ends straddle or touch the level
    for p in np.concatenate(list(lines)) if len(lines) else []:
        lo = np.floor(p).astype(int)
        hi = np.ceil(p).astype(int)
        assert (f[tuple(lo)] >= 1.0) != (f[tuple(hi)] >= 1.0) or f[tuple(lo)] == 1.0 \
            or f[tuple(hi)] == 1.0


def test_vertex_exactly_on_grid_point_passed_once():
    f = np.array([[0.0, 0.0, 0.0],
                  [0.0, 1.0, 2.0],
                  [0.0, 0.0, 0.0]])
    lines = marching_squares(f, 1.0)
    assert len(lines) == 1
    pts = [tuple(p) for p in lines[0]]
    assert pts.count((1.0, 1.0)) == 1 + (pts[0] == (1.0, 1.0))


def test_isolated_point_at_level_gives_nothing():
    f = np.zeros((3, 3))
    f[1, 1] = 1.0
    assert len(marching_squares(f, 1.0)) == 0
    assert len(marching_squares(f, 0.5)) == 1


def test_orientation_higher_values_on_the_left():
    rng = np.random.default_rng(7)
    f, spacing, _, grad = smooth_field((60, 70), rng)
    lines = marching_squares(f, 0.1, spacing=spacing)
    seg = lines.segments
    d = seg[:, 1] - seg[:, 0]
    g = grad((seg[:, 0] + seg[:, 1]) / 2)
    assert np.all(d[:, 0] * g[:, 1] - d[:, 1] * g[:, 0] > 0)


def test_orientation_of_a_ramp_and_a_bump():
    i = np.arange(5.0)[:, None] * np.ones(4)  # increases along i
    line = marching_squares(i, 2.5)[0]
    assert np.all(np.diff(line[:, 1]) < 0)  # walks towards lower j
    bump = np.zeros((3, 3))
    bump[1, 1] = 2.0
    loop = marching_squares(bump, 1.0)[0]
    area = 0.5 * np.sum(loop[:-1, 0] * loop[1:, 1] - loop[1:, 0] * loop[:-1, 1])
    assert area > 0  # counter-clockwise around a maximum (i right, j up)


# --- deciders ---------------------------------------------------------------

def _saddle(f00, f10, f11, f01):
    return np.array([[f00, f01], [f10, f11]], dtype=float)


def test_asymptotic_decider_follows_the_bilinear_saddle():
    # positives (0,0)=3 and (1,1)=1.2, negatives 0: saddle = 3.6/4.2 < 1
    f = _saddle(3.0, 0.0, 1.2, 0.0)
    lines = marching_squares(f, 1.0, decider="asymptotic")
    # separated: each segment cuts off one positive corner
    got = sorted(sorted(map(tuple, np.round(s, 12))) for s in lines.segments)
    want = sorted([sorted([(0.0, round(2 / 3, 12)), (round(2 / 3, 12), 0.0)]),
                   sorted([(1.0, round(5 / 6, 12)), (round(5 / 6, 12), 1.0)])])
    assert got == want
    # midpoint decider: mean 1.05 >= 1, so joined
    sep = canonical(as_pairs(lines))
    mid = canonical(as_pairs(marching_squares(f, 1.0, decider="midpoint")))
    assert sep != mid
    assert mid == canonical(as_pairs(marching_squares(f, 1.0, decider="high")))
    assert sep == canonical(as_pairs(marching_squares(f, 1.0, decider="low")))


def test_saddle_exactly_at_level_counts_as_joined():
    f = _saddle(2.0, 0.0, 2.0, 0.0)  # saddle value (4 - 0) / 4 = 1
    at = canonical(as_pairs(marching_squares(f, 1.0, decider="asymptotic")))
    assert at == canonical(as_pairs(marching_squares(f, 1.0, decider="high")))
    f = _saddle(0.0, 2.0, 0.0, 2.0)  # the other saddle case, same value
    at = canonical(as_pairs(marching_squares(f, 1.0, decider="asymptotic")))
    assert at == canonical(as_pairs(marching_squares(f, 1.0, decider="high")))
    # just below the level: separated
    f = _saddle(2.0, 0.0, 1.999, 0.0)
    at = canonical(as_pairs(marching_squares(f, 1.0, decider="asymptotic")))
    assert at == canonical(as_pairs(marching_squares(f, 1.0, decider="low")))


def test_asymptotic_decider_matches_bilinear_topology():
    # the number of components of {bilinear >= level} in a saddle cell,
    # sampled finely, tells whether the positive corners are connected
    from scipy import ndimage

    rng = np.random.default_rng(11)
    for _ in range(30):
        pos = 1.0 + rng.random(2)
        neg = rng.random(2)
        f = _saddle(pos[0], neg[0], pos[1], neg[1])
        s = np.linspace(0, 1, 401)
        u, v = np.meshgrid(s, s, indexing="ij")
        b = (f[0, 0] * (1 - u) * (1 - v) + f[1, 0] * u * (1 - v) + f[1, 1] * u * v
             + f[0, 1] * (1 - u) * v)
        saddle = (pos[0] * pos[1] - neg[0] * neg[1]) / (pos.sum() - neg.sum())
        if abs(saddle - 1.0) < 1e-2:
            continue
        n_pos = ndimage.label(b >= 1.0)[1]
        n_lines = len(marching_squares(f, 1.0))
        assert n_lines == 2
        joined = canonical(as_pairs(marching_squares(f, 1.0))) == canonical(
            as_pairs(marching_squares(f, 1.0, decider="high")))
        assert joined == (n_pos == 1)


# --- options ----------------------------------------------------------------

def test_returns_polylines_float64_physical():
    rng = np.random.default_rng(0)
    f = rng.random((6, 7))
    a = marching_squares(f, 0.5)
    b = marching_squares(f, 0.5, spacing=(2.0, 0.5), origin=(1.0, -3.0))
    assert isinstance(a, Polylines)
    assert len(a) == len(b)
    for la, lb in zip(a, b):
        assert lb.dtype == np.float64
        np.testing.assert_allclose(lb, la * [2.0, 0.5] + [1.0, -3.0], atol=1e-12)
    np.testing.assert_array_equal(a.closed, b.closed)


def test_several_levels_give_a_list():
    rng = np.random.default_rng(1)
    f = rng.random((8, 8))
    many = marching_squares(f, [0.3, 0.7])
    assert isinstance(many, list) and len(many) == 2
    for lev, res in zip([0.3, 0.7], many):
        assert canonical(as_pairs(res)) == canonical(as_pairs(marching_squares(f, lev)))
    assert len(marching_squares(f, np.array([0.5]))) == 1


def test_rectilinear_grid_maps_index_coordinates():
    rng = np.random.default_rng(2)
    f = rng.random((7, 9))
    axes = (np.cumsum(rng.random(7) + 0.2), np.cumsum(rng.random(9) + 0.2))
    on_grid = marching_squares(f, 0.5, grid=RectilinearGrid(axes))
    in_index = marching_squares(f, 0.5)
    for lg, li in zip(on_grid, in_index):
        mapped = np.column_stack([np.interp(li[:, 0], np.arange(7), axes[0]),
                                  np.interp(li[:, 1], np.arange(9), axes[1])])
        np.testing.assert_allclose(lg, mapped, atol=1e-12)


def test_uniform_rectilinear_grid_equals_spacing():
    rng = np.random.default_rng(3)
    f = rng.random((6, 5))
    grid = RectilinearGrid([np.arange(6) * 0.5 + 1, np.arange(5) * 2.0])
    a = marching_squares(f, 0.5, grid=grid)
    b = marching_squares(f, 0.5, spacing=(0.5, 2.0), origin=(1, 0))
    assert canonical(as_pairs(a), 12) == canonical(as_pairs(b), 12)


def test_nan_ends_contours_open():
    f = np.zeros((7, 7))
    f[2:5, 2:5] = 1.0
    assert np.all(marching_squares(f, 0.5).closed)
    g = f.copy()
    g[3, 1] = np.nan
    lines = marching_squares(g, 0.5)
    assert len(lines) == 1 and not lines.closed[0]
    mask = np.ones(f.shape, dtype=bool)
    mask[3, 1] = False
    assert canonical(as_pairs(marching_squares(f, 0.5, mask=mask))) == canonical(
        as_pairs(lines))


def test_all_nan_or_constant_gives_empty():
    assert len(marching_squares(np.full((4, 4), np.nan), 0.0)) == 0
    assert len(marching_squares(np.ones((4, 4)), 0.0)) == 0
    assert marching_squares(np.ones((4, 4)), 0.0).segments.shape == (0, 2, 2)


def test_dtypes_int_bool_float32():
    f = np.zeros((5, 5), dtype=np.int32)
    f[2, 2] = 4
    ref = canonical(as_pairs(marching_squares(f.astype(float), 2.0)))
    assert canonical(as_pairs(marching_squares(f, 2))) == ref
    assert canonical(as_pairs(marching_squares(f.astype(np.float32), 2.0))) == ref
    assert len(marching_squares(f > 0, 0.5)) == 1


def test_non_contiguous_input():
    rng = np.random.default_rng(4)
    f = rng.random((12, 10))
    view = f[::2, ::-1].T
    assert canonical(as_pairs(marching_squares(view, 0.5))) == canonical(
        as_pairs(marching_squares(np.array(view), 0.5)))


def test_result_does_not_depend_on_thread_count():
    rng = np.random.default_rng(5)
    f = rng.random((200, 150))
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = marching_squares(f, 0.5)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many = marching_squares(f, 0.5)
    finally:
        numba.set_num_threads(before)
    assert len(one) == len(many)
    for a, b in zip(one, many):
        np.testing.assert_array_equal(a, b)


def test_inputs_not_modified():
    rng = np.random.default_rng(6)
    f = rng.random((9, 8))
    f[0, 0] = np.nan
    mask = rng.random(f.shape) > 0.2
    spacing = np.array([0.5, 2.0])
    origin = np.array([1.0, 1.0])
    levels = np.array([0.3, 0.6])
    copies = [a.copy() for a in (f, mask, spacing, origin, levels)]
    marching_squares(f, levels, spacing=spacing, origin=origin, mask=mask)
    for a, b in zip((f, mask, spacing, origin, levels), copies):
        np.testing.assert_array_equal(a, b)


# --- bad input ----------------------------------------------------------------

@pytest.mark.parametrize("image, exc, match", [
    (np.zeros(5), ValueError, "image must have 2 dimensions"),
    (np.zeros((2, 2, 2)), ValueError, "image must have 2 dimensions"),
    (np.zeros((1, 5)), ValueError, "at least 2"),
    (np.zeros((0, 0)), ValueError, "image"),
    ([["a", "b"], ["c", "d"]], TypeError, "image"),
    (np.zeros((2, 2), dtype=complex), TypeError, "image"),
    (None, TypeError, "image"),
    ([[1.0, 2.0], [3.0]], ValueError, "image"),
    (np.array([[1.0, np.inf], [0.0, 0.0]]), ValueError, "image contains infinite"),
])
def test_bad_image(image, exc, match):
    with pytest.raises(exc, match=match):
        marching_squares(image, 0.5)


@pytest.mark.parametrize("level, exc, match", [
    (np.nan, ValueError, "level must not be NaN"),
    (np.inf, ValueError, "level must be finite"),
    ("0.5", TypeError, "level"),
    (None, TypeError, "level"),
    ([], ValueError, "at least one"),
    ([[0.5]], ValueError, "level"),
    ([0.5, np.nan], ValueError, r"level\[1\]"),
])
def test_bad_level(level, exc, match):
    with pytest.raises(exc, match=match):
        marching_squares(np.zeros((3, 3)), level)


def test_bad_options():
    f = np.zeros((3, 4))
    with pytest.raises(ValueError, match="spacing"):
        marching_squares(f, 0.5, spacing=(1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="spacing must be positive"):
        marching_squares(f, 0.5, spacing=(1.0, -1.0))
    with pytest.raises(ValueError, match="origin"):
        marching_squares(f, 0.5, origin=(1.0,) * 3)
    with pytest.raises(ValueError, match="'asymptotic', 'midpoint', 'low', 'high'"):
        marching_squares(f, 0.5, decider="bilinear")
    with pytest.raises(ValueError, match="mask must have the shape"):
        marching_squares(f, 0.5, mask=np.ones((4, 3), dtype=bool))
    with pytest.raises(TypeError, match="mask must be an array of bool"):
        marching_squares(f, 0.5, mask=np.ones((3, 4)))
    grid = RectilinearGrid([np.arange(3.0), np.arange(4.0)])
    with pytest.raises(ValueError, match="not both"):
        marching_squares(f, 0.5, grid=grid, spacing=(1, 1))
    with pytest.raises(ValueError, match="grid has shape"):
        marching_squares(np.zeros((4, 3)), 0.5, grid=grid)
    with pytest.raises(ValueError, match="grid has shape"):
        marching_squares(f, 0.5, grid=RectilinearGrid([np.arange(3.0)]))
    with pytest.raises(TypeError, match="grid"):
        marching_squares(f, 0.5, grid="grid")
    with pytest.raises(TypeError):
        marching_squares(f, 0.5, (1, 1))  # options are keyword-only
