"""The "registration" assignment: references agree with independent code.

Its examples are graded with every assignment's, in tests/autograder/test_grading_examples.py.
"""

import numpy as np

from autograder.assignments import get_assignment
from autograder.secret import case_seed
from tests.naive.registration import naive_compose_cycle, naive_icp_step, naive_rigid_transform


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
    for c in task.cases:
        for inp in _variants(task, c, course_secret):
            t = inp["transform"]
            moved = inp["source"] @ t[:3, :3].T + t[:3, 3]
            np.testing.assert_allclose(task.reference(**inp),
                                       naive_icp_step(moved, inp["target"]) @ t, atol=1e-8)


def test_visible_cases_cover_documented_edges():
    import math

    a = get_assignment("registration")
    vis = {t.name: [c.build() for c in t.visible_cases()] for t in a.tasks}
    # coplanar clouds (3 points, a flat scan) and integer / float32 coordinates
    ranks = [np.linalg.matrix_rank(i["source"] - i["source"].mean(0), tol=1e-9)
             for i in vis["rigid_fit"]]
    assert ranks.count(2) >= 2
    kinds = {i["source"].dtype.str for i in vis["rigid_fit"]}
    assert {np.dtype(np.int64).str, np.dtype(np.float32).str} <= kinds
    # a ratio that is a whole number in floating point: ceil keeps it, int() + 1 does not
    ratios = [math.log(1 - i["confidence"]) / math.log(1 - i["p"] ** 3)
              for i in vis["ransac_trials"]]
    assert any(r == int(r) and r > 1 for r in ratios)
    assert any(0 < r - math.floor(r) < 1e-9 for r in ratios)
    assert any(r == 0 for r in ratios)  # log(1 - confidence) rounds to 0: at least 1
    lengths = {len(i["transforms"]) for i in vis["compose_cycle"]}
    assert 1 in lengths and 2 in lengths
    assert any(i["transforms"][0].dtype.kind == "i" for i in vis["compose_cycle"])


def test_whole_number_trials_are_exact_in_every_form(course_secret):
    import math

    task = get_assignment("registration").task("ransac_trials")
    c = next(c for c in task.cases if c.name == "a whole number of trials")
    for who in ("alice", "bob", "carol", "dave"):
        inp = c.build(case_seed(course_secret, "registration", task.name, c.name, who))
        p, conf = inp["p"], inp["confidence"]
        lesson = max(1, math.ceil(math.log(1 - conf) / math.log(1 - p ** 3)))
        assert lesson == task.reference(**inp)
        assert int(math.log(1 - conf) / math.log(1 - p ** 3)) + 1 != lesson


def test_cases_pass_fresh_writeable_arrays(course_secret):
    a = get_assignment("registration")
    for task in a.tasks:
        for c in task.cases:
            for inputs in _variants(task, c, course_secret):
                for value in inputs.values():
                    for arr in (value if isinstance(value, list) else [value]):
                        if isinstance(arr, np.ndarray):
                            assert arr.flags.writeable, (task.name, c.name)
