"""volvis-release: instructor notebook -> student notebook."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook, new_output, new_raw_cell

from autograder.release import (
    MARKDOWN_ANSWER,
    STUB,
    TOP_LEVEL_PROMPT,
    ReleaseError,
    dumps,
    main,
    release_notebook,
)

REPO = Path(__file__).resolve().parents[2]
SOURCE_DIR = REPO / "lessons" / "source"
STUDENT_DIR = REPO / "lessons" / "student"
SOURCES = sorted(SOURCE_DIR.glob("*.ipynb"))


def notebook(*cells, metadata=None):
    """An on-disk (json.load) form notebook with deterministic ids."""
    nb = new_notebook()
    nb.cells = list(cells)
    for index, cell in enumerate(nb.cells):
        cell["id"] = f"src-{index}"
    nb.metadata = metadata if metadata is not None else {
        "kernelspec": {"display_name": "Python 3 (ipykernel)", "language": "python",
                       "name": "python3"},
        "language_info": {"name": "python", "version": "3.11.7", "mimetype": "text/x-python"},
    }
    return json.loads(nbformat.writes(nb))


def sources(nb):
    return ["".join(cell["source"]) for cell in nb["cells"]]


# --- solution blocks ---------------------------------------------------------


def test_function_body_solution_becomes_raise_at_marker_indent():
    src = notebook(new_code_cell(
        "def trilinear(volume, points):\n"
        '    """Return the values."""\n'
        "    ### BEGIN SOLUTION\n"
        "    import numpy as np\n"
        "    return np.zeros(len(points))\n"
        "    ### END SOLUTION\n"
    ))
    out = release_notebook(src)
    assert sources(out) == [
        "def trilinear(volume, points):\n"
        '    """Return the values."""\n'
        f"    {STUB}\n"
    ]
    assert STUB == 'raise NotImplementedError("write your solution here")'


def test_nested_indentation_and_code_after_block_kept():
    src = notebook(new_code_cell(
        "class A:\n"
        "    def f(self):\n"
        "        ### BEGIN SOLUTION\n"
        "        return 1\n"
        "        ### END SOLUTION\n"
        "\n"
        "    def g(self):\n"
        "        return 2"
    ))
    out = release_notebook(src)
    assert sources(out) == [
        "class A:\n"
        "    def f(self):\n"
        f"        {STUB}\n"
        "\n"
        "    def g(self):\n"
        "        return 2"
    ]


def test_top_level_solution_gets_prompt_and_raise():
    src = notebook(new_code_cell(
        "x = 1\n### BEGIN SOLUTION\ny = x + 1\n### END SOLUTION\nprint(y)"))
    out = release_notebook(src)
    assert sources(out) == [f"x = 1\n{TOP_LEVEL_PROMPT}\n{STUB}\nprint(y)"]
    assert TOP_LEVEL_PROMPT == "# YOUR CODE HERE"


def test_several_blocks_in_one_cell_and_tabs():
    src = notebook(new_code_cell(
        "def f():\n\t### BEGIN SOLUTION\n\treturn 1\n\t### END SOLUTION\n"
        "def g():\n  ### BEGIN SOLUTION\n  return 2\n  ### END SOLUTION"
    ))
    out = release_notebook(src)
    assert sources(out) == [f"def f():\n\t{STUB}\ndef g():\n  {STUB}"]


def test_released_function_compiles_and_raises():
    src = notebook(new_code_cell(
        "def lerp(f0, f1, t):\n    ### BEGIN SOLUTION\n    return (1 - t) * f0 + t * f1\n"
        "    ### END SOLUTION\n"
    ))
    code = sources(release_notebook(src))[0]
    namespace = {}
    exec(compile(code, "<student>", "exec"), namespace)
    with pytest.raises(NotImplementedError, match="write your solution here"):
        namespace["lerp"](0.0, 1.0, 0.5)


def test_markdown_solution_becomes_your_answer():
    src = notebook(new_markdown_cell(
        "**Question.** Why?\n\n### BEGIN SOLUTION\nBecause the *sampling* theorem.\n"
        "### END SOLUTION\n\nNext."
    ))
    out = release_notebook(src)
    assert sources(out) == [f"**Question.** Why?\n\n{MARKDOWN_ANSWER}\n\nNext."]
    assert MARKDOWN_ANSWER == "_Your answer here._"
    assert "sampling" not in dumps(out)


def test_markdown_heading_named_hidden_tests_is_kept():
    text = "### Hidden tests\nThe grader also runs cases you cannot see."
    src = notebook(new_markdown_cell(text))
    assert sources(release_notebook(src)) == [text]


# --- hidden tests ------------------------------------------------------------


def test_hidden_test_cells_removed_by_first_line_or_tag():
    tagged = new_code_cell("assert secret() == 3")
    tagged.metadata["tags"] = ["hidden-tests"]
    tagged_md = new_markdown_cell("secret notes")
    tagged_md.metadata["tags"] = ["hidden-tests", "other"]
    src = notebook(
        new_code_cell("a = 1"),
        new_code_cell("### HIDDEN TESTS\nassert secret() == 2"),
        new_code_cell("\n  ### HIDDEN TESTS\nassert secret() == 4"),
        tagged,
        tagged_md,
        new_code_cell("b = 2"),
    )
    out = release_notebook(src)
    assert sources(out) == ["a = 1", "b = 2"]
    assert "secret" not in dumps(out)
    assert [cell["id"] for cell in out["cells"]] == ["src-0", "src-5"]


def test_hidden_block_lines_removed_from_cell():
    src = notebook(new_code_cell(
        'check("lerp", lerp)\n### BEGIN HIDDEN TESTS\nassert lerp(0, 2, 0.5) == 1\n'
        '### END HIDDEN TESTS\nprint("done")'
    ))
    assert sources(release_notebook(src)) == ['check("lerp", lerp)\nprint("done")']


def test_hidden_tests_line_not_first_is_an_error():
    src = notebook(new_code_cell("x = 1\n### HIDDEN TESTS\nassert x"))
    with pytest.raises(ReleaseError, match=r"lesson\.ipynb, cell 1 \(code.*line 2"):
        release_notebook(src, name="lesson.ipynb")


# --- outputs and metadata ----------------------------------------------------


def test_outputs_and_execution_counts_stripped():
    cell = new_code_cell("print(1)", execution_count=7, outputs=[new_output("stream", text="1\n")])
    cell.metadata.update({"execution": {"iopub.execute_input": "2024-01-01"}, "scrolled": True,
                          "collapsed": False})
    out = release_notebook(notebook(cell))
    (released,) = out["cells"]
    assert released["outputs"] == []
    assert released["execution_count"] is None
    assert released["metadata"] == {}


def test_nbval_checked_outputs_kept_with_their_counts():
    """nbval fails a cell that has outputs but no execution count ("unrun reference cell")."""
    cell = new_code_cell(
        "# NBVAL_CHECK_OUTPUT\nprint(vr.x)\nvr.y",
        execution_count=3,
        outputs=[
            new_output("stream", text="0.25\n"),
            new_output("execute_result", data={"text/plain": "array([1, 2])"}, execution_count=3),
        ],
    )
    tagged = new_code_cell("1 + 1", execution_count=4,
                           outputs=[new_output("execute_result", data={"text/plain": "2"},
                                               execution_count=4)])
    tagged.metadata["tags"] = ["nbval-check-output"]
    out = release_notebook(notebook(cell, tagged))
    first, second = out["cells"]
    assert first["execution_count"] == 3 and second["execution_count"] == 4
    assert first["outputs"][0] == {"name": "stdout", "output_type": "stream", "text": ["0.25\n"]}
    assert first["outputs"][1]["execution_count"] == 3
    assert first["outputs"][1]["data"] == {"text/plain": ["array([1, 2])"]}
    assert second["outputs"][0]["data"] == {"text/plain": ["2"]}
    assert second["metadata"] == {"tags": ["nbval-check-output"]}


def test_notebook_metadata_normalised():
    src = notebook(new_code_cell("a = 1"), metadata={
        "kernelspec": {"display_name": "Python 3 (ipykernel)", "language": "python",
                       "name": "python3"},
        "language_info": {"name": "python", "version": "3.11.7",
                          "codemirror_mode": {"name": "ipython"}},
        "widgets": {"application/vnd.jupyter.widget-state+json": {"state": {}}},
        "toc": {"x": 1},
    })
    assert release_notebook(src)["metadata"] == {
        "kernelspec": {"display_name": "Python 3 (ipykernel)", "language": "python",
                       "name": "python3"},
        "language_info": {"name": "python"},
    }
    released = release_notebook(notebook(new_code_cell("a = 1"), metadata={}))
    assert released["metadata"]["kernelspec"]["name"] == "python3"


def test_cell_metadata_whitelist_and_hidden_tag_dropped():
    cell = new_code_cell("a = 1")
    cell.metadata.update({"tags": ["keep"], "editable": False, "slideshow": {"slide_type": "slide"},
                          "ExecuteTime": {"end_time": "now"}, "nbgrader": {"solution": True}})
    out = release_notebook(notebook(cell))
    assert out["cells"][0]["metadata"] == {"tags": ["keep"], "editable": False,
                                           "slideshow": {"slide_type": "slide"}}


def test_raw_cells_kept_and_markdown_attachments_filtered():
    md = new_markdown_cell("![a](attachment:a.png)\n### BEGIN SOLUTION\n![b](attachment:b.png)\n"
                           "### END SOLUTION")
    md["attachments"] = {"a.png": {"image/png": "AAAA"}, "b.png": {"image/png": "BBBB"}}
    out = release_notebook(notebook(md, new_raw_cell("raw text")))
    assert out["cells"][0]["attachments"] == {"a.png": {"image/png": "AAAA"}}
    assert out["cells"][1] == {"cell_type": "raw", "id": "src-1", "metadata": {},
                               "source": ["raw text"]}


# --- ids, determinism, idempotence, format -----------------------------------


def test_cell_ids_from_source_or_position():
    src = notebook(new_code_cell("a"), new_code_cell("b"), new_code_cell("c"), new_code_cell("d"))
    del src["cells"][1]["id"]
    src["cells"][2]["id"] = "src-0"  # duplicate
    src["cells"][3]["id"] = "bad id!"
    src["nbformat_minor"] = 4
    out = release_notebook(src)
    assert [cell["id"] for cell in out["cells"]] == ["src-0", "cell-1", "cell-2", "cell-3"]
    assert out["nbformat_minor"] == 5


def rich_notebook():
    hidden = new_code_cell("assert True")
    hidden.metadata["tags"] = ["hidden-tests"]
    return notebook(
        new_markdown_cell("# Lesson é ✓\n### BEGIN SOLUTION\nmagic words\n### END SOLUTION"),
        new_code_cell("import numpy as np", execution_count=1),
        new_code_cell("def f(x):\n    ### BEGIN SOLUTION\n    return np.sqrt(x) * 17\n"
                      "    ### END SOLUTION\n"),
        new_code_cell('check("f", f)\n### BEGIN HIDDEN TESTS\nassert f(4) == 34\n'
                      '### END HIDDEN TESTS',
                      outputs=[new_output("stream", text="ok\n")]),
        hidden,
        new_code_cell("# NBVAL_CHECK_OUTPUT\nprint(np.pi)",
                      outputs=[new_output("stream", text="3.14\n")]),
    )


def test_deterministic_and_input_not_modified():
    src = rich_notebook()
    before = copy.deepcopy(src)
    first = dumps(release_notebook(src))
    second = dumps(release_notebook(copy.deepcopy(src)))
    assert first == second
    assert src == before


def test_idempotent():
    once = release_notebook(rich_notebook())
    assert release_notebook(once) == once
    assert dumps(release_notebook(once)) == dumps(once)


def test_accepts_in_memory_notebooknode():
    src = rich_notebook()
    node = nbformat.reads(json.dumps(src), as_version=4)  # sources as strings
    assert release_notebook(node) == release_notebook(src)


def test_dumps_matches_nbformat_writer_and_validates():
    out = release_notebook(rich_notebook())
    text = dumps(out)
    assert text.endswith("}\n") and not text.endswith("\n\n")
    assert text == nbformat.writes(nbformat.from_dict(out)) + "\n"
    assert "é ✓" in text  # ensure_ascii=False
    assert re.search(r'^ "cells": \[$', text, re.MULTILINE)  # indent=1
    nbformat.validate(nbformat.reads(text, as_version=4))


# --- errors ------------------------------------------------------------------


@pytest.mark.parametrize(
    "source, message",
    [
        ("def f():\n    ### BEGIN SOLUTION\n    return 1\n",
         r"'### BEGIN SOLUTION' on line 2 is never closed"),
        ("def f():\n    return 1\n    ### END SOLUTION\n",
         r"'### END SOLUTION' on line 3 has no matching"),
        ("### BEGIN SOLUTION\n### BEGIN SOLUTION\n### END SOLUTION",
         r"'### BEGIN SOLUTION' on line 2 opens a block inside the block opened by "
         r"'### BEGIN SOLUTION' on line 1"),
        ("### BEGIN SOLUTION\nx = 1\n### END HIDDEN TESTS",
         r"'### END HIDDEN TESTS' on line 3 has no matching"),
        ("### BEGIN HIDDEN TESTS\nx = 1\n", r"'### BEGIN HIDDEN TESTS' on line 1 is never closed"),
        ("def f():\n    ### BEGIN SOLUTIONS\n    return 1\n", r"line 2 looks like a marker"),
        ("def f():\n    ## begin solution\n    return 1\n", r"line 2 looks like a marker"),
        ("x = 1\n### END HIDDEN TEST\n", r"line 2 looks like a marker"),
    ],
)
def test_bad_code_markers_name_file_and_cell(source, message):
    src = notebook(new_markdown_cell("intro"), new_code_cell(source))
    with pytest.raises(ReleaseError,
                       match=r"^lessons/source/09_x\.ipynb, cell 2 \(code, id 'src-1'\): "
                       + message):
        release_notebook(src, name="lessons/source/09_x.ipynb")


@pytest.mark.parametrize(
    "source, message",
    [
        ("### BEGIN SOLUTION\nanswer", "is never closed"),
        ("answer\n### END SOLUTION", "has no matching"),
        ("### begin solution\nanswer", "looks like a marker"),
    ],
)
def test_bad_markdown_markers(source, message):
    with pytest.raises(ReleaseError, match=r"nb\.ipynb, cell 1 \(markdown.*" + message):
        release_notebook(notebook(new_markdown_cell(source)), name="nb.ipynb")


@pytest.mark.parametrize(
    "bad, message",
    [
        ([], "expected a notebook"),
        ({"nbformat": 3, "cells": []}, "expected an nbformat 4 notebook"),
        ({"nbformat": 4}, "no list of 'cells'"),
        ({"nbformat": 4, "cells": [{"cell_type": "weird", "source": ""}]},
         r"cell 1: not a code, markdown or raw"),
        ({"nbformat": 4, "cells": [{"cell_type": "code", "source": 3}]},
         "expected a string or a list of strings"),
    ],
)
def test_bad_notebooks(bad, message):
    with pytest.raises(ReleaseError, match=message):
        release_notebook(bad, name="nb.ipynb")


# --- near-miss markers: a misspelt pair must never ship its solution ---------


SECRET = "return np.hypot(x, 41) + 2"


def marked(begin, end):
    return f"import numpy as np\ndef f(x):\n    {begin}\n    {SECRET}\n    {end}\n"


@pytest.mark.parametrize(
    "begin, end, line",
    [
        ("### BEGIN SOLUTON", "### END SOLUTON", 3),
        ("### BEGIN_SOLUTION", "### END_SOLUTION", 3),
        ("BEGIN_SOLUTION", "END_SOLUTION", 3),  # the words without the '#'
        ("BEGIN SOLUTION", "END SOLUTION", 3),
        ("# begin solution", "# end solution", 3),
        ("### Begin Solution", "### End Solution", 3),
        ("### bEgIn SoLuTiOn", "### EnD sOlUtIoN", 3),
        ("##BEGIN  SOLUTION", "##END  SOLUTION", 3),
        ("###\tBEGIN SOLUTION", "###\tEND SOLUTION", 3),
        ("### BEGIN\u00a0SOLUTION", "### END\u00a0SOLUTION", 3),
        ("### BEGIN-SOLUTION", "### END-SOLUTION", 3),
        ("### BEGINSOLUTION", "### ENDSOLUTION", 3),
        ("### BEGIN SOLUTION:", "### END SOLUTION.", 3),
        ("### BEGIN SOLUTION ###", "### END SOLUTION ###", 3),
        ("### BEGN SOLUTION", "### END SOLUTION", 3),
        ("### BEGIN SOLUTION", "### END SOLUTIN", 5),
        ("### BEGIN SOLUTIONS", "### END SOLUTIONS", 3),
        ("### BIGEN SOLUTOIN", "### END SOLUTION", 3),
        ("### SOLUTION BEGIN", "### SOLUTION END", 3),
        ("### SOLUTION", "### END SOLUTION", 3),
        ("# YOUR SOLUTION", "# END YOUR SOLUTION", 3),
        ("# your solution here", "# end of your solution", 3),
        ("## Solution", "## End solution", 3),
        ("### START SOLUTION", "### STOP SOLUTION", 3),
        ("### BEGIN SOLN", "### END SOLN", 3),
        ("### BEGIN HIDEN TESTS", "### END HIDEN TESTS", 3),
        ("### begin hidden tests", "### end hidden tests", 3),
        ("x = 0  ### BEGIN SOLUTION", "### END SOLUTION", 3),
    ],
)
def test_near_miss_markers_rejected(begin, end, line):
    src = notebook(new_markdown_cell("intro"), new_code_cell(marked(begin, end)))
    where = r"^lessons/source/09_x\.ipynb, cell 2 \(code, id 'src-1'\): "
    message = rf"line {line} (looks like a marker|has a marker after code)"
    with pytest.raises(ReleaseError, match=where + message) as info:
        release_notebook(src, name="lessons/source/09_x.ipynb")
    assert SECRET not in str(info.value)


@pytest.mark.parametrize(
    "begin, end",
    [
        ("### BEGIN SOLUTION", "### END SOLUTION"),
        ("# BEGIN SOLUTION", "# END SOLUTION"),
        ("#### BEGIN SOLUTION", "## END SOLUTION"),
        ("### BEGIN SOLUTION   ", "### END SOLUTION\t"),
    ],
)
def test_canonical_markers_accepted(begin, end):
    out = release_notebook(notebook(new_code_cell(marked(begin, end))))
    assert sources(out) == [f"import numpy as np\ndef f(x):\n    {STUB}\n"]


@pytest.mark.parametrize(
    "line",
    [
        "solution = np.linalg.solve(A, b)",
        "x = solve(A, b)  # the least-squares solution",
        "print('solution:', solution)",
        "# the closed-form solution",
        "# the solution begins here",
        "# solutions of the quadratic",
        "# end of the loop; the solution is in x",
        "# resolution of the grid",
        "# evolution of the front",
        "# begin with the corner cells",
        "# end",
        "# YOUR CODE HERE",
        "# NBVAL_CHECK_OUTPUT",
        "# BEGIN",
        "## hidden layers",
        "# solution.",
        "# Solution",
        "# the last line of a wrapped comment about the",
        "end = solution",
        "best_solution",
        "solution",
    ],
)
def test_ordinary_code_lines_not_taken_for_markers(line):
    code = f"A, b = 1.0, 2.0\nsolve = lambda A, b: b / A\nsolution = x = 0\n{line}\nx = 1"
    assert sources(release_notebook(notebook(new_code_cell(code)))) == [code]


@pytest.mark.parametrize(
    "text",
    [
        "# the solution begins here",
        "## Your solution",
        "## Solution",
        "### Hidden tests",
        "| problem | solution | for volumes |",
        "The solution begins with BEGIN SOLUTION in prose.",
        "# Lesson 03 -- resolution and the asymptotic decider",
        "We end with the solution of the linear system.",
    ],
)
def test_ordinary_markdown_not_taken_for_markers(text):
    assert sources(release_notebook(notebook(new_markdown_cell(text)))) == [text]


@pytest.mark.parametrize(
    "begin, end",
    [
        ("### BEGIN SOLUTON", "### END SOLUTON"),
        ("### begin_solution", "### end_solution"),
        ("### SOLUTION", "### END SOLUTION"),
        ("## Solution begins", "## Solution ends"),
        ("### BEGIN SOLUTION", "### END SOLUTIN"),
    ],
)
def test_near_miss_markdown_markers_rejected(begin, end):
    src = notebook(new_markdown_cell(f"Why?\n\n{begin}\nBecause of the sampling theorem.\n{end}\n"))
    with pytest.raises(ReleaseError,
                       match=r"^nb\.ipynb, cell 1 \(markdown, id 'src-0'\): "
                             r"line \d looks like a marker"):
        release_notebook(src, name="nb.ipynb")


@pytest.mark.parametrize(
    "kind, text, message",
    [
        ("raw", "### BEGIN SOLUTION\nsecret\n### END SOLUTION",
         r"line 1: '### BEGIN SOLUTION' is not a marker in a raw cell"),
        ("raw", "### BEGIN SOLUTON\nsecret\n### END SOLUTON", r"line 1 looks like a marker"),
        ("markdown", "### BEGIN HIDDEN TESTS\nsecret\n### END HIDDEN TESTS",
         r"line 1: '### BEGIN HIDDEN TESTS' is not a marker in a markdown cell"),
    ],
)
def test_markers_where_release_does_not_act_on_them_rejected(kind, text, message):
    cell = new_raw_cell(text) if kind == "raw" else new_markdown_cell(text)
    with pytest.raises(ReleaseError,
                       match=rf"^nb\.ipynb, cell 1 \({kind}, id 'src-0'\): {message}"):
        release_notebook(notebook(cell), name="nb.ipynb")


@pytest.mark.parametrize(
    "source, message",
    [
        ("x = 1\n### END SOLUTION\n",
         r"'### END SOLUTION' on line 2 has no matching '### BEGIN SOLUTION' \(no block is open\)"),
        ("# BEGIN SOLUTION\nx = 1\n", r"'### BEGIN SOLUTION' on line 1 is never closed"),
        ("def f():\n    ### BEGIN SOLUTION\n    ### BEGIN SOLUTION\n    ### END SOLUTION\n"
         "    ### END SOLUTION",
         r"'### BEGIN SOLUTION' on line 3 opens a block inside"),
        ("### BEGIN SOLUTION\n### BEGIN HIDDEN TESTS\n### END HIDDEN TESTS\n### END SOLUTION",
         r"'### BEGIN HIDDEN TESTS' on line 2 opens a block inside"),
        ("### BEGIN SOLUTION\nx = 1\n### END SOLUTION\n### END SOLUTION",
         r"'### END SOLUTION' on line 4 has no matching"),
    ],
)
def test_unbalanced_markers_rejected(source, message):
    with pytest.raises(ReleaseError, match=r"^nb\.ipynb, cell 1 \(code, id 'src-0'\): " + message):
        release_notebook(notebook(new_code_cell(source)), name="nb.ipynb")


def test_every_bad_cell_reported():
    src = notebook(new_code_cell(marked("### BEGIN SOLUTON", "### END SOLUTON")),
                   new_code_cell("x = 1"), new_code_cell("### BEGIN SOLUTION\n"))
    with pytest.raises(ReleaseError) as info:
        release_notebook(src, name="nb.ipynb")
    lines = str(info.value).split("\n")
    assert len(lines) == 2
    assert lines[0].startswith("nb.ipynb, cell 1 (code")
    assert "line 3 looks like a marker" in lines[0]
    assert lines[0].endswith("reword the line if it is not meant as a marker")
    assert "'### BEGIN SOLUTION'" in lines[0]
    assert lines[1].startswith("nb.ipynb, cell 3 (code") and "never closed" in lines[1]


def test_crlf_and_cr_line_endings():
    for newline in ("\r\n", "\r"):
        src = notebook(new_code_cell(
            marked("### BEGIN SOLUTION", "### END SOLUTION").replace("\n", newline)))
        assert sources(release_notebook(src)) == [f"import numpy as np\ndef f(x):\n    {STUB}\n"]
        bad = notebook(new_code_cell(
            marked("### BEGIN SOLUTON", "### END SOLUTON").replace("\n", newline)))
        with pytest.raises(ReleaseError, match="line 3 looks like a marker"):
            release_notebook(bad)


# the markers' letters in both cases, a few others, digits and the separators people type
_EDIT_ALPHABET = "BEGINSOLUTDHbeginsolutdhAXYaxy07 #_-:.*\t"


def _single_edits(text):
    """Every string one deletion, substitution or insertion (from _EDIT_ALPHABET) away from
    ``text``."""
    for i in range(len(text) + 1):
        if i < len(text):
            yield text[:i] + text[i + 1:]
        for char in _EDIT_ALPHABET:
            if i < len(text):
                yield text[:i] + char + text[i + 1:]
            yield text[:i] + char + text[i:]


def _release_cell_text(kind, text):
    """The released text of one cell's source, or None if release refuses it."""
    from autograder.release import _CODE_BLOCKS, _MARKDOWN_BLOCKS, _replace_blocks

    try:
        if kind == "code":
            return _replace_blocks(text, kinds=_CODE_BLOCKS, kind="code", where="nb")
        return _replace_blocks(text, kinds=_MARKDOWN_BLOCKS, kind="markdown", where="nb")
    except ReleaseError:
        return None


