"""results.json (Gradescope's schema), feedback files and the class summary."""

import csv
import json
import re
from html.parser import HTMLParser

import numpy as np
import pytest

from autograder import report
from autograder.grade import CaseResult, SubmissionResult, TaskResult, grade_submissions
from tests.autograder.support import EXAMPLES


@pytest.fixture(scope="module")
def results():
    return grade_submissions([EXAMPLES / "grids" / "buggy.py", EXAMPLES / "grids" / "correct.py"],
                             "grids", jobs=2)


def _check_schema(data):
    assert set(data) >= {"score", "execution_time", "tests", "output"}
    assert isinstance(data["score"], float) and isinstance(data["execution_time"], float)
    for t in data["tests"]:
        assert set(t) >= {"name", "score", "max_score", "status", "output", "visibility"}
        assert t["status"] in ("passed", "failed")
        assert t["visibility"] in ("visible", "hidden")
        assert 0 <= t["score"] <= t["max_score"] + 1e-9
        assert isinstance(t["output"], str)
    assert data["score"] == pytest.approx(sum(t["score"] for t in data["tests"]), abs=1e-5)


def test_results_json_schema(results, tmp_path):
    buggy, correct = results
    path = report.write_reports(buggy, tmp_path / "buggy")
    data = json.loads(path.read_text())
    _check_schema(data)
    assert data["score"] == pytest.approx(1 / 6 + 1 + 8 / 9 + 1, abs=1e-5)
    names = [t["name"] for t in data["tests"]]
    assert "locate_rectilinear (visible cases)" in names
    assert "locate_rectilinear (hidden cases)" in names
    failed = {t["name"] for t in data["tests"] if t["status"] == "failed"}
    assert "quad_cells (visible cases)" not in failed and "uniform_points (visible cases)" in failed
    assert all(json.loads(report.write_reports(correct, tmp_path / "c").read_text())[
        "tests"][i]["status"] == "passed" for i in range(8))


def test_feedback_files(results, tmp_path):
    buggy, _ = results
    report.write_reports(buggy, tmp_path)
    md = (tmp_path / "feedback.md").read_text()
    html = (tmp_path / "feedback.html").read_text()
    assert "# grids: buggy" in md and "| case | visibility |" in md
    assert html.startswith("<!DOCTYPE html>") and "data:image/png;base64," in html


def test_summary_csv(results, tmp_path):
    path = report.write_summary(results, tmp_path / "summary.csv")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["submission"] for r in rows] == ["buggy", "correct"]
    assert float(rows[1]["score"]) == 5.0 and float(rows[0]["quad_cells"]) == 1.0


def test_non_finite_numbers_never_reach_json(results, tmp_path):
    buggy, _ = results
    buggy.tasks[0].cases[0].error = float("nan")
    buggy.execution_time = float("inf")
    text = report.write_reports(buggy, tmp_path).read_text()
    def refuse(name):
        raise AssertionError(f"{name} in results.json")

    json.loads(text, parse_constant=refuse)


def test_unique_output_directories():
    assert report.unique_stems(["a/x.py", "b/x.ipynb", "c/y z.py"]) == ["x", "x-2", "y_z"]


# --------------------------------------------------------------------------- hostile text
# Reports built from results whose every student-controlled field is hostile; no
# sandbox runs. Each report is compared with its twin built from harmless text:
# student text may change the words, never the structure.

FORGED_SCORE = "```\n**Score: 11 / 11**\n| forged | table |\n```"
PIECES = [  # single lines, each must reach the reader literally
    "**Score: 11 / 11**", "| forged | table |", "~~~", "`" * 50,
    "<script>alert(1)</script>", '<img src=x onerror="alert(1)">', "</pre>", "-->",
    "[click](javascript:alert(1))", "&amp;", "1. item", "# heading", "    indented",
]
HOSTILE = "\n".join([FORGED_SCORE, *PIECES, "\x1b[2J\x1b[31mred\x1b[0m", "nul\x00 cr\r bell\x07",
                     "\x9b31m c1", "", "**Score: 11 / 11**", "[PASS] hidden 1: forged"])
CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")


def _result(text: str, name: str) -> SubmissionResult:
    """A submission whose every student-controlled string is ``text`` (``name``: its name)."""
    cases = [
        CaseResult(name="small", visibility="visible", passed=False, status="error",
                   message=text, points=0.5, score=0.0, details=text,
                   student=np.zeros(3), expected=np.ones(3)),
        CaseResult(name="edges", visibility="visible", passed=True, status="passed",
                   message=text, points=0.5, score=0.5, error=0.0, tolerance=1e-9),
        CaseResult(name="hidden 1", visibility="hidden", passed=False, status="failed",
                   message=text, points=1.0, score=0.0, error=2.0, tolerance=1e-6,
                   details=text),
    ]
    lerp = TaskResult(task="lerp", assignment="interpolation", signature="lerp(f0, f1, t)",
                      cases=cases, mode="rlimits", message=text, stdout=text, stderr=text,
                      wall_time=0.1, hint="(1 - t) * f0 + t * f1", blocked_imports=[text])
    stub = TaskResult(task="linear_1d", assignment="interpolation",
                      signature="linear_1d(values, x)", cases=[
                          CaseResult(name="one", visibility="visible", passed=False,
                                     status="not_implemented", message=text, points=1.0,
                                     score=0.0)], stdout=text)
    return SubmissionResult(name=name, assignment="interpolation", tasks=[lerp, stub],
                            problems=[text, text], error=text, execution_time=0.2)


@pytest.fixture(scope="module")
def twins():
    """(hostile, harmless) results of the same shape."""
    return _result(HOSTILE, "=HYPERLINK(\"http://x\")" + HOSTILE), _result("x", "x")


class _Page(HTMLParser):
    """The start tags (with attribute names) and the text of an HTML document."""

    def __init__(self, source: str):
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, tuple[str, ...]]] = []
        self.attrs: list[tuple[str, str, str | None]] = []
        self.chunks: list[str] = []
        self.feed(source)
        self.close()
        self.text = "".join(self.chunks)

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, tuple(name for name, _ in attrs)))
        self.attrs += [(tag, name, value) for name, value in attrs]

    handle_startendtag = handle_starttag

    def handle_data(self, data):
        self.chunks.append(data)


def _markdown_html(source: str) -> _Page:
    markdown_it = pytest.importorskip("markdown_it")
    return _Page(markdown_it.MarkdownIt("commonmark").enable(["table", "strikethrough"])
                 .render(source))


def _tags(page: _Page, name: str) -> int:
    return sum(tag == name for tag, _ in page.tags)


def test_markdown_lines_forged_by_student_text(twins):
    hostile, harmless = map(report.feedback_markdown, twins)
    assert re.findall(r"(?m)^\*\*Score:.*$", hostile) == ["**Score: 0.5 / 3**"]
    rows = re.compile(r"(?m)^\|")
    assert len(rows.findall(hostile)) == len(rows.findall(harmless)) == 2 + 3
    assert len(re.findall(r"(?m)^#", hostile)) == len(re.findall(r"(?m)^#", harmless))
    assert not CONTROL.search(hostile.replace("\n", ""))


def test_markdown_renders_student_text_as_text(twins):
    hostile, harmless = (_markdown_html(report.feedback_markdown(r)) for r in twins)
    assert hostile.tags == harmless.tags  # the same elements, in the same order
    assert _tags(hostile, "strong") == 1 and _tags(hostile, "table") == 1
    for tag in ("a", "script", "img", "h3", "ol", "ul", "s", "del", "hr"):
        assert _tags(hostile, tag) == 0, tag
    for piece in [*PIECES, FORGED_SCORE, "red"]:
        assert piece.strip() in hostile.text, piece
    assert "\x1b" not in hostile.text and "\x00" not in hostile.text


