"""Each lesson and its assignment agree: the instructor notebook's solutions get
full marks on the tasks the lesson checks, the released student notebook (stubs
only) gets zero and is told "not implemented"; every task of every assignment
is checked by some lesson."""

import json
import re

import pytest

from autograder.assignments import assignment_names, get_assignment
from autograder.grade import grade_submissions
from tests.autograder.support import ROOT

CHECK = re.compile(r"""^check\(\s*["']([A-Za-z_]\w*)["']""", re.M)


def _checked_tasks(path) -> set[str]:
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    return {name for c in cells if c["cell_type"] == "code"
            for name in CHECK.findall("".join(c["source"]))}


LESSONS = {p.name: _checked_tasks(p) for p in sorted((ROOT / "lessons" / "source").glob("*.ipynb"))}
PAIRS = [(a, lesson) for a in assignment_names() for lesson, tasks in LESSONS.items()
         if tasks & set(get_assignment(a).task_names())]


@pytest.mark.parametrize("assignment", assignment_names())
def test_every_task_is_checked_by_a_lesson(assignment):
    checked = set().union(*LESSONS.values())
    missing = [t for t in get_assignment(assignment).task_names() if t not in checked]
    assert missing == [], f"no lesson calls check() for {missing}"


@pytest.fixture(scope="module", params=PAIRS, ids=[f"{a}-{lesson}" for a, lesson in PAIRS])
def graded(request):
    assignment, lesson = request.param
    tasks = sorted(LESSONS[lesson] & set(get_assignment(assignment).task_names()))
    source, student = grade_submissions(
        [ROOT / "lessons" / "source" / lesson, ROOT / "lessons" / "student" / lesson],
        assignment, jobs=2, tasks=tasks, allow_weak_sandbox=True)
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
