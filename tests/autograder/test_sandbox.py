"""The sandbox: fresh child per task, limits, scrubbed environment, unforgeable output."""

import os
import shutil

import numpy as np
import pytest

from autograder import sandbox
from tests.autograder.support import ROOT, run_parallel

MODES = ["rlimits"] + (["bwrap"] if sandbox.available_mode() == "bwrap" else [])

PROBE = '''
import os
import sys
import numpy as np

def probe(x):
    env = sorted(os.environ)
    return np.array([
        len(os.listdir(".")),                       # empty working directory
        int(os.environ["HOME"] != os.path.expanduser("~root")),
        int("NUMBA_CACHE_DIR" in os.environ and
            os.environ["NUMBA_CACHE_DIR"].startswith(os.environ["HOME"])),
        int(set(env) <= {"PATH", "HOME", "NUMBA_CACHE_DIR", "LANG", "LC_ALL", "TMPDIR",
                         "MPLBACKEND", "MPLCONFIGDIR", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                         "MKL_NUM_THREADS", "NUMBA_NUM_THREADS", "NUMBA_BOUNDSCHECK",
                         "LD_LIBRARY_PATH", "PWD"}),
        int("numba" in sys.modules),                # numba only when the student imports it
        int(sys.flags.isolated),
    ], dtype=np.int64) + 0 * x

def fails(x):
    raise ValueError("bad input " + str(x))

def stub(x):
    raise NotImplementedError

def returns_none(x):
    return None

def returns_tuple(x):
    return np.arange(3), np.ones(2)

def returns_number(x):
    return 2.5

def prints(x):
    print("x" * 100000)
    return x
'''


@pytest.mark.parametrize("mode", MODES)
def test_child_environment_is_scrubbed_and_lean(mode):
    res = sandbox.run(PROBE, "probe", [[0]], task="probe", mode=mode)
    assert res.status == "ok" and res.mode == mode
    empty, home, cache, env, numba_loaded, isolated = res.outputs[0].value
    assert empty == 0 and home == 1 and cache == 1 and env == 1
    assert numba_loaded == 0 and isolated == 1


def test_outcomes_of_each_kind():
    names = ["fails", "stub", "returns_none", "returns_tuple", "returns_number", "prints"]
    results = run_parallel(lambda f: sandbox.run(PROBE, f, [[1]], task=f), names)
    by = dict(zip(names, results))
    out = by["fails"].outputs[0]
    assert out.status == "error" and "ValueError: bad input 1" in out.error
    assert by["stub"].outputs[0].status == "not_implemented"
    assert by["returns_none"].outputs[0].kind == "none"
    value = by["returns_tuple"].outputs[0].value
    assert isinstance(value, tuple) and value[0].tolist() == [0, 1, 2]
    assert by["returns_number"].outputs[0].value == 2.5
    assert by["prints"].outputs[0].value == 1
    assert len(by["prints"].stdout) < sandbox.MAX_CAPTURE + 100
    assert "dropped by the grader" in by["prints"].stdout


def test_missing_function_and_syntax_error_are_per_case_reports():
    res = sandbox.run(PROBE, "nowhere", [[1], [2]], task="t")
    assert [o.status for o in res.outputs] == ["missing", "missing"]
    res = sandbox.run("def f(:\n", "f", [[1]], task="t")
    assert res.outputs[0].status == "load" and "SyntaxError" in res.outputs[0].error


def test_inputs_round_trip_through_npz():
    src = "def f(*args):\n    return args[0]\n"
    cases = [[np.arange(6.0).reshape(2, 3)], [np.array([1, 2], dtype=">i2")],
             [(1.0, 2.0)], [3], [[np.zeros(2), np.ones(3)]]]
    res = sandbox.run(src, "f", cases, task="t")
    got = [o.value for o in res.outputs]
    np.testing.assert_array_equal(got[0], cases[0][0])
    assert got[1].dtype == np.dtype(">i2")
    np.testing.assert_array_equal(got[2], [1.0, 2.0])  # a tuple of numbers comes back as an array
    assert got[3] == 3
    assert isinstance(got[4], tuple) and got[4][1].tolist() == [1.0, 1.0, 1.0]


def test_object_inputs_are_refused():
    with pytest.raises(TypeError, match="cannot send"):
        sandbox.run("def f(x):\n    return x\n", "f", [[object()]], task="t")