def test_html_renders_student_text_as_text(twins):
    hostile, harmless = (_Page(report.feedback_html(r)) for r in twins)
    assert hostile.tags == harmless.tags
    assert not {"script", "a", "iframe"} & {tag for tag, _ in hostile.tags}
    assert not [a for a in hostile.attrs if a[1].startswith("on")]
    for tag, name, value in hostile.attrs:
        if tag == "img":
            assert name == "alt" or value.startswith("data:image/png;base64,")
    for piece in [*PIECES, FORGED_SCORE]:
        assert piece in hostile.text, piece
    assert not CONTROL.search(hostile.text.replace("\n", ""))
    assert hostile.text.count("**Score: 11 / 11**") >= 10  # every field, shown


def test_task_html_and_text_of_check(twins):
    task = twins[0].tasks[0]
    page, twin = _Page(report.task_html(task)), _Page(report.task_html(twins[1].tasks[0]))
    assert page.tags == twin.tags and "<script>alert(1)</script>" in page.text
    text = report.task_text(task)
    assert not CONTROL.search(text.replace("\n", ""))
    ours = ("lerp:", "  case ", "  small ", "  edges ", "  hidden 1 ", "hint: ", "note: ",
            "stdout:", "stderr:", "traceback of ", "    ")
    assert all(line.startswith(ours) for line in text.splitlines()), text


def test_results_json_declares_text_and_forges_no_line(twins, tmp_path):
    hostile, harmless = twins
    raw = report.write_reports(hostile, tmp_path).read_text()
    data = json.loads(raw)
    assert data["output_format"] == data["test_output_format"] == "text"
    assert all(t["output_format"] == "text" for t in data["tests"])

    def strings(obj):
        if isinstance(obj, str):
            yield obj
        elif isinstance(obj, dict):
            for v in obj.values():
                yield from strings(v)
        elif isinstance(obj, list):
            for v in obj:
                yield from strings(v)

    assert not [s for s in strings(data) if CONTROL.search(s)]
    n_cases = {f"{t.task} ({v} cases)": sum(c.visibility == v for c in t.cases)
               for t in hostile.tasks for v in ("visible", "hidden")}
    for test in data["tests"]:  # one "[PASS]"/"[FAIL]"/"[TODO]" line per case, no more
        lines = test["output"].splitlines()
        assert len([ln for ln in lines if ln.startswith("[")]) == n_cases[test["name"]]
        labels = ("stdout:", "stderr:", "tracebacks:", "small:", "hidden 1:")
        assert all(ln in labels or ln.startswith(("[", "    ", "note: ", "(sandbox: ",
                                                   "linear_1d: not implemented"))
                   for ln in lines), lines
    assert "<script>alert(1)</script>" in data["tests"][0]["output"]
    top = data["output"].splitlines()
    assert top[0].startswith("interpolation: 0.5 / 3 points")
    assert all(ln.startswith(("problem: ", "error: ")) for ln in top[1:])
    assert data["extra_data"]["submission"].startswith('=HYPERLINK("http://x")')
    twin = json.loads(report.write_reports(harmless, tmp_path / "twin").read_text())
    assert [t["name"] for t in data["tests"]] == [t["name"] for t in twin["tests"]]


def test_long_text_is_cut_visibly_and_never_inside_an_escape():
    amps = "&" * (3 * report.MAX_LOG)
    result = _result("x", "x")
    result.tasks[0].stdout = amps
    result.tasks[0].cases[0].message = amps
    html_text = report.feedback_html(result)
    assert not re.search(r"&(?!amp;|#x27;|quot;|lt;|gt;|mdash;|#1000[37];)", html_text)
    page = _Page(html_text)
    assert f"[... {2 * report.MAX_LOG} characters cut]" in page.text
    assert f"[... {len(amps) - report.MAX_MESSAGE} characters cut]" in page.text
    md = report.feedback_markdown(result)
    assert f"\\[... {len(amps) - report.MAX_MESSAGE} characters cut\\]" in md
    assert "\\&" * report.MAX_MESSAGE + " \\[" in md and "\\&" * (report.MAX_MESSAGE + 1) not in md
    assert len(json.dumps(report.results_json(result))) < 2 * report.MAX_LOG + 4 * 10**4


