"""The "registration" assignment: references agree with independent code, examples score as documented."""

import numpy as np
import pytest

from autograder.assignments import get_assignment
from autograder.grade import grade_submissions
from autograder.secret import case_seed
from tests.autograder.support import EXAMPLES
from tests.naive.registration import naive_compose_cycle, naive_icp_step, naive_rigid_transform

BUGGY = {"rigid_fit": 1.6, "icp_step": 2 / 3, "ransac_trials": 0.2, "compose_cycle": 0.0}


def _variants(task, c, key):
    """The inputs of a case: the visible one, or three students' hidden variants."""
    if not c.hidden:
        return [c.build()]
    return [c.build(case_seed(key, "registration", task.name, c.name, who))
            for who in ("alice", "bob", "carol")]


def test_references_match_naive_twins(course_secret):
    assignment = get_assignment("registration")
    naive = {"rigid_fit": naive_rigid_transform, "compose_cycle": naive_compose_cycle}
    for name, fn in naive.items():
        task = assignment.task(name)
        for c in task.cases:
            for inputs in _variants(task, c, course_secret):
                np.testing.assert_allclose(task.reference(**inputs),
                                           fn(*task.arguments(inputs)), atol=1e-8)
    task = assignment.task("icp_step")
    for c, inp in ((c, inp) for c in task.cases for inp in _variants(task, c, course_secret)):
        t = inp["transform"]
        moved = inp["source"] @ t[:3, :3].T + t[:3, 3]
        np.testing.assert_allclose(task.reference(**inp), naive_icp_step(moved, inp["target"]) @ t,
                                   atol=1e-8)


@pytest.fixture(scope="module")
def graded():
    return grade_submissions([EXAMPLES / "registration" / "correct.py",
                              EXAMPLES / "registration" / "buggy.py"], "registration", jobs=2,
                             allow_weak_sandbox=True)


def test_correct_example_gets_full_marks(graded):
    correct, _ = graded
    assert [(t.task, c.name) for t in correct.tasks for c in t.cases if not c.passed] == []
    assert correct.score == pytest.approx(correct.max_score) and correct.max_score == 6.0


def test_buggy_example_gets_the_documented_score(graded):
    _, buggy = graded
    assert {t.task: t.score for t in buggy.tasks} == pytest.approx(BUGGY)
    text = (EXAMPLES / "registration" / "buggy.py").read_text()
    assert f"{buggy.score:.4f}".rstrip("0") in text
