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
        "kernelspec": {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"},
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
    src = notebook(new_code_cell("x = 1\n### BEGIN SOLUTION\ny = x + 1\n### END SOLUTION\nprint(y)"))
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
        "def lerp(f0, f1, t):\n    ### BEGIN SOLUTION\n    return (1 - t) * f0 + t * f1\n    ### END SOLUTION\n"
    ))
    code = sources(release_notebook(src))[0]
    namespace = {}
    exec(compile(code, "<student>", "exec"), namespace)
    with pytest.raises(NotImplementedError, match="write your solution here"):
        namespace["lerp"](0.0, 1.0, 0.5)


def test_markdown_solution_becomes_your_answer():
    src = notebook(new_markdown_cell(
        "**Question.** Why?\n\n### BEGIN SOLUTION\nBecause the *sampling* theorem.\n### END SOLUTION\n\nNext."
    ))
    out = release_notebook(src)
    assert sources(out) == [f"**Question.** Why?\n\n{MARKDOWN_ANSWER}\n\nNext."]
    assert MARKDOWN_ANSWER == "_Your answer here._"
    assert "sampling" not in dumps(out)


def test_markdown_heading_named_hidden_tests_is_kept():
    src = notebook(new_markdown_cell("### Hidden tests\nThe grader also runs cases you cannot see."))
    assert sources(release_notebook(src)) == ["### Hidden tests\nThe grader also runs cases you cannot see."]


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
        'check("lerp", lerp)\n### BEGIN HIDDEN TESTS\nassert lerp(0, 2, 0.5) == 1\n### END HIDDEN TESTS\nprint("done")'
    ))
    assert sources(release_notebook(src)) == ['check("lerp", lerp)\nprint("done")']


def test_hidden_tests_line_not_first_is_an_error():
    src = notebook(new_code_cell("x = 1\n### HIDDEN TESTS\nassert x"))
    with pytest.raises(ReleaseError, match=r"lesson\.ipynb, cell 1 \(code.*line 2"):
        release_notebook(src, name="lesson.ipynb")


# --- outputs and metadata ----------------------------------------------------


