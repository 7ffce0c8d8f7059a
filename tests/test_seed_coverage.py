"""docs/seed-coverage.md stays true: every row points at a lesson cell that teaches it.

Each row of the table names a lesson notebook, a cell index and a phrase in backticks
that the cell must contain, and (where one exists) the assignment task that grades it.
The test opens the source notebook and the assignment, so a row cannot point at a cell
that moved or a task that was renamed.
"""

import importlib
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "seed-coverage.md"
ROW = re.compile(r"^\|\s*(?P<n>\d+)\s*\|(?P<item>[^|]+)\|"
                 r"\s*(?P<lesson>\d\d)\s*\|\s*(?P<cell>\d+)\s*\|"
                 r"\s*`(?P<phrase>[^`]+)`\s*\|(?P<task>[^|]*)\|\s*$")


def _rows():
    rows = [m.groupdict() for line in DOC.read_text().splitlines() if (m := ROW.match(line))]
    assert len(rows) >= 25, f"docs/seed-coverage.md has only {len(rows)} rows"
    return rows


def _lesson(number):
    (path,) = (ROOT / "lessons" / "source").glob(f"{number}_*.ipynb")
    return json.loads(path.read_text())


@pytest.mark.parametrize("row", _rows(), ids=lambda r: f"{r['n']}-{r['item'].strip()[:30]}")
def test_row_points_at_the_cell_that_teaches_it(row):
    cells = _lesson(row["lesson"])["cells"]
    index = int(row["cell"])
    assert index < len(cells), f"lesson {row['lesson']} has {len(cells)} cells"
    text = "".join(cells[index]["source"])
    assert row["phrase"].lower() in text.lower(), (
        f"lesson {row['lesson']} cell {index} does not contain {row['phrase']!r}")


@pytest.mark.parametrize("row", [r for r in _rows() if r["task"].strip() not in ("", "—")],
                         ids=lambda r: f"{r['n']}-{r['task'].strip()[:30]}")
def test_grading_task_exists(row):
    assignment, _, task = row["task"].strip().strip("`").partition(":")
    module = importlib.import_module(f"autograder.assignments.{assignment.replace('-', '_')}")
    names = {t.name for t in module.ASSIGNMENT.tasks}
    assert task.strip() in names, f"{assignment} has no task {task!r} (it has {sorted(names)})"


def test_rows_are_numbered_in_order():
    numbers = [int(r["n"]) for r in _rows()]
    assert numbers == list(range(1, len(numbers) + 1))
