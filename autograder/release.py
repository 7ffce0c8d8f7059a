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
  student notebook against, so they are kept, with their execution counts (nbval
  treats a cell with outputs but no count as never run);
* a marker is a line of its own: optional indentation, one or more ``#``, one
  space and the marker's words in capitals (``### BEGIN SOLUTION``, ``# END
  SOLUTION``); anything that looks like a marker but is not spelled exactly
  like one -- other case, underscores, missing or extra spaces, a typo within
  two edits (``### BEGIN SOLUTON``, ``BEGIN_SOLUTION``), ``### SOLUTION``,
  ``# YOUR SOLUTION``, a marker after code on the same line -- is an error, as
  are unbalanced or nested markers and markers in a raw cell: a misspelt pair
  would otherwise ship the solution;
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
import re
import sys
import unicodedata
from pathlib import Path

from autograder._files import write_atomic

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
_DEFAULT_KERNELSPEC = {"display_name": "Python 3 (ipykernel)", "language": "python",
                       "name": "python3"}
_CELL_ID = re.compile(r"^[a-zA-Z0-9_-]{1,64}$")
_ATTACHMENT_REF = re.compile(r"attachment:([^\s)\"'>]+)")
# Lines that look like a marker but are not spelled exactly like one: releasing
# them silently would leak a solution, so they are errors (see _marker_like).
_CODE_MARKER_LIKE = re.compile(
    r"^#+\s*((BEGIN|END)\s+(SOLUTIONS?|HIDDEN\s+TESTS?)|HIDDEN\s+TESTS?)\b", re.IGNORECASE)
_MARKDOWN_MARKER_LIKE = re.compile(r"^#+\s*(BEGIN|END)\s+SOLUTIONS?\s*$", re.IGNORECASE)
# The exact form of a marker: any number of '#', one space, the words in capitals.
_CANONICAL = re.compile(
    r"^#+ (BEGIN SOLUTION|END SOLUTION|BEGIN HIDDEN TESTS|END HIDDEN TESTS|HIDDEN TESTS)$")
_SOLUTION_PHRASES = ("begin solution", "end solution")
_HIDDEN_PHRASES = ("begin hidden tests", "end hidden tests", "hidden tests")
_MAX_TYPOS = 2
# Words that, with a form of "solution" and nothing else, make a line a marker
# ("### SOLUTION", "# YOUR SOLUTION", "# solution begin", "# END SOLN").
_BEGIN_WORDS = ("begin", "begins", "start", "starts")
_END_WORDS = ("end", "ends", "stop")
_OWNER_WORDS = ("your", "my", "here")
_MARKER_WORDS = _BEGIN_WORDS + _END_WORDS + _OWNER_WORDS
_SOLUTION_ABBREVIATIONS = ("sol", "soln", "sln", "solns")


class ReleaseError(ValueError):
    """A source notebook cannot be released (unbalanced or malformed markers, bad format)."""


def _levenshtein(a: str, b: str, limit: int | None = None) -> int:
    """Edit distance (insertions, deletions, substitutions) between ``a`` and ``b``.

    With ``limit``, a distance above it is reported as ``limit + 1``, and only
    the diagonal band of the table that can stay within it is computed.
    """
    if len(a) < len(b):
        a, b = b, a
    if limit is None:
        limit = len(a)
    big = limit + 1
    if len(a) - len(b) > limit:
        return big
    previous = [min(j, big) for j in range(len(b) + 1)]
    for i in range(1, len(a) + 1):
        low, high = max(1, i - limit), min(len(b), i + limit)
        current = [big] * (len(b) + 1)
        current[0] = min(i, big)
        for j in range(low, high + 1):
            current[j] = min(previous[j] + 1, current[j - 1] + 1,
                             previous[j - 1] + (a[i - 1] != b[j - 1]), big)
        if min(current[low - 1 : high + 1]) >= big:
            return big
        previous = current
    return previous[-1]


def _normalise(line: str) -> str:
    """A marker-ish line reduced to its words.

    ``'  ### Begin_Solution:'`` -> ``'begin solution'``.
    """
    text = unicodedata.normalize("NFKC", line).casefold().replace("_", " ").replace("-", " ")
    text = re.sub(r"^[\W_]+|[\W_]+$", "", text)
    return " ".join(text.split())


def _canonical(line: str) -> str | None:
    """The marker constant (``'### BEGIN SOLUTION'`` ...) a stripped line spells exactly.

    None if it spells none.
    """
    match = _CANONICAL.match(line)
    return f"### {match.group(1)}" if match else None


def _is_solution_word(word: str) -> bool:
    if word in _SOLUTION_ABBREVIATIONS:
        return True
    # within two edits of "solution" but starting with "s" unless one edit away, so that
    # "resolution" and "evolution" are not taken for misspellings of it
    distance = _levenshtein(word, "solution", _MAX_TYPOS)
    return distance <= 1 or (distance <= _MAX_TYPOS and word.startswith("s"))


def _is_close(word: str, known_words) -> bool:
    """``word`` is one of ``known_words``, or one edit from one of four letters, or two
    from a longer one."""
    return any(
        _levenshtein(word, known, 2) <= (0 if len(known) <= 3 else 1 if len(known) == 4 else 2)
        for known in known_words
    )


def _is_marker_word(word: str) -> bool:
    return _is_close(word, _MARKER_WORDS)


def _near_phrase(words: str, phrases) -> str | None:
    """The phrase ``words`` is within two edits of (spaces ignored as well), else None."""
    squashed = words.replace(" ", "")
    for phrase in phrases:
        if (_levenshtein(words, phrase, _MAX_TYPOS) <= _MAX_TYPOS
                or _levenshtein(squashed, phrase.replace(" ", ""), _MAX_TYPOS) <= _MAX_TYPOS):
            return phrase
    return None


def _near_marker(line: str, phrases) -> str | None:
    """The phrase whose marker the whole line is within two edits of (``#4# BEGIN
    SOLUTION``), else None."""
    text = " ".join(unicodedata.normalize("NFKC", line).casefold().split())
    for phrase in phrases:
        if _levenshtein(text, "### " + phrase, _MAX_TYPOS) <= _MAX_TYPOS:
            return phrase
    return None


def _phrases(kind: str) -> tuple[str, ...]:
    """The markers' words that a line of a ``kind`` cell must not come close to."""
    return _SOLUTION_PHRASES + (() if kind == "markdown" else _HIDDEN_PHRASES)


def _marker_like(line: str, *, kind: str) -> str | None:
    """The marker the stripped line ``line`` (not an exact marker) seems meant to be, or None.

    A line is taken for a marker when it is within two edits of one
    (``#4# BEGIN SOLUTION``) or its words (:func:`_normalise`) are within two
    edits of a marker's (``BEGIN_SOLUTION``, ``## begin soluton:``, ``**END
    SOLUTION**``). A comment or heading line (one starting with ``#``) also
    is when it has at most four words, one of them "solution" (or a
    misspelling or abbreviation of it) and the others from ``_MARKER_WORDS``
    (``### SOLUTION``, ``# YOUR SOLUTION``, ``# solution begin``), or when it
    starts like a marker (``# END SOLUTION of ...``).
    Without a begin or end word, such a line counts only in marker style:
    in capitals, or in a code cell with ``##`` or "your" (``## Solution``,
    ``# your solution here``, not ``# solution.``, which ends many a wrapped
    comment, nor a markdown heading ``## Your solution``). ``kind`` is the
    cell type; markdown has no hidden-test markers.
    """
    words = _normalise(line)
    if not words:
        return None
    if phrase := _near_marker(line, _phrases(kind)):
        return "### " + phrase.upper()
    if not line.startswith("#"):
        # ordinary code and prose: only a line of nothing but a marker's words
        if re.fullmatch(r"[a-z ]+", words) and (phrase := _near_phrase(words, _phrases(kind))):
            return "### " + phrase.upper()
        return None
    phrase = _near_phrase(words, _phrases(kind))
    if phrase is not None:
        return "### " + phrase.upper()
    tokens = [token.strip(".,:;!?*`'\"()[]") for token in words.split()]
    tokens = [token for token in tokens if token]
    if 0 < len(tokens) <= 4 and any(_is_solution_word(token) for token in tokens):
        if all(_is_solution_word(token) or _is_marker_word(token) for token in tokens):
            ends = any(_is_close(token, _END_WORDS) for token in tokens)
            begins = any(_is_close(token, _BEGIN_WORDS) for token in tokens)
            yours = any(_is_close(token, _OWNER_WORDS) for token in tokens)
            # a lone "# solution." is often the last line of a wrapped comment, and "## Your
            # solution" an ordinary markdown heading: without a begin or end word, such a
            # line is a marker only in marker style (capitals, or in code "##" or "your")
            if ends or begins or line.upper() == line or (
                    kind == "code" and (yours or line.startswith("##"))):
                return SOLUTION_END if ends else SOLUTION_BEGIN
    pattern = _MARKDOWN_MARKER_LIKE if kind == "markdown" else _CODE_MARKER_LIKE
    if pattern.match(line):
        return "### " + " ".join(line.lstrip("#").split()).upper()
    return None


def _trailing_marker(line: str) -> str | None:
    """A marker (or a near miss of one) after code on a code line.

    For example ``x = 1  ### END SOLUTION``.
    """
    for position, char in enumerate(line):
        if char == "#" and (position == 0 or line[position - 1] != "#"):
            comment = line[position:].strip()
            if _canonical(comment) or _near_phrase(_normalise(comment),
                                                   _SOLUTION_PHRASES + _HIDDEN_PHRASES):
                return comment
    return None


def _text(value, *, where: str) -> str:
    """A notebook text field (a string or nbformat's list of lines) as one string."""
    if isinstance(value, str):
        return value
    if isinstance(value, list) and all(isinstance(part, str) for part in value):
        return "".join(value)
    raise ReleaseError(f"{where}: expected a string or a list of strings, "
                       f"got {type(value).__name__}")


def _lines(text: str) -> list[str]:
    """nbformat's on-disk form of a multi-line string."""
    return text.splitlines(True)


def _first_line(source: str) -> str:
    for line in _split(source):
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


def _split(source: str) -> list[str]:
    """A cell source's lines, whatever the line endings."""
    return re.split(r"\r\n|\r|\n", source)


def _marker_list(kinds: dict) -> str:
    markers = ", ".join(repr(m) for begin, (end, _) in kinds.items() for m in (begin, end))
    return markers + (f" or {HIDDEN_CELL!r} as a cell's first line"
                      if HIDDEN_BEGIN in kinds else "")


def _replace_blocks(source: str, *, kinds: dict, kind: str, where: str) -> str:
    """Replace or drop the marked blocks of one cell's source.

    ``kinds`` maps a begin marker to ``(end marker, replacement)`` where
    ``replacement(indent)`` gives the lines that stand for the block. ``kind``
    is the cell type (what counts as a near-miss depends on it, see
    :func:`_marker_like`). A marker is recognised by :func:`_canonical`;
    any other line that :func:`_marker_like` takes for an attempt at one, a
    marker this kind of cell does not support, and unbalanced or nested
    markers are errors.
    """
    ends = {end: begin for begin, (end, _) in kinds.items()}
    out: list[str] = []
    open_marker = None
    open_line = 0
    for number, line in enumerate(_split(source), start=1):
        stripped = line.strip()
        marker = _canonical(stripped)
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
            continue
        if marker in ends:
            if open_marker != ends[marker]:
                opened = (
                    "no block is open"
                    if open_marker is None
                    else f"the open block was opened by {open_marker!r} on line {open_line}"
                )
                raise ReleaseError(f"{where}: {marker!r} on line {number} has no matching "
                                   f"{ends[marker]!r} ({opened})")
            open_marker = None
            continue
        if marker == HIDDEN_CELL and kind == "code":
            # checked by _release_code_source: it is only allowed as the first line, which
            # hides the cell
            pass
        elif marker is not None:
            raise ReleaseError(
                f"{where}: line {number}: {marker!r} is not a marker in a {kind} cell"
                + (f"; markers there are {_marker_list(kinds)}" if kinds else "")
                + ("; to hide a whole cell, tag it 'hidden-tests'" if "HIDDEN" in marker else "")
            )
        elif (meant := _marker_like(stripped, kind=kind)) is not None:
            raise ReleaseError(
                f"{where}: line {number} looks like a marker but is not one: {stripped!r} "
                f"(meant {meant!r}?); "
                + (f"markers are exactly {_marker_list(kinds)}" if kinds
                   else f"a {kind} cell has no markers")
                + "; reword the line if it is not meant as a marker"
            )
        elif kind == "code" and (trailing := _trailing_marker(stripped)) is not None:
            raise ReleaseError(
                f"{where}: line {number} has a marker after code: {trailing!r}; a marker must "
                f"be on a line of its own"
            )
        if open_marker is None:
            out.append(line)
    if open_marker is not None:
        raise ReleaseError(
            f"{where}: {open_marker!r} on line {open_line} is never closed by "
            f"{kinds[open_marker][0]!r}"
        )
    return "\n".join(out)


_CODE_BLOCKS = {
    SOLUTION_BEGIN: (SOLUTION_END,
                     lambda indent: [indent + STUB] if indent else [TOP_LEVEL_PROMPT, STUB]),
    HIDDEN_BEGIN: (HIDDEN_END, lambda indent: []),
}
_MARKDOWN_BLOCKS = {SOLUTION_BEGIN: (SOLUTION_END, lambda indent: [indent + MARKDOWN_ANSWER])}


def _is_hidden_cell(source: str) -> bool:
    return _canonical(_first_line(source)) == HIDDEN_CELL


def _release_code_source(source: str, *, where: str) -> str:
    hidden_cell = _is_hidden_cell(source)
    for number, line in enumerate(_split(source), start=1):
        if _canonical(line.strip()) == HIDDEN_CELL and not hidden_cell:
            raise ReleaseError(
                f"{where}: {HIDDEN_CELL!r} on line {number} only marks a hidden cell as the "
                f"cell's first line; to hide part of a cell use {HIDDEN_BEGIN!r} ... {HIDDEN_END!r}"
            )
    return _replace_blocks(source, kinds=_CODE_BLOCKS, kind="code", where=where)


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
    language = ((metadata.get("language_info") or {}).get("name") or kernelspec.get("language")
                or "python")
    return {"kernelspec": copy.deepcopy(kernelspec), "language_info": {"name": language}}


def _release_cell(cell, *, index: int, name: str, used_ids: set[str]) -> dict | None:
    """The student version of one source cell (None if it is hidden).

    Adds the cell's id to ``used_ids``.
    """
    if not isinstance(cell, dict) or cell.get("cell_type") not in ("code", "markdown", "raw"):
        raise ReleaseError(f"{name}, cell {index + 1}: not a code, markdown or raw cell")
    kind = cell["cell_type"]
    cell_id = cell.get("id")
    where = f"{name}, cell {index + 1} ({kind}" + (f", id {cell_id!r})" if cell_id else ")")
    source = _text(cell.get("source", ""), where=where)
    metadata = cell.get("metadata") or {}
    tags = metadata.get("tags") or []
    if HIDDEN_TAG in tags or (kind == "code" and _is_hidden_cell(source)):
        return None

    if not (isinstance(cell_id, str) and _CELL_ID.match(cell_id)) or cell_id in used_ids:
        cell_id = f"cell-{index}"
        suffix = 0
        while cell_id in used_ids:
            suffix += 1
            cell_id = f"cell-{index}-{suffix}"

    new = {"cell_type": kind, "id": cell_id, "metadata": _cell_metadata(metadata)}
    if kind == "code":
        source = _release_code_source(source, where=where)
        checked = _is_nbval_checked(source, tags)
        new["outputs"] = _clean_outputs(cell.get("outputs") or [], where=where) if checked else []
        # nbval treats a cell with outputs but no execution count as never run
        count = cell.get("execution_count")
        new["execution_count"] = count if new["outputs"] and isinstance(count, int) else None
    elif kind == "markdown":
        source = _replace_blocks(source, kinds=_MARKDOWN_BLOCKS, kind="markdown", where=where)
        attachments = cell.get("attachments") or {}
        referenced = set(_ATTACHMENT_REF.findall(source))
        kept = {key: copy.deepcopy(value) for key, value in attachments.items()
                if key in referenced}
        if kept:
            for bundle in kept.values():
                for mime, value in list(bundle.items()):
                    if mime.startswith("text/") or mime in ("application/javascript",
                                                            "image/svg+xml"):
                        bundle[mime] = _lines(_text(value, where=where))
            new["attachments"] = kept
    else:
        # a raw cell is copied as it is: a marker in it would not be acted on, so it is an error
        _replace_blocks(source, kinds={}, kind="raw", where=where)
    new["source"] = _lines(source)
    used_ids.add(cell_id)
    return new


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
        misspelt markers (anything :func:`_marker_like` takes for an attempt
        at one); the message names ``name``, the 1-based cell number and the
        line, one line per bad cell (every cell is checked).
    """
    if not isinstance(source_nb, dict):
        raise ReleaseError(f"{name}: expected a notebook (a dict), got {type(source_nb).__name__}")
    if source_nb.get("nbformat") != 4:
        raise ReleaseError(f"{name}: expected an nbformat 4 notebook, "
                           f"got nbformat={source_nb.get('nbformat')!r}")
    cells = source_nb.get("cells")
    if not isinstance(cells, list):
        raise ReleaseError(f"{name}: the notebook has no list of 'cells'")

    released = []
    used_ids: set[str] = set()
    errors: list[str] = []  # every cell is checked, so that one run reports every bad marker
    for index, cell in enumerate(cells):
        try:
            new = _release_cell(cell, index=index, name=name, used_ids=used_ids)
        except ReleaseError as error:
            errors.append(str(error))
            continue
        if new is not None:
            released.append(new)
    if errors:
        raise ReleaseError("\n".join(errors))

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
        raise ReleaseError(f"{name}: the released notebook is not valid nbformat 4: "
                           f"{error.message}") from None


def dumps(notebook: dict) -> str:
    """The file contents of a notebook: nbformat's JSON layout and a trailing newline."""
    return json.dumps(notebook, indent=1, sort_keys=True, ensure_ascii=False,
                      separators=(",", ": ")) + "\n"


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
    parser.add_argument("sources", nargs="+", type=Path, metavar="SOURCE.ipynb",
                        help="instructor notebooks")
    parser.add_argument("--out", "-o", type=Path, required=True, metavar="DIR",
                        help="folder for the student notebooks")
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
            print(f"volvis-release: error: {source} and {targets[target]} would both write "
                  f"{target}", file=sys.stderr)
            return 2
        if source.resolve() == target.resolve():
            print(f"volvis-release: error: {source} would overwrite itself; choose another --out",
                  file=sys.stderr)
            return 2
        targets[target] = source

    # Every notebook is released (in memory) before anything is written, so that an
    # error in any of them -- a misspelt marker that would leak a solution -- leaves
    # every student notebook as it was; every error is reported, not just the first.
    released: dict[Path, str] = {}
    errors: list[str] = []
    for target, source in targets.items():
        try:
            released[target] = release_file(source)
        except ReleaseError as error:
            errors.extend(str(error).split("\n"))
    if errors:
        for message in errors:
            print(f"volvis-release: error: {message}", file=sys.stderr)
        print(f"volvis-release: nothing written ({len(errors)} error(s))", file=sys.stderr)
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
            write_atomic(target, text)
            print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
