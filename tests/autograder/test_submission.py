"""Finding the student's functions in .py files, notebooks and live function objects.

The generated module must behave exactly like the student's code (each fidelity
test runs both, as modules loaded from files the way the sandbox child loads
them), and no content or kind of file may make the loader raise, block or use
unbounded memory: it gives a Submission whose ``problems`` name the limit hit.
"""

import ast
import dataclasses
import importlib.util
import json
import os
import socket
import sys
import threading
import traceback
import tracemalloc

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
    assert "import numpy as np" in src and "N = 3" in src
    assert "TABLE" not in src and "SCALE" not in src  # no definition reads them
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
    assert sub.entries == {"lerp": "my_lerp"}  # called by its own name, no shadowing alias
    assert ns[sub.entries["lerp"]](0, 0, 1.0) == pytest.approx(5.0)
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
    """A demo value no definition reads is left out; one that fails (blocked module) is skipped."""
    sub = submission.from_source(
        "import numpy as np\n"
        "import volvis_ref as vr\n"
        "x = np.linspace(0, 1, 5)\n"
        "h = x[1] - x[0]\n"
        "tables = vr.contour.tables\n"
        "N = 4\n"
        "def f(a):\n"
        "    return a * N\n"
        "def g():\n"
        "    return tables\n")
    assert "h = x[1]" not in sub.source and "linspace" not in sub.source
    assert "tables = vr.contour.tables" in sub.source
    namespace = {}
    exec(compile(sub.source.replace("vr.contour.tables", "vr.no_such_module"), "s", "exec"),
         namespace)
    assert namespace["f"](2) == 8 and "tables" not in namespace
    assert namespace[submission.SKIPPED]["tables"].startswith("AttributeError")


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


# --------------------------------------------------------------------------- fidelity


def _import(source: str, path) -> object:
    """``source`` imported from the file ``path`` the way the sandbox child loads it."""
    path.write_text(source, encoding="utf-8")
    name = f"volvis_test_{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up while the class is made
    try:
        spec.loader.exec_module(module)
    finally:
        del sys.modules[name]
    return module


@pytest.fixture
def both(tmp_path):
    """``run(text) -> (original module, generated module, Submission)``."""
    def run(text):
        sub = submission.from_source(text)
        assert sub.problems == []
        original = _import(text, tmp_path / "original.py")
        return original, _import(sub.source, tmp_path / "generated.py"), sub
    return run


def test_multiline_strings_and_fstrings_are_unchanged(both):
    original, generated, _ = both(
        'WIDTH = 3\n'
        'TABLE = """a\n  b\n%d percent\n!not a shell command"""\n'
        'A = 1; B = """x\n    y"""\n'
        'MIXED = """it\'s \'\'\'quoted\'\'\'\n  \\\\n""" + \'\'\'"""x\'\'\'\n'
        'LONG = 1 + \\\n    2\n'
        'def report(x):\n'
        '    text = f"""{x:>{WIDTH}}\n'
        '    indented {len(TABLE)}\n'
        'at column 0"""\n'
        '    return text + """\n'
        '  tail""" + B + MIXED + str(LONG)\n')
    assert generated.TABLE == original.TABLE == "a\n  b\n%d percent\n!not a shell command"
    assert generated.B == original.B and not hasattr(generated, "A")  # A: no one reads it
    assert generated.MIXED == original.MIXED == "it's '''quoted'''\n  \\n\"\"\"x"
    assert generated.report(7) == original.report(7)


def test_docstrings_are_unchanged(both):
    original, generated, _ = both(
        'def f():\n'
        '    """First line.\n\n'
        '        indented detail\n'
        '    """\n'
        '    return 1\n'
        'class K:\n'
        '    """Class doc.\nat column 0"""\n'
        '    def m(self):\n'
        '        """Method doc.\n        more"""\n')
    assert generated.f.__doc__ == original.f.__doc__
    assert generated.K.__doc__ == original.K.__doc__
    assert generated.K.m.__doc__ == original.K.m.__doc__


