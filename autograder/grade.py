"""Grading: run a submission's functions in sandboxes and compare with the references.

The references are computed here, in the grader's process, once per task and
process (:func:`expected_values`); the sandbox only ever receives the inputs.
Each case is worth ``task.points / len(task.cases)``: full credit when its
comparator passes, nothing otherwise.
"""

from __future__ import annotations

import math
import sys
import threading
import time
import types
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from autograder import sandbox
from autograder.assignments import Assignment, Case, Task, get_assignment, get_task
from autograder.submission import Submission, load

def total_points(values) -> float:
    """A sum of points, rounded to 1e-9 so 7 cases of 6/7 points make exactly 6."""
    return round(math.fsum(values), 9)


__all__ = ["CaseResult", "TaskResult", "SubmissionResult", "expected_values", "grade_task",
           "grade_submission", "grade_submissions", "grade"]


@dataclass
class CaseResult:
    """The outcome of one case."""

    name: str
    visibility: str
    passed: bool
    status: str  # "passed", "failed", "error", "not_implemented", "timeout", "crashed", ...
    message: str
    points: float
    score: float
    error: float | None = None
    tolerance: float | None = None
    details: str = ""
    time: float = 0.0
    student: Any = None
    expected: Any = None


@dataclass
class TaskResult:
    """All cases of one task, and how the sandbox ran."""

    task: str
    assignment: str
    signature: str
    cases: list[CaseResult]
    mode: str = ""
    message: str = ""
    stdout: str = ""
    stderr: str = ""
    wall_time: float = 0.0
    hint: str = ""
    blocked_imports: list[str] = field(default_factory=list)

    @property
    def score(self) -> float:
        return total_points(c.score for c in self.cases)

    @property
    def max_score(self) -> float:
        return total_points(c.points for c in self.cases)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.cases)

    @property
    def not_implemented(self) -> bool:
        return bool(self.cases) and all(c.status == "not_implemented" for c in self.cases)

    def summary(self) -> str:
        n = sum(c.passed for c in self.cases)
        if self.not_implemented:
            return f"{self.task}: not implemented"
        return f"{self.task}: {n}/{len(self.cases)} cases passed"

    def __repr__(self) -> str:
        return f"<TaskResult {self.summary()}>"

    def _repr_html_(self) -> str:
        from autograder.report import task_html

        return task_html(self, figures=False)


@dataclass
class SubmissionResult:
    """Every task of one submission."""

    name: str
    assignment: str
    tasks: list[TaskResult]
    path: str = ""
    problems: list[str] = field(default_factory=list)
    execution_time: float = 0.0
    error: str = ""

    @property
    def score(self) -> float:
        return total_points(t.score for t in self.tasks)

    @property
    def max_score(self) -> float:
        return total_points(t.max_score for t in self.tasks)


# --------------------------------------------------------------------------- references

_expected: dict[tuple[str, int], tuple[list, Any]] = {}
_expected_lock = threading.Lock()


def expected_values(task: Task, case: Case) -> tuple[list, Any]:
    """``(arguments, expected)`` of one case; the reference runs once per process.

    A reference that raises is stored as the exception (a grader bug, reported
    on the case, never blamed on the student).
    """
    key = (task.name, task.cases.index(case))
    with _expected_lock:
        if key not in _expected:
            inputs = case.build()
            args = task.arguments(inputs)
            for a in args:  # shared by every run of this case: read-only
                for arr in (a if isinstance(a, list) else [a]):
                    if isinstance(arr, np.ndarray):
                        arr.setflags(write=False)
            try:
                value = task.reference(**case.build())
                if isinstance(value, np.ndarray):
                    value = np.array(value)
            except Exception as exc:  # noqa: BLE001
                value = exc
            _expected[key] = (args, value)
        return _expected[key]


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
               hidden: bool = True, mode: str = "auto",
               time_limit: float | None = None) -> TaskResult:
    """Run one task of ``submission`` in a sandbox and judge every case.

    ``hidden=False`` runs the visible cases only (what :func:`autograder.check`
    does); ``time_limit`` overrides the task's.
    """
    cases = list(task.cases) if hidden else task.visible_cases()
    per_case = task.points / len(task.cases)
    result = TaskResult(task=task.name, assignment=assignment.name, signature=task.signature,
                        cases=[], hint=task.hint)
    prepared = [expected_values(task, c) for c in cases]
    if task.name not in submission.functions:
        message = submission.missing_message(task.name)
        result.message = message
        result.cases = [CaseResult(name=c.name, visibility=c.visibility, passed=False,
                                   status="missing", message=message, points=per_case,
                                   score=0.0) for c in cases]
        return result
    limits = sandbox.Limits(time_limit=task.time_limit if time_limit is None else time_limit)
    run = sandbox.run(submission.source, task.name, [args for args, _ in prepared],
                      task=task.name, blocked=assignment.blocked_for(task), limits=limits,
                      mode=mode)
    result.mode = run.mode
    result.stdout, result.stderr = run.stdout, run.stderr
    result.wall_time = run.wall_time
    result.message = run.message
    result.blocked_imports = run.blocked_imports
    result.cases = [_judge(task, c, out, exp, per_case)
                    for c, out, (_, exp) in zip(cases, run.outputs, prepared)]
    if run.blocked_imports:
        note = (f"the code tried to import {', '.join(run.blocked_imports)}, which is not "
                f"available while {task.name!r} is graded (it holds the reference solution "
                f"or the grader's cases)")
        result.message = (result.message + "; " if result.message else "") + note
        for c in result.cases:
            if not c.passed:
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


