"""The Gradescope autograder bundle: contents, scripts, and an end-to-end run."""

from __future__ import annotations

import io
import json
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import zipfile
from importlib.metadata import distribution, version
from pathlib import Path

import pytest

from autograder import bundle, sandbox, secret
from autograder.bundle import BundleError, build, build_wheel, find_submission, run
from autograder.secret import CourseSecret
from tests.conftest import TEST_SECRET

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
#: Grading our own examples: the weak sandbox is acceptable where it is all there is.
WEAK = sandbox.available_mode() == "rlimits"


def example_assignments() -> list[str]:
    if not EXAMPLES.is_dir():
        return []
    return sorted(p.name for p in EXAMPLES.iterdir()
                  if p.is_dir() and (any(p.glob("*.py")) or any(p.glob("*.ipynb"))))


def known_assignment() -> str:
    from autograder.assignments import assignment_names

    names = assignment_names()
    with_examples = [name for name in example_assignments() if name in names]
    return (with_examples or names)[0]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The volvis wheel built from this checkout (the default path of build())."""
    return build_wheel(tmp_path_factory.mktemp("wheel"))


@pytest.fixture(scope="module")
def assignment() -> str:
    return known_assignment()


@pytest.fixture(scope="module")
def zip_path(tmp_path_factory, wheel, assignment) -> Path:
    return build(assignment, tmp_path_factory.mktemp("bundle") / "sub" / "autograder.zip",
                 wheel=wheel)


def pins_of(requirements_txt: str) -> list[str]:
    return [line for line in requirements_txt.splitlines() if line and not line.startswith("#")]


#: What grading must not pull in (the 1.4 GB of the old grading image).
NOT_FOR_GRADING = ("matplotlib", "pyvista", "vtk", "jupyterlab", "ipywidgets", "ipykernel",
                   "notebook", "scikit-image", "trame", "pillow", "nbformat")


# --- the wheel ---------------------------------------------------------------


def test_wheel_built_from_checkout_holds_both_packages(wheel):
    assert wheel.name.startswith("volvis-") and wheel.suffix == ".whl"
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
    assert "autograder/bundle.py" in names and "autograder/release.py" in names
    assert "volvis_ref/__init__.py" in names
    assert not any("__pycache__" in n or n.startswith(("tests/", "lessons/")) for n in names)

    with zipfile.ZipFile(wheel) as archive:
        entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
        assert "volvis-release" in archive.read(entry_points).decode()


def test_not_a_source_checkout_is_a_clear_error(tmp_path, monkeypatch):
    fake = tmp_path / "site-packages" / "autograder" / "bundle.py"
    fake.parent.mkdir(parents=True)
    monkeypatch.setattr(bundle, "__file__", str(fake))
    with pytest.raises(BundleError, match=r"not inside a volvis source checkout.*pass a wheel"):
        build_wheel(tmp_path / "out")


# --- the zip -----------------------------------------------------------------


def test_zip_contents(zip_path, wheel, assignment):
    with zipfile.ZipFile(zip_path) as archive:
        names = sorted(archive.namelist())
        assert names == sorted(["setup.sh", "run_autograder", "requirements.txt", "config.json",
                                "README.md", "course_secret", wheel.name])
        assert archive.read(wheel.name) == wheel.read_bytes()
        assert archive.read("course_secret") == TEST_SECRET.encode() + b"\n"
        assert archive.getinfo("course_secret").external_attr >> 16 == 0o100600
        with zipfile.ZipFile(io.BytesIO(archive.read(wheel.name))) as inner:
            assert not [n for n in inner.namelist() if "secret" in n and not n.endswith(".py")]
        config = json.loads(archive.read("config.json"))
        requirements = archive.read("requirements.txt").decode().splitlines()
        setup = archive.read("setup.sh").decode()
        runner = archive.read("run_autograder").decode()
        readme = archive.read("README.md").decode()
    assert requirements[0].startswith("# volvis[grade] ")
    pins = pins_of("\n".join(requirements))
    assert pins == config["pinned"] and pins
    assert config["extra"] == "grade" and "packaging>=23" in config["requirements"]
    assert any(r.startswith("numpy") for r in pins)
    from autograder.assignments import get_assignment

    spec = get_assignment(assignment)
    assert config["assignment"]["name"] == assignment
    assert config["assignment"]["max_score"] == spec.max_score
    assert [t["name"] for t in config["assignment"]["tasks"]] == spec.task_names()
    assert config["wheel"]["file"] == wheel.name
    assert config["built_with"]["packages"]["numpy"]
    assert config["entry_points"] == {"setup": "setup.sh", "run": "run_autograder"}
    assert assignment in readme

    assert setup.startswith("#!/usr/bin/env bash\n") and "set -euo pipefail" in setup
    assert f'WHEEL="$HERE/{wheel.name}"' in setup
    assert '-r "$HERE/requirements.txt"' in setup
    assert '--no-deps --force-reinstall "$WHEEL"' in setup
    assert "apt-get install" in setup and "VOLVIS_AUTOGRADER_VENV" in setup
    assert "VOLVIS_AUTOGRADER_ROOT" in setup
    assert (f'autograder.bundle check --assignment {assignment} --secret "$HERE/course_secret"'
            in setup)
    assert "apt-get install -y bubblewrap" in setup
    assert "useradd --system --no-create-home --shell /usr/sbin/nologin volvis-sandbox" in setup
    assert 'chmod 600 "$HERE/course_secret"' in setup

    assert runner.startswith("#!/usr/bin/env bash\n")
    assert 'ROOT="${VOLVIS_AUTOGRADER_ROOT:-/autograder}"' in runner
    assert 'VENV="${VOLVIS_AUTOGRADER_VENV:-$ROOT/venv}"' in runner
    assert (f'autograder.bundle run --assignment {assignment} --root "$ROOT" '
            f'--secret "$HERE/course_secret"' in runner)
    assert "--allow-weak-sandbox" not in setup + runner and "--visible-only" not in runner
    assert "\r" not in setup + runner
    assert config["grading"]["hidden_cases"] is True
    assert config["grading"]["allow_weak_sandbox"] is False
    assert config["grading"]["secret_fingerprint"] == CourseSecret(TEST_SECRET).fingerprint
    assert "course secret" in readme
    for text in (setup, runner, readme, json.dumps(config)):
        assert TEST_SECRET not in text


def test_requirements_pin_the_installed_grading_closure(zip_path):
    """requirements.txt: ``name==x.y.z`` for volvis[grade] and everything below it, as installed."""
    from packaging.utils import canonicalize_name

    with zipfile.ZipFile(zip_path) as archive:
        pins = pins_of(archive.read("requirements.txt").decode())
        config = json.loads(archive.read("config.json"))
        setup = archive.read("setup.sh").decode()
    parsed = {}
    for line in pins:
        name, sep, pinned = line.partition("==")
        assert sep and name and pinned and not set(pinned) & set("<>=!~,; *"), line
        parsed[canonicalize_name(name)] = pinned
        assert version(name) == pinned, line
    assert list(parsed) == sorted(parsed), "pins are sorted by name"
    # the declared dependencies, and what they pull in (llvmlite comes with numba)
    assert {"numpy", "numba", "scipy", "nibabel", "tqdm", "packaging", "llvmlite"} <= set(parsed)
    assert "volvis" not in parsed  # the wheel in the zip is installed with --no-deps
    assert not [n for n in parsed if n.startswith(NOT_FOR_GRADING)], parsed
    assert {canonicalize_name(k): v for k, v in config["built_with"]["packages"].items()} == parsed
    # setup.sh refuses an interpreter older than the pins support (numpy drops old Pythons)
    import re

    floor = re.search(r">=\s*(\d+)\.(\d+)", distribution("numpy").metadata["Requires-Python"])
    needed = re.search(r"sys\.version_info >= \((\d+), (\d+)\)", setup)
    assert floor and needed
    assert tuple(map(int, needed.groups())) >= tuple(map(int, floor.groups()))


class _FakeDist:
    def __init__(self, name, version, requires=(), python=""):
        self.version = version
        self.requires = list(requires)
        self.metadata = {"Name": name, "Requires-Python": python}


def _fake_environment(monkeypatch, dists):
    import importlib.metadata

    from packaging.utils import canonicalize_name

    table = {canonicalize_name(d.metadata["Name"]): d for d in dists}

    def distribution(name):
        try:
            return table[canonicalize_name(name)]
        except KeyError:
            raise importlib.metadata.PackageNotFoundError(name) from None

    monkeypatch.setattr(importlib.metadata, "distribution", distribution)


def test_pinned_closure_follows_markers_extras_and_self_references(monkeypatch):
    _fake_environment(monkeypatch, [
        _FakeDist("alpha", "1.2.3", ["beta>=2", 'never; python_version < "3"',
                                     'gamma[fast]; extra == "speed"']),
        _FakeDist("Beta", "2.0.1", ["alpha", 'delta; extra == "fast"']),  # a cycle back to alpha
        _FakeDist("io_only", "9.9"),
        _FakeDist("plot", "3.0"),
        _FakeDist("gamma", "0.1", ['delta; extra == "fast"']),
        _FakeDist("delta", "4.5", python=">=3.9"),
    ])
    requires_dist = [
        "alpha>=1.0",
        'plot>=3; extra == "lessons"',
        'io_only; extra == "io"',
        'volvis[io]; extra == "grade"',
        'gamma[fast]; extra == "grade"',
        'pytest; extra == "test"',
    ]
    assert bundle.pinned_requirements(requires_dist) == [
        "alpha==1.2.3", "Beta==2.0.1", "delta==4.5", "gamma==0.1", "io_only==9.9"]
    assert bundle.pinned_requirements(requires_dist, extras=()) == ["alpha==1.2.3", "Beta==2.0.1"]
    assert bundle.pinned_requirements(requires_dist, extras=("lessons",)) == [
        "alpha==1.2.3", "Beta==2.0.1", "plot==3.0"]


def test_pinning_refuses_a_closure_it_cannot_see(monkeypatch):
    _fake_environment(monkeypatch, [_FakeDist("alpha", "1.0", ["missing>=1"]),
                                    _FakeDist("old", "0.5")])
    with pytest.raises(BundleError,
                       match=r"missing \(required by alpha: missing>=1\) is not installed"):
        bundle.pinned_requirements(["alpha"])
    with pytest.raises(BundleError, match=r"needs old>=1.0, but this environment has old 0.5"):
        bundle.pinned_requirements(["old>=1.0"])
    with pytest.raises(BundleError, match="cannot be read"):
        bundle.pinned_requirements(["alpha", "not a requirement!"], extras=())


#: Grades with every import outside the standard library and ``allowed`` refused, as in
#: an environment that holds nothing else.
_ONLY_THESE_IMPORTS = """
import importlib.abc, json, sys
ALLOWED = set(json.loads(sys.argv.pop(1))) | set(sys.stdlib_module_names)