def test_statements_keep_their_text_and_line_for_tracebacks(tmp_path):
    """The generated file holds each statement verbatim: tracebacks and inspect show it."""
    sub = submission.from_notebook(_notebook(
        "import numpy as np", "def f(x):\n    y = x + 1\n    return 1 / (y - y)"))
    module = _import(sub.source, tmp_path / "generated.py")
    with pytest.raises(ZeroDivisionError) as info:
        module.f(1)
    frame = traceback.extract_tb(info.value.__traceback__)[-1]
    assert frame.name == "f" and frame.line == "return 1 / (y - y)"
    assert frame.filename == str(tmp_path / "generated.py")
    import inspect

    assert inspect.getsource(module.f) == "def f(x):\n    y = x + 1\n    return 1 / (y - y)\n"


def test_decorators_behave_as_written(both):
    numba = pytest.importorskip("numba")
    original, generated, sub = both(
        "import functools\n"
        "import numba\n"
        "def twice(fn):\n"
        "    @functools.wraps(fn)\n"
        "    def wrapper(*args):\n"
        "        return 2 * fn(*args)\n"
        "    return wrapper\n"
        "@functools.lru_cache(maxsize=None)\n"
        "def fib(n):\n"
        "    return n if n < 2 else fib(n - 1) + fib(n - 2)\n"
        "@twice\n"
        "@numba.njit\n"
        "def add(a, b):\n"
        "    return a + b\n"
        "@numba.njit(cache=True)\n"
        "def mul(a, b):\n"
        "    return a * b\n"
        "def slow(x):\n"
        "    return x + 1\n"
        "fast = numba.njit(slow)\n")
    assert {"fib", "add", "mul", "slow", "fast", "twice"} <= sub.functions
    assert generated.fib(30) == original.fib(30) == 832040
    assert generated.fib.cache_info().hits > 0
    assert generated.add(2, 3) == original.add(2, 3) == 10
    assert isinstance(generated.mul, numba.core.registry.CPUDispatcher)
    assert generated.mul(3, 4) == 12 and generated.fast(2) == original.fast(2) == 3


def test_classes_and_future_annotations(both):
    text = ("from __future__ import annotations\n"
            "import dataclasses\n"
            "from typing import ClassVar, Optional\n"
            "@dataclasses.dataclass\n"
            "class Node:\n"
            "    value: float\n"
            "    child: Optional[Node] = None\n"
            "    KIND: ClassVar[str] = 'node'\n"
            "    def depth(self) -> int:\n"
            "        return 1 + (self.child.depth() if self.child else 0)\n"
            "    def grow(self, other: Node) -> Node:\n"
            "        return Node(self.value + other.value, self)\n"
            "class Grid:\n"
            "    SPACING = (1.0, 2.0)\n"
            "    def __init__(self, n: int) -> None:\n"
            "        self.n = n\n"
            "    def cells(self) -> Later:\n"
            "        return self.n * self.SPACING[1]\n")
    original, generated, sub = both(text)
    first = ast.parse(sub.source).body[0]
    assert isinstance(first, ast.ImportFrom) and first.module == "__future__"
    assert generated.Node.__annotations__ == original.Node.__annotations__
    assert [f.name for f in dataclasses.fields(generated.Node)] == ["value", "child"] == [
        f.name for f in dataclasses.fields(original.Node)]  # KIND: the ClassVar import is kept
    assert generated.Node(1.0).grow(generated.Node(2.0)).depth() == 2
    assert generated.Grid(3).cells() == 6.0 and generated.Grid.SPACING == (1.0, 2.0)
    assert generated.Grid.cells.__annotations__ == {"return": "Later"}


def test_future_import_in_a_later_cell_applies_from_there(tmp_path):
    """As in IPython: a cell's ``from __future__`` import holds for it and the cells after it."""
    sub = submission.from_notebook(_notebook("def early(x: Undefined1 = 1):\n    return x",
                                             "from __future__ import annotations\n"
                                             "def late(x: Undefined2):\n    return x"))
    generated = _import(sub.source, tmp_path / "generated.py")
    assert generated.late.__annotations__ == {"x": "Undefined2"}
    assert "early" not in vars(generated)  # a NameError at definition, as in the notebook
    assert generated.__volvis_skipped__["early"].startswith("NameError")


