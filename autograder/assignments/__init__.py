"""Assignments as data: tasks, their cases, references, comparators and points.

An assignment module (``volume_data.py``, ``grids.py``, ``interpolation.py``)
defines ``ASSIGNMENT = Assignment(name, title=..., tasks=[Task(...), ...])``.
A task says which function the student writes, how to call the reference
(in the grader's own process, never in the sandbox), which cases to run and
how to compare::

    Task("trilinear(volume, points)",
         reference=lambda volume, points: vr.interpolate.trilinear(volume, points),
         compare=compare.arrays(rtol=1e-10, atol=1e-12), points=2, cases=[
        case("cell centre", volume=CUBE, points=[[0.5, 0.5, 0.5]]),
        random_case("random points", seed=3, make=lambda rng: dict(
            volume=rng.random((5, 6, 7)), points=rng.uniform(0, 4, (40, 3)))),
        hidden_case("outside -> NaN", make=lambda rng: dict(
            volume=rng.random((3, 4, 5)), points=_outside(rng, (3, 4, 5), 20))),
    ], hint="eight corners of the cell around floor(p)")

The task's header line says what the student writes, what it is compared
with and how; the cases follow, the hint (shown beside a failing case) closes
it. ``compare.EXACT`` and ``compare.ROUNDING`` are the comparisons most tasks use.

Visible and hidden cases
------------------------
*Visible* cases (:func:`case`, :func:`random_case`) have fixed inputs or a
fixed seed: they are public, ship with the package and are what
:func:`autograder.check` runs in a notebook, reproducibly, without any
secret.

*Hidden* cases (:func:`hidden_case`) have neither: they are generators
``make(rng)`` whose code is public but whose inputs exist only at grade time.
The grader seeds ``rng`` with :func:`autograder.secret.case_seed`, an
HMAC-SHA256 keyed by the instructor's course secret of the assignment, task
and case names and the student's identity. Every student gets a variant of
their own, the same one at every regrade; without the secret nobody can
rebuild the inputs, so a table of answers built from the package is useless.
A generator draws everything from ``rng`` (shapes, values, levels, which side
a point is outside on) but keeps the structure the case is about: "values
exactly at the level" still puts values exactly at the level, a saddle case
still makes saddles, "outside -> NaN" still puts points outside.

Case inputs are keyword arguments named like the function's parameters (the
student's function is called positionally in the order of the signature).
Values may be ndarrays, numbers, tuples of numbers or lists of ndarrays; lists
of numbers are turned into float64 arrays. Task names are unique across all
assignments, so :func:`get_task` finds a task by its name alone.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "Case", "Task", "Assignment", "case", "random_case", "hidden_case", "tuple_of",
    "get_assignment", "get_task", "assignment_names", "task_names", "ASSIGNMENT_MODULES",
]

#: Assignment name -> module in this package.
ASSIGNMENT_MODULES = {
    "volume-data": "volume_data",
    "grids": "grids",
    "interpolation": "interpolation",
    "marching-squares": "marching_squares",
    "marching-cubes": "marching_cubes",
    "dual-contouring": "dual_contouring",
    "volume-rendering": "volume_rendering",
    "registration": "registration",
    "reconstruction": "reconstruction",
}

VISIBILITIES = ("visible", "hidden")
_SIGNATURE = re.compile(r"^\s*([A-Za-z_]\w*)\s*\(([^)]*)\)\s*$")


def _as_input(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value
    if isinstance(value, list):
        if value and all(isinstance(v, np.ndarray) for v in value):
            return [np.asarray(v) for v in value]
        return np.asarray(value, dtype=np.float64)
    if isinstance(value, tuple):
        return tuple(value)
    if isinstance(value, (bool, int, float, np.generic)):
        return value
    raise TypeError(f"case inputs must be arrays, numbers, tuples or lists, "
                    f"got {type(value).__name__}")


@dataclass(frozen=True)
class Case:
    """One set of inputs of a task.

    A visible case has fixed ``inputs`` or a ``make`` function of a
    ``numpy.random.Generator`` with a fixed ``seed``. A hidden case has a
    ``make`` function and no seed: its seed is given to :meth:`build` at
    grade time (see :func:`autograder.secret.case_seed`), so its inputs are
    never fixed anywhere.
    """

    name: str
    inputs: Mapping[str, Any] | None = None
    make: Callable[[np.random.Generator], Mapping[str, Any]] | None = None
    seed: int | None = None
    hidden: bool = False

    def __post_init__(self):
        if (self.inputs is None) == (self.make is None):
            raise ValueError(f"case {self.name!r}: give exactly one of inputs and make")
        if self.hidden and (self.make is None or self.seed is not None):
            raise ValueError(f"case {self.name!r}: a hidden case is a generator make(rng) "
                             f"without fixed inputs or seed (its seed comes from the course "
                             f"secret at grade time); use hidden_case(name, make)")
        if not self.hidden and self.make is not None and self.seed is None:
            raise ValueError(f"case {self.name!r}: a random case needs a seed")

    @property
    def visibility(self) -> str:
        return "hidden" if self.hidden else "visible"

    def build(self, seed: int | None = None) -> dict[str, Any]:
        """The inputs, as fresh objects.

        Parameters
        ----------
        seed : int, optional
            Required for a hidden case (the grader derives it from the course
            secret and the student); not accepted for a visible one, whose
            inputs are fixed.
        """
        if self.hidden and seed is None:
            raise ValueError(f"hidden case {self.name!r} needs a seed: hidden inputs are "
                             f"generated from the course secret at grade time")
        if not self.hidden and seed is not None:
            raise ValueError(f"visible case {self.name!r} has fixed inputs; it takes no seed")
        if self.make is None:
            raw = self.inputs
        else:
            raw = self.make(np.random.default_rng(self.seed if seed is None else seed))
        return {k: _as_input(v.copy() if isinstance(v, np.ndarray) else v)
                for k, v in raw.items()}


def case(name: str, *, hidden: bool = False, **inputs: Any) -> Case:
    """A visible case with fixed inputs, given as keyword arguments."""
    if hidden:
        raise ValueError(f"case {name!r}: hidden cases cannot have fixed inputs; use "
                         f"hidden_case(name, make)")
    return Case(name, inputs=dict(inputs))


def random_case(name: str, *, seed: int, make: Callable, hidden: bool = False) -> Case:
    """A visible case whose inputs ``make(rng)`` draws from ``np.random.default_rng(seed)``."""
    if hidden:
        raise ValueError(f"case {name!r}: hidden cases have no fixed seed; use "
                         f"hidden_case(name, make)")
    return Case(name, make=make, seed=seed)


def hidden_case(name: str, make: Callable[[np.random.Generator], Mapping[str, Any]]) -> Case:
    """A hidden case: inputs ``make(rng)`` with ``rng`` seeded per student at grade time."""
    return Case(name, make=make, hidden=True)


def tuple_of(*comparators: Callable) -> Callable:
    """A comparator for a function that returns a tuple: one comparator per item.

    The case passes when every item passes; the message is the first failing
    item's, prefixed with its position.
    """
    from autograder.compare import Outcome

    def compare_tuple(student, expected, *, hidden: bool):
        if not isinstance(student, tuple) or len(student) != len(comparators):
            got = (f"a tuple of {len(student)} items" if isinstance(student, tuple)
                   else f"a {type(student).__name__}")
            return Outcome(passed=False, score=0.0,
                           message=f"expected a tuple of {len(comparators)} arrays, got {got}",
                           error=None, tolerance=None)
        outcomes = [cmp(s, e, hidden=hidden)
                    for cmp, s, e in zip(comparators, student, expected)]
        for k, out in enumerate(outcomes):
            if not out.passed:
                return Outcome(passed=False, score=0.0, message=f"item {k}: {out.message}",
                               error=out.error, tolerance=out.tolerance)
        worst = max(outcomes, key=lambda o: -1.0 if o.error is None else o.error)
        return Outcome(passed=True, score=1.0, message=outcomes[0].message,
                       error=worst.error, tolerance=worst.tolerance)

    return compare_tuple


@dataclass(frozen=True)
class Task:
    """One function the student writes.

    Parameters
    ----------
    signature : str
        ``"name(arg, ...)"``: the function's name and positional parameters.
    reference : callable
        Called in the grader's process as ``reference(**inputs)``; returns the
        expected value (usually through ``volvis_ref``).
    cases : sequence of Case
        At least one visible case.
    compare : callable
        ``compare(student, expected, *, hidden) -> Outcome``
        (see :mod:`autograder.compare`), with explicit tolerances.
    points : float
        The task's share of the assignment's score, split evenly over its cases.
    dtype : bool
        Require the returned array (or each array of a returned tuple) to have
        the reference's dtype exactly.
    time_limit : float
        Wall-clock seconds for all cases together, numba compilation included.
    hint : str
        Shown beside a failing case.
    """

    signature: str
    reference: Callable[..., Any]
    cases: Sequence[Case]
    compare: Callable[..., Any]
    points: float = 1.0
    dtype: bool = True
    time_limit: float = 20.0
    hint: str = ""
    name: str = field(init=False)
    args: tuple[str, ...] = field(init=False)

    def __post_init__(self):
        m = _SIGNATURE.match(self.signature)
        if not m:
            raise ValueError(f"signature must look like 'name(arg, ...)', got {self.signature!r}")
        args = tuple(a.strip() for a in m.group(2).split(",") if a.strip())
        object.__setattr__(self, "name", m.group(1))
        object.__setattr__(self, "args", args)
        object.__setattr__(self, "cases", tuple(self.cases))
        if not any(not c.hidden for c in self.cases):
            raise ValueError(f"task {self.name!r} needs at least one visible case")
        names = [c.name for c in self.cases]
        if len(set(names)) != len(names):
            raise ValueError(f"task {self.name!r}: case names must be unique")
        if not self.points > 0:
            raise ValueError(f"task {self.name!r}: points must be positive")

    def visible_cases(self) -> list[Case]:
        return [c for c in self.cases if not c.hidden]

    def hidden_cases(self) -> list[Case]:
        return [c for c in self.cases if c.hidden]

    def arguments(self, inputs: Mapping[str, Any]) -> list[Any]:
        """The positional arguments of the student's call, from a case's inputs."""
        missing = [a for a in self.args if a not in inputs]
        extra = sorted(set(inputs) - set(self.args))
        if missing or extra:
            raise ValueError(f"task {self.name!r}: case inputs {sorted(inputs)} do not match "
                             f"the parameters {list(self.args)}")
        return [inputs[a] for a in self.args]


@dataclass(frozen=True)
class Assignment:
    """A named list of tasks (one lesson's exercises)."""

    name: str
    tasks: Sequence[Task]
    title: str = ""
    lesson: str = ""
    #: Packages a submission may import besides the standard library; nothing
    #: else (the reference library included) is on the sandbox's path.
    allowed: tuple[str, ...] = ("numpy", "numba")

    def __post_init__(self):
        object.__setattr__(self, "tasks", tuple(self.tasks))
        names = [t.name for t in self.tasks]
        if len(set(names)) != len(names):
            raise ValueError(f"assignment {self.name!r}: task names must be unique")

    def task(self, name: str) -> Task:
        for t in self.tasks:
            if t.name == name:
                return t
        raise KeyError(f"assignment {self.name!r} has no task {name!r}; "
                       f"its tasks are {', '.join(self.task_names())}")

    def task_names(self) -> list[str]:
        return [t.name for t in self.tasks]

    @property
    def max_score(self) -> float:
        return float(sum(t.points for t in self.tasks))


_loaded: dict[str, Assignment] = {}


def assignment_names() -> list[str]:
    """Names of every assignment, in course order."""
    return list(ASSIGNMENT_MODULES)


def get_assignment(name: str) -> Assignment:
    """The assignment called ``name`` (``"volume-data"``, ``"grids"``, ``"interpolation"``)."""
    if not isinstance(name, str) or name not in ASSIGNMENT_MODULES:
        raise ValueError(f"assignment must be one of {', '.join(ASSIGNMENT_MODULES)}, "
                         f"got {name!r}")
    if name not in _loaded:
        module = importlib.import_module(f"{__name__}.{ASSIGNMENT_MODULES[name]}")
        assignment = module.ASSIGNMENT
        if assignment.name != name:
            raise RuntimeError(f"module {module.__name__} defines assignment "
                               f"{assignment.name!r}, expected {name!r}")
        _loaded[name] = assignment
    return _loaded[name]


def task_names() -> dict[str, str]:
    """Task name -> assignment name, for every task."""
    out = {}
    for a in assignment_names():
        for t in get_assignment(a).tasks:
            if t.name in out:
                raise RuntimeError(f"task {t.name!r} is defined by both {out[t.name]!r} "
                                   f"and {a!r}")
            out[t.name] = a
    return out


def get_task(name: str) -> tuple[Assignment, Task]:
    """The assignment and task of the task called ``name`` (task names are unique)."""
    names = task_names()
    if name not in names:
        import difflib

        close = difflib.get_close_matches(str(name), names, n=3)
        hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
        raise ValueError(f"task must be the name of an exercise, got {name!r}{hint}")
    assignment = get_assignment(names[name])
    return assignment, assignment.task(name)
