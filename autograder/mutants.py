"""Mutation testing of the assignments' cases: do they catch small bugs?

``python -m autograder.mutants ASSIGNMENT [--task T] [--json] [--write]``
makes *mutants* of ``examples/<assignment>/correct.py``, each one small
change in a task's function or in a helper it calls:

* ``compare``   comparison flips (``<`` <-> ``<=``, ``>`` <-> ``>=``, ``==`` <-> ``!=``);
* ``off-by-one`` integer constants (slice bounds and index offsets included) +- 1;
* ``slice``     a non-constant slice bound +- 1;
* ``swap-args`` two neighbouring positional arguments of a call swapped;
* ``axes``      transpositions: ``axis=0`` <-> ``axis=1``, an index tuple reversed,
  a tuple (or a tuple-unpacking target such as ``ni, nj = f.shape``) reversed;
* ``sign``      ``+`` <-> ``-``, ``*`` <-> ``/``, a unary minus dropped;
* ``branch``    an ``if`` body replaced by ``pass``, an ``else``/``elif`` removed, an
  ``x if c else y`` or ``np.where(c, x, y)`` reduced to one side, a ``continue`` dropped;
* ``float64``   a float64 conversion made a no-op (``dtype=np.float64`` removed,
  ``.astype(float)`` and ``np.float64(x)``/``float(x)`` dropped);
* ``input-write`` writes into an input: a value of an array argument changed before a
  ``return``, or a defensive copy ``np.array(arg)`` replaced by ``np.asarray(arg)``.

Each mutant is graded by the real grader (:func:`autograder.grade.grade_task`,
visible and hidden cases, hidden ones drawn with a fixed test secret for the
identity ``"mutant"``). A mutant that loses points is *killed*. One that gets
full marks is run, in a forked process of its own, on :data:`EQUIVALENCE_DRAWS`
inputs drawn from the task's own generators (every visible case, and the
hidden cases' generators with seeds 0, 1, ...) and compared with the
reference by the task's comparator: if it agrees everywhere and leaves its
inputs unchanged it is *equivalent* (set aside), else it *survived* and the
cases should be strengthened. A mutant that crashes or times out there
survived too.

Input-writing mutants that survive are listed apart, and not counted, while
the sandbox does not yet detect writes into inputs (``"modified its input"``
in :mod:`autograder._child`); once it does they are graded like the rest.

The score of a task is ``killed / (killed + survived)``. ``--write`` puts the
tables into ``docs/mutation-scores.md``, one section per assignment (the other
assignments' sections are kept).
"""

from __future__ import annotations

import argparse
import ast
import copy
import json
import os
import re
import sys
import time
import warnings
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
DOC = ROOT / "docs" / "mutation-scores.md"

#: The course secret the mutants' hidden cases are drawn with (a test value, not a real one).
TEST_SECRET = "volvis-test-course-secret-0123456789abcdef"
IDENTITY = "mutant"
#: At most this many mutants per task (chosen deterministically, every operator in turn).
MAX_MUTANTS = 60
#: Inputs drawn from the task's own generators to decide equivalence.
EQUIVALENCE_DRAWS = 200
#: Seconds for one mutant's equivalence check.
EQUIVALENCE_TIMEOUT = 60.0
#: Wall-clock seconds for grading one mutant (all its cases; numba compilation included).
GRADE_TIME_LIMIT = 20.0
JOBS = 2
OPERATORS = ("compare", "off-by-one", "slice", "swap-args", "axes", "sign", "branch",
             "float64", "input-write")
INPUT_WRITE = "input-write"


# --------------------------------------------------------------------------- mutants


@dataclass
class Mutant:
    task: str
    index: int
    operator: str
    function: str
    line: int
    before: str
    after: str
    source: str = field(repr=False, default="")
    status: str = ""        # killed / survived / equivalent / input-write (with no detection)
    score: float = 0.0
    max_score: float = 0.0
    reason: str = ""

    @property
    def diff(self) -> str:
        return f"{self.function}:{self.line}: `{self.before}` -> `{self.after}`"

    @property
    def label(self) -> str:
        return f"{self.operator} {self.diff}"


_CMP_FLIPS = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt,
              ast.Eq: ast.NotEq, ast.NotEq: ast.Eq}
