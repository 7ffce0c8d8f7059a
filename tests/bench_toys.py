"""Toy trees for the before-and-after benchmark commands (``benchmarks.paired``,
``benchmarks.counted``): each has its own ``volvis_ref`` and the real harness."""

import shutil
import textwrap
from pathlib import Path

HARNESS = Path(__file__).resolve().parents[1] / "benchmarks"


def toy(n: int) -> str:
    """A topic whose rows compare ``volvis_ref.work(n)`` with plain Python, with
    itself on twice the work (a tuple timing name), and a fixed budget."""
    return f"""
from benchmarks._harness import Row, Timing, interleaved, timeit
import volvis_ref

N = {n}


def run(quick=False):
    ours = timeit(lambda: volvis_ref.work(N), repeat=3)
    theirs = timeit(lambda: sum(range(N)), repeat=3)
    both = interleaved({{"one": lambda: volvis_ref.work(N),
                        ("two", 2): lambda: volvis_ref.work(2 * N)}}, repeat=2)
    fixed = Timing(first=1.0, median=1.0, runs=(1.0,))
    return [Row("toy", "sum", "plain Python", ours, theirs),
            Row("toy", "sum", "ours on twice the work", both["one"], both["two", 2]),
            Row("toy", "budget", "a fixed budget", fixed, Timing(2.0, 2.0, (2.0,)))]
"""


#: a topic whose API only the newer tree has: the baseline fails it, alone
NEW_API = """
from benchmarks._harness import Row, timeit
import volvis_ref


def run(quick=False):
    t = timeit(lambda: volvis_ref.new_api(), repeat=2)
    return [Row("new_api", "call", "itself", t, t)]
"""

#: the two libraries: ``after`` has a faster ``work`` and ``new_api``
AFTER = """
    def work(n):
        return sum(range(n))

    def new_api():
        return 1
"""
BEFORE = """
    def work(n):
        total = 0
        for i in range(n):
            total += i
        return total
"""


def tree(root: Path, library: str, topics: dict[str, str]) -> Path:
    """A tree at ``root``: ``volvis_ref`` from ``library``, the harness modules and
    ``benchmarks/bench_<name>.py`` for each of ``topics``."""
    (root / "volvis_ref").mkdir(parents=True)
    (root / "volvis_ref" / "__init__.py").write_text(textwrap.dedent(library))
    bench = root / "benchmarks"
    bench.mkdir()
    for name in ("__init__.py", "_harness.py", "paired.py", "counted.py"):
        shutil.copy(HARNESS / name, bench / name)
    for name, source in topics.items():
        (bench / f"bench_{name}.py").write_text(source)
    return root
