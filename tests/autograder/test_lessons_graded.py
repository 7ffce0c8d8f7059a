"""Each lesson and its assignment agree: the instructor notebook's solutions get
full marks, the released student notebook (stubs only) gets zero."""

import pytest

from autograder.assignments import assignment_names, get_assignment
from autograder.grade import grade_submissions

from tests.autograder.support import ROOT


def _lesson(assignment: str, kind: str):
    number = get_assignment(assignment).lesson
    found = sorted((ROOT / "lessons" / kind).glob(f"{number}_*.ipynb"))
    assert len(found) == 1, f"assignment {assignment!r} names lesson {number!r}: found {found}"
    return found[0]


@pytest.fixture(scope="module", params=assignment_names())
def graded(request):
    name = request.param
    source, student = grade_submissions(
        [_lesson(name, "source"), _lesson(name, "student")], name, jobs=2)
    return source, student


def test_instructor_notebook_gets_full_marks(graded):
    source, _ = graded
    failing = [(t.task, c.name, c.message) for t in source.tasks for c in t.cases if not c.passed]
    assert failing == []
    assert source.score == pytest.approx(source.max_score)


def test_student_notebook_stubs_score_zero_and_say_not_implemented(graded):
    _, student = graded
    assert student.score == 0
    for task in student.tasks:
        assert all("not implemented" in c.message.lower() for c in task.cases), task.task