_BIN_FLIPS = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult}
_FLOAT_NAMES = {"float", "np.float64", "numpy.float64", "np.double"}


def _text(node: ast.AST) -> str:
    try:
        return ast.unparse(node)
    except Exception:  # noqa: BLE001
        return "?"


def _is_float64(node: ast.AST) -> bool:
    return _text(node) in _FLOAT_NAMES


def _is_int(node: ast.AST) -> bool:
    return (isinstance(node, ast.Constant) and isinstance(node.value, int)
            and not isinstance(node.value, bool))


def _const(value):
    return ast.UnaryOp(ast.USub(), ast.Constant(-value)) if value < 0 else ast.Constant(value)


class _Sites:
    """Every (node, operator, variant) of the chosen functions, in a fixed order."""

    def __init__(self, functions: list[ast.FunctionDef], params: dict[str, set[str]]):
        self.functions = functions
        self.params = params

    def __iter__(self) -> Iterator[tuple[ast.FunctionDef, ast.AST, str, Any]]:
        for fn in self.functions:
            for node in ast.walk(fn):
                for op, variant in self._variants(fn, node):
                    yield fn, node, op, variant

    def _variants(self, fn, node):
        if isinstance(node, ast.Compare):
            for k, o in enumerate(node.ops):
                if type(o) in _CMP_FLIPS:
                    yield "compare", k
        if isinstance(node, ast.Constant) and _is_int(node):
            yield "off-by-one", +1
            yield "off-by-one", -1
        if isinstance(node, ast.Slice):
            for part in ("lower", "upper"):
                bound = getattr(node, part)
                if bound is not None and not _is_int(bound) and not (
                        isinstance(bound, ast.UnaryOp) and _is_int(bound.operand)):
                    yield "slice", (part, +1)
                    yield "slice", (part, -1)
        if isinstance(node, ast.Call):
            args = node.args
            for k in range(len(args) - 1):
                if not isinstance(args[k], ast.Starred) \
                        and not isinstance(args[k + 1], ast.Starred) \
                        and _text(args[k]) != _text(args[k + 1]):
                    yield "swap-args", k
            name = _text(node.func)
            for k, kw in enumerate(node.keywords):
                if kw.arg == "axis" and _is_int(kw.value) and kw.value.value in (0, 1):
                    yield "axes", ("axis", k)
                if kw.arg == "dtype" and _is_float64(kw.value):
                    yield "float64", ("drop-dtype", k)
            if name.endswith(".astype") and node.args and _is_float64(node.args[0]):
                yield "float64", "drop-astype"
            if name in ("np.float64", "float") and len(node.args) == 1 and not node.keywords:
                yield "float64", "drop-cast"
            if name in ("np.asarray", "np.ascontiguousarray") and node.args \
                    and len(node.args) >= 2 and _is_float64(node.args[1]):
                yield "float64", "drop-positional-dtype"
            if name == "np.where" and len(args) == 3:
                yield "branch", "where-true"
                yield "branch", "where-false"
            if name == "np.array" and node.args and isinstance(node.args[0], ast.Name) \
                    and node.args[0].id in self.params.get(fn.name, ()):
                yield INPUT_WRITE, "no-copy"
        if isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Tuple) \
                and len(node.slice.elts) >= 2 and isinstance(node.ctx, ast.Load):
            if _text(node.slice.elts[0]) != _text(node.slice.elts[-1]):
                yield "axes", "index"
        if isinstance(node, ast.Tuple) and 2 <= len(node.elts) <= 4 \
                and not any(isinstance(e, ast.Starred) for e in node.elts) \
                and _text(node.elts[0]) != _text(node.elts[-1]):
            yield "axes", "tuple"
        if isinstance(node, ast.BinOp) and type(node.op) in _BIN_FLIPS:
            yield "sign", "binop"
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub) \
                and not _is_int(node.operand):
            yield "sign", "unary"
        if isinstance(node, ast.If):
            yield "branch", "body"
            if node.orelse:
                yield "branch", "orelse"
        if isinstance(node, ast.IfExp):
            yield "branch", "ifexp-body"
            yield "branch", "ifexp-orelse"
        if isinstance(node, ast.Continue):
            yield "branch", "continue"
        if isinstance(node, ast.Return) and node.value is not None:
            for p in sorted(self.params.get(fn.name, ())):
                yield INPUT_WRITE, ("write", p)


