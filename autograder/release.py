"""Instructor notebook -> student notebook (``volvis-release``).

An instructor writes one notebook, ``lessons/source/NN_topic.ipynb``, with the
solutions in it. This module derives the student version from it:

* in a code cell, the lines from ``### BEGIN SOLUTION`` to ``### END SOLUTION``
  (markers included) become ``raise NotImplementedError("write your solution here")``
  at the marker's indentation; a block at the top level of a cell (marker not
  indented) becomes ``# YOUR CODE HERE`` followed by that ``raise``;
* in a markdown cell, such a block becomes ``_Your answer here._``;
* a code cell whose first non-blank line is ``### HIDDEN TESTS``, and any cell
  tagged ``hidden-tests``, is removed;
* the lines from ``### BEGIN HIDDEN TESTS`` to ``### END HIDDEN TESTS`` are
  removed from a code cell;
* outputs and execution counts are stripped, except the outputs of cells that
  nbval compares (a ``# NBVAL_CHECK_OUTPUT`` comment line or the
  ``nbval-check-output`` tag): their recorded outputs are what nbval checks the
  student notebook against, so they are kept, with their execution counts (nbval treats a cell with outputs but no count as never run);
* notebook metadata keeps only ``kernelspec`` and ``language_info.name``; cell
  metadata keeps only ``tags``, ``editable``, ``deletable``, ``slideshow`` and
  ``jupyter``; cell ids are the source's ids (or ``cell-<n>`` with n the cell's
  0-based position in the source where a source cell has no usable id).

The result is deterministic: the same source gives a byte-identical file
(:func:`dumps`: nbformat's on-disk JSON, ``indent=1``, sorted keys,
``ensure_ascii=False`` and a trailing newline).
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import re
import sys
import tempfile
from pathlib import Path

__all__ = [
    "ReleaseError",
    "release_notebook",
    "dumps",
    "release_file",
    "main",
]

SOLUTION_BEGIN = "### BEGIN SOLUTION"
SOLUTION_END = "### END SOLUTION"
HIDDEN_BEGIN = "### BEGIN HIDDEN TESTS"
HIDDEN_END = "### END HIDDEN TESTS"
HIDDEN_CELL = "### HIDDEN TESTS"
HIDDEN_TAG = "hidden-tests"
STUB = 'raise NotImplementedError("write your solution here")'
TOP_LEVEL_PROMPT = "# YOUR CODE HERE"
MARKDOWN_ANSWER = "_Your answer here._"
NBVAL_CHECK_TAG = "nbval-check-output"

_KEPT_CELL_METADATA = ("deletable", "editable", "jupyter", "slideshow", "tags")
_DEFAULT_KERNELSPEC = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}
_CELL_ID = re.compile(r"^[a-zA-Z0-9_-]{1,64}$")
_ATTACHMENT_REF = re.compile(r"attachment:([^\s)\"'>]+)")
# Lines that look like a marker but are not spelled exactly like one: releasing
# them silently would leak a solution, so they are errors.
_CODE_MARKER_LIKE = re.compile(r"^#+\s*((BEGIN|END)\s+(SOLUTIONS?|HIDDEN\s+TESTS?)|HIDDEN\s+TESTS?)\b", re.IGNORECASE)
_MARKDOWN_MARKER_LIKE = re.compile(r"^#+\s*(BEGIN|END)\s+SOLUTIONS?\s*$", re.IGNORECASE)


class ReleaseError(ValueError):
    """A source notebook cannot be released (unbalanced or malformed markers, bad format)."""


def _text(value, *, where: str) -> str:
    """A notebook text field (a string or nbformat's list of lines) as one string."""
    if isinstance(value, str):
        return value
    if isinstance(value, list) and all(isinstance(part, str) for part in value):
        return "".join(value)
    raise ReleaseError(f"{where}: expected a string or a list of strings, got {type(value).__name__}")


def _lines(text: str) -> list[str]:
    """nbformat's on-disk form of a multi-line string."""
    return text.splitlines(True)


def _first_line(source: str) -> str:
    for line in source.split("\n"):
        if line.strip():
            return line.strip()
    return ""


def _is_nbval_checked(source: str, tags: list[str]) -> bool:
    if NBVAL_CHECK_TAG in tags:
        return True
    for line in source.split("\n"):
        line = line.strip()
        if line.startswith("#") and line[1:].strip() == "NBVAL_CHECK_OUTPUT":
            return True
    return False


def _replace_blocks(source: str, *, kinds: dict, marker_like: re.Pattern, where: str) -> str:
    """Replace or drop the marked blocks of one cell's source.

    ``kinds`` maps a begin marker to ``(end marker, replacement)`` where
    ``replacement(indent)`` gives the lines that stand for the block.
    """
    ends = {end: begin for begin, (end, _) in kinds.items()}
    out: list[str] = []
    open_marker = None
    open_line = 0
    for number, line in enumerate(source.replace("\r\n", "\n").split("\n"), start=1):
        marker = line.strip()
        if marker in kinds:
            if open_marker is not None:
                raise ReleaseError(
                    f"{where}: {marker!r} on line {number} opens a block inside the block "
                    f"opened by {open_marker!r} on line {open_line}; close that one first "
                    f"with {kinds[open_marker][0]!r}"
                )
            open_marker, open_line = marker, number
            indent = line[: len(line) - len(line.lstrip())]
            out.extend(kinds[marker][1](indent))
        elif marker in ends:
            if open_marker != ends[marker]:
                opened = (
                    "no block is open"
                    if open_marker is None
                    else f"the open block was opened by {open_marker!r} on line {open_line}"
                )
                raise ReleaseError(f"{where}: {marker!r} on line {number} has no matching {ends[marker]!r} ({opened})")
            open_marker = None
        elif marker_like.match(marker):
            raise ReleaseError(
                f"{where}: line {number} looks like a marker but is not one: {marker!r}; "
                f"markers are exactly {', '.join(repr(m) for pair in kinds.items() for m in (pair[0], pair[1][0]))}"
                + (f" or {HIDDEN_CELL!r} as a cell's first line" if HIDDEN_BEGIN in kinds else "")
            )
        elif open_marker is None:
            out.append(line)
    if open_marker is not None:
        raise ReleaseError(
            f"{where}: {open_marker!r} on line {open_line} is never closed by {kinds[open_marker][0]!r}"
        )
    return "\n".join(out)


_CODE_BLOCKS = {
    SOLUTION_BEGIN: (SOLUTION_END, lambda indent: [indent + STUB] if indent else [TOP_LEVEL_PROMPT, STUB]),
    HIDDEN_BEGIN: (HIDDEN_END, lambda indent: []),
}
_MARKDOWN_BLOCKS = {SOLUTION_BEGIN: (SOLUTION_END, lambda indent: [indent + MARKDOWN_ANSWER])}


def _release_code_source(source: str, *, where: str) -> str:
    lines = source.split("\n")
    first = _first_line(source)
    for number, line in enumerate(lines, start=1):
        if line.strip() == HIDDEN_CELL and first != HIDDEN_CELL:
            raise ReleaseError(
                f"{where}: {HIDDEN_CELL!r} on line {number} only marks a hidden cell as the cell's first "
                f"line; to hide part of a cell use {HIDDEN_BEGIN!r} ... {HIDDEN_END!r}"
            )
    return _replace_blocks(source, kinds=_CODE_BLOCKS, marker_like=_CODE_MARKER_LIKE, where=where)


def _clean_outputs(outputs: list, *, where: str) -> list:
    """Recorded outputs of an nbval-checked cell, in on-disk form (counts kept for nbval)."""
    cleaned = []
    for output in copy.deepcopy(outputs):
        if not isinstance(output, dict):
            raise ReleaseError(f"{where}: an output is not a JSON object")
        output.pop("transient", None)
        if output.get("output_type") == "stream":
            output["text"] = _lines(_text(output.get("text", ""), where=where))
        if output.get("output_type") in ("execute_result", "display_data"):
            data = output.get("data", {})
            for key, value in list(data.items()):
                if key.startswith("text/") or key in ("application/javascript", "image/svg+xml"):
                    data[key] = _lines(_text(value, where=where))
            output.setdefault("metadata", {})
        cleaned.append(output)
    return cleaned


def _cell_metadata(metadata: dict) -> dict:
    kept = {key: copy.deepcopy(metadata[key]) for key in _KEPT_CELL_METADATA if key in metadata}
    if "tags" in kept:
        tags = [tag for tag in kept["tags"] if tag != HIDDEN_TAG]
        if tags:
            kept["tags"] = tags
        else:
            del kept["tags"]
    return kept


def _notebook_metadata(metadata: dict) -> dict:
    kernelspec = metadata.get("kernelspec") or _DEFAULT_KERNELSPEC
    language = (metadata.get("language_info") or {}).get("name") or kernelspec.get("language") or "python"
    return {"kernelspec": copy.deepcopy(kernelspec), "language_info": {"name": language}}


def release_notebook(source_nb: dict, *, name: str = "notebook") -> dict:
    """The student version of an instructor notebook.

    Parameters
    ----------
    source_nb : dict
        An nbformat-4 notebook as read from disk (``json.load``) or as an
        ``nbformat.NotebookNode``; cell sources may be strings or lists of lines.
        It is not modified.
    name : str, optional
        How errors name the notebook (usually its path).

    Returns
    -------
    dict
        The student notebook in nbformat's on-disk form (texts as lists of
        lines, like ``json.load`` of a ``.ipynb`` file), nbformat 4.5 with cell
        ids. :func:`dumps` gives its file contents. Releasing a student
        notebook again gives it back unchanged.

    Raises
    ------
    ReleaseError
        If the notebook is not nbformat 4, or a cell has unbalanced, nested or
        misspelt markers; the message names ``name`` and the 1-based cell number.
    """
    if not isinstance(source_nb, dict):
        raise ReleaseError(f"{name}: expected a notebook (a dict), got {type(source_nb).__name__}")
    if source_nb.get("nbformat") != 4:
        raise ReleaseError(f"{name}: expected an nbformat 4 notebook, got nbformat={source_nb.get('nbformat')!r}")
    cells = source_nb.get("cells")
    if not isinstance(cells, list):
        raise ReleaseError(f"{name}: the notebook has no list of 'cells'")

    released = []
    used_ids: set[str] = set()
    for index, cell in enumerate(cells):
        if not isinstance(cell, dict) or cell.get("cell_type") not in ("code", "markdown", "raw"):
            raise ReleaseError(f"{name}, cell {index + 1}: not a code, markdown or raw cell")
        kind = cell["cell_type"]
        cell_id = cell.get("id")
        where = f"{name}, cell {index + 1} ({kind}" + (f", id {cell_id!r})" if cell_id else ")")
        source = _text(cell.get("source", ""), where=where)
        metadata = cell.get("metadata") or {}
        tags = metadata.get("tags") or []
        if HIDDEN_TAG in tags or (kind == "code" and _first_line(source) == HIDDEN_CELL):
            continue

        if not (isinstance(cell_id, str) and _CELL_ID.match(cell_id)) or cell_id in used_ids:
            cell_id = f"cell-{index}"
            suffix = 0
            while cell_id in used_ids:
                suffix += 1
                cell_id = f"cell-{index}-{suffix}"
        used_ids.add(cell_id)

        new = {"cell_type": kind, "id": cell_id, "metadata": _cell_metadata(metadata)}
        if kind == "code":
            source = _release_code_source(source, where=where)
            checked = _is_nbval_checked(source, tags)
            new["outputs"] = _clean_outputs(cell.get("outputs") or [], where=where) if checked else []
            # nbval treats a cell with outputs but no execution count as never run
            count = cell.get("execution_count")
            new["execution_count"] = count if new["outputs"] and isinstance(count, int) else None
        elif kind == "markdown":
            source = _replace_blocks(source, kinds=_MARKDOWN_BLOCKS, marker_like=_MARKDOWN_MARKER_LIKE, where=where)
            attachments = cell.get("attachments") or {}
            referenced = set(_ATTACHMENT_REF.findall(source))
            kept = {key: copy.deepcopy(value) for key, value in attachments.items() if key in referenced}
            if kept:
                for bundle in kept.values():
                    for mime, value in list(bundle.items()):
                        if mime.startswith("text/") or mime in ("application/javascript", "image/svg+xml"):
                            bundle[mime] = _lines(_text(value, where=where))
                new["attachments"] = kept
        new["source"] = _lines(source)
        released.append(new)

    notebook = {
        "cells": released,
        "metadata": _notebook_metadata(source_nb.get("metadata") or {}),
        "nbformat": 4,
        "nbformat_minor": 5,
    }
    _validate(notebook, name=name)
    return notebook


def _validate(notebook: dict, *, name: str) -> None:
    import nbformat

    try:
        nbformat.validate(nbformat.from_dict(copy.deepcopy(notebook)), version=4)
    except nbformat.ValidationError as error:
        raise ReleaseError(f"{name}: the released notebook is not valid nbformat 4: {error.message}") from None


def dumps(notebook: dict) -> str:
    """The file contents of a notebook: nbformat's JSON layout and a trailing newline."""
    return json.dumps(notebook, indent=1, sort_keys=True, ensure_ascii=False, separators=(",", ": ")) + "\n"


def release_file(source: Path) -> str:
    """The student file contents for the source notebook at ``source``."""
    source = Path(source)
    try:
        text = source.read_text(encoding="utf-8")
    except OSError as error:
        raise ReleaseError(f"{source}: cannot read: {error.strerror or error}") from None
    try:
        notebook = json.loads(text)
    except json.JSONDecodeError as error:
        raise ReleaseError(f"{source}: not a JSON notebook: {error}") from None
    return dumps(release_notebook(notebook, name=str(source)))


def _new_file_mode(path: Path) -> int:
    """The mode a replaced file keeps, or a new file gets under the umask (mkstemp's is 0600)."""
    try:
        return path.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0o022)
        os.umask(umask)
        return 0o666 & ~umask


