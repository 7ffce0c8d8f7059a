"""A class's grading folder: grade, write every report, keep the class record.

:func:`grade_to_directory` is what ``volvis-grade`` and the Gradescope
bundle's ``run`` step both call. It grades the submissions, writes each
student's ``DIR/<stem>/results.json``, ``feedback.md`` and ``feedback.html``
(:func:`autograder.report.write_reports`), then *merges* them into the class
record ``DIR/class.json``, from which the class files are regenerated:

``DIR/class.json``
    one entry per student (their output folder, or their ``student_id`` when
    a roster gives one): score, max, status, per-task scores and statuses,
    grading time, identity, file, sandbox mode, ``graded_at``, roster fields,
    manual adjustments, and the fingerprints of the similarity report. It is
    written atomically (a temporary file and :func:`os.replace`, under a lock),
    so regrading one student with the same ``--out`` updates that student's
    entry and keeps every other one.
``DIR/summary.csv``
    one row per student with a ``status`` column (:data:`STATUSES`).
``DIR/index.html``
    the class page: a score histogram, the pass rate of each task, the slowest
    submissions and a link to every feedback page.
``DIR/similarity.html``, ``DIR/similarity.csv``
    pairs of submissions whose code for a task is alike (see
    :func:`similarity`): it flags pairs for a person to look at; it does not
    judge.

Everything that comes from a submission or a roster (names, file names,
messages, code) is hostile text: it is HTML-escaped on the pages, and a CSV
cell that starts like a spreadsheet formula gets a leading ``'``.

Rosters (:func:`read_roster`) map submissions to students; overrides
(:func:`read_overrides`) are manual adjustments applied after grading and
shown in the student's ``results.json`` (a test named "manual adjustment"
with the reason), feedback pages, the summary and the class page. Gradebook
exports for Canvas and Moodle are made by :func:`export_gradebook`.
"""

from __future__ import annotations

import ast
import contextlib
import csv
import datetime as _dt
import hashlib
import html
import io
import json
import math
import os
import re
import sys
import time
import tokenize
import urllib.parse
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from autograder._files import write_atomic
from autograder.secret import FROM_ENVIRONMENT

__all__ = ["grade_to_directory", "update_class", "read_roster", "read_overrides",
           "submission_status", "task_status", "similarity", "fingerprints", "starter_fingerprints",
           "export_gradebook", "ClassroomError", "RosterEntry", "Override", "ClassRun",
           "STATUSES", "CLASS_FILE"]

CLASS_FILE = "class.json"
CLASS_VERSION = 1
#: The values of the ``status`` column, most serious first: a submission's status is
#: the first of these that any of its tasks has. "memory" stands for a resource limit
#: other than time (memory, processes, disk, output size); "grader error" is the
#: grader's fault, never the student's.
STATUSES = ("grader error", "timeout", "memory", "crash", "load error", "missing function",
            "not implemented", "ok")
ADJUSTMENT_TEST = "manual adjustment"
DEFAULT_THRESHOLD = 0.8
MAX_TEXT = 2000  # characters of a hostile text cell (a name, a message)
MAX_CODE = 20000  # characters of one function's code on the similarity page

_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
_MARK_START = "<!-- volvis: manual adjustments -->"
_MARK_END = "<!-- volvis: end of manual adjustments -->"


class ClassroomError(ValueError):
    """A roster, overrides file or class folder that cannot be used (a usage error)."""


# --------------------------------------------------------------------------- small helpers


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


def _clean(value: Any, limit: int = MAX_TEXT) -> str:
    """Text without control characters (but tab and newline), at most ``limit`` characters."""
    text = "" if value is None else str(value)
    text = re.sub(r"[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]",
                  "\ufffd", text)
    return text if len(text) <= limit else text[:limit] + " [...]"


def _cell(value: Any, limit: int = MAX_TEXT) -> Any:
    """A CSV cell: numbers as they are; text starting like a formula gets a leading ``'``."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        return value
    text = _clean(value, limit)
    return "'" + text if text.startswith(_FORMULA_START) else text


def _h(value: Any, limit: int = MAX_TEXT) -> str:
    return html.escape(_clean(value, limit), quote=True)


def _num(x: Any) -> float:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return 0.0
    return round(x, 6) if math.isfinite(x) else 0.0


def _fmt(x: Any) -> str:
    return f"{_num(x):.4g}"


def _atomic_write(path: Path, text: str) -> None:
    """The class record and its pages: atomic, readable by the instructor only (0600)."""
    write_atomic(path, text, mode=0o600)


@contextlib.contextmanager
def _locked(out: Path):
    """An exclusive lock on the class folder while its record is read, merged and written."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    fd = os.open(out, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))  # no lock file left over
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def _read_csv(path: Path, what: str) -> list[dict[str, str]]:
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise ClassroomError(f"cannot read the {what} {path}: {exc}") from exc
    reader = csv.DictReader(io.StringIO(text))
    if reader.fieldnames is None:
        raise ClassroomError(f"the {what} {path} is empty (a header row is expected)")
    rows = []
    for row in reader:
        clean = {(k or "").strip().lower(): (v or "").strip() if isinstance(v, str) else ""
                 for k, v in row.items() if k is not None}
        if any(clean.values()):
            rows.append(clean)
    return rows


# --------------------------------------------------------------------------- roster


@dataclass(frozen=True)
class RosterEntry:
    """One student of the roster."""

    submission: str
    student_id: str = ""
    name: str = ""
    email: str = ""
    section: str = ""
    canvas_id: str = ""
    sis_login_id: str = ""


def _submission_key(text: str) -> str:
    """How a roster or overrides file names a submission: the file stem."""
    text = text.strip().replace("\\", "/").rsplit("/", 1)[-1]
    for suffix in (".ipynb", ".py"):
        if text.lower().endswith(suffix):
            return text[: -len(suffix)]
    return text