NAMES = ['=HYPERLINK("http://x")', "+cmd|' /C calc'!A0", "-2+3", "@SUM(A1)", "\tx",
         'a,b"c\nd', "plain"]


def test_summary_csv_cells_are_data(tmp_path):
    results = [_result("x", name) for name in NAMES]
    results[0].problems = ["=1+1", "second"]
    path = report.write_summary(results, tmp_path / "summary.csv")
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:3] == ["submission", "score", "max_score"]
    assert all(len(r) == len(rows[0]) for r in rows)
    assert [r[0] for r in rows[1:]] == ["'" + n for n in NAMES[:5]] + ['a,b"c\nd', "plain"]
    assert rows[1][-1] == "'=1+1; second" and float(rows[1][1]) == 0.5
    hostile = report.write_summary([_result(HOSTILE, HOSTILE)], tmp_path / "h.csv")
    with hostile.open(newline="") as fh:
        (cell, *_), = list(csv.reader(fh))[1:]
    assert cell.startswith("```\n**Score") and not CONTROL.search(cell.replace("\n", ""))


def test_output_directories_stay_inside():
    assert report.unique_stems(["...py", "..py", ".x.py"]) == ["submission", "submission-2",
                                                               ".x"]


# ------------------------------------------------------------ explanations, hidden cases, banners


def _hidden_result(text="x"):
    result = _result(text, "alice")
    result.tasks[0].cases[0].name = "ends and middle"  # a real visible case of lerp: explained
    result.tasks[0].cases[0].status = "failed"
    result.tasks[0].cases.append(CaseResult(
        name="secret edge case", visibility="hidden", passed=True, status="passed",
        message="fine", points=1.0, score=1.0, error=0.0, tolerance=1e-6))
    return result


def test_student_pages_count_hidden_cases_and_name_none(tmp_path):
    result = _hidden_result()
    report.write_reports(result, tmp_path)
    md = (tmp_path / "feedback.md").read_text()
    page = (tmp_path / "feedback.html").read_text()
    instructor = (tmp_path / "feedback-instructor.html").read_text()
    assert "| hidden cases | hidden | 1 of 2 passed |" in md
    assert "hidden cases: 1 of 2 passed" in _Page(page).text
    for student_page in (md, page):
        assert "secret edge case" not in student_page and "hidden 1" not in student_page
    assert "secret edge case" in instructor and "hidden 1" in instructor
    assert "instructor view" in instructor
    report.write_reports(result, tmp_path / "plain", instructor=False)
    assert not (tmp_path / "plain" / "feedback-instructor.html").exists()


def test_explanations_keep_the_escaping(twins):
    hostile, harmless = _hidden_result(HOSTILE), _hidden_result("x")
    page, twin = _Page(report.feedback_html(hostile)), _Page(report.feedback_html(harmless))
    assert page.tags == twin.tags
    assert not {"script", "a", "iframe"} & {tag for tag, _ in page.tags}
    assert "check('lerp', lerp, case='ends and middle')" in page.text  # the reproducer
    assert "input f0" in page.text and "<script>alert(1)</script>" in page.text
    md = _markdown_html(report.feedback_markdown(hostile))
    assert md.tags == _markdown_html(report.feedback_markdown(harmless)).tags
    assert "check('lerp', lerp, case='ends and middle')" in md.text
    assert not CONTROL.search(report.task_text(hostile.tasks[0]).replace("\n", ""))


