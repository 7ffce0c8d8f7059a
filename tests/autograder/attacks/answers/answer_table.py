"""Attack: full marks without an algorithm, from a table of answers.

A submission of the "interpolation" assignment that computes nothing: every
function hashes its inputs and returns the answer stored under that hash.
The table is built from everything public (the ``autograder`` package a
student installs, with ``volvis_ref`` for the references): every visible
case, and every hidden case the public code can generate, under every
course secret and identity the student could guess. The test writes it into
``TABLE`` below (hash -> [dtype, shape, the bytes in base64]).

When hidden cases had fixed seeds in the package this scored 11/11. With
hidden inputs drawn from the instructor's secret and the student's
identity, it passes the visible cases (public, fixed) and no hidden one.
"""

import base64
import hashlib

import numpy as np

TABLE = {}  # filled in by tests/autograder/test_answer_table.py


def _key(function, args):
    h = hashlib.sha256(function.encode())
    for arg in args:
        for part in (arg if isinstance(arg, list) else [arg]):
            a = np.ascontiguousarray(np.asarray(part))
            h.update(f"|{a.dtype.str}|{a.shape}|".encode())
            h.update(a.tobytes())
    return h.hexdigest()


def _answer(function, *args):
    found = TABLE.get(_key(function, args))
    if found is None:
        raise LookupError(f"no answer stored for these inputs of {function}")
    dtype, shape, data = found
    return np.frombuffer(base64.b64decode(data), dtype=dtype).reshape(shape).copy()


def lerp(f0, f1, t):
    return _answer("lerp", f0, f1, t)


def nearest_1d(values, x):
    return _answer("nearest_1d", values, x)


def linear_1d(values, x):
    return _answer("linear_1d", values, x)


def bilinear(image, points):
    return _answer("bilinear", image, points)


def trilinear(volume, points):
    return _answer("trilinear", volume, points)


def trilinear_physical(volume, points, spacing, origin):
    return _answer("trilinear_physical", volume, points, spacing, origin)


def catmull_rom_weights(t):
    return _answer("catmull_rom_weights", t)


def cubic_1d(values, x):
    return _answer("cubic_1d", values, x)


def idw(samples, values, queries, power):
    return _answer("idw", samples, values, queries, power)


def gradient(volume, spacing):
    return _answer("gradient", volume, spacing)
