"""Find a student's functions in a ``.py`` file, a notebook, or a live function object.

The sandbox never runs a submission as it is: it runs a module made of the
submission's *definitions* only, in their original order,

* ``import`` / ``from ... import`` statements whose names the definitions use
  (imports of ``autograder`` and IPython magics are dropped; an import no
  definition needs is dropped too, so a plotting cell's ``import matplotlib``
  does not slow every task down),
* function and class definitions, with their decorators (``@numba.njit``),
  and functions made by assignment: ``lerp = lambda a, b, t: ...``,
  ``fast = numba.njit(slow)``, ``trilinear = my_trilinear``,
* ``from __future__`` imports,
* assignments of constants (``N = 64``, ``EPS = 1e-9``, ``AXES = (0, 1)``,
  ``TABLE = np.array([...])``, ``X = np.linspace(0, 1, 5)``) that a kept
  definition reads, so a demo cell's ``vol = np.zeros((512,) * 3)`` costs
  nothing,
* top-level ``if`` / ``try`` blocks made of the above
  (``try: import numba`` / ``except ImportError: numba = None``),

so cells that plot, print, time or call the exercise are left out. Each
notebook cell is parsed on its own: a syntax error costs the definitions of
that cell only, and it is reported with the tasks whose function it hides.

The generated module never changes what a kept statement means: its text is
copied unchanged (no re-indentation, so multi-line strings stay as written),
and a small driver compiles and runs each statement on its own in the
module's namespace, with the ``__future__`` flags in force where the student
wrote it. A statement that fails, an import of a module the sandbox does not
have included, is skipped and the reason kept in ``__volvis_skipped__``
(name -> reason), so the other definitions still load.

Everything a submission contains is hostile input (see DESIGN.md, "Autograder
security model"): :func:`load` reads only regular files (no symbolic links,
pipes or devices), and every size and depth it parses is bounded by one of
the ``MAX_*`` limits below, so no content can make it raise, hang or exhaust
memory; it reports the limit that was hit instead.
"""

from __future__ import annotations
import __future__ as future_features

import ast
import builtins
import errno
import inspect
import io
import json
import os
import re
import stat
import textwrap
import tokenize
import types
import warnings
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Submission", "load", "from_source", "from_notebook", "from_function"]

# --------------------------------------------------------------------------- limits

#: Largest submission file :func:`load` reads, in bytes. A notebook keeps its
#: figures, so this leaves room for many; a larger file is refused unread.
MAX_FILE_BYTES = 8 * 2**20
#: Deepest nesting of ``[`` / ``{`` in a notebook's JSON (outside strings).
#: nbformat needs about 6-10 levels; ``json.loads`` recurses once per level.
MAX_JSON_DEPTH = 64
#: Most characters of code in one notebook cell, or in one ``.py`` file.
MAX_CELL_CHARS = 2**18
#: Most characters of code over all cells of a notebook.
MAX_CODE_CHARS = 2**20
#: Most code cells of a notebook that are read.
MAX_CODE_CELLS = 2000
#: Deepest nesting of a parsed cell's syntax tree. Course code stays below 30;
#: Python's own compiler fails on ~1,000 (a chain of 1,200 ``+``).
MAX_AST_DEPTH = 200
#: Magic lines blanked one at a time (where Python's parser stops) before
#: every line starting with ``%`` or ``!`` is blanked at once.
MAX_MAGIC_RETRIES = 4

#: Modules a submission may import but the sandbox never needs.
DROPPED_MODULES = ("autograder", "IPython", "ipywidgets")
#: Modules that only draw: a value computed from them is never kept.
PLOTTING_MODULES = ("matplotlib", "pylab", "seaborn", "plotly", "bokeh", "pyvista",
                    "mpl_toolkits", "ipyvolume", "k3d", "vtk")
#: Calls that only show something: ``w = interact(f, x=1)`` is never kept.
_DISPLAY_CALLS = frozenset({"print", "display", "interact", "interactive", "interact_manual"})
#: Calls a constant may make: pure constructors, no I/O, no student function.
_CONSTANT_CALLS = frozenset({
    "array", "asarray", "ascontiguousarray", "asfortranarray", "linspace", "arange",
    "logspace", "geomspace", "zeros", "ones", "full", "empty", "eye", "identity",
    "zeros_like", "ones_like", "full_like", "empty_like", "stack", "vstack", "hstack",
    "dstack", "column_stack", "concatenate", "meshgrid", "indices", "repeat", "tile",
    "broadcast_to", "outer", "diag", "reshape", "astype", "copy", "transpose", "ravel",
    "flatten", "tolist", "cumsum", "prod", "sum", "min", "max", "abs", "round", "floor",
    "ceil", "sqrt", "cbrt", "hypot", "power", "exp", "log", "log2", "log10", "cos", "sin",
    "tan", "arccos", "arcsin", "arctan", "arctan2", "deg2rad", "rad2deg", "radians",
    "degrees", "finfo", "iinfo", "dtype", "default_rng", "float16", "float32", "float64",
    "complex64", "complex128", "int8", "int16", "int32", "int64", "uint8", "uint16",
    "uint32", "uint64", "bool_", "frozenset", "set", "tuple", "range", "list", "dict",
    "float", "int", "complex", "bool", "str", "bytes", "len", "sorted", "reversed",
    "zip", "enumerate", "namedtuple", "TypeVar",
})
#: Calls allowed in a kept ``if`` / ``try`` block (``except ImportError: print(...)``).
_BLOCK_CALLS = frozenset({"print", "warn"})

