"""The marching-squares case table is derived from the sign rules: check it."""

import numpy as np
import pytest

from tests.naive.contour import naive_case_index, naive_cell_segments
from volvis_ref.contour import tables

CASES = range(16)


def _segments(case, joined):
    return [tuple(int(e) for e in s) for s in tables.SEGMENTS[case, joined]
            if s[0] >= 0]


def test_sixteen_cases_and_segment_counts():
    assert tables.SEGMENTS.shape == (16, 2, 2, 2)
    expected = [0] + [1] * 4 + [2] + [1] * 4 + [2] + [1] * 4 + [0]
    assert tables.N_SEGMENTS.tolist() == expected
    assert tables.AMBIGUOUS == (5, 10)


def test_geometry_of_the_unit_square():
    assert tables.CORNERS.tolist() == [[0, 0], [1, 0], [1, 1], [0, 1]]
    assert tables.EDGES.tolist() == [[0, 1], [1, 2], [2, 3], [3, 0]]
    assert tables.EDGE_AXIS.tolist() == [0, 1, 0, 1]
    assert tables.EDGE_ORIGIN.tolist() == [[0, 0], [1, 0], [0, 1], [0, 0]]


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("joined", [0, 1])
def test_each_bipolar_edge_used_once_and_no_other(case, joined):
    used = [e for seg in _segments(case, joined) for e in seg]
    bipolar = np.flatnonzero(tables.BIPOLAR[case]).tolist()
    assert sorted(used) == bipolar
    assert len(bipolar) in (0, 2, 4)


@pytest.mark.parametrize("case", CASES)
def test_unambiguous_cases_do_not_depend_on_the_decision(case):
    same = _segments(case, 0) == _segments(case, 1)
    assert same == (case not in (5, 10))


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("joined", [0, 1])
def test_complementary_case_reverses_the_segments(case, joined):
    # swapping signs swaps which corners a saddle joins and flips orientation
    other = 15 - case
    flipped = sorted((b, a) for a, b in _segments(other, 1 - joined))
    assert sorted(_segments(case, joined)) == flipped


def _rotate_case(case):
    # rotation by 90 degrees: corner c moves to corner c + 1
    return sum(((case >> c) & 1) << ((c + 1) % 4) for c in range(4))


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("joined", [0, 1])
def test_rotation_maps_segments_to_rotated_segments(case, joined):
    rotated = sorted(((a + 1) % 4, (b + 1) % 4) for a, b in _segments(case, joined))
    assert sorted(_segments(_rotate_case(case), joined)) == rotated


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("joined", [0, 1])
def test_table_matches_the_cell_reasoning_of_the_naive_twin(case, joined):
    vals = [1.0 if (case >> c) & 1 else -1.0 for c in range(4)]
    decider = "high" if joined else "low"
    assert sorted(_segments(case, joined)) == sorted(naive_cell_segments(vals, 0.0, decider))


@pytest.mark.parametrize("case", [c for c in CASES if 0 < c < 15])
@pytest.mark.parametrize("joined", [0, 1])
def test_positive_corners_on_the_left_of_midpoint_segments(case, joined):
    # with vertices at edge midpoints no corner lies on a segment
    mid = {e: tables.CORNERS[list(tables.EDGES[e])].mean(axis=0) for e in range(4)}
    for a, b in _segments(case, joined):
        d = mid[b] - mid[a]
        shared = set(tables.EDGES[a].tolist()) & set(tables.EDGES[b].tolist())
        # the corner cut off by the segment, or every corner for a straight cut
        corners = shared if shared else range(4)
        for c in corners:
            r = tables.CORNERS[c] - mid[a]
            left = d[0] * r[1] - d[1] * r[0] > 0
            assert left == bool((case >> c) & 1), (case, joined, a, b, c)


def test_case_index_bit_order():
    assert tables.case_index([True, False, False, False]) == 1
    assert tables.case_index([False, True, False, False]) == 2
    assert tables.case_index([False, False, True, False]) == 4
    assert tables.case_index([False, False, False, True]) == 8
    img = np.array([[1.0, 0.0], [0.0, 0.0]])
    assert naive_case_index(img, 0.5).tolist() == [[1]]
    img = np.array([[0.0, 0.0], [1.0, 1.0]])  # corners (1, 0) and (1, 1)
    assert naive_case_index(img, 0.5).tolist() == [[6]]


def test_tables_are_read_only():
    with pytest.raises(ValueError):
        tables.SEGMENTS[0, 0, 0, 0] = 3


@pytest.mark.parametrize("seed", range(3))
def test_case_indices_match_the_naive_loop(seed):
    rng = np.random.default_rng(seed)
    f = rng.integers(0, 3, size=(6, 7)).astype(float)
    f[0, 0] = np.nan
    copy = f.copy()
    np.testing.assert_array_equal(tables.case_indices(f, 1.0), naive_case_index(f, 1.0))
    np.testing.assert_array_equal(f, copy)
    assert tables.case_indices(f, 1.0).dtype == np.int64


def test_case_indices_bad_input():
    with pytest.raises(ValueError, match="image must have 2 dimensions"):
        tables.case_indices(np.zeros(4), 0.0)
    with pytest.raises(ValueError, match="level must not be NaN"):
        tables.case_indices(np.zeros((2, 2)), np.nan)
