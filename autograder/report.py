"""Reports: Gradescope's ``results.json``, feedback in Markdown and HTML, the class summary.

Gradescope's format (https://gradescope-autograders.readthedocs.io, "Autograder
specifications"): a top-level ``score`` and ``execution_time`` and a list of
``tests``, each with ``name``, ``score``, ``max_score``, ``status``
(``"passed"``/``"failed"``), ``output`` and ``visibility``. Every task gives
one test for its visible cases and one for its hidden cases (``visibility``
``"visible"`` and ``"hidden"``), so a student sees the hidden part's score only
when the instructor publishes it.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
import os
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from autograder.grade import CaseResult, SubmissionResult, TaskResult, total_points

__all__ = ["results_json", "feedback_markdown", "feedback_html", "task_text", "task_html",
           "figure_png", "write_reports", "write_summary"]

MAX_LOG = 2000
_MARK = {"passed": "passed", "not_implemented": "not implemented"}


def _num(x: float) -> float:
    return float(round(float(x), 6))


def _fmt(x: float | None) -> str:
    if x is None or not isinstance(x, (int, float)) or not math.isfinite(x):
        return "" if x is None else str(x)
    return f"{x:.3g}"


def _status_word(c: CaseResult) -> str:
    return _MARK.get(c.status, "failed" if c.status == "failed" else c.status.replace("_", " "))


def _case_line(c: CaseResult) -> str:
    mark = "PASS" if c.passed else ("TODO" if c.status == "not_implemented" else "FAIL")
    line = f"[{mark}] {c.name}: {c.message}"
    if c.error is not None and c.tolerance is not None:
        line += f" (error {_fmt(c.error)}, tolerance {_fmt(c.tolerance)})"
    return line


def _log(task: TaskResult) -> str:
    parts = []
    if task.stdout.strip():
        parts.append("stdout:\n" + task.stdout[:MAX_LOG])
    if task.stderr.strip():
        parts.append("stderr:\n" + task.stderr[:MAX_LOG])
    return "\n".join(parts)


def _test(task: TaskResult, visibility: str) -> dict | None:
    cases = [c for c in task.cases if c.visibility == visibility]
    if not cases:
        return None
    lines = [_case_line(c) for c in cases]
    details = [f"{c.name}:\n{c.details}" for c in cases if c.details and visibility == "visible"]
    if task.not_implemented:
        lines = [f"{task.task}: not implemented"] + lines
    if task.message:
        lines.append(task.message)
    if task.mode:
        lines.append(f"(sandbox: {task.mode}, {task.wall_time:.2f} s)")
    if visibility == "visible":
        log = _log(task)
        if log:
            lines.append(log)
        if details:
            lines.append("tracebacks:\n" + "\n".join(details[:2]))
    score = total_points(c.score for c in cases)
    max_score = total_points(c.points for c in cases)
    return {
        "name": f"{task.task} ({visibility} cases)",
        "score": _num(score),
        "max_score": _num(max_score),
        "status": "passed" if all(c.passed for c in cases) else "failed",
        "output": "\n".join(lines),
        "visibility": visibility,
    }


def results_json(result: SubmissionResult) -> dict:
    """The Gradescope ``results.json`` of one submission, as a dict."""
    tests = []
    for task in result.tasks:
        for visibility in ("visible", "hidden"):
            t = _test(task, visibility)
            if t is not None:
                tests.append(t)
    modes = sorted({t.mode for t in result.tasks if t.mode})
    output = (f"{result.assignment}: {_fmt(result.score)} / {_fmt(result.max_score)} points "
              f"({sum(t.passed for t in result.tasks)} of {len(result.tasks)} tasks fully "
              f"correct)")
    if result.problems:
        output += "\n" + "\n".join(result.problems)
    if result.error:
        output += "\n" + result.error
    return {
        "score": _num(result.score),
        "max_score": _num(result.max_score),
        "execution_time": _num(result.execution_time),
        "output": output,
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": tests,
        "extra_data": {"assignment": result.assignment, "submission": result.name,
                       "sandbox": ",".join(modes)},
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


def figure_png(case: CaseResult, *, title: str = "") -> bytes | None:
    """A small PNG of the student's output beside the reference for ``case``, or None."""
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
    fig.savefig(buf, format="png")
    return buf.getvalue()