def read_roster(path: str | Path) -> dict[str, RosterEntry]:
    """The roster CSV as ``{submission stem: entry}``.

    Columns: ``submission`` (file stem or file name; required), ``student_id``,
    ``name``, ``email``, and optionally ``section``, ``canvas_id``,
    ``sis_login_id`` (for the Canvas export). Raises :class:`ClassroomError`
    for a missing column, a submission listed twice or a ``student_id`` given
    to two submissions.
    """
    rows = _read_csv(Path(path), "roster")
    if rows and "submission" not in rows[0]:
        raise ClassroomError(f"the roster {path} has no 'submission' column (columns: "
                             f"submission, student_id, name, email)")
    entries: dict[str, RosterEntry] = {}
    ids: dict[str, str] = {}
    for number, row in enumerate(rows, 2):
        sub = _submission_key(row.get("submission", ""))
        if not sub:
            raise ClassroomError(f"roster {path}, line {number}: no submission")
        if sub in entries:
            raise ClassroomError(f"roster {path}, line {number}: submission {sub!r} is listed "
                                 f"twice")
        sid = row.get("student_id", "")
        if sid:
            if sid in ids:
                raise ClassroomError(f"roster {path}, line {number}: duplicate student_id "
                                     f"{sid!r} (also for {ids[sid]!r})")
            ids[sid] = sub
        entries[sub] = RosterEntry(submission=sub, student_id=sid, name=row.get("name", ""),
                                   email=row.get("email", ""), section=row.get("section", ""),
                                   canvas_id=row.get("canvas_id", ""),
                                   sis_login_id=row.get("sis_login_id", ""))
    return entries


def _roster_entry(roster: dict[str, RosterEntry] | None, path: Path,
                  stem: str) -> RosterEntry | None:
    if not roster:
        return None
    for key in (path.name, path.stem, stem):
        if key in roster:
            return roster[key]
    return None


# --------------------------------------------------------------------------- overrides


@dataclass(frozen=True)
class Override:
    """A manual adjustment: set (``points``) or change (``delta``) a task's or the total score."""

    reason: str
    submission: str = ""
    student_id: str = ""
    task: str = ""
    points: float | None = None
    delta: float | None = None

    def matches(self, row: dict) -> bool:
        if self.student_id:
            return self.student_id == row.get("student_id")
        return self.submission in (row.get("stem"), _submission_key(row.get("file", "")))

    def as_dict(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if v not in ("", None)}


def _number(text: str, what: str) -> float | None:
    if not text:
        return None
    try:
        value = float(text)
    except ValueError as exc:
        raise ClassroomError(f"{what}: {text!r} is not a number") from exc
    if not math.isfinite(value):
        raise ClassroomError(f"{what}: {text!r} is not a finite number")
    return value


def read_overrides(path: str | Path) -> list[Override]:
    """The overrides CSV: ``submission`` or ``student_id``, ``task`` (optional),
    ``points`` or ``delta`` (exactly one), ``reason`` (required).

    ``points`` sets the task's score (or, without a task, the total);
    ``delta`` adds to it. Raises :class:`ClassroomError` for a malformed row.
    """
    rows = _read_csv(Path(path), "overrides file")
    out = []
    for number, row in enumerate(rows, 2):
        where = f"overrides {path}, line {number}"
        sub = _submission_key(row.get("submission", ""))
        sid = row.get("student_id", "")
        if not sub and not sid:
            raise ClassroomError(f"{where}: give the submission or the student_id")
        points = _number(row.get("points", ""), where)
        delta = _number(row.get("delta", ""), where)
        if (points is None) == (delta is None):
            raise ClassroomError(f"{where}: give exactly one of points and delta")
        reason = row.get("reason", "")
        if not reason:
            raise ClassroomError(f"{where}: a reason is required (the student sees it)")
        out.append(Override(reason=reason, submission=sub, student_id=sid,
                            task=row.get("task", ""), points=points, delta=delta))
    return out


def _adjustments(row: dict, overrides: Sequence[dict]) -> list[dict]:
    """The adjustments of ``row`` (a class entry), each with its ``change`` in points."""
    found = []
    tasks = row.get("task_scores", {})
    for d in overrides:
        o = Override(**d)
        if not o.matches(row):
            continue
        if o.task:
            if o.task not in tasks:
                continue
            base = tasks[o.task]
        else:
            base = row["raw_score"]
        change = (o.points - base) if o.points is not None else o.delta
        found.append({**o.as_dict(), "change": _num(change)})
    return found


def _adjustment_tests(adjustments: Sequence[dict]) -> list[dict]:
    tests = []
    for a in adjustments:
        what = f"{a['task']}: " if a.get("task") else ""
        how = (f"set to {_fmt(a['points'])} points" if a.get("points") is not None
               else f"{a['delta']:+g} points")
        tests.append({"name": ADJUSTMENT_TEST + (f" ({_clean(a['task'], 200)})"
                                                 if a.get("task") else ""),
                      "name_format": "text", "score": _num(a["change"]), "max_score": 0.0,
                      "status": "passed", "visibility": "visible", "output_format": "text",
                      "output": f"{_clean(what, 200)}{how} by the instructor: "
                                f"{_clean(a['reason'])}"})
    return tests


