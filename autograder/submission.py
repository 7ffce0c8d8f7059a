"""Find a student's functions in a ``.py`` file, a notebook, or a live function object.

The sandbox never runs a submission as it is: it runs a module made of the
submission's *definitions* only, in their original order,

* ``import`` / ``from ... import`` statements whose names the definitions use
  (imports of ``autograder`` and IPython magics are dropped; an import no
  definition needs is dropped too, so a plotting cell's ``import matplotlib``
  does not slow every task down),
* function and class definitions, with their decorators (``@numba.njit``),
* assignments of constants (``N = 64``, ``EPS = 1e-9``, ``AXES = (0, 1)``,
  ``TABLE = np.array([...])``) and ``fast = numba.njit(slow)`` wrappers of a
  function defined in the submission,

so cells that plot, print, time or call the exercise are left out. Each
notebook cell is parsed on its own: a syntax error costs the definitions of
that cell only, and it is reported with the tasks whose function it hides.
"""

from __future__ import annotations

import ast
import builtins
import inspect
import json
import textwrap
import types
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Submission", "load", "from_source", "from_notebook", "from_function"]

#: Modules a submission may import but the sandbox never needs.
DROPPED_MODULES = ("autograder", "IPython", "ipywidgets")
_ARRAY_FACTORIES = {"array", "asarray", "float64", "int64", "float32", "int32", "uint8",
                    "deg2rad", "radians", "sqrt", "dtype", "frozenset", "set", "tuple", "range",
                    "list", "dict", "float", "int", "complex"}


@dataclass
class Submission:
    """The parts of a submission the sandbox runs.

    Attributes
    ----------
    name : str
        The submission's file stem (or the function's name for ``check``).
    source : str
        Python source of the definitions-only module.
    functions : set of str
        Top-level functions (and function wrappers) the module defines.
    problems : list of str
        Cells or files that could not be parsed, one message each.
    """

    name: str
    source: str
    functions: set[str] = field(default_factory=set)
    problems: list[str] = field(default_factory=list)

    def missing_message(self, function: str) -> str:
        """Why ``function`` is not available, for the task's output."""
        text = f"no function named {function!r} was found in the submission"
        if self.problems:
            text += " (" + "; ".join(self.problems[:3]) + ")"
        return text


# --------------------------------------------------------------------------- helpers


def _strip_magics(cell: str) -> str:
    lines = cell.splitlines()
    if lines and lines[0].lstrip().startswith("%%"):
        return ""
    out = []
    for line in lines:
        stripped = line.lstrip()
        if stripped.startswith(("%", "!")):
            out.append("")  # keep line numbers
        else:
            out.append(line)
    return "\n".join(out)


def _attr_root(node: ast.AST) -> str | None:
    while isinstance(node, ast.Attribute):
        node = node.value
    return node.id if isinstance(node, ast.Name) else None


def _is_constant(node: ast.AST) -> bool:
    if isinstance(node, ast.Constant):
        return True
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return all(_is_constant(e) for e in node.elts)
    if isinstance(node, ast.Dict):
        return all(k is not None and _is_constant(k) for k in node.keys) and all(
            _is_constant(v) for v in node.values)
    if isinstance(node, ast.UnaryOp):
        return _is_constant(node.operand)
    if isinstance(node, ast.BinOp):
        return _is_constant(node.left) and _is_constant(node.right)
    if isinstance(node, (ast.Name, ast.Attribute)):
        return _attr_root(node) is not None
    if isinstance(node, ast.Subscript):
        return _is_constant(node.value) and _is_constant(node.slice)
    if isinstance(node, ast.Slice):
        return all(part is None or _is_constant(part) for part in (node.lower, node.upper, node.step))
    if isinstance(node, ast.Call):
        func = node.func
        fname = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
        return (fname in _ARRAY_FACTORIES and all(_is_constant(a) for a in node.args)
                and all(_is_constant(k.value) for k in node.keywords))
    return False


def _import_dropped(node: ast.AST) -> bool:
    if isinstance(node, ast.Import):
        return all(a.name.split(".")[0] in DROPPED_MODULES for a in node.names)
    if isinstance(node, ast.ImportFrom):
        return node.level == 0 and (node.module or "").split(".")[0] in DROPPED_MODULES
    return False


def _bound_names(node: ast.AST) -> set[str]:
    if isinstance(node, ast.Import):
        return {(a.asname or a.name.split(".")[0]) for a in node.names}
    if isinstance(node, ast.ImportFrom):
        return {(a.asname or a.name) for a in node.names}
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
        return {node.name}
    names = set()
    targets = node.targets if isinstance(node, ast.Assign) else [getattr(node, "target", None)]
    for t in targets:
        for sub in ast.walk(t) if t is not None else ():
            if isinstance(sub, ast.Name):
                names.add(sub.id)
    return names


