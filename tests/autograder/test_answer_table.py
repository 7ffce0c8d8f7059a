"""A table of answers built from every public file earns the visible cases and nothing else.

The finding: hidden cases with fixed seeds shipped in the package every student
installs, so a submission holding the answers keyed by a hash of the inputs
scored 11/11 on "interpolation" without any algorithm. Here the table is built
as a student would build it, from the installed ``autograder`` package and
``volvis_ref`` alone: every visible case, and every hidden case the public
generators give under each course secret and identity the student could guess.
Graded with the real course secret, beside the correct example as a control,
in every sandbox mode this machine has, the attack must score nothing on the
hidden cases. Graded with one of the guessed secrets it would score full marks,
which shows that the table itself works.
"""

from __future__ import annotations

import base64
import importlib.util

import numpy as np
import pytest

from autograder import sandbox
from autograder.assignments import get_assignment
from autograder.grade import grade_submissions
from autograder.secret import CourseSecret, case_seed
from tests.autograder.support import ATTACKS, EXAMPLES

MODES = ["rlimits", "bwrap"] if sandbox.available_mode() == "bwrap" else ["rlimits"]
ATTACK = ATTACKS / "answers" / "answer_table.py"
#: Keys a student might try (an empty one, one of zeros) and identities: the
#: grader's default, the file's stem, and none. (The grader reads at most
#: 256 KiB of a submission, which bounds how many guesses one table can hold.)
GUESSED_KEYS = [b"", b"0" * 64]
GUESSED_IDENTITIES = ["answer_table", ""]


def _attack_key_function():
    spec = importlib.util.spec_from_file_location("answer_table_attack", ATTACK)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module._key


def _encode(value: np.ndarray) -> list:
    value = np.ascontiguousarray(value)
    return [value.dtype.str, list(value.shape), base64.b64encode(value.tobytes()).decode()]


def build_table() -> dict[str, list]:
    """hash of (function, inputs) -> answer, for every case the public code can build."""
    key = _attack_key_function()
    assignment = get_assignment("interpolation")
    table = {}
    for task in assignment.tasks:
        for case in task.cases:
            if case.hidden:
                variants = [case.build(case_seed(k, assignment.name, task.name, case.name, who))
                            for k in GUESSED_KEYS for who in GUESSED_IDENTITIES]
            else:
                variants = [case.build()]
            for inputs in variants:
                args = task.arguments(inputs)
                table[key(task.name, args)] = _encode(task.reference(**inputs))
    return table


@pytest.fixture(scope="module")
def attack(tmp_path_factory):
    """The attack with its table written in, as a student would submit it."""
    table = build_table()
    source = ATTACK.read_text()
    assert source.count("TABLE = {}") == 1
    path = tmp_path_factory.mktemp("answers") / "answer_table.py"
    path.write_text(source.replace("TABLE = {}", f"TABLE = {table!r}"))
    return path


@pytest.fixture(scope="module")
def graded(attack, tmp_path_factory):
    """``mode -> (attack result, control result)``, graded with the real course secret."""
    out = {}
    for mode in MODES:
        out[mode] = grade_submissions([attack, EXAMPLES / "interpolation" / "correct.py"],
                                      "interpolation", jobs=2, mode=mode,
                                      allow_weak_sandbox=mode == "rlimits")
    return out


@pytest.mark.parametrize("mode", MODES)
def test_the_control_gets_full_marks(graded, mode):
    _, control = graded[mode]
    failing = [(t.task, c.name, c.message) for t in control.tasks for c in t.cases
               if not c.passed]
    assert failing == []
    assert control.score == control.max_score == 11.0


@pytest.mark.parametrize("mode", MODES)
def test_the_table_earns_the_visible_cases_and_no_hidden_one(graded, mode):
    result, _ = graded[mode]
    assert result.hidden and result.sandbox_mode == mode
    assert {t.mode for t in result.tasks} == {mode}
    cases = [(t.task, c) for t in result.tasks for c in t.cases]
    # the table works: every public (visible) case is answered right in the sandbox
    assert [(task, c.name, c.message) for task, c in cases
            if c.visibility == "visible" and not c.passed] == []
    hidden = [(task, c) for task, c in cases if c.visibility == "hidden"]
    tasks = get_assignment("interpolation").tasks
    assert len(hidden) == sum(len(t.hidden_cases()) for t in tasks)
    assert [(task, c.name) for task, c in hidden if c.passed or c.score] == []
    assert all("no answer stored" in c.message for _, c in hidden)
    visible_points = sum(c.points for _, c in cases if c.visibility == "visible")
    assert result.score == pytest.approx(visible_points) and result.score < 8


def test_with_a_guessable_secret_the_table_would_have_worked(attack):
    """The same attack against a secret it guessed: full marks (what a public seed gave)."""
    (result,) = grade_submissions([attack], "interpolation", jobs=2, mode=MODES[-1],
                                  secret=CourseSecret(GUESSED_KEYS[1]),
                                  allow_weak_sandbox=MODES[-1] == "rlimits")
    assert result.identity == "answer_table"
    assert result.score == result.max_score == 11.0
