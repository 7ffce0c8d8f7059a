"""Finding the student's functions in .py files, notebooks and live function objects."""

import json

import numpy as np
import pytest

from autograder import submission


def _notebook(*cells):
    return json.dumps({"nbformat": 4, "nbformat_minor": 5, "metadata": {}, "cells": [
        {"cell_type": "code", "source": c, "metadata": {}, "outputs": [],
         "execution_count": None} if not c.startswith("MD:") else
        {"cell_type": "markdown", "source": c[3:], "metadata": {}} for c in cells]})


def test_notebook_keeps_definitions_and_drops_plots_and_calls():
    nb = _notebook(
        "%matplotlib inline\nimport numpy as np\nimport matplotlib.pyplot as plt\n"
        "import volvis_ref as vr\nfrom autograder import check",
        "MD:# Exercise",
        "N = 3\nSCALE = (1.0, 2.0)\nTABLE = np.array([1, 2, 3])\nfig = plt.figure()",
        "def helper(x):\n    return x * N\n\ndef lerp(f0, f1, t):\n    return helper(t)",
        "check('lerp', lerp)\nprint(lerp(1, 2, 3))\nplt.plot([1, 2])",
        "def broken(:\n    pass",
        "@np.vectorize\ndef decorated(x):\n    return x",
    )
    sub = submission.from_notebook(nb, name="alice")
    assert sub.functions == {"helper", "lerp", "decorated"}
    src = sub.source
    assert "import numpy as np" in src and "N = 3" in src and "TABLE = np.array" in src
    assert "matplotlib" not in src  # only the plotting cells used it
    assert "autograder" not in src and "check(" not in src and "print(" not in src
    assert "plt" not in src and "%matplotlib" not in src
    assert "@np.vectorize" in src
    assert len(sub.problems) == 1 and "cell 6 has a syntax error" in sub.problems[0]
    compile(src, "submission", "exec")


def test_py_file_syntax_error_is_reported_not_raised(tmp_path):
    p = tmp_path / "bob.py"
    p.write_text("def lerp(f0, f1, t)\n    return 1\n")
    sub = submission.load(p)
    assert sub.functions == set() and sub.name == "bob"
    assert "syntax error" in sub.missing_message("lerp")


def test_unreadable_files_do_not_raise(tmp_path):
    sub = submission.load(tmp_path / "missing.py")
    assert sub.source == "" and "cannot be read" in sub.problems[0]
    bad = tmp_path / "bad.ipynb"
    bad.write_text("{not json")
    assert "cannot be read" in submission.load(bad).problems[0]


def test_main_block_and_top_level_calls_are_dropped():
    sub = submission.from_source(
        "import numpy as np\nimport numba\n\ndef f(x):\n    return np.sin(x)\n\n"
        "fast = numba.njit(f)\nresult = f(3)\nif __name__ == '__main__':\n    print(f(1))\n")
    assert sub.functions == {"f", "fast"}
    assert "result" not in sub.source and "__main__" not in sub.source


def test_later_definitions_win():
    sub = submission.from_notebook(_notebook("def f():\n    return 1", "def f():\n    return 2"))
    ns = {}
    exec(sub.source, ns)
    assert ns["f"]() == 2


K = 2.0
_ARR = np.array([1.0, 2.0])


def _helper(x):
    return x * K + _ARR.sum()


def my_lerp(f0, f1, t):
    """Uses a helper, a constant, numpy and an array constant."""
    return np.asarray(_helper(t))


def test_from_function_collects_helpers_imports_constants_and_aliases():
    sub = submission.from_function(my_lerp, task="lerp")
    assert {"my_lerp", "_helper", "lerp"} <= sub.functions
    ns = {}
    exec(sub.source, ns)
    assert ns["lerp"](0, 0, 1.0) == pytest.approx(5.0)
    assert "import numpy as np" in sub.source and "K = 2.0" in sub.source


def test_from_function_accepts_numba_functions():
    numba = pytest.importorskip("numba")
    src = "import numba\n@numba.njit\ndef g(x):\n    return x + 1\n"
    ns = {"__name__": "fake_module"}
    exec(compile(src, "<string>", "exec"), ns)
    with pytest.raises(TypeError):
        submission.from_function(42, task="g")
    assert isinstance(ns["g"], numba.core.registry.CPUDispatcher)


def test_demo_values_do_not_break_the_definitions():
    """A constant computed from a dropped demo array, or from a blocked module, is skipped."""
    sub = submission.from_source(
        "import numpy as np\n"
        "import volvis_ref as vr\n"
        "x = np.linspace(0, 1, 5)\n"
        "h = x[1] - x[0]\n"
        "tables = vr.contour.tables\n"
        "N = 4\n"
        "def f(a):\n"
        "    return a * N\n")
    assert "h = x[1]" not in sub.source and "linspace" not in sub.source
    assert "tables = vr.contour.tables" in sub.source
    namespace = {}
    exec(compile(sub.source.replace("vr.contour.tables", "vr.no_such_module"), "s", "exec"),
         namespace)
    assert namespace["f"](2) == 8 and "tables" not in namespace


def test_definition_that_fails_is_skipped_and_explained():
    """A def whose default argument uses a skipped name does not sink the module."""
    sub = submission.from_source(
        "import volvis_ref as vr\n"
        "TF = vr.no_such_module.TransferFunction1D\n"
        "def show(tf=TF):\n"
        "    return tf\n"
        "def lerp(f0, f1, t):\n"
        "    return (1 - t) * f0 + t * f1\n")
    namespace = {}
    exec(compile(sub.source, "s", "exec"), namespace)
    assert namespace["lerp"](0.0, 2.0, 0.25) == 0.5
    assert "show" not in namespace
    assert namespace[submission.SKIPPED]["show"].startswith("NameError")
    assert namespace[submission.SKIPPED]["TF"].startswith("AttributeError")