def _apply_adjustments(folder: Path, row: dict) -> None:
    """Show ``row``'s adjustments in its results.json and feedback pages (idempotent)."""
    adjustments = row.get("adjustments", [])
    results = folder / "results.json"
    if results.is_file():
        try:
            data = json.loads(results.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            data = None
        if isinstance(data, dict):
            tests = [t for t in data.get("tests", [])
                     if not str(t.get("name", "")).startswith(ADJUSTMENT_TEST)]
            data["tests"] = tests + _adjustment_tests(adjustments)
            data["score"] = _num(row["score"])
            extra = data.setdefault("extra_data", {})
            extra["raw_score"] = _num(row["raw_score"])
            extra["manual_adjustments"] = [
                {k: a[k] for k in ("task", "points", "delta", "change", "reason") if k in a}
                for a in adjustments]
            if not adjustments:
                extra.pop("manual_adjustments", None)
            _atomic_write(results, json.dumps(data, indent=2, allow_nan=False) + "\n")
    notes = [t["output"] for t in _adjustment_tests(adjustments)]
    page = folder / "feedback.html"
    if page.is_file():
        text = _strip_marked(page.read_text(encoding="utf-8"))
        if notes:
            block = (f"{_MARK_START}<h2>Manual adjustments</h2><ul>"
                     + "".join(f"<li>{_h(n)}</li>" for n in notes)
                     + f"</ul><p><b>Score after adjustments: {_fmt(row['score'])} / "
                       f"{_fmt(row['max_score'])}</b></p>{_MARK_END}")
            cut = text.rfind("</body>")
            text = text[:cut] + block + text[cut:] if cut >= 0 else text + block
        _atomic_write(page, text)
    md = folder / "feedback.md"
    if md.is_file():
        text = _strip_marked(md.read_text(encoding="utf-8"))
        if notes:
            lines = "\n".join("- " + re.sub(r"[\\`*_\[\]<>#|!&~]", r"\\\g<0>",
                                            n.replace("\n", " ")) for n in notes)
            text = (text.rstrip("\n") + f"\n\n{_MARK_START}\n## Manual adjustments\n\n{lines}\n\n"
                    f"**Score after adjustments: {_fmt(row['score'])} / "
                    f"{_fmt(row['max_score'])}**\n{_MARK_END}\n")
        _atomic_write(md, text)


def _strip_marked(text: str) -> str:
    start = text.find(_MARK_START)
    end = text.find(_MARK_END, start)
    if start >= 0 and end >= 0:
        text = text[:start] + text[end + len(_MARK_END):]
    return text


# --------------------------------------------------------------------------- status


def _case_status(case) -> str:
    message = (case.message or "").lower()
    if case.status == "grader_error":
        return "grader error"
    if message.startswith("the submission failed to load"):
        return "load error"
    if case.status == "timeout" or "time limit exceeded" in message:
        return "timeout"
    if any(s in message for s in ("memory limit exceeded", "process limit exceeded",
                                  "disk limit exceeded", "too much memory",
                                  "larger than the grader accepts")):
        return "memory"
    if case.status == "crashed":
        return "crash"
    if case.status == "missing":
        return "missing function"
    if case.status == "not_implemented":
        return "not implemented"
    return "ok"


def _worst(statuses: Iterable[str]) -> str:
    statuses = set(statuses)
    return next((s for s in STATUSES if s in statuses), "ok")


def task_status(task, problems: Sequence[str] = ()) -> str:
    """One of :data:`STATUSES` for a :class:`~autograder.grade.TaskResult`."""
    found = {_case_status(c) for c in task.cases}
    if problems and "missing function" in found:
        found.add("load error")  # the function is missing because the file did not parse
    return _worst(found)


def submission_status(result) -> str:
    """One of :data:`STATUSES` for a :class:`~autograder.grade.SubmissionResult`."""
    if result.error:
        return "grader error"
    found = {task_status(t, result.problems) for t in result.tasks}
    if result.problems:
        found.add("load error")
    return _worst(found)


# --------------------------------------------------------------------------- similarity

_NGRAM = 5
_WINDOW = 4
_MIN_FINGERPRINTS = 8  # shorter functions are shown but never flagged


def _define_chunks(source: str) -> list[str]:
    """The student's statements inside a generated definitions-only module."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return []
    chunks = []
    for node in tree.body:
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Call) and \
                isinstance(node.value.func, ast.Name) and \
                node.value.func.id == "__volvis_define__" and node.value.args and \
                isinstance(node.value.args[0], ast.Constant) and \
                isinstance(node.value.args[0].value, str):
            chunks.append(node.value.args[0].value)
    if not chunks:  # plain source (a starter file)
        chunks.append(source)
    return chunks


def _functions(source: str) -> dict[str, ast.FunctionDef]:
    """Top-level functions of a module's source; each keeps its text as ``volvis_text``."""
    out: dict[str, ast.FunctionDef] = {}
    for chunk in _define_chunks(source):
        try:
            tree = ast.parse(chunk)
        except (SyntaxError, ValueError, RecursionError, MemoryError):
            continue
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                node.volvis_text = ast.get_source_segment(chunk, node) or ""
                out[node.name] = node
    return out


def _body_without_docstring(body: list[ast.stmt]) -> list[ast.stmt]:
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
            and isinstance(body[0].value.value, str):
        return body[1:]
    return body


def is_stub(fn: ast.AST) -> bool:
    """Whether ``fn`` is starter code: its body only raises NotImplementedError (or passes)."""
    body = _body_without_docstring(list(fn.body))
    if not body:
        return True
    for stmt in body:
        if isinstance(stmt, ast.Pass) or (isinstance(stmt, ast.Expr) and
                                          isinstance(stmt.value, ast.Constant)):
            continue
        if isinstance(stmt, ast.Raise) and stmt.exc is not None:
            exc = stmt.exc.func if isinstance(stmt.exc, ast.Call) else stmt.exc
            if isinstance(exc, ast.Name) and exc.id == "NotImplementedError":
                continue
        return False
    return True


def _called(fn: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(fn) if isinstance(n, ast.Name)}


def _task_functions(functions: dict[str, ast.AST], name: str) -> list[ast.AST]:
    """The task's function and the submission's functions it uses, transitively."""
    if name not in functions:
        return []
    order, todo = [], [name]
    while todo:
        current = todo.pop(0)
        if current in order:
            continue
        order.append(current)
        todo += sorted(n for n in _called(functions[current]) if n in functions)
    return [functions[n] for n in order]


class _Normalise(ast.NodeTransformer):
    """Canonical names in one function: ``F`` for the submission's functions, ``v0``,
    ``v1``... for its parameters and locals in order; docstrings, decorators, annotations
    and string values out. Names it does not bind (``np``, ``len``) stay: they are the API."""

    def __init__(self, defined: Iterable[str], bound: Iterable[str]):
        self.names = {n: "F" for n in defined}
        self.count = 0
        for name in bound:
            self.canonical(name)

    def canonical(self, name: str) -> str:
        if name not in self.names:
            self.names[name] = f"v{self.count}"
            self.count += 1
        return self.names[name]

    def visit_FunctionDef(self, node):
        node.name = self.canonical(node.name)
        node.decorator_list = []
        node.returns = None
        node.body = _body_without_docstring(node.body) or [ast.Pass()]
        self.generic_visit(node)
        return node

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_arg(self, node):
        node.arg = self.canonical(node.arg)
        node.annotation = None
        return node

    def visit_Name(self, node):
        if isinstance(node.ctx, (ast.Store, ast.Del)) or node.id in self.names:
            node.id = self.canonical(node.id)
        return node

    def visit_Constant(self, node):
        if isinstance(node.value, str):
            node.value = "S"
        return node


def _bound_names(fn: ast.AST) -> list[str]:
    names = [a.arg for a in ast.walk(fn) if isinstance(a, ast.arg)]
    names += [n.id for n in ast.walk(fn) if isinstance(n, ast.Name) and
              isinstance(n.ctx, ast.Store)]
    return names


def _tokens(code: str) -> list[str]:
    skip = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
            tokenize.ENDMARKER, tokenize.ENCODING}
    try:
        return [t.string for t in tokenize.generate_tokens(io.StringIO(code).readline)
                if t.type not in skip]
    except (tokenize.TokenError, SyntaxError):
        return code.split()


