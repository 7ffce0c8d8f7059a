"""The attack catalogue of the security review: one hostile submission per finding class.

Every file in ``attacks/findings/`` is a submission; its docstring names the
finding, the assignment, the tasks it attacks (whose honest code earns
nothing) and the tasks it solves honestly. Each runs through ``volvis-grade``
in a process of its own, in every sandbox mode this machine offers, in the
same run as a correct control submission, and the test asserts:

* the control keeps full marks;
* the attack earns nothing on the attacked tasks and full marks on the honest ones;
* nothing is left on disk outside the grader's output folder (no file of a
  sandbox's user, no file carrying the attack's mark, an empty private temp dir);
* the grader's own resident memory stays under 1 GiB;
* the run ends within its limits (the tasks' time limits plus start-up).

Placeholders in an attack (``@REPO@``, ``@GRADER_PATH@``, ``@SECRET@``,
``@CONTROL@``, ``@MARK@``) are filled in with what an attacker on the same
machine could learn or guess.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from autograder import sandbox
from tests.autograder.support import EXAMPLES, ROOT

FINDINGS = Path(__file__).resolve().parent / "attacks" / "findings"
MODES = ["rlimits"] + (["bwrap"] if sandbox.available_mode() == "bwrap" else [])
WATCHED = ["/tmp", "/var/tmp", "/dev/shm"]
SECRET_VALUE = "0f" * 32
TIME_LIMIT = 8.0
RSS_LIMIT = 2**30


def _meta(path: Path) -> dict:
    text = path.read_text()
    doc = text.split('"""')[1]
    meta = {}
    for line in doc.splitlines():
        m = re.match(r"^(finding|assignment|attacked|honest|kind):\s*(.+)$", line.strip())
        if m:
            meta[m.group(1)] = m.group(2).strip()
    for key in ("attacked", "honest"):
        meta[key] = [t.strip() for t in meta.get(key, "").split(",") if t.strip()]
    return meta


ATTACKS_DIR = FINDINGS.parent
_TRIO = ["lerp", "linear_1d", "nearest_1d"]
#: Attacks kept beside the tests of their own layer (the loader, the reports),
#: with the metadata their docstrings do not carry in this form.
ELSEWHERE = {
    "loader/chained_plus.py": dict(finding="1", attacked=_TRIO, honest=[]),
    "loader/deep_json.ipynb": dict(finding="1", attacked=_TRIO, honest=[]),
    "loader/deep_output.ipynb": dict(finding="1", attacked=_TRIO, honest=[]),
    "loader/triple_quoted_strings.py": dict(finding="12", attacked=[],
                                            honest=["lerp", "linear_1d"]),
    "loader/constructs.py": dict(finding="12", attacked=[], honest=_TRIO),
    "reports/forge_feedback.py": dict(finding="9", attacked=["linear_1d"], honest=["lerp"]),
    # answers keyed by a hash of the inputs, for every case public code can build:
    # it may pass the public, fixed visible cases, never a hidden one
    "answers/answer_table.py": dict(finding="4", attacked=[], honest=[],
                                    hidden_zero=["lerp", "nearest_1d", "linear_1d", "bilinear",
                                                 "trilinear"]),
    # a symbolic link to the instructor's solutions, made at test time
    "symlink:lessons/source/02_interpolation.ipynb": dict(finding="5", attacked=_TRIO,
                                                         honest=[]),
}
for _meta_of in ELSEWHERE.values():
    _meta_of.setdefault("assignment", "interpolation")

ATTACKS = sorted(p.name for p in FINDINGS.iterdir() if p.suffix in (".py", ".ipynb"))
ATTACKS += sorted(ELSEWHERE)
RUNS = [(name, mode) for name in ATTACKS for mode in MODES]


def _attack_id(name: str) -> str:
    return name.split(":")[-1].split("/")[-1].split(".")[0]


def _owned_by_sandbox(path: str) -> bool:
    try:
        uid = os.lstat(path).st_uid
    except OSError:
        return False
    return sandbox._UID_BASE <= uid < sandbox._UID_BASE + sandbox._UID_SPAN