@pytest.mark.parametrize("kind", ["code", "markdown"])
def test_no_marker_within_two_edits_leaks(kind):
    """Every marker one edit away, and a sample two edits away, is a marker or an error: never
    a leak."""
    import random

    # misspelt alike
    pairs = [(f"### BEGIN {word}", f"### END {word}") for word in _single_edits("SOLUTION")]
    pairs += [(begin, "### END SOLUTION") for begin in _single_edits("### BEGIN SOLUTION")]
    pairs += [("### BEGIN SOLUTION", end) for end in _single_edits("### END SOLUTION")]
    rng = random.Random(20261220)

    def edit(text):
        i, char = rng.randrange(len(text) + 1), rng.choice(_EDIT_ALPHABET)
        return rng.choice([text[:i] + text[i + 1:], text[:i] + char + text[i + 1:],
                           text[:i] + char + text[i:]])

    pairs += [(edit(edit("### BEGIN SOLUTION")), edit(edit("### END SOLUTION")))
              for _ in range(1000)]
    leaks = []
    for begin, end in pairs:
        released = _release_cell_text(kind, marked(begin, end))
        if released is not None and SECRET in released:
            leaks.append((begin, end))
    assert not leaks, f"{len(leaks)} near-miss marker pairs shipped the solution, e.g. {leaks[:5]}"


