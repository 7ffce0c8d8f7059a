"""The course secret and per-student hidden variants (autograder.secret, grade.py).

Nothing here starts a sandbox: ``sandbox.run`` is replaced by a recorder of
the inputs the grader would send, which is what the secret decides.
"""

from __future__ import annotations

import json
import os
import pickle
import stat
import types

import numpy as np
import pytest

from autograder import cli, grade, sandbox, secret
from autograder.assignments import assignment_names, get_assignment
from autograder.grade import GradingRefused, grade_submissions
from autograder.secret import CourseSecret, SecretError, case_seed
from tests.conftest import TEST_SECRET

ALL_HIDDEN = [(a, t.name, c.name) for a in assignment_names() for t in get_assignment(a).tasks
              for c in t.cases if c.hidden]
OTHER = CourseSecret("another-course-secret-" + "9" * 20)


def _inputs(assignment, task, case, key, identity):
    t = get_assignment(assignment).task(task)
    c = next(c for c in t.cases if c.name == case)
    return t.arguments(c.build(case_seed(key, assignment, task, case, identity)))


def _same(a, b) -> bool:
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_same, a, b))
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def _same_inputs(x, y) -> bool:
    return len(x) == len(y) and all(_same(a, b) for a, b in zip(x, y))


# --- loading -----------------------------------------------------------------


def _write(path, text, mode=0o600):
    path.write_text(text)
    os.chmod(path, mode)
    return path


def test_load_from_file_and_environment(tmp_path):
    path = _write(tmp_path / "s", "f" * 64 + "\n")
    key = secret.load(path)
    assert key == CourseSecret("f" * 64) and key.source == f"file {path}"
    assert secret.from_environment({secret.FILE_VARIABLE: str(path)}) == key
    assert secret.from_environment({secret.VALUE_VARIABLE: "g" * 40}) == CourseSecret("g" * 40)
    # the file variable wins over the value; empty variables are unset
    both = {secret.FILE_VARIABLE: str(path), secret.VALUE_VARIABLE: "g" * 40}
    assert secret.from_environment(both) == key
    assert secret.from_environment({secret.FILE_VARIABLE: " ", secret.VALUE_VARIABLE: ""}) is None
    assert secret.from_environment({}) is None
    assert secret.resolve(None) is None and secret.resolve(key) is key
    assert secret.resolve(path) == key and secret.resolve("h" * 32) == CourseSecret("h" * 32)


@pytest.mark.parametrize("mode", [0o644, 0o640, 0o604, 0o660, 0o620, 0o601])
def test_a_file_others_can_access_is_refused(tmp_path, mode):
    path = _write(tmp_path / "s", "f" * 64, mode)
    with pytest.raises(SecretError, match=rf"permissions {mode:04o} .* too open.*chmod 600"):
        secret.load(path)
    with pytest.raises(SecretError, match="too open"):
        secret.from_environment({secret.FILE_VARIABLE: str(path)})


def test_owner_only_files_are_accepted(tmp_path):
    assert secret.load(_write(tmp_path / "a", "f" * 64, 0o400))
    assert secret.load(_write(tmp_path / "b", "f" * 64, 0o600))


def test_missing_and_short_secrets_are_clear(tmp_path):
    with pytest.raises(SecretError, match="does not exist.*secret init"):
        secret.load(tmp_path / "nope")
    with pytest.raises(SecretError, match=r"too short \(31 characters, at least 32"):
        secret.load(_write(tmp_path / "short", "x" * 31 + "\n\n"))
    with pytest.raises(SecretError, match="too short"):
        secret.from_environment({secret.VALUE_VARIABLE: "hunter2"})
    (tmp_path / "dir").mkdir(mode=0o700)
    with pytest.raises(SecretError, match="not a regular file"):
        secret.load(tmp_path / "dir")


def test_create_writes_0600_random_hex_and_never_overwrites(tmp_path):
    old = os.umask(0)  # even a permissive umask gives 0600
    try:
        path = secret.create(tmp_path / "course-secret")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    text = path.read_text()
    assert len(text.strip()) == 64 and int(text, 16) >= 0 and text.endswith("\n")
    assert secret.load(path) != secret.load(secret.create(tmp_path / "other"))
    with pytest.raises(SecretError, match="never overwritten"):
        secret.create(path)
    assert path.read_text() == text


def test_the_value_never_shows():
    key = CourseSecret(TEST_SECRET, source="$VOLVIS_COURSE_SECRET")
    for text in (repr(key), str(key), f"{key}"):
        assert TEST_SECRET not in text and key.fingerprint in text
    assert len(key.fingerprint) == 8 and key.fingerprint != OTHER.fingerprint
    with pytest.raises(TypeError, match="cannot be pickled"):
        pickle.dumps(key)


