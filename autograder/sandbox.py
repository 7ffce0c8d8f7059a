"""Run one student function on a list of cases in a fresh, limited child process.

The parent (this module) is trusted; the child runs :mod:`autograder._child`
as a script and executes the student's code. The parent

* writes the student's source and the case inputs (an ``.npz``) into a private
  temporary directory, and sends the rest of the job (function name, a random
  token, limits, the modules the child must refuse) as JSON on the child's
  stdin;
* never imports, unpickles or evaluates anything the child produced: it reads
  one ``.npz`` with ``numpy.load(..., allow_pickle=False)`` and one JSON string
  inside it, checks the token, and validates every field;
* captures stdout and stderr to files, keeps at most :data:`MAX_CAPTURE`
  characters of each as feedback, and never parses them;
* kills the child's whole process group when the wall-clock limit passes
  (numba-compiled loops do not see signals), then every process that still
  carries the sandbox's marker in its environment or runs under the
  sandbox's user id.

Two modes, reported in :attr:`SandboxResult.mode`:

``"bwrap"`` (used when ``bwrap`` is on ``PATH`` and works)
    bubblewrap namespaces: no network (``--unshare-net``), its own PID
    namespace (a fork bomb dies with it), the Python installation, the
    virtual environment and ``volvis_ref`` bound read-only, the reference
    implementation of the graded task and the ``autograder`` package hidden
    under empty tmpfs mounts, and only the job's own input (read-only), work,
    home and output directories visible.
``"rlimits"``
    resource limits only.

In both modes, when the grader runs as root (Gradescope, containers) the
child switches to a fresh unprivileged user id before student code runs,
keeping only the capability to read files (so it can load Python wherever it
is installed, e.g. under ``/root``) and setting ``no_new_privs``. That makes
``RLIMIT_NPROC`` effective (it does not apply to root, nor to a uid mapped
onto root in a user namespace, which is why bwrap then runs without one) and
the grader's files and other students' results read-only for the child.
Without root, bwrap maps the child to uid 65534 in a user namespace.

In both modes the child sets, before running student code: ``RLIMIT_CPU``
(the task's time limit plus two seconds), ``RLIMIT_AS`` (4 GiB by default:
numba and LLVM map several hundred MB of address space when they compile, so
a tight limit would fail honest submissions; 4 GiB stops runaway
allocations such as a 50 GB array immediately with a ``MemoryError``),
``RLIMIT_NPROC`` (64 processes/threads above what the user already runs),
``RLIMIT_FSIZE`` (64 MiB per file), ``RLIMIT_NOFILE`` (256) and
``RLIMIT_CORE`` (0). The environment is scrubbed to ``PATH``, ``HOME`` (a
fresh directory), ``NUMBA_CACHE_DIR`` (inside it, so student code always
compiles cold), ``LANG``, ``TMPDIR`` and one-thread settings for
BLAS/OpenMP/numba; the working directory is empty.

Limits of the ``rlimits`` mode: the child can read any file the grader can
(it needs to load Python), and the import guard is a meta-path hook that a
determined student could bypass by reading the reference's source file.
It cannot change what the grader computes, though: references and hidden
expectations are only in the parent's memory, and results are written by the
parent after the children are gone. Use the ``bwrap`` mode (or a throwaway
container such as Gradescope's) for hostile code.
"""

from __future__ import annotations

import json
import math
import os
import secrets
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

__all__ = ["Limits", "CaseOutput", "SandboxResult", "run", "available_mode", "MODES"]

CHILD = Path(__file__).with_name("_child.py")
MODES = ("auto", "bwrap", "rlimits")
MAX_CAPTURE = 8000
MAX_OUTPUT_BYTES = 256 * 2**20
#: Wall-clock seconds granted on top of a task's time limit for starting
#: Python and importing numpy in the child (at most the time limit itself).
STARTUP_ALLOWANCE = 5.0
_STATUSES = {"ok", "error", "not_implemented", "exit", "missing", "load"}
_KINDS = {"array", "scalar", "tuple", "none", "other"}


