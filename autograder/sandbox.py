"""Run one student function on a list of cases in a fresh, confined child process.

The parent (this module) is trusted; the child runs :mod:`autograder._child`
as a script and executes the student's code. Everything the child sends back
is hostile input.

What the parent does
--------------------
* It writes the student's source and the case inputs (an ``.npz``) into a
  private directory, and sends the rest of the job as JSON on the child's
  stdin (at most :data:`autograder._child.MAX_SPEC` bytes).
* It reads the results from a pipe (file descriptor 3 in the child), at most
  :data:`MAX_OUTPUT_BYTES`; the ``.npz`` must be uncompressed (stored), every
  member's ``.npy`` header must announce exactly the bytes that follow, and
  the JSON inside it is limited in size and depth (:func:`_decode_outputs`).
  Nothing is ever unpickled, imported or evaluated.
* It reads stdout and stderr from pipes, keeps :data:`MAX_CAPTURE` characters
  of each and discards the rest.
* A watchdog thread polls the sandbox's processes every :data:`POLL` seconds
  and kills all of them when their summed CPU time, summed resident memory,
  number of tasks (processes and threads) or disk use passes its limit, or
  when the wall-clock limit passes (numba-compiled loops do not see signals).
* Afterwards nothing the sandbox made is left: its processes are killed, its
  directories removed (their file systems unmounted).

Confinement, in every mode
--------------------------
* When the grader runs as root the child is started as a fresh unprivileged
  user id, one per concurrent sandbox (so ``RLIMIT_NPROC`` counts this
  sandbox alone), with no supplementary groups and no capabilities; its job
  directory is the only place it owns.
* ``no_new_privs`` and a seccomp filter (:func:`autograder._child._seccomp_program`)
  that denies ``open_by_handle_at``/``name_to_handle_at``, ``ptrace`` and
  ``process_vm_*``, ``mount`` and the new mount API, ``unshare``/``setns`` and
  namespace flags of ``clone``, ``bpf``, ``perf_event_open``, keyrings,
  ``kexec_*`` and modules, ``io_uring``, SysV IPC and message queues,
  ``setsid``, non-``AF_UNIX`` sockets and ``TIOCSTI``.
* Imports by allowlist: the interpreter runs with ``-I -S`` and its path
  holds the standard library and the allowed packages only
  (:data:`DEFAULT_ALLOWED` plus their dependencies). The reference library,
  scikit-image, VTK, pyvista, PyMCubes, Open3D and every other installed
  package are not there to import.
* Resource limits per process (``RLIMIT_CPU``, ``RLIMIT_AS``, ``RLIMIT_NPROC``,
  ``RLIMIT_FSIZE``, ``RLIMIT_NOFILE``, ``RLIMIT_CORE`` = 0) and per sandbox
  (the watchdog: CPU time, memory, tasks, disk). A scrubbed environment.

``"bwrap"`` (the strong mode; used when bubblewrap works here)
    bubblewrap, started as the sandbox's user: its own user, pid, network,
    IPC, UTS and cgroup namespaces; a root file system that holds only the
    system libraries, the Python runtime (site directories hidden under empty
    mounts), the allowed packages, the job's inputs (read-only) and
    size-limited tmpfs mounts for the work directory, ``/tmp`` and
    ``/dev/shm`` (the disk quota). Nothing of the grader's or the
    instructor's files, nor of any other student's, exists inside.
``"rlimits"`` (the weak mode; wherever bubblewrap is missing)
    No namespaces: the child sees the host's process list and shares its
    network namespace (sockets other than ``AF_UNIX`` are denied). Where the
    kernel has Landlock (Linux >= 5.13) the child can read only the Python
    runtime, the allowed packages and its inputs, write only its work
    directory, make no TCP connection and signal no process outside itself.
    As root the work directory is a size-limited tmpfs; elsewhere the
    watchdog polls its size. Without Landlock the child can read whatever
    its user id may read: grading hidden cases in this mode needs the
    instructor's explicit consent (see :mod:`autograder.grade`).

:attr:`SandboxResult.mode` names the mode and :attr:`SandboxResult.confinement`
what was in force.

The Python runtime a sandbox uses is prepared once per grading run
(:func:`runtime`): where the sandbox's user could not read the installation
(Python under ``/root``), it is a tree of hard links (copies across file
systems) in a root-owned directory, removed by :func:`release_runtime`.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import io
import json
import math
import os
import secrets
import shutil
import signal
import site
import stat
import subprocess
import sys
import sysconfig
import tempfile
import threading
import time
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Limits", "CaseOutput", "SandboxResult", "run", "available_mode", "MODES",
           "DEFAULT_ALLOWED", "runtime", "release_runtime", "session"]

CHILD = Path(__file__).with_name("_child.py")
MODES = ("auto", "bwrap", "rlimits")
#: Characters of stdout and of stderr kept as feedback; the rest is read and dropped.
MAX_CAPTURE = 8000
#: Largest results ``.npz`` the parent reads from the child (bytes); beyond it the
#: task is reported as a failure and the child killed.
MAX_OUTPUT_BYTES = 64 * 2**20
#: Members of the results ``.npz`` (records and arrays), and items of one returned tuple.
MAX_OUTPUT_MEMBERS = 4096
MAX_TUPLE_ITEMS = 2048
#: Size and nesting depth of the JSON record inside the results.
MAX_META_BYTES = 4 * 2**20
MAX_META_DEPTH = 8
#: Seconds between two looks of the watchdog.
POLL = 0.05
#: Wall-clock seconds granted on top of a task's time limit for starting
#: Python and importing numpy in the child (at most the time limit itself).
STARTUP_ALLOWANCE = 5.0
#: Packages a submission may import, besides the standard library.
DEFAULT_ALLOWED = ("numpy", "numba")
#: What an allowed package needs on the path with it.
_DEPENDS = {"numba": ("llvmlite", "numpy"), "scipy": ("numpy",)}
#: Standard-library folders no submission needs (kept out of the runtime tree).
_STDLIB_SKIP = {"site-packages", "dist-packages", "test", "idlelib", "tkinter", "turtledemo",
                "ensurepip", "lib2to3"}
_STATUSES = {"ok", "error", "not_implemented", "exit", "missing", "load", "modified"}
_KINDS = {"array", "scalar", "tuple", "none", "other"}
_UID_BASE = 3_000_000
_UID_SPAN = 900_000


@dataclass(frozen=True)
class Limits:
    """Resource limits of one sandboxed task.

    Parameters
    ----------
    time_limit : float
        Wall-clock seconds for all cases of the task, numba compilation of the
        student's code included. The child is killed after
        ``time_limit + min(STARTUP_ALLOWANCE, max(1, time_limit))`` seconds.
    cpu_time : float, optional
        CPU seconds of all the sandbox's processes together (default: the time
        limit plus the start-up allowance).
    memory : int
        Resident memory of all the sandbox's processes together, in bytes.
    address_space : int
        ``RLIMIT_AS`` of each process in bytes (numba and LLVM map several
        hundred MB when they compile, so a tight limit fails honest code).
    disk : int
        Bytes the sandbox may store (work directory, home, ``/tmp``).
    file_size : int
        ``RLIMIT_FSIZE`` in bytes (largest file the child may write).
    processes : int
        Processes and threads the sandbox may run at once.
    open_files : int
        ``RLIMIT_NOFILE``.
    """

    time_limit: float = 20.0
    cpu_time: float | None = None
    memory: int = 3 * 2**30
    address_space: int = 4 * 2**30
    disk: int = 128 * 2**20
    file_size: int = 64 * 2**20
    processes: int = 16
    open_files: int = 256

    def __post_init__(self):
        if not (isinstance(self.time_limit, (int, float)) and self.time_limit > 0
                and math.isfinite(self.time_limit)):
            raise ValueError(f"time_limit must be a positive number of seconds, "
                             f"got {self.time_limit!r}")
        if self.cpu_time is not None and not (self.cpu_time > 0 and math.isfinite(self.cpu_time)):
            raise ValueError(f"cpu_time must be a positive number of seconds, "
                             f"got {self.cpu_time!r}")

    @property
    def wall(self) -> float:
        return self.time_limit + min(STARTUP_ALLOWANCE, max(1.0, self.time_limit))

    @property
    def cpu(self) -> float:
        return self.wall if self.cpu_time is None else self.cpu_time


@dataclass
class CaseOutput:
    """What the child reported for one case.

    ``status`` is ``"ok"`` (the function returned; ``value`` holds it as plain
    data: an ndarray, a Python number, a tuple of ndarrays, or ``None`` when
    the returned object could not be sent, see ``type_name``),
    ``"not_implemented"``, ``"error"`` (the function raised; ``error`` holds
    the traceback), ``"modified"`` (it wrote into its argument number
    ``argument``), ``"exit"`` (it called ``sys.exit``), ``"missing"`` (no
    such function), ``"load"`` (the module failed to load) or ``"crashed"``
    (the child died or was killed before reporting).
    """

    status: str
    value: Any = None
    kind: str = ""
    type_name: str = ""
    error: str = ""
    time: float = 0.0
    #: For ``"modified"``: the position of the argument the function wrote into.
    argument: int = -1


@dataclass
class SandboxResult:
    """Everything the parent learned from one child.

    ``status`` is ``"ok"``, ``"timeout"``, ``"limit"`` (CPU time, memory,
    tasks or disk: ``message`` says which), ``"crashed"`` or ``"bad_output"``.
    """

    status: str
    mode: str
    outputs: list[CaseOutput]
    message: str = ""
    stdout: str = ""
    stderr: str = ""
    returncode: int | None = None
    wall_time: float = 0.0
    cpu_time: float = 0.0
    blocked_imports: list[str] = field(default_factory=list)
    confinement: list[str] = field(default_factory=list)


# --------------------------------------------------------------------------- identity


def _switchable() -> bool:
    """Whether this process may start children under other user ids.

    Root on a host may; root in a rootless container whose user namespace
    maps uid 0 alone may not (``os.chown`` and ``setuid`` fail there).
    """
    if os.geteuid() != 0:
        return False
    try:
        with open("/proc/self/uid_map") as fh:
            ranges = [tuple(int(v) for v in line.split()) for line in fh if line.strip()]
    except (OSError, ValueError):
        return True
    lo, hi = _UID_BASE, _UID_BASE + _UID_SPAN
    return any(inside <= lo and hi <= inside + count for inside, _, count in ranges)


_uids_lock = threading.Lock()
_uids_in_use: set[int] = set()


def _uid_running(uid: int) -> bool:
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                if os.stat(f"/proc/{name}").st_uid == uid:
                    return True
            except OSError:
                continue
    return False


def _take_uid() -> int:
    with _uids_lock:
        for _ in range(100):
            uid = _UID_BASE + secrets.randbelow(_UID_SPAN)
            if uid not in _uids_in_use and not _uid_running(uid):
                _uids_in_use.add(uid)
                return uid
    raise RuntimeError("no free user id for a sandbox")


def _give_uid(uid: int) -> None:
    with _uids_lock:
        _uids_in_use.discard(uid)


# --------------------------------------------------------------------------- modes

_bwrap_checked: dict[str, bool] = {}
_bwrap_lock = threading.Lock()


def _bwrap_works() -> bool:
    """bubblewrap installed and able to make its namespaces as the sandbox's user."""
    with _bwrap_lock:
        if "ok" not in _bwrap_checked:
            exe = shutil.which("bwrap")
            ok = False
            if exe:
                user = {}
                if _switchable():
                    user = dict(user=65534, group=65534, extra_groups=[])
                try:
                    proc = subprocess.run(
                        [exe, "--ro-bind", "/", "/", "--unshare-all", "--die-with-parent",
                         "--", "/bin/true"], stdin=subprocess.DEVNULL,
                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=10,
                        cwd="/", **user)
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


