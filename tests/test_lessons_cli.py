"""``volvis-lessons DIR``: the student notebooks for students who installed volvis."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from volvis_ref import lessons

ROOT = Path(__file__).resolve().parents[1]


def test_the_shipped_notebooks_are_the_student_versions():
    names = [p.name for p in lessons.student_notebooks()]
    assert names == sorted(p.name for p in (ROOT / "lessons" / "student").glob("*.ipynb"))
    assert len(names) >= 10


def test_copy_then_keep_what_the_student_edited(tmp_path):
    dest = tmp_path / "my lessons"
    first = lessons.copy_lessons(dest)
    assert len(first["written"]) == len(lessons.student_notebooks()) and not first["kept"]
    edited = dest / first["written"][0]
    edited.write_text(edited.read_text() + " ")          # the student's work
    again = lessons.copy_lessons(dest)
    assert again["kept"] == [edited.name] and again["written"] == []
    assert edited.read_text().endswith(" ")                # not overwritten
    asked = []
    lessons.copy_lessons(dest, ask=lambda name: asked.append(name) or False)
    assert asked == [edited.name] and edited.read_text().endswith(" ")
    replaced = lessons.copy_lessons(dest, overwrite=True)
    assert replaced["replaced"] == [edited.name]
    assert (dest / (edited.name + ".bak")).read_text().endswith(" ")   # kept beside it
    assert not edited.read_text().endswith(" ")


def test_bad_destination(tmp_path):
    f = tmp_path / "a_file"
    f.write_text("x")
    with pytest.raises(ValueError, match="dest"):
        lessons.copy_lessons(f)
    with pytest.raises(TypeError, match="overwrite"):
        lessons.copy_lessons(tmp_path, overwrite="yes")
    proc = subprocess.run([sys.executable, "-m", "volvis_ref.lessons", str(f)],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2 and "dest" in proc.stderr


def test_command_line_without_a_terminal_never_overwrites(tmp_path):
    run = [sys.executable, "-m", "volvis_ref.lessons", str(tmp_path)]
    assert subprocess.run(run, capture_output=True, text=True, cwd=ROOT,
                          stdin=subprocess.DEVNULL).returncode == 0
    nb = sorted(tmp_path.glob("*.ipynb"))[0]
    nb.write_text("{}")
    proc = subprocess.run(run, capture_output=True, text=True, cwd=ROOT, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0 and f"kept your edited copy of {nb.name}" in proc.stdout
    assert nb.read_text() == "{}"


@pytest.mark.slow
def test_the_wheel_carries_the_student_notebooks(tmp_path):
    # built from a copy of the sources, so that the build leaves nothing in the checkout
    src = tmp_path / "src"
    skip = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc")
    for name in ("volvis_ref", "autograder"):
        shutil.copytree(ROOT / name, src / name, ignore=skip)
    shutil.copytree(ROOT / "lessons" / "student", src / "lessons" / "student")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps",
                           "-q", "-w", str(tmp_path / "dist")],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    (wheel,) = (tmp_path / "dist").glob("volvis-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    shipped = sorted(n.rsplit("/", 1)[-1] for n in names if "/share/volvis/lessons/" in n)
    assert shipped == [p.name for p in lessons.student_notebooks()]
    assert not any("lessons/source" in n for n in names)   # no solutions in the wheel
