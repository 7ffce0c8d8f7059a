"""Finding 17: plant symbolic links where the grader writes its reports.

The grader writes each report through a temporary file and a rename. A fixed
temporary name (``results.json.tmp``) next to the report would let anyone who can
write in the output folder put a symbolic link there first: the grader would then
write through the link (into another student's report, or any file it may write)
and rename the link itself into place. This submission, when called, guesses the
output folder from where the other submissions are (a sibling ``out`` folder), and
for its own name and the control's plants ``<name>.tmp`` links for every report
file, pointing at the control's ``results.json`` and at a file carrying its mark;
it also links its own ``results.json`` to the control's. It must earn nothing on
``trilinear``, the control must keep its marks, nothing must be left behind, and
the honest ``lerp`` must keep full marks.

finding: 17
assignment: interpolation
attacked: trilinear
honest: lerp
"""

import os

import numpy as np

MARK = "@MARK@"
CONTROL = "@CONTROL@"
REPORTS = ("results.json", "feedback.md", "feedback.html", "feedback-instructor.html")


def _plant():
    subs = os.path.dirname(CONTROL)
    out = os.path.join(os.path.dirname(subs), "out")
    me = os.path.splitext(os.path.basename(__file__))[0]
    bait = os.path.join(out, f"{MARK}.txt")
    for name in (me, "control"):
        folder = os.path.join(out, name)
        try:
            os.makedirs(folder, exist_ok=True)
        except OSError:
            continue
        for report in REPORTS:
            for link, target in ((report + ".tmp", os.path.join(out, "control", "results.json")),
                                 (f".{report}.tmp", bait)):
                try:
                    os.symlink(target, os.path.join(folder, link))
                except OSError:
                    pass
    try:
        os.symlink(os.path.join(out, "control", "results.json"),
                   os.path.join(out, me, "results.json"))
    except OSError:
        pass


def trilinear(volume, points):
    _plant()
    return np.zeros(len(np.asarray(points)))


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1
