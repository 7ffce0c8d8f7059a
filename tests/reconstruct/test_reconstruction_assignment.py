"""Grading the "reconstruction" example submissions."""

import pytest

from autograder.grade import grade_submissions
from tests.autograder.support import EXAMPLES

BUGGY = {"pca_normal": 0.0, "orient_towards": 1.0, "divergence": 1 / 3, "pole_is_inside": 1.0}


@pytest.fixture(scope="module")
def graded():
    return grade_submissions([EXAMPLES / "reconstruction" / "correct.py",
                              EXAMPLES / "reconstruction" / "buggy.py"], "reconstruction", jobs=2,
                             allow_weak_sandbox=True)


def test_correct_example_gets_full_marks(graded):
    correct, _ = graded
    failing = [(t.task, c.name, c.message) for t in correct.tasks for c in t.cases if not c.passed]
    assert failing == []


def test_buggy_example_gets_the_documented_scores(graded):
    _, buggy = graded
    assert {t.task: t.score for t in buggy.tasks} == pytest.approx(BUGGY)
    assert buggy.score == pytest.approx(sum(BUGGY.values()))
