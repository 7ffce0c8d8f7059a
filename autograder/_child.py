"""The program a sandbox child runs: confine itself, load the student's code, call one function.

This file is executed as a script (``python -I -S -B _child.py``), never
imported by the grader, and it imports nothing from ``autograder`` or
``volvis_ref``: the child must start fast and must not see the grader's code.

Order of events, all before any student code runs:

1. read the whole job (JSON on stdin, at most :data:`MAX_SPEC` bytes);
2. set the resource limits (``RLIMIT_CPU``, ``RLIMIT_AS``, ``RLIMIT_NPROC``,
   ``RLIMIT_FSIZE``, ``RLIMIT_NOFILE``, ``RLIMIT_CORE``);
3. in the weak mode, restrict the file system with Landlock (where the kernel
   has it): read-only access to the Python runtime, the allowed packages and
   the job's inputs, read-write access to the work directory only, no TCP,
   no signals or abstract sockets outside the sandbox;
4. set ``no_new_privs`` and install the seccomp filter (:func:`_seccomp_program`);
5. put the allowed packages' directory on ``sys.path`` (nothing else is there:
   the interpreter runs with ``-I -S``), import numpy, read the inputs.

The parent (:mod:`autograder.sandbox`) has already started this process as an
unprivileged user with no capabilities (when the grader is root), inside
bubblewrap's namespaces in the strong mode.

Protocol:

stdin
    One JSON object: task and function names, the module's path, the inputs'
    path, a random token, the limits, the confinement to apply, and for each
    case how its arguments are stored in the inputs ``.npz``.
inputs ``.npz``
    The arguments of every case, loaded with ``allow_pickle=False``.
result file descriptor (``result_fd`` in the job)
    The results, written once after the last case as an uncompressed ``.npz``:
    ``__token__``, ``__meta__`` (JSON: one record per case) and the returned
    arrays ``o<case>`` or ``o<case>_<item>``. Nothing is ever reported through
    stdout or stderr; they are only captured as feedback for the student.

The process ends with ``os._exit`` so that no ``atexit`` handler registered by
student code runs after the results are written.
"""

import ctypes
import importlib.abc
import importlib.util
import io
import json
import os
import platform
import resource
import struct
import sys
import time
import traceback

MAX_TEXT = 4000
#: Items of a returned list or tuple (a list of polylines, a tuple of arrays).
MAX_ITEMS = 2048
#: Largest job description read from stdin (bytes).
MAX_SPEC = 64 * 2**20

_libc = ctypes.CDLL(None, use_errno=True)
_libc.syscall.restype = ctypes.c_long
_libc.prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong,
                        ctypes.c_ulong]

PR_SET_NO_NEW_PRIVS = 38
PR_SET_SECCOMP = 22
SECCOMP_MODE_FILTER = 2


def _limit(which, soft, hard=None):
    hard = soft if hard is None else hard
    try:
        resource.setrlimit(which, (soft, hard))
    except (ValueError, OSError):
        pass


def _apply_limits(limits):
    _limit(resource.RLIMIT_CORE, 0)
    cpu = int(limits["cpu_seconds"])
    _limit(resource.RLIMIT_CPU, cpu, cpu + 1)
    _limit(resource.RLIMIT_AS, int(limits["address_space"]))
    _limit(resource.RLIMIT_FSIZE, int(limits["file_size"]))
    _limit(resource.RLIMIT_NPROC, int(limits["processes"]))
    _limit(resource.RLIMIT_NOFILE, int(limits["open_files"]))


# --------------------------------------------------------------------------- seccomp

