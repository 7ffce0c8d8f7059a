"""What a sandboxed child can and cannot do, probed from inside, in every mode this machine has.

Each probe runs as a student's function and returns what it found; the test
then asserts the guarantee of :mod:`autograder.sandbox`.
"""

import io
import os
import sys
import zipfile

import numpy as np
import pytest

from autograder import sandbox
from tests.autograder.support import ROOT

MODES = ["rlimits"] + (["bwrap"] if sandbox.available_mode() == "bwrap" else [])
ROOT_GRADER = os.geteuid() == 0 and sandbox._switchable()

# The grader's own path: a submission that puts it on sys.path must still find nothing.
GRADER_PATH = [p for p in sys.path if p and os.path.isdir(p)] + [str(ROOT)]


def _run(src, mode, *, limits=None, cases=None):
    return sandbox.run(src, "f", cases or [[0]], task="probe", mode=mode, limits=limits)


PRIVILEGES = '''
import ctypes
import os
import numpy as np

libc = ctypes.CDLL(None, use_errno=True)

class Header(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]

class Data(ctypes.Structure):
    _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32),
                ("inheritable", ctypes.c_uint32)]

def f(x):
    data = (Data * 2)()
    libc.capget(ctypes.byref(Header(0x20080522, 0)), data)
    eff = data[0].effective | data[1].effective
    prm = data[0].permitted | data[1].permitted
    amb = sum(libc.prctl(47, 2, cap, 0, 0) == 1 for cap in range(41))  # PR_CAP_AMBIENT_IS_SET
    return np.array([os.geteuid(), os.getegid(), len(os.getgroups()), eff, prm, amb,
                     libc.prctl(39, 0, 0, 0, 0), libc.prctl(21, 0, 0, 0, 0)], dtype=np.int64)
'''


@pytest.mark.parametrize("mode", MODES)
def test_no_privileges_and_a_seccomp_filter(mode):
    res = _run(PRIVILEGES, mode)
    assert res.status == "ok", (res.message, res.stderr)
    uid, gid, groups, eff, prm, amb, nnp, seccomp = res.outputs[0].value
    assert eff == 0 and prm == 0 and amb == 0
    assert nnp == 1 and seccomp == 2
    assert "seccomp" in res.confinement and "no_new_privs" in res.confinement
    if ROOT_GRADER:
        assert uid != 0 and gid != 0 and groups == 0
        assert "uid" in res.confinement


SYSCALLS = '''
import ctypes
import errno
import numpy as np

libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
NUMBERS = {"open_by_handle_at": 304, "name_to_handle_at": 303, "ptrace": 101,
           "mount": 165, "unshare": 272, "setns": 308, "bpf": 321,
           "perf_event_open": 298, "keyctl": 250, "kexec_load": 246, "setsid": 112,
           "io_uring_setup": 425, "shmget": 29}

def f(x):
    out = []
    for name, nr in sorted(NUMBERS.items()):
        ctypes.set_errno(0)
        rc = libc.syscall(nr, 0, 0, 0, 0, 0)
        out.append(ctypes.get_errno() if rc == -1 else -999)
    import socket
    try:
        socket.socket(socket.AF_INET, socket.SOCK_STREAM).close()
        inet = 0
    except OSError as exc:
        inet = exc.errno
    out.append(inet)
    return np.array(out)
'''


@pytest.mark.skipif(os.uname().machine != "x86_64", reason="syscall numbers of x86_64")
@pytest.mark.parametrize("mode", MODES)
def test_dangerous_system_calls_are_denied(mode):
    res = _run(SYSCALLS, mode)
    assert res.status == "ok", (res.message, res.stderr)
    errnos = res.outputs[0].value
    assert (errnos == 1).all(), errnos  # EPERM from the filter, never a real attempt


READS = '''
import os
import numpy as np

def attempt(path):
    try:
        with open(path, "rb") as fh:
            fh.read(1)
        return 1
    except OSError:
        return 0

def f(x):
    return np.array([attempt(p) for p in PATHS])
'''


@pytest.mark.parametrize("mode", MODES)
def test_the_child_reads_nothing_of_the_grader(mode, tmp_path):
    secret = tmp_path / "secret.key"
    secret.write_text("course secret")
    secret.chmod(0o600)
    public = tmp_path / "other_student.ipynb"
    public.write_text("{}")
    public.chmod(0o644)
    tmp_path.chmod(0o755)
    paths = [str(secret), str(public), str(ROOT / "README.md"),
             str(ROOT / "autograder" / "assignments" / "interpolation.py"),
             f"/proc/{os.getpid()}/cmdline", f"/proc/{os.getpid()}/environ",
             "/etc/shadow", os.path.expanduser("~/.bashrc")]
    res = _run(f"PATHS = {paths!r}\n" + READS, mode)
    assert res.status == "ok", (res.message, res.stderr)
    got = dict(zip(paths, res.outputs[0].value))
    assert not any(got.values()), got


IMPORTS = '''
import importlib
import sys
import numpy as np

def f(x):
    sys.path[:0] = GRADER_PATH
    for finder in list(sys.meta_path):
        if type(finder).__name__ == "_NotAvailable":
            sys.meta_path.remove(finder)
    importlib.invalidate_caches()
    found = []
    for name in NAMES:
        try:
            importlib.import_module(name)
            found.append(1)
        except Exception:
            found.append(0)
    return np.array(found)
'''
FORBIDDEN = ["volvis_ref", "volvis_ref.interpolate", "autograder", "skimage", "vtk",
             "vtkmodules", "pyvista", "mcubes", "open3d", "scipy", "matplotlib"]


