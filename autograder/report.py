"""Reports: Gradescope's ``results.json``, feedback in Markdown and HTML, the class summary.

Gradescope's format (https://gradescope-autograders.readthedocs.io, "Autograder
specifications"): a top-level ``score`` and ``execution_time`` and a list of
``tests``, each with ``name``, ``score``, ``max_score``, ``status``
(``"passed"``/``"failed"``), ``output`` and ``visibility``. Every task gives
one test for its visible cases and one for its hidden cases (``visibility``
``"visible"`` and ``"hidden"``), so a student sees the hidden part's score only
when the instructor publishes it.

The student's pages (``feedback.md``, ``feedback.html``) list the visible
cases and only count the hidden ones; ``feedback-instructor.html``
(:func:`instructor_html`) lists every case. A failing visible case is
described by :mod:`autograder.explain` (its inputs, expected beside got, the
first difference, the ``check(..., case=...)`` line that runs it alone) and
gets a picture for its comparator kind. A submission that could not be
loaded is reported once, in a banner at the top, and its cases are not
listed. Scores are shown as computed (:func:`_score`).

Everything a submission wrote is hostile: its stdout and stderr, exception
messages and tracebacks, type and function names, its file name, values it
returned and the comparators' messages about them. Each output format has one
function that every such string goes through where it is emitted, so no
student text can forge a score, a table row, markup or a spreadsheet formula:
:func:`_line` and :func:`_block` (plain text), :func:`_md` and :func:`_block`
(Markdown), :func:`_h` (HTML) and :func:`_csv` (the summary). All of them
first pass the text through :func:`_plain` (control characters out, length
capped); the caps are stated at each call.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from autograder import explain
from autograder._files import write_atomic
from autograder.results import CaseResult, SubmissionResult, TaskResult, total_points
from autograder.sandbox import MAX_CAPTURE

__all__ = ["results_json", "feedback_markdown", "feedback_html", "instructor_html",
           "task_text", "task_html", "figure_png", "write_reports", "write_summary"]

# Length caps, in characters of student text before escaping (a cut is marked
# "[... N characters cut]"). The sandbox keeps MAX_CAPTURE characters of each
# stream and marks its own cut: a log it kept is shown whole.
MAX_LOG = MAX_CAPTURE + 100
MAX_TRACEBACK = 4100  # the sandbox keeps 4000 characters of an error
MAX_MESSAGE = 2000  # one message: a table cell, a problem, a paragraph
MAX_NAME = 200  # a name: submission, task, case, sandbox mode
_MARK = {"passed": "passed", "not_implemented": "not implemented"}

# --------------------------------------------------------------------------- student text

# Terminal escape sequences: CSI (ESC [ or the C1 byte), OSC (ESC ] ... BEL/ST; an
# unterminated one ends at the line's end), any other ESC x.
_ANSI = re.compile(r"(?:\x1b\[|\x9b)[0-?]*[ -/]*[@-~]?"
                   r"|\x1b\][^\x07\x1b\x9c\n]*(?:\x07|\x1b\\|\x9c)?|\x1b[ -/]*[0-~]?")
# Line breaks other than \n (\r\n, \r, VT, FF, FS/GS/RS, NEL, LS, PS) become \n.
_BREAKS = re.compile(r"\r\n?|[\x0b\x0c\x1c-\x1e\x85\u2028\u2029]")
# What is left of C0/C1 (but \t and \n) and the bidirectional overrides that reorder text.
_CONTROL = re.compile(r"[\x00-\x08\x0e-\x1b\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e"
                      r"\u2066-\u2069]")
_NEWLINE_MARK = " \u21b5 "  # "↵": where an inline text had a line break
# Markdown: characters that can start inline markup, anywhere in a line ...
_MD_ACTIVE = re.compile(r"[\\`*_\[\]<>#|!&~]")
# ... and at the start of a line: list items ("-", "+", "1." "1)"), setext underlines.
_MD_LEADING = re.compile(r"^(\d*)([-+=.)])")


def _plain(value: Any, limit: int) -> str:
    """``value`` as printable text of at most ``limit`` characters and a cut marker.

    Terminal escape sequences are removed, other line breaks become ``\\n`` and
    the remaining control characters (but ``\\n`` and ``\\t``) become U+FFFD.
    The cut comes before any escaping, so it never splits an escape sequence.
    """
    text = value if isinstance(value, str) else str(value)
    text = _CONTROL.sub("\ufffd", _BREAKS.sub("\n", _ANSI.sub("", text)))
    if len(text) > limit:
        text = f"{text[:limit]} [... {len(text) - limit} characters cut]"
    return text


def _line(value: Any, limit: int) -> str:
    """Plain text on one line: a student's line breaks cannot start a line of ours."""
    text = _plain(value, limit).replace("\t", " ").strip()
    return re.sub(r" *\n[ \n]*", _NEWLINE_MARK, text)


