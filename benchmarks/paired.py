"""``python -m benchmarks.paired REV [topic ...]``: every row before and after a change.

On a shared two-core machine the same code's ratio moves by more than 5 %
between two runs an hour apart (a median 15 % over 53 rows). Two separate
tables therefore cannot show whether a refactor slowed a kernel by 3 %. This
command runs both trees at once instead:

- REV's tree is unpacked with ``git archive`` into a cache folder and the
  current ``benchmarks/`` is copied over it, so both sides time the same
  problems with the same code around the library;
- two child processes run the chosen topics, one in each tree, and take
  turns: only one of them runs at any moment;
- at every timed call (:func:`benchmarks._harness.timeit` or ``interleaved``)
  both stop, warm up, and then alternate call by call, the order swapped
  every round (A B, B A, ...), so both trees' kernels and anchors see the
  same machine;
- each side's ratio divides by its own anchor time, measured in the same
  process: the two processes differ by a few per cent in everything they do
  (memory placement; the same scipy call was 6 % faster in one of them), and
  only a ratio within one process cancels that;
- where an anchor runs no volvis code (found by profiling a call), both sides
  ran the same anchor code at the same moments, and how far their medians
  differ is printed as "anchor spread": the noise of that row.

Memory placement still differs from one pair of processes to the next,
enough to move a memory-bound row by 10 % or more. ``--pairs N`` runs N pairs
and gives each row's median and its range over them.

Rows a benchmark times by itself (fresh processes, subprocess children) are
measured one tree after the other, not in turns, and are marked so.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SIDES = ("after", "before")  # the current tree, REV's tree


# ---------------------------------------------------------------- the children

class _Turns:
    """A child's end of the protocol: JSON lines over two pipes to the driver."""

    def __init__(self, rfd: int, wfd: int, package: str):
        self.rx = os.fdopen(rfd, "r")
        self.tx = os.fdopen(wfd, "w")
        self.package = package
        self.solo = False
        self.points: list[dict] = []
        self.refs: dict[int, tuple[int, str]] = {}
        self._keep: list = []

    def send(self, **msg) -> None:
        self.tx.write(json.dumps(msg) + "\n")
        self.tx.flush()

    def recv(self) -> str:
        line = self.rx.readline()
        if not line:
            raise SystemExit("benchmarks.paired: the driver went away")
        return json.loads(line)["do"]

    def wait(self) -> None:
        """Block until the driver gives this process its turn."""
        do = self.recv()
        if do != "go":
            raise RuntimeError(f"benchmarks.paired: unexpected command {do!r}")

    def time(self, fns: dict, repeat: int) -> dict:
        from benchmarks._harness import Timing

        if self.solo:
            return _plain(fns, repeat)
        self.send(at="sync", k=len(self.points), names=[repr(n) for n in fns], repeat=repeat)
        first, volvis = {}, {}
        runs = {name: [] for name in fns}
        while True:
            do = self.recv()
            if do == "warm":
                for name, fn in fns.items():
                    first[name], volvis[name] = _warm(fn, self.package)
            elif do == "round":
                for name, fn in fns.items():
                    t0 = time.perf_counter()
                    fn()
                    runs[name].append(time.perf_counter() - t0)
            elif do in ("go", "solo"):
                break
            else:
                raise RuntimeError(f"benchmarks.paired: unexpected command {do!r}")
            self.send(at="ok")
        if do == "solo" or not all(runs.values()):
            self.solo = True
            return _plain(fns, repeat)
        k = len(self.points)
        self.points.append({repr(name): {"runs": runs[name], "volvis": volvis[name]}
                            for name in fns})
        out = {}
        for name in fns:
            t = Timing(first=first[name], median=statistics.median(runs[name]),
                       runs=tuple(runs[name]))
            self.refs[id(t)] = (k, repr(name))
            self._keep.append(t)
            out[name] = t
        return out


