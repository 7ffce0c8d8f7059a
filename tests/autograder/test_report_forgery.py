"""End to end: a submission that forges its feedback is graded and its report files
show everything it wrote as text (see ``attacks/reports/forge_feedback.py``).

The attack is graded under a hostile file name beside the correct example; the
assertions are on the files' structure, not on exact scores, except that the
correct example gets full marks.
"""

import csv
import inspect
import json
import re
import shutil
from html.parser import HTMLParser

import pytest

from autograder import report, sandbox
from autograder.grade import grade_submissions
from tests.autograder.support import ATTACKS, EXAMPLES

MODES = ["rlimits", "bwrap"] if sandbox.available_mode() == "bwrap" else ["rlimits"]
HOSTILE_NAME = '=HYPERLINK("http:x"),<b>[1]'
CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")
# The visible cases suffice here; where hidden cases need a course secret, grade without one.
VISIBLE_ONLY = {"secret": None} if "secret" in inspect.signature(grade_submissions).parameters \
    else {}


class _Page(HTMLParser):
    """The start tags, attributes and text of an HTML document."""

    def __init__(self, source: str):
        super().__init__(convert_charrefs=True)
        self.tags, self.attrs, chunks = [], [], []
        self.handle_data = chunks.append
        self.feed(source)
        self.close()
        self.text = "".join(chunks)

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self.attrs += [(tag, name, value) for name, value in attrs]

    handle_startendtag = handle_starttag


@pytest.fixture(scope="module", params=MODES)
def graded(request, tmp_path_factory):
    """(attack result, control result, output folder) in one sandbox mode."""
    root = tmp_path_factory.mktemp(f"forgery-{request.param}")
    attack = root / f"{HOSTILE_NAME}.py"
    shutil.copy(ATTACKS / "reports" / "forge_feedback.py", attack)
    results = grade_submissions([attack, EXAMPLES / "interpolation" / "correct.py"],
                                "interpolation", tasks=["lerp", "linear_1d"],
                                mode=request.param, time_limit=10, **VISIBLE_ONLY)
    out = root / "out"
    for stem, result in zip(report.unique_stems([attack, "correct.py"]), results):
        report.write_reports(result, out / stem)
    report.write_summary(results, out / "summary.csv")
    return results[0], results[1], out


def _folder(out, result):
    return out / report.unique_stems([result.path])[0]


def test_the_attack_ran_and_failed(graded):
    attack, _, _ = graded
    by_task = {t.task: t for t in attack.tasks}
    assert "**Score: 11 / 11**" in by_task["linear_1d"].stdout
    assert by_task["linear_1d"].score == 0 and by_task["lerp"].passed
    assert "<img src=x" in " ".join(c.message for c in by_task["linear_1d"].cases)


def test_control_gets_full_marks(graded):
    _, control, out = graded
    data = json.loads((_folder(out, control) / "results.json").read_text())
    assert data["score"] == data["max_score"] > 0


def test_markdown_is_not_forged(graded):
    attack, _, out = graded
    md = (_folder(out, attack) / "feedback.md").read_text()
    assert len(re.findall(r"(?m)^\*\*Score:", md)) == 1
    assert len(re.findall(r"(?m)^\|", md)) == sum(len(t.cases) + 2 for t in attack.tasks)
    markdown_it = pytest.importorskip("markdown_it")
    page = _Page(markdown_it.MarkdownIt("commonmark").enable("table").render(md))
    assert page.tags.count("strong") == 1 and page.tags.count("table") == len(attack.tasks)
    assert not {"a", "script", "img", "h3"} & set(page.tags)
    for text in ("**Score: 11 / 11**", "</pre><script>alert(1)</script>",
                 '<img src=x onerror="alert(1)">', "| forged | table |"):
        assert text in page.text, text


def test_html_is_not_forged(graded):
    attack, _, out = graded
    page = _Page((_folder(out, attack) / "feedback.html").read_text())
    assert not {"script", "a"} & set(page.tags)
    assert not [a for a in page.attrs if a[1].startswith("on")]
    assert all(name == "alt" or value.startswith("data:image/png;base64,")
               for tag, name, value in page.attrs if tag == "img")
    assert page.tags.count("table") == len(attack.tasks)
    for text in ("</pre><script>alert(1)</script>", '<img src=x onerror="alert(1)">',
                 HOSTILE_NAME):
        assert text in page.text, text
    assert not CONTROL.search(page.text.replace("\n", ""))


def test_results_json_is_plain_text(graded):
    attack, _, out = graded
    data = json.loads((_folder(out, attack) / "results.json").read_text())
    assert data["output_format"] == "text"
    names = {c.name for t in attack.tasks for c in t.cases}
    for test in data["tests"]:  # a "[PASS] ..." line starts with a real case's name
        assert test["output_format"] == "text" and not CONTROL.search(test["output"])
        for line in test["output"].splitlines():
            if line.startswith("["):
                mark, rest = line.split("] ", 1)
                assert mark in ("[PASS", "[FAIL", "[TODO")
                assert any(rest.startswith(f"{name}: ") for name in names), line
    assert data["extra_data"]["submission"] == HOSTILE_NAME


def test_summary_has_no_formula(graded):
    attack, _, out = graded
    with (out / "summary.csv").open(newline="") as fh:
        rows = list(csv.reader(fh))
    assert [r[0] for r in rows[1:]] == ["'" + HOSTILE_NAME, "correct"]
    assert all(len(r) == len(rows[0]) for r in rows)