def grade_submissions(paths: Iterable[str | Path], assignment: str | Assignment, *,
                      jobs: int = 1, mode: str = "auto", time_limit: float | None = None,
                      tasks: Sequence[str] | None = None, progress: bool = False
                      ) -> list[SubmissionResult]:
    """Grade several submissions; all their tasks share one pool of ``jobs`` sandboxes.

    Never raises because of what a submission contains: an unreadable file
    gives a result whose tasks all failed with the reason.
    """
    if isinstance(assignment, str):
        assignment = get_assignment(assignment)
    if not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a positive integer, got {jobs!r}")
    selected = list(assignment.tasks) if tasks is None else [assignment.task(t) for t in tasks]
    sandbox.available_mode(mode)
    for task in selected:  # references first, before any student code runs
        for c in task.cases:
            expected_values(task, c)
    paths = [Path(p) for p in paths]
    started = {}
    subs = []
    for p in paths:
        started[p] = time.perf_counter()
        subs.append(load(p))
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
            res = grade_task(task, assignment, subs[i], mode=mode, time_limit=time_limit)
        except Exception as exc:  # noqa: BLE001 - a grader bug costs one task, not the run
            per_case = task.points / len(task.cases)
            res = TaskResult(task=task.name, assignment=assignment.name,
                             signature=task.signature,
                             message=f"internal grader error: {type(exc).__name__}: {exc}",
                             cases=[CaseResult(name=c.name, visibility=c.visibility,
                                               passed=False, status="grader_error",
                                               message="internal grader error",
                                               points=per_case, score=0.0)
                                    for c in task.cases])
        return res, time.perf_counter() - t0

    try:
        outcomes = _pool_map(one, work, jobs, bar)
    finally:
        if bar is not None:
            bar.close()
    results = []
    for i, (p, sub) in enumerate(zip(paths, subs)):
        mine = [outcomes[k] for k, (j, _) in enumerate(work) if j == i]
        results.append(SubmissionResult(
            name=sub.name, assignment=assignment.name, tasks=[r for r, _ in mine], path=str(p),
            problems=list(sub.problems), execution_time=sum(t for _, t in mine)))
    return results


def grade_submission(path: str | Path, assignment: str | Assignment, **kwargs
                     ) -> SubmissionResult:
    """Grade one ``.py`` or ``.ipynb`` submission (see :func:`grade_submissions`)."""
    return grade_submissions([path], assignment, **kwargs)[0]


def grade(submission, assignment: str | None = None, *, task: str | None = None,
          hidden: bool = True, jobs: int = 1, mode: str = "auto",
          time_limit: float | None = None):
    """Grade from a script.

    ``grade("alice.ipynb", "interpolation")`` grades a file and returns a
    :class:`SubmissionResult`; ``grade(fn, task="trilinear")`` grades one
    function object (all cases unless ``hidden=False``) and returns a
    :class:`TaskResult`.
    """
    if callable(submission) and not isinstance(submission, (str, Path)):
        if task is None:
            raise ValueError("task must be given when grading a function object")
        from autograder.submission import from_function

        found, t = get_task(task)
        return grade_task(t, found, from_function(submission, task=t.name), hidden=hidden,
                          mode=mode, time_limit=time_limit)
    if assignment is None:
        raise ValueError("assignment must be given when grading a file")
    return grade_submission(submission, assignment, jobs=jobs, mode=mode,
                            time_limit=time_limit)


class _CallableModule(types.ModuleType):
    """Lets ``autograder.grade(...)`` call :func:`grade` although it names this module."""

    def __call__(self, *args, **kwargs):
        return grade(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