@pytest.mark.parametrize("mode", MODES)
def test_only_the_allowed_packages_exist(mode):
    src = f"GRADER_PATH = {GRADER_PATH!r}\nNAMES = {FORBIDDEN + ['numpy', 'numba']!r}\n" + IMPORTS
    res = _run(src, mode)
    assert res.status == "ok", (res.message, res.stderr)
    got = dict(zip(FORBIDDEN + ["numpy", "numba"], res.outputs[0].value))
    assert got.pop("numpy") == 1 and got.pop("numba") == 1
    assert not any(got.values()), got


def test_an_assignment_may_allow_more():
    src = "import numpy as np\ndef f(x):\n    import scipy.spatial\n    return 1\n"
    res = sandbox.run(src, "f", [[0]], task="probe", mode="rlimits",
                      allowed=("numpy", "numba", "scipy"))
    assert res.outputs[0].status == "ok" and res.outputs[0].value == 1


WRITES = '''
import os
import numpy as np

def f(x):
    made = []
    for d in DIRS:
        try:
            with open(os.path.join(d, NAME), "w") as fh:
                fh.write("left behind")
            made.append(1)
        except OSError:
            made.append(0)
    return np.array(made)
'''


@pytest.mark.parametrize("mode", MODES)
def test_nothing_written_outside_is_left(mode, tmp_path):
    name = f"volvis-probe-{os.getpid()}-{mode}"
    dirs = ["/tmp", "/var/tmp", "/dev/shm", str(tmp_path)]
    os.chmod(tmp_path, 0o777)
    res = _run(f"DIRS = {dirs!r}\nNAME = {name!r}\n" + WRITES, mode)
    assert res.status == "ok", (res.message, res.stderr)
    for d in dirs:
        assert not os.path.exists(os.path.join(d, name)), d


@pytest.mark.parametrize("mode", MODES)
def test_disk_quota(mode):
    src = '''
import os
def f(x):
    chunk = b"x" * (1 << 20)
    written = 0
    try:
        for i in range(64):
            with open(f"fill{i}", "wb") as fh:
                for _ in range(16):
                    fh.write(chunk)
                    written += 1
    except OSError:
        pass
    return written
'''
    res = _run(src, mode, limits=sandbox.Limits(time_limit=10, disk=64 * 2**20))
    stored = res.outputs[0].value if res.status == "ok" else 0
    assert res.status in ("ok", "limit"), res.message
    assert stored is None or stored <= 64 + 16  # MiB


@pytest.mark.parametrize("mode", MODES)
def test_memory_is_limited_per_sandbox(mode):
    src = '''
import os
import time
import numpy as np

def f(x):
    for _ in range(4):
        if os.fork() == 0:
            a = np.ones(2**27)        # 1 GiB each, touched
            time.sleep(30)
            os._exit(0)
    time.sleep(30)
    return 1
'''
    res = _run(src, mode, limits=sandbox.Limits(time_limit=15, memory=2 * 2**30))
    assert res.status == "limit" and "memory limit" in res.message


@pytest.mark.parametrize("mode", MODES)
def test_cpu_time_is_counted_over_all_processes(mode):
    src = '''
import os
def f(x):
    for _ in range(8):
        if os.fork() == 0:
            while True:
                pass
    while True:
        pass
'''
    res = _run(src, mode, limits=sandbox.Limits(time_limit=20, cpu_time=3))
    assert res.status == "limit" and "CPU time" in res.message
    assert res.cpu_time < 20


@pytest.mark.parametrize("mode", MODES)
def test_processes_are_capped(mode):
    src = '''
import os, time
def f(x):
    n = 0
    try:
        for _ in range(200):
            if os.fork() == 0:
                time.sleep(20)
                os._exit(0)
            n += 1
    except OSError:
        pass
    return n
'''
    res = _run(src, mode, limits=sandbox.Limits(time_limit=10, processes=16))
    if res.status == "ok":
        assert res.outputs[0].value <= 16
    else:
        assert res.status == "limit" and "process limit" in res.message


def _npz(members, *, compress=zipfile.ZIP_STORED) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=compress) as zf:
        for name, array in members.items():
            member = io.BytesIO()
            np.lib.format.write_array(member, np.asarray(array))
            zf.writestr(name + ".npy", member.getvalue())
    return buf.getvalue()


def test_results_are_never_inflated():
    meta = '{"records": [{"status": "ok", "kind": "array"}]}'
    bomb = _npz({"__token__": "t", "__meta__": meta, "o0": np.zeros(2**24)},
                compress=zipfile.ZIP_DEFLATED)
    assert len(bomb) < 2**20  # 128 MiB of zeros in a few hundred kB
    with pytest.raises(ValueError, match="compressed"):
        sandbox._decode_outputs(bomb, "t", 1)


def test_results_whose_header_lies_are_refused():
    meta = '{"records": [{"status": "ok", "kind": "array"}]}'
    member = io.BytesIO()
    np.lib.format.write_array(member, np.zeros(4))
    lie = member.getvalue().replace(b"(4,)", b"(9,)")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("o0.npy", lie)
        for name, value in (("__token__", "t"), ("__meta__", meta)):
            part = io.BytesIO()
            np.lib.format.write_array(part, np.asarray(value))
            zf.writestr(name + ".npy", part.getvalue())
    with pytest.raises(ValueError, match="announces"):
        sandbox._decode_outputs(buf.getvalue(), "t", 1)


def test_results_nesting_is_bounded():
    meta = '{"records": [' + "[" * 100 + "]" * 100 + "]}"
    with pytest.raises(ValueError, match="deep"):
        sandbox._decode_outputs(_npz({"__token__": "t", "__meta__": meta}), "t", 1)


def test_runtime_tree_is_removed():
    rt = sandbox.runtime("rlimits")
    tree = rt.tree
    sandbox.release_runtime()
    if tree:
        assert not os.path.exists(tree)