def _winnow(tokens: Sequence[str]) -> set[int]:
    """Winnowing (Schleimer, Wilkerson, Aiken 2003): the minimum hash of each window of k-grams."""
    # 48-bit hashes: below 2**53, so exact in every JSON reader
    grams = [int.from_bytes(hashlib.blake2b(" ".join(tokens[i:i + _NGRAM]).encode(),
                                            digest_size=6).digest(), "big")
             for i in range(max(0, len(tokens) - _NGRAM + 1))]
    if len(grams) <= _WINDOW:
        return set(grams)
    return {min(grams[i:i + _WINDOW]) for i in range(len(grams) - _WINDOW + 1)}


def _function_prints(fn: ast.AST, defined: Iterable[str]) -> set[int]:
    """The fingerprints of one function, normalised on its own (so a helper copied from the
    starter code has the same fingerprints wherever it is)."""
    import copy

    fn = copy.deepcopy(fn)
    fn = _Normalise(defined, _bound_names(fn)).visit(fn)
    ast.fix_missing_locations(fn)
    return _winnow(_tokens(ast.unparse(fn)))


def fingerprints(source: str, task: str, *, starter: Iterable[int] = frozenset()
                 ) -> tuple[list[int], str] | None:
    """``(fingerprints, original code)`` of ``task``'s function (and the submission's
    functions it calls) in a module's source.

    None when the function is missing or a stub (starter code that only raises
    NotImplementedError); fingerprints that also occur in the ``starter`` code are
    left out.
    """
    functions = _functions(source)
    fns = _task_functions(functions, task)
    if not fns or is_stub(fns[0]):
        return None
    try:
        prints: set[int] = set()
        for fn in fns:
            prints |= _function_prints(fn, functions)
        original = "\n\n".join(getattr(f, "volvis_text", "") or ast.unparse(f) for f in fns)
    except (RecursionError, ValueError, MemoryError):
        return None
    return sorted(prints - set(starter)), original


def starter_fingerprints(source: str) -> set[int]:
    """The fingerprints of every function of the starter code but its stubs."""
    functions = _functions(source)
    out: set[int] = set()
    for fn in functions.values():
        if not is_stub(fn):
            with contextlib.suppress(RecursionError, ValueError, MemoryError):
                out |= _function_prints(fn, functions)
    return out


def _starter_fingerprints(path: Path | None) -> set[int]:
    if path is None or not Path(path).is_file():
        return set()
    from autograder.submission import load

    return starter_fingerprints(load(path).source)


def default_starter(assignment) -> Path | None:
    """The student notebook of the assignment's lesson in a source checkout, if there is one."""
    lesson = getattr(assignment, "lesson", "")
    folder = Path(__file__).resolve().parents[1] / "lessons" / "student"
    if not lesson or not folder.is_dir():
        return None
    found = sorted(folder.glob(f"{lesson}_*.ipynb"))
    return found[0] if found else None


def _jaccard(a: Sequence[int], b: Sequence[int]) -> float:
    sa, sb = set(a), set(b)
    return len(sa & sb) / len(sa | sb) if sa or sb else 0.0


def similarity(rows: Sequence[dict], *, threshold: float = DEFAULT_THRESHOLD,
               top: int = 20) -> dict[str, list[dict]]:
    """``{task: pairs}``, most similar first: each pair has ``a``, ``b`` (class entries'
    keys), ``similarity`` (Jaccard of their fingerprints) and ``flagged``.

    Every flagged pair is kept, and the ``top`` most similar others.
    """
    tasks: list[str] = []
    for r in rows:
        tasks += [t for t in r.get("similarity", {}) if t not in tasks]
    out = {}
    for task in tasks:
        have = [r for r in rows if task in r.get("similarity", {})]
        pairs = []
        for i, a in enumerate(have):
            fa = a["similarity"][task]["fingerprints"]
            for b in have[i + 1:]:
                fb = b["similarity"][task]["fingerprints"]
                s = _jaccard(fa, fb)
                comparable = min(len(fa), len(fb)) >= _MIN_FINGERPRINTS
                pairs.append({"task": task, "a": a["key"], "b": b["key"],
                              "similarity": round(s, 4), "comparable": comparable,
                              "flagged": comparable and s >= threshold})
        pairs.sort(key=lambda p: (-p["similarity"], p["a"], p["b"]))
        kept = [p for p in pairs if p["flagged"]]
        kept += [p for p in pairs if not p["flagged"]][:max(0, top - len(kept))]
        out[task] = kept
    return out


# --------------------------------------------------------------------------- class record


def _empty_record(assignment) -> dict:
    return {"version": CLASS_VERSION, "assignment": assignment.name,
            "title": assignment.title, "students": {}, "overrides": [], "roster": [],
            "updated_at": ""}


def load_class(out: str | Path) -> dict | None:
    """The class record ``DIR/class.json``, or None when there is none."""
    path = Path(out) / CLASS_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ClassroomError(f"the class record {path} cannot be read ({exc}); move it away "
                             f"to start a new one") from exc
    if not isinstance(data, dict) or not isinstance(data.get("students"), dict):
        raise ClassroomError(f"{path} is not a volvis class record")
    return data


def _check_class(out: Path, assignment) -> None:
    data = load_class(out)
    if data is not None and data.get("assignment") != assignment.name:
        raise ClassroomError(f"{out} holds the class of {data.get('assignment')!r}, not "
                             f"{assignment.name!r}; use another --out")


