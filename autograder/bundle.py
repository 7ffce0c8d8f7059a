"""The Gradescope autograder bundle (``volvis-grade bundle``).

:func:`build` writes a zip to upload as a Gradescope "autograder": Gradescope
unpacks it into ``/autograder/source``, runs ``setup.sh`` there once (as root, on
Ubuntu, with network) to build its image, then runs ``run_autograder`` for every
submission (as root, without network). The zip holds:

``setup.sh``
    installs bubblewrap (so the strong ``bwrap`` sandbox works), adds the
    unprivileged system user ``volvis-sandbox`` (a marker that the image was
    prepared for sandboxing), makes a virtual environment
    (``/autograder/venv``), installs the Python dependencies from PyPI
    (``requirements.txt``) and then the volvis wheel that is inside the zip, so
    the graded code is exactly the instructor's; finally it checks that the
    installation grades, in which sandbox (:func:`check`): a bundle with
    hidden cases fails to install where only the weak sandbox works, unless it
    was built with ``--allow-weak-sandbox``.
``run_autograder``
    runs :func:`run`: it finds the submission (the first ``.ipynb``, else the
    first ``.py``, in ``/autograder/submission/``), grades it with
    ``volvis-grade`` (the same code path and therefore the same score as on the
    instructor's machine) in mode ``auto``, as the variant of the student's
    Gradescope id (``users[0].id``, else the email, in
    ``/autograder/submission_metadata.json``; else the file stem), and writes
    ``/autograder/results/results.json``, in every case.
``course_secret``
    the course secret the hidden cases are generated from (mode 0600; absent
    from a ``--visible-only`` bundle). It never enters the wheel, and the
    sandbox does not see it.
``volvis-<version>-py3-none-any.whl``, ``requirements.txt``
    the package, and the exact versions (``name==x.y.z``) of every
    distribution ``volvis[grade]`` needs, directly or not, as installed in the
    environment that built the bundle (:func:`pinned_requirements`): the
    grading closure, without plotting or Jupyter, so Gradescope grades with
    the versions the instructor tested with.
``config.json``, ``README.md``
    what was bundled and how, for the instructor (the declared ranges, the
    pins, the secret's fingerprint, never the secret).

Environment variables (both scripts read them, so the bundle can be tried in
an empty folder):

``VOLVIS_AUTOGRADER_ROOT``
    replaces ``/autograder`` (``submission/``, ``results/``, ``venv/`` live there).
``VOLVIS_AUTOGRADER_VENV``
    the virtual environment to install into and to grade with. When it is set,
    ``setup.sh`` does not touch the system (no ``apt-get``): it uses that
    environment (creating it with ``python3 -m venv`` if it does not exist)
    and installs only what is missing there. Unset, it behaves as on Gradescope.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from autograder._files import new_file_mode
from autograder.secret import FROM_ENVIRONMENT as _FROM_ENVIRONMENT

__all__ = ["BundleError", "build", "build_wheel", "check", "find_submission", "run",
           "gradescope_identity", "pinned_requirements"]

ROOT_VARIABLE = "VOLVIS_AUTOGRADER_ROOT"
VENV_VARIABLE = "VOLVIS_AUTOGRADER_VENV"
DEFAULT_ROOT = "/autograder"
DISTRIBUTION = "volvis"
SECRET_FILE = "course_secret"
SANDBOX_USER = "volvis-sandbox"
#: The extra of volvis a bundle installs: what grading needs, no plotting, no Jupyter.
GRADE_EXTRA = "grade"
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
_SKIP_DIRS = {"__pycache__", ".ipynb_checkpoints", ".git", ".hypothesis", ".pytest_cache"}


class BundleError(RuntimeError):
    """The bundle cannot be built (unknown assignment, no source checkout, wheel build failed)."""


# --- the assignment ----------------------------------------------------------


def _assignment_summary(assignment: str) -> dict:
    """Check that ``assignment`` is known to the registry; its tasks and points for config.json."""
    from autograder.assignments import assignment_names, get_assignment

    if not isinstance(assignment, str) or not assignment.strip():
        raise ValueError(f"assignment: expected a non-empty assignment name, got {assignment!r}")
    known = assignment_names()
    if assignment not in known:
        raise ValueError(f"assignment: unknown assignment {assignment!r}; "
                         f"known: {', '.join(known)}")
    spec = get_assignment(assignment)
    return {
        "name": spec.name,
        "title": spec.title,
        "max_score": spec.max_score,
        "tasks": [{"name": task.name, "signature": task.signature, "points": task.points}
                  for task in spec.tasks],
    }


# --- the wheel ---------------------------------------------------------------


def source_root() -> Path:
    """The repository root that holds the imported ``autograder`` package.

    Raises
    ------
    BundleError
        If ``autograder`` is not imported from a source checkout (a folder
        whose ``pyproject.toml`` names the ``volvis`` distribution).
    """
    package = Path(__file__).resolve().parent
    root = package.parent
    pyproject = root / "pyproject.toml"
    try:
        text = pyproject.read_text(encoding="utf-8")
    except OSError:
        text = ""
    if f'name = "{DISTRIBUTION}"' not in text or not (root / "volvis_ref").is_dir():
        raise BundleError(
            f"cannot build the volvis wheel: the autograder package is imported from {package}, "
            f"which is not inside a volvis source checkout (no pyproject.toml naming "
            f"{DISTRIBUTION!r} in {root}). "
            "Run from a clone of the repository (pip install -e .), or pass a wheel you built "
            "(build(..., wheel=PATH))."
        )
    return root


def _build_requirements_met(root: Path) -> bool:
    """Whether the current environment satisfies ``[build-system] requires``.

    Then the wheel builds without an isolated build environment.
    """
    try:
        from importlib.metadata import PackageNotFoundError, version

        import tomllib
        from packaging.requirements import Requirement
    except ImportError:
        return False
    try:
        requires = tomllib.loads(
            (root / "pyproject.toml").read_text(encoding="utf-8"))["build-system"]["requires"]
        for text in requires:
            requirement = Requirement(text)
            if requirement.marker is not None and not requirement.marker.evaluate():
                continue
            if not requirement.specifier.contains(version(requirement.name), prereleases=True):
                return False
    except (KeyError, ValueError, PackageNotFoundError):
        return False
    return True


def _copy_sources(root: Path, dest: Path) -> None:
    """The files a wheel is built from: top-level files and top-level packages (no build debris)."""
    dest.mkdir(parents=True)
    ignore = shutil.ignore_patterns(*_SKIP_DIRS, "*.pyc", "*.nbi", "*.nbc", "*.egg-info")
    for entry in sorted(root.iterdir()):
        if entry.name.startswith(".") or entry.name.endswith(".egg-info"):
            continue
        if entry.is_file():
            shutil.copy2(entry, dest / entry.name)
        elif entry.is_dir() and (entry / "__init__.py").is_file():
            shutil.copytree(entry, dest / entry.name, ignore=ignore)


def build_wheel(dest: Path) -> Path:
    """Build the volvis wheel from the source checkout into the folder ``dest``.

    The sources are copied to a temporary folder first, so the checkout gets no
    ``build/`` or ``*.egg-info`` and parallel builds do not collide. The build
    runs ``pip wheel --no-deps --no-build-isolation`` when this environment
    has the build requirements of ``pyproject.toml``; otherwise pip builds in
    an isolated environment (which needs the package index for setuptools).

    Returns
    -------
    pathlib.Path
        The wheel in ``dest``.
    """
    root = source_root()
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="volvis-wheel-") as tmp:
        src = Path(tmp) / "src"
        out = Path(tmp) / "dist"
        _copy_sources(root, src)
        command = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-input",
                   "--disable-pip-version-check", "--wheel-dir", str(out), str(src)]
        if _build_requirements_met(root):
            command.insert(5, "--no-build-isolation")
        done = subprocess.run(command, capture_output=True, text=True,
                              env={**os.environ, "PIP_NO_INPUT": "1"})
        wheels = sorted(out.glob(f"{DISTRIBUTION}-*.whl"))
        if done.returncode != 0 or len(wheels) != 1:
            tail = "\n".join((done.stdout + done.stderr).strip().splitlines()[-25:])
            raise BundleError(f"building the volvis wheel failed ({shlex.join(command)}):\n{tail}")
        target = dest / wheels[0].name
        shutil.copyfile(wheels[0], target)
    return target


def _wheel_metadata(wheel: Path) -> tuple[str, str, list[str]]:
    """(version, Requires-Python, every Requires-Dist, extras' included) of a wheel's METADATA."""
    from email.parser import HeaderParser

    try:
        with zipfile.ZipFile(wheel) as archive:
            names = [n for n in archive.namelist() if n.endswith(".dist-info/METADATA")]
            if len(names) != 1:
                raise BundleError(f"wheel: {wheel} has no single *.dist-info/METADATA")
            metadata = HeaderParser().parsestr(archive.read(names[0]).decode("utf-8"))
    except (OSError, zipfile.BadZipFile) as error:
        raise BundleError(f"wheel: cannot read {wheel}: {error}") from None
    if metadata.get("Name", "").lower() != DISTRIBUTION:
        raise BundleError(f"wheel: {wheel} is not a {DISTRIBUTION} wheel "
                          f"(Name: {metadata.get('Name')!r})")
    return (metadata["Version"], metadata.get("Requires-Python", ""),
            list(metadata.get_all("Requires-Dist") or []))


# --- the pinned grading closure ----------------------------------------------


def _packaging():
    try:
        from packaging.markers import UndefinedEnvironmentName
        from packaging.requirements import InvalidRequirement, Requirement
        from packaging.utils import canonicalize_name
    except ImportError:
        raise BundleError("building a bundle needs the 'packaging' distribution to read and pin "
                          f"requirements: pip install \"volvis[{GRADE_EXTRA}]\"") from None
    return Requirement, InvalidRequirement, UndefinedEnvironmentName, canonicalize_name


def _applies(requirement, extras) -> bool:
    """Whether a requirement's marker holds here, for the base or one of ``extras``."""
    if requirement.marker is None:
        return True
    return any(requirement.marker.evaluate({"extra": extra}) for extra in ("", *sorted(extras)))


def _declared(requires_dist: list[str], extras=(GRADE_EXTRA,)) -> list[str]:
    """The wheel's requirements (ranges, as written) that ``volvis[extras]`` installs here."""
    Requirement, InvalidRequirement, UndefinedEnvironmentName, canonicalize_name = _packaging()
    out = []
    for text in requires_dist:
        try:
            requirement = Requirement(text)
            keep = _applies(requirement, set(extras))
        except (InvalidRequirement, UndefinedEnvironmentName) as error:
            raise BundleError(f"wheel: cannot read the requirement {text!r}: {error}") from None
        if keep and canonicalize_name(requirement.name) != DISTRIBUTION:
            out.append(str(requirement).split(";")[0].strip())
    return out


def _closure(requires_dist: list[str], extras=(GRADE_EXTRA,)) -> dict[str, tuple[str, str, str]]:
    """Every distribution ``volvis[extras]`` needs, directly or not, as installed here.

    Returns ``{canonical name: (name, version, Requires-Python)}``. The walk follows
    each installed distribution's own Requires-Dist with the markers of this
    interpreter and the extras asked for, and visits each (name, extras) once, so
    cycles end. It reads installed metadata only (a few kilobytes per distribution).
    """
    from importlib.metadata import PackageNotFoundError, distribution

    Requirement, InvalidRequirement, UndefinedEnvironmentName, canonicalize_name = _packaging()
    found: dict[str, tuple[str, str, str]] = {}
    seen: set = set()
    own_extras = set(extras)
    pending = [(text, frozenset(extras), DISTRIBUTION) for text in requires_dist]
    while pending:
        text, active, parent = pending.pop()
        try:
            requirement = Requirement(text)
            if not _applies(requirement, active):
                continue
        except (InvalidRequirement, UndefinedEnvironmentName) as error:
            raise BundleError(f"cannot pin the grading requirements: {parent} declares "
                              f"{text!r}, which cannot be read ({error})") from None
        name = canonicalize_name(requirement.name)
        if name == DISTRIBUTION:  # volvis[other] inside an extra: that extra of the wheel
            new = set(requirement.extras) - own_extras
            own_extras.update(new)
            pending.extend((t, frozenset(new), DISTRIBUTION) for t in requires_dist if new)
            continue
        key = (name, frozenset(requirement.extras))
        if key in seen:
            continue
        seen.add(key)
        try:
            dist = distribution(requirement.name)
        except PackageNotFoundError:
            raise BundleError(
                f"cannot pin the grading requirements: {requirement.name} (required by {parent}: "
                f"{text.split(';')[0].strip()}) is not installed in this environment "
                f"({sys.prefix}); "
                f"build the bundle where volvis[{GRADE_EXTRA}] is installed "
                f"(pip install -e \".[{GRADE_EXTRA}]\")") from None
        version = dist.version
        if not requirement.specifier.contains(version, prereleases=True):
            raise BundleError(
                f"cannot pin the grading requirements: {parent} needs {requirement}, but this "
                f"environment has {requirement.name} {version}")
        found[name] = (dist.metadata["Name"] or requirement.name, version,
                       dist.metadata.get("Requires-Python") or "")
        pending.extend((t, frozenset(requirement.extras), found[name][0])
                       for t in dist.requires or [])
    return dict(sorted(found.items()))


def pinned_requirements(requires_dist: list[str], extras=(GRADE_EXTRA,)) -> list[str]:
    """``name==version`` for every distribution ``volvis[extras]`` needs, as installed here.

    Parameters
    ----------
    requires_dist : list of str
        The Requires-Dist lines of the volvis wheel being bundled (all of them,
        extras' included).
    extras : sequence of str
        The extras whose closure is pinned (default: ``grade``).

    Returns
    -------
    list of str
        Exact pins, sorted by canonical name: the requirements.txt of a bundle.

    Raises
    ------
    BundleError
        When a distribution of the closure is not installed in this environment
        or its installed version does not satisfy what requires it.
    """
    return [f"{name}=={version}" for name, version, _ in _closure(requires_dist, extras).values()]


# --- the scripts -------------------------------------------------------------


_SETUP_SH = """\
#!/usr/bin/env bash
# Gradescope runs this once, as root, while it builds the autograder image
# (Ubuntu, network available), from the folder the zip was unpacked into.
#
# VOLVIS_AUTOGRADER_VENV=/path/venv  install into that environment instead (it is
#                                    created with python3 -m venv if missing); the
#                                    system is left alone (no apt-get).
# VOLVIS_AUTOGRADER_ROOT=/path       replaces /autograder.
set -euo pipefail
HERE="$(cd "$(dirname "${{BASH_SOURCE[0]}}")" && pwd)"
ROOT="${{VOLVIS_AUTOGRADER_ROOT:-/autograder}}"
WHEEL="$HERE/{wheel}"

if [ -n "${{VOLVIS_AUTOGRADER_VENV:-}}" ]; then
    VENV="$VOLVIS_AUTOGRADER_VENV"
    if [ ! -x "$VENV/bin/python" ]; then
        python3 -m venv "$VENV"
    fi
else
    VENV="$ROOT/venv"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update
    apt-get install -y --no-install-recommends python3 python3-venv python3-pip
    # the strong sandbox (bwrap); without it hidden cases are refused
    apt-get install -y bubblewrap
    id -u {sandbox_user} >/dev/null 2>&1 \\
        || useradd --system --no-create-home --shell /usr/sbin/nologin {sandbox_user}
    python3 -m venv "$VENV"
    "$VENV/bin/python" -m pip install --no-input --disable-pip-version-check --upgrade pip
    # the build tool a venv may come with (Python < 3.12): grading does not use it, and
    # requirements.txt puts it back if it is ever pinned
    "$VENV/bin/python" -m pip uninstall --no-input --disable-pip-version-check -y -q setuptools \\
        || true
fi
PY="$VENV/bin/python"
if [ -f "$HERE/{secret_file}" ]; then
    chmod 600 "$HERE/{secret_file}"  # readable by the grader only
fi

"$PY" -c 'import sys; sys.exit(0 if sys.version_info >= {python_min} else
    "the pinned requirements of this bundle need Python >= {python_min_text}, found "
    + sys.version.split()[0])'
"$PY" -m pip install --no-input --disable-pip-version-check -r "$HERE/requirements.txt"
"$PY" -m pip install --no-input --disable-pip-version-check --no-deps --force-reinstall "$WHEEL"
export MPLBACKEND=Agg PYVISTA_OFF_SCREEN=true
"$PY" -m autograder.bundle check --assignment {assignment} {grading}
"""

_RUN_AUTOGRADER = """\
#!/usr/bin/env bash
# Gradescope runs this for every submission, as root, without network. It grades
# the first .ipynb (else .py) in $ROOT/submission/ with volvis-grade and writes
# $ROOT/results/results.json (ROOT: $VOLVIS_AUTOGRADER_ROOT or /autograder).
set -uo pipefail
HERE="$(cd "$(dirname "${{BASH_SOURCE[0]}}")" && pwd)"
ROOT="${{VOLVIS_AUTOGRADER_ROOT:-/autograder}}"
VENV="${{VOLVIS_AUTOGRADER_VENV:-$ROOT/venv}}"
export MPLBACKEND=Agg PYVISTA_OFF_SCREEN=true
exec "$VENV/bin/python" -m autograder.bundle run --assignment {assignment} --root "$ROOT" {grading}
"""

_README = """\
# Gradescope autograder for `{assignment}`

Built by `volvis-grade bundle --assignment {assignment}` from volvis {version}.

## Upload

1. Gradescope: create a "Programming Assignment", then *Configure Autograder*.
2. Base image: one whose `python3` is Python {python_min_text} or newer, the oldest that every
   pinned version supports (Ubuntu 24.04 has 3.12, Ubuntu 22.04 has 3.10); `setup.sh`
   installs `python3`, `python3-venv`, `python3-pip` and `bubblewrap` with apt.
3. Upload this zip and press *Update Autograder*. `setup.sh` installs `requirements.txt`
   from PyPI into `/autograder/venv` and then the volvis wheel from the zip. The
   requirements are `volvis[grade]` (no plotting, no Jupyter) pinned to the exact versions
   this bundle was built and tested with (`name==x.y.z`); rebuild the bundle to move them.
4. Students submit their notebook (`.ipynb`) or script (`.py`). The first `.ipynb`
   (else the first `.py`) is graded, exactly as `volvis-grade FILE --assignment {assignment}`
   grades it on your machine.

## Try it locally

```bash
mkdir -p /tmp/ag/source /tmp/ag/submission && unzip -d /tmp/ag/source autograder.zip
python3 -m venv --system-site-packages /tmp/ag/venv   # or any venv with the dependencies
VOLVIS_AUTOGRADER_ROOT=/tmp/ag VOLVIS_AUTOGRADER_VENV=/tmp/ag/venv bash /tmp/ag/source/setup.sh
cp my_submission.ipynb /tmp/ag/submission/
VOLVIS_AUTOGRADER_ROOT=/tmp/ag VOLVIS_AUTOGRADER_VENV=/tmp/ag/venv /tmp/ag/source/run_autograder
cat /tmp/ag/results/results.json
```

`config.json` records the assignment, its tasks, the declared requirements and the
pinned versions this bundle was built with.

## Hidden cases and the course secret

{secret_text}

Do not share this zip: it holds the course secret.
"""

_SECRET_TEXT = """\
The zip holds the course secret (`course_secret`, fingerprint `{fingerprint}`). Every
student gets their own variant of the hidden cases, drawn from the secret and their
Gradescope user id; `volvis-grade FILE --assignment {assignment} --secret SECRET
--identity ID` reproduces a student's grade on your machine. Grading runs in the `bwrap`
sandbox, in which submissions cannot see the secret; {weak}"""

_VISIBLE_ONLY_TEXT = """\
This bundle was built with `--visible-only`: it holds no course secret and grades the
visible cases only (every result says so)."""



def _python_min(requires_python: str) -> tuple[int, int]:
    for part in requires_python.split(","):
        part = part.strip()
        if part.startswith(">="):
            numbers = part[2:].strip().split(".")
            try:
                return int(numbers[0]), int(numbers[1]) if len(numbers) > 1 else 0
            except ValueError:
                break
    return (3, 10)


def _built_with(closure: dict[str, tuple[str, str, str]]) -> dict:
    return {"python": platform.python_version(), "platform": platform.platform(),
            "packages": {name: version for name, version, _ in closure.values()}}


def _add(archive: zipfile.ZipFile, name: str, data: bytes, *, executable: bool = False,
         mode: int | None = None) -> None:
    info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.create_system = 3  # unix, so the permission bits below are honoured by unzip
    if mode is None:
        mode = 0o755 if executable else 0o644
    info.external_attr = ((0o100000 | mode) & 0xFFFF) << 16
    archive.writestr(info, data)


def _grading_options(*, visible_only: bool, allow_weak_sandbox: bool,
                     secret_path: str) -> list[str]:
    """The ``volvis-grade`` options of a bundle's scripts (shell-quoted by the caller)."""
    options = ["--visible-only"] if visible_only else ["--secret", secret_path]
    return options + (["--allow-weak-sandbox"] if allow_weak_sandbox else [])


def build(assignment: str, output: Path, *, wheel: Path | None = None,
          secret=_FROM_ENVIRONMENT, visible_only: bool = False,
          allow_weak_sandbox: bool = False) -> Path:
    """Write the Gradescope autograder zip for one assignment.

    Parameters
    ----------
    assignment : str
        An assignment name known to ``autograder.assignments``.
    output : pathlib.Path
        The zip to write (its folder is created), or an existing folder to
        write ``<assignment>-autograder.zip`` into. An existing file is replaced
        only when the new zip is complete.
    wheel : pathlib.Path, optional
        A volvis wheel to ship. By default one is built from the source
        checkout the ``autograder`` package is imported from
        (:func:`build_wheel`).
    secret : CourseSecret, path, str or bytes
        The course secret to carry (as ``course_secret``, mode 0600); by
        default the one in the environment (:func:`autograder.secret.from_environment`).
    visible_only : bool
        Build a bundle without a secret that grades the visible cases only.
    allow_weak_sandbox : bool
        Let the bundle grade hidden cases where bubblewrap does not work in
        Gradescope's image (a submission could then read the secret). Without
        it such an image fails ``setup.sh`` with the reason.

    Returns
    -------
    pathlib.Path
        The zip written.

    Raises
    ------
    ValueError
        If ``assignment`` is unknown.
    BundleError
        If there is no course secret (and not ``visible_only``), no source
        checkout to build the wheel from, the build fails, or ``wheel`` is not
        a volvis wheel.
    """
    from autograder import secret as course_secret

    summary = _assignment_summary(assignment)
    key = None
    if not visible_only:
        key = course_secret.resolve(secret)
        if key is None:
            raise BundleError(
                f"no course secret to put in the bundle: pass secret= (volvis-grade bundle "
                f"--secret FILE) or set {course_secret.FILE_VARIABLE}, or build with "
                f"visible_only=True (--visible-only) to grade the visible cases only")
    output = Path(output)
    if output.is_dir():
        output = output / f"{assignment}-autograder.zip"
    output.parent.mkdir(parents=True, exist_ok=True)

    with tempfile.TemporaryDirectory(prefix="volvis-bundle-") as tmp:
        if wheel is None:
            wheel = build_wheel(Path(tmp))
        wheel = Path(wheel)
        if not wheel.is_file():
            raise BundleError(f"wheel: {wheel} does not exist")
        version, requires_python, requires_dist = _wheel_metadata(wheel)
        requires = _declared(requires_dist)
        closure = _closure(requires_dist)
        pins = [f"{name}=={pinned}" for name, pinned, _ in closure.values()]
        # the pins install only where every pinned version does (numpy drops old Pythons)
        python_min = max([_python_min(requires_python)]
                         + [_python_min(floor) for *_, floor in closure.values() if ">=" in floor])
        python_min_text = ".".join(map(str, python_min))
        wheel_bytes = wheel.read_bytes()
        name = shlex.quote(assignment)
        options = _grading_options(visible_only=visible_only, allow_weak_sandbox=allow_weak_sandbox,
                                   secret_path="@SECRET@")
        grading = " ".join(shlex.quote(o) for o in options).replace(
            "@SECRET@", f'"$HERE/{SECRET_FILE}"')
        if key is None:
            secret_text = _VISIBLE_ONLY_TEXT
        else:
            weak = ("where bubblewrap does not work the bundle still grades (built with "
                    "`--allow-weak-sandbox`)." if allow_weak_sandbox else
                    "where bubblewrap does not work `setup.sh` fails and says so (build with "
                    "`--allow-weak-sandbox` to accept the risk).")
            secret_text = _SECRET_TEXT.format(fingerprint=key.fingerprint, assignment=assignment,
                                              weak=weak)

        config = {
            "assignment": summary,
            "volvis_version": version,
            "wheel": {"file": wheel.name, "sha256": hashlib.sha256(wheel_bytes).hexdigest()},
            "requires_python": requires_python,
            "extra": GRADE_EXTRA,
            "requirements": requires,
            "pinned": pins,
            "built_with": _built_with(closure),
            "environment": {
                ROOT_VARIABLE: f"replaces {DEFAULT_ROOT} (default {DEFAULT_ROOT})",
                VENV_VARIABLE: f"virtual environment to install into and grade with "
                               f"(default {DEFAULT_ROOT}/venv)",
            },
            "entry_points": {"setup": "setup.sh", "run": "run_autograder"},
            "grading": {
                "hidden_cases": key is not None,
                "secret": SECRET_FILE if key is not None else None,
                "secret_fingerprint": key.fingerprint if key is not None else None,
                "sandbox": "auto" + (" (weak sandbox allowed)" if allow_weak_sandbox else ""),
                "allow_weak_sandbox": bool(allow_weak_sandbox),
                "identity": "users[0].id (else email) of /autograder/submission_metadata.json, "
                            "else the submission's file stem",
            },
        }
        files = {
            "README.md": _README.format(assignment=assignment, version=version,
                                        python_min_text=python_min_text, secret_text=secret_text),
            "config.json": json.dumps(config, indent=2, sort_keys=True) + "\n",
            "requirements.txt": (f"# volvis[{GRADE_EXTRA}] {version}: the exact versions this "
                                 f"bundle was built and tested with "
                                 f"(Python {platform.python_version()})\n"
                                 + "".join(f"{r}\n" for r in pins)),
        }
        scripts = {
            "setup.sh": _SETUP_SH.format(wheel=wheel.name, assignment=name, python_min=python_min,
                                         python_min_text=python_min_text, grading=grading,
                                         secret_file=SECRET_FILE, sandbox_user=SANDBOX_USER),
            "run_autograder": _RUN_AUTOGRADER.format(assignment=name, grading=grading),
        }

        fd, partial = tempfile.mkstemp(dir=output.parent, prefix=f".{output.name}.", suffix=".part")
        os.close(fd)
        try:
            with zipfile.ZipFile(partial, "w") as archive:
                for script, text in scripts.items():
                    _add(archive, script, text.encode("utf-8"), executable=True)
                for member, text in files.items():
                    _add(archive, member, text.encode("utf-8"))
                _add(archive, wheel.name, wheel_bytes)
                if key is not None:
                    _add(archive, SECRET_FILE, key.export(), mode=0o600)
            os.chmod(partial, new_file_mode(output))
            os.replace(partial, output)
        except BaseException:
            Path(partial).unlink(missing_ok=True)
            raise
    return output


# --- inside Gradescope -------------------------------------------------------


def find_submission(folder: Path) -> Path | None:
    """The file to grade in ``folder``: the first ``.ipynb``, else the first ``.py``.

    "First" is the shallowest, then alphabetical; hidden files and folders,
    ``__pycache__`` and ``.ipynb_checkpoints`` are skipped.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return None
    candidates = []
    for dirpath, dirnames, filenames in os.walk(folder):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith(".") and d not in _SKIP_DIRS)
        for filename in filenames:
            path = Path(dirpath) / filename
            if (filename.startswith(".") or path.suffix not in (".ipynb", ".py")
                    or not path.is_file()):
                continue
            relative = path.relative_to(folder)
            candidates.append((path.suffix != ".ipynb", len(relative.parts), str(relative), path))
    return min(candidates)[3] if candidates else None


def _failure(message: str) -> dict:
    return {"score": 0.0, "output": message, "tests": [], "stdout_visibility": "visible"}


def _grade(submission: Path, assignment: str, out_dir: Path, options: list[str] = ()) -> None:
    """Grade as ``volvis-grade`` does (``options`` are its command-line options): through
    :func:`autograder.classroom.grade_to_directory`, the function the command line calls."""
    from autograder import classroom
    from autograder import secret as secrets
    from autograder.grade import GradingRefused
    from autograder.options import grading_request

    try:
        paths, name, out, kwargs = grading_request(
            [str(submission), "--assignment", assignment, "--out", str(out_dir), "--quiet",
             *options])
        classroom.grade_to_directory(paths, name, out, **kwargs)
    except SystemExit as exit_:
        raise BundleError(f"volvis-grade refused the options {list(options)} (exit status "
                          f"{exit_.code})") from None
    except (secrets.SecretError, GradingRefused, classroom.ClassroomError,
            RuntimeError) as error:
        print(f"volvis-grade: error: {error}", file=sys.stderr)
        raise BundleError(f"volvis-grade refused to grade: {error}") from error


def gradescope_identity(root: Path) -> str | None:
    """The student's Gradescope id (``users[0].id``, else the email).

    Read from ``ROOT/submission_metadata.json``.

    None when the file is missing or holds neither.
    """
    try:
        data = json.loads((Path(root) / "submission_metadata.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    users = data.get("users") if isinstance(data, dict) else None
    if isinstance(users, list) and users and isinstance(users[0], dict):
        for key in ("id", "email"):
            value = users[0].get(key)
            if isinstance(value, (int, str)) and not isinstance(value, bool) and str(value).strip():
                return str(value).strip()
    return None


def _grading_args(secret_file: Path | None, visible_only: bool,
                  allow_weak_sandbox: bool) -> list[str]:
    if not visible_only and secret_file is None:
        raise BundleError("the bundle grades hidden cases but was given no course secret file")
    return _grading_options(visible_only=visible_only, allow_weak_sandbox=allow_weak_sandbox,
                            secret_path=str(secret_file))


def _find_results(out_dir: Path, submission: Path) -> Path | None:
    for candidate in (out_dir / submission.stem / "results.json", out_dir / "results.json"):
        if candidate.is_file():
            return candidate
    found = sorted(out_dir.rglob("results.json"))
    return found[0] if len(found) == 1 else None


def run(assignment: str, *, root: Path | None = None, secret_file: Path | None = None,
        visible_only: bool = False, allow_weak_sandbox: bool = False) -> int:
    """Grade the submission in ``ROOT/submission`` into ``ROOT/results/results.json``.

    ``ROOT`` is ``root``, else ``$VOLVIS_AUTOGRADER_ROOT``, else ``/autograder``.
    The hidden cases come from ``secret_file`` (unless ``visible_only``), as
    the variant of :func:`gradescope_identity` (else the file stem). A
    ``results.json`` is written in every case (a missing submission or a
    grader failure gives score 0 and a message), and the exit code is 0 so that
    Gradescope shows it.
    """
    root = Path(root if root is not None else os.environ.get(ROOT_VARIABLE, DEFAULT_ROOT))
    results_dir = root / "results"
    results_dir.mkdir(parents=True, exist_ok=True)
    target = results_dir / "results.json"
    submission = find_submission(root / "submission")
    if submission is None:
        results = _failure("No .ipynb or .py file was found in your submission. Upload your "
                           "notebook (.ipynb) or your script (.py).")
    else:
        out_dir = results_dir / "volvis"
        shutil.rmtree(out_dir, ignore_errors=True)
        try:
            options = _grading_args(secret_file, visible_only, allow_weak_sandbox)
            identity = gradescope_identity(root)
            if identity is not None:
                options += ["--identity", identity]
            _grade(submission, assignment, out_dir, options)
            found = _find_results(out_dir, submission)
            if found is None:
                raise BundleError(f"volvis-grade wrote no results.json under {out_dir}")
            results = json.loads(found.read_text(encoding="utf-8"))
        # the student must get a results.json whatever happened
        except BaseException as error:  # noqa: BLE001
            if isinstance(error, KeyboardInterrupt):
                raise
            results = _failure(
                f"The autograder failed while grading {submission.name} "
                f"({type(error).__name__}: {error}). "
                "This is not your fault: please tell your instructor."
            )
    text = json.dumps(results, indent=2, sort_keys=True) + "\n"
    partial = target.with_name(".results.json.part")
    partial.write_text(text, encoding="utf-8")
    os.replace(partial, target)
    return 0


def check(assignment: str, *, secret_file: Path | None = None, visible_only: bool = False,
          allow_weak_sandbox: bool = False) -> int:
    """Check an installed bundle (``setup.sh`` runs it): grade an empty submission once.

    This proves that the installed package knows ``assignment``, that the
    secret loads and the sandbox is strong enough (or the weak one was
    allowed), and that it can grade; and it compiles the reference kernels, so
    their numba caches are part of the Gradescope image instead of being
    rebuilt for every submission.
    """
    from autograder import secret
    from autograder.grade import GradingRefused, check_sandbox

    try:
        _assignment_summary(assignment)
        options = _grading_args(secret_file, visible_only, allow_weak_sandbox)
        if not visible_only:
            secret.load(secret_file)
        mode = check_sandbox("auto", hidden=not visible_only, allow_weak_sandbox=allow_weak_sandbox)
    except (ValueError, BundleError, GradingRefused, RuntimeError) as error:
        print(f"volvis bundle check: {error}", file=sys.stderr)
        return 1
    print(f"volvis bundle check: sandbox {mode}; "
          + ("visible cases only" if visible_only else "hidden cases from the course secret"))
    with tempfile.TemporaryDirectory(prefix="volvis-check-") as tmp:
        empty = Path(tmp) / "empty_submission.py"
        empty.write_text("# an empty submission: every task fails, the reference kernels get "
                         "compiled\n")
        try:
            _grade(empty, assignment, Path(tmp) / "out", options)
        except BundleError as error:
            print(f"volvis bundle check: {error}", file=sys.stderr)
            return 1
        found = _find_results(Path(tmp) / "out", empty)
        if found is None:
            print("volvis bundle check: grading an empty submission wrote no results.json",
                  file=sys.stderr)
            return 1
        score = json.loads(found.read_text(encoding="utf-8")).get("score")
    print(f"volvis bundle check: {assignment} grades (an empty submission scores {score})")
    return 0


def _main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m autograder.bundle",
                                     description="Entry points used by the Gradescope scripts "
                                                 "of the bundle.")
    commands = parser.add_subparsers(dest="command", required=True)
    run_parser = commands.add_parser("run", help="grade the submission (run_autograder)")
    run_parser.add_argument("--assignment", required=True)
    run_parser.add_argument("--root", type=Path, default=None)
    check_parser = commands.add_parser(
        "check", help="check the installed bundle and warm its caches (setup.sh)")
    check_parser.add_argument("--assignment", required=True)
    for sub in (run_parser, check_parser):
        group = sub.add_mutually_exclusive_group(required=True)
        group.add_argument("--secret", type=Path, default=None, metavar="FILE")
        group.add_argument("--visible-only", action="store_true")
        sub.add_argument("--allow-weak-sandbox", action="store_true")
    args = parser.parse_args(argv)
    grading = dict(secret_file=args.secret, visible_only=args.visible_only,
                   allow_weak_sandbox=args.allow_weak_sandbox)
    if args.command == "run":
        return run(args.assignment, root=args.root, **grading)
    return check(args.assignment, **grading)


if __name__ == "__main__":
    sys.exit(_main())