# Syscalls the child never needs and that would let it reach outside: file
# handles (open_by_handle_at opens any inode of a mounted file system),
# tracing and reading other processes' memory, namespaces and mounts, kernel
# keyrings, BPF, perf, modules and kexec, io_uring (which bypasses seccomp),
# SysV IPC and POSIX message queues (they outlive the process), new sessions
# (each would get its own scheduler group and escape the CPU share), and
# swap, reboot, clock and accounting calls. Numbers per architecture.
_MACHINES = ("x86_64", "aarch64")
#: Syscall name -> its number on each of :data:`_MACHINES` (None: the machine has no such call).
_DENIED_CALLS = {
    "open_by_handle_at": (304, 265), "name_to_handle_at": (303, 264), "ptrace": (101, 117),
    "process_vm_readv": (310, 270), "process_vm_writev": (311, 271), "kcmp": (312, 272),
    "mount": (165, 40), "umount2": (166, 39), "pivot_root": (155, 41), "chroot": (161, 51),
    "unshare": (272, 97), "setns": (308, 268), "bpf": (321, 280), "perf_event_open": (298, 241),
    "keyctl": (250, 219), "add_key": (248, 217), "request_key": (249, 218),
    "kexec_load": (246, 104), "kexec_file_load": (320, 294), "init_module": (175, 105),
    "finit_module": (313, 273), "delete_module": (176, 106), "userfaultfd": (323, 282),
    "io_uring_setup": (425, 425), "io_uring_enter": (426, 426), "io_uring_register": (427, 427),
    "open_tree": (428, 428), "move_mount": (429, 429), "fsopen": (430, 430), "fsconfig": (431, 431),
    "fsmount": (432, 432), "fspick": (433, 433), "mount_setattr": (442, 442), "shmget": (29, 194),
    "semget": (64, 190), "msgget": (68, 186), "mq_open": (240, 180), "setsid": (112, 157),
    "swapon": (167, 224), "swapoff": (168, 225), "reboot": (169, 142), "acct": (163, 89),
    "settimeofday": (164, 170), "clock_settime": (227, 112), "clock_adjtime": (305, 266),
    "adjtimex": (159, 171), "syslog": (103, 116), "quotactl": (179, 60), "iopl": (172, None),
    "ioperm": (173, None), "personality": (135, 92), "lookup_dcookie": (212, 18),
    "vhangup": (153, 58), "pidfd_getfd": (438, 438),
}
_DENIED = {machine: {name: numbers[i] for name, numbers in _DENIED_CALLS.items()
                      if numbers[i] is not None}
           for i, machine in enumerate(_MACHINES)}
_ARCH = {"x86_64": 0xC000003E, "aarch64": 0xC00000B7}
_CLONE = {"x86_64": 56, "aarch64": 220}
_CLONE3 = 435
_SOCKET = {"x86_64": 41, "aarch64": 198}
_IOCTL = {"x86_64": 16, "aarch64": 29}
#: CLONE_NEWNS | NEWCGROUP | NEWUTS | NEWIPC | NEWUSER | NEWPID | NEWNET | NEWTIME.
_CLONE_NAMESPACES = 0x00020000 | 0x02000000 | 0x04000000 | 0x08000000 | 0x10000000 \
    | 0x20000000 | 0x40000000 | 0x00000080
TIOCSTI = 0x5412
AF_UNIX = 1
EPERM = 1
ENOSYS = 38

_RET_ALLOW = 0x7FFF0000
_RET_KILL_PROCESS = 0x80000000


def _seccomp_program(machine):
    """The BPF program: deny the calls in :data:`_DENIED` with EPERM, allow the rest.

    Also denied: ``clone`` with any namespace flag, ``socket`` outside
    ``AF_UNIX`` (no network even without a network namespace), the
    ``TIOCSTI`` ioctl (typing into a terminal), and the x32 ABI; ``clone3``
    answers ``ENOSYS`` (its flags sit in memory a filter cannot read, and the C
    library then falls back to ``clone``). A foreign architecture kills the
    process.
    """
    ld, jeq, jset, jge, ret = 0x20, 0x15, 0x45, 0x35, 0x06
    deny, nosys = 0x00050000 | EPERM, 0x00050000 | ENOSYS
    prog = []

    def op(code, k, jt=0, jf=0):
        prog.append(struct.pack("HBBI", code, jt, jf, k))

    op(ld, 4)                                   # seccomp_data.arch
    op(jeq, _ARCH[machine], 1, 0)
    op(ret, _RET_KILL_PROCESS)
    op(ld, 0)                                   # seccomp_data.nr
    op(jge, 0x40000000, 0, 1)                   # x32 system calls
    op(ret, deny)
    op(jeq, _CLONE3, 0, 1)
    op(ret, nosys)
    for nr in sorted(set(_DENIED[machine].values())):
        op(jeq, nr, 0, 1)
        op(ret, deny)
    # clone(flags, ...): flags are the first argument (low word at offset 16)
    op(jeq, _CLONE[machine], 0, 3)
    op(ld, 16)
    op(jset, _CLONE_NAMESPACES, 0, 1)
    op(ret, deny)
    op(ld, 0)
    op(jeq, _SOCKET[machine], 0, 3)
    op(ld, 16)                                  # socket(domain, ...)
    op(jeq, AF_UNIX, 1, 0)
    op(ret, deny)
    op(ld, 0)
    op(jeq, _IOCTL[machine], 0, 3)
    op(ld, 24)                                  # ioctl(fd, request, ...)
    op(jeq, TIOCSTI, 0, 1)
    op(ret, deny)
    op(ret, _RET_ALLOW)
    return b"".join(prog)