def _first_failing_figure(task: TaskResult, *, visible_only: bool = True) -> bytes | None:
    for c in task.cases:
        if not c.passed and (c.visibility == "visible" or not visible_only) and \
                c.student is not None:
            try:
                png = figure_png(c, title=f"{task.task}: {c.name}")
            except Exception:  # noqa: BLE001 - a figure is a bonus, never a failure
                png = None
            if png:
                return png
    return None


# --------------------------------------------------------------------------- one task


def task_text(task: TaskResult) -> str:
    """Plain-text table of one task (what ``check`` prints outside Jupyter)."""
    if task.not_implemented:
        return f"{task.task}: not implemented (raise NotImplementedError is still there)"
    n = sum(c.passed for c in task.cases)
    rows = [("case", "result", "error", "tolerance", "message")]
    for c in task.cases:
        rows.append((c.name, _status_word(c), _fmt(c.error), _fmt(c.tolerance), c.message))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = [f"{task.task}: {n}/{len(task.cases)} cases passed"
             + (f"  [sandbox: {task.mode}, {task.wall_time:.2f} s]" if task.mode else "")]
    for r in rows:
        lines.append("  " + "  ".join(r[i].ljust(widths[i]) for i in range(4)) + "  " + r[4])
    if not task.passed and task.hint:
        lines.append(f"hint: {task.hint}")
    if task.message:
        lines.append(task.message)
    log = _log(task)
    if log:
        lines.append(log)
    for c in task.cases:
        if c.details:
            lines.append(f"traceback of {c.name!r}:\n{c.details}")
            break
    return "\n".join(lines)


def _png_tag(png: bytes) -> str:
    return (f'<img alt="your output beside the reference" '
            f'src="data:image/png;base64,{base64.b64encode(png).decode()}"/>')


def task_html(task: TaskResult, *, figures: bool = True, visible_only: bool = True) -> str:
    """HTML table of one task, with a figure of one failing case when ``figures``."""
    esc = html.escape
    if task.not_implemented:
        return (f'<div class="volvis-check"><b>{esc(task.task)}</b>: '
                f'<span style="color:#a60">not implemented</span> '
                f'(replace <code>raise NotImplementedError</code> with your code)</div>')
    n = sum(c.passed for c in task.cases)
    colour = "#2a2" if n == len(task.cases) else "#c22"
    out = [f'<div class="volvis-check"><p><b>{esc(task.task)}</b>: '
           f'<span style="color:{colour}">{n}/{len(task.cases)} cases passed</span>'
           + (f' <small>(sandbox: {esc(task.mode)}, {task.wall_time:.2f} s)</small>'
              if task.mode else "") + "</p>",
           '<table><tr><th>case</th><th>result</th><th>error</th><th>tolerance</th>'
           '<th>message</th></tr>']
    for c in task.cases:
        col = "#2a2" if c.passed else "#c22"
        mark = "&#10003; passed" if c.passed else f"&#10007; {esc(_status_word(c))}"
        out.append(f'<tr><td>{esc(c.name)}</td><td style="color:{col}">{mark}</td>'
                   f'<td>{esc(_fmt(c.error))}</td><td>{esc(_fmt(c.tolerance))}</td>'
                   f'<td style="text-align:left">{esc(c.message)}</td></tr>')
    out.append("</table>")
    if not task.passed and task.hint:
        out.append(f"<p><i>hint:</i> {esc(task.hint)}</p>")
    if task.message:
        out.append(f"<p>{esc(task.message)}</p>")
    log = _log(task)
    if log:
        out.append(f"<pre>{esc(log)}</pre>")
    for c in task.cases:
        if c.details and (c.visibility == "visible" or not visible_only):
            out.append(f"<details><summary>traceback of {esc(c.name)}</summary>"
                       f"<pre>{esc(c.details)}</pre></details>")
            break
    if figures and not task.passed:
        png = _first_failing_figure(task, visible_only=visible_only)
        if png:
            out.append(_png_tag(png))
    out.append("</div>")
    return "\n".join(out)