def _write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
        os.chmod(tmp, _new_file_mode(path))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def main(argv: list[str] | None = None) -> int:
    """``volvis-release SOURCE.ipynb... --out DIR [--check]``.

    Returns 0 when every student notebook was written (or, with ``--check``,
    is in sync), 1 when ``--check`` found files out of sync, 2 on an error
    (nothing is written then).
    """
    parser = argparse.ArgumentParser(
        prog="volvis-release",
        description="Make student notebooks from instructor notebooks: solutions become stubs, "
        "hidden tests and outputs are removed.",
    )
    parser.add_argument("sources", nargs="+", type=Path, metavar="SOURCE.ipynb", help="instructor notebooks")
    parser.add_argument("--out", "-o", type=Path, required=True, metavar="DIR", help="folder for the student notebooks")
    parser.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 and list the student notebooks that are missing or out of sync",
    )
    args = parser.parse_args(argv)

    targets: dict[Path, Path] = {}
    for source in args.sources:
        target = args.out / source.name
        if target in targets:
            print(f"volvis-release: error: {source} and {targets[target]} would both write {target}", file=sys.stderr)
            return 2
        if source.resolve() == target.resolve():
            print(f"volvis-release: error: {source} would overwrite itself; choose another --out", file=sys.stderr)
            return 2
        targets[target] = source

    try:
        released = {target: release_file(source) for target, source in targets.items()}
    except ReleaseError as error:
        print(f"volvis-release: error: {error}", file=sys.stderr)
        return 2

    if args.check:
        stale = []
        for target, text in released.items():
            try:
                current = target.read_bytes()
            except FileNotFoundError:
                stale.append(f"{target} (missing; source {targets[target]})")
                continue
            if current != text.encode("utf-8"):
                stale.append(f"{target} (out of sync with {targets[target]})")
        if stale:
            print("volvis-release: student notebooks out of sync:", file=sys.stderr)
            for line in stale:
                print(f"  {line}", file=sys.stderr)
            sources = " ".join(str(source) for source in args.sources)
            print(f"run: volvis-release {sources} --out {args.out}", file=sys.stderr)
            return 1
        print(f"volvis-release: {len(released)} student notebook(s) in sync")
        return 0

    args.out.mkdir(parents=True, exist_ok=True)
    for target, text in released.items():
        try:
            unchanged = target.read_bytes() == text.encode("utf-8")
        except FileNotFoundError:
            unchanged = False
        if unchanged:
            print(f"unchanged {target}")
        else:
            _write_atomic(target, text)
            print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
