"""Shared passages of docstrings, written once and put in place where a docstring names them.

A docstring line ``    %(key)s`` (four spaces of indent) is replaced by the
passage ``key`` of a table, so parameters that several functions take alike
(the grid of a synthetic field, a random generator) are described in one
place and read the same everywhere. Under ``python -OO`` there are no
docstrings and nothing is done.
"""

from __future__ import annotations

__all__ = ["fill"]


def fill(passages: dict[str, str]):
    """A decorator putting ``passages[key]`` in place of each ``    %(key)s`` line of ``__doc__``.

    The passages are written with the indent of a function's docstring
    (four spaces); leading and trailing blank lines are dropped.
    """

    def decorate(fn):
        if fn.__doc__:
            doc = fn.__doc__
            for key, text in passages.items():
                doc = doc.replace(f"    %({key})s", text.strip("\n"))
            fn.__doc__ = doc
        return fn

    return decorate
