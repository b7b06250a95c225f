"""simulate_many's streaming form, progress callback and per-job error capture (issue 14)."""

from __future__ import annotations

import concurrent.futures

import pytest

from hasctl import simulate, simulate_many
from hasctl.controllers.strategies import STRATEGIES
from hasctl.errors import ParameterError
from hasctl.simulation import SCENARIOS, JerkLoad

SC = SCENARIOS["step"].replace(duration=0.2, load=JerkLoad(start_time=0.1, hold_time=0.05))
# 100 Hz is far below 10 x the plant's fastest mode: prepare() refuses it (ParameterError)
BAD = SC.replace(sample_rate=100.0)


def _jobs():
    return [(SC, STRATEGIES["pid"]), (SC, STRATEGIES["intelligent"]),
            (SC.replace(command=SC.command.__class__(amplitude=0.01)), STRATEGIES["pid"]),
            (SC, STRATEGIES["classical"])]


@pytest.mark.parametrize("workers", [1, 2])
def test_stream_yields_every_index_once_with_the_serial_values(workers):
    ref = [simulate(*j).metrics() for j in _jobs()]
    calls = []
    got = dict(simulate_many(_jobs(), workers=workers, returns="metrics", stream=True,
                             progress=lambda d, t: calls.append((d, t))))
    assert sorted(got) == [0, 1, 2, 3]
    for i, m in got.items():
        assert m == ref[i]                  # deterministic engine: identical floats
    assert calls == [(1, 4), (2, 4), (3, 4), (4, 4)]


def test_stream_on_a_submit_executor_and_list_with_progress():
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        got = dict(simulate_many(_jobs(), executor=ex, returns="metrics", stream=True))
    assert sorted(got) == [0, 1, 2, 3]
    n = []
    lst = simulate_many(_jobs(), workers=1, returns="metrics", progress=lambda d, t: n.append(d))
    assert lst == [got[i] for i in range(4)] and n == [1, 2, 3, 4]
    with pytest.raises(ParameterError, match="progress"):
        simulate_many(_jobs(), progress=5)


def test_capture_returns_each_jobs_error_in_place():
    jobs = [(SC, STRATEGIES["pid"]), (BAD, STRATEGIES["pid"])]
    with pytest.raises(ParameterError):
        simulate_many(jobs, workers=1, returns="metrics", errors="return")
    out = simulate_many(jobs, workers=1, returns="metrics", errors="capture")
    assert isinstance(out[0], dict) and isinstance(out[1], ParameterError)
    with pytest.raises(ParameterError, match="errors"):
        simulate_many(jobs, errors="ignore")
