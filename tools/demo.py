"""The README's main job: run every lesson headless and grade the examples.

Executes each ``lessons/source/NN_topic.ipynb`` top to bottom in a fresh
kernel, writes ``build/lessons/NN_topic.html`` (figures embedded), then grades
every example submission under ``examples/`` with ``volvis-grade`` into
``build/grades/`` and prints the scores. Exits non-zero if a lesson fails.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "build"


def run_lessons() -> list[tuple[str, float, str]]:
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError
    from nbconvert import HTMLExporter

    out_dir = BUILD / "lessons"
    out_dir.mkdir(parents=True, exist_ok=True)
    exporter = HTMLExporter()
    results = []
    for path in sorted((ROOT / "lessons" / "source").glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        client = NotebookClient(nb, timeout=600, kernel_name="python3",
                                resources={"metadata": {"path": str(path.parent)}})
        t0 = time.perf_counter()
        status = "ok"
        try:
            # the kernel's own log lines (a TCP transport warning, an interrupt at
            # shutdown) would be mixed into the listing; errors in cells still come back
            # through the messaging protocol, and a dead kernel raises DeadKernelError
            client.execute(stderr=subprocess.DEVNULL)
        except CellExecutionError as exc:
            status = "FAILED: " + str(exc).strip().splitlines()[-1][:200]
        elapsed = time.perf_counter() - t0
        html, _ = exporter.from_notebook_node(nb)
        target = out_dir / (path.stem + ".html")
        target.write_text(html, encoding="utf-8")
        results.append((path.stem, elapsed, status))
        print(f"  {path.stem:<28} {elapsed:6.1f} s  {status}", flush=True)
    return results


def grade_examples() -> list[tuple[str, str, float, float]]:
    examples = ROOT / "examples"
    rows = []
    if not examples.is_dir():
        return rows
    grader = Path(sys.executable).with_name("volvis-grade")
    # a course secret of the demo's own (a real course keeps one outside the
    # repository: volvis-grade secret init PATH); made once, mode 0600
    secret = BUILD / "demo-course-secret"
    if not secret.exists():
        BUILD.mkdir(parents=True, exist_ok=True)
        subprocess.run([str(grader), "secret", "init", str(secret)], check=True,
                       stdout=subprocess.DEVNULL)
    from autograder import sandbox

    options = ["--secret", str(secret)]
    if sandbox.available_mode() == "rlimits":
        options.append("--allow-weak-sandbox")  # the examples are the course's own code
    for folder in sorted(p for p in examples.iterdir() if p.is_dir()):
        files = sorted(f for f in folder.iterdir() if f.suffix in (".py", ".ipynb"))
        if not files:
            continue
        out = BUILD / "grades" / folder.name
        subprocess.run([str(grader), *map(str, files), "--assignment", folder.name,
                        "--out", str(out), "--quiet", *options], check=True)
        for f in files:
            res = json.loads((out / f.stem / "results.json").read_text())
            max_score = sum(t.get("max_score", 0) for t in res.get("tests", []))
            rows.append((folder.name, f.name, res["score"], max_score))
    return rows


def main() -> int:
    os.environ.setdefault("MPLBACKEND", "Agg")
    os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
    print("Running the lessons headless:", flush=True)
    lessons = run_lessons()
    print("\nGrading the example submissions:", flush=True)
    grades = grade_examples()
    for assignment, name, score, max_score in grades:
        print(f"  {assignment:<20} {name:<16} {score:6.1f} / {max_score:g}")
    print(f"\nLessons as HTML: {BUILD / 'lessons'}/")
    if grades:
        print(f"Feedback and results.json per submission: {BUILD / 'grades'}/")
    failed = [name for name, _, status in lessons if status != "ok"]
    if failed:
        print(f"\nLessons that failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