# --------------------------------------------------------------------------- runtime


def _site_dirs() -> list[str]:
    """Every site directory of this Python (they must never be visible to a child)."""
    dirs = set()
    try:
        dirs.update(site.getsitepackages())
        dirs.update(site.getsitepackages([sys.base_prefix]))
    except AttributeError:
        pass
    for scheme_vars in ({}, {"base": sys.base_prefix, "platbase": sys.base_prefix}):
        paths = sysconfig.get_paths(vars=scheme_vars) if scheme_vars else sysconfig.get_paths()
        dirs.update((paths["purelib"], paths["platlib"]))
    user = getattr(site, "USER_SITE", None)
    if user:
        dirs.add(user)
    return sorted(os.path.realpath(d) for d in dirs)


def _package_paths(names: Sequence[str]) -> dict[str, str]:
    """``{entry name: real path}`` of the allowed packages and what they need."""
    import importlib.util

    todo, seen, found = list(names), set(), {}
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        todo.extend(_DEPENDS.get(name, ()))
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            spec = None
        if spec is None:
            continue
        if spec.submodule_search_locations:
            path = os.path.realpath(list(spec.submodule_search_locations)[0])
        elif spec.origin and os.path.isfile(spec.origin):
            path = os.path.realpath(spec.origin)
        else:
            continue
        found[os.path.basename(path)] = path
        parent = os.path.dirname(path)
        for extra in os.listdir(parent):
            if extra == f"{name}.libs" or (extra.startswith(f"{name}-")
                                           and extra.endswith(".dist-info")):
                found[extra] = os.path.join(parent, extra)
    return found


