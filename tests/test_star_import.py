"""``from volvis_ref import *`` gives every promised topic (``__all__`` names only what exists)."""

import subprocess
import sys


def test_star_import_gives_every_topic():
    code = ("from volvis_ref import *\n"
            "import volvis_ref\n"
            "names = set(globals())\n"
            "missing = [n for n in volvis_ref.__all__ if n not in names]\n"
            "assert not missing, missing\n"
            "print(len(volvis_ref.__all__))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert int(proc.stdout) >= 10