def test_lambdas_and_aliases_are_task_functions(both):
    original, generated, sub = both(
        "scale = 2.0\n"
        "lerp = lambda f0, f1, t: (1 - t) * f0 + t * f1\n"
        "twice = lambda x: scale * x\n"
        "def my_nearest(values, x):\n"
        "    return values[int(x + 0.5)]\n"
        "nearest_1d = my_nearest\n")
    assert {"lerp", "twice", "nearest_1d", "my_nearest"} <= sub.functions
    assert generated.lerp(0.0, 2.0, 0.25) == original.lerp(0.0, 2.0, 0.25) == 0.5
    assert generated.twice(3) == 6.0 and generated.nearest_1d([1, 2, 3], 1.2) == 2


def test_module_constants_read_by_definitions(both):
    original, generated, sub = both(
        "import numpy as np\n"
        "N = 4\n"
        "M = N * 2 + 1\n"
        "AXES = (0, 1, 2)\n"
        "GRID = np.linspace(0.0, 1.0, M)\n"
        "TABLE = np.array([[0, 1], [1, 0]], dtype=np.int64)\n"
        "EPS = np.finfo(np.float64).eps * 10\n"
        "NAMES = {'a': N, 'b': M}\n"
        "LABEL = f'{N}x{M}'\n"
        "FLIPPED = TABLE.T.copy()\n"
        "FLIPPED[0, 0] = 7\n"
        "DEMO = np.zeros((512, 512, 512))\n"
        "def values():\n"
        "    return GRID, TABLE, EPS, NAMES, LABEL, FLIPPED, AXES\n")
    for got, want in zip(generated.values(), original.values()):
        np.testing.assert_array_equal(got, want)
    assert "DEMO" not in sub.source  # a demo value no definition reads is never computed


def test_try_and_if_blocks_of_imports_and_definitions(both):
    pytest.importorskip("numba")
    original, generated, sub = both(
        "try:\n"
        "    import numba\n"
        "except ImportError:\n"
        "    numba = None\n"
        "try:\n"
        "    import not_a_module_xyz as accel\n"
        "except ImportError:\n"
        "    accel = None\n"
        "if numba is not None:\n"
        "    jit = numba.njit\n"
        "else:\n"
        "    def jit(fn):\n"
        "        return fn\n"
        "try:\n"
        "    from not_a_module_xyz import fastpath\n"
        "except ImportError:\n"
        "    def fastpath(x):\n"
        "        return x + 1\n"
        "@jit\n"
        "def square(x):\n"
        "    return x * x\n"
        "def info():\n"
        "    return accel is None, numba is not None, fastpath(1)\n"
        "if __name__ == '__main__':\n"
        "    import sys\n")
    assert {"fastpath", "square", "info", "jit"} <= sub.functions
    assert generated.square(3) == original.square(3) == 9
    assert generated.info() == original.info() == (True, True, 2)
    assert "__main__" not in sub.source


def test_nested_functions_closures_and_globals(both):
    original, generated, _ = both(
        "COUNT = 0\n"
        "def bump():\n"
        "    global COUNT\n"
        "    COUNT += 1\n"
        "    return COUNT\n"
        "def make_counter():\n"
        "    n = 0\n"
        "    def inc():\n"
        "        nonlocal n\n"
        "        n += 1\n"
        "        return n\n"
        "    return inc\n"
        "def compose(f, g):\n"
        "    return lambda x: f(g(x))\n"
        "def lerp(f0, f1, t):\n"
        "    def mix(a, b):\n"
        "        return (1 - t) * a + t * b\n"
        "    return mix(f0, f1)\n")
    for module in (original, generated):
        module.bump()
        assert module.bump() == 2 and module.COUNT == 2
        counter = module.make_counter()
        counter()
        assert counter() == 2
        assert module.compose(abs, lambda x: x - 5)(1) == 4
    assert generated.lerp(1.0, 3.0, 0.5) == original.lerp(1.0, 3.0, 0.5) == 2.0


def test_failing_definitions_are_skipped_and_the_others_load(tmp_path):
    sub = submission.from_source(
        "import math\n"
        "def ok(x):\n"
        "    return x + 1\n"
        "def bad(x=1 / 0):\n"
        "    return x\n"
        "class Broken(NotDefinedBase):\n"
        "    pass\n"
        "@undefined_decorator\n"
        "def also_bad():\n"
        "    pass\n"
        "LIMIT = math.sqrt(-1)\n"
        "def uses_limit():\n"
        "    return LIMIT\n")
    module = _import(sub.source, tmp_path / "generated.py")
    skipped = module.__volvis_skipped__
    assert module.ok(1) == 2 and callable(module.uses_limit)
    assert skipped["bad"].startswith("ZeroDivisionError")
    assert skipped["Broken"].startswith("NameError") and "NotDefinedBase" in skipped["Broken"]
    assert skipped["also_bad"].startswith("NameError")
    assert skipped["LIMIT"].startswith("ValueError")
    assert not {"bad", "Broken", "also_bad", "LIMIT"} & set(vars(module))


