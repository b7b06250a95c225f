"""Determinism: the same inputs give bit-identical results across runs, across
``simulate_many`` worker counts and executors, for the fuzzy engine and for PSO.
Each comparison counts in ``TRIED["determinism checks"]``."""

from __future__ import annotations

import concurrent.futures

import numpy as np
import pytest

from hasctl.controllers.fuzzy import FORCE, POSITION
from hasctl.controllers.strategies import STRATEGIES
from hasctl.parameters import TABLE5
from hasctl.plant import PlantOptions
from hasctl.simulation import simulate
from hasctl.simulation.batch import SerialExecutor, simulate_many
from hasctl.simulation.scenarios import Command, JerkLoad, Scenario
from hasctl.tuning.pso import pso_minimize

from .conftest import TRIED

SC = Scenario("det", Command("sine", amplitude=0.03, frequency=5.0),
              JerkLoad(start_time=0.02, rise_time=1e-3, hold_time=0.01, fall_time=1e-3),
              duration=0.05)
JOBS = [(SC, STRATEGIES["pid"]), (SC, STRATEGIES["intelligent"]),
        (SC.replace(command=Command("step", amplitude=-0.02)), STRATEGIES["pid+traj+ff+fuzzy"],
         TABLE5.replace(sha__bulk_modulus=6e8)),
        (SC, STRATEGIES["intelligent-measured-ff"], TABLE5, PlantOptions(valve_law="orifice"))]


def _same(a, b):
    assert np.array_equal(a.log, b.log)  # every logged signal, bit for bit
    assert np.array_equal(a.counts, b.counts)
    assert np.array_equal(a.final_state, b.final_state)
    TRIED["determinism checks"] += 1


@pytest.mark.parametrize("name", ["pid", "intelligent"])
def test_repeated_runs_bit_identical(name):
    _same(simulate(SC, STRATEGIES[name]), simulate(SC, STRATEGIES[name]))


def test_simulate_many_independent_of_workers_and_executor():
    serial = simulate_many(JOBS, executor=SerialExecutor())
    one = simulate_many(JOBS, workers=1)
    two = simulate_many(JOBS, workers=2)
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        threads = simulate_many(JOBS, executor=ex)
    direct = [simulate(*j) for j in JOBS]
    for k in range(len(JOBS)):
        for other in (one, two, threads, direct):
            _same(serial[k], other[k])


@pytest.mark.parametrize("sched, out", [(POSITION, "Kp"), (FORCE, "Kpm"), (FORCE, "Kih")])
def test_fuzzy_evaluate_bit_identical(sched, out):
    rng = np.random.default_rng(7)
    (e_lo, e_hi), (d_lo, d_hi) = sched.limits()
    e = rng.uniform(1.5 * e_lo, 1.5 * e_hi, 500)
    de = rng.uniform(1.5 * d_lo, 1.5 * d_hi, 500)
    a = sched.evaluate(e, de, output=out).values
    b = sched.evaluate(e, de, output=out).values
    scalar = np.array([sched.evaluate(x, y, output=out).values for x, y in zip(e, de,
                                                                             strict=True)])
    assert np.array_equal(a, b) and np.array_equal(a, scalar)
    TRIED["determinism checks"] += 1


def _rosen(x):
    return np.sum(100.0 * (x[:, 1:] - x[:, :-1] ** 2) ** 2 + (1 - x[:, :-1]) ** 2, axis=1)


@pytest.mark.parametrize("variant", ["constriction", "inertia"])
def test_pso_bit_identical(variant):
    kw = {"n_particles": 12, "max_iter": 30, "seed": 3, "variant": variant}
    a = pso_minimize(_rosen, [[-2.0, 2.0]] * 3, **kw)
    b = pso_minimize(_rosen, [[-2.0, 2.0]] * 3, **kw)
    assert np.array_equal(a.x_best, b.x_best) and a.cost_best == b.cost_best
    assert a.to_dict() == b.to_dict()
    TRIED["determinism checks"] += 1
