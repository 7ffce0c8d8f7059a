"""Grading: run a submission's functions in sandboxes and compare with the references.

The references are computed here, in the grader's process (:func:`expected_values`);
the sandbox only ever receives the inputs. Each case is worth
``task.points / len(task.cases)``: full credit when its comparator passes,
nothing otherwise.

Hidden cases need the course secret (:mod:`autograder.secret`): their inputs
are drawn for each student from ``case_seed(secret, assignment, task, case,
identity)``, where the identity is the submission's name (its file stem)
unless given. Without a secret only the visible cases are graded, and the
results say so (:attr:`SubmissionResult.notices`). Hidden cases are refused
(:class:`GradingRefused`, before any student code runs) where the only
sandbox is the weak ``"rlimits"`` one, in which a submission can read the
grader's files and so the secret, unless ``allow_weak_sandbox=True``.
"""

from __future__ import annotations

import sys
import threading
import time
import types
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

from autograder import sandbox
from autograder import secret as course_secret
from autograder.assignments import Assignment, Case, Task, get_assignment, get_task
from autograder.results import CaseResult, SubmissionResult, TaskResult
from autograder.secret import FROM_ENVIRONMENT, CourseSecret
from autograder.submission import Submission, load
from volvis_ref._validate import read_only

__all__ = ["CaseResult", "TaskResult", "SubmissionResult", "GradingRefused", "expected_values",
           "check_sandbox", "grade_task", "grade_submission", "grade_submissions", "grade",
           "VISIBLE_ONLY_NOTICE"]

#: What the results say when the hidden cases were not graded.
VISIBLE_ONLY_NOTICE = (
    "VISIBLE CASES ONLY: no course secret was given, so the hidden cases were not graded and "
    "the score counts the visible cases' points only (pass --secret FILE or set "
    "VOLVIS_COURSE_SECRET_FILE to grade them)")


class GradingRefused(RuntimeError):
    """Grading as asked would be unsafe; raised before any student code runs."""


# --------------------------------------------------------------------------- references

_expected: dict[tuple[str, str], tuple[list, Any]] = {}
_expected_lock = threading.Lock()