def _traversable(path: str) -> bool:
    """Whether a user with no relation to the owner can enter ``path``."""
    path = os.path.realpath(path)
    for d in [Path(path), *Path(path).parents]:
        try:
            if not os.stat(d).st_mode & stat.S_IXOTH:
                return False
        except OSError:
            return False
    return True


def _readable_by_others(path: str) -> bool:
    """Whether a user with no relation to the owner can reach and read ``path``."""
    path = os.path.realpath(path)
    if not _traversable(os.path.dirname(path)):
        return False
    try:
        return bool(os.stat(path).st_mode & stat.S_IROTH)
    except OSError:
        return False


def _job_base() -> str | None:
    """Where job directories and runtime trees go when the child runs as another user.

    They must be reachable by the sandbox's user: ``$VOLVIS_RUNTIME_DIR``,
    else the temporary directory, else ``/tmp`` or ``/var/tmp``, the first one
    that every user can enter (an instructor's private ``TMPDIR`` is not).
    """
    candidates = [os.environ.get("VOLVIS_RUNTIME_DIR"), tempfile.gettempdir(), "/tmp",
                  "/var/tmp"]
    for d in candidates:
        if d and os.path.isdir(d) and os.access(d, os.W_OK) and _traversable(d):
            return d
    return None


def _mirror(src: str, dst: str, skip=frozenset()) -> None:
    """Hard-link (copy across file systems) the tree ``src`` at ``dst``."""
    if os.path.isfile(src):
        try:
            os.link(src, dst)
        except OSError:
            shutil.copy2(src, dst)
        return
    for root, dirs, files in os.walk(src):
        rel = os.path.relpath(root, src)
        dirs[:] = [d for d in dirs if not (rel == "." and d in skip)
                   and not os.path.islink(os.path.join(root, d))]
        target = dst if rel == "." else os.path.join(dst, rel)
        os.makedirs(target, mode=0o755, exist_ok=True)
        for f in files:
            s, d = os.path.join(root, f), os.path.join(target, f)
            if os.path.islink(s):
                continue
            try:
                os.link(s, d)
            except OSError:
                shutil.copy2(s, d)


@dataclass
class Runtime:
    """Where a child finds Python and the allowed packages.

    ``executable`` and ``env`` start the interpreter; ``path`` goes on its
    ``sys.path`` (the allowed packages; in the bwrap mode the path inside the
    sandbox); ``readable`` are the host paths the child may read, as
    ``(path, "ro" or "list")`` (Landlock's rules); ``binds`` (host path, sandbox path) and
    ``hide`` (sandbox paths covered with an empty mount) build bubblewrap's file system.
    """

    executable: str
    env: dict
    path: list
    readable: list
    binds: list
    hide: list
    allowed: tuple
    packages: dict
    tree: str | None = None
    child: str = str(CHILD)


_runtimes: dict[tuple, Runtime] = {}
_runtime_lock = threading.Lock()


def _multiarch_libs() -> list[str]:
    """The system's shared-library folders (the C library, libm, libstdc++, the loader)."""
    arch = sysconfig.get_config_var("MULTIARCH") or ""
    candidates = ["/lib64", "/usr/lib64"] + ([f"/lib/{arch}", f"/usr/lib/{arch}"] if arch
                                             else ["/lib", "/usr/lib"])
    found = []
    for d in candidates:
        real = os.path.realpath(d)
        if os.path.isdir(real) and real not in found:
            found.append(real)
    return found


def _stdlib_entries(stdlib: str) -> list[str]:
    return [os.path.join(stdlib, e) for e in sorted(os.listdir(stdlib))
            if e not in ("site-packages", "dist-packages")]


@dataclass
class _Install:
    """The interpreter, its standard library and the allowed packages, as files on disk."""

    executable: str
    stdlib: str
    libpython: str
    packages: dict
    env: dict
    tree: str | None = None
    child: str = str(CHILD)