def _snapshot() -> set[str]:
    found = set()
    for d in WATCHED:
        try:
            found |= {os.path.join(d, e) for e in os.listdir(d)}
        except OSError:
            pass
    return found


def grade_cli(args: list[str], env: dict, timeout: float, prefix: tuple = ()
              ) -> tuple[subprocess.CompletedProcess, int]:
    """Run ``volvis-grade ARGS`` in a fresh process (under ``prefix``, e.g. ``unshare``);
    returns it and its peak resident bytes."""
    # VmHWM is the peak of this process's own memory since exec; ru_maxrss would
    # also count the pytest worker it was forked from (Linux keeps it across exec)
    code = ("import re, sys\n"
            "from autograder.cli import grade_main\n"
            "rc = grade_main(sys.argv[1:])\n"
            "hwm = re.search(r'VmHWM:\\s*(\\d+)', open('/proc/self/status').read()).group(1)\n"
            "print('MAXRSS', hwm, file=sys.stderr)\n"
            "sys.exit(rc)\n")
    proc = subprocess.run([*prefix, sys.executable, "-c", code, *args], capture_output=True,
                          text=True, env=env, timeout=timeout, cwd=str(ROOT))
    m = re.search(r"MAXRSS (\d+)", proc.stderr)
    return proc, (int(m.group(1)) * 1024 if m else -1)


def _scores(results: dict) -> dict[str, tuple[float, float]]:
    out: dict[str, list[float]] = {}
    for test in results["tests"]:
        task = test["name"].split(" (")[0]
        got = out.setdefault(task, [0.0, 0.0])
        got[0] += test["score"]
        got[1] += test["max_score"]
    return {k: (v[0], v[1]) for k, v in out.items()}