def _copy(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.copy()
    return [_copy(v) for v in value] if isinstance(value, list) else value


def _compute(task: Task, case: Case, seed: int | None) -> tuple[list, Any]:
    inputs = case.build(seed)
    fresh = {k: _copy(v) for k, v in inputs.items()}  # the reference never sees what is sent
    args = task.arguments(inputs)
    for a in args:  # shared by every run of this case: read-only
        for arr in (a if isinstance(a, list) else [a]):
            if isinstance(arr, np.ndarray):
                read_only(arr, in_place=True)
    try:
        value = task.reference(**fresh)
        if isinstance(value, np.ndarray):
            value = np.array(value)
    except Exception as exc:  # noqa: BLE001
        value = exc
    return args, value


def expected_values(task: Task, case: Case, seed: int | None = None) -> tuple[list, Any]:
    """``(arguments, expected)`` of one case.

    A visible case's reference runs once per process; a hidden case needs
    the ``seed`` of its variant (:func:`autograder.secret.case_seed`) and is
    computed afresh each time (one variant per student: caching them all
    would hold a class's worth of inputs). A reference that raises is stored
    as the exception (a grader bug, reported on the case, never blamed on
    the student).
    """
    if case.hidden:
        if seed is None:
            raise ValueError(f"hidden case {case.name!r} of {task.name!r} needs the seed of a "
                             f"variant (from the course secret)")
        return _compute(task, case, seed)
    key = (task.name, case.name)
    with _expected_lock:
        if key not in _expected:
            _expected[key] = _compute(task, case, None)
        return _expected[key]


def check_sandbox(mode: str, *, hidden: bool, allow_weak_sandbox: bool = False) -> str:
    """The sandbox mode ``mode`` resolves to, refusing hidden cases in the weak one.

    Raises
    ------
    GradingRefused
        If hidden cases are to be graded, the mode is ``"rlimits"`` and
        ``allow_weak_sandbox`` is false: there a submission can read every
        file the grader can, the course secret included.
    RuntimeError
        If ``mode="bwrap"`` does not work here.
    """
    resolved = sandbox.available_mode(mode)
    if hidden and resolved == "rlimits" and not allow_weak_sandbox:
        why = ("was asked for" if mode == "rlimits"
               else "is the only one here (bubblewrap is not installed or cannot create "
                    "namespaces)")
        raise GradingRefused(
            f"hidden cases refused: the weak sandbox 'rlimits' {why}. It has no namespaces, "
            f"and where the kernel lacks Landlock a submission can read every file the grader "
            f"can, the course secret included, and rebuild every student's hidden cases. "
            f"Install bubblewrap (apt-get install bubblewrap) and use --mode auto, or accept "
            f"the risk with --allow-weak-sandbox (allow_weak_sandbox=True), or grade the "
            f"visible cases only (--visible-only)")
    return resolved


def _seeds(cases: Sequence[Case], assignment: Assignment, task: Task,
           key: CourseSecret | None, identity: str) -> list[int | None]:
    return [course_secret.case_seed(key, assignment.name, task.name, c.name, identity)
            if c.hidden else None for c in cases]


# --------------------------------------------------------------------------- judging


def _dtype_problem(student, expected) -> str:
    if isinstance(expected, np.ndarray) and isinstance(student, np.ndarray):
        if student.dtype != expected.dtype:
            return f"dtype {student.dtype}, expected {expected.dtype}"
    if isinstance(expected, tuple) and isinstance(student, tuple) and len(student) == len(expected):
        for k, (s, e) in enumerate(zip(student, expected)):
            problem = _dtype_problem(s, e)
            if problem:
                return f"item {k}: {problem}"
    return ""


def _first_line(text: str) -> str:
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    return lines[-1].strip() if lines else ""


def _judge(task: Task, case: Case, out: sandbox.CaseOutput, expected: Any,
           per_case: float) -> CaseResult:
    base = dict(name=case.name, visibility=case.visibility, points=per_case, time=out.time)
    if isinstance(expected, Exception):
        return CaseResult(passed=False, status="grader_error", score=0.0,
                          message=f"internal grader error: the reference failed "
                                  f"({type(expected).__name__}: {expected}); tell your "
                                  f"instructor", **base)
    if out.status == "not_implemented":
        return CaseResult(passed=False, status="not_implemented", score=0.0,
                          message="not implemented", **base)
    if out.status in ("error", "load", "exit", "missing"):
        status = {"load": "error", "missing": "missing"}.get(out.status, out.status)
        message = _first_line(out.error) or out.status
        if out.status == "load":
            message = f"the submission failed to load: {message}"
        return CaseResult(passed=False, status=status, score=0.0, message=message,
                          details=out.error, **base)
    if out.status == "modified":
        name = task.args[out.argument] if 0 <= out.argument < len(task.args) else "an argument"
        return CaseResult(passed=False, status="failed", score=0.0,
                          message=f"the function changed its input {name!r} in place; it must "
                                  f"leave its arguments as they were (work on a copy, e.g. "
                                  f"{name} = {name}.copy() or np.array({name}, dtype=float))",
                          **base)
    if out.status == "crashed":
        return CaseResult(passed=False, status="crashed", score=0.0, message=out.error, **base)
    if out.kind in ("none", "other") or out.value is None:
        what = out.type_name or "an object"
        return CaseResult(passed=False, status="failed", score=0.0,
                          message=f"returned {what}, expected a numpy array or number "
                                  f"(the grader only accepts plain numbers and arrays)", **base)
    problem = _dtype_problem(out.value, expected) if task.dtype else ""
    if problem:
        return CaseResult(passed=False, status="failed", score=0.0, message=problem,
                          student=out.value, expected=expected, **base)
    try:
        outcome = task.compare(out.value, expected, hidden=case.hidden)
    except Exception as exc:  # noqa: BLE001 - a comparator must never crash grading
        return CaseResult(passed=False, status="failed", score=0.0,
                          message=f"the result could not be compared ({type(exc).__name__}: "
                                  f"{exc})", student=out.value, expected=expected, **base)
    passed = bool(outcome.passed)
    return CaseResult(passed=passed, status="passed" if passed else "failed",
                      score=per_case if passed else 0.0, message=str(outcome.message),
                      error=outcome.error, tolerance=outcome.tolerance,
                      student=out.value, expected=expected, **base)


def grade_task(task: Task, assignment: Assignment, submission: Submission, *,
               hidden: bool = True, secret: CourseSecret | None = None,
               identity: str | None = None, mode: str = "auto",
               time_limit: float | None = None, allow_weak_sandbox: bool = False) -> TaskResult:
    """Run one task of ``submission`` in a sandbox and judge every case.

    Parameters
    ----------
    hidden : bool
        Grade the hidden cases too; they need ``secret``. ``hidden=False``
        runs the visible cases only (what :func:`autograder.check` does).
    secret : CourseSecret, optional
        The course secret the hidden inputs are drawn from
        (:func:`autograder.secret.resolve` turns a path or value into one).
    identity : str, optional
        Whose variant of the hidden cases; default ``submission.name``.
    mode : {"auto", "bwrap", "rlimits"}
        Sandbox mode; resolved once, so a run never falls back silently.
    time_limit : float, optional
        Overrides the task's.
    allow_weak_sandbox : bool
        Grade hidden cases even where the mode resolves to ``"rlimits"``
        (see :func:`check_sandbox`).

    Raises
    ------
    ValueError
        If ``hidden`` is true and no secret is given.
    GradingRefused
        See :func:`check_sandbox`.
    """
    key = course_secret.resolve(secret) if hidden else None
    if hidden and key is None:
        raise ValueError("hidden=True needs the course secret (secret=...): the hidden cases "
                         "are generated from it; pass hidden=False for the visible cases")
    resolved = check_sandbox(mode, hidden=hidden, allow_weak_sandbox=allow_weak_sandbox)
    identity = submission.name if identity is None else identity
    cases = list(task.cases) if hidden else task.visible_cases()
    per_case = task.points / len(task.cases)
    result = TaskResult(task=task.name, assignment=assignment.name, signature=task.signature,
                        cases=[], hint=task.hint)
    if task.name not in submission.functions:
        message = submission.missing_message(task.name)
        result.message = message
        result.cases = [CaseResult(name=c.name, visibility=c.visibility, passed=False,
                                   status="missing", message=message, points=per_case,
                                   score=0.0) for c in cases]
        return result
    prepared = [expected_values(task, c, seed)
                for c, seed in zip(cases, _seeds(cases, assignment, task, key, identity))]
    limits = sandbox.Limits(time_limit=task.time_limit if time_limit is None else time_limit)
    run = sandbox.run(submission.source, submission.entries.get(task.name, task.name),
                      [args for args, _ in prepared],
                      task=task.name, allowed=assignment.allowed, limits=limits,
                      mode=resolved)
    result.mode = run.mode
    result.stdout, result.stderr = run.stdout, run.stderr
    result.wall_time = run.wall_time
    result.message = run.message
    result.blocked_imports = run.blocked_imports
    result.cases = [_judge(task, c, out, exp, per_case)
                    for c, out, (_, exp) in zip(cases, run.outputs, prepared)]
    if run.blocked_imports:
        allowed = ", ".join(assignment.allowed)
        note = (f"the submission imports {', '.join(run.blocked_imports)}, which is not "
                f"available while {task.name!r} is graded (only the standard library and "
                f"{allowed} are)")
        result.message = (result.message + "; " if result.message else "") + note
        for c in result.cases:  # only where the missing module can be the cause
            if not c.passed and any(m in (c.message + c.details) for m in run.blocked_imports):
                c.message = f"{c.message} ({note})"
    return result


# --------------------------------------------------------------------------- submissions


def _pool_map(fn: Callable, items: Sequence, jobs: int, progress=None) -> list:
    if jobs <= 1 or len(items) <= 1:
        out = []
        for item in items:
            out.append(fn(item))
            if progress is not None:
                progress.update(1)
        return out
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(fn, item) for item in items]
        for _ in as_completed(futures):
            if progress is not None:
                progress.update(1)
        return [f.result() for f in futures]