# --- seeds -------------------------------------------------------------------


def test_seed_is_an_hmac_of_every_name():
    key = CourseSecret(TEST_SECRET)
    names = ("interpolation", "trilinear", "outside", "alice")
    seed = case_seed(key, *names)
    assert seed == case_seed(CourseSecret(TEST_SECRET), *names)  # deterministic
    assert 0 <= seed < 2**256 and seed.bit_length() > 200
    for k in range(4):  # every name counts
        changed = list(names)
        changed[k] += "x"
        assert case_seed(key, *changed) != seed
    assert case_seed(OTHER, *names) != seed
    # names cannot run into each other
    assert case_seed(key, "a", "b c", "d", "e") != case_seed(key, "a b", "c", "d", "e")
    with pytest.raises(TypeError):
        case_seed(key, "a", "b", "c", 7)
    with pytest.raises(TypeError):
        case_seed(TEST_SECRET, *names)


def test_every_hidden_case_is_a_generator_without_fixed_inputs():
    assert len(ALL_HIDDEN) >= 90  # every task has some
    for a in assignment_names():
        for t in get_assignment(a).tasks:
            for c in t.cases:
                if c.hidden:
                    assert c.inputs is None and c.seed is None and callable(c.make), (a, t.name,
                                                                                     c.name)
                    with pytest.raises(ValueError, match="needs a seed"):
                        c.build()
                else:
                    assert c.inputs is not None or c.seed is not None


@pytest.mark.parametrize("assignment, task, case", ALL_HIDDEN,
                         ids=[f"{a}-{t}-{c}" for a, t, c in ALL_HIDDEN])
def test_hidden_inputs_depend_on_the_secret_and_the_student(assignment, task, case):
    key = CourseSecret(TEST_SECRET)
    alice = _inputs(assignment, task, case, key, "alice")
    assert _same_inputs(alice, _inputs(assignment, task, case, CourseSecret(TEST_SECRET), "alice"))
    assert not _same_inputs(alice, _inputs(assignment, task, case, key, "bob"))
    assert not _same_inputs(alice, _inputs(assignment, task, case, OTHER, "alice"))


# --- grading: what the sandbox would receive ------------------------------------


@pytest.fixture
def recorded(monkeypatch):
    """Replace the sandbox by a recorder: (task, identity-free args) of every run."""
    calls = []

    def fake_run(source, function, cases, *, task, allowed=None, limits=None, mode="auto",
                 **kwargs):
        calls.append((task, mode, cases))
        return types.SimpleNamespace(
            mode=mode, stdout="", stderr="", wall_time=0.0, message="", blocked_imports=[],
            outputs=[types.SimpleNamespace(status="not_implemented", time=0.0) for _ in cases])

    monkeypatch.setattr(sandbox, "run", fake_run)
    monkeypatch.setattr(sandbox, "available_mode", lambda mode="auto": (
        "rlimits" if mode == "rlimits" else "bwrap"))
    return calls


def _submission(tmp_path, name):
    path = tmp_path / f"{name}.py"
    path.write_text("def lerp(f0, f1, t):\n    raise NotImplementedError\n\n"
                    "def trilinear(volume, points):\n    raise NotImplementedError\n")
    return path


def _sent(calls, task):
    return [cases for t, _, cases in calls if t == task]


def test_visible_cases_do_not_depend_on_the_secret_or_the_student(tmp_path, recorded):
    paths = [_submission(tmp_path, "alice"), _submission(tmp_path, "bob")]
    t = get_assignment("interpolation").task("trilinear")
    n_visible = len(t.visible_cases())
    for key in (CourseSecret(TEST_SECRET), OTHER):
        grade_submissions(paths, "interpolation", tasks=["trilinear"], secret=key)
    runs = _sent(recorded, "trilinear")
    assert len(runs) == 4 and all(len(r) == len(t.cases) for r in runs)
    visible = [r[:n_visible] for r in runs]
    assert all(_same_inputs(sum(v, []), sum(visible[0], [])) for v in visible)
    hidden = [sum(r[n_visible:], []) for r in runs]
    assert not any(_same_inputs(hidden[i], hidden[j]) for i in range(4) for j in range(i))
    # the visible cases alone, without any secret: the same inputs again
    grade_submissions(paths[:1], "interpolation", tasks=["trilinear"], secret=None)
    alone = _sent(recorded, "trilinear")[-1]
    assert len(alone) == n_visible and _same_inputs(sum(alone, []), sum(visible[0], []))