def test_failing_imports_are_recorded_and_cost_only_what_uses_them(tmp_path):
    sub = submission.from_source(
        "import numpy as np\n"
        "import not_a_module_xyz\n"
        "from not_a_module_xyz.sub import helper as h\n"
        "def independent(x):\n"
        "    return np.sqrt(x)\n"
        "def dependent(x):\n"
        "    return not_a_module_xyz.f(x) + h(x)\n"
        "@not_a_module_xyz.decorate\n"
        "def decorated():\n"
        "    pass\n")
    module = _import(sub.source, tmp_path / "generated.py")
    skipped = module.__volvis_skipped__
    assert module.independent(4.0) == 2.0
    assert skipped["not_a_module_xyz"].startswith(
        "import of 'not_a_module_xyz' failed: ModuleNotFoundError")
    assert "only numpy, numba and the standard library" in skipped["not_a_module_xyz"]
    assert skipped["h"].startswith("import of 'not_a_module_xyz.sub' failed")
    assert skipped["decorated"].startswith("NameError")
    with pytest.raises(NameError):
        module.dependent(1)


def test_plotting_display_and_widget_cells_are_never_kept():
    sub = submission.from_notebook(_notebook(
        "import numpy as np\nimport matplotlib.pyplot as plt\n"
        "from IPython.display import display\nfrom ipywidgets import interact",
        "def lerp(f0, f1, t):\n    return (1 - t) * f0 + t * f1",
        "fig, ax = plt.subplots()\nplt.plot([1, 2])\ndisplay(fig)\ncmap = plt.cm.viridis",
        "interact(lerp, f0=(0, 1))\nw = interact(lerp, f0=(0, 1))\nshown = display(lerp)",
        "@interact(t=(0.0, 1.0))\ndef show(t):\n    plt.plot([t])",
    ))
    assert sub.functions == {"lerp"}
    for text in ("subplots", "plt", "display", "interact", "cmap", "matplotlib", "shown"):
        assert text not in sub.source, text


def test_magic_lines_are_blanked_but_not_inside_strings():
    sub = submission.from_notebook(_notebook(
        "%matplotlib inline\n!pip install numba\n"
        'FORMAT = """\n%d samples\n!important\n"""\n'
        "def fmt(n):\n    return FORMAT % n"))
    assert sub.problems == [] and "%matplotlib" not in sub.source
    namespace = {}
    exec(sub.source, namespace)
    assert namespace["fmt"](3) == "\n3 samples\n!important\n"


def test_encoding_declaration_is_honoured(tmp_path):
    path = tmp_path / "latin.py"
    path.write_bytes(b"# -*- coding: latin-1 -*-\nNAME = '\xe9t\xe9'\ndef f():\n    return NAME\n")
    sub = submission.load(path)
    assert sub.problems == []
    assert _import(sub.source, tmp_path / "generated.py").f() == "été"


# --------------------------------------------------------------------------- hostile input


def _deep(n: int) -> str:
    return "[" * n + "]" * n


def _notebook_with(*, output=None, metadata=None, source="def lerp(f0, f1, t):\n    return f0"):
    """A valid notebook whose one output and metadata hold the raw JSON ``output``/``metadata``."""
    text = json.dumps({"nbformat": 4, "nbformat_minor": 5, "metadata": {"m": "@@META@@"},
                       "cells": [{"cell_type": "code", "source": source, "metadata": {},
                                  "execution_count": 1, "outputs": [{
                                      "output_type": "execute_result", "execution_count": 1,
                                      "metadata": {}, "data": {"application/json": "@@OUT@@"}}]}]})
    return text.replace('"@@OUT@@"', output or "1").replace('"@@META@@"', metadata or "1")


def _refused(sub, *words):
    assert sub.functions == set() and sub.source == "", sub.problems
    assert len(sub.problems) == 1 and all(w in sub.problems[0] for w in words), sub.problems


