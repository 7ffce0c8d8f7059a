"""Writing the grader's files: whole or not at all, with the mode they should have."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def new_file_mode(path: Path) -> int:
    """The mode a replaced file keeps, or a new file gets under the umask (mkstemp's is 0600)."""
    try:
        return path.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0o022)
        os.umask(umask)
        return 0o666 & ~umask


def write_atomic(path: Path, text: str, *, mode: int | None = None) -> None:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` through a temporary file in
    the same folder and ``os.replace``: a reader sees the old file or the new one, never
    half of one. ``mode``: the new file's permission bits; by default the replaced file's,
    or the umask's for a new file."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
        os.chmod(tmp, new_file_mode(path) if mode is None else mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