def test_regrading_reproduces_and_identities_choose_the_variant(tmp_path, recorded):
    path = _submission(tmp_path, "alice")
    key = CourseSecret(TEST_SECRET)
    first = grade_submissions([path], "interpolation", tasks=["lerp"], secret=key)[0]
    grade_submissions([path], "interpolation", tasks=["lerp"], secret=key)
    grade_submissions([path], "interpolation", tasks=["lerp"], secret=key,
                      identities=["student-42"])
    a, again, other = _sent(recorded, "lerp")
    assert _same_inputs(sum(a, []), sum(again, []))
    assert not _same_inputs(sum(a, []), sum(other, []))
    assert first.identity == "alice" and first.hidden and first.notices == []
    assert first.sandbox_mode == "bwrap"
    expected = _inputs("interpolation", "lerp", "2D arrays", key, "student-42")
    n_visible = len(get_assignment("interpolation").task("lerp").visible_cases())
    assert _same_inputs(other[n_visible], expected)
    with pytest.raises(ValueError, match="one per submission"):
        grade_submissions([path], "interpolation", secret=key, identities=["a", "b"])


def test_no_secret_grades_visible_cases_only_and_says_so(tmp_path, recorded, monkeypatch):
    monkeypatch.delenv(secret.VALUE_VARIABLE)
    (result,) = grade_submissions([_submission(tmp_path, "alice")], "interpolation",
                                  tasks=["lerp"])
    assert not result.hidden and result.identity == ""
    assert result.notices == [grade.VISIBLE_ONLY_NOTICE]
    assert {c.visibility for t in result.tasks for c in t.cases} == {"visible"}


def test_hidden_cases_are_refused_in_the_weak_sandbox(tmp_path, recorded, monkeypatch):
    path = _submission(tmp_path, "alice")
    monkeypatch.setattr(sandbox, "available_mode", lambda mode="auto": "rlimits")
    monkeypatch.setattr(grade, "load", lambda p: pytest.fail("loaded a submission"))
    for mode in ("auto", "rlimits"):
        with pytest.raises(GradingRefused, match="hidden cases refused.*--allow-weak-sandbox"):
            grade_submissions([path], "interpolation", mode=mode)
    assert recorded == []
    monkeypatch.undo()  # the allowed run below loads the submission
    monkeypatch.setattr(sandbox, "run", _recorder(recorded))
    monkeypatch.setattr(sandbox, "available_mode", lambda mode="auto": "rlimits")
    (result,) = grade_submissions([path], "interpolation", tasks=["lerp"],
                                  allow_weak_sandbox=True)
    assert result.hidden and result.sandbox_mode == "rlimits"
    assert "weak 'rlimits' sandbox" in result.notices[0]
    assert [m for _, m, _ in recorded] == ["rlimits"]
    # the visible cases alone are fine anywhere
    (visible,) = grade_submissions([path], "interpolation", tasks=["lerp"], secret=None)
    assert not visible.hidden


def _recorder(calls):
    def fake_run(source, function, cases, *, task, mode="auto", **kwargs):
        calls.append((task, mode, cases))
        return types.SimpleNamespace(
            mode=mode, stdout="", stderr="", wall_time=0.0, message="", blocked_imports=[],
            outputs=[types.SimpleNamespace(status="not_implemented", time=0.0) for _ in cases])
    return fake_run


def test_grade_task_needs_the_secret_for_hidden_cases(recorded):
    from autograder.submission import from_source

    a = get_assignment("interpolation")
    sub = from_source("def lerp(f0, f1, t):\n    return f0\n", name="x")
    with pytest.raises(ValueError, match="needs the course secret"):
        grade.grade_task(a.task("lerp"), a, sub)
    result = grade.grade_task(a.task("lerp"), a, sub, hidden=False)
    assert {c.visibility for c in result.cases} == {"visible"}


def test_the_secret_is_in_no_output(tmp_path, recorded, capsys):
    path = _submission(tmp_path, "alice")
    out = tmp_path / "out"
    assert cli.grade_main([str(path), "--assignment", "interpolation", "--out", str(out),
                           "--task", "lerp", "--quiet"]) == 0
    captured = capsys.readouterr()
    files = [p.read_text() for p in out.rglob("*") if p.is_file()]
    for text in [captured.out, captured.err, *files]:
        assert TEST_SECRET not in text
    data = json.loads((out / "alice" / "results.json").read_text())
    assert data["extra_data"]["sandbox_mode"] == "bwrap"
    assert data["extra_data"]["hidden_cases"] == "graded"
    assert data["extra_data"]["identity"] == "alice"
    assert CourseSecret(TEST_SECRET).fingerprint in captured.err