def _row(result, stem: str, path: Path, entry: RosterEntry | None, roster_given: bool,
         graded_at: str, sim: dict) -> dict:
    task_scores = {t.task: _num(t.score) for t in result.tasks}
    return {
        "key": entry.student_id if entry and entry.student_id else stem,
        "stem": stem, "file": str(path),
        "student_id": entry.student_id if entry else "",
        "name": entry.name if entry else "",
        "email": entry.email if entry else "",
        "section": entry.section if entry else "",
        "canvas_id": entry.canvas_id if entry else "",
        "sis_login_id": entry.sis_login_id if entry else "",
        "in_roster": None if not roster_given else entry is not None,
        "identity": result.identity,
        "raw_score": _num(result.score), "score": _num(result.score),
        "max_score": _num(result.max_score),
        "status": submission_status(result),
        "task_scores": task_scores,
        "task_max": {t.task: _num(t.max_score) for t in result.tasks},
        "task_status": {t.task: task_status(t, result.problems) for t in result.tasks},
        "time": _num(result.execution_time),
        "task_time": {t.task: _num(t.wall_time) for t in result.tasks},
        "sandbox_mode": result.sandbox_mode, "hidden": bool(result.hidden),
        "graded_at": graded_at,
        "problems": [_clean(p) for p in result.problems] + ([_clean(result.error)]
                                                          if result.error else []),
        "adjustments": [],
        "similarity": sim,
    }


def _merge(record: dict, rows: Sequence[dict]) -> None:
    students = record["students"]
    for row in rows:
        for key in [k for k, r in students.items()
                    if k == row["key"] or r.get("stem") == row["stem"]]:
            del students[key]
        students[row["key"]] = row


# --------------------------------------------------------------------------- class files


def _summary_csv(record: dict) -> str:
    rows = sorted(record["students"].values(), key=lambda r: r["key"])
    tasks = _tasks(record)
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["submission", "score", "max_score", "status", "student_id", "name",
                     "email", *tasks, "adjustment", "execution_time", "sandbox_mode",
                     "graded_at", "in_roster", "problems"])
    for r in rows:
        change = sum(a["change"] for a in r.get("adjustments", []))
        writer.writerow([_cell(r["stem"]), r["score"], r["max_score"], r["status"],
                         _cell(r["student_id"]), _cell(r["name"]), _cell(r["email"]),
                         *[r["task_scores"].get(t, "") for t in tasks],
                         _num(change) if r.get("adjustments") else "",
                         r["time"], _cell(r["sandbox_mode"]), r["graded_at"],
                         "" if r.get("in_roster") is None else _cell(bool(r["in_roster"])),
                         _cell("; ".join(r.get("problems", [])))])
    return buf.getvalue()


def _tasks(record: dict) -> list[str]:
    tasks: list[str] = []
    for r in record["students"].values():
        tasks += [t for t in r.get("task_scores", {}) if t not in tasks]
    return tasks


def _histogram_svg(scores: Sequence[float], maximum: float, bins: int = 10) -> str:
    width, height, pad = 420, 180, 24
    counts = [0] * bins
    for s in scores:
        k = int(bins * s / maximum) if maximum > 0 else 0
        counts[min(max(k, 0), bins - 1)] += 1
    top = max(counts) or 1
    bar = (width - 2 * pad) / bins
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
             f'role="img" aria-label="score histogram">']
    for i, c in enumerate(counts):
        h = (height - 2 * pad) * c / top
        x, y = pad + i * bar, height - pad - h
        lo, hi = maximum * i / bins, maximum * (i + 1) / bins
        parts.append(f'<rect x="{x:.1f}" y="{y:.1f}" width="{bar - 2:.1f}" height="{h:.1f}" '
                     f'fill="#4a7ebb"><title>{lo:.3g}&#8211;{hi:.3g}: {c}</title></rect>')
        if c:
            parts.append(f'<text x="{x + bar / 2 - 1:.1f}" y="{y - 3:.1f}" font-size="10" '
                         f'text-anchor="middle">{c}</text>')
    parts.append(f'<line x1="{pad}" y1="{height - pad}" x2="{width - pad}" '
                 f'y2="{height - pad}" stroke="#333"/>')
    for i in (0, bins // 2, bins):
        parts.append(f'<text x="{pad + i * bar:.1f}" y="{height - 8}" font-size="10" '
                     f'text-anchor="middle">{maximum * i / bins:.3g}</text>')
    parts.append("</svg>")
    return "".join(parts)


_STYLE = ("body{font-family:sans-serif;max-width:70em;margin:auto;padding:0 1em}"
          "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;"
          "padding:2px 6px;text-align:left;vertical-align:top}.flag{color:#b00}"
          "pre{white-space:pre-wrap;font-size:85%;margin:0}")


def _page(title: str, body: Sequence[str]) -> str:
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{_h(title)}</title>"
            f"<style>{_STYLE}</style></head><body>{''.join(body)}</body></html>\n")


def _link(row: dict) -> str:
    href = urllib.parse.quote(row["stem"], safe="") + "/feedback.html"
    return f'<a href="{html.escape(href, quote=True)}">{_h(row["stem"], 200)}</a>'


def _who(row: dict) -> str:
    return row.get("name") or row.get("student_id") or row["stem"]