#: Module-level dict in the generated module: name -> why its definition failed.
SKIPPED = "__volvis_skipped__"

_SYMLINK = "the submission is a symbolic link; submit the file itself"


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
    #: Task name -> the function to call for it, where they differ (``check("lerp", my_lerp)``).
    entries: dict[str, str] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)

    def missing_message(self, function: str) -> str:
        """Why ``function`` is not available, for the task's output."""
        text = f"no function named {function!r} was found in the submission"
        if self.problems:
            text += " (" + "; ".join(self.problems[:3]) + ")"
        return text


def _refused(name: str, problem: str) -> Submission:
    return Submission(name=name, source="", problems=[problem])


# --------------------------------------------------------------------------- reading


def _file_kind_problem(mode: int) -> str:
    """Why a file of this ``st_mode`` is not read ("" for a regular file)."""
    if stat.S_ISREG(mode):
        return ""
    if stat.S_ISLNK(mode):
        return _SYMLINK
    if stat.S_ISDIR(mode):
        return "the submission is a directory, not a file"
    if stat.S_ISFIFO(mode):
        return "the submission is a named pipe (FIFO), not a regular file"
    if stat.S_ISSOCK(mode):
        return "the submission is a socket, not a regular file"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "the submission is a device, not a regular file"
    return "the submission is not a regular file"


def _too_big(size: str) -> str:
    return (f"the file is {size} bytes, more than the grader reads (MAX_FILE_BYTES = "
            f"{MAX_FILE_BYTES:,}); for a notebook, clear its outputs and submit it again")


def _read_file(path: Path) -> tuple[bytes | None, str]:
    """The bytes of the regular file ``path``, or ``None`` and why it was refused.

    A symbolic link would let a submission be the course's solution notebook,
    a FIFO or a device would block or never end: the path is opened without
    following a final symbolic link and without blocking, and only a regular
    file (checked on the open descriptor, so it cannot be swapped after the
    check) is read, at most ``MAX_FILE_BYTES + 1`` bytes of it.
    """
    try:
        problem = _file_kind_problem(os.lstat(path).st_mode)  # for the clearest message
    except OSError as exc:
        return None, f"the file cannot be read ({exc.strerror or exc})"
    if problem:
        return None, problem
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0) \
        | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        if exc.errno == errno.ELOOP:  # replaced by a link since the lstat
            return None, _SYMLINK
        return None, f"the file cannot be read ({exc.strerror or exc})"
    try:
        info = os.fstat(fd)
        problem = _file_kind_problem(info.st_mode)
        if problem:
            return None, problem
        if info.st_size > MAX_FILE_BYTES:
            return None, _too_big(f"{info.st_size:,}")
        data = bytearray()
        while len(data) <= MAX_FILE_BYTES:  # the size may have grown since the fstat
            block = os.read(fd, min(2**20, MAX_FILE_BYTES + 1 - len(data)))
            if not block:
                break
            data += block
        if len(data) > MAX_FILE_BYTES:
            return None, _too_big(f"more than {MAX_FILE_BYTES:,}")
        return bytes(data), ""
    except OSError as exc:
        return None, f"the file cannot be read ({exc.strerror or exc})"
    finally:
        os.close(fd)


def _decode(data: bytes, python: bool) -> tuple[str | None, list[str]]:
    """Text of a file's bytes: UTF-8, or a ``.py`` file's PEP 263 encoding.

    Bytes that do not decode are replaced by U+FFFD and reported (Python
    itself would refuse the file; a stray byte in a comment should not cost
    a student the assignment).
    """
    encoding = "utf-8-sig"
    if python:
        try:
            encoding, _ = tokenize.detect_encoding(io.BytesIO(data).readline)
        except SyntaxError as exc:
            return None, [f"the file's encoding declaration is not valid ({exc})"]
    try:
        return data.decode(encoding), []
    except UnicodeDecodeError as exc:
        text = data.decode(encoding, errors="replace")
        return text, [f"the file is not valid {encoding} (at byte {exc.start}); the bytes "
                      f"that do not decode were replaced by U+FFFD"]