class OnlyTheGradingClosure(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        top = name.partition(".")[0]
        if top not in ALLOWED and not top.startswith("__editable__"):
            print(f"refused import: {name}", file=sys.stderr)
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None

sys.meta_path.insert(0, OnlyTheGradingClosure())
from autograder.cli import grade_main
sys.exit(grade_main(sys.argv[1:]))
"""


@pytest.mark.slow
def test_grading_needs_only_the_pinned_closure(wheel, tmp_path):
    """Every example graded with imports restricted to the standard library and volvis[grade]'s
    closure: the correct solutions get full marks and the buggy ones get feedback, without
    matplotlib, pyvista or Jupyter (the figures of the feedback pages are left out)."""
    from importlib.metadata import packages_distributions

    from packaging.utils import canonicalize_name

    closure = set(bundle._closure(bundle._wheel_metadata(wheel)[2]))
    assert not [n for n in closure if n.startswith(NOT_FOR_GRADING)], closure
    allowed = {"volvis_ref", "autograder"} | {
        top for top, dists in packages_distributions().items()
        if any(canonicalize_name(d) in closure for d in dists)}
    assert {"numpy", "numba", "scipy", "llvmlite"} <= allowed and "matplotlib" not in allowed
    names = example_assignments()
    if not names:
        pytest.skip("examples/ has no example submissions yet")
    for name in names:
        files = sorted(p for p in (EXAMPLES / name).iterdir() if p.suffix in (".py", ".ipynb"))
        out = tmp_path / name
        done = subprocess.run(
            [sys.executable, "-c", _ONLY_THESE_IMPORTS, json.dumps(sorted(allowed)),
             *map(str, files), "--assignment", name, "--out", str(out), "--quiet",
             *(["--allow-weak-sandbox"] if WEAK else [])],
            capture_output=True, text=True, timeout=900, cwd=tmp_path)
        assert done.returncode == 0, (name, done.stderr[-3000:])
        for f in files:
            results = json.loads((out / f.stem / "results.json").read_text())
            assert results.get("tests"), (name, f.name, results.get("output"))
            assert (out / f.stem / "feedback.html").is_file()
            if f.stem == "correct":
                assert results["score"] == results["max_score"], (name, results["output"])
            if f.stem == "buggy":
                assert results["score"] < results["max_score"], (name, results["output"])


def test_no_secret_no_bundle_unless_visible_only(tmp_path, wheel, assignment, monkeypatch):
    monkeypatch.delenv(secret.VALUE_VARIABLE)
    with pytest.raises(BundleError, match="no course secret.*visible_only"):
        build(assignment, tmp_path / "a.zip", wheel=wheel)
    assert list(tmp_path.iterdir()) == []
    out = build(assignment, tmp_path / "v.zip", wheel=wheel, visible_only=True,
                allow_weak_sandbox=True)
    with zipfile.ZipFile(out) as archive:
        assert "course_secret" not in archive.namelist()
        runner = archive.read("run_autograder").decode()
        setup = archive.read("setup.sh").decode()
        config = json.loads(archive.read("config.json"))
    assert runner.rstrip().endswith('--root "$ROOT" --visible-only --allow-weak-sandbox')
    assert "check --assignment" in setup and "--visible-only --allow-weak-sandbox" in setup
    assert config["grading"]["hidden_cases"] is False and config["grading"]["secret"] is None
    # an explicit secret is carried, whatever the environment holds
    other = CourseSecret("x" * 40)
    built = build(assignment, tmp_path / "s.zip", wheel=wheel, secret=other)
    with zipfile.ZipFile(built) as archive:
        assert archive.read("course_secret") == b"x" * 40 + b"\n"


def test_scripts_are_executable_and_valid_bash(zip_path, tmp_path):
    with zipfile.ZipFile(zip_path) as archive:
        modes = {info.filename: info.external_attr >> 16 for info in archive.infolist()}
        archive.extractall(tmp_path)
    for script in ("setup.sh", "run_autograder"):
        assert stat.S_ISREG(modes[script]) and modes[script] & 0o111 == 0o111, script
        subprocess.run(["bash", "-n", str(tmp_path / script)], check=True)
    assert modes["config.json"] & 0o111 == 0
    if shutil.which("unzip"):
        unpacked = tmp_path / "unzip"
        subprocess.run(["unzip", "-q", str(zip_path), "-d", str(unpacked)], check=True)
        assert os.access(unpacked / "setup.sh", os.X_OK)
        assert os.access(unpacked / "run_autograder", os.X_OK)


def test_build_into_folder_and_deterministic(tmp_path, wheel, assignment, zip_path):
    out = build(assignment, tmp_path, wheel=wheel)
    assert out == tmp_path / f"{assignment}-autograder.zip"
    assert out.read_bytes() == zip_path.read_bytes()


def test_unknown_assignment_writes_nothing(tmp_path, wheel):
    with pytest.raises(ValueError,
                       match=r"^assignment: unknown assignment 'no-such-thing'; known: "):
        build("no-such-thing", tmp_path / "a.zip", wheel=wheel)
    with pytest.raises(ValueError, match="assignment: expected a non-empty"):
        build("", tmp_path / "a.zip", wheel=wheel)
    assert list(tmp_path.iterdir()) == []


def test_bad_wheel(tmp_path, assignment):
    with pytest.raises(BundleError, match="does not exist"):
        build(assignment, tmp_path / "a.zip", wheel=tmp_path / "missing.whl")
    other = tmp_path / "other-1.0-py3-none-any.whl"
    with zipfile.ZipFile(other, "w") as archive:
        archive.writestr("other-1.0.dist-info/METADATA",
                         "Metadata-Version: 2.1\nName: other\nVersion: 1.0\n")
    with pytest.raises(BundleError, match="is not a volvis wheel"):
        build(assignment, tmp_path / "a.zip", wheel=other)
    (tmp_path / "junk.whl").write_bytes(b"not a zip")
    with pytest.raises(BundleError, match="cannot read"):
        build(assignment, tmp_path / "a.zip", wheel=tmp_path / "junk.whl")
    assert not (tmp_path / "a.zip").exists()
    assert not list(tmp_path.glob(".a.zip*"))


# --- inside Gradescope: finding the submission, results.json in every case -------------


def test_find_submission(tmp_path):
    assert find_submission(tmp_path / "missing") is None
    assert find_submission(tmp_path) is None
    (tmp_path / "notes.txt").write_text("x")
    (tmp_path / ".hidden.ipynb").write_text("{}")
    (tmp_path / ".ipynb_checkpoints").mkdir()
    (tmp_path / ".ipynb_checkpoints" / "a-checkpoint.ipynb").write_text("{}")
    assert find_submission(tmp_path) is None
    (tmp_path / "b.py").write_text("")
    assert find_submission(tmp_path) == tmp_path / "b.py"
    (tmp_path / "a.py").write_text("")
    assert find_submission(tmp_path) == tmp_path / "a.py"
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "lesson.ipynb").write_text("{}")
    assert find_submission(tmp_path) == tmp_path / "sub" / "lesson.ipynb"  # a notebook wins
    (tmp_path / "z.ipynb").write_text("{}")
    assert find_submission(tmp_path) == tmp_path / "z.ipynb"  # shallowest first


def test_run_without_submission_writes_zero_score(tmp_path, monkeypatch):
    monkeypatch.setenv("VOLVIS_AUTOGRADER_ROOT", str(tmp_path))
    assert run("anything") == 0
    results = json.loads((tmp_path / "results" / "results.json").read_text())
    assert results["score"] == 0 and "No .ipynb or .py file" in results["output"]


def test_run_grader_failure_still_writes_results(tmp_path, monkeypatch):
    (tmp_path / "submission").mkdir()
    (tmp_path / "submission" / "hw.py").write_text("x = 1\n")

    def broken(submission, assignment, out_dir, options):
        raise RuntimeError("boom")

    monkeypatch.setattr(bundle, "_grade", broken)
    assert run("anything", root=tmp_path, visible_only=True) == 0
    results = json.loads((tmp_path / "results" / "results.json").read_text())
    assert results["score"] == 0
    assert "RuntimeError: boom" in results["output"] and "hw.py" in results["output"]


def test_run_copies_the_graders_results(tmp_path, monkeypatch):
    (tmp_path / "submission").mkdir()
    (tmp_path / "submission" / "hw.ipynb").write_text("{}")
    seen = {}

    def fake(submission, assignment, out_dir, options):
        seen.update(submission=submission, assignment=assignment, options=options)
        (out_dir / submission.stem).mkdir(parents=True)
        (out_dir / submission.stem / "results.json").write_text(
            json.dumps({"score": 7.5, "tests": []}))

    monkeypatch.setattr(bundle, "_grade", fake)
    key = tmp_path / "source" / "course_secret"
    assert run("grids", root=tmp_path, secret_file=key) == 0
    assert seen == {"submission": tmp_path / "submission" / "hw.ipynb", "assignment": "grids",
                    "options": ["--secret", str(key)]}
    assert json.loads((tmp_path / "results" / "results.json").read_text())["score"] == 7.5
    # on Gradescope: the student's id chooses the variant of the hidden cases
    (tmp_path / "submission_metadata.json").write_text(json.dumps(
        {"users": [{"email": "a@b.edu", "id": 4242, "name": "A"}], "assignment": {}}))
    assert run("grids", root=tmp_path, secret_file=key, allow_weak_sandbox=True) == 0
    assert seen["options"] == ["--secret", str(key), "--allow-weak-sandbox", "--identity", "4242"]
    # a bundle that grades hidden cases without a secret file is a grader failure
    assert run("grids", root=tmp_path) == 0
    results = json.loads((tmp_path / "results" / "results.json").read_text())
    assert "no course secret file" in results["output"]


@pytest.mark.parametrize("metadata, identity", [
    ({"users": [{"id": 17, "email": "x@y"}]}, "17"),
    ({"users": [{"email": "x@y.edu"}]}, "x@y.edu"),
    ({"users": [{"id": "", "email": " "}]}, None),
    ({"users": []}, None),
    ({"users": [{"id": True}]}, None),
    ([1, 2], None),
    ("not json", None),
    (None, None),
])
def test_gradescope_identity(tmp_path, metadata, identity):
    if metadata is not None:
        text = metadata if isinstance(metadata, str) else json.dumps(metadata)
        (tmp_path / "submission_metadata.json").write_text(text)
    assert bundle.gradescope_identity(tmp_path) == identity


def test_check_grades_an_empty_submission(monkeypatch, capsys, tmp_path):
    seen = []

    def fake(submission, assignment, out_dir, options):
        seen.append((submission.read_text().startswith("#"), assignment, options))
        (out_dir / submission.stem).mkdir(parents=True)
        (out_dir / submission.stem / "results.json").write_text(
            json.dumps({"score": 0.0, "tests": []}))

    monkeypatch.setattr(bundle, "_grade", fake)
    monkeypatch.setattr(sandbox, "available_mode", lambda mode="auto": "bwrap")
    key = secret.create(tmp_path / "course_secret")
    assert bundle.check("grids", secret_file=key) == 0
    assert seen == [(True, "grids", ["--secret", str(key)])]
    out = capsys.readouterr().out
    assert "grids grades" in out and "sandbox bwrap" in out
    assert bundle.check("no-such", secret_file=key) == 1
    assert "unknown assignment 'no-such'" in capsys.readouterr().err
    monkeypatch.setattr(bundle, "_grade", lambda submission, assignment, out_dir, options: None)
    assert bundle.check("grids", secret_file=key) == 1


def test_check_fails_where_hidden_cases_would_be_refused(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(bundle, "_grade", lambda *a: pytest.fail("graded"))
    key = secret.create(tmp_path / "course_secret")
    monkeypatch.setattr(sandbox, "available_mode", lambda mode="auto": "rlimits")
    assert bundle.check("grids", secret_file=key) == 1
    assert "hidden cases refused" in capsys.readouterr().err
    os.chmod(key, 0o644)
    monkeypatch.setattr(sandbox, "available_mode", lambda mode="auto": "bwrap")
    assert bundle.check("grids", secret_file=key) == 1
    assert "too open" in capsys.readouterr().err
    assert bundle.check("grids") == 1
    assert "no course secret file" in capsys.readouterr().err


# --- end to end: unzip, setup.sh into a fresh venv, run_autograder per example ------------


def _grade_directly(submission: Path, assignment: str, out: Path) -> dict:
    grader = Path(sys.executable).with_name("volvis-grade")
    command = [str(grader)] if grader.exists() else [sys.executable, "-m", "autograder.cli"]
    subprocess.run([*command, str(submission), "--assignment", assignment, "--out", str(out),
                    "--quiet", *(["--allow-weak-sandbox"] if WEAK else [])],
                   check=False, capture_output=True, text=True, timeout=600)
    found = bundle._find_results(out, submission)
    assert found is not None, f"volvis-grade wrote no results.json for {submission}"
    return json.loads(found.read_text())


def fresh_venv_with_our_dependencies(venv: Path) -> str:
    """A new venv holding this environment's installed packages, but not its volvis.

    The packages are hard links into the venv's own site-packages (instant, no
    network, no extra disk) rather than a ``--system-site-packages`` view or a
    ``.pth`` to this environment: the bwrap sandbox mounts only the grading
    interpreter's own prefixes, as on Gradescope where everything is installed
    into ``/autograder/venv``, so the dependencies must live inside the venv.
    The editable volvis install is left out, so ``setup.sh`` must install the
    wheel from the zip.
    """
    import sysconfig

    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    site = subprocess.run([str(venv / "bin" / "python"), "-c",
                           "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          check=True, capture_output=True, text=True).stdout.strip()
    ours = sysconfig.get_paths()["purelib"]
    shutil.rmtree(site)
    try:
        shutil.copytree(ours, site, symlinks=True, copy_function=os.link,
                        ignore=shutil.ignore_patterns("__editable__*", "volvis-*.dist-info",
                                                      "volvis.egg-link", "_volvis*.pth"))
    except (OSError, shutil.Error) as error:
        pytest.skip(f"cannot hard-link {ours} into {site}: {error}")
    return site


@pytest.fixture
def traversable_tmp():
    """A folder every user may traverse, as ``/autograder`` on Gradescope.

    The sandbox's unprivileged user must reach the grading interpreter's
    venv, and pytest's own temporary folders are private to their owner.
    """
    path = Path(tempfile.mkdtemp(prefix="volvis-bundle-e2e-"))
    os.chmod(path, 0o755)
    yield path
    shutil.rmtree(path, ignore_errors=True)


@pytest.mark.slow
@pytest.mark.parametrize("name", example_assignments() or ["(no examples yet)"])
def test_bundle_end_to_end(name, tmp_path, wheel, traversable_tmp):
    if name == "(no examples yet)":
        pytest.skip("examples/ has no example submissions yet")
    submissions = sorted(p for p in (EXAMPLES / name).iterdir() if p.suffix in (".py", ".ipynb"))
    root = tmp_path / "autograder"
    source = root / "source"
    source.mkdir(parents=True)
    zip_file = build(name, tmp_path / "autograder.zip", wheel=wheel, allow_weak_sandbox=WEAK)
    subprocess.run(["unzip", "-q", str(zip_file), "-d", str(source)], check=True)

    venv = traversable_tmp / "venv"
    site = fresh_venv_with_our_dependencies(venv)
    venv_python = venv / "bin" / "python"
    env = {**os.environ, "VOLVIS_AUTOGRADER_ROOT": str(root), "VOLVIS_AUTOGRADER_VENV": str(venv),
           "PIP_NO_INDEX": "1"}  # everything must already be there or in the zip
    env.pop("PYTHONPATH", None)
    setup = subprocess.run(["bash", str(source / "setup.sh")], cwd=source, env=env,
                           capture_output=True, text=True, timeout=600)
    assert setup.returncode == 0, setup.stdout[-3000:] + setup.stderr[-3000:]
    assert f"volvis bundle check: {name} grades" in setup.stdout
    where = subprocess.run([str(venv_python), "-c",
                            "import autograder; print(autograder.__file__)"],
                           cwd=tmp_path, env=env, check=True, capture_output=True,
                           text=True).stdout.strip()
    assert where.startswith(site), f"the venv imports autograder from {where}, not from the wheel"

    scores = {}
    for submission in submissions:
        shutil.rmtree(root / "submission", ignore_errors=True)
        shutil.rmtree(root / "results", ignore_errors=True)
        (root / "submission").mkdir()
        shutil.copy(submission, root / "submission" / submission.name)
        done = subprocess.run([str(source / "run_autograder")], cwd=root, env=env,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-3000:]
        results = json.loads((root / "results" / "results.json").read_text())
        direct = _grade_directly(submission, name, tmp_path / "direct" / submission.stem)
        assert results["score"] == direct["score"], (submission.name, results.get("output"),
                                                     direct.get("output"))
        per_test = [(t.get("name"), t.get("score")) for t in results.get("tests", [])]
        assert per_test == [(t.get("name"), t.get("score")) for t in direct.get("tests", [])]
        assert results.get("tests"), f"{submission.name}: no tests graded: {results.get('output')}"
        assert results["extra_data"]["hidden_cases"] == "graded"
        assert results["extra_data"]["sandbox_mode"] == sandbox.available_mode()
        assert TEST_SECRET not in json.dumps(results)
        scores[submission.stem] = results["score"]
    if {"correct", "buggy"} <= set(scores):
        assert scores["correct"] > scores["buggy"], scores
