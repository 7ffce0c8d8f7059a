"""The program a sandbox child runs: load the student's code, call one function on each case.

This file is executed as a script (``python -I -B _child.py``), never imported
by the grader, and it imports nothing from ``autograder`` or ``volvis_ref``:
the child must start fast and must not see the grader's code or data.

Protocol (the parent is :mod:`autograder.sandbox`):

stdin
    One JSON object, read completely before any student code runs: the task
    name, the function name, the path of the student's module, the path of the
    inputs ``.npz``, the path of the output ``.npz``, a random token, the
    resource limits, the module prefixes that must not be imported, and for
    each case how its arguments are stored in the ``.npz``.
inputs ``.npz``
    The arguments of every case, loaded with ``allow_pickle=False``.
output ``.npz``
    Written once, after the last case, with the captured ``numpy.savez``:
    ``__token__`` (the token from stdin), ``__meta__`` (JSON: one record per
    case with its status, the kind of value returned, the error text) and the
    returned arrays ``o<case>`` or ``o<case>_<item>`` for tuples.

Nothing is ever reported through stdout or stderr; they are only captured
as feedback for the student. The process ends with ``os._exit`` so that no
``atexit`` handler registered by student code runs after the output is written.
"""

import importlib.abc
import importlib.util
import json
import os
import resource
import sys
import time
import traceback

MAX_TEXT = 4000
MAX_ITEMS = 32


def _limit(which, soft, hard=None):
    hard = soft if hard is None else hard
    try:
        resource.setrlimit(which, (soft, hard))
    except (ValueError, OSError):
        pass


def _drop_privileges(uid):
    """Become ``uid`` (not root), keeping only the capability to read files.

    Python may be installed where only root can read (``/root/.pyenv``), so
    ``CAP_DAC_READ_SEARCH`` stays; everything else goes, ``no_new_privs`` stops
    set-uid programs from giving it back, and ``RLIMIT_NPROC`` now applies.
    """
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(8, 1, 0, 0, 0) != 0:  # PR_SET_KEEPCAPS
        return False
    os.setgroups([])
    os.setresgid(uid, uid, uid)
    os.setresuid(uid, uid, uid)

    class Header(ctypes.Structure):
        _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]

    class Data(ctypes.Structure):
        _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32),
                    ("inheritable", ctypes.c_uint32)]

    header = Header(0x20080522, 0)  # _LINUX_CAPABILITY_VERSION_3
    data = (Data * 2)()
    data[0].effective = data[0].permitted = 1 << 2  # CAP_DAC_READ_SEARCH
    libc.capset(ctypes.byref(header), data)
    libc.prctl(38, 1, 0, 0, 0)  # PR_SET_NO_NEW_PRIVS
    return os.geteuid() == uid


def _apply_limits(limits):
    _limit(resource.RLIMIT_CORE, 0)
    cpu = int(limits["cpu_seconds"])
    _limit(resource.RLIMIT_CPU, cpu, cpu + 1)
    _limit(resource.RLIMIT_AS, int(limits["address_space"]))
    _limit(resource.RLIMIT_FSIZE, int(limits["file_size"]))
    _limit(resource.RLIMIT_NPROC, int(limits["processes"]))
    _limit(resource.RLIMIT_NOFILE, int(limits["open_files"]))


class _Refuse(importlib.abc.MetaPathFinder):
    """Refuses to import the reference implementation of the graded task."""

    def __init__(self, prefixes, task):
        self.prefixes = tuple(prefixes)
        self.task = task
        self.attempts = []

    def find_spec(self, fullname, path=None, target=None):
        for prefix in self.prefixes:
            if fullname == prefix or fullname.startswith(prefix + "."):
                self.attempts.append(fullname)
                raise ImportError(
                    f"{fullname} cannot be imported while task {self.task!r} is graded: "
                    f"it contains the reference solution. Write the function yourself "
                    f"(numpy, and numba or scipy if you like).",
                    name=fullname)
        return None


def _text(value, limit=MAX_TEXT):
    value = str(value)
    return value if len(value) <= limit else value[:limit] + " [...]"


def _format_exception(exc):
    lines = traceback.format_exception(type(exc), exc, exc.__traceback__)
    # Drop the frames of this runner: the student only needs their own code.
    keep = [ln for ln in lines if "_child.py" not in ln and "<frozen importlib" not in ln]
    return _text("".join(keep).strip(), MAX_TEXT)


def main():
    spec = json.loads(sys.stdin.read())
    sys.stdin.close()
    try:
        sys.stdin = open(os.devnull)
    except OSError:
        pass
    _apply_limits(spec["limits"])
    if spec.get("run_as") is not None and os.geteuid() == 0:
        try:
            _drop_privileges(int(spec["run_as"]))
        except OSError:
            pass

    import numpy as np

    savez = np.savez
    asarray = np.asarray
    ndarray = np.ndarray
    generic = np.generic
    load = np.load
    dumps = json.dumps
    perf = time.perf_counter
    exit_now = os._exit
    token = spec["token"]
    output_path = spec["output"]

    refuse = _Refuse(spec["blocked"], spec["task"])
    sys.meta_path.insert(0, refuse)
    for name in list(sys.modules):
        if any(name == p or name.startswith(p + ".") for p in refuse.prefixes):
            del sys.modules[name]

    with load(spec["inputs"], allow_pickle=False) as data:
        arrays = {key: data[key] for key in data.files}

    def decode(arg):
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

    cases = [[decode(a) for a in case["args"]] for case in spec["cases"]]
    del arrays

    records = []
    outputs = {}
    load_error = None
    fn = None
    module_started = perf()
    try:
        module_spec = importlib.util.spec_from_file_location("submission", spec["module"])
        module = importlib.util.module_from_spec(module_spec)
        sys.modules["submission"] = module
        module_spec.loader.exec_module(module)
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

    def encode(index, value):
        if isinstance(value, ndarray) or isinstance(value, generic):
            arr = asarray(value)
        elif isinstance(value, (bool, int, float, complex)):
            return {"kind": "scalar"}, {f"o{index}": asarray(value)}
        elif isinstance(value, (tuple, list)) and value and all(
                isinstance(v, (ndarray, generic, bool, int, float, complex, list, tuple))
                for v in value) and any(isinstance(v, ndarray) for v in value):
            if len(value) > MAX_ITEMS:
                return {"kind": "other", "type": f"{type(value).__name__} of {len(value)} items"}, {}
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
            records.append({"status": "error", "error": _format_exception(exc),
                            "time": perf() - started})
            continue
        elapsed = perf() - started
        try:
            meta, arrays_out = encode(index, value)
        except BaseException as exc:  # noqa: BLE001
            meta, arrays_out = {"kind": "other", "type": "?",
                                "error": _format_exception(exc)}, {}
        meta.update(status="ok", time=elapsed)
        records.append(meta)
        outputs.update(arrays_out)

    report = {"records": records, "blocked_imports": sorted(set(refuse.attempts)),
              "load_time": load_time}
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except BaseException:  # noqa: BLE001
        pass
    try:
        savez(output_path, __token__=asarray(token), __meta__=asarray(dumps(report)), **outputs)
    except BaseException as exc:  # noqa: BLE001
        try:
            os.write(2, f"\n[grader] could not write the results: {exc}\n".encode())
        except OSError:
            pass
        exit_now(3)
    exit_now(0)


if __name__ == "__main__":
    main()
