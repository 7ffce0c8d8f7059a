"""Timing rules shared by every benchmark.

Build the data once, call each implementation once to warm it up (numba
compiles, caches fill; that first time is reported as ``first``), then time
``repeat`` further calls and keep the median. A row compares ours with one
anchor on the same data, in the same process, and reports the ratio
``ours / anchor`` (below 1 means volvis is faster).
"""

from __future__ import annotations

import platform
import statistics
import time
from dataclasses import dataclass, field

#: Set by :mod:`benchmarks.paired` in each of its two child processes: every
#: timed call then takes turns with the other tree's same call.
PAIR = None


@dataclass(frozen=True)
class Timing:
    """Wall-clock seconds of one implementation on one problem."""

    first: float
    median: float
    runs: tuple[float, ...]


def timeit(fn, *, repeat: int = 5) -> Timing:
    """Time ``fn()``: one warm-up call, then the median of ``repeat`` calls."""
    if repeat < 1:
        raise ValueError(f"repeat must be >= 1, got {repeat}")
    if PAIR is not None:
        return PAIR.time({"fn": fn}, repeat)["fn"]
    t0 = time.perf_counter()
    fn()
    first = time.perf_counter() - t0
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return Timing(first=first, median=statistics.median(runs), runs=tuple(runs))


def interleaved(fns: dict, *, repeat: int) -> dict:
    """Like :func:`timeit` for several functions at once: one warm-up call
    each, then ``repeat`` rounds calling each once, so that all of them see the
    same load of a shared machine. Returns ``{name: Timing}``."""
    if repeat < 1:
        raise ValueError(f"repeat must be >= 1, got {repeat}")
    if PAIR is not None:
        return PAIR.time(fns, repeat)
    first = {}
    for name, fn in fns.items():
        t0 = time.perf_counter()
        fn()
        first[name] = time.perf_counter() - t0
    runs = {name: [] for name in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            runs[name].append(time.perf_counter() - t0)
    return {name: Timing(first=first[name], median=statistics.median(runs[name]),
                         runs=tuple(runs[name])) for name in fns}


def child_command(cmd: list[str]) -> list[str]:
    """The command line of a benchmark's own child process (one that times a call
    in a fresh process): ``cmd`` itself, or ``cmd`` under callgrind while
    :mod:`benchmarks.counted` counts."""
    wrap = getattr(PAIR, "child_command", None)
    return list(cmd) if wrap is None else wrap(list(cmd))


def counting() -> bool:
    """True while :mod:`benchmarks.counted` runs this benchmark: its times are not
    used, so a benchmark may skip repeated calls and allow its children longer."""
    return getattr(PAIR, "child_command", None) is not None


def count_in_child(fn) -> float | None:
    """In a child started through :func:`child_command`: the instructions of one
    more call of ``fn`` (already warm) while :mod:`benchmarks.counted` counts;
    ``None``, and no call, otherwise."""
    import os

    if not os.environ.get("VOLVIS_BENCH_DUMPS"):
        return None
    from benchmarks.counted import child_counter

    counter = child_counter()
    return None if counter is None else counter.count_warm(fn)


def child_timing(first: float, runs: tuple[float, ...],
                 instructions: float | None = None) -> Timing:
    """The :class:`Timing` of a call a child process timed (``first`` and ``runs``
    in seconds); its instruction count instead where :func:`count_in_child` gave one."""
    adopt = getattr(PAIR, "adopt", None)
    if instructions is not None and adopt is not None:
        return adopt(first, instructions)
    runs = tuple(runs) or (first,)
    return Timing(first=first, median=statistics.median(runs), runs=runs)


@dataclass
class Row:
    """One line of a results table: ours against one anchor on one problem."""

    topic: str
    problem: str
    anchor: str
    ours: Timing
    theirs: Timing
    target: float | None = None
    notes: dict = field(default_factory=dict)

    @property
    def ratio(self) -> float:
        return self.ours.median / self.theirs.median

    @property
    def meets_target(self) -> bool | None:
        return None if self.target is None else self.ratio <= self.target


def machine() -> str:
    """One line describing the machine the table was measured on."""
    import os

    import numba
    import numpy

    return (f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"numpy {numpy.__version__}, numba {numba.__version__}, "
            f"{numba.config.NUMBA_NUM_THREADS} numba threads")


def format_table(rows: list[Row]) -> str:
    """A Markdown table of ``rows``."""
    lines = [
        "| topic | problem | anchor | ours (s) | anchor (s) | ratio | target | ok "
        "| ours first call (s) | notes |",
        "|---|---|---|---:|---:|---:|---:|:-:|---:|---|",
    ]
    for r in rows:
        target = "" if r.target is None else f"<= {r.target:g}"
        ok = {None: "", True: "yes", False: "NO"}[r.meets_target]
        notes = "; ".join(f"{k}: {v}" for k, v in r.notes.items())
        lines.append(
            f"| {r.topic} | {r.problem} | {r.anchor} | {r.ours.median:.4f} | "
            f"{r.theirs.median:.4f} | {r.ratio:.3f} | {target} | {ok} | {r.ours.first:.3f} | "
            f"{notes} |"
        )
    return "\n".join(lines)


def open3d(topic: str, rows: str):
    """Open3D (an anchor only, the ``bench`` extra), quiet; ``None`` with a note on stderr."""
    import sys
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import open3d as o3d
    except ImportError:
        print(f"bench_{topic}: open3d is not importable; skipping the {rows} rows "
              "(pip install open3d, the 'bench' extra)", file=sys.stderr)
        return None
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    return o3d


def load_average() -> str:
    """The machine's 1, 5 and 15 minute load averages, for a row's notes."""
    import os

    return " / ".join(f"{x:.2f}" for x in os.getloadavg())