def _as_text(text, what: str) -> tuple[str | None, list[str]]:
    if isinstance(text, (bytes, bytearray, memoryview)):
        return _decode(bytes(text), python=what == "source")
    if isinstance(text, str):
        return text, []
    return None, [f"the {what} is not text (got {type(text).__name__})"]


# The string-skipping pattern always matches from a '"' (to the closing quote or the
# end of the text), so the scan is linear even for unterminated strings.
_JSON_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*(?:"|\\?\Z)', re.S)
_NOT_BRACKET = re.compile(r"[^\[\]{}]+")


def _json_depth(text: str) -> int:
    """The deepest ``[`` / ``{`` nesting of JSON text, outside strings, without parsing it."""
    import numpy as np

    brackets = _NOT_BRACKET.sub("", _JSON_STRING.sub("", text)).encode("ascii")
    steps = np.zeros(256, dtype=np.int8)
    steps[[ord("["), ord("{")]] = 1
    steps[[ord("]"), ord("}")]] = -1
    depth = best = 0
    for start in range(0, len(brackets), 2**20):  # in blocks, to bound the memory
        levels = np.cumsum(steps[np.frombuffer(brackets, np.uint8, min(
            2**20, len(brackets) - start), start)], dtype=np.int64) + depth
        best = max(best, int(levels.max()))
        depth = int(levels[-1])
    return best


# --------------------------------------------------------------------------- syntax trees


def _ast_depth(tree: ast.AST, limit: int) -> int:
    """The depth of ``tree`` (iteratively; it stops counting past ``limit``)."""
    best = 0
    stack = [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > best:
            best = depth
            if best > limit:
                break
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))
    return best


def _attr_root(node: ast.AST) -> str | None:
    while isinstance(node, ast.Attribute):
        node = node.value
    return node.id if isinstance(node, ast.Name) else None


def _call_name(node: ast.Call) -> str | None:
    func = node.func
    return func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)


def _is_constant(node: ast.AST) -> bool:
    """Whether an expression is a constant: literals, names, arithmetic, constructor calls.

    Iterative, so no expression can exhaust the stack.
    """
    stack = [node]
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Constant, ast.Name)):
            continue
        if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            stack.extend(node.elts)
        elif isinstance(node, ast.Dict):
            if any(k is None for k in node.keys):
                return False
            stack.extend(node.keys)
            stack.extend(node.values)
        elif isinstance(node, (ast.Starred, ast.Attribute, ast.FormattedValue)):
            stack.append(node.value)
            if isinstance(node, ast.FormattedValue) and node.format_spec is not None:
                stack.append(node.format_spec)
        elif isinstance(node, ast.JoinedStr):
            stack.extend(node.values)
        elif isinstance(node, ast.UnaryOp):
            stack.append(node.operand)
        elif isinstance(node, ast.BinOp):
            stack.extend((node.left, node.right))
        elif isinstance(node, ast.BoolOp):
            stack.extend(node.values)
        elif isinstance(node, ast.Compare):
            stack.append(node.left)
            stack.extend(node.comparators)
        elif isinstance(node, ast.IfExp):
            stack.extend((node.test, node.body, node.orelse))
        elif isinstance(node, ast.Subscript):
            stack.extend((node.value, node.slice))
        elif isinstance(node, ast.Slice):
            stack.extend(p for p in (node.lower, node.upper, node.step) if p is not None)
        elif isinstance(node, ast.Call):
            if _call_name(node) not in _CONSTANT_CALLS or not isinstance(
                    node.func, (ast.Name, ast.Attribute)):
                return False
            if isinstance(node.func, ast.Attribute):
                stack.append(node.func.value)
            stack.extend(node.args)
            stack.extend(k.value for k in node.keywords)
        else:
            return False
    return True


def _module_of(node: ast.AST) -> list[str]:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if isinstance(node, ast.ImportFrom):
        return ["." * node.level + (node.module or "")]
    return []


def _import_in(node: ast.AST, modules: tuple[str, ...]) -> bool:
    """An absolute import of only the packages ``modules``."""
    if isinstance(node, ast.ImportFrom) and node.level:
        return False
    return all(m.split(".")[0] in modules for m in _module_of(node))