def _plain(fns: dict, repeat: int) -> dict:
    from benchmarks import _harness

    pair, _harness.PAIR = _harness.PAIR, None
    try:
        return _harness.interleaved(fns, repeat=repeat)
    finally:
        _harness.PAIR = pair


def _warm(fn, package: str) -> tuple[float, bool]:
    """Time the warm-up call of ``fn`` and tell whether ``fn`` runs code of ``package``.

    The first call may run the package's code only to compile or load a
    cached kernel (the ``_jit`` cache locator), so a call that did is made
    once more, profiled, and only that second call decides.
    """
    t0 = time.perf_counter()
    touched = _runs_package(fn, package)
    first = time.perf_counter() - t0
    return first, touched and _runs_package(fn, package)


def _runs_package(fn, package: str) -> bool:
    touched = False

    def profile(frame, event, arg):
        nonlocal touched
        if not touched and frame.f_code.co_filename.startswith(package):
            touched = True

    sys.setprofile(profile)
    try:
        fn()
    finally:
        sys.setprofile(None)
    return touched


def _timing_json(t, turns: _Turns) -> dict:
    ref = turns.refs.get(id(t))
    return {"median": t.median, "first": t.first, "ref": None if ref is None else list(ref)}


def child(out: Path, topics: list[str], quick: bool) -> int:
    """Run ``topics`` in this tree, taking turns with the driver's other child."""
    import importlib

    from benchmarks import _harness

    rfd, wfd = (int(x) for x in os.environ["VOLVIS_BENCH_PAIR"].split(","))
    turns = _Turns(rfd, wfd, "")
    turns.wait()  # nothing, not even the imports, runs alongside the other tree
    import volvis_ref

    turns.package = str(Path(volvis_ref.__file__).resolve().parent) + os.sep
    if not turns.package.startswith(str(Path.cwd().resolve()) + os.sep):
        raise SystemExit(f"benchmarks.paired: volvis_ref resolves to {turns.package}, "
                         f"not to the tree in {Path.cwd()}")
    _harness.PAIR = turns
    rows = []
    for topic in topics:
        # both sides meet at every topic, so one the baseline cannot run costs only itself
        turns.send(at="topic", name=topic)
        turns.wait()
        turns.solo = False
        try:
            module = importlib.import_module(f"benchmarks.bench_{topic}")
            for r in module.run(quick=quick):
                rows.append({"topic": r.topic, "problem": r.problem, "anchor": r.anchor,
                             "ours": _timing_json(r.ours, turns),
                             "theirs": _timing_json(r.theirs, turns)})
        except Exception as exc:  # noqa: BLE001 - a topic one tree cannot run is reported
            rows.append({"topic": topic, "error": f"{type(exc).__name__}: {exc}"[:300]})
        out.write_text(json.dumps({"rows": rows, "points": turns.points}))
        print(f"[paired {Path.cwd().name}] {topic} done", file=sys.stderr, flush=True)
    turns.send(at="done")
    return 0


# ------------------------------------------------------------------ the driver

