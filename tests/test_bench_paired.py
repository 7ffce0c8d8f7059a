"""``python -m benchmarks.paired``: two trees take turns at every timed call.

Two toy trees, each with its own ``volvis_ref`` and the real ``benchmarks``
harness, run the same topics; nothing here depends on how fast anything is.
"""

import pytest
from bench_toys import AFTER, BEFORE, NEW_API, toy, tree

from benchmarks import paired


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    base = tmp_path_factory.mktemp("paired")
    topics = {"toy": toy(20_000), "new_api": NEW_API}
    trees = {"after": tree(base / "after", AFTER, topics),
             "before": tree(base / "before", BEFORE, topics)}
    work = base / "work"
    work.mkdir()
    return paired.drive(trees, ["new_api", "toy"], workdir=work, min_repeat=4)


def _row(table, problem, anchor):
    (row,) = [r for r in table if r["problem"] == problem and r["anchor"] == anchor]
    return row


def test_a_topic_one_tree_cannot_run_is_reported_and_the_next_is_paired_again(results):
    table = paired.compare(results)
    failed = [r for r in table if r["how"].startswith("before failed")]
    assert len(failed) == 1 and "new_api" in failed[0]["how"]
    assert _row(table, "call", "itself")["how"] == "only after"
    # new_api's one timing ran alone; the toy topic's three calls took turns
    assert results["paired_calls"] == 3


def test_every_call_taken_in_turns_has_the_rounds_asked_for(results):
    for side in paired.SIDES:
        points = results[side]["points"]
        assert len(points) == 3
        assert [sorted(p) for p in points] == [["'fn'"], ["'fn'"], ["'one'", "('two', 2)"]]
        assert all(len(v["runs"]) == 4 for p in points for v in p.values())


def test_an_anchor_outside_volvis_gets_a_spread_and_one_inside_does_not(results):
    table = paired.compare(results)
    plain = _row(table, "sum", "plain Python")
    assert plain["how"] == "in turns" and "anchor spread" in plain
    mine = _row(table, "sum", "ours on twice the work")
    assert mine["how"] == "in turns, anchor is volvis code" and "anchor spread" not in mine
    for row in (plain, mine):
        assert row["before"] > 0 and row["after"] > 0
        assert row["change"] == pytest.approx(row["after"] / row["before"] - 1.0)


def test_a_row_that_times_itself_is_compared_as_measured(results):
    row = _row(paired.compare(results), "budget", "a fixed budget")
    assert row["how"] == "own timing, one tree after the other"
    assert row["before"] == row["after"] == 0.5 and row["change"] == 0.0


def test_the_table_has_one_line_per_row(results):
    text = paired.format_compare(paired.compare(results), "REV")
    body = [ln for ln in text.splitlines() if ln.startswith("| toy ")]
    assert len(body) == 3


def test_a_revision_that_is_not_a_commit_is_refused(tmp_path):
    with pytest.raises(SystemExit, match="not a commit"):
        paired.baseline("no-such-revision-anywhere", cache=tmp_path)


def test_several_pairs_give_each_row_its_median_and_range():
    def table(change):
        return [{"topic": "t", "problem": "p", "anchor": "a", "how": "in turns",
                 "before": 1.0, "after": 1.0 + change, "ours": 1.0 + change, "change": change},
                {"topic": "t", "problem": "q", "anchor": "a", "how": "own timing, one tree "
                 "after the other", "before": 2.0, "after": 2.0, "change": 0.0}]

    rows = paired.combine([table(0.10), table(-0.02), table(0.01)])
    assert len(rows) == 2
    assert rows[0]["change"] == pytest.approx(0.01) and rows[0]["range"] == (-0.02, 0.10)
    assert rows[0]["how"] == "in turns; 3 of 3 pairs"
    assert rows[1]["change"] == 0.0
    text = paired.format_compare(rows, "REV")
    assert "change -2.0% to +10.0%" in text
    assert paired.combine([table(0.5)]) == table(0.5)