@dataclass(frozen=True)
class Limits:
    """Resource limits of one sandboxed task.

    Parameters
    ----------
    time_limit : float
        Wall-clock seconds for all cases of the task, numba compilation of the
        student's code included. The child is killed after
        ``time_limit + min(STARTUP_ALLOWANCE, max(1, time_limit))`` seconds.
    address_space : int
        ``RLIMIT_AS`` in bytes (default 4 GiB, see the module docstring).
    file_size : int
        ``RLIMIT_FSIZE`` in bytes (largest file the child may write).
    processes : int
        Processes and threads the child may start (``RLIMIT_NPROC`` above the
        user's current count).
    open_files : int
        ``RLIMIT_NOFILE``.
    """

    time_limit: float = 20.0
    address_space: int = 4 * 2**30
    file_size: int = 64 * 2**20
    processes: int = 64
    open_files: int = 256

    def __post_init__(self):
        if not (self.time_limit > 0 and math.isfinite(self.time_limit)):
            raise ValueError(f"time_limit must be a positive number of seconds, "
                             f"got {self.time_limit!r}")


@dataclass
class CaseOutput:
    """What the child reported for one case.

    ``status`` is ``"ok"`` (the function returned; ``value`` holds it as plain
    data: an ndarray, a Python number, a tuple of ndarrays, or ``None`` when
    the returned object could not be sent, see ``type_name``),
    ``"not_implemented"``, ``"error"`` (the function raised; ``error`` holds
    the traceback), ``"exit"`` (it called ``sys.exit``), ``"missing"`` (no
    such function), ``"load"`` (the module failed to load) or ``"crashed"``
    (the child died or was killed before reporting).
    """

    status: str
    value: Any = None
    kind: str = ""
    type_name: str = ""
    error: str = ""
    time: float = 0.0


@dataclass
class SandboxResult:
    """Everything the parent learned from one child."""

    status: str  # "ok", "timeout", "crashed", "bad_output"
    mode: str
    outputs: list[CaseOutput]
    message: str = ""
    stdout: str = ""
    stderr: str = ""
    returncode: int | None = None
    wall_time: float = 0.0
    blocked_imports: list[str] = field(default_factory=list)


_bwrap_checked: dict[str, bool] = {}
_bwrap_lock = threading.Lock()


def _bwrap_works() -> bool:
    with _bwrap_lock:
        if "ok" not in _bwrap_checked:
            exe = shutil.which("bwrap")
            ok = False
            if exe:
                try:
                    proc = subprocess.run(
                        [exe, "--ro-bind", "/", "/", "--unshare-all", "--die-with-parent",
                         "--uid", "65534", "--gid", "65534", "--", "/bin/true"],
                        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                        stderr=subprocess.DEVNULL, timeout=10)
                    ok = proc.returncode == 0
                except (OSError, subprocess.SubprocessError):
                    ok = False
            _bwrap_checked["ok"] = ok
        return _bwrap_checked["ok"]