# --------------------------------------------------------------------------- feedback files


def feedback_markdown(result: SubmissionResult) -> str:
    """Feedback of one submission as Markdown (figures are in the HTML version)."""
    lines = [f"# {result.assignment}: {result.name}", "",
             f"**Score: {_fmt(result.score)} / {_fmt(result.max_score)}**", ""]
    for p in result.problems:
        lines.append(f"> {p}")
    if result.error:
        lines.append(f"> {result.error}")
    for task in result.tasks:
        lines += ["", f"## {task.task} — {_fmt(task.score)} / {_fmt(task.max_score)}", "",
                  f"`{task.signature}`", ""]
        if task.not_implemented:
            lines.append("not implemented")
            continue
        lines.append("| case | visibility | result | error | tolerance | message |")
        lines.append("|---|---|---|---:|---:|---|")
        for c in task.cases:
            msg = c.message.replace("|", "\\|").replace("\n", " ")
            lines.append(f"| {c.name} | {c.visibility} | {_status_word(c)} | {_fmt(c.error)} | "
                         f"{_fmt(c.tolerance)} | {msg} |")
        if task.message:
            lines += ["", task.message]
        if not task.passed and task.hint:
            lines += ["", f"*hint:* {task.hint}"]
        log = _log(task)
        if log:
            lines += ["", "```", log, "```"]
    return "\n".join(lines) + "\n"


def feedback_html(result: SubmissionResult) -> str:
    """Feedback of one submission as a standalone HTML page with embedded figures."""
    esc = html.escape
    body = [f"<h1>{esc(result.assignment)}: {esc(result.name)}</h1>",
            f"<p><b>Score: {_fmt(result.score)} / {_fmt(result.max_score)}</b></p>"]
    for p in [*result.problems, *([result.error] if result.error else [])]:
        body.append(f"<p><i>{esc(p)}</i></p>")
    for task in result.tasks:
        body.append(f"<h2>{esc(task.task)} &mdash; {_fmt(task.score)} / {_fmt(task.max_score)}"
                    f"</h2><p><code>{esc(task.signature)}</code></p>")
        body.append(task_html(task, figures=True))
    style = ("body{font-family:sans-serif;max-width:60em;margin:auto}"
             "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{esc(result.name)}"
            f"</title><style>{style}</style></head><body>{''.join(body)}</body></html>\n")


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def write_reports(result: SubmissionResult, directory: str | Path) -> Path:
    """Write ``results.json``, ``feedback.md`` and ``feedback.html`` into ``directory``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    _write_text(directory / "results.json",
                json.dumps(_finite(results_json(result)), indent=2, allow_nan=False) + "\n")
    _write_text(directory / "feedback.md", feedback_markdown(result))
    _write_text(directory / "feedback.html", feedback_html(result))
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
    different folders stay apart.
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
    writer.writerow(["submission", "score", "max_score", *tasks, "execution_time", "problems"])
    for name, r in zip(names, results):
        by_task = {t.task: t for t in r.tasks}
        writer.writerow([name, _num(r.score), _num(r.max_score),
                         *[_num(by_task[t].score) if t in by_task else "" for t in tasks],
                         _num(r.execution_time), "; ".join(r.problems)])
    _write_text(path, buf.getvalue())
    return path


def unique_stems(paths: Iterable[str | Path]) -> list[str]:
    """Output directory names: the file stems, made unique with ``-2``, ``-3``..."""
    seen: dict[str, int] = {}
    out = []
    for p in paths:
        stem = Path(p).stem or "submission"
        stem = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in stem)
        k = seen.get(stem, 0) + 1
        seen[stem] = k
        out.append(stem if k == 1 else f"{stem}-{k}")
    return out