def test_forged_output_file_is_rejected(tmp_path):
    path = tmp_path / "result.npz"
    path.write_bytes(b"")
    np.savez(path, __token__=np.asarray("not-the-token"), __meta__=np.asarray('{"records": []}'))
    with pytest.raises(ValueError, match="token"):
        sandbox._decode_outputs(path, "the-token", 0)
    np.savez(path, __token__=np.asarray("t"),
             __meta__=np.asarray('{"records": [{"status": "ok", "kind": "array"}]}'),
             o0=np.array([object()], dtype=object), allow_pickle=True)
    with pytest.raises(ValueError):
        sandbox._decode_outputs(path, "t", 1)
    np.savez(path, __token__=np.asarray("t"),
             __meta__=np.asarray('{"records": [{"status": "pwned"}]}'))
    with pytest.raises(ValueError, match="malformed"):
        sandbox._decode_outputs(path, "t", 1)


def test_timeout_kills_the_child():
    src = "def f(x):\n    while True:\n        pass\n"
    res = sandbox.run(src, "f", [[1]], task="t", limits=sandbox.Limits(time_limit=1.0))
    assert res.status == "timeout" and res.outputs[0].status == "crashed"
    assert res.wall_time < 4.0
    assert "time limit" in res.outputs[0].error


def test_temporary_directories_are_removed(tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)
    sandbox.run("def f(x):\n    open('junk', 'w').write('x')\n    return x\n", "f", [[1]],
                task="t")
    assert list(tmp_path.iterdir()) == []


def test_mode_validation():
    with pytest.raises(ValueError, match="mode must be one of"):
        sandbox.available_mode("docker")
    with pytest.raises(ValueError, match="time_limit"):
        sandbox.Limits(time_limit=0)
    with pytest.raises(ValueError, match="identifier"):
        sandbox.run("", "not a name", [[1]], task="t")


@pytest.mark.skipif(shutil.which("bwrap") is None, reason="bubblewrap is not installed")
def test_bwrap_mode_has_no_network_and_no_grader_files():
    src = f'''
import os
import socket
import numpy as np

def f(x):
    try:
        socket.create_connection(("1.1.1.1", 53), timeout=1).close()
        net = 1
    except OSError:
        net = 0
    try:
        import volvis_ref
        ref = 1
    except ImportError:
        ref = 0
    return np.array([net, ref, int(os.path.exists({str(ROOT)!r}))])
'''
    res = sandbox.run(src, "f", [[0]], task="t", mode="bwrap")
    assert res.mode == "bwrap" and "namespaces" in res.confinement
    net, ref, repo = res.outputs[0].value
    assert net == 0 and ref == 0 and repo == 0


@pytest.mark.skipif(os.geteuid() != 0, reason="the uid switch happens only when grading as root")
def test_root_grader_runs_children_as_another_user():
    src = "import os\ndef f(x):\n    return os.geteuid()\n"
    res = sandbox.run(src, "f", [[0]], task="t", mode="rlimits")
    assert res.outputs[0].value != 0


def test_a_function_that_writes_into_its_input_is_caught():
    src = '''
import numpy as np
def writes(a, parts):
    a[0] = 5.0
    return a
def writes_list(a, parts):
    parts[1][0] = 9.0
    return a.copy()
def reshapes(a, parts):
    a.shape = (3, 1)
    return a
def honest(a, parts):
    return a * 2
'''
    args = [[np.arange(3.0), [np.zeros(2), np.ones(2)]]]
    got = {f: sandbox.run(src, f, args, task=f).outputs[0]
           for f in ("writes", "writes_list", "reshapes", "honest")}
    assert (got["writes"].status, got["writes"].argument) == ("modified", 0)
    assert (got["writes_list"].status, got["writes_list"].argument) == ("modified", 1)
    assert got["reshapes"].status == "modified"
    assert got["honest"].status == "ok"


def test_lists_of_arrays_come_back_whole():
    src = '''
import numpy as np
def none_found(x):
    return []
def many(x):
    return [np.full((3, 2), float(k)) for k in range(67)]
'''
    empty = sandbox.run(src, "none_found", [[0]], task="t").outputs[0]
    assert empty.status == "ok" and empty.value == ()
    many = sandbox.run(src, "many", [[0]], task="t").outputs[0]
    assert many.status == "ok" and len(many.value) == 67 and many.value[66][0, 0] == 66.0