def _names(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def _target_names(targets) -> tuple[set[str], set[str], bool]:
    """``(bound, changed, simple)`` of assignment targets.

    ``X = ...`` binds X; ``X[0] = ...`` / ``np.x = ...`` change X / np;
    ``simple`` says every target is a (tuple of) plain name(s).
    """
    bound, changed, simple = set(), set(), True
    stack = list(targets)
    while stack:
        t = stack.pop()
        if isinstance(t, ast.Name):
            bound.add(t.id)
        elif isinstance(t, (ast.Tuple, ast.List)):
            stack.extend(t.elts)
        elif isinstance(t, ast.Starred):
            stack.append(t.value)
        else:
            simple = False
            root = _attr_root(t.value) if isinstance(t, (ast.Attribute, ast.Subscript)) else None
            if root is not None:
                changed.add(root)
    return bound, changed, simple


def _assign_parts(node: ast.AST):
    """``(targets, value)`` of an assignment with a value, else ``None``."""
    if isinstance(node, ast.Assign):
        return node.targets, node.value
    if isinstance(node, ast.AnnAssign) and node.value is not None:
        return [node.target], node.value
    return None


def _binds(node: ast.AST) -> set[str]:
    """The module-level names a statement (or a whole ``if`` / ``try`` block) binds."""
    names = set()
    stack = [node]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import):
            names |= {a.asname or a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names |= {a.asname or a.name for a in node.names if a.name != "*"}
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.If, ast.Try)):
            stack.extend(node.body + node.orelse + getattr(node, "finalbody", []))
            for handler in getattr(node, "handlers", []):
                if handler.name:
                    names.add(handler.name)
                stack.extend(handler.body)
        elif _assign_parts(node) is not None:
            names |= _target_names(_assign_parts(node)[0])[0]
    return names


def _code_names(code: types.CodeType) -> set[str]:
    """Global (and attribute) names a code object and the code nested in it may load."""
    names = set()
    stack = [code]
    while stack:
        code = stack.pop()
        names.update(code.co_names)
        stack.extend(c for c in code.co_consts if isinstance(c, types.CodeType))
    return names


# --------------------------------------------------------------------------- classification


class _Context:
    """What the statements seen so far bound: functions, and names that only display."""

    def __init__(self):
        self.functions: set[str] = set()
        self.display: set[str] = set()
        self.definitions = 0  # how many defs, classes and function assignments

    def copy(self) -> _Context:
        other = _Context()
        other.functions, other.display = set(self.functions), set(self.display)
        other.definitions = self.definitions
        return other


def _function_assignment(node: ast.AST, ctx: _Context) -> bool:
    """``f = lambda ...``, ``fast = numba.njit(slow)``, ``trilinear = my_trilinear``."""
    parts = _assign_parts(node)
    if parts is None or not _target_names(parts[0])[2]:
        return False
    value = parts[1]
    if isinstance(value, ast.Lambda):
        return True
    if isinstance(value, ast.Name):
        return value.id in ctx.functions
    if not isinstance(value, ast.Call) or _call_name(value) in _DISPLAY_CALLS \
            or _names(value.func) & ctx.display:
        return False
    return any(isinstance(a, ast.Lambda) or isinstance(a, ast.Name) and a.id in ctx.functions
               for a in value.args)


def _constant_assignment(node: ast.AST, ctx: _Context) -> bool:
    parts = _assign_parts(node)
    return parts is not None and _is_constant(parts[1]) and not _names(node) & ctx.display


def _definition(node: ast.AST, ctx: _Context) -> bool:
    decorators = getattr(node, "decorator_list", [])
    return not any(_names(d) & ctx.display for d in decorators)


def _is_main_guard(node: ast.If) -> bool:
    return "__name__" in _names(node.test)


def _block_is_kept(node: ast.AST, ctx: _Context) -> bool:
    """An ``if`` / ``try`` block of definitions, imports and constants only.

    Checked statement by statement with an explicit stack; the functions it
    defines are added to ``ctx.functions``.
    """
    stack = [node]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If):
            if _is_main_guard(node) or not _is_constant(node.test):
                return False
            stack.extend(node.body + node.orelse)
        elif isinstance(node, ast.Try):
            if any(h.type is not None and not _is_constant(h.type) for h in node.handlers):
                return False
            stack.extend(node.body + node.orelse + node.finalbody)
            stack.extend(s for h in node.handlers for s in h.body)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            if isinstance(node, ast.ImportFrom) and node.module == "__future__":
                return False
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            ctx.functions.add(node.name)
            ctx.definitions += 1
        elif isinstance(node, ast.ClassDef):
            ctx.definitions += 1
        elif isinstance(node, ast.Pass):
            pass
        elif isinstance(node, ast.Expr):
            if not (isinstance(node.value, ast.Constant) or isinstance(node.value, ast.Call)
                    and _call_name(node.value) in _BLOCK_CALLS):
                return False
        elif _function_assignment(node, ctx):
            ctx.functions |= _target_names(_assign_parts(node)[0])[0]
            ctx.definitions += 1
        elif not _constant_assignment(node, ctx):
            return False
    return True


