"""Grading the dual-contouring example submissions: full marks and the documented score."""

import pytest

from autograder.grade import grade_submissions
from tests.autograder.support import EXAMPLES

BUGGY = {"qef_vertex": 4 / 7, "cell_crossings": 1.0, "surface_nets_vertex": 0.4,
         "dc_quads": 2 / 6}


@pytest.fixture(scope="module")
def graded():
    folder = EXAMPLES / "dual-contouring"
    return grade_submissions([folder / "correct.py", folder / "buggy.py"], "dual-contouring",
                             jobs=2, allow_weak_sandbox=True)


def test_correct_example_gets_full_marks(graded):
    correct, _ = graded
    failing = [(t.task, c.name, c.message) for t in correct.tasks for c in t.cases
               if not c.passed]
    assert failing == []
    assert correct.score == pytest.approx(5.0) and correct.max_score == pytest.approx(5.0)


def test_buggy_example_gets_exactly_the_documented_score(graded):
    _, buggy = graded
    assert {t.task: t.score for t in buggy.tasks} == pytest.approx(BUGGY)
    text = (EXAMPLES / "dual-contouring" / "buggy.py").read_text()
    assert f"{buggy.score:.4f}".rstrip("0") in text