def _identities(identities, subs: Sequence[Submission]) -> list[str]:
    if identities is None:
        return [sub.name for sub in subs]
    identities = list(identities)
    if len(identities) != len(subs):
        raise ValueError(f"identities: expected one per submission ({len(subs)}), "
                         f"got {len(identities)}")
    for ident in identities:
        if not isinstance(ident, str) or not ident.strip():
            raise ValueError(f"identities must be non-empty strings, got {ident!r}")
    return identities


def grade_submissions(paths: Iterable[str | Path], assignment: str | Assignment, *,
                      jobs: int = 1, mode: str = "auto", time_limit: float | None = None,
                      tasks: Sequence[str] | None = None, progress: bool = False,
                      secret=FROM_ENVIRONMENT, identities: Sequence[str] | None = None,
                      allow_weak_sandbox: bool = False) -> list[SubmissionResult]:
    """Grade several submissions; all their tasks share one pool of ``jobs`` sandboxes.

    Parameters
    ----------
    secret : CourseSecret, path, str, bytes or None
        The course secret of the hidden cases. By default it is looked up in
        the environment (:func:`autograder.secret.from_environment`); None,
        or nothing found, grades the visible cases only and says so in every
        result's :attr:`~SubmissionResult.notices`.
    identities : sequence of str, optional
        Whose variant of the hidden cases each submission gets, in the order
        of ``paths``; default: each submission's name (its file stem).
    allow_weak_sandbox : bool
        Grade hidden cases even where the sandbox is the weak ``"rlimits"``.

    Raises
    ------
    GradingRefused
        Before anything runs, if hidden cases would be graded in the weak
        sandbox without ``allow_weak_sandbox`` (see :func:`check_sandbox`).
    autograder.secret.SecretError
        If the secret in the environment is unusable (too short, readable by others).

    Never raises because of what a submission contains: an unreadable file
    gives a result whose tasks all failed with the reason.
    """
    if isinstance(assignment, str):
        assignment = get_assignment(assignment)
    if not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a positive integer, got {jobs!r}")
    selected = list(assignment.tasks) if tasks is None else [assignment.task(t) for t in tasks]
    key = course_secret.resolve(secret)
    hidden = key is not None
    resolved = check_sandbox(mode, hidden=hidden, allow_weak_sandbox=allow_weak_sandbox)
    notices = [] if hidden else [VISIBLE_ONLY_NOTICE]
    if hidden and resolved == "rlimits":
        notices.append("hidden cases graded in the weak 'rlimits' sandbox, as explicitly "
                       "allowed: a submission could read the grader's files")
    for task in selected:  # visible references first, before any student code runs
        for c in task.visible_cases():
            expected_values(task, c)
    paths = [Path(p) for p in paths]
    subs = [load(p) for p in paths]
    idents = _identities(identities, subs)
    work = [(i, task) for i in range(len(subs)) for task in selected]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(work), desc=f"grading {assignment.name}", unit="task",
                   leave=True)

    def one(item):
        i, task = item
        t0 = time.perf_counter()
        try:
            res = grade_task(task, assignment, subs[i], hidden=hidden, secret=key,
                             identity=idents[i], mode=resolved, time_limit=time_limit,
                             allow_weak_sandbox=allow_weak_sandbox)
        except Exception as exc:  # noqa: BLE001 - a grader bug costs one task, not the run
            per_case = task.points / len(task.cases)
            res = TaskResult(task=task.name, assignment=assignment.name,
                             signature=task.signature,
                             message=f"internal grader error: {type(exc).__name__}: {exc}",
                             cases=[CaseResult(name=c.name, visibility=c.visibility,
                                               passed=False, status="grader_error",
                                               message="internal grader error",
                                               points=per_case, score=0.0)
                                    for c in (task.cases if hidden else task.visible_cases())])
        return res, time.perf_counter() - t0

    try:
        with sandbox.session():  # one runtime for the whole run, removed after it
            outcomes = _pool_map(one, work, jobs, bar)
    finally:
        if bar is not None:
            bar.close()
    results = []
    for i, (p, sub) in enumerate(zip(paths, subs)):
        mine = [outcomes[k] for k, (j, _) in enumerate(work) if j == i]
        results.append(SubmissionResult(
            name=sub.name, assignment=assignment.name, tasks=[r for r, _ in mine], path=str(p),
            problems=list(sub.problems), execution_time=sum(t for _, t in mine),
            identity=idents[i] if hidden else "", sandbox_mode=resolved, hidden=hidden,
            notices=list(notices)))
    return results