def _install(allowed: tuple, tree_needed: bool) -> _Install:
    exe = os.path.realpath(sys.executable)
    stdlib = os.path.realpath(sysconfig.get_paths()["stdlib"])
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    ldlib = sysconfig.get_config_var("INSTSONAME") or ""
    libpython = os.path.realpath(os.path.join(libdir, ldlib)) if libdir and ldlib else ""
    if not (libpython and os.path.isfile(libpython)):
        libpython = ""
    packages = _package_paths(allowed)
    if not tree_needed:
        return _Install(exe, stdlib, libpython, packages, {})
    tree = tempfile.mkdtemp(prefix="volvis-runtime-", dir=_job_base())
    os.chmod(tree, 0o755)
    version = os.path.basename(stdlib)
    for sub in ("bin", "lib", "site"):
        os.makedirs(os.path.join(tree, sub), mode=0o755)
    _mirror(exe, os.path.join(tree, "bin", os.path.basename(exe)))
    _mirror(stdlib, os.path.join(tree, "lib", version), skip=_STDLIB_SKIP)
    if libpython:
        _mirror(libpython, os.path.join(tree, "lib", os.path.basename(libpython)))
    for name, path in packages.items():
        _mirror(path, os.path.join(tree, "site", name))
    # the child script too: under a private folder (mktemp -d) the sandbox user
    # cannot reach it where it is installed
    _mirror(str(CHILD), os.path.join(tree, "_child.py"))
    os.chmod(os.path.join(tree, "_child.py"), 0o644)
    for root, dirs, _ in os.walk(tree):
        for d in dirs:
            os.chmod(os.path.join(root, d), 0o755)
    return _Install(
        executable=os.path.join(tree, "bin", os.path.basename(exe)),
        stdlib=os.path.join(tree, "lib", version),
        libpython=os.path.join(tree, "lib", os.path.basename(libpython)) if libpython else "",
        packages={name: os.path.join(tree, "site", name) for name in packages},
        env={"LD_LIBRARY_PATH": os.path.join(tree, "lib")}, tree=tree,
        child=os.path.join(tree, "_child.py"))


def _runtime_for(mode: str, inst: _Install, allowed: tuple) -> Runtime:
    exe, stdlib, libpython, packages, tree = (inst.executable, inst.stdlib, inst.libpython,
                                              inst.packages, inst.tree)
    if mode == "bwrap":
        binds, hide = [], []
        if tree:
            binds.append((tree, tree))
        else:
            binds += [(exe, exe), (stdlib, stdlib)] + ([(libpython, libpython)]
                                                       if libpython else [])
            hide = [d for d in _site_dirs() if d == stdlib or d.startswith(stdlib + os.sep)]
        binds += [(p, f"/sandbox/site/{name}") for name, p in packages.items()]
        return Runtime(executable=exe, env=inst.env, path=["/sandbox/site"], readable=[],
                       binds=binds, hide=hide, allowed=allowed, packages=packages, tree=tree,
                       child=inst.child)
    readable = [(exe, "ro"), (stdlib, "list")] + [(e, "ro") for e in _stdlib_entries(stdlib)]
    readable += [(libpython, "ro")] if libpython else []
    readable += [(p, "ro") for p in ([os.path.join(tree, "site")] if tree
                                     else list(packages.values()))]
    readable += [(d, "ro") for d in _multiarch_libs()]
    for f in ("/etc/ld.so.cache", "/dev/urandom", "/dev/random", "/dev/zero",
              "/sys/devices/system/cpu", "/proc/cpuinfo", "/proc/meminfo"):
        if os.path.exists(f):
            readable.append((f, "ro"))
    path = [os.path.join(tree, "site")] if tree else []
    return Runtime(executable=exe, env=inst.env, path=path, readable=readable, binds=[],
                   hide=[], allowed=allowed, packages=packages, tree=tree, child=inst.child)


_installs: dict[tuple, _Install] = {}


def runtime(mode: str, allowed: Sequence[str] = DEFAULT_ALLOWED) -> Runtime:
    """The Python runtime of ``mode``'s children, prepared once (see the module docstring)."""
    allowed = tuple(sorted(set(allowed)))
    key = (mode, allowed, _switchable())
    with _runtime_lock:
        if key not in _runtimes:
            ikey = key[1:]
            if ikey not in _installs:
                needed = ([os.path.realpath(sys.executable), sysconfig.get_paths()["stdlib"],
                           str(CHILD)] + list(_package_paths(allowed).values()))
                tree_needed = key[2] and not all(_readable_by_others(p) for p in needed)
                _installs[ikey] = _install(allowed, tree_needed)
            _runtimes[key] = _runtime_for(mode, _installs[ikey], allowed)
        return _runtimes[key]


def release_runtime() -> None:
    """Remove every prepared runtime tree (at the end of the last session, and at exit)."""
    with _runtime_lock:
        for inst in _installs.values():
            if inst.tree:
                shutil.rmtree(inst.tree, ignore_errors=True)
        _installs.clear()
        _runtimes.clear()


_sessions = 0
_sessions_lock = threading.Lock()


@contextlib.contextmanager
def session():
    """Keep the prepared runtime while the block runs; remove it after the last one ends.

    A grading run wraps all its sandboxes in one session, so the runtime tree
    is built once and gone when the run is; sessions nest and may overlap
    across threads.
    """
    global _sessions
    with _sessions_lock:
        _sessions += 1
    try:
        yield
    finally:
        with _sessions_lock:
            _sessions -= 1
            last = _sessions == 0
            if last:
                release_runtime()


atexit.register(release_runtime)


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


