"""``python -m autograder ...`` is ``volvis-grade ...`` (see :mod:`autograder.cli`)."""

import sys

from autograder.cli import grade_main

sys.exit(grade_main())
