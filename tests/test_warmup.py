"""volvis_ref.warmup: the ahead-of-time compile step that `make install` runs."""

import pytest

from volvis_ref import warmup


@pytest.mark.parametrize("topic", list(warmup.TOPICS))
def test_every_topic_runs(topic):
    assert warmup.warm(topic) >= 0.0


def test_unknown_topic_is_named():
    with pytest.raises(ValueError, match="topic must be one of .*got 'shading'"):
        warmup.warm("shading")


def test_jobs_must_be_positive(capsys):
    with pytest.raises(SystemExit):
        warmup.main(["--jobs", "0"])
    assert "--jobs must be >= 1, got 0" in capsys.readouterr().err


def test_one_topic_from_the_command_line(capsys):
    assert warmup.main(["--topic", "interpolate"]) == 0
    assert "interpolate" in capsys.readouterr().out