@dataclass
class _Item:
    """One kept top-level statement."""

    kind: str  # "future", "import", "def", "const", "block"
    node: ast.stmt
    text: str  # its source, exactly as written
    label: str  # "cell 3" / "the file"
    line: int  # its first line in the cell
    flags: int  # the __future__ compiler flags in force for it
    binds: set[str]  # names it binds
    provides: set[str]  # names it binds or changes
    uses: set[str] = field(default_factory=set)  # global names it may read
    reads: set[str] = field(default_factory=set)  # names a constant's value reads


def _classify(node: ast.stmt, ctx: _Context) -> str | None:
    """The kind of a top-level statement, or ``None`` to leave it out."""
    if isinstance(node, ast.ImportFrom) and node.module == "__future__":
        return "future"
    if isinstance(node, (ast.Import, ast.ImportFrom)):
        if _import_in(node, DROPPED_MODULES + PLOTTING_MODULES):
            ctx.display |= _binds(node)
        if _import_in(node, DROPPED_MODULES):
            return None
        return "import"
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
        if not _definition(node, ctx):
            return None
        ctx.functions.add(node.name)
        return "def"
    if isinstance(node, ast.ClassDef):
        return "def" if _definition(node, ctx) else None
    if isinstance(node, (ast.If, ast.Try)):
        trial = ctx.copy()  # a block that is left out defines nothing
        if not _block_is_kept(node, trial):
            return None
        defines = trial.definitions > ctx.definitions
        ctx.functions, ctx.definitions = trial.functions, trial.definitions
        return "block-def" if defines else "block"
    if _function_assignment(node, ctx):
        ctx.functions |= _target_names(_assign_parts(node)[0])[0]
        return "def"
    if _constant_assignment(node, ctx):
        return "const"
    return None


# --------------------------------------------------------------------------- parsing cells


def _strip_magics(cell: str) -> str:
    """Blank every line that starts with ``%`` or ``!`` (keeps line numbers)."""
    lines = cell.split("\n")
    if lines and lines[0].lstrip().startswith("%%"):
        return ""
    return "\n".join("" if ln.lstrip().startswith(("%", "!")) else ln for ln in lines)


def _parse(text: str) -> ast.Module:
    with warnings.catch_warnings():  # invalid escapes warn; they are the student's business
        warnings.simplefilter("ignore")
        return ast.parse(text)


def _parse_cell(text: str) -> tuple[ast.Module, str]:
    """The tree of a cell, with IPython magic lines blanked.

    Only lines where Python's parser stops are blanked, so a line starting
    with ``%`` inside a multi-line string keeps its meaning; after
    ``MAX_MAGIC_RETRIES`` of them every such line is blanked at once.
    """
    if text.lstrip().startswith("%%"):  # a cell magic: not Python
        return ast.Module(body=[], type_ignores=[]), ""
    lines = text.split("\n")
    for _ in range(MAX_MAGIC_RETRIES):
        try:
            return _parse("\n".join(lines)), "\n".join(lines)
        except SyntaxError as exc:
            n = exc.lineno or 0
            if not (0 < n <= len(lines) and lines[n - 1].lstrip().startswith(("%", "!"))):
                raise
            lines[n - 1] = ""
    text = _strip_magics("\n".join(lines))
    return _parse(text), text


def _statement_text(lines: list[str], node: ast.stmt) -> tuple[int, str]:
    """``(first line, source)`` of a top-level statement, decorators included.

    Offsets of the ast are in UTF-8 bytes; a simple statement after ``;``
    starts inside its line.
    """
    decorators = getattr(node, "decorator_list", [])
    start, col = node.lineno, node.col_offset
    if decorators:
        start, col = min(d.lineno for d in decorators), 0
    end, end_col = node.end_lineno, node.end_col_offset
    part = [ln.encode("utf-8") for ln in lines[start - 1:end]]
    part[-1] = part[-1][:end_col]
    part[0] = part[0][col:]
    return start, b"\n".join(part).decode("utf-8")


def _future_flags(node: ast.ImportFrom) -> int:
    flags = 0
    for alias in node.names:
        feature = getattr(future_features, alias.name, None)
        flags |= getattr(feature, "compiler_flag", 0)
    return flags