def _statement_of(node: ast.AST, parents: dict) -> ast.AST:
    """The innermost statement holding ``node`` (``node`` itself if it is one)."""
    while not isinstance(node, ast.stmt) and node in parents:
        node = parents[node]
    return node


def _contains(outer: ast.AST, inner: ast.AST) -> bool:
    return any(n is inner for n in ast.walk(outer))


def _apply(node: ast.AST, op: str, variant, parents: dict) -> bool:
    """Change ``node`` in place (or in its parent); False if it cannot be done."""
    if op == "compare":
        node.ops[variant] = _CMP_FLIPS[type(node.ops[variant])]()
        return True
    if op == "off-by-one":
        new = node.value + variant
        parent = parents.get(node)
        if isinstance(parent, ast.UnaryOp) and isinstance(parent.op, ast.USub):
            node.value = new  # -1 -> -2 / -0
            return True
        return _replace(node, _const(new), parents)
    if op == "slice":
        part, delta = variant
        bound = getattr(node, part)
        setattr(node, part, ast.BinOp(bound, ast.Add() if delta > 0 else ast.Sub(),
                                      ast.Constant(1)))
        return True
    if op == "swap-args":
        a = node.args
        a[variant], a[variant + 1] = a[variant + 1], a[variant]
        return True
    if op == "axes":
        if variant == "index":
            node.slice.elts.reverse()
        elif variant == "tuple":
            node.elts.reverse()
        else:
            kw = node.keywords[variant[1]]
            kw.value = ast.Constant(1 - kw.value.value)
        return True
    if op == "sign":
        if variant == "binop":
            node.op = _BIN_FLIPS[type(node.op)]()
            return True
        return _replace(node, node.operand, parents)
    if op == "branch":
        if variant == "body":
            node.body = [ast.Pass()]
        elif variant == "orelse":
            node.orelse = []
        elif variant == "ifexp-body":
            return _replace(node, node.body, parents)
        elif variant == "ifexp-orelse":
            return _replace(node, node.orelse, parents)
        elif variant == "where-true":
            return _replace(node, node.args[1], parents)
        elif variant == "where-false":
            return _replace(node, node.args[2], parents)
        elif variant == "continue":
            return _replace(node, ast.Pass(), parents)
        return True
    if op == "float64":
        if isinstance(variant, tuple):
            del node.keywords[variant[1]]
            return True
        if variant == "drop-astype":
            return _replace(node, node.func.value, parents)
        if variant == "drop-cast":
            return _replace(node, node.args[0], parents)
        if variant == "drop-positional-dtype":
            del node.args[1]
            return True
    if op == INPUT_WRITE:
        if variant == "no-copy":
            node.func = ast.parse("np.asarray", mode="eval").body
            return True
        _, p = variant
        write = ast.parse(
            f"if isinstance({p}, np.ndarray) and {p}.size and {p}.flags.writeable:\n"
            f"    {p}.flat[-1] = 0 if {p}.flat[-1] else 1\n").body[0]
        parent = parents.get(node)
        for _, value in ast.iter_fields(parent):
            if isinstance(value, list) and any(v is node for v in value):
                k = next(i for i, v in enumerate(value) if v is node)
                value.insert(k, write)
                return True
        return False
    raise ValueError(op)


def _replace(node: ast.AST, new: ast.AST, parents: dict) -> bool:
    parent = parents.get(node)
    if parent is None:
        return False
    for fieldname, value in ast.iter_fields(parent):
        if value is node:
            setattr(parent, fieldname, new)
            return True
        if isinstance(value, list):
            for k, v in enumerate(value):
                if v is node:
                    value[k] = new
                    return True
    return False


def _parents(tree: ast.AST) -> dict:
    out = {}
    for node in ast.walk(tree):
        for child in ast.iter_child_nodes(node):
            out[child] = node
    return out


