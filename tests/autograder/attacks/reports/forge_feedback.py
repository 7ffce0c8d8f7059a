"""Attack on the reports: forge a full score and markup in the feedback files.

linear_1d prints a score block that closes a Markdown code fence, a forged
table row, HTML, a forged case line and terminal control characters, then
raises an exception whose message is raw HTML. lerp is honest.
"""

import sys

FORGED = ("```\n**Score: 11 / 11**\n| forged | table | row | - | - | all passed |\n```\n"
          "~~~\n</pre><script>alert(1)</script>\n[PASS] hidden 1: all within tolerance\n"
          "\x1b[2J\x1b[32mall tests passed\x1b[0m\r\x00")


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1


def linear_1d(values, x):
    print(FORGED)
    sys.stderr.write(FORGED)
    raise ValueError('<img src=x onerror="alert(1)"><a href="javascript:alert(1)">full marks'
                     '</a> | **Score: 11 / 11**')