def grade_submission(path: str | Path, assignment: str | Assignment, **kwargs
                     ) -> SubmissionResult:
    """Grade one ``.py`` or ``.ipynb`` submission (see :func:`grade_submissions`)."""
    return grade_submissions([path], assignment, **kwargs)[0]


def grade(submission, assignment: str | None = None, *, task: str | None = None,
          hidden: bool = True, jobs: int = 1, mode: str = "auto",
          time_limit: float | None = None, secret=FROM_ENVIRONMENT,
          identity: str | None = None, allow_weak_sandbox: bool = False):
    """Grade from a script.

    ``grade("alice.ipynb", "interpolation")`` grades a file and returns a
    :class:`SubmissionResult`; ``grade(fn, task="trilinear")`` grades one
    function object and returns a :class:`TaskResult`. Hidden cases are
    graded when ``hidden`` and a course secret is found (``secret``, by
    default from the environment), as ``identity``'s variant (default: the
    file stem or the function's name); otherwise the visible cases only.
    """
    if callable(submission) and not isinstance(submission, (str, Path)):
        if task is None:
            raise ValueError("task must be given when grading a function object")
        from autograder.submission import from_function

        found, t = get_task(task)
        key = course_secret.resolve(secret) if hidden else None
        result = grade_task(t, found, from_function(submission, task=t.name),
                            hidden=key is not None, secret=key, identity=identity, mode=mode,
                            time_limit=time_limit, allow_weak_sandbox=allow_weak_sandbox)
        if hidden and key is None:
            result.message = "; ".join(m for m in (result.message, VISIBLE_ONLY_NOTICE) if m)
        return result
    if assignment is None:
        raise ValueError("assignment must be given when grading a file")
    return grade_submission(submission, assignment, jobs=jobs, mode=mode,
                            time_limit=time_limit, secret=secret if hidden else None,
                            identities=None if identity is None else [identity],
                            allow_weak_sandbox=allow_weak_sandbox)


class _CallableModule(types.ModuleType):
    """Lets ``autograder.grade(...)`` call :func:`grade` although it names this module."""

    def __call__(self, *args, **kwargs):
        return grade(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