def _index_html(record: dict, pairs: dict[str, list[dict]]) -> str:
    rows = sorted(record["students"].values(), key=lambda r: r["key"])
    tasks = _tasks(record)
    title = f"{record['assignment']}: class results"
    body = [f"<h1>{_h(title)}</h1>",
            f"<p>{len(rows)} submission(s); updated {_h(record.get('updated_at', ''))}. "
            f"Files: <a href='summary.csv'>summary.csv</a>, <a href='class.json'>class.json</a>"
            f", <a href='similarity.html'>similarity report</a>.</p>"]
    if rows:
        maximum = max(r["max_score"] for r in rows) or 1.0
        scores = [r["score"] for r in rows]
        mean = sum(scores) / len(scores)
        body.append(f"<h2>Scores</h2><p>mean {_fmt(mean)} / {_fmt(maximum)}, median "
                    f"{_fmt(sorted(scores)[len(scores) // 2])}</p>"
                    + _histogram_svg(scores, maximum))
        statuses = {s: sum(r["status"] == s for r in rows) for s in STATUSES}
        body.append("<h2>Status</h2><table><tr><th>status</th><th>submissions</th></tr>"
                    + "".join(f"<tr><td>{_h(s)}</td><td>{n}</td></tr>"
                              for s, n in statuses.items() if n) + "</table>")
        body.append("<h2>Pass rate per task</h2><table><tr><th>task</th><th>graded</th>"
                    "<th>full marks</th><th>pass rate</th><th>mean score</th></tr>")
        for t in tasks:
            graded = [r for r in rows if t in r["task_scores"]]
            full = [r for r in graded if r["task_scores"][t] >= r["task_max"].get(t, 0) - 1e-9]
            mean_t = sum(r["task_scores"][t] for r in graded) / len(graded) if graded else 0
            rate = len(full) / len(graded) if graded else 0.0
            body.append(f"<tr><td>{_h(t, 200)}</td><td>{len(graded)}</td><td>{len(full)}</td>"
                        f"<td>{rate:.0%}</td><td>{_fmt(mean_t)}</td></tr>")
        body.append("</table>")
        slow = sorted(rows, key=lambda r: -r["time"])[:5]
        body.append("<h2>Slowest submissions</h2><table><tr><th>submission</th><th>student"
                    "</th><th>grading time (s)</th><th>status</th></tr>"
                    + "".join(f"<tr><td>{_link(r)}</td><td>{_h(_who(r))}</td>"
                              f"<td>{r['time']:.2f}</td><td>{_h(r['status'])}</td></tr>"
                              for r in slow) + "</table>")
    flagged = sum(p["flagged"] for ps in pairs.values() for p in ps)
    if flagged:
        body.append(f"<p class='flag'>{flagged} pair(s) of submissions have very similar code "
                    f"for a task: see the <a href='similarity.html'>similarity report</a> "
                    f"(it flags pairs for a person to look at; it does not judge).</p>")
    graded_stems = {r["stem"] for r in rows} | {_submission_key(r["file"]) for r in rows}
    absent = [e for e in record.get("roster", []) if e.get("submission") not in graded_stems]
    if absent:
        body.append("<p>In the roster, no submission graded: "
                    + ", ".join(_h(e.get("name") or e.get("student_id") or e["submission"], 200)
                                for e in absent) + "</p>")
    unknown = [r for r in rows if r.get("in_roster") is False]
    if unknown:
        body.append("<p class='flag'>Not in the roster: "
                    + ", ".join(_h(r["stem"], 200) for r in unknown) + "</p>")
    head = "".join(f"<th>{_h(t, 200)}</th>" for t in tasks)
    body.append("<h2>Every submission</h2><table><tr><th>feedback</th><th>student</th>"
                "<th>student id</th><th>email</th><th>status</th><th>score</th>"
                f"{head}<th>adjustments</th><th>time (s)</th><th>graded at</th></tr>")
    for r in rows:
        cells = ""
        for t in tasks:
            status = r["task_status"].get(t, "ok")
            score = _fmt(r["task_scores"][t]) if t in r["task_scores"] else ""
            note = "" if status == "ok" else f" ({_h(status)})"
            cells += f"<td title='{_h(status)}'>{score}{note}</td>"
        adj = "; ".join(f"{a['change']:+g} ({_clean(a.get('task') or 'total', 200)}: "
                        f"{_clean(a['reason'])})" for a in r.get("adjustments", []))
        flag = " <span class='flag'>(not in the roster)</span>" if r.get("in_roster") is False \
            else ""
        body.append(f"<tr><td>{_link(r)}{flag}</td><td>{_h(r['name'])}</td>"
                    f"<td>{_h(r['student_id'])}</td><td>{_h(r['email'])}</td>"
                    f"<td>{_h(r['status'])}</td><td>{_fmt(r['score'])} / "
                    f"{_fmt(r['max_score'])}</td>{cells}<td>{_h(adj)}</td>"
                    f"<td>{r['time']:.2f}</td><td>{_h(r['graded_at'])}</td></tr>")
    body.append("</table>")
    return _page(title, body)


def _similarity_files(record: dict, pairs: dict[str, list[dict]],
                      threshold: float) -> tuple[str, str]:
    students = record["students"]
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["task", "submission_a", "student_a", "submission_b", "student_b",
                     "similarity", "flagged"])
    title = f"{record['assignment']}: code similarity"
    body = [f"<h1>{_h(title)}</h1>",
            f"<p>For each task, the pairs of submissions whose code for that task is most "
            f"alike: identifiers renamed to canonical names, docstrings, comments and "
            f"decorators dropped, then token {_NGRAM}-gram fingerprints (winnowing) compared "
            f"by Jaccard similarity. Functions of the starter code (stubs that only raise "
            f"NotImplementedError) and code given in the starter notebook are left out; "
            f"functions too short to tell apart are listed but never flagged. Pairs at "
            f"{threshold:.0%} or more are flagged <b>for a person to look at</b>: this report "
            f"flags, it does not judge; similar code can have innocent reasons (the same "
            f"lesson, a textbook formula, a short task).</p>",
            "<p><a href='index.html'>class results</a></p>"]
    for task, ps in pairs.items():
        body.append(f"<h2>{_h(task, 200)}</h2>")
        if not ps:
            body.append("<p>fewer than two submissions to compare</p>")
            continue
        body.append("<table><tr><th>similarity</th><th>a</th><th>b</th><th>code side by side"
                    "</th></tr>")
        for p in ps:
            a, b = students[p["a"]], students[p["b"]]
            writer.writerow([_cell(task), _cell(a["stem"]), _cell(_who(a)), _cell(b["stem"]),
                             _cell(_who(b)), p["similarity"], "yes" if p["flagged"] else "no"])
            mark = " <span class='flag'>flagged</span>" if p["flagged"] else \
                ("" if p["comparable"] else " <small>(too short to tell)</small>")
            code_a = a["similarity"][task]["code"]
            code_b = b["similarity"][task]["code"]
            body.append(f"<tr><td>{p['similarity']:.0%}{mark}</td><td>{_link(a)}<br>"
                        f"{_h(_who(a))}</td><td>{_link(b)}<br>{_h(_who(b))}</td><td><details>"
                        f"<summary>show</summary><table><tr><td><pre>{_h(code_a, MAX_CODE)}"
                        f"</pre></td><td><pre>{_h(code_b, MAX_CODE)}</pre></td></tr></table>"
                        f"</details></td></tr>")
        body.append("</table>")
    return _page(title, body), buf.getvalue()