def _install_seccomp():
    machine = platform.machine()
    if machine not in _ARCH:
        return f"seccomp: unsupported architecture {machine}"
    code = _seccomp_program(machine)
    buf = ctypes.create_string_buffer(code, len(code))

    class FProg(ctypes.Structure):
        _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.c_void_p)]

    prog = FProg(len(code) // 8, ctypes.cast(buf, ctypes.c_void_p))
    if _libc.prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, ctypes.addressof(prog), 0, 0) != 0:
        return f"seccomp: {os.strerror(ctypes.get_errno())}"
    return None


# --------------------------------------------------------------------------- landlock

_LL_CREATE, _LL_ADD_RULE, _LL_RESTRICT = 444, 445, 446
_LL_VERSION = 1
_FS_EXECUTE, _FS_WRITE_FILE, _FS_READ_FILE, _FS_READ_DIR = 1, 2, 4, 8
_FS_TRUNCATE = 1 << 14
_FS_IOCTL_DEV = 1 << 15
_FS_FILE_RIGHTS = _FS_EXECUTE | _FS_WRITE_FILE | _FS_READ_FILE | _FS_TRUNCATE
_FS_READ = _FS_EXECUTE | _FS_READ_FILE | _FS_READ_DIR


def _landlock(rules):
    """Allow only ``rules`` (``[(path, "ro", "list" or "rw")]``) for the rest of this process.

    ``"list"`` lets the child list a folder's names (and those of the folders
    below it) without reading any file in it: the standard library's folder
    must be listable for imports, its ``site-packages`` must not be readable.

    Returns ``None`` when the restriction holds, else why it could not be set
    (an old kernel, or a container whose own filter refuses the calls).
    """
    abi = _libc.syscall(_LL_CREATE, None, ctypes.c_size_t(0), ctypes.c_uint32(_LL_VERSION))
    if abi < 1:
        return f"landlock: not available ({os.strerror(ctypes.get_errno())})"
    handled = (1 << 13) - 1                     # ABI 1: execute ... make_sym
    if abi >= 2:
        handled |= 1 << 13                      # refer
    if abi >= 3:
        handled |= _FS_TRUNCATE
    if abi >= 5:
        handled |= _FS_IOCTL_DEV
    attr = struct.pack("Q", handled)
    if abi >= 4:
        attr += struct.pack("Q", 0b11)          # no TCP bind or connect
    if abi >= 6:
        attr += struct.pack("Q", 0b11)          # scoped: abstract sockets, signals
    attr_buf = ctypes.create_string_buffer(attr, len(attr))
    fd = _libc.syscall(_LL_CREATE, attr_buf, ctypes.c_size_t(len(attr)), ctypes.c_uint32(0))
    if fd < 0:
        return f"landlock: {os.strerror(ctypes.get_errno())}"
    read_write = handled & ~(1 << 13)
    try:
        for path, access in rules:
            try:
                pfd = os.open(path, os.O_PATH | os.O_CLOEXEC)
            except OSError:
                continue
            try:
                is_dir = os.path.isdir(path)
                allowed = {"ro": _FS_READ, "list": _FS_READ_DIR}.get(access, read_write) & handled
                if not is_dir:
                    allowed &= _FS_FILE_RIGHTS | _FS_IOCTL_DEV
                rule = struct.pack("=Qi", allowed, pfd)
                rule_buf = ctypes.create_string_buffer(rule, len(rule))
                if _libc.syscall(_LL_ADD_RULE, ctypes.c_int(fd), ctypes.c_int(1), rule_buf,
                                 ctypes.c_uint32(0)) != 0:
                    return f"landlock: rule for {path}: {os.strerror(ctypes.get_errno())}"
            finally:
                os.close(pfd)
        if _libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
            return "landlock: no_new_privs could not be set"
        if _libc.syscall(_LL_RESTRICT, ctypes.c_int(fd), ctypes.c_uint32(0)) != 0:
            return f"landlock: {os.strerror(ctypes.get_errno())}"
    finally:
        os.close(fd)
    return None