def available_mode(mode: str = "auto") -> str:
    """The sandbox mode ``mode`` resolves to on this machine.

    ``"auto"`` gives ``"bwrap"`` when bubblewrap is installed and can create
    namespaces, else ``"rlimits"``. Asking for ``"bwrap"`` where it does not
    work raises ``RuntimeError``.
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if mode == "rlimits":
        return "rlimits"
    if _bwrap_works():
        return "bwrap"
    if mode == "bwrap":
        raise RuntimeError("mode='bwrap' was asked for but bubblewrap (bwrap) is not "
                           "installed or cannot create namespaces here")
    return "rlimits"


# --------------------------------------------------------------------------- inputs


def _encode_inputs(cases: Sequence[Sequence[Any]]) -> tuple[dict[str, np.ndarray], list]:
    """Arrays for the inputs ``.npz`` and the JSON description of each argument."""
    arrays: dict[str, np.ndarray] = {}
    described = []
    for c, args in enumerate(cases):
        spec_args = []
        for a, value in enumerate(args):
            key = f"c{c}_a{a}"
            if isinstance(value, np.ndarray):
                if value.dtype.hasobject:
                    raise TypeError(f"case {c} argument {a}: object arrays cannot be sent")
                arrays[key] = value
                spec_args.append({"kind": "array", "key": key})
            elif isinstance(value, (bool, int, float, np.generic)):
                arrays[key] = np.asarray(value)
                spec_args.append({"kind": "scalar", "key": key})
            elif isinstance(value, tuple) and all(
                    isinstance(v, (bool, int, float, np.generic)) for v in value):
                arrays[key] = np.asarray(value)
                spec_args.append({"kind": "tuple", "key": key})
            elif isinstance(value, list) and all(isinstance(v, np.ndarray) for v in value):
                for i, v in enumerate(value):
                    arrays[f"{key}_{i}"] = v
                spec_args.append({"kind": "arrays", "key": key, "n": len(value)})
            else:
                raise TypeError(f"case {c} argument {a}: cannot send a {type(value).__name__}")
        described.append({"args": spec_args})
    return arrays, described


# --------------------------------------------------------------------------- outputs


def _crashed(n: int, message: str) -> list[CaseOutput]:
    return [CaseOutput(status="crashed", error=message) for _ in range(n)]


def _text(value: Any, limit: int = 4000) -> str:
    value = value if isinstance(value, str) else str(value)
    return value if len(value) <= limit else value[:limit] + " [...]"


def _decode_outputs(path: Path, token: str, n: int) -> tuple[list[CaseOutput], list[str]]:
    """Parse the child's ``.npz``; raise ``ValueError`` when it is not what the runner writes."""
    if not path.is_file():
        raise FileNotFoundError(path)
    if path.stat().st_size > MAX_OUTPUT_BYTES:
        raise ValueError("the output file is larger than the grader accepts")
    with np.load(path, allow_pickle=False) as data:
        files = set(data.files)
        if "__token__" not in files or "__meta__" not in files:
            raise ValueError("the output file lacks the runner's token")
        if str(data["__token__"][()]) != token:
            raise ValueError("the output file was not written by the grader's runner "
                             "(wrong token)")
        report = json.loads(str(data["__meta__"][()]))
        if not isinstance(report, dict) or not isinstance(report.get("records"), list):
            raise ValueError("malformed report")
        records = report["records"]
        if len(records) != n:
            raise ValueError(f"the report has {len(records)} cases, expected {n}")
        blocked = [_text(b, 200) for b in report.get("blocked_imports", [])
                   if isinstance(b, str)][:20]
        outputs = []
        for i, rec in enumerate(records):
            if not isinstance(rec, dict) or rec.get("status") not in _STATUSES:
                raise ValueError(f"malformed record for case {i}")
            t = rec.get("time", 0.0)
            t = float(t) if isinstance(t, (int, float)) and math.isfinite(t) else 0.0
            out = CaseOutput(status=rec["status"], error=_text(rec.get("error", "")), time=t,
                             type_name=_text(rec.get("type", ""), 200))
            if out.status == "ok":
                kind = rec.get("kind")
                if kind not in _KINDS:
                    raise ValueError(f"malformed kind for case {i}")
                out.kind = kind
                if kind == "array":
                    out.value = np.asarray(data[f"o{i}"])
                elif kind == "scalar":
                    value = data[f"o{i}"]
                    if value.ndim != 0 or value.dtype.kind not in "biufc":
                        raise ValueError(f"malformed scalar for case {i}")
                    out.value = value.item()
                elif kind == "tuple":
                    count = rec.get("n")
                    if not isinstance(count, int) or not 0 < count <= 32:
                        raise ValueError(f"malformed tuple for case {i}")
                    out.value = tuple(np.asarray(data[f"o{i}_{k}"]) for k in range(count))
            outputs.append(out)
    return outputs, blocked