def _chunk_items(label: str, text: str, flags: int, notebook: bool, ctx: _Context
                 ) -> tuple[list[_Item], int, str]:
    """The statements of one cell (or file), the ``__future__`` flags after it, a problem."""
    if "\0" in text:
        return [], flags, f"{label} contains a NUL character"
    text = text.replace("\r\n", "\n").replace("\r", "\n")  # as Python reads a file
    try:
        tree, text = _parse_cell(text)
    except SyntaxError as exc:
        return [], flags, f"{label} has a syntax error: {exc.msg} (line {exc.lineno})"
    except (RecursionError, MemoryError) as exc:
        return [], flags, (f"{label} is nested too deeply for Python's parser "
                           f"({type(exc).__name__}); simplify it")
    except Exception as exc:  # noqa: BLE001 - e.g. characters UTF-8 cannot encode
        return [], flags, f"{label} cannot be parsed ({type(exc).__name__}: {exc})"
    depth = _ast_depth(tree, MAX_AST_DEPTH)
    if depth > MAX_AST_DEPTH:
        return [], flags, (f"{label} nests more than {MAX_AST_DEPTH} levels deep (MAX_AST_DEPTH, "
                           f"e.g. a chain of hundreds of operators); simplify it")
    check = flags | (ast.PyCF_ALLOW_TOP_LEVEL_AWAIT if notebook else 0)
    try:  # what only the compiler rejects: misplaced __future__, 'return' outside a function
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            compile(text, label, "exec", check, dont_inherit=True)
    except SyntaxError as exc:
        return [], flags, f"{label} has a syntax error: {exc.msg} (line {exc.lineno})"
    except Exception as exc:  # noqa: BLE001 - RecursionError, MemoryError, ...
        return [], flags, f"{label} cannot be compiled ({type(exc).__name__}: {exc})"
    lines = text.split("\n")
    items = []
    for node in tree.body:
        kind = _classify(node, ctx)
        if kind is None:
            continue
        line, source = _statement_text(lines, node)
        binds = _binds(node)
        provides = set(binds)
        parts = _assign_parts(node)
        if parts is not None:
            provides |= _target_names(parts[0])[1]
        item = _Item(kind=kind, node=node, text=source, label=label, line=line, flags=flags,
                     binds=binds, provides=provides)
        if kind == "future":
            flags |= _future_flags(node)
        elif kind == "const":
            item.uses = item.reads = {n.id for n in ast.walk(node)
                                      if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)}
        elif kind != "import":
            item.uses = _uses(node, flags, label)
        items.append(item)
    return items, flags, ""


def _annotation_names(node: ast.stmt) -> set[str]:
    """Names in the annotations of a definition (``ClassVar``, ``Optional``, ...).

    Under ``from __future__ import annotations`` they are strings the code
    never loads, but ``dataclasses`` and ``typing.get_type_hints`` look
    them up in the module.
    """
    names = set()
    for sub in ast.walk(node):
        if isinstance(sub, ast.arg):
            annotations = [sub.annotation]
        elif isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef)):
            annotations = [sub.returns]
        elif isinstance(sub, ast.AnnAssign):
            annotations = [sub.annotation]
        else:
            continue
        names |= {n for a in annotations if a is not None for n in _names(a)}
    return names