def baseline(rev: str, cache: Path | None = None) -> Path:
    """REV's tree, unpacked once into a cache folder, with the current ``benchmarks/``."""
    sha = subprocess.run(["git", "rev-parse", "--verify", f"{rev}^{{commit}}"], cwd=ROOT,
                         capture_output=True, text=True)
    if sha.returncode != 0:
        raise SystemExit(f"benchmarks.paired: REV {rev!r} is not a commit of {ROOT}")
    sha = sha.stdout.strip()
    cache = cache or Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "volvis"
    tree = cache / "bench-baselines" / sha[:12]
    if not (tree / ".complete").exists():
        shutil.rmtree(tree, ignore_errors=True)
        tree.mkdir(parents=True)
        archive = subprocess.run(["git", "archive", sha], cwd=ROOT, capture_output=True,
                                 check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
        (tree / ".complete").touch()
    shutil.rmtree(tree / "benchmarks", ignore_errors=True)
    shutil.copytree(HERE, tree / "benchmarks",
                    ignore=shutil.ignore_patterns("__pycache__", "RESULTS.md"))
    return tree


class _Child:
    def __init__(self, tree: Path, topics: list[str], quick: bool, workdir: Path, side: str):
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()
        self.out = workdir / f"{side}.json"
        env = dict(os.environ, VOLVIS_BENCH_PAIR=f"{to_child_r},{from_child_w}",
                   MPLBACKEND="Agg", PYVISTA_OFF_SCREEN="true")
        cmd = [sys.executable, "-m", "benchmarks.paired", "--child", str(self.out), *topics]
        if quick:
            cmd.append("--quick")
        self.proc = subprocess.Popen(cmd, cwd=tree, env=env,
                                     pass_fds=(to_child_r, from_child_w), stdout=sys.stderr)
        os.close(to_child_r)
        os.close(from_child_w)
        self.tx = os.fdopen(self._to_child, "w")
        self.rx = os.fdopen(self._from_child, "r")

    def tell(self, do: str) -> None:
        self.tx.write(json.dumps({"do": do}) + "\n")
        self.tx.flush()

    def hear(self) -> dict:
        line = self.rx.readline()
        if not line:
            code = self.proc.wait()
            return {"at": "exit", "code": code}
        return json.loads(line)

    def close(self) -> int:
        """Wait for the child to end; its exit code."""
        self.tx.close()
        code = self.proc.wait()
        self.rx.close()
        return code

    def turn(self, do: str = "go") -> dict:
        self.tell(do)
        return self.hear()


def _take_turns(kids: dict, steps: list) -> tuple[str, dict] | None:
    """Send each step to each side in the order given; the first side that does
    not answer ``ok`` (its call raised and it moved on) and what it said."""
    for do, order in steps:
        for side in order:
            reply = kids[side].turn(do)
            if reply["at"] != "ok":
                return side, reply
    return None


def drive(trees: dict[str, Path], topics: list[str], *, quick: bool = False,
          min_repeat: int = 1, workdir: Path) -> dict:
    """Run both children in turns; return ``{side: child results}``."""
    kids = {side: _Child(trees[side], topics, quick, workdir, side) for side in SIDES}
    msgs = {side: kids[side].turn("go") for side in SIDES}
    paired = 0
    while True:
        a, b = (msgs[s] for s in SIDES)
        if a["at"] == b["at"] == "sync" and (a["k"], a["names"]) == (b["k"], b["names"]):
            rounds = max(a["repeat"], b["repeat"], min_repeat)
            steps = [("warm", SIDES)] + [("round", SIDES if r % 2 == 0 else SIDES[::-1])
                                         for r in range(rounds)]
            broken = _take_turns(kids, steps)
            if broken is not None:  # one side's call raised: the other finishes alone
                msgs[broken[0]] = broken[1]
                other = SIDES[1 - SIDES.index(broken[0])]
                msgs[other] = kids[other].turn("solo")
                continue
            paired += 1
        elif a["at"] == b["at"] == "topic" and a["name"] == b["name"]:
            pass
        elif a["at"] in ("done", "exit") and b["at"] in ("done", "exit"):
            break
        else:
            # the two sides no longer call the same timings (one failed, or the code
            # differs): each finishes the topic alone, one after the other
            for side in SIDES:
                while msgs[side]["at"] == "sync":
                    msgs[side] = kids[side].turn("solo")
            if msgs["after"]["at"] != "topic" or msgs["before"]["at"] != "topic":
                for side in SIDES:  # one side has stopped: the other finishes alone
                    while msgs[side]["at"] not in ("done", "exit"):
                        msgs[side] = kids[side].turn("go" if msgs[side]["at"] == "topic"
                                                     else "solo")
            continue
        for side in SIDES:
            msgs[side] = kids[side].turn("go")
    results = {}
    for side in SIDES:
        code = kids[side].close()
        if not kids[side].out.exists():
            raise SystemExit(f"benchmarks.paired: the {side} child exited with {code}")
        if code != 0:  # what it wrote, topic by topic, is still compared
            print(f"benchmarks.paired: the {side} child exited with {code}", file=sys.stderr)
        results[side] = json.loads(kids[side].out.read_text())
    results["paired_calls"] = paired
    return results


def _numbered(rows, key):
    """``(key(row) + (n,), row)`` for each row, ``n`` counting rows of equal key
    (several rows of a topic may share a problem and an anchor)."""
    seen: dict = {}
    for r in rows:
        k = key(r)
        seen[k] = seen.get(k, 0) + 1
        yield k + (seen[k],), r


def compare(results: dict) -> list[dict]:
    """Match the rows of both sides and work out each row's ratio before and after."""
    points = {side: results[side]["points"] for side in SIDES}

    def runs(side, ref):
        k, name = ref
        return points[side][k][name]

    after, before = matched(results)
    table = []
    for key, a in after.items():
        b = before.get(key)
        row = {"topic": key[0], "problem": key[1], "anchor": key[2]}
        if b is None:
            table.append(dict(row, how="only after", after=a["ours"]["median"]
                              / a["theirs"]["median"]))
            continue
        ours_paired = a["ours"]["ref"] is not None and a["ours"]["ref"] == b["ours"]["ref"]
        theirs_paired = a["theirs"]["ref"] is not None and a["theirs"]["ref"] == b["theirs"]["ref"]
        ours_a, ours_b = a["ours"]["median"], b["ours"]["median"]
        anchor_a, anchor_b = a["theirs"]["median"], b["theirs"]["median"]
        how = "own timing, one tree after the other"
        if ours_paired:
            how = "in turns"
            if theirs_paired:
                ta, tb = runs("after", a["theirs"]["ref"]), runs("before", b["theirs"]["ref"])
                if ta["volvis"] or tb["volvis"]:
                    how = "in turns, anchor is volvis code"
                else:
                    row["anchor spread"] = anchor_a / anchor_b - 1.0
        row.update(how=how, before=ours_b / anchor_b, after=ours_a / anchor_a,
                   ours=ours_a / ours_b if ours_b else float("nan"))
        row["change"] = row["after"] / row["before"] - 1.0 if row["before"] else float("nan")
        table.append(row)
    for key in before.keys() - after.keys():
        table.append({"topic": key[0], "problem": key[1], "anchor": key[2], "how": "only before",
                      "before": before[key]["ours"]["median"] / before[key]["theirs"]["median"]})
    return table + failures(results)


def matched(results: dict) -> tuple[dict, dict]:
    """Each side's rows (those that ran) by ``(topic, problem, anchor, n)``."""
    def key_rows(side):
        rows = [r for r in results[side]["rows"] if "error" not in r]
        return dict(_numbered(rows, lambda r: (r["topic"], r["problem"], r["anchor"])))

    return key_rows("after"), key_rows("before")


def failures(results: dict) -> list[dict]:
    """A table row for each topic a side could not run."""
    return [{"topic": r["topic"], "problem": "", "anchor": "",
             "how": f"{side} failed: {r['error']}"}
            for side in SIDES for r in results[side]["rows"] if "error" in r]


def combine(tables: list[list[dict]]) -> list[dict]:
    """One table from several pairs' :func:`compare` tables: each number the
    median over the pairs, and the range of ``change`` over them."""
    if len(tables) == 1:
        return tables[0]

    def keyed(table):
        return _numbered(table, lambda r: (r["topic"], r["problem"], r["anchor"],
                                           r["how"].split(",")[0]))

    groups: dict = {}
    for table in tables:
        for key, r in keyed(table):
            groups.setdefault(key, []).append(r)
    out = []
    for rows in groups.values():
        row = dict(rows[0])
        for name in ("before", "after", "ours", "anchor spread", "change"):
            values = [r[name] for r in rows if name in r]
            if values:
                row[name] = statistics.median(values)
        changes = [r["change"] for r in rows if "change" in r]
        if len(changes) > 1:
            row["range"] = (min(changes), max(changes))
        row["how"] = f"{row['how']}; {len(rows)} of {len(tables)} pairs"
        out.append(row)
    return out


def _pct(x) -> str:
    return "" if x is None else f"{x * 100:+.1f}%"


def _range(span) -> str:
    return "" if span is None else f"change {_pct(span[0])} to {_pct(span[1])}; "


def format_compare(table: list[dict], rev: str) -> str:
    lines = [f"Before: {rev}; after: the working tree. change = after / before - 1; "
             "ours = our time after / before; anchor spread = the two sides' medians of the "
             "same anchor code, a measure of this row's noise.", "",
             "| topic | problem | anchor | before | after | change | ours | anchor spread "
             "| measured |",
             "|---|---|---|---:|---:|---:|---:|---:|---|"]
    for r in table:
        def num(name):
            return f"{r[name]:.3f}" if name in r else ""
        lines.append(f"| {r['topic']} | {r['problem']} | {r['anchor']} | {num('before')} | "
                     f"{num('after')} | {_pct(r.get('change'))} | "
                     f"{num('ours')} | "
                     f"{_pct(r.get('anchor spread'))} | {_range(r.get('range'))}{r['how']} |")
    return "\n".join(lines)


def command_line(prog: str, description: str) -> argparse.ArgumentParser:
    """The arguments every before-and-after command takes (REV, topics, ``--quick``,
    ``--out``; ``--child`` for its own child processes)."""
    parser = argparse.ArgumentParser(prog=prog, description=description,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("rev", nargs="?", help="the commit to compare against (before)")
    parser.add_argument("topics", nargs="*", help="topics (default: all)")
    parser.add_argument("--quick", action="store_true", help="smaller problems")
    parser.add_argument("--out", type=Path, help="also write the Markdown table here")
    parser.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    return parser


def chosen_topics(parser: argparse.ArgumentParser, topics: list[str]) -> list[str]:
    """``topics``, checked, or every topic but grade."""
    from benchmarks.__main__ import topics as all_topics

    chosen = topics or [t for t in all_topics() if t != "grade"]
    unknown = sorted(set(chosen) - set(all_topics()))
    if unknown:
        parser.error(f"unknown topic(s): {', '.join(unknown)}")
    return chosen


def show(text: str, out: Path | None) -> int:
    """Print the table (and write it to ``out``); the exit code."""
    print(text)
    if out:
        out.write_text(text + "\n")
    return 0


def main(argv=None) -> int:
    parser = command_line("python -m benchmarks.paired", __doc__)
    parser.add_argument("--min-repeat", type=int, default=1,
                        help="at least this many rounds per timed call (default: the "
                             "benchmark's own repeat)")
    parser.add_argument("--pairs", type=int, default=1,
                        help="run this many pairs of processes and give each row's median "
                             "(and range) over them: memory placement differs from one "
                             "process to the next, by several per cent")
    args = parser.parse_args(argv)
    if args.child is not None:
        topics = [t for t in ([args.rev] if args.rev else []) + args.topics]
        return child(args.child, topics, args.quick)
    if args.rev is None:
        parser.error("give the commit to compare against, e.g. HEAD~5")
    if args.min_repeat < 1:
        parser.error(f"--min-repeat must be >= 1, got {args.min_repeat}")
    if args.pairs < 1:
        parser.error(f"--pairs must be >= 1, got {args.pairs}")
    chosen = chosen_topics(parser, args.topics)
    import tempfile

    trees = {"after": ROOT, "before": baseline(args.rev)}
    tables = []
    for i in range(args.pairs):
        with tempfile.TemporaryDirectory() as work:
            results = drive(trees, chosen, quick=args.quick, min_repeat=args.min_repeat,
                            workdir=Path(work))
        tables.append(compare(results))
        print(f"pair {i + 1}/{args.pairs}: {results['paired_calls']} timed calls taken in "
              "turns", file=sys.stderr, flush=True)
    return show(format_compare(combine(tables), args.rev), args.out)


if __name__ == "__main__":
    sys.exit(main())