def _json_depth_ok(text: str, limit: int) -> bool:
    """Whether the brackets of the JSON ``text`` nest at most ``limit`` deep (strings skipped)."""
    depth, in_string, escaped = 0, False, False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            if depth > limit:
                return False
        elif ch in "]}":
            depth -= 1
    return True


def _read_npy(archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> np.ndarray:
    """One member of a stored ``.npz``, checked before any memory is allocated for it."""
    with archive.open(info) as fh:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh)
        elif version in ((2, 0), (3, 0)):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh)
        else:
            raise ValueError(f"{info.filename}: unsupported .npy version {version}")
        if dtype.hasobject or dtype.kind not in "biufcUS":
            raise ValueError(f"{info.filename}: dtype {dtype} is not accepted")
        count = math.prod(shape)
        header = fh.tell()
        if header + count * dtype.itemsize != info.file_size:
            raise ValueError(f"{info.filename}: the header announces {count} items of "
                             f"{dtype.itemsize} bytes, the member holds "
                             f"{info.file_size - header} bytes")
        data = fh.read(count * dtype.itemsize)
    array = np.frombuffer(data, dtype=dtype, count=count).copy()
    return array.reshape(shape, order="F" if fortran else "C")


def _decode_outputs(blob: bytes | Path, token: str, n: int
                    ) -> tuple[list[CaseOutput], list[str], dict]:
    """Parse the child's results; raise ``ValueError`` when they are not what the runner writes.

    Limits at this point: the whole ``.npz`` at most :data:`MAX_OUTPUT_BYTES`
    (checked by the reader), at most :data:`MAX_OUTPUT_MEMBERS` members, every
    member stored (no decompression at all, so no zip bomb) and of the size its
    ``.npy`` header announces, the JSON record at most :data:`MAX_META_BYTES`
    and :data:`MAX_META_DEPTH` deep.
    """
    if isinstance(blob, Path):
        blob = blob.read_bytes()
    if len(blob) > MAX_OUTPUT_BYTES:
        raise ValueError("the results are larger than the grader accepts")
    try:
        archive = zipfile.ZipFile(io.BytesIO(blob))
    except zipfile.BadZipFile as exc:
        raise ValueError(f"the results are not an .npz file ({exc})") from None
    with archive:
        infos = archive.infolist()
        if len(infos) > MAX_OUTPUT_MEMBERS:
            raise ValueError(f"the results have {len(infos)} members, at most "
                             f"{MAX_OUTPUT_MEMBERS} are read")
        members = {}
        total = 0
        for info in infos:
            if info.compress_type != zipfile.ZIP_STORED or info.file_size != info.compress_size:
                raise ValueError("the results must not be compressed")
            total += info.file_size
            if total > MAX_OUTPUT_BYTES or not info.filename.endswith(".npy"):
                raise ValueError("malformed results")
            members[info.filename[:-4]] = info

        def get(key: str) -> np.ndarray:
            if key not in members:
                raise ValueError(f"the results lack {key!r}")
            return _read_npy(archive, members[key])

        if "__token__" not in members or "__meta__" not in members:
            raise ValueError("the results lack the runner's token")
        got = get("__token__")
        if got.ndim != 0 or str(got[()]) != token:
            raise ValueError("the results were not written by the grader's runner "
                             "(wrong token)")
        if members["__meta__"].file_size > MAX_META_BYTES:
            raise ValueError("the results' record is larger than the grader accepts")
        meta = get("__meta__")
        if meta.ndim != 0 or meta.dtype.kind != "U":
            raise ValueError("malformed record")
        text = str(meta[()])
        if not _json_depth_ok(text, MAX_META_DEPTH):
            raise ValueError("the results' record nests too deep")
        report = json.loads(text)
        if not isinstance(report, dict) or not isinstance(report.get("records"), list):
            raise ValueError("malformed report")
        records = report["records"]
        if len(records) != n:
            raise ValueError(f"the report has {len(records)} cases, expected {n}")
        raw_blocked = report.get("blocked_imports", [])
        blocked = [_text(b, 200) for b in (raw_blocked if isinstance(raw_blocked, list) else [])
                   if isinstance(b, str)][:20]
        outputs = []
        for i, rec in enumerate(records):
            if not isinstance(rec, dict) or rec.get("status") not in _STATUSES:
                raise ValueError(f"malformed record for case {i}")
            t = rec.get("time", 0.0)
            t = float(t) if isinstance(t, (int, float)) and math.isfinite(t) else 0.0
            err = rec.get("error", "")
            out = CaseOutput(status=rec["status"], error=_text(err if isinstance(err, str) else ""),
                             time=t, type_name=_text(rec.get("type", ""), 200))
            if out.status == "modified":
                argument = rec.get("argument")
                if type(argument) is not int or not 0 <= argument < 64:
                    raise ValueError(f"malformed record for case {i}")
                out.argument = argument
            if out.status == "ok":
                kind = rec.get("kind")
                if kind not in _KINDS:
                    raise ValueError(f"malformed kind for case {i}")
                out.kind = kind
                if kind == "array":
                    out.value = get(f"o{i}")
                elif kind == "scalar":
                    value = get(f"o{i}")
                    if value.ndim != 0 or value.dtype.kind not in "biufc":
                        raise ValueError(f"malformed scalar for case {i}")
                    out.value = value.item()
                elif kind == "tuple":
                    count = rec.get("n")
                    if type(count) is not int or not 0 <= count <= MAX_TUPLE_ITEMS:
                        raise ValueError(f"malformed tuple for case {i}")
                    out.value = tuple(get(f"o{i}_{k}") for k in range(count))
            outputs.append(out)
        extra = {k: report.get(k) for k in ("confinement", "problems")
                 if isinstance(report.get(k), list)}
    return outputs, blocked, extra


# --------------------------------------------------------------------------- processes