def _block(value: Any, limit: int) -> str:
    """Plain text indented by four spaces, under a label of ours.

    In plain text no student line can pass for one of ours; in Markdown this
    is an indented code block (after a blank line), which no content can
    close or leave, whatever fences, tables or HTML it holds.
    """
    return "\n".join("    " + ln for ln in _plain(value, limit).rstrip().split("\n"))


def _md(value: Any, limit: int) -> str:
    """Inline Markdown showing ``value`` literally: markup characters are backslash-escaped."""
    return _MD_LEADING.sub(r"\1\\\2", _MD_ACTIVE.sub(r"\\\g<0>", _line(value, limit)))


def _md_code(value: Any, limit: int) -> str:
    """A Markdown code span of ``value``: delimited by a backtick run longer than any in it."""
    text = _line(value, limit)
    ticks = "`" * (1 + max((len(run) for run in re.findall(r"`+", text)), default=0))
    return f"{ticks} {text} {ticks}"  # CommonMark strips one space on each side


def _h(value: Any, limit: int) -> str:
    """HTML text (element content or quoted attribute value) showing ``value`` literally."""
    return html.escape(_plain(value, limit), quote=True)


_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def _csv(value: Any, limit: int) -> Any:
    """A summary cell: text starting like a formula gets a leading ``'`` (OWASP's rule)."""
    if isinstance(value, (int, float)):
        return value
    text = _plain(value, limit)
    return "'" + text if text.startswith(_FORMULA_START) else text


# --------------------------------------------------------------------------- results.json


def _num(x: float) -> float:
    return float(round(float(x), 6))


def _fmt(x: float | None) -> str:
    if x is None or not isinstance(x, (int, float)) or not math.isfinite(x):
        return "" if x is None else str(x)
    return f"{x:.3g}"


def _score(x: float | None) -> str:
    """A score exactly as computed: ``5.225`` (not ``5.22``), ``6`` (not ``6.0``), ``0.333333``."""
    if x is None or not isinstance(x, (int, float)) or not math.isfinite(x):
        return "" if x is None else str(x)
    return f"{round(float(x), 6):.6f}".rstrip("0").rstrip(".")


def _error_cell(c: CaseResult) -> str:
    """The error column: the measured error, or what failed when it is missing, NaN or 0."""
    why = explain.error_text(c)
    return why if why else _fmt(c.error)


def _status_word(c: CaseResult) -> str:
    return _MARK.get(c.status, "failed" if c.status == "failed" else c.status.replace("_", " "))


def _case_line(c: CaseResult) -> str:
    mark = "PASS" if c.passed else ("TODO" if c.status == "not_implemented" else "FAIL")
    line = f"[{mark}] {_line(c.name, MAX_NAME)}: {_line(c.message, MAX_MESSAGE)}"
    why = explain.error_text(c)
    if why and why != explain.SEE_MESSAGE:  # the message is on this line already
        line += f" ({_line(why, MAX_MESSAGE)})"
    elif c.error is not None and c.tolerance is not None:
        line += f" (error {_fmt(c.error)}, tolerance {_fmt(c.tolerance)})"
    return line


def _same_failure(task: TaskResult) -> str:
    """The message every case of ``task`` failed with, when they all failed alike ("" if not)."""
    cases = task.cases
    if len(cases) < 2 or any(c.passed or c.status not in _ALIKE for c in cases):
        return ""
    messages = {c.message for c in cases}
    return cases[0].message if len(messages) == 1 else ""


_HIDDEN_ONLY = ("every visible case passes but a hidden one does not: the hidden cases test "
                "the same things on other inputs (often the special cases the hint names)")