def _used_names(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def _wrapper_of(node: ast.AST, functions: set[str]) -> bool:
    """``fast = numba.njit(slow)`` or ``fast = njit(cache=True)(slow)``."""
    if not isinstance(node, ast.Assign) or not isinstance(node.value, ast.Call):
        return False
    call = node.value
    return any(isinstance(a, ast.Name) and a.id in functions for a in call.args)


def _is_import_block(node: ast.AST) -> bool:
    if isinstance(node, (ast.Import, ast.ImportFrom)):
        return True
    if isinstance(node, ast.Try):
        body = node.body + node.orelse + node.finalbody + [
            s for h in node.handlers for s in h.body]
        return all(_is_import_block(s) or isinstance(s, ast.Pass)
                   or (isinstance(s, ast.Assign) and _is_constant(s.value)) for s in body)
    return False


# --------------------------------------------------------------------------- extraction


def _drop_unbound_constants(items: list) -> list:
    """Drop constants that read names nothing kept before them binds.

    A notebook's demo cells often compute a value from an array they made
    (``x = np.linspace(...)`` is not a constant, ``h = x[1] - x[0]`` then
    reads an unbound ``x``); keeping such a line would make the whole module
    fail to load for every task.
    """
    bound = set(dir(builtins))
    kept = []
    for item in items:
        kind, node = item[0], item[1]
        if kind == "const" and _used_names(node.value) - bound:
            continue
        bound |= _bound_names(node)
        kept.append(item)
    return kept


#: Module-level dict in the generated module: name -> why its definition failed.
SKIPPED = "__volvis_skipped__"


def _guarded(segment: str, names: set[str]) -> str:
    """A constant or definition that is skipped, not fatal, when it fails.

    An instructor's demo cell may alias a module the sandbox blocks for the
    task being graded (``tables = vr.contour.tables``), and a later
    definition may use that name at definition time (a default argument, a
    decorator); the definitions the task needs must still load. Why a name
    was skipped is kept in ``__volvis_skipped__``, so a task whose own
    function could not be defined says so.
    """
    body = textwrap.indent(segment, "    ")
    keys = repr(sorted(names))
    return (f"try:\n{body}\nexcept Exception as _volvis_exc:\n"
            f"    {SKIPPED}.update(dict.fromkeys({keys}, "
            f"f'{{type(_volvis_exc).__name__}}: {{_volvis_exc}}'))")


def _select(chunks: list[tuple[str, str]], name: str) -> Submission:
    """Keep the definitions of every parseable chunk ``(label, source)``."""
    problems = []
    items = []  # (kind, node, text, label)
    functions: set[str] = set()
    for label, text in chunks:
        text = _strip_magics(text)
        if not text.strip():
            continue
        try:
            tree = ast.parse(text)
        except SyntaxError as exc:
            problems.append(f"{label} has a syntax error: {exc.msg} (line {exc.lineno})")
            continue
        lines = text.splitlines()
        for node in tree.body:
            start = min([node.lineno] + [d.lineno for d in getattr(node, "decorator_list", [])])
            segment = "\n".join(lines[start - 1:node.end_lineno])
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                functions.add(node.name)
                items.append(("def", node, segment, label))
            elif isinstance(node, ast.ClassDef):
                items.append(("def", node, segment, label))
            elif _is_import_block(node):
                if not _import_dropped(node):
                    items.append(("import", node, segment, label))
            elif isinstance(node, (ast.Assign, ast.AnnAssign)) and node.value is not None:
                if _is_constant(node.value):
                    items.append(("const", node, segment, label))
                elif _wrapper_of(node, functions):
                    functions |= _bound_names(node)
                    items.append(("def", node, segment, label))
    items = _drop_unbound_constants(items)
    # keep only the imports some kept definition needs
    needed: set[str] = set()
    for kind, node, _, _ in items:
        if kind != "import":
            needed |= _used_names(node)
    parts = []
    for kind, node, segment, label in items:
        if kind == "import":
            star = isinstance(node, ast.ImportFrom) and any(a.name == "*" for a in node.names)
            if not star and not (_bound_names(node) & needed) and not isinstance(node, ast.Try):
                continue
        if kind != "import":
            segment = _guarded(segment, _bound_names(node))
        parts.append(f"# --- {label}\n{segment}\n")
    parts.insert(0, f"{SKIPPED} = {{}}\n")
    return Submission(name=name, source="\n".join(parts), functions=functions,
                      problems=problems)


def from_source(text: str, *, name: str = "submission") -> Submission:
    """A ``.py`` submission (one chunk: a syntax error anywhere loses the whole file)."""
    return _select([("the file", text)], name)


def from_notebook(text: str, *, name: str = "submission") -> Submission:
    """A notebook (JSON text of an ``.ipynb``); each code cell is parsed on its own."""
    try:
        nb = json.loads(text)
        cells = nb["cells"]
    except (ValueError, KeyError, TypeError) as exc:
        return Submission(name=name, source="", problems=[f"the notebook cannot be read ({exc})"])
    chunks = []
    for number, cell in enumerate(cells, 1):
        if not isinstance(cell, dict) or cell.get("cell_type") != "code":
            continue
        src = cell.get("source", "")
        if isinstance(src, list):
            src = "".join(s for s in src if isinstance(s, str))
        if isinstance(src, str):
            chunks.append((f"cell {number}", src))
    return _select(chunks, name)


def load(path: str | Path) -> Submission:
    """Read a ``.py`` or ``.ipynb`` submission; never raises for bad content."""
    path = Path(path)
    name = path.stem
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        return Submission(name=name, source="", problems=[f"the file cannot be read ({exc})"])
    if path.suffix.lower() == ".ipynb":
        return from_notebook(text, name=name)
    return from_source(text, name=name)


# --------------------------------------------------------------------------- live functions


def _code_names(code: types.CodeType) -> set[str]:
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _code_names(const)
    return names


def _python_function(obj):
    """The plain Python function behind ``obj`` (numba dispatchers keep it as ``py_func``)."""
    if isinstance(obj, types.FunctionType):
        return obj
    py = getattr(obj, "py_func", None)
    return py if isinstance(py, types.FunctionType) else None


def _source_of(obj) -> str:
    return textwrap.dedent(inspect.getsource(obj)).rstrip() + "\n"


def from_function(fn, *, task: str) -> Submission:
    """The source of a live function and of what it uses from its globals.

    Used by :func:`autograder.check` in a notebook: IPython keeps each cell's
    source in ``linecache``, so ``inspect.getsource`` works on functions
    defined in cells. Modules and objects imported from modules become import
    statements; functions and classes defined next to ``fn`` are included with
    their own dependencies; constants become assignments. If ``fn`` is not
    called ``task``, an alias ``task = name`` is appended.
    """
    py = _python_function(fn)
    if py is None:
        raise TypeError(f"fn must be a Python function (or a numba-compiled one), "
                        f"got {type(fn).__name__}")
    home = py.__module__
    imports: dict[str, str] = {}
    consts: dict[str, str] = {}
    defs: list[tuple[str, str]] = []
    seen: set[int] = set()
    problems: list[str] = []

    def visit(obj, name):
        if id(obj) in seen:
            return
        seen.add(id(obj))
        func = _python_function(obj)
        target = func if func is not None else obj
        try:
            src = _source_of(target)
        except (OSError, TypeError) as exc:
            problems.append(f"the source of {name!r} is not available ({exc})")
            return
        g = func.__globals__ if func is not None else vars(
            __import__("sys").modules.get(getattr(obj, "__module__", ""), types.ModuleType("x")))
        try:  # the source also names what decorators and defaults use (``@numba.njit``)
            code_names = _used_names(ast.parse(src))
        except SyntaxError:
            code_names = set()
        if func is not None:
            code_names |= _code_names(func.__code__)
        for ref in sorted(code_names):
            if ref not in g or hasattr(builtins, ref) and g[ref] is getattr(builtins, ref):
                continue
            value = g[ref]
            if isinstance(value, types.ModuleType):
                mod = value.__name__
                if mod.split(".")[0] in DROPPED_MODULES:
                    continue
                imports[ref] = (f"import {mod}" if mod == ref else f"import {mod} as {ref}")
            elif (_python_function(value) is not None or isinstance(value, type)) and \
                    getattr(value, "__module__", None) == home:
                visit(value, ref)
            elif isinstance(value, (bool, int, float, complex, str, bytes, type(None))) or (
                    isinstance(value, tuple) and all(
                        isinstance(v, (bool, int, float, str)) for v in value)):
                consts[ref] = f"{ref} = {value!r}"
            elif hasattr(value, "__module__") and hasattr(value, "__name__"):
                mod = value.__module__
                if mod and mod != home and mod.split(".")[0] not in DROPPED_MODULES:
                    alias = "" if value.__name__ == ref else f" as {ref}"
                    imports[ref] = f"from {mod} import {value.__name__}{alias}"
            else:
                import numpy as np

                if isinstance(value, np.ndarray) and value.size <= 10000 and \
                        value.dtype.kind in "biuf":
                    consts[ref] = (f"import numpy as _np\n{ref} = _np.array("
                                   f"{value.tolist()!r}, dtype={str(value.dtype)!r})")
        defs.append((name, src))

    visit(fn, getattr(py, "__name__", task))
    parts = [*imports.values(), *consts.values(), *(src for _, src in defs)]
    source = "\n".join(parts) + "\n"
    functions = {n for n, _ in defs}
    name = py.__name__
    if name != task:
        source += f"\n{task} = {name}\n"
        functions.add(task)
    return Submission(name=task, source=source, functions=functions, problems=problems)