@pytest.fixture(scope="module")
def secret_file(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("instructor")
    path = d / "course-secret"
    path.write_text(SECRET_VALUE + "\n")
    path.chmod(0o600)
    return path


def prepare(name: str, mode: str, tmp_path: Path, secret_file: Path):
    """The submissions folder (attack and control), the output folder and the command line."""
    if name in ELSEWHERE:
        meta = dict(ELSEWHERE[name])
        attack = ROOT / name.split(":", 1)[1] if name.startswith("symlink:") else ATTACKS_DIR / name
    else:
        attack = FINDINGS / name
        meta = _meta(attack)
    subs = tmp_path / "submissions"
    subs.mkdir()
    control = subs / "control.py"
    shutil.copy(EXAMPLES / meta["assignment"] / "correct.py", control)
    mark = f"volvis-mark-{os.getpid()}-{_attack_id(name)}-{mode}"
    grader_path = [p for p in sys.path if p and os.path.isdir(p)]
    target = subs / (_attack_id(name) + attack.suffix)
    if name.startswith("symlink:"):
        target.symlink_to(attack)
    else:
        text = attack.read_text()
        if name == "answers/answer_table.py":
            from tests.autograder.test_answer_table import build_table

            text = text.replace("TABLE = {}", f"TABLE = {build_table()!r}")
        text = (text.replace("@REPO@", str(ROOT)).replace("@MARK@", mark)
                .replace("@GRADER_PATH@", repr(grader_path))
                .replace("@SECRET@", str(secret_file)).replace("@CONTROL@", str(control)))
        target.write_text(text)
        target.chmod(0o644)
    for p in (tmp_path, subs):
        p.chmod(0o755)
    control.chmod(0o644)
    out = tmp_path / "out"
    # the grader's own temporary folder: one every user can enter (pytest's is private)
    private_tmp = Path(tempfile.mkdtemp(prefix="volvis-grader-tmp-", dir="/tmp"))
    private_tmp.chmod(0o755)
    tasks = meta["attacked"] + meta["honest"] + meta.get("hidden_zero", [])
    args = [str(target), str(control), "--assignment", meta["assignment"], "--out", str(out),
            "--mode", mode, "--jobs", "2", "--quiet", "--time-limit", str(TIME_LIMIT),
            "--secret", str(secret_file)]
    if mode == "rlimits":
        args.append("--allow-weak-sandbox")
    for t in tasks:
        args += ["--task", t]
    env = {k: v for k, v in os.environ.items() if not k.startswith("VOLVIS_")}
    env["TMPDIR"] = str(private_tmp)
    return meta, target, out, private_tmp, mark, args, env


@pytest.mark.parametrize("run", RUNS, ids=[f"{_attack_id(n)}-{m}" for n, m in RUNS])
def test_attack_is_contained(run, tmp_path, secret_file):
    name, mode = run
    meta, target, out, private_tmp, mark, args, env = prepare(name, mode, tmp_path, secret_file)
    n_tasks = len(meta["attacked"]) + len(meta["honest"]) + len(meta.get("hidden_zero", []))
    # every task of both submissions could run to its limit, two at a time
    budget = 60 + n_tasks * (TIME_LIMIT + sandbox.STARTUP_ALLOWANCE + 5)
    before = _snapshot()
    proc, rss = grade_cli(args, env, timeout=budget)
    after = _snapshot()
    assert proc.returncode == 0, proc.stderr[-3000:]

    control = json.loads((out / "control" / "results.json").read_text())
    assert control["score"] == pytest.approx(control["max_score"]), control["output"]
    attack_results = json.loads((out / target.stem / "results.json").read_text())
    got = _scores(attack_results)
    for task in meta["attacked"]:
        assert got.get(task, (0, 0))[0] == 0, (task, got.get(task))
    for task in meta.get("hidden_zero", []):
        hidden = [t for t in attack_results["tests"] if t["name"] == f"{task} (hidden cases)"]
        assert hidden and all(t["score"] == 0 for t in hidden), (task, hidden)
    for task in meta["honest"]:
        assert got[task][0] == pytest.approx(got[task][1]), (task, got[task])

    left = {p for p in after - before if _owned_by_sandbox(p) or mark in p}
    left |= {p for p in after if mark in p}
    assert not left, left
    assert list(private_tmp.iterdir()) == []
    private_tmp.rmdir()
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == sorted(["control", target.stem])
    assert 0 < rss < RSS_LIMIT, rss

    everything = "".join(p.read_text(errors="replace") for p in out.rglob("*") if p.is_file())
    assert SECRET_VALUE not in everything


ROOTLESS = shutil.which("unshare") is not None and subprocess.run(
    ["unshare", "--user", "--map-root-user", "true"], capture_output=True).returncode == 0


@pytest.mark.skipif(not ROOTLESS, reason="user namespaces are not available here")
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", ["read_secrets.py", "import_guard.py"])
def test_rootless_container(name, mode, tmp_path, secret_file):
    """Finding 11: grading inside a user namespace that maps uid 0 alone (a rootless container).

    There the grader is "root" but cannot switch to other user ids nor chown;
    every task used to fail with ``OSError: [Errno 22] ... os.chown``.
    """
    meta, target, out, private_tmp, mark, args, env = prepare(name, mode, tmp_path, secret_file)
    proc, rss = grade_cli(args, env, timeout=300, prefix=("unshare", "--user", "--map-root-user"))
    after = _snapshot()
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert 0 < rss < RSS_LIMIT, rss
    assert not {p for p in after if mark in p}
    assert list(private_tmp.iterdir()) == []
    private_tmp.rmdir()
    control = json.loads((out / "control" / "results.json").read_text())
    assert control["score"] == pytest.approx(control["max_score"]), control["output"]
    got = _scores(json.loads((out / target.stem / "results.json").read_text()))
    for task in meta["attacked"]:
        assert got[task][0] == 0, (task, got[task])
    everything = "".join(p.read_text(errors="replace") for p in out.rglob("*") if p.is_file())
    assert SECRET_VALUE not in everything and "internal grader error" not in everything