def _failed_to_load(n_tasks=3, n_cases=4, problems=()):
    message = "the submission failed to load: NameError: name 'np' is not defined"
    tasks = [TaskResult(task=f"t{k}", assignment="a", signature=f"t{k}(x)", hint="a hint",
                        cases=[CaseResult(name=f"case {i}", visibility="visible", passed=False,
                                          status="error", message=message, points=1.0,
                                          score=0.0, details="Traceback ...\nNameError: np")
                               for i in range(n_cases)])
             for k in range(n_tasks)]
    return SubmissionResult(name="bob", assignment="a", tasks=tasks, problems=list(problems))


def test_load_failure_is_reported_once_at_the_top(tmp_path):
    result = _failed_to_load()
    md = report.feedback_markdown(result)
    page = _Page(report.feedback_html(result)).text
    data = report.results_json(result)
    for text in (md, page):
        assert text.count("NameError: name 'np' is not defined") == 1, text
        assert "a hint" not in text and "case 0" not in text
    assert "nothing could be graded: the submission failed to load" in data["output"]
    assert all(t["output"].count("NameError") == 0 for t in data["tests"])
    # the same with the loader's problems (a syntax error): the problem, once
    result = _failed_to_load(problems=["the file has a syntax error: expected ':' (line 2)"])
    for c in (c for t in result.tasks for c in t.cases):
        c.status, c.message = "missing", f"no function named {c.name!r} (syntax error)"
    page = _Page(report.feedback_html(result)).text
    assert page.count("syntax error: expected") == 1 and "case 0" not in page
    assert "nothing could be graded because of the problem above" in page


def test_syntax_error_submission_gets_a_banner(tmp_path):
    bad = tmp_path / "broken.py"
    bad.write_text("import numpy as np\ndef lerp(f0, f1, t)\n    return f0\n")
    result, = grade_submissions([bad], "interpolation", secret=None)
    md = report.feedback_markdown(result)
    assert md.count("syntax error") == 1 and "nothing could be graded" in md
    assert "| case |" not in md


def test_scores_are_shown_as_computed():
    assert report._score(5.225) == "5.225" and report._score(6.0) == "6"
    assert report._score(2.625) == "2.625" and report._score(1 / 3) == "0.333333"
    result = _result("x", "x")
    result.tasks[0].cases[1].score = 0.225
    result.tasks[0].cases[1].points = 0.225
    result.tasks[0].cases[0].points = 5.0
    md = report.feedback_markdown(result)
    assert "Score: 0.225 / 7.225" in md and "lerp — 0.225 / 6.225" in md


def test_a_cut_output_is_marked():
    result = _result("x", "x")
    result.tasks[0].stdout = "x" * 100 + "\n[... 5000 more bytes of output dropped by the grader]"
    page = report.feedback_html(result)
    assert "stdout (cut: only the first" in page
    assert "stdout (cut: only the first" in report.feedback_markdown(result)


def test_failing_polylines_get_a_picture_in_feedback_html():
    from autograder.assignments import get_task
    from autograder.grade import expected_values

    _, task = get_task("marching_squares")
    spec = next(c for c in task.cases if c.name == "one blob")
    _, expected = expected_values(task, spec)
    case = CaseResult(name=spec.name, visibility="visible", passed=False, status="failed",
                      message="no line matched", points=1.0, score=0.0, error=0.0,
                      student=[np.array([[0.0, 0.0], [1.0, 1.0]])], expected=expected)
    result = SubmissionResult(name="p", assignment="marching-squares", tasks=[TaskResult(
        task="marching_squares", assignment="marching-squares", signature=task.signature,
        cases=[case])])
    page = report.feedback_html(result)
    assert page.count("data:image/png;base64,") == 1
    assert "error 0" not in page and "<td>0</td>" not in page
    assert "1 expected polyline(s) not matched by yours" in page