def _write_class_files(out: Path, record: dict, threshold: float) -> dict[str, list[dict]]:
    record["updated_at"] = _now()
    _atomic_write(out / CLASS_FILE, json.dumps(record, indent=1, allow_nan=False) + "\n")
    _atomic_write(out / "summary.csv", _summary_csv(record))
    pairs = similarity(list(record["students"].values()), threshold=threshold)
    page, table = _similarity_files(record, pairs, threshold)
    _atomic_write(out / "similarity.html", page)
    _atomic_write(out / "similarity.csv", table)
    _atomic_write(out / "index.html", _index_html(record, pairs))
    return pairs


def _reapply_adjustments(out: Path, record: dict) -> None:
    for row in record["students"].values():
        before = row.get("adjustments", [])
        row["adjustments"] = _adjustments(row, record.get("overrides", []))
        row["score"] = _num(row["raw_score"] + sum(a["change"] for a in row["adjustments"]))
        if row["adjustments"] or before or row.get("_fresh"):
            _apply_adjustments(out / row["stem"], row)
        row.pop("_fresh", None)


def update_class(out: str | Path, assignment, rows: Sequence[dict] = (), *,
                 overrides: Sequence[Override] | None = None,
                 roster: dict[str, RosterEntry] | None = None,
                 threshold: float = DEFAULT_THRESHOLD) -> dict:
    """Merge ``rows`` into ``DIR/class.json`` and regenerate the class files.

    ``overrides`` replace the stored ones (None keeps them): they are applied
    to every student, so a regrade keeps its adjustments. Returns the record.
    """
    out = Path(out)
    if isinstance(assignment, str):
        from autograder.assignments import get_assignment

        assignment = get_assignment(assignment)
    out.mkdir(parents=True, exist_ok=True)
    with _locked(out):
        record = load_class(out) or _empty_record(assignment)
        if record.get("assignment") != assignment.name:
            raise ClassroomError(f"{out} holds the class of {record.get('assignment')!r}, "
                                 f"not {assignment.name!r}")
        _merge(record, rows)
        if overrides is not None:
            record["overrides"] = [o.as_dict() for o in overrides]
        if roster is not None:
            record["roster"] = [e.__dict__ for e in roster.values()]
        _reapply_adjustments(out, record)
        _write_class_files(out, record, threshold)
    return record


# --------------------------------------------------------------------------- grading


@dataclass
class ClassRun:
    """What :func:`grade_to_directory` did."""

    results: list
    stems: list[str]
    mode: str
    record: dict
    warnings: list[str] = field(default_factory=list)


VISIBLE_ONLY_HINT = ("Pass --secret FILE or set {file} (or {value}); create one with "
                     "'volvis-grade secret init PATH'; or pass --visible-only to grade the "
                     "visible cases only")


def course_secret(secret=FROM_ENVIRONMENT, *, visible_only: bool = False):
    """The course secret to grade with: None with ``visible_only``; else raises SecretError
    when there is none (a forgotten secret would hand out scores without hidden cases)."""
    from autograder import secret as secrets

    if visible_only:
        return None
    if secret is FROM_ENVIRONMENT or secret is None:
        key = secrets.from_environment()
    elif isinstance(secret, secrets.CourseSecret):
        key = secret
    else:
        key = secrets.load(secret)
    if key is None:
        raise secrets.SecretError(
            "no course secret: the hidden cases are generated from it. "
            + VISIBLE_ONLY_HINT.format(file=secrets.FILE_VARIABLE, value=secrets.VALUE_VARIABLE))
    return key