@pytest.fixture
def bounded_memory():
    """Fails the test if the loader's Python allocations peak above 64 MiB."""
    tracemalloc.start()
    yield
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 64 * 2**20


def test_deep_json_notebook(tmp_path, bounded_memory):
    path = tmp_path / "deep.ipynb"
    path.write_text(_deep(10**5))
    _refused(submission.load(path), "nests 100,000 levels", "MAX_JSON_DEPTH")


@pytest.mark.parametrize("where", ["output", "metadata"])
def test_deep_output_or_metadata(tmp_path, bounded_memory, where):
    path = tmp_path / "deep.ipynb"
    path.write_text(_notebook_with(**{where: _deep(10**5)}))
    _refused(submission.load(path), "MAX_JSON_DEPTH")
    path.write_text(_notebook_with(**{where: _deep(20)}))  # ordinary nesting is fine
    assert submission.load(path).functions == {"lerp"}


def test_brackets_and_quotes_inside_json_strings_do_not_count():
    source = "# " + "[{" * 10**4 + ' \\" "' + "\ndef lerp(f0, f1, t):\n    return f0"
    sub = submission.from_notebook(_notebook_with(source=source))
    assert sub.functions == {"lerp"} and sub.problems == []
    _refused(submission.from_notebook('{"cells": "unterminated \\'), "cannot be read")


def test_chained_plus_constant(tmp_path, bounded_memory):
    path = tmp_path / "chain.py"
    path.write_text("X = 1" + " + 1" * 1200 + "\ndef lerp(f0, f1, t):\n    return X\n")
    _refused(submission.load(path), "MAX_AST_DEPTH")
    sub = submission.from_notebook(_notebook("X = 1" + " + 1" * 1200, "def f():\n    return 1"))
    assert sub.functions == {"f"} and "cell 1" in sub.problems[0]  # only that cell is lost


@pytest.mark.parametrize("text", [
    "X = " + "(" * 10**4 + "1" + ")" * 10**4,
    "X = " + "[" * 10**4 + "]" * 10**4,
    "X = " + "-" * 10**5 + "1",
    "X = 1" + " + 1" * (6 * 10**4),
    "X = a" + ".b" * 10**5,
    "X = f" + "(1)" * 10**5,
    "def f():\n" + "".join(" " * i + "if x:\n" for i in range(1, 150)) + " " * 150 + "pass\n",
], ids=["parentheses", "brackets", "unary", "plus-6e4", "attributes", "calls", "blocks"])
def test_deeply_nested_python_source(text):
    sub = submission.from_source(text)
    assert sub.functions == set() and len(sub.problems) == 1, sub.problems


def test_huge_file(tmp_path, bounded_memory):
    path = tmp_path / "huge.py"
    with open(path, "wb") as fh:
        fh.truncate(50 * 2**20)
    _refused(submission.load(path), "52,428,800 bytes", "MAX_FILE_BYTES")


def test_reading_stops_at_the_limit_when_the_size_is_not_known(monkeypatch):
    """``/proc`` files say size 0: the read itself must stop after the limit."""
    if not os.path.isfile("/proc/self/maps"):
        pytest.skip("no /proc")
    monkeypatch.setattr(submission, "MAX_FILE_BYTES", 100)
    _refused(submission.load("/proc/self/maps"), "more than 100", "MAX_FILE_BYTES")


