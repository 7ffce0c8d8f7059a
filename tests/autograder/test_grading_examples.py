"""Grading the example submissions of every assignment in the registry.

Each assignment has a folder ``examples/<assignment>/`` with ``correct.py``, which
must get full marks, and one or more ``buggy*.py``, whose docstrings say what
each task earns: a bullet per task (or per group of tasks) ending in
``(F of P points)`` (the fraction F of the task's P points) or ``correct
(P points)``, and a line ``Expected score S / M``. The expectations are read
from those docstrings, never restated here, and checked against the registry
(every task named once, with its points) before the grading checks them
against the scores.
"""

from __future__ import annotations

import ast
import re
from fractions import Fraction
from pathlib import Path

import pytest

from autograder.assignments import Assignment, assignment_names, get_assignment
from autograder.grade import grade_submissions
from tests.autograder.support import EXAMPLES

_BULLET = re.compile(r"^- (?P<tasks>\w+(?:, \w+)*): (?P<text>.*)$")
_SHARE = re.compile(r"\((?:(?P<share>[^()]*?) of )?(?P<points>\d+(?:\.\d+)?(?: \+ \d+(?:\.\d+)?)*)"
                    r" points?\)\.?$")
_TOTAL = re.compile(r"Expected score (?P<score>\d+(?:\.\d+)?) / (?P<max>\d+(?:\.\d+)?)")


def _example_files(assignment: str) -> dict[str, Path]:
    folder = EXAMPLES / assignment
    return {p.name: p for p in sorted(folder.iterdir())} if folder.is_dir() else {}


def _buggy_names(files) -> list[str]:
    return [name for name in files if name.startswith("buggy")]


def _bullets(docstring: str) -> list[str]:
    """The docstring's ``- ...`` bullets, each with its indented continuation lines joined."""
    bullets, continues = [], False
    for line in docstring.splitlines():
        if line.startswith("- "):
            bullets.append(line.strip())
            continues = True
        elif continues and line.startswith("  ") and line.strip():
            bullets[-1] += " " + line.strip()
        else:
            continues = False  # a bullet ends at the first line that does not continue it
    return bullets


def documented_scores(path: Path, assignment: Assignment) -> dict[str, float]:
    """Task -> the score the example's docstring says it earns (every task, checked)."""
    docstring = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    points = {t.name: t.points for t in assignment.tasks}
    scores: dict[str, float] = {}
    for bullet in _bullets(docstring):
        head, share = _BULLET.match(bullet), _SHARE.search(bullet)
        assert head and share, f"{path.name}: a bullet without '(F of P points)': {bullet!r}"
        tasks = head["tasks"].split(", ")
        assert set(tasks) <= set(points), f"{path.name}: no such task in {tasks}"
        assert not set(tasks) & set(scores), f"{path.name}: {tasks} described twice"
        stated = sum(float(p) for p in share["points"].split(" + "))
        assert stated == sum(points[t] for t in tasks), (
            f"{path.name}: {tasks} are worth {sum(points[t] for t in tasks)} points, not {stated}")
        fraction = Fraction(1) if share["share"] is None else Fraction(
            share["share"].split("=")[-1].strip())
        assert 0 <= fraction <= 1, f"{path.name}: {tasks} earn {fraction} of their points"
        scores.update({t: float(fraction * Fraction(points[t])) for t in tasks})
    assert set(scores) == set(points), (
        f"{path.name}: the docstring says nothing about {sorted(set(points) - set(scores))}")
    return scores


def test_every_example_folder_is_an_assignment():
    folders = {p.name for p in EXAMPLES.iterdir() if p.is_dir() and not p.name.startswith(".")}
    assert folders <= set(assignment_names()), folders - set(assignment_names())


@pytest.mark.parametrize("assignment", assignment_names())
def test_examples_are_a_correct_one_and_documented_buggy_ones(assignment):
    files = _example_files(assignment)
    assert files, f"examples/{assignment}/ is missing"
    assert "correct.py" in files and _buggy_names(files), (
        f"examples/{assignment}/ needs correct.py and at least one buggy*.py, has {list(files)}")
    assert set(files) == {"correct.py", *_buggy_names(files)}, list(files)
    a = get_assignment(assignment)
    for name in _buggy_names(files):
        scores = documented_scores(files[name], a)
        lost = [t.name for t in a.tasks if scores[t.name] < t.points]
        assert lost, f"{name} documents full marks: a buggy example must lose points"
        total = _TOTAL.search(files[name].read_text(encoding="utf-8"))
        assert total, f"{name}: no 'Expected score S / M' line"
        assert float(total["max"]) == a.max_score
        assert float(total["score"]) == pytest.approx(sum(scores.values()), abs=5e-5)


@pytest.fixture(scope="module", params=assignment_names())
def graded(request):
    """``(assignment, {file name: result})`` for the assignment's examples."""
    files = _example_files(request.param)
    if "correct.py" not in files or not _buggy_names(files):
        pytest.fail(f"examples/{request.param}/ has no correct.py and buggy*.py to grade")
    names = ["correct.py", *_buggy_names(files)]
    results = grade_submissions([files[n] for n in names], request.param, jobs=2,
                                allow_weak_sandbox=True)
    return request.param, dict(zip(names, results))


def test_examples_score_what_they_document(graded):
    assignment, results = graded
    a = get_assignment(assignment)
    correct = results["correct.py"]
    failing = [(t.task, c.name, c.message) for t in correct.tasks for c in t.cases
               if not c.passed]
    assert failing == []
    assert correct.score == pytest.approx(a.max_score) and correct.max_score == a.max_score
    for name in _buggy_names(_example_files(assignment)):
        buggy = results[name]
        expected = documented_scores(EXAMPLES / assignment / name, a)
        assert {t.task: t.score for t in buggy.tasks} == pytest.approx(expected), name
        assert 0 < buggy.score < buggy.max_score, name


def test_sandbox_mode_is_reported(graded):
    _, results = graded
    correct = results["correct.py"]
    assert {t.mode for t in correct.tasks} <= {"bwrap", "rlimits"}
    assert all(t.mode for t in correct.tasks)
    assert {t.mode for t in correct.tasks} == {correct.sandbox_mode}


def test_hidden_cases_are_each_students_own_variant(graded):
    _, results = graded
    assert all(r.hidden and r.identity == Path(name).stem for name, r in results.items())
    correct = results["correct.py"]
    assert all({c.visibility for c in t.cases} == {"visible", "hidden"} for t in correct.tasks)
