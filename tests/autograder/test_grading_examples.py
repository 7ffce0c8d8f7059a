"""Grading the example submissions: correct ones get full marks, buggy ones a known score."""

import pytest

from autograder.grade import grade_submissions

from tests.autograder.support import EXAMPLES

# The per-task scores each buggy example documents in its docstring.
BUGGY = {
    "volume-data": {"index_to_physical": 1.0, "downsample_mean": 1.0, "clean_volume": 5 / 9,
                    "swap_byte_order": 1 / 6, "resample": 1.2},
    "grids": {"uniform_points": 1 / 6, "quad_cells": 1.0, "locate_rectilinear": 8 / 9,
              "barycentric": 1.0},
    "interpolation": {"lerp": 1.0, "nearest_1d": 0.8, "linear_1d": 1.0, "bilinear": 1.0,
                      "trilinear": 10 / 7, "trilinear_physical": 1 / 7,
                      "catmull_rom_weights": 1.0, "cubic_1d": 4 / 6, "idw": 0.6,
                      "gradient": 0.6},
    # the saddles decided by the midpoint rule: only saddle cases are lost
    "marching-squares": {"ms_case_index": 1.0, "ms_edge_vertex": 1.0,
                         "asymptotic_decider": 0.5, "marching_squares": 36 / 13},
    "volume-rendering": {"ray_box_intersection": 1.4, "trilinear_sample": 0.7, "over": 1 / 7,
                         "composite_ray": 0.4, "tf_lookup": 1.0, "ray_first_hit": 4 / 11,
                         "ray_mip": 3 / 8, "ray_average": 3 / 8, "log_histogram": 1.0,
                         "tf2d_rectangles": 0.5, "correct_opacity": 1 / 7},
}
MAX = {"volume-data": 6.0, "grids": 5.0, "interpolation": 11.0, "marching-squares": 6.0,
       "volume-rendering": 12.0}


@pytest.fixture(scope="module", params=sorted(BUGGY))
def graded(request):
    name = request.param
    correct, buggy = grade_submissions(
        [EXAMPLES / name / "correct.py", EXAMPLES / name / "buggy.py"], name, jobs=2,
        allow_weak_sandbox=True)
    return name, correct, buggy


def test_correct_example_gets_full_marks(graded):
    name, correct, _ = graded
    failing = [(t.task, c.name, c.message) for t in correct.tasks for c in t.cases
               if not c.passed]
    assert failing == []
    assert correct.score == pytest.approx(MAX[name]) and correct.max_score == MAX[name]


def test_buggy_example_gets_exactly_the_documented_score(graded):
    name, _, buggy = graded
    assert {t.task: t.score for t in buggy.tasks} == pytest.approx(BUGGY[name])
    assert buggy.score == pytest.approx(sum(BUGGY[name].values()))
    assert 0 < buggy.score < buggy.max_score


def test_buggy_docstring_states_the_total(graded):
    name, _, buggy = graded
    text = (EXAMPLES / name / "buggy.py").read_text()
    assert f"{buggy.score:.4f}".rstrip("0") in text


def test_sandbox_mode_is_reported(graded):
    _, correct, _ = graded
    assert {t.mode for t in correct.tasks} <= {"bwrap", "rlimits"}
    assert all(t.mode for t in correct.tasks)
    assert {t.mode for t in correct.tasks} == {correct.sandbox_mode}


def test_hidden_cases_are_each_students_own_variant(graded):
    _, correct, buggy = graded
    assert correct.hidden and (correct.identity, buggy.identity) == ("correct", "buggy")
    assert all({c.visibility for c in t.cases} == {"visible", "hidden"} for t in correct.tasks)