def test_huge_cells_and_too_much_code():
    cells = ["#" * (submission.MAX_CELL_CHARS + 1), "def f():\n    return 1"]
    sub = submission.from_notebook(_notebook(*cells))
    assert sub.functions == {"f"} and "MAX_CELL_CHARS" in sub.problems[0]
    filler = ["#" * submission.MAX_CELL_CHARS] * (
        submission.MAX_CODE_CHARS // submission.MAX_CELL_CHARS)
    sub = submission.from_notebook(_notebook("def f():\n    return 1", *filler, "def g(): pass"))
    assert sub.functions == {"f"} and "MAX_CODE_CHARS" in sub.problems[0]
    _refused(submission.from_source("x = 1\n" * submission.MAX_CELL_CHARS), "MAX_CELL_CHARS")
    sub = submission.from_notebook(_notebook(*["x = 1"] * (submission.MAX_CODE_CELLS + 1)))
    assert "MAX_CODE_CELLS" in sub.problems[0]


def test_symlink_to_a_solution_is_refused(tmp_path):
    from tests.autograder.support import ROOT

    solution = ROOT / "lessons" / "source" / "02_interpolation.ipynb"
    assert "lerp" in submission.load(solution).functions
    link = tmp_path / "alice.ipynb"
    link.symlink_to(solution)
    sub = submission.load(link)
    assert sub.source == "" and sub.functions == set()
    assert sub.problems == ["the submission is a symbolic link; submit the file itself"]
    dangling = tmp_path / "bob.py"
    dangling.symlink_to(tmp_path / "nowhere.py")
    assert "symbolic link" in submission.load(dangling).problems[0]


def test_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "alice.py"
    os.mkfifo(fifo)
    result = []
    # A daemon thread, so a loader that blocked would fail this test, not hang the run.
    worker = threading.Thread(target=lambda: result.append(submission.load(fifo)), daemon=True)
    worker.start()
    worker.join(60)
    assert result, "load() blocked on a FIFO"
    _refused(result[0], "named pipe")


def test_directories_devices_and_sockets_are_refused(tmp_path):
    _refused(submission.load(tmp_path), "directory")
    _refused(submission.load("/dev/zero"), "device")
    _refused(submission.load("/dev/null"), "device")
    server = socket.socket(socket.AF_UNIX)
    try:
        server.bind(str(tmp_path / "s.py"))
        _refused(submission.load(tmp_path / "s.py"), "socket")
    finally:
        server.close()


def test_invalid_utf8_and_nul_bytes(tmp_path):
    path = tmp_path / "bad.py"
    path.write_bytes(b"def lerp(f0, f1, t):\n    return f0  # caf\xe9\n")
    sub = submission.load(path)
    assert sub.functions == {"lerp"} and "not valid utf-8" in sub.problems[0]
    path.write_bytes(b"def lerp(f0, f1, t):\x00\n    return f0\n")
    assert submission.load(path).functions == set()
    assert "NUL" in submission.load(path).problems[0]
    sub = submission.from_notebook(_notebook("def a():\x00 pass", "def b():\n    pass"))
    assert sub.functions == {"b"} and "cell 1 contains a NUL" in sub.problems[0]
    nb = tmp_path / "bad.ipynb"
    nb.write_bytes(_notebook("def b():\n    return 'caf\\u00e9'").encode() + b"\xff")
    assert "cannot be read" in submission.load(nb).problems[-1]


def test_malformed_notebooks_and_weird_types():
    for text in ("[]", "1", '"x"', "null", '{"cells": {}}', '{"cells": null}', "{not json"):
        sub = submission.from_notebook(text)
        assert sub.source == "" and "cannot be read" in sub.problems[0], text
    cells = [1, "x", None, [], {"cell_type": "code", "source": 5},
             {"cell_type": "code", "source": ["a = 1\n", 3]}, {"cell_type": "code"},
             {"cell_type": ["code"], "source": "def g(): pass"},
             {"cell_type": "code", "source": ["def f():\n", "    return 1\n"]}]
    sub = submission.from_notebook(json.dumps({"cells": cells}))
    assert sub.functions == {"f"}
    assert sum("not a JSON object" in p for p in sub.problems) == 4
    assert sum("not text" in p for p in sub.problems) == 2
    for weird in (None, 12, object(), ["def f(): pass"]):
        assert submission.from_source(weird).problems and submission.from_notebook(weird).problems
    assert submission.from_source(b"def f():\n    return 1\n").functions == {"f"}
    assert submission.load(None).problems and submission.load(12).problems


def test_any_bytes_never_raise():
    hypothesis = pytest.importorskip("hypothesis")
    from hypothesis import strategies as st

    json_values = st.recursive(
        st.none() | st.booleans() | st.integers() | st.text(max_size=20),
        lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner,
                                                                    max_size=4), max_leaves=30)

    @hypothesis.settings(max_examples=60, deadline=None, database=None)
    @hypothesis.given(st.binary(max_size=400), json_values)
    def check(data, value):
        for sub in (submission.from_source(data), submission.from_notebook(data),
                    submission.from_notebook(json.dumps({"cells": [value, {
                        "cell_type": "code", "source": value}]}))):
            assert isinstance(sub, submission.Submission)
            compile(sub.source, "generated", "exec")

    check()
