"""The course secret: where hidden cases come from.

Hidden cases have no fixed inputs anywhere in the package students install.
Each is a generator ``make(rng)`` that the grader calls, at grade time, with a
random generator seeded by :func:`case_seed`: an HMAC-SHA256, keyed by the
course secret, of the assignment, task and case names and the student's
identity. So every student gets a variant of their own, regrading reproduces
it (same secret, same identity, same inputs), and a table of answers built
from any public file, or from another student's inputs, is useless.

The secret is a line of text of at least :data:`MIN_LENGTH` characters that
the instructor keeps outside the repository::

    volvis-grade secret init ~/.config/volvis/course-secret   # 32 random bytes, hex, mode 0600

It is found, in this order, in

1. a file given explicitly (``volvis-grade --secret FILE``, ``secret=`` in the API),
2. the file named by ``$VOLVIS_COURSE_SECRET_FILE``,
3. the value of ``$VOLVIS_COURSE_SECRET``.

A file that its group or other users may access is refused, as ssh refuses
a private key: on a shared machine (or inside a sandbox that can read what
the grader reads) anyone who reads it can rebuild every hidden case.
:class:`CourseSecret` never shows its value (``repr`` gives a fingerprint, an
HMAC of a fixed label, which reveals nothing about the key), and nothing in
the grader writes it to results, feedback or logs.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import secrets as _random
import stat
from pathlib import Path

__all__ = ["CourseSecret", "SecretError", "FROM_ENVIRONMENT", "FILE_VARIABLE",
           "VALUE_VARIABLE", "MIN_LENGTH", "load", "from_environment", "resolve", "create",
           "case_seed", "inside_repository"]

#: Environment variable holding the path of the secret file.
FILE_VARIABLE = "VOLVIS_COURSE_SECRET_FILE"
#: Environment variable holding the secret itself.
VALUE_VARIABLE = "VOLVIS_COURSE_SECRET"
#: Shortest secret accepted, in characters (``secret init`` writes 64 hex digits).
MIN_LENGTH = 32
#: Version tag of the seed derivation; changing it changes every hidden case.
_SEED_LABEL = "volvis hidden case v1"


class SecretError(ValueError):
    """The course secret is missing where required, too short, or readable by others."""


class _FromEnvironment:
    """Sentinel default of ``secret=``: look the secret up in the environment."""

    def __repr__(self) -> str:
        return "FROM_ENVIRONMENT"


#: Default of the ``secret=`` parameters: use :func:`from_environment`.
FROM_ENVIRONMENT = _FromEnvironment()


class CourseSecret:
    """The instructor's key for the hidden cases; its value is never shown.

    Parameters
    ----------
    value : str or bytes
        At least :data:`MIN_LENGTH` characters once surrounding whitespace is
        stripped (a trailing newline in a file does not count).
    source : str
        Where it came from, for messages (``"file /path"``,
        ``"$VOLVIS_COURSE_SECRET"``); never the value.
    path : pathlib.Path, optional
        The file it was read from.
    """

    __slots__ = ("_key", "source", "path")

    def __init__(self, value: str | bytes, *, source: str = "a value", path: Path | None = None):
        if isinstance(value, str):
            value = value.encode("utf-8")
        if not isinstance(value, bytes):
            raise TypeError(f"the course secret must be str or bytes, got {type(value).__name__}")
        key = value.strip()
        if len(key) < MIN_LENGTH:
            raise SecretError(f"the course secret from {source} is too short ({len(key)} "
                              f"characters, at least {MIN_LENGTH} needed); create one with "
                              f"'volvis-grade secret init PATH'")
        self._key = key
        self.source = source
        self.path = path

    @property
    def fingerprint(self) -> str:
        """8 hex digits that tell secrets apart without revealing them."""
        return hmac.new(self._key, b"volvis fingerprint", hashlib.sha256).hexdigest()[:8]

    def export(self) -> bytes:
        """The value itself, for the one place it must be written: the Gradescope bundle."""
        return self._key + b"\n"

    def digest(self, message: bytes) -> bytes:
        """HMAC-SHA256 of ``message`` under the secret."""
        return hmac.new(self._key, message, hashlib.sha256).digest()

    def __repr__(self) -> str:
        return f"<CourseSecret {self.fingerprint} from {self.source}>"

    def __eq__(self, other) -> bool:
        return isinstance(other, CourseSecret) and hmac.compare_digest(self._key, other._key)

    def __hash__(self) -> int:
        return hash(self.fingerprint)

    def __reduce__(self):
        raise TypeError("a CourseSecret cannot be pickled (it would leave the grader)")


def _check_permissions(path: Path) -> None:
    info = path.stat()
    if not stat.S_ISREG(info.st_mode):
        raise SecretError(f"the course secret {path} is not a regular file")
    if info.st_mode & 0o077:
        raise SecretError(
            f"permissions {stat.S_IMODE(info.st_mode):04o} for the course secret {path} are "
            f"too open: it must be accessible by its owner only, or anyone who reads it can "
            f"rebuild every hidden case. Run: chmod 600 {path}")


def load(path: str | os.PathLike) -> CourseSecret:
    """The secret in the file ``path``.

    Raises
    ------
    SecretError
        If the file is missing, not a regular file, accessible by its group or
        others (``chmod 600`` fixes it), or holds fewer than
        :data:`MIN_LENGTH` characters.
    """
    path = Path(path).expanduser()
    try:
        _check_permissions(path)
        data = path.read_bytes()
    except FileNotFoundError:
        raise SecretError(f"the course secret file {path} does not exist; create it with "
                          f"'volvis-grade secret init {path}'") from None
    except OSError as exc:
        raise SecretError(f"cannot read the course secret file {path}: "
                          f"{exc.strerror or exc}") from None
    return CourseSecret(data, source=f"file {path}", path=path)


def from_environment(environ=None) -> CourseSecret | None:
    """The secret named by ``$VOLVIS_COURSE_SECRET_FILE`` or in ``$VOLVIS_COURSE_SECRET``.

    Returns None when neither is set (or both are empty).
    """
    environ = os.environ if environ is None else environ
    path = environ.get(FILE_VARIABLE, "").strip()
    if path:
        return load(path)
    value = environ.get(VALUE_VARIABLE, "")
    if value.strip():
        return CourseSecret(value, source=f"${VALUE_VARIABLE}")
    return None


def resolve(secret=FROM_ENVIRONMENT) -> CourseSecret | None:
    """A ``secret=`` argument as a :class:`CourseSecret`, or None for "no hidden cases".

    ``FROM_ENVIRONMENT`` looks in the environment; a path (:class:`os.PathLike`)
    is a file to :func:`load`; ``str``/``bytes`` is the value itself; None stays None.
    """
    if secret is FROM_ENVIRONMENT:
        return from_environment()
    if secret is None or isinstance(secret, CourseSecret):
        return secret
    if isinstance(secret, os.PathLike):
        return load(secret)
    if isinstance(secret, (str, bytes)):
        return CourseSecret(secret)
    raise TypeError(f"secret must be a CourseSecret, a path, str, bytes or None, "
                    f"got {type(secret).__name__}")


def create(path: str | os.PathLike) -> Path:
    """Write a new secret (32 random bytes as 64 hex digits) to ``path``, mode 0600.

    The file is created exclusively: an existing file is never replaced (a
    new secret changes every student's hidden cases).

    Raises
    ------
    SecretError
        If ``path`` exists.
    """
    path = Path(path).expanduser()
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise SecretError(f"{path} exists; a course secret is never overwritten (a new one "
                          f"changes every student's hidden cases)") from None
    try:
        os.fchmod(fd, 0o600)  # whatever the umask
        os.write(fd, (_random.token_hex(32) + "\n").encode("ascii"))
    finally:
        os.close(fd)
    return path


def case_seed(secret: CourseSecret | bytes, assignment: str, task: str, case: str,
              identity: str) -> int:
    """The seed of one hidden case for one student: HMAC-SHA256 as a 256-bit integer.

    The message is a JSON list of the names, so no two different tuples of
    names share a message. ``secret`` may also be raw key bytes (to show, in
    tests, what a guessed key gives).
    """
    for what, value in (("assignment", assignment), ("task", task), ("case", case),
                        ("identity", identity)):
        if not isinstance(value, str):
            raise TypeError(f"{what} must be a str, got {type(value).__name__}")
    message = json.dumps([_SEED_LABEL, assignment, task, case, identity]).encode("utf-8")
    if isinstance(secret, CourseSecret):
        digest = secret.digest(message)
    elif isinstance(secret, bytes):
        digest = hmac.new(secret, message, hashlib.sha256).digest()
    else:
        raise TypeError(f"secret must be a CourseSecret, got {type(secret).__name__}")
    return int.from_bytes(digest, "big")


def inside_repository(path: str | os.PathLike) -> Path | None:
    """The git work tree that contains ``path``, if any (a secret there may get committed)."""
    path = Path(path).expanduser().resolve()
    for folder in path.parents:
        if (folder / ".git").exists():
            return folder
    return None
