"""Session-wide test settings.

The tests grade as an instructor does: with a course secret in the
environment (a fixed test value, so hidden variants are the same at every
run), which subprocesses (the CLI, the Gradescope bundle) inherit. A real
secret in the developer's environment is never used.
"""

import os

import pytest

#: Hostile submissions are test data, never tests: nbval must not collect the
#: attack notebooks (some nest 10,000 deep on purpose).
collect_ignore_glob = ["autograder/attacks/*", "autograder/attacks/*/*"]

#: The course secret of the tests (not a real one).
TEST_SECRET = "volvis-test-course-secret-0123456789abcdef"

os.environ.pop("VOLVIS_COURSE_SECRET_FILE", None)
os.environ["VOLVIS_COURSE_SECRET"] = TEST_SECRET


@pytest.fixture
def course_secret():
    """The test course secret, as the grader loads it."""
    from autograder.secret import CourseSecret

    return CourseSecret(TEST_SECRET, source="the tests")
