"""``python -m benchmarks.counted REV [topic ...]``: instructions per call, before and after.

A time on a shared two-core machine moves by 10 % or more from one process to
the next, even for the same code (``benchmarks.paired`` measured it), so a
table of times cannot tell whether a change cost 3 %. An instruction count can:
valgrind's callgrind counts the instructions a call executes, and the count
stays the same whatever else the machine is doing. This command runs the
chosen topics in both trees, REV's (unpacked as :mod:`benchmarks.paired` does)
and the current one, under callgrind. At every timed call of
:mod:`benchmarks._harness` it counts each implementation's instructions, on
every thread, over two calls made after the warm-up call, and keeps the fewer
(the counters are zeroed before a call and written after it, through
callgrind's client requests, by a six-line C shim built once).

Benchmarks that time a call in a fresh child process start it through
:func:`benchmarks._harness.child_command`, which puts it under callgrind too,
and count it there with :func:`benchmarks._harness.count_in_child`. Rows a
benchmark times by itself in any other way are not counted and are marked so.

What it does not see: memory. Two calls with the same count can differ in time
when one reads memory in a worse order; a change that moves reads around needs
``benchmarks.paired`` as well. What it sees exactly: the work. An anchor runs
the same code in both trees, so its count before and after ("anchor change")
shows how repeatable the counts are.

The kernels are compiled for ``x86-64-v3`` (AVX2) into a cache folder of their
own (valgrind 3.19 does not run AVX-512 code), in a first pass outside valgrind
that calls every timed function once. The counts describe that build, the same
for both trees.

Needs valgrind, its header ``valgrind/callgrind.h`` (Debian's package
``valgrind``) and a C compiler.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import json
import os
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.paired import (
    ROOT,
    SIDES,
    baseline,
    chosen_topics,
    command_line,
    failures,
    matched,
    show,
)

#: The shim's source: zero the counters, call back into Python, dump them.
SHIM_C = """\
#include <valgrind/callgrind.h>
typedef void (*volvis_fn)(void);
int volvis_on_valgrind(void) { return RUNNING_ON_VALGRIND; }
void volvis_counted_call(volvis_fn fn, const char *tag) {
    CALLGRIND_ZERO_STATS;
    fn();
    CALLGRIND_DUMP_STATS_AT(tag);
}
"""

#: The build every kernel is compiled for while counting (see the module docstring).
CPU_ENV = {"NUMBA_CPU_NAME": "x86-64-v3", "NUMBA_CPU_FEATURES": "+avx2,+fma",
           # idle OpenMP threads sleep instead of spinning, so spinning is not counted
           "OMP_WAIT_POLICY": "passive"}


def cache_root() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "volvis" / "counted"


def shim(cache: Path | None = None) -> Path:
    """The compiled shim (built once into the cache folder)."""
    cache = cache or cache_root()
    lib = cache / f"shim-{hashlib.sha256(SHIM_C.encode()).hexdigest()[:12]}.so"
    if lib.exists():
        return lib
    cc = shutil.which(os.environ.get("CC", "cc"))
    if cc is None:
        raise SystemExit("benchmarks.counted: no C compiler (cc) to build the callgrind shim")
    cache.mkdir(parents=True, exist_ok=True)
    src = lib.with_suffix(".c")
    src.write_text(SHIM_C)
    tmp = lib.with_suffix(f".{os.getpid()}.tmp")
    built = subprocess.run([cc, "-shared", "-fPIC", "-O1", "-o", str(tmp), str(src)],
                           capture_output=True, text=True)
    if built.returncode != 0:
        raise SystemExit("benchmarks.counted: cannot build the callgrind shim (is Debian's "
                         f"package valgrind installed?):\n{built.stderr.strip()}")
    os.replace(tmp, lib)
    return lib


# ---------------------------------------------------------------- the children

def read_dump(path: Path) -> int:
    """The instruction count of one callgrind dump (its ``totals:`` line)."""
    for line in path.read_text(errors="replace").splitlines():
        if line.startswith(("totals:", "summary:")):
            return int(line.split()[1])
    raise ValueError(f"benchmarks.counted: no totals in {path}")


class _Counter:
    """The harness hook of a child: each timed function called once, then counted."""

    def __init__(self, lib: Path, dumps: Path | None):
        """``dumps``: where callgrind writes (``--callgrind-out-file=<dumps>.%p``)."""
        self.lib = ctypes.CDLL(str(lib))
        self.lib.volvis_counted_call.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
        self.on_valgrind = bool(self.lib.volvis_on_valgrind())
        self.dumps = dumps
        self.n_dumps = 0
        self.counted: set[int] = set()  # ids of the Timings that hold counts
        self._keep: list = []

    def count(self, fn) -> float:
        """Instructions of one call of ``fn`` (NaN outside valgrind: the call is made)."""
        if not self.on_valgrind:
            fn()
            return float("nan")
        raised = []

        def run():
            try:
                fn()
            except BaseException as exc:  # noqa: BLE001 - re-raised below, outside C
                raised.append(exc)

        callback = ctypes.CFUNCTYPE(None)(run)
        self.lib.volvis_counted_call(ctypes.cast(callback, ctypes.c_void_p), b"volvis")
        self.n_dumps += 1
        if raised:
            raise raised[0]
        dump = Path(f"{self.dumps}.{os.getpid()}.{self.n_dumps}")
        n = read_dump(dump)
        dump.unlink()
        return float(n)

    def count_warm(self, fn) -> float:
        """Instructions of a call of ``fn``, already called once: the fewer of two
        counted calls (the first call after the warm-up may still run once-only
        code: about twice a small kernel's instructions, seen for trilinear)."""
        return min(self.count(fn), self.count(fn))

    def adopt(self, first: float, instructions: float):
        """A :class:`Timing` of ``instructions``, marked as counted (for a row's table)."""
        from benchmarks._harness import Timing

        t = Timing(first=first, median=instructions, runs=(instructions,))
        self.counted.add(id(t))
        self._keep.append(t)
        return t

    def time(self, fns: dict, repeat: int) -> dict:
        out = {}
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            out[name] = self.adopt(time.perf_counter() - t0, self.count_warm(fn))
        return out

    def child_command(self, cmd: list[str]) -> list[str]:
        """``cmd`` under callgrind, its dumps beside this process's (outside valgrind,
        in the pass that compiles: ``cmd`` itself)."""
        if not self.on_valgrind:
            return cmd
        return [*valgrind_command(self.dumps), *cmd]


def valgrind_command(dumps: Path) -> list[str]:
    """callgrind with its dumps at ``dumps.<pid>.<n>`` and its log beside them."""
    return ["valgrind", "--tool=callgrind", "--dump-instr=no", "--dump-line=no",
            f"--callgrind-out-file={dumps}.%p", f"--log-file={dumps}.%p.log"]


@functools.cache
def child_counter() -> _Counter | None:
    """The counter of this process when it is a benchmark's own child under callgrind
    (one for the process: it numbers the dumps)."""
    dumps = os.environ.get("VOLVIS_BENCH_DUMPS")
    lib = os.environ.get("VOLVIS_BENCH_SHIM")
    if not dumps or not lib:
        return None
    counter = _Counter(Path(lib), Path(dumps))
    return counter if counter.on_valgrind else None


def child(out: Path, topics: list[str], quick: bool) -> int:
    """Run ``topics`` in this tree with every timed call counted."""
    import importlib

    from benchmarks import _harness

    dumps = os.environ.get("VOLVIS_BENCH_DUMPS")
    counter = _Counter(Path(os.environ["VOLVIS_BENCH_SHIM"]), Path(dumps) if dumps else None)
    if counter.on_valgrind and not dumps:
        raise SystemExit("benchmarks.counted: VOLVIS_BENCH_DUMPS is not set")
    _harness.PAIR = counter
    rows = []

    def counted(t):
        return {"count": t.median if id(t) in counter.counted else None}

    for topic in topics:
        try:
            module = importlib.import_module(f"benchmarks.bench_{topic}")
            for r in module.run(quick=quick):
                rows.append({"topic": r.topic, "problem": r.problem, "anchor": r.anchor,
                             "ours": counted(r.ours), "theirs": counted(r.theirs)})
        except Exception as exc:  # noqa: BLE001 - a topic one tree cannot run is reported
            rows.append({"topic": topic, "error": f"{type(exc).__name__}: {exc}"[:300]})
        out.write_text(json.dumps({"rows": rows}))
        print(f"[counted {Path.cwd().name}] {topic} done", file=sys.stderr, flush=True)
    return 0


# ------------------------------------------------------------------ the driver

def _env(tree: Path, lib: Path) -> dict:
    key = hashlib.sha256(str(tree.resolve()).encode()).hexdigest()[:12]
    return dict(os.environ, **CPU_ENV, VOLVIS_BENCH_SHIM=str(lib),
                NUMBA_CACHE_DIR=str(cache_root() / f"numba-{key}"),
                MPLBACKEND="Agg", PYVISTA_OFF_SCREEN="true")


def run_tree(tree: Path, topics: list[str], *, quick: bool, work: Path, side: str,
             lib: Path) -> subprocess.Popen:
    """Start one tree's two passes (compile outside valgrind, then count) in the background."""
    env = _env(tree, lib)
    out = work / f"{side}.json"
    child_cmd = [sys.executable, "-m", "benchmarks.counted", "--child", str(out), *topics]
    if quick:
        child_cmd.append("--quick")
    native = [*child_cmd[:4], str(work / f"{side}-native.json"), *child_cmd[5:]]
    dumps = work / f"{side}-cg"
    counting = [*valgrind_command(dumps), *child_cmd]
    env["VOLVIS_BENCH_DUMPS"] = str(dumps)  # read only under valgrind
    script = f"{shlex.join(native)} && {shlex.join(counting)}"
    return subprocess.Popen(["sh", "-c", script], cwd=tree, env=env, stdout=sys.stderr)


def drive(trees: dict[str, Path], topics: list[str], *, quick: bool = False,
          workdir: Path) -> dict:
    """Count ``topics`` in both trees; return ``{side: child results}``."""
    lib = shim()
    # counts do not depend on the machine's load: both trees run at once
    procs = {side: run_tree(trees[side], topics, quick=quick, work=workdir, side=side,
                            lib=lib) for side in SIDES}
    results = {}
    for side, proc in procs.items():
        code = proc.wait()
        out = workdir / f"{side}.json"
        if not out.exists():
            raise SystemExit(f"benchmarks.counted: the {side} tree wrote nothing (exit {code}); "
                             f"see {workdir}/{side}-cg.*.log")
        if code != 0:  # what it wrote, topic by topic, is still compared
            print(f"benchmarks.counted: the {side} tree exited with {code}", file=sys.stderr)
        results[side] = json.loads(out.read_text())
    return results


def compare(results: dict) -> list[dict]:
    """Match both sides' rows; each row's counts before and after."""
    after, before = matched(results)
    table = []
    for key, a in after.items():
        row = {"topic": key[0], "problem": key[1], "anchor": key[2]}
        b = before.get(key)
        if b is None:
            table.append(dict(row, how="only after"))
            continue
        ours_a, ours_b = a["ours"]["count"], b["ours"]["count"]
        if ours_a is None or ours_b is None:
            table.append(dict(row, how="own timing, not counted"))
            continue
        row.update(how="counted", before=ours_b, after=ours_a, change=ours_a / ours_b - 1.0)
        theirs_a, theirs_b = a["theirs"]["count"], b["theirs"]["count"]
        if theirs_a is not None and theirs_b is not None:
            row.update({"anchor before": theirs_b, "anchor after": theirs_a,
                        "anchor change": theirs_a / theirs_b - 1.0})
        table.append(row)
    for key in before.keys() - after.keys():
        table.append({"topic": key[0], "problem": key[1], "anchor": key[2], "how": "only before"})
    return table + failures(results)


def format_compare(table: list[dict], rev: str) -> str:
    lines = [f"Before: {rev}; after: the working tree. Instructions of a call of ours, the "
             "fewer of two warm calls (millions, all threads, an x86-64-v3 build), counted "
             "by callgrind; change = "
             "after / before - 1; anchor change = the same for the anchor, whose code is the "
             "same in both trees.", "",
             "| topic | problem | anchor | ours before (M) | ours after (M) | change "
             "| anchor change | measured |",
             "|---|---|---|---:|---:|---:|---:|---|"]
    for r in table:
        def mi(name):
            return f"{r[name] / 1e6:,.1f}" if name in r else ""

        def pct(name):
            return f"{r[name] * 100:+.2f}%" if name in r else ""
        lines.append(f"| {r['topic']} | {r['problem']} | {r['anchor']} | {mi('before')} | "
                     f"{mi('after')} | {pct('change')} | {pct('anchor change')} | {r['how']} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = command_line("python -m benchmarks.counted", __doc__)
    args = parser.parse_args(argv)
    if args.child is not None:
        topics = ([args.rev] if args.rev else []) + args.topics
        return child(args.child, topics, args.quick)
    if args.rev is None:
        parser.error("give the commit to compare against, e.g. HEAD~5")
    if shutil.which("valgrind") is None:
        raise SystemExit("benchmarks.counted: valgrind is not installed "
                         "(apt-get install valgrind)")
    chosen = chosen_topics(parser, args.topics)
    import tempfile

    trees = {"after": ROOT, "before": baseline(args.rev)}
    with tempfile.TemporaryDirectory() as tmp:
        results = drive(trees, chosen, quick=args.quick, workdir=Path(tmp))
    return show(format_compare(compare(results), args.rev), args.out)


if __name__ == "__main__":
    sys.exit(main())