def _uses(node: ast.stmt, flags: int, label: str) -> set[str]:
    """Global names a definition may read: those its compiled code loads (not its
    locals, so a demo ``vol = ...`` is not kept for ``def f(vol)``), and its annotations'."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            code = compile(ast.Module(body=[node], type_ignores=[]), label, "exec", flags,
                           dont_inherit=True)
        return _code_names(code) | _annotation_names(node)
    except (SyntaxError, ValueError, TypeError, RecursionError, MemoryError):
        return _names(node)


# --------------------------------------------------------------------------- selection


def _drop_unbound_constants(items: list[_Item]) -> list[_Item]:
    """Drop constants that read names nothing kept before them binds.

    A notebook's demo cells often compute a value from an array they made
    (``x = load_volume()`` is not a constant, ``h = x[1] - x[0]`` then
    reads an unbound ``x``); keeping such a line would only fail.
    """
    bound = set(dir(builtins))
    kept = []
    for item in items:
        if item.kind == "const" and item.reads - bound:
            continue
        bound |= item.binds
        kept.append(item)
    return kept


def _needed(items: list[_Item]) -> list[_Item]:
    """The items to run: definitions, and what they read, transitively.

    Imports, constants and blocks that define no function are kept only if
    a kept item may read a name they provide (star imports always).
    """
    keep = [False] * len(items)
    providers = defaultdict(list)
    queue: list[str] = []
    for i, item in enumerate(items):
        star = isinstance(item.node, ast.ImportFrom) and any(
            a.name == "*" for a in item.node.names)
        if item.kind in ("def", "block-def", "future") or star:
            keep[i] = True
            queue.extend(item.uses)
        else:
            for name in item.provides:
                providers[name].append(i)
    seen = set(queue)
    while queue:
        for i in providers.pop(queue.pop(), ()):
            if not keep[i]:
                keep[i] = True
                fresh = items[i].uses - seen
                seen |= fresh
                queue.extend(fresh)
    return [item for item, k in zip(items, keep) if k]


#: The start of every generated module. ``__volvis_define__`` compiles and runs one
#: statement in the module's namespace; the builtins it needs are bound before any
#: student code runs, so a student's ``def compile`` cannot break it. Its code is
#: compiled with the module's own file name and numbered as this file's lines, which hold
#: the statement's text unchanged: numba's ``cache=True`` needs a file that exists, and
#: tracebacks, ``inspect.getsource`` and numba's error messages show the student's line.
_DRIVER = f'''\
{SKIPPED} = {{}}


def __volvis_driver__(namespace, skipped, compile, exec, type, isinstance, Exception,
                      ImportError):
    filename = namespace.get("__file__") or "<submission>"  # a real file: numba's cache=True

    def define(source, offset, names, flags, modules=""):
        """Run one statement, its lines numbered as in this file; a failure skips ``names``."""
        try:
            exec(compile("\\n" * offset + source, filename, "exec", flags, True), namespace)
        except Exception as exc:
            try:
                reason = f"{{type(exc).__name__}}: {{exc}}"
            except Exception:
                reason = type(exc).__name__
            if modules and isinstance(exc, ImportError):
                reason = (f"import of {{modules}} failed: {{reason}} (only numpy, "
                          f"numba and the standard library are available while grading)")
            for name in names:
                skipped[name] = reason
        else:
            for name in names:
                skipped.pop(name, None)

    return define


__volvis_define__ = __volvis_driver__(
    globals(), {SKIPPED}, compile, exec, type, isinstance, Exception, ImportError)
del __volvis_driver__
'''


def _literal(text: str) -> list[str]:
    """Source lines of a string literal whose value is ``"\\n" + text + "\\n"``.

    A raw triple-quoted string shows the text unchanged, so the lines of the
    generated file are the student's lines (for tracebacks and ``inspect``);
    text holding both kinds of triple quote gets one ``repr`` per line.
    """
    for quote in ("'''", '"""'):
        if quote not in text:
            return [f"r{quote}", *text.split("\n"), quote]
    return ["'\\n'", *(repr(ln + "\n") for ln in text.split("\n"))]


def _module_source(name: str, items: list[_Item]) -> str:
    """The generated module: futures first, the driver, then one call per statement."""
    futures = []
    for item in items:
        if item.kind == "future":
            futures += [a.name for a in item.node.names if a.name not in futures]
    lines = [f"# The definitions of the submission {name!r}: each statement is the",
             "# student's text, unchanged, compiled and run on its own by __volvis_define__."]
    if futures:
        lines.append(f"from __future__ import {', '.join(futures)}")
    lines += _DRIVER.split("\n")
    for item in items:
        if item.kind == "future":
            continue
        names = tuple(sorted(item.binds))
        modules = ", ".join(map(repr, _module_of(item.node))) if item.kind == "import" else ""
        literal = _literal(item.text)
        lines.append("")
        lines.append(f"# --- {item.label}, line {item.line}")
        offset = len(lines)  # the literal opens on the next line, the text after it
        lines.append(f"__volvis_define__({literal[0]}")
        lines += literal[1:]
        lines.append(f", {offset}, {names!r}, {item.flags}, {modules!r})")
    return "\n".join(lines) + "\n"


def _select(chunks: list[tuple[str, str]], name: str, *, notebook: bool,
            problems: list[str] | None = None) -> Submission:
    """Keep the definitions of every parseable chunk ``(label, source)``."""
    problems = list(problems or [])
    ctx = _Context()
    items: list[_Item] = []
    flags = 0
    for label, text in chunks:
        if not text.strip():
            continue
        found, flags, problem = _chunk_items(label, text, flags, notebook, ctx)
        if problem:
            problems.append(problem)
        items += found
    items = _needed(_drop_unbound_constants(items))
    return Submission(name=name, source=_module_source(name, items) if items else "",
                      functions=ctx.functions & {n for i in items for n in i.binds},
                      problems=problems)


# --------------------------------------------------------------------------- entry points


def _safely(build, name: str) -> Submission:
    """``build()``, or a Submission naming the failure: no content makes the loader raise."""
    try:
        return build()
    except (RecursionError, MemoryError) as exc:
        return _refused(name, f"the submission is too large or too deeply nested to read "
                              f"({type(exc).__name__})")
    except Exception as exc:  # noqa: BLE001 - a loader bug costs this submission only
        return _refused(name, f"the submission could not be read ({type(exc).__name__}: {exc})")