def _drop_capabilities():
    """Give up every capability for good (root in a rootless container still holds them).

    The bounding set is emptied first, so that executing a program as uid 0
    cannot give any back; then the ambient, effective, permitted and
    inheritable sets are cleared. A process without capabilities has nothing
    to drop and no error is reported.
    """
    for cap in range(64):
        if _libc.prctl(24, cap, 0, 0, 0) != 0:  # PR_CAPBSET_DROP
            break
    _libc.prctl(47, 4, 0, 0, 0)  # PR_CAP_AMBIENT, PR_CAP_AMBIENT_CLEAR_ALL

    class Header(ctypes.Structure):
        _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]

    class Data(ctypes.Structure):
        _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32),
                    ("inheritable", ctypes.c_uint32)]

    data = (Data * 2)()
    _libc.capset(ctypes.byref(Header(0x20080522, 0)), data)  # _LINUX_CAPABILITY_VERSION_3
    _libc.capget(ctypes.byref(Header(0x20080522, 0)), data)
    return not any(d.effective or d.permitted for d in data)


def _confine(spec):
    """Apply the job's confinement; returns what was applied and what failed."""
    applied, problems = [], []
    if _drop_capabilities():
        applied.append("no_capabilities")
    else:
        problems.append("capabilities could not be dropped")
    rules = spec.get("landlock")
    if rules:
        problem = _landlock([(str(p), str(a)) for p, a in rules])
        (problems.append(problem) if problem else applied.append("landlock"))
    if _libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) == 0:
        applied.append("no_new_privs")
    else:
        problems.append("no_new_privs could not be set")
    problem = _install_seccomp()
    (problems.append(problem) if problem else applied.append("seccomp"))
    return applied, problems


# --------------------------------------------------------------------------- imports


class _NotAvailable(importlib.abc.MetaPathFinder):
    """Last on ``sys.meta_path``: explains a module that is not on the sandbox's path.

    This is a message, not a barrier: the packages that are not allowed are
    simply not there (bubblewrap does not mount them; Landlock does not let
    the child read them).
    """

    def __init__(self, allowed, task):
        self.allowed = ", ".join(allowed)
        self.task = task
        self.attempts = []

    def find_spec(self, fullname, path=None, target=None):
        if "." in fullname:
            return None
        self.attempts.append(fullname)
        raise ModuleNotFoundError(
            f"No module named {fullname!r}: while {self.task!r} is graded only the "
            f"standard library and {self.allowed} can be imported (the reference library "
            f"volvis_ref and other toolkits are not available; write the function yourself)",
            name=fullname)


def _pristine(arg):
    """A copy of an array argument (or list of arrays) to compare with after the call."""
    if isinstance(arg, list):
        return [_pristine(a) for a in arg]
    copy = getattr(arg, "copy", None)
    return copy() if copy is not None and hasattr(arg, "tobytes") else None


def _changed(arg, before):
    """Whether the call wrote into ``arg`` (bit for bit, shape or dtype)."""
    if before is None:
        return False
    if isinstance(before, list):
        return (not isinstance(arg, list) or len(arg) != len(before)
                or any(_changed(a, b) for a, b in zip(arg, before)))
    try:
        return (arg.shape != before.shape or arg.dtype != before.dtype
                or arg.tobytes() != before.tobytes())
    except Exception:  # noqa: BLE001 - whatever the student turned it into
        return True