class _Reader(threading.Thread):
    """Drains one pipe: keeps the first ``keep`` bytes, counts (and drops) the rest."""

    def __init__(self, fd: int, keep: int, *, stop_after: int | None = None):
        super().__init__(daemon=True)
        self.fd, self.keep, self.stop_after = fd, keep, stop_after
        self.buf = bytearray()
        self.total = 0
        self.overflow = False

    def run(self):
        try:
            while True:
                chunk = os.read(self.fd, 1 << 16)
                if not chunk:
                    break
                self.total += len(chunk)
                room = self.keep - len(self.buf)
                if room > 0:
                    self.buf += chunk[:room]
                if self.stop_after is not None and self.total > self.stop_after:
                    self.overflow = True
                    break
        except OSError:
            pass
        finally:
            os.close(self.fd)

    def text(self) -> str:
        data = bytes(self.buf[:MAX_CAPTURE])
        text = data.decode("utf-8", errors="replace")
        if self.total > MAX_CAPTURE:
            text += f"\n[... {self.total - MAX_CAPTURE} more bytes of output dropped by the grader]"
        return text


_CLK = os.sysconf("SC_CLK_TCK")
_PAGE = os.sysconf("SC_PAGE_SIZE")


def _stat_fields(pid: str) -> list[str] | None:
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            data = fh.read()
    except OSError:
        return None
    close = data.rfind(b")")
    return data[close + 2:].decode().split() if close > 0 else None


class _Watch:
    """The sandbox's processes: found by user id, session or pid namespace; measured; killed."""

    def __init__(self, proc: subprocess.Popen, uid: int | None, bwrap: bool):
        self.proc, self.uid, self.bwrap = proc, uid, bwrap
        self.sid = proc.pid  # start_new_session: the child leads its own session
        self.pidns: str | None = None
        try:
            self.own_ns = os.readlink("/proc/self/ns/pid")
        except OSError:
            self.own_ns = None

    def members(self) -> dict[str, list[str]]:
        found = {}
        me = os.getpid()
        for name in os.listdir("/proc"):
            if not name.isdigit() or int(name) == me:
                continue
            fields = _stat_fields(name)
            if fields is None:
                continue
            # fields[0] is the state; ppid = [1], pgrp = [2], session = [3]
            mine = False
            if self.uid is not None:
                try:
                    mine = os.stat(f"/proc/{name}").st_uid == self.uid
                except OSError:
                    continue
            if not mine and int(fields[3]) == self.sid:
                mine = True
            if not mine and self.bwrap:
                if self.pidns is None and int(fields[1]) == self.proc.pid:
                    try:
                        ns = os.readlink(f"/proc/{name}/ns/pid")
                        if ns != self.own_ns:
                            self.pidns = ns
                    except OSError:
                        pass
                if self.pidns is not None:
                    try:
                        mine = os.readlink(f"/proc/{name}/ns/pid") == self.pidns
                    except OSError:
                        mine = False
            if mine:
                found[name] = fields
        return found

    @staticmethod
    def usage(members: dict[str, list[str]]) -> tuple[float, int, int]:
        """Summed CPU seconds (reaped children included), resident bytes, tasks."""
        ticks = rss = tasks = 0
        for fields in members.values():
            try:
                ticks += sum(int(fields[k]) for k in (11, 12, 13, 14))
                tasks += int(fields[17])
                rss += int(fields[21])
            except (IndexError, ValueError):
                continue
        return ticks / _CLK, rss * _PAGE, tasks

    def kill(self) -> None:
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        try:
            self.proc.kill()
        except OSError:
            pass
        for _ in range(100):
            # a zombie holds nothing but its pid, and it cannot be killed: only
            # its parent (the grader, or init for an orphan) can reap it
            pids = [pid for pid, f in self.members().items() if f[0] not in "ZX"]
            if not pids:
                break
            if self.uid is not None:
                # kill(-1) as the sandbox's user reaches every process of that
                # user at once, so a fork loop cannot outrun it.
                try:
                    subprocess.run(["kill", "-KILL", "-1"], user=self.uid, group=self.uid,
                                   extra_groups=[], stdin=subprocess.DEVNULL,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                   timeout=5, cwd="/")
                except (OSError, subprocess.SubprocessError):
                    pass
            for pid in pids:
                try:
                    os.kill(int(pid), signal.SIGSTOP)
                except OSError:
                    pass
            for pid in pids:
                try:
                    os.kill(int(pid), signal.SIGKILL)
                except OSError:
                    pass
            time.sleep(0.02)
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            pass


def _disk_usage(root: Path, limit_files: int = 20000) -> tuple[int, int]:
    """Bytes and entries under ``root`` (stops counting past ``limit_files`` entries)."""
    size = count = 0
    stack = [str(root)]
    while stack and count <= limit_files:
        try:
            with os.scandir(stack.pop()) as it:
                for entry in it:
                    count += 1
                    try:
                        st = entry.stat(follow_symlinks=False)
                    except OSError:
                        continue
                    size += st.st_blocks * 512
                    if stat.S_ISDIR(st.st_mode):
                        stack.append(entry.path)
        except OSError:
            continue
    return size, count


_libc = ctypes.CDLL(None, use_errno=True)


def _mount_tmpfs(path: Path, size: int, uid: int) -> bool:
    """Mount a tmpfs of ``size`` bytes on ``path`` owned by ``uid`` (root only)."""
    options = f"size={size},nr_inodes=20000,mode=0700,uid={uid},gid={uid}".encode()
    flags = 0x2 | 0x4 | 0x8  # MS_NOSUID | MS_NODEV | MS_NOEXEC
    return _libc.mount(b"tmpfs", str(path).encode(), b"tmpfs", flags, options) == 0


def _umount(path: Path) -> None:
    _libc.umount2(str(path).encode(), 2)  # MNT_DETACH