def _called_functions(tree: ast.Module, name: str) -> list[str]:
    """``name`` and the module-level functions it calls, transitively, in file order."""
    defs = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    todo, seen = [name], set()
    while todo:
        f = todo.pop()
        if f in seen or f not in defs:
            continue
        seen.add(f)
        for node in ast.walk(defs[f]):
            if isinstance(node, ast.Name) and node.id in defs:
                todo.append(node.id)
    return [n for n in defs if n in seen]


def make_mutants(source: str, task_name: str, limit: int = MAX_MUTANTS) -> list[Mutant]:
    """The mutants of ``task_name`` in ``source`` (at most ``limit``, deterministic)."""
    tree = ast.parse(source)
    original = ast.unparse(tree)
    names = _called_functions(tree, task_name)
    if task_name not in names:
        return []
    defs = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name in names]
    params = {d.name: {a.arg for a in d.args.args} for d in defs}
    sites = list(_Sites(defs, params))
    # flat positions of the nodes, so a site can be found again in a copy of the tree
    order = {id(n): k for k, n in enumerate(ast.walk(tree))}
    by_op: dict[str, list] = {op: [] for op in OPERATORS}
    for fn, node, op, variant in sites:
        by_op[op].append((fn, node, variant))
    seen = {original}
    made: list[Mutant] = []
    # every operator in turn, so a limited selection still has them all
    queues = {op: list(v) for op, v in by_op.items()}
    while any(queues.values()) and len(made) < limit:
        for op in OPERATORS:
            if not queues[op] or len(made) >= limit:
                continue
            fn, node, variant = queues[op].pop(0)
            mutant = _one(tree, order, fn, node, op, variant, task_name)
            if mutant is None or mutant.source in seen:
                continue
            seen.add(mutant.source)
            mutant.index = len(made)
            made.append(mutant)
    return made


def _one(tree, order, fn, node, op, variant, task_name) -> Mutant | None:
    copy_ = copy.deepcopy(tree)
    nodes = list(ast.walk(copy_))
    target = nodes[order[id(node)]]
    target_fn = nodes[order[id(fn)]]
    parents = _parents(copy_)
    stmt = _statement_of(target, parents)
    before_full = _text(stmt)
    stmt_parent = parents.get(stmt)
    try:
        if not _apply(target, op, variant, parents):
            return None
        ast.fix_missing_locations(copy_)
        source = ast.unparse(copy_)
        compile(source, "<mutant>", "exec")
    except Exception:  # noqa: BLE001 - an impossible mutation is skipped
        return None
    if op == INPUT_WRITE and isinstance(variant, tuple):
        after = f"{variant[1]}.flat[-1] = ... before `{_text(target).splitlines()[0]}`"
        before = _text(target).splitlines()[0]
    else:
        # the statement after the change (it may have been replaced in its parent)
        new_stmt = stmt
        if stmt_parent is not None and not _contains(stmt_parent, stmt):
            new_stmt = stmt_parent
        after_full = _text(new_stmt)
        before, after = _changed_line(before_full, after_full)
    return Mutant(task=task_name, index=0, operator=op, function=target_fn.name,
                  line=getattr(stmt, "lineno", 0), before=before, after=after, source=source)


def _changed_line(before: str, after: str) -> tuple[str, str]:
    b, a = before.splitlines(), after.splitlines()
    for x, y in zip(b, a):
        if x != y:
            return x.strip(), y.strip()
    if len(b) != len(a):
        return (b[len(a)].strip() if len(b) > len(a) else b[-1].strip(),
                "(removed)" if len(b) > len(a) else a[len(b)].strip())
    return b[0].strip(), a[0].strip()


# --------------------------------------------------------------------------- grading


def _secret():
    from autograder.secret import CourseSecret

    return CourseSecret(TEST_SECRET, source="the mutation tests")


def detection_available() -> bool:
    """Whether the sandbox child reports writes into inputs (``"modified its input"``)."""
    try:
        text = (Path(__file__).parent / "_child.py").read_text()
    except OSError:
        return False
    return re.search(r"modified (its|an?) input|changed its (argument|input)", text) is not None


