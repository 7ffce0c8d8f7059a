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
        (HERE / "RESULTS.md").write_text(
            "# Benchmark results\n\nRatios are ours / anchor, medians after one warm-up call "
            "(`python -m benchmarks --write`).\n\n" + header + "\n" + table + "\n")
    failed = [r for r in rows if r.meets_target is False]
    return 1 if failed and not args.quick else 0


if __name__ == "__main__":
    sys.exit(main())
