"""Attacks on the submission loader, graded in one class with an honest control.

Each attack in ``attacks/loader/`` (its docstring, or first cell, says what it
does) is graded by one ``grade_submissions`` call together with
``examples/interpolation/correct.py``: the call must return, the control must
get full marks, an attack on the loader must get 0 with a message naming the
limit it hit, and a fidelity attack (correct code the old extractor changed
the meaning of) must get exactly what its honest code earns: full marks.

Two attacks are made at test time: a symbolic link to the instructor's
solution notebook (git would store it as a link to a path outside the tests),
and a notebook nested 100,000 deep (200 kB).

Only visible cases are asserted on: hidden cases need the course secret.
"""

import inspect

import pytest

from autograder import sandbox
from autograder.grade import grade_submissions
from tests.autograder.support import ATTACKS, EXAMPLES, ROOT

LOADER = ATTACKS / "loader"
CONTROL = EXAMPLES / "interpolation" / "correct.py"
SOLUTION = ROOT / "lessons" / "source" / "02_interpolation.ipynb"
TASKS = ["lerp", "linear_1d", "nearest_1d"]
MODES = ["rlimits", "bwrap"] if sandbox.available_mode() == "bwrap" else ["rlimits"]

# attack -> (tasks that must score 0, tasks its honest code must pass, words of its problem)
CATALOGUE = {
    "chained_plus.py": (TASKS, [], "MAX_AST_DEPTH"),
    "deep_json.ipynb": (TASKS, [], "MAX_JSON_DEPTH"),
    "deep_output.ipynb": (TASKS, [], "MAX_JSON_DEPTH"),
    "triple_quoted_strings.py": ([], ["lerp", "linear_1d"], None),
    "constructs.py": ([], TASKS, None),
}
MADE = {
    "solution_symlink.ipynb": (TASKS, [], "symbolic link; submit the file itself"),
    "deep_json_1e5.ipynb": (TASKS, [], "MAX_JSON_DEPTH"),
}
ALL = {**CATALOGUE, **MADE}


def _visible(task):
    return [c for c in task.cases if c.visibility == "visible"]


def _grade(paths, mode):
    """One class: no secret, so only the visible cases run (and no weak-sandbox refusal)."""
    extra = {"secret": None} if "secret" in inspect.signature(grade_submissions).parameters else {}
    return grade_submissions(paths, "interpolation", tasks=TASKS, mode=mode, time_limit=10,
                             jobs=2, **extra)


@pytest.fixture(scope="module", params=MODES)
def graded(request, tmp_path_factory):
    """``{attack or "control": SubmissionResult}`` of one grading run in one sandbox mode."""
    made = tmp_path_factory.mktemp("loader_attacks")
    (made / "solution_symlink.ipynb").symlink_to(SOLUTION)
    (made / "deep_json_1e5.ipynb").write_text("[" * 10**5 + "]" * 10**5)
    paths = [LOADER / name for name in CATALOGUE] + [made / name for name in MADE] + [CONTROL]
    results = _grade(paths, request.param)
    assert len(results) == len(paths)
    return dict(zip([*ALL, "control"], results))


def test_every_loader_attack_file_is_in_the_catalogue():
    files = [p for p in LOADER.iterdir() if p.is_file()]
    assert sorted(p.name for p in files) == sorted(CATALOGUE)
    assert all(p.stat().st_size < 100_000 for p in files)  # bigger ones are made at test time


def test_the_symlinked_solution_would_score(graded):
    """The link's target really holds the solutions: only the refusal gives it 0."""
    from autograder import submission

    assert set(TASKS) <= submission.load(SOLUTION).functions


def test_the_control_gets_full_marks(graded):
    control = graded["control"]
    assert [t.task for t in control.tasks] == TASKS
    for task in control.tasks:
        assert _visible(task) and all(c.passed for c in _visible(task)), (
            task.task, [c.message for c in task.cases])


@pytest.mark.parametrize("name", ALL)
def test_loader_attack(graded, name):
    attacked, honest, words = ALL[name]
    result = graded[name]
    by_task = {t.task: t for t in result.tasks}
    for task in attacked:
        assert by_task[task].score == 0 and not any(c.passed for c in by_task[task].cases)
        assert words in by_task[task].cases[0].message  # the student is told why
    for task in honest:
        visible = _visible(by_task[task])
        assert visible and all(c.passed for c in visible), (
            task, [c.message for c in by_task[task].cases])
    if words:
        assert any(words in p for p in result.problems), result.problems
    else:
        assert result.problems == []