# --------------------------------------------------------------------------- processes


def _marked_pids(marker: bytes, uid: int | None) -> list[int]:
    me = os.getpid()
    found = []
    for name in os.listdir("/proc"):
        if not name.isdigit() or int(name) == me:
            continue
        pid = int(name)
        try:
            if uid is not None and os.stat(f"/proc/{pid}").st_uid == uid:
                found.append(pid)
                continue
            with open(f"/proc/{pid}/environ", "rb") as fh:
                if marker in fh.read():
                    found.append(pid)
        except OSError:
            continue
    return found


def _kill_everything(proc: subprocess.Popen, marker: bytes, uid: int | None) -> None:
    """Kill the child's process group, then anything else that belongs to the sandbox."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        pass
    for _ in range(50):
        pids = _marked_pids(marker, uid)
        if not pids:
            break
        for pid in pids:
            try:
                os.kill(pid, signal.SIGSTOP)
            except OSError:
                pass
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        time.sleep(0.02)


def _read_capped(path: Path) -> str:
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_CAPTURE + 1)
    except OSError:
        return ""
    text = data[:MAX_CAPTURE].decode("utf-8", errors="replace")
    if len(data) > MAX_CAPTURE:
        text += "\n[... output truncated by the grader]"
    return text


def _python_roots() -> list[str]:
    """Directories the child needs to run this Python with its packages."""
    roots = set()
    for p in (sys.base_prefix, sys.prefix, sys.exec_prefix, sys.base_exec_prefix,
              os.path.dirname(os.path.realpath(sys.executable))):
        roots.add(os.path.realpath(p))
    roots.add(os.path.abspath(sys.prefix))
    return sorted(roots)


def _package_dir(name: str) -> str | None:
    import importlib.util

    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    return os.path.realpath(list(spec.submodule_search_locations)[0])


def _bwrap_command(root: Path, blocked: Sequence[str]) -> list[str]:
    cmd = [shutil.which("bwrap") or "bwrap", "--die-with-parent", "--new-session"]
    if os.geteuid() == 0:
        # Root needs no user namespace: the runner itself switches to an
        # unprivileged uid, which keeps RLIMIT_NPROC effective (a uid mapped
        # onto root inside a user namespace would not be limited).
        cmd += ["--unshare-pid", "--unshare-net", "--unshare-ipc", "--unshare-uts",
                "--unshare-cgroup-try"]
    else:
        cmd += ["--unshare-all", "--uid", "65534", "--gid", "65534"]
    cmd += ["--dev", "/dev", "--proc", "/proc", "--perms", "1777", "--tmpfs", "/tmp"]
    for d in ("/usr", "/bin", "/lib", "/lib64", "/lib32", "/sbin"):
        if os.path.islink(d):
            cmd += ["--symlink", os.readlink(d), d]
        elif os.path.isdir(d):
            cmd += ["--ro-bind", d, d]
    for f in ("/etc/ld.so.cache", "/etc/ld.so.conf", "/etc/localtime", "/etc/nsswitch.conf",
              "/etc/passwd", "/etc/group"):
        if os.path.exists(f):
            cmd += ["--ro-bind", f, f]
    bound = []
    for d in _python_roots():
        if os.path.isdir(d) and not any(d.startswith(b + os.sep) or d == b for b in bound):
            cmd += ["--ro-bind", d, d]
            bound.append(d)
    ref = _package_dir("volvis_ref")
    if ref and not any(ref.startswith(b + os.sep) for b in bound):
        cmd += ["--ro-bind", ref, ref]
        bound.append(ref)
    hide = []
    ag = _package_dir("autograder")
    if ag and any(ag.startswith(b + os.sep) for b in bound):
        hide.append(ag)
    for prefix in blocked:
        parts = prefix.split(".")
        if parts[0] == "volvis_ref" and ref and len(parts) > 1:
            target = os.path.join(ref, *parts[1:])
            if os.path.isdir(target):
                hide.append(target)
            elif os.path.isfile(target + ".py"):
                hide.append(target + ".py")
    for h in hide:
        if os.path.isdir(h):
            cmd += ["--tmpfs", h]
        else:
            cmd += ["--ro-bind", "/dev/null", h]
    cmd += ["--ro-bind", str(CHILD), "/sandbox/_child.py",
            "--ro-bind", str(root / "in"), "/sandbox/in",
            "--bind", str(root / "work"), "/sandbox/work",
            "--bind", str(root / "home"), "/sandbox/home",
            "--bind", str(root / "out"), "/sandbox/out",
            "--chdir", "/sandbox/work", "--"]
    return cmd


def _user_tasks(uid: int) -> int:
    """Processes and threads that ``uid`` runs now (what ``RLIMIT_NPROC`` counts)."""
    count = 0
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                if os.stat(f"/proc/{name}").st_uid == uid:
                    count += len(os.listdir(f"/proc/{name}/task"))
            except OSError:
                continue
    return count


def run(source: str, function: str, cases: Sequence[Sequence[Any]], *, task: str,
        blocked: Sequence[str] = (), limits: Limits | None = None,
        mode: str = "auto") -> SandboxResult:
    """Run ``function`` from ``source`` on every case in one fresh child process.

    Parameters
    ----------
    source : str
        Python source of the student's module (see :mod:`autograder.submission`).
    function : str
        Name of the function to call.
    cases : sequence of sequences
        Positional arguments of each case: ndarrays, numbers, tuples of numbers,
        lists of ndarrays.
    task : str
        Task name, used in messages.
    blocked : sequence of str
        Module prefixes the child refuses to import (``"volvis_ref.interpolate"``).
        The ``autograder`` package is always refused.
    limits : Limits, optional
        Resource limits; ``Limits()`` by default.
    mode : {"auto", "bwrap", "rlimits"}
        See the module docstring.

    Returns
    -------
    SandboxResult
        One :class:`CaseOutput` per case, in order, whatever the child did.
    """
    limits = Limits() if limits is None else limits
    mode = available_mode(mode)
    if not isinstance(function, str) or not function.isidentifier():
        raise ValueError(f"function must be a Python identifier, got {function!r}")
    blocked = sorted(set(blocked) | {"autograder"})
    n = len(cases)
    arrays, described = _encode_inputs(cases)
    token = secrets.token_hex(16)
    sandbox_id = secrets.token_hex(8)
    marker = f"VOLVIS_SANDBOX={sandbox_id}".encode()
    root = Path(tempfile.mkdtemp(prefix="volvis-sandbox-"))
    run_as = None
    if os.geteuid() == 0:
        run_as = 100000 + secrets.randbelow(800000)
    try:
        for sub in ("in", "work", "home", "out"):
            (root / sub).mkdir()
        (root / "home" / "numba_cache").mkdir()
        (root / "in" / "submission.py").write_text(source, encoding="utf-8")
        np.savez(root / "in" / "inputs.npz", **arrays)
        if run_as is not None:
            os.chmod(root, 0o711)
            for sub in ("work", "home", "home/numba_cache", "out"):
                os.chown(root / sub, run_as, run_as)
            os.chmod(root / "in", 0o755)
            for f in ("submission.py", "inputs.npz"):
                os.chmod(root / "in" / f, 0o644)
        if mode == "bwrap":
            base = Path("/sandbox")
            cmd = _bwrap_command(root, blocked) + [sys.executable, "-I", "-B",
                                                   str(base / "_child.py")]
        else:
            base = root
            cmd = [sys.executable, "-I", "-B", str(CHILD)]
        home = base / "home"
        env = {
            "PATH": os.pathsep.join([os.path.dirname(sys.executable), "/usr/bin", "/bin"]),
            "HOME": str(home),
            "NUMBA_CACHE_DIR": str(home / "numba_cache"),
            "LANG": "C.UTF-8",
            "LC_ALL": "C.UTF-8",
            "TMPDIR": str(base / "work"),
            "MPLBACKEND": "Agg",
            "OMP_NUM_THREADS": "1",
            "OPENBLAS_NUM_THREADS": "1",
            "MKL_NUM_THREADS": "1",
            "NUMBA_NUM_THREADS": "1",
            "VOLVIS_SANDBOX": sandbox_id,
        }
        processes = limits.processes
        if run_as is None:
            processes += _user_tasks(os.geteuid())
        spec = {
            "task": task,
            "function": function,
            "module": str(base / "in" / "submission.py"),
            "inputs": str(base / "in" / "inputs.npz"),
            "output": str(base / "out" / "result.npz"),
            "token": token,
            "blocked": blocked,
            "cases": described,
            "run_as": run_as,
            "limits": {
                "cpu_seconds": int(math.ceil(limits.time_limit)) + 2,
                "address_space": limits.address_space,
                "file_size": limits.file_size,
                "processes": processes,
                "open_files": limits.open_files,
            },
        }
        started = time.perf_counter()
        with open(root / "stdout.txt", "wb") as out_fh, open(root / "stderr.txt", "wb") as err_fh:
            proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=out_fh, stderr=err_fh,
                                    cwd=str(root / "work"), env=env, start_new_session=True,
                                    close_fds=True)
        timed_out = False
        try:
            try:
                proc.stdin.write(json.dumps(spec).encode())
                proc.stdin.close()
            except (BrokenPipeError, OSError):
                pass
            try:
                proc.wait(timeout=limits.time_limit + min(STARTUP_ALLOWANCE,
                                                          max(1.0, limits.time_limit)))
            except subprocess.TimeoutExpired:
                timed_out = True
        finally:
            _kill_everything(proc, marker, run_as)
        wall = time.perf_counter() - started
        stdout = _read_capped(root / "stdout.txt")
        stderr = _read_capped(root / "stderr.txt")
        rc = proc.returncode
        if mode == "bwrap" and rc is not None and rc > 128:
            rc = -(rc - 128)  # bwrap exits with 128 + the signal that killed the child
        result = SandboxResult(status="ok", mode=mode, outputs=[], stdout=stdout, stderr=stderr,
                               returncode=rc, wall_time=wall)
        if timed_out:
            result.status = "timeout"
            result.message = (f"time limit exceeded: the task did not finish within "
                              f"{limits.time_limit:g} s (the process was killed)")
            result.outputs = _crashed(n, result.message)
            return result
        try:
            result.outputs, result.blocked_imports = _decode_outputs(
                root / "out" / "result.npz", token, n)
        except FileNotFoundError:
            result.status = "crashed"
            result.message = _describe_exit(rc)
            result.outputs = _crashed(n, result.message)
        except (ValueError, KeyError, OSError, EOFError, json.JSONDecodeError) as exc:
            result.status = "bad_output"
            result.message = f"the grader could not read the results of the task: {_text(exc, 300)}"
            result.outputs = _crashed(n, result.message)
        return result
    finally:
        shutil.rmtree(root, ignore_errors=True)


def _describe_exit(rc: int | None) -> str:
    if rc is None:
        return "the process did not report any result"
    if rc < 0:
        sig = -rc
        try:
            name = signal.Signals(sig).name
        except ValueError:
            name = f"signal {sig}"
        hint = {
            "SIGSEGV": " (a segmentation fault: memory was accessed out of bounds, e.g. "
                       "through ctypes or an out-of-range index in a numba function)",
            "SIGXCPU": " (the CPU time limit was exceeded)",
            "SIGXFSZ": " (a file larger than the grader allows was written)",
            "SIGKILL": " (killed, possibly for using too much memory)",
            "SIGABRT": " (aborted)",
        }.get(name, "")
        return f"the process was killed by {name}{hint} before it reported its results"
    return (f"the process exited with status {rc} before it reported its results "
            f"(did the code call os._exit or exit the interpreter?)")
