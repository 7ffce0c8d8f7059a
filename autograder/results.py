"""What grading found: the results of cases, tasks and submissions, as plain data.

This module depends on nothing else in the grader, so every layer above it
(:mod:`autograder.grade` fills these, :mod:`autograder.report` and
:mod:`autograder.classroom` render and merge them, the command line and the
Gradescope bundle sit on top) imports it without a cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

__all__ = ["CaseResult", "TaskResult", "SubmissionResult", "total_points"]


def total_points(values) -> float:
    """A sum of points, rounded to 1e-9 so 7 cases of 6/7 points make exactly 6."""
    return round(math.fsum(values), 9)


class _Totals:
    """``score`` and ``max_score`` summed over the parts: a task's cases, a submission's tasks."""

    def _parts(self) -> list:
        raise NotImplementedError

    @property
    def score(self) -> float:
        return total_points(p.score for p in self._parts())

    @property
    def max_score(self) -> float:
        return total_points(p.max_score for p in self._parts())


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

    @property
    def max_score(self) -> float:
        """The case's share of its task's points."""
        return self.points


@dataclass
class TaskResult(_Totals):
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

    def _parts(self) -> list[CaseResult]:
        return self.cases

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


@dataclass
class SubmissionResult(_Totals):
    """Every task of one submission."""

    name: str
    assignment: str
    tasks: list[TaskResult]
    path: str = ""
    problems: list[str] = field(default_factory=list)
    execution_time: float = 0.0
    error: str = ""
    #: Whose hidden variant was graded (empty when no hidden case was).
    identity: str = ""
    #: The sandbox mode every task ran in ("bwrap" or "rlimits").
    sandbox_mode: str = ""
    #: Whether the hidden cases were graded (False without a course secret).
    hidden: bool = False
    #: Messages about the grading itself (visible cases only, weak sandbox), for the results.
    notices: list[str] = field(default_factory=list)

    def _parts(self) -> list[TaskResult]:
        return self.tasks
