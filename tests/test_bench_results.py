"""``python -m benchmarks TOPIC --write`` replaces that topic's rows and keeps the others."""

from benchmarks.__main__ import merge_results

HEAD = "| topic | problem | anchor |\n|---|---|---|"
PREVIOUS = f"""# Benchmark results

Machine: old
Measured: a 2026-01-01; b 2026-01-02

{HEAD}
| a | a1 | x |
| a | a2 | x |
| b | b1 | x |

## Run-to-run variance

| row | ratios |
|---|---|
| a1 | 0.1 |
"""


def test_only_the_topics_run_are_replaced():
    out = merge_results(PREVIOUS, f"{HEAD}\n| b | b-new | y |\n| c | c1 | y |", ["b", "c"],
                        "new", "2026-02-02")
    table = [ln for ln in out.splitlines() if ln.startswith("| ")]
    assert table[:6] == ["| topic | problem | anchor |", "| a | a1 | x |", "| a | a2 | x |",
                         "| b | b-new | y |", "| c | c1 | y |", "| row | ratios |"]
    assert "Measured: a 2026-01-01; b 2026-02-02; c 2026-02-02" in out
    assert "Machine: new" in out
    assert out.count("## Run-to-run variance") == 1 and "| a1 | 0.1 |" in out


def test_a_topic_that_gives_no_rows_loses_its_old_ones():
    out = merge_results(PREVIOUS, HEAD, ["a"], "new", "2026-02-02")
    assert "| a | a1" not in out and "| b | b1 | x |" in out


def test_first_write_and_old_single_date():
    out = merge_results("", f"{HEAD}\n| a | a1 | y |", ["a"], "m", "2026-02-02")
    assert "| a | a1 | y |" in out and "Measured: a 2026-02-02" in out
    old = PREVIOUS.replace("Measured: a 2026-01-01; b 2026-01-02", "Date: 2025-05-05")
    out = merge_results(old, f"{HEAD}\n| a | a9 | y |", ["a"], "m", "2026-02-02")
    assert "Measured: a 2026-02-02; b 2025-05-05" in out
