"""``python -m benchmarks.counted``: instructions of each timed call, in two trees.

Two toy trees (as in ``test_bench_paired``) run the same topics under
callgrind. The truths do not come from the tool: the anchor runs the same code
in both trees, so its count must not move; twice the work is about twice the
instructions; a loop in Python costs more instructions than ``sum(range())``.
"""

import shutil
from pathlib import Path

import pytest
from bench_toys import AFTER, BEFORE, NEW_API, toy, tree

from benchmarks import counted

# a row timed in a fresh child process, as bench_scaling and bench_poisson_octree do
CHILD = """
import json, subprocess, sys
from benchmarks._harness import Row, child_command, child_timing

N = 200_000
CODE = (
    "import json, sys, volvis_ref; from benchmarks._harness import count_in_child; "
    "fn = (lambda: volvis_ref.work({n})) if sys.argv[1] == 'ours' else (lambda: sum(range({n}))); "
    "fn(); print(json.dumps(count_in_child(fn)))"
)


def _child(impl):
    out = subprocess.run(child_command([sys.executable, "-c", CODE.format(n=N), impl]),
                         capture_output=True, text=True, check=True)
    return child_timing(1.0, (1.0,), json.loads(out.stdout.splitlines()[-1]))


def run(quick=False):
    return [Row("child", "sum in a child process", "plain Python", _child("ours"),
                _child("anchor"))]
"""


def _can_count() -> bool:
    return (shutil.which("valgrind") is not None and shutil.which("cc") is not None
            and Path("/usr/include/valgrind/callgrind.h").exists())


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    if not _can_count():
        pytest.skip("needs valgrind, its callgrind.h and a C compiler")
    base = tmp_path_factory.mktemp("counted")
    topics = {"toy": toy(200_000), "new_api": NEW_API, "child": CHILD}
    trees = {"after": tree(base / "after", AFTER, topics),
             "before": tree(base / "before", BEFORE, topics)}
    work = base / "work"
    work.mkdir()
    results = counted.drive(trees, ["new_api", "toy", "child"], workdir=work)
    return {(r["topic"], r["problem"], r["anchor"]): r for r in counted.compare(results)}


def test_the_same_code_counts_the_same_in_both_trees(table):
    row = table["toy", "sum", "plain Python"]
    assert row["how"] == "counted"
    assert abs(row["anchor change"]) < 0.01


def test_a_cheaper_loop_counts_fewer_instructions(table):
    row = table["toy", "sum", "plain Python"]
    assert row["before"] > 0 and row["after"] > 0
    assert row["change"] < -0.3  # sum(range()) against a loop of bytecodes


def test_twice_the_work_is_about_twice_the_count(table):
    row = table["toy", "sum", "ours on twice the work"]
    # the 'anchor' of this row is ours on 2N
    for side in ("before", "after"):
        assert row[f"anchor {side}"] / row[side] == pytest.approx(2.0, rel=0.05)


def test_a_call_in_a_child_process_is_counted_there(table):
    row = table["child", "sum in a child process", "plain Python"]
    assert row["how"] == "counted"
    assert abs(row["anchor change"]) < 0.01
    assert row["change"] < -0.3


def test_a_row_the_benchmark_times_itself_is_not_counted(table):
    assert table["toy", "budget", "a fixed budget"]["how"] == "own timing, not counted"


def test_a_topic_the_old_tree_cannot_run_is_reported(table):
    failed = [r for r in table.values() if r["topic"] == "new_api"]
    assert any(r["how"].startswith("before failed: AttributeError") for r in failed)


def test_read_dump_takes_the_totals_line(tmp_path):
    dump = tmp_path / "cg.1"
    dump.write_text("version: 1\ncreator: callgrind\nevents: Ir\nfn=x\n0 5\ntotals: 1234\n")
    assert counted.read_dump(dump) == 1234
    (tmp_path / "cg.2").write_text("events: Ir\n")
    with pytest.raises(ValueError, match="no totals"):
        counted.read_dump(tmp_path / "cg.2")
