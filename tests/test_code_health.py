"""The code-health rules the package keeps, checked over its sources.

One place for each idea: kernels take at most 12 positional inputs (grouped
into tuples otherwise), one read-only helper, one union-find, one name for
each kernel module, and the autograder reaches volvis_ref through its public
API only.
"""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = sorted((ROOT / "volvis_ref").rglob("*.py"))
GRADER = sorted((ROOT / "autograder").rglob("*.py"))
KERNEL_DECORATORS = {"kernel", "parallel_kernel", "exact_kernel", "inline_kernel"}
MAX_POSITIONAL = 12


def _rel(path):
    return str(path.relative_to(ROOT))


def _kernels(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef):
            names = {d.id if isinstance(d, ast.Name) else getattr(d, "attr", None)
                     for d in node.decorator_list}
            if names & KERNEL_DECORATORS:
                yield node


def test_the_scan_finds_the_kernels():
    found = sum(1 for p in LIBRARY for _ in _kernels(p))
    assert found > 150


@pytest.mark.parametrize("path", LIBRARY, ids=_rel)
def test_no_kernel_takes_more_than_12_positional_inputs(path):
    wide = [f"{node.name} ({len(node.args.posonlyargs) + len(node.args.args)})"
            for node in _kernels(path)
            if len(node.args.posonlyargs) + len(node.args.args) > MAX_POSITIONAL]
    assert not wide, f"{_rel(path)}: group these kernels' inputs: {', '.join(wide)}"


READ_ONLY = re.compile(r"flags\.writeable\s*=\s*False|setflags\(\s*write\s*=\s*False")
UNION_FIND = re.compile(r"parent\[\w+\]\s*=\s*parent\[parent\[")


@pytest.mark.parametrize("path", LIBRARY + GRADER, ids=_rel)
def test_one_read_only_helper_and_one_union_find(path):
    text = path.read_text()
    if path.name != "_validate.py":
        assert not READ_ONLY.search(text), (
            f"{_rel(path)} makes arrays read-only itself: use volvis_ref._validate.read_only")
    if path.name != "_union_find.py":
        assert not UNION_FIND.search(text), (
            f"{_rel(path)} has a union-find of its own: use volvis_ref._union_find")


def _module_imports(path):
    """(module or name imported, alias) for every import of a volvis_ref name in ``path``."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("volvis_ref"):
            for alias in node.names:
                yield node.module, alias.name, alias.asname, node.lineno
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("volvis_ref."):
                    parent, _, name = alias.name.rpartition(".")
                    yield parent, name, alias.asname, node.lineno


#: the attack catalogue is left out: its submissions are hostile on purpose (some do not parse)
TREES = LIBRARY + GRADER + sorted(p for p in (ROOT / "tests").rglob("*.py")
                                  if "attacks" not in p.parts)


@pytest.mark.parametrize("path", TREES, ids=_rel)
def test_kernel_modules_are_imported_under_their_own_name(path):
    renamed = [f"line {line}: {name} as {asname}"
               for _, name, asname, line in _module_imports(path)
               if name.endswith("_kernels") and asname not in (None, name)]
    assert not renamed, f"{_rel(path)}: import kernel modules by name: {'; '.join(renamed)}"


#: the input checks every public function shares: the grader validates with them too
SHARED = {"volvis_ref._validate"}


@pytest.mark.parametrize("path", GRADER, ids=_rel)
def test_the_autograder_uses_the_public_api(path):
    private = [f"line {line}: from {module} import {name}"
               for module, name, _, line in _module_imports(path)
               if module not in SHARED and (name.startswith("_") or any(
                   part.startswith("_") for part in module.split(".")[1:]))]
    assert not private, f"{_rel(path)} reaches into volvis_ref's internals: " + "; ".join(
        private)