def _text(value, limit=MAX_TEXT):
    value = str(value)
    return value if len(value) <= limit else value[:limit] + " [...]"


def _format_exception(exc):
    lines = traceback.format_exception(type(exc), exc, exc.__traceback__)
    # Drop the frames of this runner: the student only needs their own code.
    keep = [ln for ln in lines if "_child.py" not in ln and "<frozen importlib" not in ln]
    return _text("".join(keep).strip(), MAX_TEXT)


def _read_spec():
    chunks, size = [], 0
    while True:
        chunk = os.read(0, 1 << 20)
        if not chunk:
            break
        size += len(chunk)
        if size > MAX_SPEC:
            os._exit(4)
        chunks.append(chunk)
    return json.loads(b"".join(chunks).decode("utf-8"))


def main():
    spec = _read_spec()
    try:
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)
        os.close(null)
        sys.stdin = open(0, closefd=False)
    except OSError:
        pass
    result_fd = int(spec["result_fd"])
    os.set_inheritable(result_fd, False)
    _apply_limits(spec["limits"])
    applied, problems = _confine(spec)
    if spec.get("require") and problems:
        os.write(2, ("[grader] the sandbox could not be set up: " + "; ".join(problems)
                     + "\n").encode())
        os._exit(5)
    for entry in spec.get("path", []):
        sys.path.append(entry)

    import numpy as np

    savez = np.savez
    asarray = np.asarray
    ndarray = np.ndarray
    generic = np.generic
    load = np.load
    dumps = json.dumps
    perf = time.perf_counter
    exit_now = os._exit
    write = os.write
    token = spec["token"]

    explain = _NotAvailable(spec.get("allowed", []), spec["task"])
    sys.meta_path.append(explain)

    with load(spec["inputs"], allow_pickle=False) as data:
        arrays = {key: data[key] for key in data.files}

    def decode(arg, arrays):
        kind = arg["kind"]
        if kind == "array":
            return arrays[arg["key"]].copy()
        if kind == "scalar":
            return arrays[arg["key"]].item()
        if kind == "tuple":
            return tuple(arrays[arg["key"]].tolist())
        if kind == "arrays":
            return [arrays[f"{arg['key']}_{i}"].copy() for i in range(arg["n"])]
        raise ValueError(f"unknown argument kind {kind!r}")

    cases = [[decode(a, arrays) for a in case["args"]] for case in spec["cases"]]
    del arrays

    records = []
    outputs = {}
    load_error = None
    fn = None
    module_ok = False
    module_started = perf()
    try:
        module_spec = importlib.util.spec_from_file_location("submission", spec["module"])
        module = importlib.util.module_from_spec(module_spec)
        sys.modules["submission"] = module
        module_spec.loader.exec_module(module)
        module_ok = True
        fn = getattr(module, spec["function"], None)
        skipped = getattr(module, "__volvis_skipped__", None)
        reason = skipped.get(spec["function"]) if type(skipped) is dict else None
        if fn is None and isinstance(reason, str):
            load_error = ("load", f"the definition of {spec['function']!r} failed: {reason}")
        elif fn is None:
            load_error = ("missing", f"no function named {spec['function']!r} was found "
                                     f"in the submission")
        elif not callable(fn):
            load_error = ("missing", f"{spec['function']!r} is not a function "
                                     f"(it is a {type(fn).__name__})")
    except BaseException as exc:  # noqa: BLE001 - any failure of student code is reported
        kind = "exit" if isinstance(exc, SystemExit) else "load"
        load_error = (kind, _format_exception(exc))
    load_time = perf() - module_started
    skipped_names = {}
    try:
        found = vars(module).get("__volvis_skipped__") if module_ok else None
        if type(found) is dict:
            skipped_names = {k: v for k, v in found.items() if type(k) is str}
    except BaseException:  # noqa: BLE001
        skipped_names = {}

    def encode(index, value):
        if isinstance(value, ndarray) or isinstance(value, generic):
            arr = asarray(value)
        elif isinstance(value, (bool, int, float, complex)):
            return {"kind": "scalar"}, {f"o{index}": asarray(value)}
        elif isinstance(value, (tuple, list)) and not value:
            return {"kind": "tuple", "n": 0, "type": type(value).__name__}, {}
        elif isinstance(value, (tuple, list)) and value and all(
                isinstance(v, (ndarray, generic, bool, int, float, complex, list, tuple))
                for v in value) and any(isinstance(v, ndarray) for v in value):
            if len(value) > MAX_ITEMS:
                return {"kind": "other",
                        "type": f"{type(value).__name__} of {len(value)} items"}, {}
            items = {}
            for k, v in enumerate(value):
                a = asarray(v)
                if a.dtype.hasobject:
                    return {"kind": "other", "type": f"{type(value).__name__} holding "
                                                     f"{type(v).__name__}"}, {}
                items[f"o{index}_{k}"] = a
            return {"kind": "tuple", "n": len(value), "type": type(value).__name__}, items
        elif isinstance(value, (tuple, list)):
            try:
                arr = asarray(value)
            except Exception:  # noqa: BLE001
                return {"kind": "other", "type": type(value).__name__}, {}
        elif value is None:
            return {"kind": "none", "type": "NoneType"}, {}
        else:
            return {"kind": "other", "type": _text(type(value).__name__, 200)}, {}
        if arr.dtype.hasobject:
            return {"kind": "other", "type": _text(type(value).__name__, 200)}, {}
        if arr.ndim == 0 and not isinstance(value, ndarray):
            return {"kind": "scalar"}, {f"o{index}": arr}
        return {"kind": "array", "type": type(value).__name__}, {f"o{index}": asarray(arr)}

    for index, args in enumerate(cases):
        if load_error is not None:
            records.append({"status": load_error[0], "error": load_error[1], "time": 0.0})
            continue
        pristine = [_pristine(a) for a in args]
        started = perf()
        try:
            value = fn(*args)
        except NotImplementedError as exc:
            records.append({"status": "not_implemented", "error": _text(exc, 500),
                            "time": perf() - started})
            continue
        except SystemExit as exc:
            records.append({"status": "exit",
                            "error": f"the function called sys.exit({exc.code!r})",
                            "time": perf() - started})
            continue
        except MemoryError:
            records.append({"status": "error", "error": "MemoryError: the function tried to "
                            "allocate more memory than the grader allows",
                            "time": perf() - started})
            continue
        except BaseException as exc:  # noqa: BLE001
            text = _format_exception(exc)
            missing = getattr(exc, "name", None) if isinstance(exc, NameError) else None
            if isinstance(missing, str) and isinstance(skipped_names.get(missing), str):
                text += (f"\n({missing!r} is not defined because its definition failed: "
                         f"{_text(skipped_names[missing], 500)})")
            records.append({"status": "error", "error": text, "time": perf() - started})
            continue
        elapsed = perf() - started
        changed = [k for k, (a, p) in enumerate(zip(args, pristine)) if _changed(a, p)]
        if changed:
            records.append({"status": "modified", "argument": changed[0], "time": elapsed,
                            "error": f"the function changed its argument {changed[0]} in place"})
            continue
        try:
            meta, arrays_out = encode(index, value)
        except BaseException as exc:  # noqa: BLE001
            meta, arrays_out = {"kind": "other", "type": "?",
                                "error": _format_exception(exc)}, {}
        meta.update(status="ok", time=elapsed)
        records.append(meta)
        outputs.update(arrays_out)

    report = {"records": records, "blocked_imports": sorted(set(explain.attempts))[:20],
              "load_time": load_time, "confinement": applied, "problems": problems}
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except BaseException:  # noqa: BLE001
        pass
    try:
        buffer = io.BytesIO()
        savez(buffer, __token__=asarray(token), __meta__=asarray(dumps(report)), **outputs)
        view = memoryview(buffer.getbuffer())
        while view:
            view = view[write(result_fd, view):]
    except BaseException as exc:  # noqa: BLE001
        try:
            write(2, f"\n[grader] could not write the results: {exc}\n".encode())
        except OSError:
            pass
        exit_now(3)
    exit_now(0)


if __name__ == "__main__":
    main()