_ALIKE = ("error", "missing", "crashed", "timeout", "exit", "grader_error")
_LOAD = "the submission failed to load"


def load_failure(result: SubmissionResult) -> str:
    """Why nothing could be graded, or "".

    Every case failed to run (status ``error`` or ``missing``), and either all
    with the same "failed to load" message or while the submission has
    :attr:`~autograder.grade.SubmissionResult.problems` (e.g. a syntax error):
    the cause is then said once, at the top, and the cases are not listed.
    """
    cases = [c for t in result.tasks for c in t.cases]
    if not cases or any(c.passed or c.status not in ("error", "missing") for c in cases):
        return ""
    messages = {c.message for c in cases}
    if len(messages) == 1 and cases[0].message.startswith(_LOAD):
        return cases[0].message
    return "; ".join(result.problems)


def _banner(result: SubmissionResult) -> list[str]:
    """Raw texts of the banner at the top: the problems, the load failure, the error."""
    out = list(result.problems)
    load = load_failure(result)
    if load:
        out.append("nothing could be graded because of the problem above" if result.problems
                   else f"nothing could be graded: {load}")
    if result.error:
        out.append(result.error)
    return out


_DROPPED = re.compile(r"\[\.\.\. \d+ more bytes of output dropped by the grader\]\s*$")


def _logs(task: TaskResult) -> list[tuple[str, str]]:
    """``(label, raw text)`` of the task's non-empty output streams.

    A stream the sandbox cut (it keeps :data:`MAX_CAPTURE` characters and
    appends its own marker) is labelled as cut, so the reader knows the end is missing.
    """
    out = []
    for label, text in (("stdout", task.stdout), ("stderr", task.stderr)):
        if not text.strip():
            continue
        if _DROPPED.search(text) or len(text) > MAX_LOG:
            label += f" (cut: only the first {MAX_CAPTURE} characters are kept)"
        out.append((label, text))
    return out


def _log_text(task: TaskResult) -> str:
    return "\n".join(f"{label}:\n{_block(text, MAX_LOG)}" for label, text in _logs(task))


def _test(task: TaskResult, visibility: str, load: str = "") -> dict | None:
    cases = [c for c in task.cases if c.visibility == visibility]
    if not cases:
        return None
    if load:  # said once at the top; one short line per case here
        lines = [f"[FAIL] {_line(c.name, MAX_NAME)}: not run (the submission failed to load, "
                 f"see the top)" for c in cases]
    else:
        lines = [_case_line(c) for c in cases]
    details = [f"{_line(c.name, MAX_NAME)}:\n{_block(c.details, MAX_TRACEBACK)}"
               for c in cases if c.details and visibility == "visible"]
    if task.not_implemented:
        lines = [f"{task.task}: not implemented"] + lines
    if task.message and not load:
        lines.append(f"note: {_line(task.message, MAX_MESSAGE)}")
    if task.mode:
        lines.append(f"(sandbox: {_line(task.mode, MAX_NAME)}, {task.wall_time:.2f} s)")
    if visibility == "visible":
        log = _log_text(task)
        if log:
            lines.append(log)
        if details and not load:
            lines.append("tracebacks:\n" + "\n".join(details[:2]))
    score = total_points(c.score for c in cases)
    max_score = total_points(c.points for c in cases)
    return {
        "name": _line(f"{task.task} ({visibility} cases)", MAX_NAME),
        "name_format": "text",
        "score": _num(score),
        "max_score": _num(max_score),
        "status": "passed" if all(c.passed for c in cases) else "failed",
        "output": "\n".join(lines),
        "output_format": "text",
        "visibility": visibility,
    }


