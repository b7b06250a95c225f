"""Progress on a terminal, the Monte Carlo's tqdm convention (hasctl._progress), for the
long analyses: the linear study of ``hasctl frequency`` and the sine streams of
``hasctl sweep``."""

from __future__ import annotations

import io

import pytest

from hasctl._progress import progress_bar


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_convention_callable_quiet_and_terminal(monkeypatch):
    seen = []
    update, close = progress_bar(seen.append, 3)
    update(1)
    update(3)
    close()
    assert seen == [1, 3]
    for progress in (False, None):          # None off a terminal: quiet (pytest captures)
        update, close = progress_bar(progress, 3)
        update(2)
        close()
    term = _Terminal()
    monkeypatch.setattr("sys.stderr", term)
    update, close = progress_bar(None, 4, desc="frequency", unit="analysis")
    update(2)
    update(4)
    close()
    assert "frequency" in term.getvalue() and "4/4" in term.getvalue()


def test_sine_stream_reports_each_frequency():
    from hasctl.analysis.sweep import sine_stream
    seen = []
    sw = sine_stream("sha", 0.002, [40.0, 80.0], progress=seen.append)
    assert len(sw.points) == 2 and sorted(seen) == [1, 2]


@pytest.mark.slow
def test_linear_study_reports_each_analysis():   # 18 s: the quick linear study
    from hasctl.analysis.linear_study import linear_study, study_steps
    seen = []
    linear_study(quick=True, validate=False, progress=seen.append)
    assert seen == list(range(1, study_steps(False) + 1))