@pytest.mark.parametrize(
    "a, b, distance",
    [("", "", 0), ("", "abc", 3), ("abc", "", 3), ("kitten", "sitting", 3), ("flaw", "lawn", 2),
     ("begin solution", "begin soluton", 1), ("begin solution", "bgin solutin", 2),
     ("solution", "resolution", 2)],
)
def test_levenshtein(a, b, distance):
    from autograder.release import _levenshtein

    assert _levenshtein(a, b) == distance == _levenshtein(b, a)
    assert _levenshtein(a, b, 1) == min(distance, 2)


# --- command line ------------------------------------------------------------


def write(path: Path, nb: dict) -> Path:
    path.write_text(json.dumps(nb), encoding="utf-8")
    return path


def test_main_writes_check_passes_then_detects_drift(tmp_path, capsys):
    src_dir = tmp_path / "source"
    src_dir.mkdir()
    a = write(src_dir / "00_a.ipynb", rich_notebook())
    b = write(src_dir / "01_b.ipynb", notebook(new_code_cell("x = 1")))
    out = tmp_path / "student"

    assert main([str(a), str(b), "--out", str(out), "--check"]) == 1
    err = capsys.readouterr().err
    assert "00_a.ipynb (missing" in err and "01_b.ipynb (missing" in err
    assert "run: volvis-release" in err
    assert not out.exists()

    assert main([str(a), str(b), "--out", str(out)]) == 0
    assert ((out / "00_a.ipynb").read_text(encoding="utf-8")
            == dumps(release_notebook(rich_notebook())))
    assert main([str(a), str(b), "--out", str(out), "--check"]) == 0
    assert "in sync" in capsys.readouterr().out

    write(b, notebook(new_code_cell("x = 2")))
    assert main([str(a), str(b), "--out", str(out), "--check"]) == 1
    err = capsys.readouterr().err
    assert "01_b.ipynb (out of sync" in err and "00_a.ipynb" not in err.split("run:")[0]

    mtime = (out / "00_a.ipynb").stat().st_mtime_ns
    assert main([str(a), str(b), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "unchanged" in printed and "wrote" in printed
    assert (out / "00_a.ipynb").stat().st_mtime_ns == mtime
    assert main([str(a), str(b), "--out", str(out), "--check"]) == 0


def test_main_error_writes_nothing(tmp_path, capsys):
    good = write(tmp_path / "00_good.ipynb", notebook(new_code_cell("x = 1")))
    bad = write(tmp_path / "01_bad.ipynb",
                notebook(new_code_cell("x = 1"), new_code_cell("### BEGIN SOLUTION\n")))
    out = tmp_path / "student"
    assert main([str(good), str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "01_bad.ipynb, cell 2 (code" in err and "never closed" in err
    assert not out.exists()


def test_main_near_miss_writes_nothing_and_reports_every_notebook(tmp_path, capsys):
    good = write(tmp_path / "00_good.ipynb",
                 notebook(new_code_cell(marked("### BEGIN SOLUTION", "### END SOLUTION"))))
    bad = write(tmp_path / "01_bad.ipynb",
                notebook(new_code_cell(marked("### BEGIN SOLUTON", "### END SOLUTON"))))
    worse = write(tmp_path / "02_worse.ipynb",
                  notebook(new_code_cell("x = 1"),
                           new_code_cell(marked("# BEGIN_SOLUTION", "# END_SOLUTION"))))
    out = tmp_path / "student"
    out.mkdir()
    (out / "00_good.ipynb").write_text("old", encoding="utf-8")
    for args in ([], ["--check"]):
        assert main([str(good), str(bad), str(worse), "--out", str(out), *args]) == 2
        err = capsys.readouterr().err
        assert "01_bad.ipynb, cell 1 (code, id 'src-0'): line 3 looks like a marker" in err
        assert "02_worse.ipynb, cell 2 (code, id 'src-1'): line 3 looks like a marker" in err
        assert "'### BEGIN SOLUTON'" in err and "'# BEGIN_SOLUTION'" in err
        assert "nothing written (2 error(s))" in err
        assert SECRET not in err
    assert sorted(p.name for p in out.iterdir()) == ["00_good.ipynb"]
    assert (out / "00_good.ipynb").read_text(encoding="utf-8") == "old"


@pytest.mark.parametrize("content", [None, "{not json", '{"nbformat": 4, "cells": "x"}'])
def test_main_unreadable_source(tmp_path, capsys, content):
    path = tmp_path / "nb.ipynb"
    if content is not None:
        path.write_text(content, encoding="utf-8")
    assert main([str(path), "--out", str(tmp_path / "out")]) == 2
    assert "nb.ipynb" in capsys.readouterr().err


def test_main_refuses_collisions_and_overwriting_source(tmp_path, capsys):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    one = write(tmp_path / "a" / "00.ipynb", notebook(new_code_cell("x = 1")))
    two = write(tmp_path / "b" / "00.ipynb", notebook(new_code_cell("x = 2")))
    assert main([str(one), str(two), "--out", str(tmp_path / "out")]) == 2
    assert "would both write" in capsys.readouterr().err
    assert main([str(one), "--out", str(tmp_path / "a")]) == 2
    assert "overwrite itself" in capsys.readouterr().err


def test_main_new_files_are_not_private(tmp_path):
    source = write(tmp_path / "00.ipynb", notebook(new_code_cell("x = 1")))
    out = tmp_path / "student"
    assert main([str(source), "--out", str(out)]) == 0
    assert ((out / "00.ipynb").stat().st_mode & 0o777
            == (tmp_path / "00.ipynb").stat().st_mode & 0o777)
    assert not list(out.glob(".*"))


def test_main_requires_out(tmp_path):
    with pytest.raises(SystemExit) as info:
        main([str(tmp_path / "x.ipynb")])
    assert info.value.code == 2


# --- the committed lessons ---------------------------------------------------


def test_every_student_notebook_has_a_source():
    orphans = sorted(p.name for p in STUDENT_DIR.glob("*.ipynb")
                     if not (SOURCE_DIR / p.name).exists())
    assert not orphans, (f"lessons/student/ has notebooks without a source in lessons/source/: "
                         f"{orphans}")


@pytest.mark.parametrize("source", SOURCES, ids=[p.name for p in SOURCES])
def test_student_notebook_in_sync(source):
    student = STUDENT_DIR / source.name
    hint = "run: volvis-release lessons/source/*.ipynb --out lessons/student/  (or `make release`)"
    assert student.exists(), f"{student.relative_to(REPO)} is missing; {hint}"
    expected = dumps(release_notebook(json.loads(source.read_text(encoding="utf-8")),
                                      name=str(source)))
    assert student.read_bytes() == expected.encode("utf-8"), (
        f"{student.relative_to(REPO)} is out of sync with {source.relative_to(REPO)}; {hint}"
    )


# The leak check reads the source notebooks with its own, deliberately loose idea
# of a marker (any line starting with begin/end followed by solution/hidden
# tests, whatever the case, spacing, underscores or ending), so that a misspelt
# pair that release failed to recognise would still count as a solution region.
_LOOSE_MARKER = re.compile(r"^#*\s*(begin|end)[\s_-]*(solu\w*|hidden[\s_-]*tests?)\b",
                           re.IGNORECASE)
# Lines too short or too common to be evidence of a leak: the scaffold students
# get shares them with the solutions (`return out`, `else:`, `continue`,
# `t = p - i`, an import, a closing bracket), so matching them would only raise
# false alarms; every solution in the lessons has longer, distinctive lines, and
# a leaked solution brings those along.
_MIN_LENGTH = 12
_COMMON = re.compile(
    r"^(pass|continue|break|else:|try:|finally:|return( \w+)?|import [\w.]+( as \w+)?"
    r"|from [\w.]+ import [\w, ]+"
    r"|[)\]}]+[,:;)\]}]*|\w+ = \[\]|\w+ = \{\}|\w+ = 0(\.0)?)$"
)


def _is_evidence(line: str) -> bool:
    return len(line) >= _MIN_LENGTH and not _COMMON.match(line)


def solution_lines(nb: dict) -> tuple[set[str], set[str]]:
    """Stripped lines of a source notebook: (inside solution/hidden blocks or hidden cells,
    elsewhere).

    Only lines that are evidence of a leak (:func:`_is_evidence`) are in the first set.
    """
    inside_lines, outside_lines = set(), set()
    for cell in nb["cells"]:
        text = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
        lines = re.split(r"\r\n|\r|\n", text)
        first = next((line.strip() for line in lines if line.strip()), "")
        hidden = "hidden-tests" in cell.get("metadata", {}).get("tags", []) or (
            cell["cell_type"] == "code"
            and re.fullmatch(r"#+\s*hidden[\s_-]*tests?", first, re.IGNORECASE) is not None
        )
        inside = hidden
        for line in lines:
            stripped = line.strip()
            match = _LOOSE_MARKER.match(stripped)
            if match:
                inside = hidden or match.group(1).lower() == "begin"
            elif inside:
                if _is_evidence(stripped):
                    inside_lines.add(stripped)
            elif stripped:
                outside_lines.add(stripped)
    return inside_lines, outside_lines


def notebook_lines(nb: dict) -> set[str]:
    """Every stripped line of every cell's source and recorded text output."""
    texts = []
    for cell in nb["cells"]:
        texts.append("".join(cell["source"]))
        for output in cell.get("outputs", []):
            texts.append("".join(output.get("text", [])))
            texts.extend("".join(value) for key, value in output.get("data", {}).items()
                         if key.startswith("text/"))
    return {line.strip() for text in texts for line in re.split(r"\r\n|\r|\n", text)}


def leaked_lines(source_nb: dict, student_nb: dict) -> list[str]:
    """The solution lines of ``source_nb`` that ``student_nb`` shows.

    A line the source notebook also shows outside every solution region is not
    counted: students are given it anyway, and release cannot (and must not)
    remove it.
    """
    secret, public = solution_lines(source_nb)
    return sorted((secret - public) & notebook_lines(student_nb))


@pytest.fixture(scope="module")
def fresh_release(tmp_path_factory):
    """lessons/source/ released by ``volvis-release`` into a temporary folder."""
    out = tmp_path_factory.mktemp("student")
    assert main([*map(str, SOURCES), "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("source", SOURCES, ids=[p.name for p in SOURCES])
def test_student_notebook_has_no_solution_text(source, fresh_release):
    """No line of a solution region of a source notebook is in its committed or freshly
    released student notebook.

    Lines too short or common to be evidence, and lines the source also shows outside
    its solutions, are not counted (see _is_evidence and leaked_lines).
    """
    src = json.loads(source.read_text(encoding="utf-8"))
    secret, _ = solution_lines(src)
    assert secret, f"{source.name} has no solution blocks"
    fresh = json.loads((fresh_release / source.name).read_text(encoding="utf-8"))
    leaked = leaked_lines(src, fresh)
    assert not leaked, f"volvis-release of {source.name} shows solution lines: {leaked}"
    student = STUDENT_DIR / source.name
    if not student.exists():
        pytest.skip("student notebook missing (reported by test_student_notebook_in_sync)")
    leaked = leaked_lines(src, json.loads(student.read_text(encoding="utf-8")))
    assert not leaked, f"lessons/student/{student.name} contains solution lines: {leaked}"


def test_leak_check_catches_a_leak():
    src = notebook(new_code_cell("for a in (0, 1):\n    pass"),
                   new_code_cell("def f(x):\n    ### BEGIN SOLUTION\n    for a in (0, 1):\n"
                                 "        y = x * 41 + 2\n        return y\n"
                                 "    ### END SOLUTION\n"))
    secret, public = solution_lines(src)
    # "return y" is too short to count, "for a ..." is public
    assert secret - public == {"y = x * 41 + 2"}
    assert leaked_lines(src, release_notebook(src)) == []
    assert leaked_lines(src, src) == ["y = x * 41 + 2"]


@pytest.mark.parametrize(
    "begin, end",
    [("### BEGIN SOLUTON", "### END SOLUTON"), ("# begin_solution", "# end_solution"),
     ("BEGIN_SOLUTION", "END_SOLUTION")],
)
def test_leak_check_sees_misspelt_regions(begin, end):
    """Were a misspelt pair ever released verbatim, the leak check would still see its lines as
    a solution."""
    src = notebook(new_code_cell(f"def f(x):\n    {begin}\n    return x * 41 + 2\n    {end}\n"))
    assert leaked_lines(src, src) == ["return x * 41 + 2"]
    with pytest.raises(ReleaseError, match="looks like a marker"):
        release_notebook(src)