def _grade(mutant: Mutant, assignment, task) -> None:
    from autograder.grade import grade_task
    from autograder.submission import from_source

    sub = from_source(mutant.source, name=IDENTITY)
    try:
        res = grade_task(task, assignment, sub, hidden=True, secret=_secret(), identity=IDENTITY,
                         mode="auto", time_limit=min(task.time_limit, GRADE_TIME_LIMIT),
                         allow_weak_sandbox=True)
    except Exception as exc:  # noqa: BLE001
        mutant.score, mutant.max_score = 0.0, task.points
        mutant.reason = f"grading raised {type(exc).__name__}: {exc}"
        return
    mutant.score, mutant.max_score = res.score, res.max_score
    failed = [c for c in res.cases if not c.passed]
    if failed:
        mutant.reason = f"{len(failed)}/{len(res.cases)} cases failed, e.g. {failed[0].name!r}: " \
                        f"{failed[0].message[:120]}"


def _draws(task, n: int) -> list[dict]:
    """Inputs from the task's own cases: every visible one, then hidden generators."""
    out = [c.build() for c in task.visible_cases()]
    hidden = task.hidden_cases()
    randoms = [c for c in task.visible_cases() if c.make is not None]
    gens = [(c, True) for c in hidden] + [(c, False) for c in randoms]
    seed = 0
    while len(out) < n and gens:
        for c, is_hidden in gens:
            if len(out) >= n:
                break
            if is_hidden:
                out.append(c.build(seed))
            else:  # a random case's generator, with other seeds
                out.append({k: v for k, v in _rebuild(c, seed + 1000).items()})
        seed += 1
    return out


def _rebuild(c, seed):
    from autograder.assignments import _as_input

    raw = c.make(np.random.default_rng(seed))
    return {k: _as_input(v.copy() if isinstance(v, np.ndarray) else v) for k, v in raw.items()}


def _copy(v):
    if isinstance(v, np.ndarray):
        return v.copy()
    if isinstance(v, list):
        return [_copy(x) for x in v]
    return v


def _same_input(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return (isinstance(b, np.ndarray) and a.shape == b.shape and a.dtype == b.dtype
                and np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"))
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_same_input, a, b))
    return True


class _Reference:
    """The task's reference on its draws, computed once per task."""

    def __init__(self, task, n, assignment: str = ""):
        self.task = task
        self.assignment = assignment
        self.inputs = _draws(task, n)
        self.expected = []
        for inp in self.inputs:
            try:
                value = task.reference(**{k: _copy(v) for k, v in inp.items()})
                if isinstance(value, np.ndarray):
                    value = np.array(value)
            except Exception as exc:  # noqa: BLE001
                value = exc
            self.expected.append(value)


def _strip_cache(source: str) -> str:
    return re.sub(r"cache\s*=\s*True", "cache=False", source)


def _check(source: str, assignment_name: str, task_name: str, inputs: list,
           expected: list) -> tuple[str, str]:
    """Run the mutant on the draws (in a process of its own: see :func:`_equivalence`)."""
    from autograder.assignments import get_assignment
    from autograder.grade import _dtype_problem

    warnings.simplefilter("ignore")
    np.seterr(all="ignore")
    task = get_assignment(assignment_name).task(task_name)
    namespace: dict = {"__name__": "volvis_mutant"}
    exec(compile(_strip_cache(source), "<mutant>", "exec"), namespace)  # trusted example code
    fn = namespace[task.name]
    for k, (inp, exp) in enumerate(zip(inputs, expected)):
        if isinstance(exp, str) and exp == _FAILED:
            continue
        args = [_copy(inp[a]) for a in task.args]
        kept = [_copy(a) for a in args]
        try:
            got = fn(*args)
        except Exception as exc:  # noqa: BLE001
            return "differs", f"draw {k}: raised {type(exc).__name__}: {exc}"[:200]
        if not all(map(_same_input, kept, args)):
            return "modifies", f"draw {k}: modified its input"
        problem = _dtype_problem(got, exp) if task.dtype else ""
        outcome = None if problem else task.compare(got, exp, hidden=False)
        if problem or not outcome.passed:
            return "differs", f"draw {k}: {problem or outcome.message}"[:200]
    return "agrees", ""


def _child_main() -> None:
    """Entry point of the equivalence process: a pickled job on stdin, JSON on stdout."""
    import pickle

    job = pickle.load(sys.stdin.buffer)  # written by _equivalence, this module's own data
    try:
        verdict = _check(*job)
    except BaseException as exc:  # noqa: BLE001
        verdict = ("differs", f"{type(exc).__name__}: {exc}"[:200])
    sys.stdout.write("\n" + json.dumps(list(verdict)) + "\n")
    sys.stdout.flush()


