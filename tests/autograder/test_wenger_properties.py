"""autograder.assignments.marching_squares.wenger_properties: Wenger's properties 1-4
of marching-squares isolines, checked on the reference's isolines (which have them) and
on isolines broken in known ways (which lose a known property)."""

import numpy as np
import pytest

import volvis_ref as vr
from autograder.assignments import marching_squares as ms
from autograder.assignments.marching_squares import WENGER_PROPERTIES, wenger_properties

_VISIBLE = [(c.build()["image"], c.build()["level"])
            for c in ms.ASSIGNMENT.tasks[-1].cases if not c.hidden]


def _lines(image, level, decider="asymptotic"):
    return list(vr.contour.marching_squares(image, level, decider=decider))


def _failing(lines, image, level):
    return {p.number for p in wenger_properties(lines, image, level) if not p.passed}


def test_reports_the_four_properties_in_order():
    image, level = _VISIBLE[0]
    out = wenger_properties(_lines(image, level), image, level)
    assert [p.number for p in out] == [1, 2, 3, 4]
    assert [p.statement for p in out] == [WENGER_PROPERTIES[k] for k in (1, 2, 3, 4)]
    assert "strictly positive" in WENGER_PROPERTIES[4]
    assert str(out[2]).startswith("Property 3 holds:")


def test_counts_edges_of_a_single_peak():
    # a 3 x 3 grid with one positive point in the middle: its 4 edges are bipolar, the
    # 8 border edges negative, and the isoline is the diamond through the 4 midpoints
    image = np.zeros((3, 3))
    image[1, 1] = 2.0
    lines = _lines(image, 1.0)
    np.testing.assert_allclose(sorted(map(tuple, lines[0][:-1])),
                               [(0.5, 1.0), (1.0, 0.5), (1.0, 1.5), (1.5, 1.0)])
    p1, p2, p3, p4 = wenger_properties(lines, image, 1.0)
    assert p1.passed and "4 segment(s)" in p1.detail
    assert p2.passed and "all 5 vertices" in p2.detail
    assert p3.passed and "4 bipolar edge(s)" in p3.detail
    assert p4.passed and "8 negative or strictly positive edge(s)" in p4.detail


@pytest.mark.parametrize("index", range(len(_VISIBLE)))
@pytest.mark.parametrize("decider", ["asymptotic", "midpoint", "low", "high"])
def test_reference_isolines_have_the_properties(index, decider):
    image, level = _VISIBLE[index]
    assert _failing(_lines(image, level, decider), image, level) == set()


@pytest.mark.parametrize("make", [ms._on_level_image, ms._isolated_on_level,
                                  ms._on_level_values, ms._noise_with_saddles,
                                  ms._bumps_image])
def test_reference_isolines_have_the_properties_on_generated_grids(make):
    rng = np.random.default_rng(20)
    for _ in range(15):
        inputs = make(rng)
        image, level = inputs["image"], inputs["level"]
        assert _failing(_lines(image, level), image, level) == set(), (image, level)


def test_every_decider_on_noise_without_values_at_the_level():
    # "high" may send two segments along the same diagonal when two opposite corners are
    # exactly at the level (a degenerate saddle); away from such values every decider is fine
    rng = np.random.default_rng(21)
    for _ in range(20):
        image = rng.random((int(rng.integers(5, 12)), int(rng.integers(5, 12))))
        for decider in ("asymptotic", "midpoint", "low", "high"):
            assert _failing(_lines(image, 0.5, decider), image, 0.5) == set()


def test_an_isolated_point_at_the_level_still_meets_its_edges():
    # the reference drops the line that collapses onto the point; the point is on the
    # isoline all the same, so its four bipolar edges are met there
    image = np.zeros((3, 3))
    image[1, 1] = 1.0
    assert _lines(image, 1.0) == []
    assert _failing([], image, 1.0) == set()


_SMALL = np.array([[1, 2, 3, 2, 1], [2, 6, 7, 4, 2], [3, 7, 9, 5, 3], [2, 4, 6, 8, 4],
                   [1, 2, 3, 6, 5]], dtype=float)


def test_a_missing_line_breaks_property_3():
    image = np.zeros((6, 6))
    image[1, 1] = image[4, 4] = 2.0
    lines = _lines(image, 1.0)
    assert len(lines) == 2
    assert _failing(lines[1:], image, 1.0) == {3}


def test_a_line_given_twice_breaks_property_1():
    lines = _lines(_SMALL, 5.0)
    assert _failing(lines + lines[:1], _SMALL, 5.0) == {1}


def test_transposed_lines_break_properties_3_and_4():
    image = ms._ON_LEVEL
    lines = _lines(image, 0.5)
    failing = _failing([line[:, ::-1] for line in lines], image, 0.5)
    assert {3, 4} <= failing


def test_vertices_off_the_edges_break_property_2():
    lines = _lines(_SMALL, 5.0)
    bent = [line.copy() for line in lines]
    bent[0][2] += [0.1, 0.1]        # one vertex moved into a square
    assert 2 in _failing(bent, _SMALL, 5.0)


def test_a_segment_across_two_squares_breaks_property_1():
    image = np.zeros((4, 3))
    image[1:3, 1] = 2.0
    line = np.array([[0.5, 1.0], [2.5, 1.0]])     # from one bipolar edge straight across
    assert 1 in _failing([line], image, 1.0)


def test_a_vertex_on_a_strictly_positive_edge_breaks_property_4():
    image = ms._BLOB                       # (1, 1) = 2 and (1, 2) = 3: strictly above 1.5
    lines = _lines(image, 1.5) + [np.array([[1.0, 1.5], [0.5, 1.0]])]
    failing = _failing(lines, image, 1.5)
    assert 4 in failing


def test_a_segment_along_a_bipolar_edge_breaks_property_3():
    image = np.array([[0.0, 0.0], [1.0, 0.0]])
    line = np.array([[0.0, 0.0], [1.0, 0.0]])     # the whole edge (0,0)-(1,0)
    assert 3 in _failing([line], image, 0.5)


@pytest.mark.parametrize("lines", [[np.zeros((1, 2))], [np.zeros((3, 3))],
                                   [np.array([[0.0, np.nan], [1.0, 0.0]])], [[["a", "b"]]]])
def test_malformed_lines_fail_every_property(lines):
    out = wenger_properties(lines, np.eye(3), 0.5)
    assert [p.passed for p in out] == [False] * 4
    assert "line 0" in out[0].detail


@pytest.mark.parametrize("kwargs, word", [
    (dict(image=np.zeros(4), level=0.5), "image"),
    (dict(image=np.zeros((1, 4)), level=0.5), "image"),
    (dict(image=np.array([[0.0, np.nan], [0.0, 0.0]]), level=0.5), "image"),
    (dict(image=np.zeros((2, 2)), level=np.nan), "level"),
    (dict(image=np.zeros((2, 2)), level=0.5, atol=-1.0), "atol"),
])
def test_bad_inputs_name_the_parameter(kwargs, word):
    with pytest.raises(ValueError, match=word):
        wenger_properties([], **kwargs)


def test_inputs_are_not_modified():
    image = _SMALL.copy()
    lines = _lines(image, 5.0)
    copies = [line.copy() for line in lines]
    wenger_properties(lines, image, 5.0)
    assert np.array_equal(image, _SMALL)
    assert all(np.array_equal(a, b) for a, b in zip(lines, copies))