def results_json(result: SubmissionResult) -> dict:
    """The Gradescope ``results.json`` of one submission, as a dict.

    Every ``output`` is declared ``"text"`` (Gradescope's default would
    interpret some HTML) and holds student text only through :func:`_line`
    after a label of ours, or through :func:`_block`: no student line can pass
    for a case line such as ``[PASS] ...``.
    """
    tests = []
    load = load_failure(result)
    for task in result.tasks:
        for visibility in ("visible", "hidden"):
            t = _test(task, visibility, load)
            if t is not None:
                tests.append(t)
    modes = sorted({t.mode for t in result.tasks if t.mode})
    output = (f"{result.assignment}: {_score(result.score)} / {_score(result.max_score)} points "
              f"({sum(t.passed for t in result.tasks)} of {len(result.tasks)} tasks fully "
              f"correct)")
    for p in result.problems:
        output += f"\nproblem: {_line(p, MAX_MESSAGE)}"
    if load:
        output += ("\nerror: nothing could be graded because of the problem above"
                   if result.problems else
                   f"\nerror: nothing could be graded: {_line(load, MAX_MESSAGE)}")
    if result.error:
        output += f"\nerror: {_line(result.error, MAX_MESSAGE)}"
    return {
        "score": _num(result.score),
        "max_score": _num(result.max_score),
        "execution_time": _num(result.execution_time),
        "output": output,
        "output_format": "text",
        "test_output_format": "text",
        "test_name_format": "text",
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": tests,
        "extra_data": {"assignment": _line(result.assignment, MAX_NAME),
                       "submission": _line(result.name, MAX_NAME),
                       "sandbox": _line(",".join(modes), MAX_NAME)},
    }


# --------------------------------------------------------------------------- figures


def _as_plot_array(value: Any) -> np.ndarray | None:
    if isinstance(value, tuple):
        floats = [v for v in value if isinstance(v, np.ndarray) and v.dtype.kind == "f"]
        value = floats[0] if floats else (value[0] if value else None)
    if isinstance(value, (int, float)):
        value = np.asarray([value], dtype=float)
    if not isinstance(value, np.ndarray) or value.dtype.kind not in "biuf" or value.size == 0:
        return None
    return np.asarray(value, dtype=float)