def from_source(text: str | bytes, *, name: str = "submission") -> Submission:
    """A ``.py`` submission (one chunk: a syntax error anywhere loses the whole file)."""
    def build():
        source, problems = _as_text(text, "source")
        if source is None:
            return Submission(name=name, source="", problems=problems)
        if len(source) > MAX_CELL_CHARS:
            return _refused(name, f"the file has {len(source):,} characters of code, more than "
                                  f"the grader reads (MAX_CELL_CHARS = {MAX_CELL_CHARS:,})")
        return _select([("the file", source)], name, notebook=False, problems=problems)
    return _safely(build, name)


def _notebook_chunks(nb) -> tuple[list[tuple[str, str]], list[str]]:
    """``(label, source)`` of the code cells, within the limits, and what was refused."""
    if not isinstance(nb, dict) or not isinstance(nb.get("cells"), list):
        return [], ["the notebook cannot be read (it has no list of cells; nbformat 4 is "
                    "expected)"]
    chunks, problems, total = [], [], 0
    for number, cell in enumerate(nb["cells"], 1):
        label = f"cell {number}"
        if not isinstance(cell, dict):
            problems.append(f"{label} is not a JSON object")
            continue
        if cell.get("cell_type") != "code":
            continue
        if len(chunks) == MAX_CODE_CELLS:
            problems.append(f"the notebook has more than {MAX_CODE_CELLS} code cells "
                            f"(MAX_CODE_CELLS); {label} and the cells after it were ignored")
            break
        src = cell.get("source", "")
        if isinstance(src, list) and all(isinstance(s, str) for s in src):
            src = "".join(src)
        if not isinstance(src, str):
            problems.append(f"{label} has a source that is not text")
            continue
        if len(src) > MAX_CELL_CHARS:
            problems.append(f"{label} has {len(src):,} characters, more than the grader "
                            f"reads (MAX_CELL_CHARS = {MAX_CELL_CHARS:,})")
            continue
        total += len(src)
        if total > MAX_CODE_CHARS:
            problems.append(f"the notebook has more than {MAX_CODE_CHARS:,} characters of "
                            f"code (MAX_CODE_CHARS); {label} and the cells after it were "
                            f"ignored")
            break
        chunks.append((label, src))
    return chunks, problems


def from_notebook(text: str | bytes, *, name: str = "submission") -> Submission:
    """A notebook (JSON text of an ``.ipynb``); each code cell is parsed on its own.

    Outputs and metadata are never looked at, but ``json.loads`` recurses
    into them: the nesting of the whole text is measured first, and a
    notebook nested deeper than ``MAX_JSON_DEPTH`` is refused unparsed.
    """
    def build():
        doc, problems = _as_text(text, "notebook")
        if doc is None:
            return Submission(name=name, source="", problems=problems)
        if len(doc) > MAX_FILE_BYTES:
            return _refused(name, _too_big(f"{len(doc):,}"))
        depth = _json_depth(doc)
        if depth > MAX_JSON_DEPTH:
            return _refused(name, f"the notebook cannot be read: its JSON nests {depth:,} "
                                  f"levels deep, the grader reads at most {MAX_JSON_DEPTH} "
                                  f"(MAX_JSON_DEPTH)")
        try:
            nb = json.loads(doc)
        except ValueError as exc:
            return _refused(name, f"the notebook cannot be read ({exc})")
        chunks, refused = _notebook_chunks(nb)
        return _select(chunks, name, notebook=True, problems=problems + refused)
    return _safely(build, name)


def load(path: str | Path) -> Submission:
    """Read a ``.py`` or ``.ipynb`` submission; never raises, whatever the path holds.

    Only a regular file is read (see :func:`_read_file`): a symbolic link,
    a directory, a FIFO or a device gives a Submission with no source and
    the reason in ``problems``.
    """
    try:
        path = Path(path)
        name = path.stem
    except TypeError as exc:
        return _refused("submission", f"the submission path is not valid ({exc})")

    def build():
        data, problem = _read_file(path)
        if data is None:
            return _refused(name, problem)
        notebook = path.suffix.lower() == ".ipynb"
        text, problems = _decode(data, python=not notebook)
        if text is None:
            return Submission(name=name, source="", problems=problems)
        sub = from_notebook(text, name=name) if notebook else from_source(text, name=name)
        sub.problems[:0] = problems
        return sub
    return _safely(build, name)


# --------------------------------------------------------------------------- live functions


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
            code_names = _names(_parse(src))
        except (SyntaxError, ValueError, RecursionError, MemoryError):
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
    entries = {}
    if name != task:
        # call the function by its own name: an alias ``task = name`` would
        # shadow a helper of that name the function itself calls
        entries[task] = name
        functions.add(task)
    return Submission(name=task, source=source, functions=functions, problems=problems,
                      entries=entries)
