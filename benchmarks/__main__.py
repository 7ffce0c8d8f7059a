"""``python -m benchmarks [topic ...] [--quick] [--write]``: print the tables.

``--write`` also stores the table in ``benchmarks/RESULTS.md`` with the
machine it ran on.
"""

from __future__ import annotations

import argparse
import datetime
import importlib
import pkgutil
import sys
from pathlib import Path

from benchmarks._harness import format_table, machine

HERE = Path(__file__).resolve().parent


def topics() -> list[str]:
    return sorted(m.name[len("bench_"):] for m in pkgutil.iter_modules([str(HERE)])
                  if m.name.startswith("bench_"))


TITLE = ("# Benchmark results\n\nRatios are ours / anchor, medians after one warm-up call "
         "(`python -m benchmarks --write`).\n")


def _topic(line: str) -> str | None:
    """The topic of a table row of RESULTS.md, None for any other line."""
    cells = line.split("|")
    if not line.startswith("| ") or len(cells) < 3:
        return None
    topic = cells[1].strip()
    return None if topic in ("topic", "") or topic.startswith("---") else topic


def merge_results(previous: str, table: str, chosen: list[str], machine_line: str,
                  today: str) -> str:
    """RESULTS.md with the rows of the ``chosen`` topics replaced by ``table``'s.

    Rows of the topics not run this time are kept, in their place; the topics
    run are written where their old rows were (new topics at the end). What
    follows the table (notes on variance and the like) is kept too. The
    ``Measured:`` line records the date each topic was last measured.
    """
    lines = previous.splitlines()
    start = next((i for i, ln in enumerate(lines) if ln.startswith("| topic |")), len(lines))
    end = start
    while end < len(lines) and lines[end].startswith("|"):
        end += 1
    rows = [ln for ln in lines[start:end] if _topic(ln) is not None]
    tail = lines[end:]
    dates = {}
    for ln in lines:
        if ln.startswith("Date: "):  # the single date of a table written whole
            dates = {t: ln[len("Date: "):].strip() for t in map(_topic, rows)}
        if ln.startswith("Measured: "):
            dates = dict(item.split(" ", 1) for item in ln[len("Measured: "):].split("; "))
    new_rows = [ln for ln in table.splitlines() if _topic(ln) is not None]
    order: list[str] = []
    for ln in rows + new_rows:
        if _topic(ln) not in order:
            order.append(_topic(ln))
    body = [ln for t in order
            for ln in (new_rows if t in chosen else rows) if _topic(ln) == t]
    dates.update({t: today for t in chosen})
    measured = "; ".join(f"{t} {dates[t]}" for t in order if t in dates)
    head = table.splitlines()[:2]
    out = [TITLE, f"Machine: {machine_line}", f"Measured: {measured}", "", *head, *body, *tail]
    return "\n".join(out).rstrip("\n") + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument("topics", nargs="*", help=f"any of: {', '.join(topics())} (default: all)")
    parser.add_argument("--quick", action="store_true", help="smaller problems, for a smoke test")
    parser.add_argument("--write", action="store_true", help="write benchmarks/RESULTS.md")
    args = parser.parse_args(argv)
    chosen = args.topics or topics()
    unknown = sorted(set(chosen) - set(topics()))
    if unknown:
        parser.error(f"unknown topic(s): {', '.join(unknown)}; choose from {', '.join(topics())}")
    rows = []
    for topic in chosen:
        module = importlib.import_module(f"benchmarks.bench_{topic}")
        rows.extend(module.run(quick=args.quick))
        print(f"[{topic}] done", file=sys.stderr, flush=True)
    table = format_table(rows)
    header = f"Machine: {machine()}\nDate: {datetime.date.today().isoformat()}\n"
    print(header)
    print(table)
    if args.write:
        path = HERE / "RESULTS.md"
        previous = path.read_text() if path.exists() else ""
        path.write_text(merge_results(previous, table, chosen, machine(),
                                      datetime.date.today().isoformat()))
    failed = [r for r in rows if r.meets_target is False]
    return 1 if failed and not args.quick else 0


if __name__ == "__main__":
    sys.exit(main())
