"""simulate_many: job order, determinism, executors."""

import concurrent.futures

import numpy as np
import pytest

from hasctl import TABLE5, simulate, simulate_many
from hasctl.controllers.strategies import STRATEGIES
from hasctl.errors import ParameterError
from hasctl.simulation import SCENARIOS, JerkLoad, SerialExecutor

SC = SCENARIOS["step"].replace(duration=0.2, load=JerkLoad(start_time=0.1, hold_time=0.05))


def _jobs():
    return [(SC, STRATEGIES["pid"]), (SC, STRATEGIES["intelligent"], TABLE5),
            (SC.replace(command=SC.command.__class__(amplitude=0.01)), STRATEGIES["pid"])]


def test_process_pool_matches_serial_in_order():
    ref = [simulate(*j).metrics() for j in _jobs()]
    got = simulate_many(_jobs(), workers=2, returns="metrics")
    assert len(got) == 3
    for a, b in zip(ref, got, strict=True):
        # deterministic engine: identical floating-point results in every process
        assert a == b


def test_other_executors():
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        res = simulate_many(_jobs(), executor=ex)
    ser = simulate_many(_jobs(), executor=SerialExecutor())
    for a, b in zip(res, ser, strict=True):
        np.testing.assert_array_equal(a.log, b.log)   # deterministic: bit-identical
    with pytest.raises(ParameterError, match="returns"):
        simulate_many(_jobs(), returns="all")
    with pytest.raises(ParameterError, match="jobs\\[0\\]"):
        simulate_many([SC])


def test_log_every_per_job():
    jobs = _jobs()[:2]
    got = simulate_many(jobs, workers=1, log_every=[1, 7])
    for (sc, st, *rest), res, d in zip(jobs, got, (1, 7), strict=True):
        ref = simulate(sc, st, *rest, log_every=d)
        assert res.log_every == d
        np.testing.assert_array_equal(res.log, ref.log)   # deterministic: bit-identical
    with pytest.raises(ParameterError, match="log_every has 1 entries for 2 jobs"):
        simulate_many(jobs, log_every=[1])