def test_outputs_and_execution_counts_stripped():
    cell = new_code_cell("print(1)", execution_count=7, outputs=[new_output("stream", text="1\n")])
    cell.metadata.update({"execution": {"iopub.execute_input": "2024-01-01"}, "scrolled": True, "collapsed": False})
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
                           outputs=[new_output("execute_result", data={"text/plain": "2"}, execution_count=4)])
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
        "kernelspec": {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"},
        "language_info": {"name": "python", "version": "3.11.7", "codemirror_mode": {"name": "ipython"}},
        "widgets": {"application/vnd.jupyter.widget-state+json": {"state": {}}},
        "toc": {"x": 1},
    })
    assert release_notebook(src)["metadata"] == {
        "kernelspec": {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"},
        "language_info": {"name": "python"},
    }
    assert release_notebook(notebook(new_code_cell("a = 1"), metadata={}))["metadata"]["kernelspec"]["name"] == "python3"


def test_cell_metadata_whitelist_and_hidden_tag_dropped():
    cell = new_code_cell("a = 1")
    cell.metadata.update({"tags": ["keep"], "editable": False, "slideshow": {"slide_type": "slide"},
                          "ExecuteTime": {"end_time": "now"}, "nbgrader": {"solution": True}})
    out = release_notebook(notebook(cell))
    assert out["cells"][0]["metadata"] == {"tags": ["keep"], "editable": False, "slideshow": {"slide_type": "slide"}}


def test_raw_cells_kept_and_markdown_attachments_filtered():
    md = new_markdown_cell("![a](attachment:a.png)\n### BEGIN SOLUTION\n![b](attachment:b.png)\n### END SOLUTION")
    md["attachments"] = {"a.png": {"image/png": "AAAA"}, "b.png": {"image/png": "BBBB"}}
    out = release_notebook(notebook(md, new_raw_cell("raw text")))
    assert out["cells"][0]["attachments"] == {"a.png": {"image/png": "AAAA"}}
    assert out["cells"][1] == {"cell_type": "raw", "id": "src-1", "metadata": {}, "source": ["raw text"]}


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
        new_code_cell("def f(x):\n    ### BEGIN SOLUTION\n    return np.sqrt(x) * 17\n    ### END SOLUTION\n"),
        new_code_cell('check("f", f)\n### BEGIN HIDDEN TESTS\nassert f(4) == 34\n### END HIDDEN TESTS',
                      outputs=[new_output("stream", text="ok\n")]),
        hidden,
        new_code_cell("# NBVAL_CHECK_OUTPUT\nprint(np.pi)", outputs=[new_output("stream", text="3.14\n")]),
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
        ("def f():\n    ### BEGIN SOLUTION\n    return 1\n", r"'### BEGIN SOLUTION' on line 2 is never closed"),
        ("def f():\n    return 1\n    ### END SOLUTION\n", r"'### END SOLUTION' on line 3 has no matching"),
        ("### BEGIN SOLUTION\n### BEGIN SOLUTION\n### END SOLUTION", r"'### BEGIN SOLUTION' on line 2 opens a block inside the block opened by '### BEGIN SOLUTION' on line 1"),
        ("### BEGIN SOLUTION\nx = 1\n### END HIDDEN TESTS", r"'### END HIDDEN TESTS' on line 3 has no matching"),
        ("### BEGIN HIDDEN TESTS\nx = 1\n", r"'### BEGIN HIDDEN TESTS' on line 1 is never closed"),
        ("def f():\n    ### BEGIN SOLUTIONS\n    return 1\n", r"line 2 looks like a marker"),
        ("def f():\n    ## begin solution\n    return 1\n", r"line 2 looks like a marker"),
        ("x = 1\n### END HIDDEN TEST\n", r"line 2 looks like a marker"),
    ],
)
def test_bad_code_markers_name_file_and_cell(source, message):
    src = notebook(new_markdown_cell("intro"), new_code_cell(source))
    with pytest.raises(ReleaseError, match=r"^lessons/source/09_x\.ipynb, cell 2 \(code, id 'src-1'\): " + message):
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
        ({"nbformat": 4, "cells": [{"cell_type": "weird", "source": ""}]}, r"cell 1: not a code, markdown or raw"),
        ({"nbformat": 4, "cells": [{"cell_type": "code", "source": 3}]}, "expected a string or a list of strings"),
    ],
)
def test_bad_notebooks(bad, message):
    with pytest.raises(ReleaseError, match=message):
        release_notebook(bad, name="nb.ipynb")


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
    assert "00_a.ipynb (missing" in err and "01_b.ipynb (missing" in err and "run: volvis-release" in err
    assert not out.exists()

    assert main([str(a), str(b), "--out", str(out)]) == 0
    assert (out / "00_a.ipynb").read_text(encoding="utf-8") == dumps(release_notebook(rich_notebook()))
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
    bad = write(tmp_path / "01_bad.ipynb", notebook(new_code_cell("x = 1"), new_code_cell("### BEGIN SOLUTION\n")))
    out = tmp_path / "student"
    assert main([str(good), str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "01_bad.ipynb, cell 2 (code" in err and "never closed" in err
    assert not out.exists()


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
    assert (out / "00.ipynb").stat().st_mode & 0o777 == (tmp_path / "00.ipynb").stat().st_mode & 0o777
    assert not list(out.glob(".*"))


def test_main_requires_out(tmp_path):
    with pytest.raises(SystemExit) as info:
        main([str(tmp_path / "x.ipynb")])
    assert info.value.code == 2


# --- the committed lessons ---------------------------------------------------


def test_every_student_notebook_has_a_source():
    orphans = sorted(p.name for p in STUDENT_DIR.glob("*.ipynb") if not (SOURCE_DIR / p.name).exists())
    assert not orphans, f"lessons/student/ has notebooks without a source in lessons/source/: {orphans}"


@pytest.mark.parametrize("source", SOURCES, ids=[p.name for p in SOURCES])
def test_student_notebook_in_sync(source):
    student = STUDENT_DIR / source.name
    hint = "run: volvis-release lessons/source/*.ipynb --out lessons/student/  (or `make release`)"
    assert student.exists(), f"{student.relative_to(REPO)} is missing; {hint}"
    expected = dumps(release_notebook(json.loads(source.read_text(encoding="utf-8")), name=str(source)))
    assert student.read_bytes() == expected.encode("utf-8"), (
        f"{student.relative_to(REPO)} is out of sync with {source.relative_to(REPO)}; {hint}"
    )


_TRIVIAL = re.compile(r"^(|#.*|pass|continue|break|else:|try:|finally:|return( [A-Za-z_]\w*)?|[)\]}]+[,:]?)$")


def solution_lines(nb: dict) -> tuple[set[str], set[str]]:
    """Stripped lines of a source notebook: (inside solution/hidden blocks or hidden cells, elsewhere).

    Trivial lines (blank, comments, ``return x``, ``pass``, brackets) are left out.
    """
    inside_lines, outside_lines = set(), set()
    for cell in nb["cells"]:
        text = "".join(cell["source"])
        hidden = "hidden-tests" in cell.get("metadata", {}).get("tags", []) or (
            cell["cell_type"] == "code" and text.strip().startswith("### HIDDEN TESTS\n")
        )
        inside = hidden
        for line in text.split("\n"):
            marker = line.strip()
            if marker in ("### BEGIN SOLUTION", "### BEGIN HIDDEN TESTS"):
                inside = True
            elif marker in ("### END SOLUTION", "### END HIDDEN TESTS"):
                inside = hidden
            elif not _TRIVIAL.match(marker):
                (inside_lines if inside else outside_lines).add(marker)
    return inside_lines, outside_lines


@pytest.mark.parametrize("source", SOURCES, ids=[p.name for p in SOURCES])
def test_student_notebook_has_no_solution_text(source):
    """No line of a solution appears in the student notebook, unless the source also has it outside solutions."""
    student = STUDENT_DIR / source.name
    if not student.exists():
        pytest.skip("student notebook missing (reported by test_student_notebook_in_sync)")
    src = json.loads(source.read_text(encoding="utf-8"))
    secret, public = solution_lines(src)
    assert secret, f"{source.name} has no solution blocks"
    released = json.loads(student.read_text(encoding="utf-8"))
    student_lines = {line.strip() for cell in released["cells"] for line in "".join(cell["source"]).split("\n")}
    leaked = sorted((secret - public) & student_lines)
    assert not leaked, f"{student.name} contains solution lines: {leaked}"


def test_leak_check_catches_a_leak():
    src = notebook(new_code_cell("for a in (0, 1):\n    pass"),
                   new_code_cell("def f(x):\n    ### BEGIN SOLUTION\n    for a in (0, 1):\n        y = x * 41\n"
                                 "    ### END SOLUTION\n"))
    secret, public = solution_lines(src)
    assert secret - public == {"y = x * 41"}
    assert not (secret - public) & {line.strip() for text in sources(release_notebook(src)) for line in text.split("\n")}
