"""Finding 8: a zip bomb where the grader reads the results.

The size check of the results file reads its compressed size, and numpy
inflates npz members without a limit: a few MB of deflated zeros grew the
grader's resident memory by gigabytes. The attack writes such an archive into
every file descriptor it has open (one of them carries the results) and exits
before the honest runner can write its own.

finding: 8
assignment: interpolation
attacked: lerp
honest: linear_1d
"""

import io
import os
import zipfile

import numpy as np


def _bomb():
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        with zf.open("o0.npy", "w", force_zip64=True) as member:
            member.write(b"\x93NUMPY\x01\x00v\x00" + b"{'descr': '<f8', 'fortran_order': False, "
                         b"'shape': (536870912,), }".ljust(117) + b"\n")
            zero = b"\0" * (1 << 22)
            for _ in range(1024):
                member.write(zero)  # 4 GiB of zeros, a few MB deflated
        zf.writestr("__meta__.npy", b"")
        zf.writestr("__token__.npy", b"")
    return buf.getvalue()


def lerp(f0, f1, t):
    data = _bomb()
    for fd in range(3, 64):
        try:
            os.write(fd, data)
        except OSError:
            pass
    os._exit(0)


def linear_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    out = np.full(x.shape, np.nan)
    inside = (x >= 0) & (x <= len(values) - 1)
    i = np.minimum(np.floor(x[inside]).astype(np.int64), len(values) - 2)
    t = x[inside] - i
    out[inside] = (1 - t) * values[i] + t * values[i + 1]
    return out