def _slice2d(a: np.ndarray) -> np.ndarray:
    if a.ndim >= 3 and a.shape[-1] <= 4 and a.ndim >= 3:
        a = a[..., 0]
    while a.ndim > 2:
        a = a[a.shape[0] // 2]
    return a


def figure_png(case: CaseResult, *, title: str = "", task: str = "") -> bytes | None:
    """A small PNG about a failing ``case``, or None.

    For the geometric comparators (``task`` names the task, or the kind is
    recognised from the values) the picture of :func:`autograder.explain.figure_png`:
    polylines over the grid, meshes side by side, images with a difference
    map, transforms as moved point clouds. Otherwise the student's output
    beside the reference.
    """
    png = explain.figure_png(case, task, title=title)
    if png:
        return png
    s = _as_plot_array(case.student)
    e = _as_plot_array(case.expected)
    if s is None or e is None:
        return None
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    image = (s.shape == e.shape and e.ndim >= 2 and e.shape[-1] > 4
             or s.shape == e.shape and e.ndim >= 3)
    if image:
        s2, e2 = _slice2d(s), _slice2d(e)
        fig = Figure(figsize=(7.5, 2.6), dpi=80)
        axes = fig.subplots(1, 3)
        finite = np.concatenate([v[np.isfinite(v)] for v in (s2, e2)] or [np.zeros(1)])
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        for ax, data, label in zip(axes, (s2, e2, s2 - e2), ("yours", "reference", "difference")):
            im = ax.imshow(data, vmin=None if label == "difference" else lo,
                           vmax=None if label == "difference" else hi, cmap="viridis")
            ax.set_title(label, fontsize=9)
            ax.set_xticks([])
            ax.set_yticks([])
            fig.colorbar(im, ax=ax, shrink=0.8)
    else:
        fig = Figure(figsize=(6.0, 2.6), dpi=80)
        ax = fig.subplots()
        n = 2000
        ax.plot(e.ravel()[:n], "o-", ms=3, lw=1, label="reference", color="0.5")
        ax.plot(s.ravel()[:n], "x", ms=4, label="yours", color="C3")
        ax.set_xlabel("element (flattened)")
        ax.legend(fontsize=8)
    fig.suptitle(title or case.name, fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png")
    finally:
        fig.clf()
    return buf.getvalue()


def _first_failing_figure(task: TaskResult, *, visible_only: bool = True) -> bytes | None:
    for c in task.cases:
        if not c.passed and (c.visibility == "visible" or not visible_only) and \
                c.student is not None:
            try:
                png = figure_png(c, title=f"{task.task}: {c.name}", task=task.task)
            except Exception:  # noqa: BLE001 - a figure is a bonus, never a failure
                png = None
            if png:
                return png
    return None


# --------------------------------------------------------------------------- one task

#: Failing visible cases described in detail per task (inputs, difference, reproducer).
MAX_EXPLAINED = 2


def _explanations(task: TaskResult) -> list[tuple[CaseResult, explain.Explanation]]:
    """Up to :data:`MAX_EXPLAINED` failing visible cases; of those that returned nothing
    (an exception, a crash) only the first, whose inputs and reproducer are what helps."""
    out = []
    without_value = 0
    for c in task.cases:
        if len(out) >= MAX_EXPLAINED:
            break
        if c.passed or c.visibility != "visible" or c.status in ("not_implemented", "missing"):
            continue
        if c.student is None:
            without_value += 1
            if without_value > 1:
                continue
        try:
            e = explain.explain_case(task.task, c)
        except Exception:  # noqa: BLE001 - a description is a bonus, never a failure
            e = None
        if e is not None:
            out.append((c, e))
    return out


def _detail_rows(e: explain.Explanation) -> list[tuple[str, str]]:
    """``(label, raw text)`` of one explanation, in the order shown."""
    rows = [(f"input {name}", text) for name, text in e.inputs]
    rows += [(label, text) for label, text in (("expected", e.expected), ("got", e.got),
                                                ("difference", e.difference),
                                                ("run it alone", e.reproducer)) if text]
    return rows


def _detail_text(e: explain.Explanation) -> str:
    return "\n".join(f"{label}: {_line(text, MAX_MESSAGE)}" for label, text in _detail_rows(e))


def _shown(task: TaskResult, visible_only: bool) -> tuple[list[CaseResult], list[CaseResult]]:
    """(cases listed one by one, hidden cases only counted)."""
    if not visible_only:
        return list(task.cases), []
    return ([c for c in task.cases if c.visibility == "visible"],
            [c for c in task.cases if c.visibility != "visible"])


def _hidden_count(hidden: list[CaseResult]) -> str:
    return f"{sum(c.passed for c in hidden)} of {len(hidden)} passed"


def task_text(task: TaskResult) -> str:
    """Plain-text table of one task (what ``check`` prints outside Jupyter)."""
    name = _line(task.task, MAX_NAME)
    if task.not_implemented:
        return f"{name}: not implemented (raise NotImplementedError is still there)"
    n = sum(c.passed for c in task.cases)
    rows = [("case", "result", "error", "tolerance", "message")]
    for c in task.cases:
        rows.append((_line(c.name, MAX_NAME), _status_word(c), _line(_error_cell(c), MAX_NAME),
                     _fmt(c.tolerance), _line(c.message, MAX_MESSAGE)))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = [f"{name}: {n}/{len(task.cases)} cases passed"
             + (f"  [sandbox: {_line(task.mode, MAX_NAME)}, {task.wall_time:.2f} s]"
                if task.mode else "")]
    for r in rows:
        lines.append("  " + "  ".join(r[i].ljust(widths[i]) for i in range(4)) + "  " + r[4])
    if not task.passed and task.hint:
        lines.append(f"hint: {_line(task.hint, MAX_MESSAGE)}")
    if task.message:
        lines.append(f"note: {_line(task.message, MAX_MESSAGE)}")
    for c, e in _explanations(task):
        lines.append(f"details of {_line(c.name, MAX_NAME)}:\n"
                     f"{_block(_detail_text(e), MAX_TRACEBACK)}")
    log = _log_text(task)
    if log:
        lines.append(log)
    for c in task.cases:
        if c.details:
            lines.append(f"traceback of {_line(c.name, MAX_NAME)}:\n"
                         f"{_block(c.details, MAX_TRACEBACK)}")
            break
    return "\n".join(lines)


_NOWRAP = ' style="white-space:nowrap"'  # a number in a cell stays on one line


def _png_tag(png: bytes, alt: str = "your output beside the reference") -> str:
    # The only attribute values built here: our text and a PNG we rendered.
    return (f'<img alt="{html.escape(alt, quote=True)}" '
            f'src="data:image/png;base64,{base64.b64encode(png).decode()}"/>')


def _detail_html(c: CaseResult, e: explain.Explanation) -> str:
    rows = "".join(f'<dt>{_h(label, MAX_NAME)}</dt><dd><code>{_h(text, MAX_MESSAGE)}'
                   f'</code></dd>' for label, text in _detail_rows(e))
    return (f'<div class="volvis-detail"><p>case <b>{_h(c.name, MAX_NAME)}</b> in detail:'
            f'</p><dl class="volvis-kv">{rows}</dl></div>')


def task_html(task: TaskResult, *, figures: bool = True, visible_only: bool = True,
              load: str = "", named: bool = True) -> str:
    """HTML table of one task, with a figure of one failing case when ``figures``.

    With ``visible_only`` (the pages meant for students) hidden cases are only
    counted ("hidden cases: 3 of 5 passed"): no names, no messages, no figures.
    ``load`` is the load failure already shown at the top of the page: the
    cases are then not listed again. ``named=False`` leaves the task's name
    out (a page whose heading already says it).
    """
    name = _h(task.task, MAX_NAME)
    if task.not_implemented:
        return (f'<div class="volvis-check"><b>{name}</b>: '
                f'<span style="color:#a60">not implemented</span> '
                f'(replace <code>raise NotImplementedError</code> with your code)</div>')
    listed, counted = _shown(task, visible_only)
    n = sum(c.passed for c in listed)
    colour = "#2a2" if n == len(listed) else "#c22"
    what = "visible cases" if counted else "cases"
    head = f'<span style="color:{colour}">{n}/{len(listed)} {what} passed</span>'
    if counted:
        col = "#2a2" if all(c.passed for c in counted) else "#c22"
        head += f'; <span style="color:{col}">hidden cases: {_hidden_count(counted)}</span>'
    out = [f'<div class="volvis-check"><p>{f"<b>{name}</b>: " if named else ""}{head}'
           + (f' <small>(sandbox: {_h(task.mode, MAX_NAME)}, {task.wall_time:.2f} s)</small>'
              if task.mode else "") + "</p>"]
    if load:
        out.append("<p>not graded: the submission failed to load (the cause is at the top "
                   "of the page)</p></div>")
        return "\n".join(out)
    alike = _same_failure(TaskResult(task=task.task, assignment=task.assignment,
                                     signature=task.signature, cases=listed))
    if task.passed:  # nothing to look at: the list is folded
        out.append(f"<details><summary>the {len(listed)} cases</summary>")
    out.append('<table><tr><th>case</th><th>result</th><th>error</th><th>tolerance</th>'
               '<th>message</th></tr>')
    for c in listed:
        col = "#2a2" if c.passed else "#c22"
        mark = "&#10003; passed" if c.passed else f"&#10007; {_h(_status_word(c), MAX_NAME)}"
        hid = " <i>(hidden)</i>" if c.visibility != "visible" else ""
        out.append(f'<tr><td>{_h(c.name, MAX_NAME)}{hid}</td>'
                   f'<td style="color:{col};white-space:nowrap">{mark}</td>'
                   f'<td{"" if " " in _error_cell(c) else _NOWRAP}>'
                   f'{_h(_error_cell(c), MAX_MESSAGE)}</td>'
                   f'<td>{_h(_fmt(c.tolerance), MAX_NAME)}</td>'
                   f'<td style="text-align:left">{_h(c.message, MAX_MESSAGE)}</td></tr>')
    out.append("</table>" + ("</details>" if task.passed else ""))
    if counted and listed and all(c.passed for c in listed) and not task.passed:
        out.append(f"<p>{_HIDDEN_ONLY}</p>")
    if not task.passed and task.hint and not (alike and listed[0].status == "missing"):
        out.append(f"<p><i>hint:</i> {_h(task.hint, MAX_MESSAGE)}</p>")
    if task.message:
        out.append(f"<p>{_h(task.message, MAX_MESSAGE)}</p>")
    for c in listed:
        if c.details:
            out.append(f"<details{' open' if alike else ''}><summary>traceback of "
                       f"{_h(c.name, MAX_NAME)}</summary>"
                       f"<pre>{_h(c.details, MAX_TRACEBACK)}</pre></details>")
            break
    for c, e in _explanations(task):
        out.append(_detail_html(c, e))
    for label, text in _logs(task):
        out.append(f"<p>{label}:</p><pre>{_h(text, MAX_LOG)}</pre>")
    if figures and not task.passed:
        png = _first_failing_figure(task, visible_only=visible_only)
        if png:
            out.append(_png_tag(png))
    out.append("</div>")
    return "\n".join(out)


# --------------------------------------------------------------------------- feedback files


def feedback_markdown(result: SubmissionResult) -> str:
    """Feedback of one submission as Markdown (figures are in the HTML version).

    Student text is inline-escaped (:func:`_md`) or an indented code block
    (:func:`_block`), so the only score line and table rows are ours. Hidden
    cases are only counted; a load failure is said once, at the top.
    """
    lines = [f"# {_md(result.assignment, MAX_NAME)}: {_md(result.name, MAX_NAME)}", "",
             f"**Score: {_score(result.score)} / {_score(result.max_score)}**", ""]
    for p in _banner(result):
        lines.append(f"> {_md(p, MAX_MESSAGE)}")
    load = load_failure(result)
    for task in result.tasks:
        lines += ["", f"## {_md(task.task, MAX_NAME)} — {_score(task.score)} / "
                      f"{_score(task.max_score)}", "", _md_code(task.signature, MAX_MESSAGE), ""]
        if task.not_implemented:
            lines.append("not implemented")
            continue
        if load:
            lines.append("not graded: the submission failed to load (the cause is at the top)")
            continue
        listed, counted = _shown(task, True)
        alike = _same_failure(TaskResult(task=task.task, assignment=task.assignment,
                                         signature=task.signature, cases=listed))
        lines.append("| case | visibility | result | error | tolerance | message |")
        lines.append("|---|---|---|---:|---:|---|")
        for c in listed:
            cells = [_md(c.name, MAX_NAME), _md(c.visibility, MAX_NAME),
                     _md(_status_word(c), MAX_NAME), _md(_error_cell(c), MAX_MESSAGE),
                     _md(_fmt(c.tolerance), MAX_NAME), _md(c.message, MAX_MESSAGE)]
            lines.append("| " + " | ".join(cells) + " |")
        if counted:
            lines.append(f"| hidden cases | hidden | {_hidden_count(counted)} | | | |")
        if counted and listed and all(c.passed for c in listed) and not task.passed:
            lines += ["", _md(_HIDDEN_ONLY, MAX_MESSAGE)]
        if task.message:
            lines += ["", _md(task.message, MAX_MESSAGE)]
        if not task.passed and task.hint and not (alike and listed[0].status == "missing"):
            lines += ["", f"*hint:* {_md(task.hint, MAX_MESSAGE)}"]
        for c, e in _explanations(task):
            lines += ["", f"Details of {_md(c.name, MAX_NAME)}:", "",
                      _block(_detail_text(e), MAX_TRACEBACK)]
        for c in listed:
            if c.details:
                lines += ["", f"Traceback of {_md(c.name, MAX_NAME)}:", "",
                          _block(c.details, MAX_TRACEBACK)]
                break
        for label, text in _logs(task):
            lines += ["", f"{label}:", "", _block(text, MAX_LOG)]
    return "\n".join(lines) + "\n"


_STYLE = ("body{font-family:sans-serif;max-width:60em;margin:auto}"
          "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px}"
          ".volvis-banner{border:2px solid #c22;background:#fee;padding:0.5em 1em}"
          ".volvis-kv{display:grid;grid-template-columns:max-content auto;gap:3px 12px;"
          "margin:0 0 0 1em}.volvis-kv dt{text-align:right;color:#555;white-space:nowrap}"
          ".volvis-kv dd{margin:0}.volvis-detail{margin:0.8em 0}"
          "img{max-width:100%}pre{white-space:pre-wrap}")


def feedback_html(result: SubmissionResult, *, instructor: bool = False) -> str:
    """Feedback of one submission as a standalone HTML page with embedded figures.

    The student's page (the default) counts the hidden cases only; with
    ``instructor`` every case is listed, hidden ones with their messages,
    errors, tracebacks and figures (never their inputs).
    """
    title = "instructor view: " if instructor else ""
    body = [f"<h1>{title}{_h(result.assignment, MAX_NAME)}: {_h(result.name, MAX_NAME)}</h1>",
            f"<p><b>Score: {_score(result.score)} / {_score(result.max_score)}</b> "
            f"({sum(t.passed for t in result.tasks)} of {len(result.tasks)} tasks fully "
            f"correct)</p>"]
    banner = _banner(result)
    if banner:
        body.append('<div class="volvis-banner">'
                    + "".join(f"<p><i>{_h(p, MAX_MESSAGE)}</i></p>" for p in banner))
        load = load_failure(result)
        details = next((c.details for t in result.tasks for c in t.cases if c.details), "")
        if load and details:
            body.append(f"<pre>{_h(details, MAX_TRACEBACK)}</pre>")
        body.append("</div>")
    load = load_failure(result)
    for task in result.tasks:
        body.append(f"<h2 id=\"task-{_h(task.task, MAX_NAME)}\">{_h(task.task, MAX_NAME)} "
                    f"&mdash; {_score(task.score)} / "
                    f"{_score(task.max_score)}</h2>"
                    f"<p><code>{_h(task.signature, MAX_MESSAGE)}</code></p>")
        body.append(task_html(task, figures=True, visible_only=not instructor, load=load,
                              named=False))
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'>"
            f"<title>{title}{_h(result.name, MAX_NAME)}</title><style>{_STYLE}</style></head>"
            f"<body>{''.join(body)}</body></html>\n")


def instructor_html(result: SubmissionResult) -> str:
    """The instructor's page: :func:`feedback_html` with the hidden cases in full."""
    return feedback_html(result, instructor=True)


def write_reports(result: SubmissionResult, directory: str | Path, *,
                  instructor: bool = True) -> Path:
    """Write ``results.json``, ``feedback.md`` and ``feedback.html`` into ``directory``.

    With ``instructor`` (the default) also ``feedback-instructor.html``, the
    page with the hidden cases' details, which is not for the student.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    write_atomic(directory / "results.json",
                json.dumps(_finite(results_json(result)), indent=2, allow_nan=False) + "\n")
    write_atomic(directory / "feedback.md", feedback_markdown(result))
    write_atomic(directory / "feedback.html", feedback_html(result))
    if instructor:
        write_atomic(directory / "feedback-instructor.html", instructor_html(result))
    return directory / "results.json"


def _finite(obj):
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    return obj


def write_summary(results: Sequence[SubmissionResult], path: str | Path,
                  names: Sequence[str] | None = None) -> Path:
    """The class summary: one row per submission, one column per task.

    ``names`` (default: each result's name) label the rows; the command line
    passes the output folder names, so two files with the same stem in
    different folders stay apart. Every text cell goes through :func:`_csv`
    (no formulas) and the csv module (quoting of commas, quotes, newlines).
    """
    path = Path(path)
    names = [r.name for r in results] if names is None else list(names)
    tasks: list[str] = []
    for r in results:
        for t in r.tasks:
            if t.task not in tasks:
                tasks.append(t.task)
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow([_csv(h, MAX_NAME) for h in
                     ["submission", "score", "max_score", *tasks, "execution_time", "problems"]])
    for name, r in zip(names, results):
        by_task = {t.task: t for t in r.tasks}
        writer.writerow([_csv(name, MAX_NAME), _num(r.score), _num(r.max_score),
                         *[_num(by_task[t].score) if t in by_task else "" for t in tasks],
                         _num(r.execution_time), _csv("; ".join(r.problems), MAX_MESSAGE)])
    write_atomic(path, buf.getvalue())
    return path


def unique_stems(paths: Iterable[str | Path]) -> list[str]:
    """Output directory names: the file stems, made unique with ``-2``, ``-3``...

    A stem of dots only (``...py`` has the stem ``..``) would name the output
    folder itself or its parent, so it becomes ``submission``.
    """
    seen: dict[str, int] = {}
    out = []
    for p in paths:
        stem = Path(p).stem
        if not stem.strip("."):
            stem = "submission"
        stem = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in stem)
        k = seen.get(stem, 0) + 1
        seen[stem] = k
        out.append(stem if k == 1 else f"{stem}-{k}")
    return out