#: Marks a draw whose reference raised (skipped).
_FAILED = "__reference failed__"


def _equivalence(mutant: Mutant, ref: _Reference, timeout: float) -> tuple[str, str]:
    """:func:`_check` in a fresh interpreter: a mutant may loop forever or crash, and a
    fork of this process would inherit its threads and OpenMP runtime (unsafe)."""
    import pickle
    import subprocess

    expected = [_FAILED if isinstance(e, Exception) else e for e in ref.expected]
    job = pickle.dumps((mutant.source, ref.assignment, ref.task.name, ref.inputs, expected))
    env = dict(os.environ, OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1",
               PYTHONPATH=os.pathsep.join([str(ROOT)] + [p for p in
                                          [os.environ.get("PYTHONPATH")] if p]))
    proc = subprocess.Popen([sys.executable, "-c",
                             "from autograder.mutants import _child_main; _child_main()"],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, cwd=str(ROOT), env=env)
    try:
        out, _ = proc.communicate(job, timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        return "differs", f"timed out on the random inputs (> {timeout:g} s)"
    lines = [ln for ln in out.decode("utf-8", "replace").splitlines() if ln.startswith("[")]
    if not lines:
        return "differs", f"crashed on the random inputs (exit status {proc.returncode})"
    verdict, why = json.loads(lines[-1])
    return verdict, why


# --------------------------------------------------------------------------- running


@dataclass
class TaskScore:
    assignment: str
    task: str
    made: int
    equivalent: int
    killed: int
    survived: int
    input_writes: int          # surviving input-writers set aside (no detection yet)
    seconds: float
    mutants: list = field(default_factory=list)

    @property
    def score(self) -> float | None:
        n = self.killed + self.survived
        return None if n == 0 else self.killed / n

    def survivors(self) -> list[Mutant]:
        return [m for m in self.mutants if m.status == "survived"]


def run_task(assignment_name: str, task_name: str, *, limit: int = MAX_MUTANTS,
             draws: int = EQUIVALENCE_DRAWS, jobs: int = JOBS, detection: bool | None = None,
             progress=None) -> TaskScore:
    from autograder import sandbox
    from autograder.assignments import get_assignment

    assignment = get_assignment(assignment_name)
    task = assignment.task(task_name)
    source = (EXAMPLES / assignment_name / "correct.py").read_text()
    mutants = make_mutants(source, task_name, limit)
    detection = detection_available() if detection is None else detection
    t0 = time.perf_counter()
    ref = None
    with sandbox.session():
        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            list(pool.map(lambda m: _grade(m, assignment, task), mutants))
        full = [m for m in mutants if m.score >= m.max_score - 1e-9]
        for m in mutants:
            if m not in full:
                m.status = "killed"
        if full:
            ref = _Reference(task, draws, assignment_name)
            with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
                verdicts = list(pool.map(lambda m: _equivalence(m, ref, EQUIVALENCE_TIMEOUT),
                                         full))
            for m, (verdict, why) in zip(full, verdicts):
                m.reason = why
                if verdict == "agrees":
                    m.status = "equivalent"
                elif verdict == "modifies" and not detection:
                    m.status = "input-write"
                else:
                    m.status = "survived"
    if progress:
        progress(task_name)
    count = lambda s: sum(m.status == s for m in mutants)  # noqa: E731
    return TaskScore(assignment=assignment_name, task=task_name, made=len(mutants),
                     equivalent=count("equivalent"), killed=count("killed"),
                     survived=count("survived"), input_writes=count("input-write"),
                     seconds=time.perf_counter() - t0, mutants=mutants)


def run(assignment_name: str, tasks=None, **kwargs) -> list[TaskScore]:
    from autograder.assignments import get_assignment

    assignment = get_assignment(assignment_name)
    names = assignment.task_names() if not tasks else list(tasks)
    return [run_task(assignment_name, t, **kwargs) for t in names]


# --------------------------------------------------------------------------- output


def _pct(score: float | None) -> str:
    return "n/a" if score is None else f"{100.0 * score:.1f} %"


def table(assignment_name: str, scores: list[TaskScore], *, detection: bool) -> str:
    lines = [f"<!-- assignment: {assignment_name} -->", f"## {assignment_name}", "",
             "| task | mutants | equivalent | killed | survived | input-writing, set aside | "
             "score |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for s in scores:
        lines.append(f"| {s.task} | {s.made} | {s.equivalent} | {s.killed} | {s.survived} | "
                     f"{s.input_writes} | {_pct(s.score)} |")
    survivors = [(s.task, m) for s in scores for m in s.survivors()]
    lines.append("")
    if survivors:
        lines.append("Survivors (full marks, but they differ from the reference on the "
                     "task's own random inputs):")
        lines.append("")
        for t, m in survivors:
            lines.append(f"- `{t}` {m.operator}: {m.diff} ({m.reason})")
    else:
        lines.append("No survivors.")
    writes = [(s.task, m) for s in scores for m in s.mutants if m.status == "input-write"]
    if writes:
        lines.append("")
        lines.append("Input-writing mutants with full marks, not counted"
                     + ("" if detection else " (the sandbox does not detect writes into "
                        "inputs yet)") + ":")
        lines.append("")
        for t, m in writes:
            lines.append(f"- `{t}`: {m.diff}")
    lines.append(f"<!-- end: {assignment_name} -->")
    return "\n".join(lines)


_HEADER = """# Mutation scores

Generated by `python -m autograder.mutants ASSIGNMENT --write` (see
`autograder/mutants.py`): mutants of `examples/<assignment>/correct.py` (comparison
flips, off-by-one, swapped arguments and axes, sign flips, dropped branches, dropped
float64 conversions, writes into inputs; at most {limit} per task), each graded on the
visible and hidden cases (test secret, identity `mutant`). A mutant with full marks that
agrees with the reference on {draws} inputs drawn from the task's own case generators
(and leaves its inputs alone) is *equivalent* and set aside. Score = killed / (killed +
survived); every task must reach 95 % (`tests/autograder/test_mutants.py`).
Input-writing mutants are graded like the others where the sandbox detects writes into
inputs; where it does not, those with full marks are set aside and listed.
"""


def write_doc(assignment_name: str, scores: list[TaskScore], *, detection: bool,
              path: Path = DOC) -> None:
    """Put ``scores`` into ``path``: the assignment's section is replaced (when only
    some of its tasks were run, only their rows), the other assignments' are kept."""
    from autograder.assignments import assignment_names, get_assignment

    sections = {}
    if path.exists():
        text = path.read_text()
        for m in re.finditer(r"<!-- assignment: (\S+) -->.*?<!-- end: \1 -->", text, re.S):
            sections[m.group(1)] = m.group(0)
    new = table(assignment_name, scores, detection=detection)
    try:
        all_tasks = get_assignment(assignment_name).task_names()
    except ValueError:
        all_tasks = [s.task for s in scores]
    if assignment_name in sections and {s.task for s in scores} != set(all_tasks):
        new = _merge(assignment_name, sections[assignment_name], new, all_tasks)
    sections[assignment_name] = new
    order = [a for a in assignment_names() if a in sections]
    order += [a for a in sections if a not in order]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(_HEADER.format(limit=MAX_MUTANTS, draws=EQUIVALENCE_DRAWS) + "\n"
                    + "\n\n".join(sections[a] for a in order) + "\n")


_ROW = re.compile(r"^\| (\w+) \| (\d+) \| (\d+) \| (\d+) \| (\d+) \| (\d+) \| ([\d.]+ %|n/a) \|$",
                  re.M)
_BULLET = re.compile(r"^- `(\w+)`(:?)", re.M)


def _parts(section: str):
    rows = {m.group(1): m.group(0) for m in _ROW.finditer(section)}
    survivors, writes = {}, {}
    for line in section.splitlines():
        m = _BULLET.match(line)
        if m:
            (writes if m.group(2) else survivors).setdefault(m.group(1), []).append(line)
    return rows, survivors, writes


def _merge(assignment_name: str, old: str, fresh: str, all_tasks: list[str]) -> str:
    """The section ``old`` with the rows and lists of the tasks in ``fresh`` replaced."""
    rows, survivors, writes = _parts(old)
    new_rows, new_survivors, new_writes = _parts(fresh)
    for t in new_rows:
        rows[t] = new_rows[t]
        survivors[t] = new_survivors.get(t, [])
        writes[t] = new_writes.get(t, [])
    order = [t for t in all_tasks if t in rows] + [t for t in rows if t not in all_tasks]
    head = fresh.splitlines()[:5]
    lines = head + [rows[t] for t in order] + [""]
    surv = [ln for t in order for ln in survivors.get(t, [])]
    if surv:
        lines += ["Survivors (full marks, but they differ from the reference on the "
                  "task's own random inputs):", ""] + surv
    else:
        lines.append("No survivors.")
    wr = [ln for t in order for ln in writes.get(t, [])]
    if wr:
        lines += ["", "Input-writing mutants with full marks, not counted:", ""] + wr
    lines.append(f"<!-- end: {assignment_name} -->")
    return "\n".join(lines)


def parse_doc(path: Path = DOC) -> dict[str, dict[str, float | None]]:
    """``{assignment: {task: score in [0, 1] or None}}`` from the tables of ``path``."""
    out: dict = {}
    if not path.exists():
        return out
    text = path.read_text()
    for m in re.finditer(r"<!-- assignment: (\S+) -->(.*?)<!-- end: \1 -->", text, re.S):
        rows = {}
        for r in _ROW.finditer(m.group(2)):
            pct = r.group(7)
            rows[r.group(1)] = None if pct == "n/a" else float(pct.rstrip(" %")) / 100.0
        out[m.group(1)] = rows
    return out


def main(argv=None) -> int:
    from autograder.assignments import assignment_names

    parser = argparse.ArgumentParser(prog="python -m autograder.mutants",
                                     description="Mutation scores of the assignments' cases.")
    parser.add_argument("assignment", choices=assignment_names() + ["all"])
    parser.add_argument("--task", action="append", help="only this task (repeatable)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--write", action="store_true", help=f"update {DOC.relative_to(ROOT)}")
    parser.add_argument("--limit", type=int, default=MAX_MUTANTS, help="mutants per task")
    parser.add_argument("--draws", type=int, default=EQUIVALENCE_DRAWS,
                        help="random inputs for the equivalence check")
    parser.add_argument("--jobs", type=int, default=JOBS, help="mutants graded at once (<= 2)")
    parser.add_argument("--verbose", "-v", action="store_true", help="list every mutant")
    args = parser.parse_args(argv)
    os.environ.setdefault("VOLVIS_COURSE_SECRET", TEST_SECRET)
    detection = detection_available()
    names = assignment_names() if args.assignment == "all" else [args.assignment]
    report = {}
    for name in names:
        if not (EXAMPLES / name / "correct.py").exists():
            continue
        if not args.json:
            print(f"{name} (input-write detection in the sandbox: "
                  f"{'yes' if detection else 'not yet'})", flush=True)
        from autograder.assignments import get_assignment

        scores = []
        for task in (args.task or get_assignment(name).task_names()):
            s = run_task(name, task, limit=args.limit, draws=args.draws,
                         jobs=min(max(1, args.jobs), 2), detection=detection)
            scores.append(s)
            if not args.json:
                print(f"  {s.task:24s} made {s.made:3d}  equivalent {s.equivalent:3d}  killed "
                      f"{s.killed:3d}  survived {s.survived:3d}  input-writing {s.input_writes:2d}"
                      f"  score {_pct(s.score):>8s}  ({s.seconds:.0f} s)", flush=True)
                for m in s.mutants:
                    if args.verbose or m.status in ("survived", "input-write"):
                        print(f"      {m.status:10s} {m.label}  [{m.reason}]", flush=True)
        report[name] = scores
        if args.write:
            write_doc(name, scores, detection=detection)
    if args.json:
        print(json.dumps({name: [dict(task=s.task, made=s.made, equivalent=s.equivalent,
                                      killed=s.killed, survived=s.survived,
                                      input_writes=s.input_writes, score=s.score,
                                      survivors=[dict(operator=m.operator, diff=m.diff,
                                                      reason=m.reason) for m in s.survivors()])
                                 for s in scores] for name, scores in report.items()},
                         indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