def _bwrap_command(rt: Runtime, root: Path, limits: Limits, uid_inside: int) -> list[str]:
    cmd = [shutil.which("bwrap") or "bwrap", "--die-with-parent", "--new-session",
           "--unshare-all", "--uid", str(uid_inside), "--gid", str(uid_inside),
           "--cap-drop", "ALL", "--hostname", "sandbox"]
    for d in ("/usr", "/bin", "/lib", "/lib64", "/lib32", "/sbin"):
        if os.path.islink(d):
            cmd += ["--symlink", os.readlink(d), d]
    for d in _multiarch_libs():
        cmd += ["--ro-bind", d, d]
    for f in ("/etc/ld.so.cache", "/etc/localtime"):
        if os.path.exists(f):
            cmd += ["--ro-bind", f, f]
    cmd += ["--dev", "/dev", "--proc", "/proc",
            "--perms", "1777", "--size", str(limits.disk), "--tmpfs", "/tmp",
            "--perms", "1777", "--size", str(16 * 2**20), "--tmpfs", "/dev/shm"]
    for src, dst in rt.binds:
        cmd += ["--ro-bind", src, dst]
    for h in rt.hide:
        cmd += ["--perms", "0555", "--size", "4096", "--tmpfs", h]
    cmd += ["--ro-bind", rt.child, "/sandbox/_child.py",
            "--ro-bind", str(root / "in"), "/sandbox/in",
            "--perms", "0700", "--size", str(limits.disk), "--tmpfs", "/sandbox/work",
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
        allowed: Sequence[str] | None = None, limits: Limits | None = None,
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
    allowed : sequence of str, optional
        Packages the submission may import besides the standard library
        (default :data:`DEFAULT_ALLOWED`); nothing else is on the child's path.
    limits : Limits, optional
        Resource limits; ``Limits()`` by default.
    mode : {"auto", "bwrap", "rlimits"}
        See the module docstring.

    Returns
    -------
    SandboxResult
        One :class:`CaseOutput` per case, in order, whatever the child did.
    """
    with session():
        return _run(source, function, cases, task=task, allowed=allowed, limits=limits,
                    mode=mode)


def _run(source, function, cases, *, task, allowed, limits, mode) -> SandboxResult:
    limits = Limits() if limits is None else limits
    mode = available_mode(mode)
    if not isinstance(function, str) or not function.isidentifier():
        raise ValueError(f"function must be a Python identifier, got {function!r}")
    allowed = tuple(DEFAULT_ALLOWED if allowed is None else allowed)
    n = len(cases)
    arrays, described = _encode_inputs(cases)
    rt = runtime(mode, allowed)
    token = secrets.token_hex(16)
    switch = _switchable()
    run_as = _take_uid() if switch else None
    root = Path(tempfile.mkdtemp(prefix="volvis-sandbox-",
                                 dir=_job_base() if run_as is not None else None))
    mounted = False
    confinement = []
    try:
        (root / "in").mkdir()
        (root / "in" / "submission.py").write_text(source, encoding="utf-8")
        np.savez(root / "in" / "inputs.npz", **arrays)
        os.chmod(root, 0o711)
        if run_as is not None:
            # readable by this sandbox's group alone: a classmate's sandbox running
            # at the same time cannot read this submission or its inputs
            for p, m in ((root / "in", 0o750), (root / "in" / "submission.py", 0o640),
                         (root / "in" / "inputs.npz", 0o640)):
                os.chown(p, 0, run_as)
                os.chmod(p, m)
        else:
            os.chmod(root / "in", 0o755)
            for f in ("submission.py", "inputs.npz"):
                os.chmod(root / "in" / f, 0o644)
        if mode == "bwrap":
            base = Path("/sandbox")
            work = base / "work"
            cmd = _bwrap_command(rt, root, limits, 1000 if run_as is None else run_as)
            cmd += [rt.executable, "-I", "-S", "-B", str(base / "_child.py")]
            path = list(rt.path)
            landlock = None
            confinement += ["namespaces", "tmpfs-quota"]
        else:
            base = root
            work = root / "work"
            work.mkdir()
            if run_as is not None:
                mounted = _mount_tmpfs(work, limits.disk, run_as)
                if not mounted:
                    os.chown(work, run_as, run_as)
                    os.chmod(work, 0o700)
            if mounted:
                confinement.append("tmpfs-quota")
            path = list(rt.path)
            if not path:  # the installation itself: link the allowed packages together
                site_dir = root / "in" / "site"
                site_dir.mkdir()
                for name, target in rt.packages.items():
                    os.symlink(target, site_dir / name)
                path = [str(site_dir)]
            landlock = (list(rt.readable)
                        + [(str(root / "in"), "ro"), (str(work), "rw"), (os.devnull, "rw")])
            cmd = [rt.executable, "-I", "-S", "-B", rt.child]
        home = work / "home"
        env = {
            "PATH": "/usr/bin:/bin",
            "HOME": str(home),
            "NUMBA_CACHE_DIR": str(home / "numba_cache"),
            "LANG": "C.UTF-8",
            "LC_ALL": "C.UTF-8",
            "TMPDIR": str(work),
            "MPLBACKEND": "Agg",
            "MPLCONFIGDIR": str(home / "mpl"),
            "OMP_NUM_THREADS": "1",
            "OPENBLAS_NUM_THREADS": "1",
            "MKL_NUM_THREADS": "1",
            "NUMBA_NUM_THREADS": "1",
            # an index out of range in a student's numba code raises IndexError
            # (reported as such) instead of reading or writing other memory
            "NUMBA_BOUNDSCHECK": "1",
            **rt.env,
        }
        processes = limits.processes
        if run_as is None:
            processes += _user_tasks(os.geteuid())
        spec = {
            "task": task,
            "function": function,
            "module": str(base / "in" / "submission.py"),
            "inputs": str(base / "in" / "inputs.npz"),
            "token": token,
            "allowed": list(allowed),
            "path": path,
            "landlock": landlock,
            "home": str(home),
            "cases": described,
            "limits": {
                "cpu_seconds": int(math.ceil(limits.cpu)) + 1,
                "address_space": limits.address_space,
                "file_size": limits.file_size,
                "processes": processes,
                "open_files": limits.open_files,
            },
        }
        if run_as is not None:
            confinement.append("uid")
        user = dict(user=run_as, group=run_as, extra_groups=[]) if run_as is not None else {}
        out_r, out_w = os.pipe()
        res_r, res_w = os.pipe()
        err_r, err_w = os.pipe()
        started = time.perf_counter()
        spec["result_fd"] = res_w
        try:
            proc = subprocess.Popen(
                cmd, stdin=subprocess.PIPE, stdout=out_w, stderr=err_w,
                cwd=str(work) if mode != "bwrap" else "/", env=env, start_new_session=True,
                close_fds=True, pass_fds=(res_w,), **user)
        finally:
            for fd in (out_w, err_w):
                os.close(fd)
        readers = [_Reader(out_r, MAX_CAPTURE), _Reader(err_r, MAX_CAPTURE),
                   _Reader(res_r, MAX_OUTPUT_BYTES, stop_after=MAX_OUTPUT_BYTES)]
        for r in readers:
            r.start()
        watch = _Watch(proc, run_as, mode == "bwrap")
        violation = ""
        try:
            try:
                payload = json.dumps(spec).encode()
                proc.stdin.write(payload)
                proc.stdin.close()
            except (BrokenPipeError, OSError):
                pass
            os.close(res_w)
            res_w = -1
            violation = _supervise(proc, watch, limits, work if mode != "bwrap" and not mounted
                                   else None, readers[2])
        finally:
            if res_w >= 0:
                os.close(res_w)
            members = watch.members()
            cpu, _, _ = watch.usage(members)
            watch.kill()
            for r in readers:
                r.join(timeout=5)
        wall = time.perf_counter() - started
        rc = proc.returncode
        if mode == "bwrap" and rc is not None and rc > 128:
            rc = -(rc - 128)  # bwrap exits with 128 + the signal that killed the child
        result = SandboxResult(status="ok", mode=mode, outputs=[], stdout=readers[0].text(),
                               stderr=readers[1].text(), returncode=rc, wall_time=wall,
                               cpu_time=cpu, confinement=confinement)
        if violation:
            result.status = "timeout" if violation.startswith("time limit") else "limit"
            result.message = violation
            result.outputs = _crashed(n, violation)
            return result
        blob = bytes(readers[2].buf)
        if not blob:
            result.status = "crashed"
            result.message = _describe_exit(rc, readers[1].text())
            result.outputs = _crashed(n, result.message)
            return result
        try:
            result.outputs, result.blocked_imports, extra = _decode_outputs(blob, token, n)
            result.confinement += [c for c in extra.get("confinement", [])
                                   if isinstance(c, str)][:8]
        except (ValueError, KeyError, OSError, EOFError, json.JSONDecodeError,
                zipfile.BadZipFile, RecursionError, MemoryError) as exc:
            result.status = "bad_output"
            result.message = (f"the grader could not read the results of the task: "
                              f"{_text(exc, 300)}")
            result.outputs = _crashed(n, result.message)
        return result
    finally:
        if mounted:
            _umount(root / "work")
        shutil.rmtree(root, ignore_errors=True)
        if run_as is not None:
            _give_uid(run_as)


def _supervise(proc: subprocess.Popen, watch: _Watch, limits: Limits, disk_root: Path | None,
               results: _Reader) -> str:
    """Wait for the child; return why it had to be stopped ("" when it finished)."""
    deadline = time.monotonic() + limits.wall
    while True:
        try:
            proc.wait(timeout=POLL)
            return ""
        except subprocess.TimeoutExpired:
            pass
        if time.monotonic() > deadline:
            return (f"time limit exceeded: the task did not finish within "
                    f"{limits.time_limit:g} s (the process was killed)")
        cpu, rss, tasks = watch.usage(watch.members())
        if cpu > limits.cpu:
            return (f"CPU time limit exceeded: the task's processes used {cpu:.1f} CPU "
                    f"seconds, the limit is {limits.cpu:g} (the processes were killed)")
        if rss > limits.memory:
            return (f"memory limit exceeded: the task's processes held {rss / 2**30:.2f} GiB, "
                    f"the limit is {limits.memory / 2**30:g} GiB (the processes were killed)")
        if tasks > limits.processes + 4:
            return (f"process limit exceeded: {tasks} processes and threads, the limit is "
                    f"{limits.processes} (the processes were killed)")
        if results.overflow:
            return (f"the results are larger than the grader accepts "
                    f"({MAX_OUTPUT_BYTES // 2**20} MiB; the process was killed)")
        if disk_root is not None:
            size, count = _disk_usage(disk_root)
            if size > limits.disk or count > 20000:
                return (f"disk limit exceeded: the task stored {size / 2**20:.0f} MiB in "
                        f"{count} files, the limit is {limits.disk // 2**20} MiB "
                        f"(the processes were killed)")


def _describe_exit(rc: int | None, stderr: str = "") -> str:
    if rc is None:
        return "the process did not report any result"
    if rc == 5 and "[grader] the sandbox could not be set up" in stderr:
        return "internal grader error: the sandbox could not be set up"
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
            "SIGSYS": " (a forbidden system call)",
        }.get(name, "")
        return f"the process was killed by {name}{hint} before it reported its results"
    return (f"the process exited with status {rc} before it reported its results "
            f"(did the code call os._exit or exit the interpreter?)")
