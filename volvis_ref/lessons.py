"""The student notebooks, for students who installed volvis: ``volvis-lessons DIR``.

A course installs volvis once (a JupyterHub or Binder image, ``pip install volvis``);
the student versions of the lessons travel with it (the wheel puts them in
``<prefix>/share/volvis/lessons``). ``volvis-lessons DIR`` copies them into ``DIR``,
the student's own folder. A notebook already there is left alone when it is the
same as the shipped one; when it differs (the student has worked in it) it is only
replaced after asking, or with ``--overwrite``, and the old copy is kept beside it.
Instructors keep ``lessons/source/`` in the repository and release with
``volvis-release``.
"""

from __future__ import annotations

import argparse
import filecmp
import shutil
import site
import sys
import sysconfig
from pathlib import Path

__all__ = ["lessons_folder", "student_notebooks", "copy_lessons", "main"]

_SHARE = Path("share") / "volvis" / "lessons"


def lessons_folder() -> Path:
    """The folder holding the shipped student notebooks.

    An installed volvis has them under ``<prefix>/share/volvis/lessons`` (the
    environment's data path, or the user base for ``pip install --user``); a
    checkout of the repository (an editable install) in ``lessons/student/``.

    Raises
    ------
    FileNotFoundError
        When neither exists (a broken install).
    """
    candidates = [Path(sysconfig.get_path("data")) / _SHARE, Path(sys.prefix) / _SHARE]
    user_base = getattr(site, "USER_BASE", None)
    if user_base:
        candidates.append(Path(user_base) / _SHARE)
    candidates.append(Path(__file__).resolve().parents[1] / "lessons" / "student")
    for folder in candidates:
        if folder.is_dir() and any(folder.glob("*.ipynb")):
            return folder
    raise FileNotFoundError("the student notebooks are not installed (looked in "
                            + ", ".join(str(c) for c in candidates) + ")")


def student_notebooks() -> list[Path]:
    """The shipped student notebooks, in lesson order."""
    return sorted(lessons_folder().glob("*.ipynb"))


def copy_lessons(dest, *, overwrite: bool = False, ask=None) -> dict[str, list[str]]:
    """Copy the student notebooks into the folder ``dest`` (created if needed).

    Parameters
    ----------
    dest : str or os.PathLike
        The student's folder.
    overwrite : bool
        Replace notebooks that differ from the shipped ones without asking.
    ask : callable, optional
        ``ask(name) -> bool``, asked for each notebook that differs when
        ``overwrite`` is false; ``None`` keeps them all.

    Returns
    -------
    dict
        Names per outcome: ``"written"`` (new), ``"same"`` (already identical),
        ``"replaced"`` (differed, replaced; the old copy kept as
        ``NAME.ipynb.bak``, or ``.bak1``, ... when that exists), ``"kept"``
        (differed, left alone).
    """
    if not isinstance(overwrite, bool):
        raise TypeError(f"overwrite must be True or False, got {overwrite!r}")
    target = Path(dest)
    if target.exists() and not target.is_dir():
        raise ValueError(f"dest must be a folder, {str(target)!r} is a file")
    notebooks = student_notebooks()
    target.mkdir(parents=True, exist_ok=True)
    out = {"written": [], "same": [], "replaced": [], "kept": []}
    for nb in notebooks:
        there = target / nb.name
        if not there.exists():
            shutil.copyfile(nb, there)
            out["written"].append(nb.name)
        elif filecmp.cmp(nb, there, shallow=False):
            out["same"].append(nb.name)
        elif overwrite or (ask is not None and ask(nb.name)):
            backup = there.with_name(there.name + ".bak")
            n = 0
            while backup.exists():
                n += 1
                backup = there.with_name(f"{there.name}.bak{n}")
            there.replace(backup)
            shutil.copyfile(nb, there)
            out["replaced"].append(nb.name)
        else:
            out["kept"].append(nb.name)
    return out


def _ask(name: str) -> bool:
    reply = input(f"{name} differs from the shipped lesson (your work?). Replace it, keeping "
                  "yours as a .bak file? [y/N] ")
    return reply.strip().lower() in ("y", "yes")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="volvis-lessons", description="Copy the volvis student notebooks into a folder.")
    parser.add_argument("dest", help="the folder to write them into (created if needed)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace notebooks that differ from the shipped ones without "
                             "asking (the old copies are kept as .bak files)")
    args = parser.parse_args(argv)
    try:
        done = copy_lessons(args.dest, overwrite=args.overwrite,
                            ask=_ask if sys.stdin.isatty() else None)
    except (ValueError, FileNotFoundError, OSError) as exc:
        print(f"volvis-lessons: {exc}", file=sys.stderr)
        return 2
    for key, verb in (("written", "wrote"), ("same", "up to date"), ("replaced", "replaced"),
                      ("kept", "kept your edited copy of")):
        for name in done[key]:
            print(f"  {verb} {name}")
    if done["kept"]:
        print("(run with --overwrite to replace the copies you edited; yours are kept as "
              ".bak files)")
    print(f"{len(student_notebooks())} lessons in {Path(args.dest).resolve()}: "
          "open them with `jupyter lab`")
    return 0


if __name__ == "__main__":
    sys.exit(main())