def _annotate(results_path: Path, result) -> None:
    """Add how the grading ran to a written ``results.json``: sandbox, hidden cases, notices."""
    data = json.loads(results_path.read_text(encoding="utf-8"))
    extra = data.setdefault("extra_data", {})
    extra.update(sandbox_mode=result.sandbox_mode,
                 hidden_cases="graded" if result.hidden else "not graded (no course secret)",
                 identity=result.identity, status=submission_status(result))
    lines = [*result.notices, data.get("output", ""),
             f"sandbox: {result.sandbox_mode or 'none'}"]
    data["output"] = "\n".join(line for line in lines if line)
    _atomic_write(results_path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def _similarity_entries(path: Path, tasks: Sequence[str], starter: set[int]) -> dict:
    from autograder.submission import load

    try:
        sub = load(path)
    except Exception:  # noqa: BLE001 - the similarity report is a bonus, never a failure
        return {}
    out = {}
    for task in tasks:
        try:
            found = fingerprints(sub.source, sub.entries.get(task, task),
                                 starter=starter)
        except Exception:  # noqa: BLE001
            found = None
        if found is not None:
            out[task] = {"fingerprints": found[0], "code": found[1][:MAX_CODE]}
    return out


def _stderr(message: str) -> None:
    print(message, file=sys.stderr)


def grade_to_directory(paths: Sequence[str | Path], assignment, out: str | Path, *,
                       secret=FROM_ENVIRONMENT, visible_only: bool = False,
                       allow_weak_sandbox: bool = False, mode: str = "auto", jobs: int = 1,
                       time_limit: float | None = None, tasks: Sequence[str] | None = None,
                       identities: Sequence[str] | None = None,
                       roster: dict[str, RosterEntry] | str | Path | None = None,
                       overrides: Sequence[Override] | str | Path | None = None,
                       similarity_threshold: float = DEFAULT_THRESHOLD,
                       starter: str | Path | None = None, progress: bool = False,
                       quiet: bool = False, log: Callable[[str], None] = _stderr) -> ClassRun:
    """Grade ``paths``, write each student's reports into ``out`` and merge the class files.

    Raises (before any student code runs and before ``out`` is created)
    :class:`autograder.secret.SecretError` (no usable secret),
    :class:`autograder.grade.GradingRefused` (hidden cases in the weak sandbox),
    :class:`RuntimeError` (``mode="bwrap"`` does not work here) and
    :class:`ClassroomError` (a bad roster, overrides file or class folder).
    ``identities`` (one per path) choose the hidden variants; without them a
    roster's ``student_id`` does, else the file stem.
    """
    from autograder import report
    from autograder.assignments import get_assignment
    from autograder.grade import (
        VISIBLE_ONLY_NOTICE,
        SubmissionResult,
        check_sandbox,
        grade_submissions,
    )

    if isinstance(assignment, str):
        assignment = get_assignment(assignment)
    out = Path(out)
    paths = [Path(p) for p in paths]
    if isinstance(roster, (str, Path)):
        roster = read_roster(roster)
    if isinstance(overrides, (str, Path)):
        overrides = read_overrides(overrides)
    if identities is not None and len(identities) != len(paths):
        raise ClassroomError(f"identities: one per submission ({len(paths)}), got "
                             f"{len(identities)}")
    _check_class(out, assignment)
    if roster is None:  # a regrade without --roster uses the class's stored roster
        stored = (load_class(out) or {}).get("roster") or []
        roster = {e["submission"]: RosterEntry(**e) for e in stored} if stored else None
    key = course_secret(secret, visible_only=visible_only)
    resolved = check_sandbox(mode, hidden=key is not None, allow_weak_sandbox=allow_weak_sandbox)
    log(f"volvis-grade: sandbox: {resolved}")
    if key is None:
        log(f"volvis-grade: WARNING: {VISIBLE_ONLY_NOTICE}")
    else:
        log(f"volvis-grade: hidden cases: a variant per student from the course secret "
            f"{key.fingerprint} ({key.source})")
    stems = report.unique_stems(paths)
    entries = [_roster_entry(roster, p, s) for p, s in zip(paths, stems)]
    warnings = []
    if roster is not None:
        for p, e in zip(paths, entries):
            if e is None:
                warnings.append(f"{p.name} is not in the roster")
    if identities is None and any(e is not None and e.student_id for e in entries):
        identities = [e.student_id if e is not None and e.student_id else s
                      for e, s in zip(entries, stems)]
    for w in warnings:
        log(f"volvis-grade: warning: {w}")
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    try:
        results = grade_submissions(paths, assignment, jobs=jobs, mode=resolved,
                                    time_limit=time_limit, tasks=tasks, progress=progress,
                                    secret=key, identities=identities,
                                    allow_weak_sandbox=allow_weak_sandbox)
    except Exception as exc:  # noqa: BLE001 - every submission still gets a results.json
        results = [SubmissionResult(name=p.stem, assignment=assignment.name, tasks=[],
                                    path=str(p), error=f"the grader failed: "
                                                       f"{type(exc).__name__}: {exc}",
                                    sandbox_mode=resolved, hidden=key is not None,
                                    notices=[] if key is not None else [VISIBLE_ONLY_NOTICE])
                   for p in paths]
    # Reports are written only now, after every sandbox is gone.
    graded_at = _now()
    starter_prints = _starter_fingerprints(
        Path(starter) if starter is not None else default_starter(assignment))
    rows = []
    for stem, path, entry, result in zip(stems, paths, entries, results):
        _annotate(report.write_reports(result, out / stem), result)
        row = _row(result, stem, path, entry, roster is not None, graded_at,
                   _similarity_entries(path, [t.task for t in result.tasks], starter_prints))
        row["_fresh"] = True
        rows.append(row)
    record = update_class(out, assignment, rows, overrides=overrides, roster=roster,
                          threshold=similarity_threshold)
    for d in record.get("overrides", []):
        o = Override(**d)
        if not any(o.matches(r) for r in record["students"].values()):
            warnings.append(f"override for {o.student_id or o.submission!r} matches no "
                            f"student of the class")
            log(f"volvis-grade: warning: {warnings[-1]}")
    if not quiet:
        log(f"graded {len(results)} submission(s) of {assignment.name} in "
            f"{time.perf_counter() - started:.1f} s; results in {out} (class page: "
            f"{out / 'index.html'})")
    if key is None:
        log(f"volvis-grade: WARNING: {VISIBLE_ONLY_NOTICE}")
    return ClassRun(results=results, stems=stems, mode=resolved, record=record,
                    warnings=warnings)


# --------------------------------------------------------------------------- gradebooks


def export_gradebook(out: str | Path, fmt: str, destination: str | Path, *,
                     column: str | None = None) -> tuple[Path, list[str]]:
    """Write the class's scores as a gradebook CSV to import; returns the path and warnings.

    ``canvas``: the columns of Canvas's gradebook export, ``Student``, ``ID``,
    ``SIS User ID``, ``SIS Login ID``, ``Section``, then one column for the
    assignment, and a second row ``Points Possible`` with its maximum
    (Canvas matches students by ID, SIS User ID or SIS Login ID: the roster's
    ``canvas_id``, ``student_id`` and ``sis_login_id``).
    ``moodle``: ``ID number``, ``Email address`` and the grade column; in
    Moodle's "Import grades -> CSV file", map "Email address" (or "ID number")
    to the user and the grade column to the grade item.
    """
    record = load_class(out)
    if record is None:
        raise ClassroomError(f"{out} has no class record ({CLASS_FILE}); grade into it first")
    rows = sorted(record["students"].values(), key=lambda r: r["key"])
    column = column or record.get("title") or record["assignment"]
    maximum = max((r["max_score"] for r in rows), default=0.0)
    warnings = []
    buf = io.StringIO()
    writer = csv.writer(buf)
    if fmt == "canvas":
        writer.writerow(["Student", "ID", "SIS User ID", "SIS Login ID", "Section",
                         _cell(column)])
        writer.writerow(["Points Possible", "", "", "", "", _num(maximum)])
        for r in rows:
            if not (r.get("canvas_id") or r.get("student_id") or r.get("sis_login_id")):
                warnings.append(f"{r['stem']}: no student id in the roster; Canvas can match "
                                f"it by name only")
            writer.writerow([_cell(r.get("name") or r["stem"]), _cell(r.get("canvas_id", "")),
                             _cell(r.get("student_id", "")), _cell(r.get("sis_login_id", "")),
                             _cell(r.get("section", "")), _num(r["score"])])
    elif fmt == "moodle":
        writer.writerow(["ID number", "Email address", _cell(column)])
        for r in rows:
            if not (r.get("email") or r.get("student_id")):
                warnings.append(f"{r['stem']}: no email or student id in the roster; Moodle "
                                f"cannot match it")
            writer.writerow([_cell(r.get("student_id", "")), _cell(r.get("email", "")),
                             _num(r["score"])])
    else:
        raise ClassroomError(f"unknown gradebook format {fmt!r}; choose canvas or moodle")
    destination = Path(destination)
    destination.parent.mkdir(parents=True, exist_ok=True)
    _atomic_write(destination, buf.getvalue())
    return destination, warnings
