"""The compiled engine against tight-tolerance solve_ivp integrations of the same loop.

Both plant propagations are checked: the default exact discretisation (with its kink
corrections and limiter events) and the previous RK4 integrator (``integrator="rk4"``).
The reference (``_reference.py``) steps the same compiled controller and integrates the
nonlinear right-hand side between samples with solve_ivp.
"""

import dataclasses

import numpy as np
import pytest

from _reference import ATOL, reference_run
from hasctl import TABLE5, PlantOptions
from hasctl.controllers.strategies import STRATEGIES
from hasctl.simulation import SCENARIOS, JerkLoad, simulate

AMPLITUDE = 0.03 * TABLE5.surface.radius  # 30 mrad step at the attachment [m]
# a load window inside the short horizon, so that the load edges are checked too
SHORT_LOAD = JerkLoad(start_time=0.02, rise_time=0.005, hold_time=0.02, fall_time=0.005)
# the same with every edge strictly between two samples (100 us apart)
OFFGRID_LOAD = JerkLoad(start_time=0.02003, rise_time=0.00511, hold_time=0.0197,
                        fall_time=0.00533)
STRATS = ["pid", "pid+traj+ff+force", "intelligent"]
TIGHT = {"method": "DOP853", "rtol": 1e-12, "atol": ATOL / 100}
# ten times tighter: for the off-grid load edges with the limiters acting (pid), the
# rtol-1e-12 reference itself is off by 1.2e-10 of the step (measured: 1.0e-12 with this)
TIGHTER = {"method": "DOP853", "rtol": 1e-13, "atol": ATOL / 1000}


def _errors(sc, strat, params=TABLE5, **ref):
    t, xc, fight = reference_run(sc, STRATEGIES[strat], params, PlantOptions(), **ref)
    r = simulate(sc, STRATEGIES[strat], params, log_every=1)
    np.testing.assert_allclose(r.t, t, rtol=0, atol=1e-12)
    f_eng = r.raw("F_s") - r.raw("F_m")
    return (np.max(np.abs(r.raw("x_c") - xc)),
            abs(np.max(np.abs(f_eng)) - np.max(np.abs(fight))) / np.max(np.abs(fight)), r)


@pytest.mark.parametrize("strat", STRATS)
@pytest.mark.parametrize("scen", ["step", "dynamic"])
@pytest.mark.parametrize("integrator", ["exact", "rk4"])
def test_short_horizon(scen, strat, integrator):
    sc = SCENARIOS[scen].replace(duration=0.06, load=SHORT_LOAD, integrator=integrator)
    err, ff, _r = _errors(sc, strat, **TIGHT)
    if integrator == "exact":
        # the exact discretisation is exact to rounding: ~1e-13 of the step per the
        # reference's own tolerance (rtol 1e-12 over 600 samples); 1e-10 leaves 1000x
        assert err <= 1e-10 * AMPLITUDE
    elif _r.metrics()["time_at_limit_im_s"] == 0.0:
        # RK4 with one 100 us step per sample on modes <= 2.4e3 rad/s (lambda h = 0.23):
        # local error ~ (lambda h)^5/120 ~ 5e-6 relative on the fastest, least excited
        # mode; measured ~1e-8 of the step; 1e-5 is a 100x margin below the 0.1 % need
        assert err <= 1e-5 * AMPLITUDE
    else:
        # the motor-current limiter engages (the fair-tuned PID on the raw step: ~4 ms at
        # 40 A): a state constraint RK4 applies per stage, first order at each event, so
        # the previous path's error is O(h) there, while the exact path (hybrid through the
        # events, the default) stays at 1e-12. Issue 4's 0.1 % requirement is NOT met by
        # this non-default path with the PID tuned under the discrete standard: measured
        # 1.28e-3 of the step (9.2e-4 with the set tuned before); 2e-3 bounds the O(h)
        # event error (h = 100 us over a ~4 ms event, ~2.5 % of the velocity jump's share)
        assert err <= 2e-3 * AMPLITUDE
    assert ff <= 0.01       # force-fight peaks within 1 % (issue 4's requirement)


@pytest.mark.parametrize("strat", ["pid", "intelligent"])
def test_load_edges_between_samples(strat):
    """Load edges strictly inside samples: the exact path adds the kink corrections."""
    sc = SCENARIOS["step"].replace(duration=0.06, load=OFFGRID_LOAD)
    err, _ff, r = _errors(sc, strat, **TIGHTER)
    assert r.step_stats()["kink_corrected"] == 4      # one sample per edge
    # exact to rounding as above; a first-order hold without the correction is off by
    # ~slope change x dt^2 / (2 M_c) ~ 5e-7 of the step (measured 4.5e-7): checked below
    assert err <= 1e-10 * AMPLITUDE
    rk4 = simulate(sc.replace(integrator="rk4"), STRATEGIES[strat], log_every=1)
    t, xc, _f = reference_run(sc, STRATEGIES[strat], TABLE5, PlantOptions(), **TIGHT)
    assert np.max(np.abs(rk4.raw("x_c") - xc)) > 1e3 * err   # the correction matters


@pytest.mark.parametrize("i_max", [8.0, 4.0])
def test_motor_current_limiter_events(i_max):
    """The drive's current limiter acting (Table 5's 40 A lowered so that the step hits it):
    engage and release located on the exact trajectory."""
    params = TABLE5.replace(ema__max_current=i_max)
    sc = SCENARIOS["step"].replace(duration=0.06, load=JerkLoad(enabled=False))
    err, _ff, r = _errors(sc, "pid", params, **TIGHT)
    st = r.step_stats()
    assert st["limiter_events"] >= 2 and st["exact_clamped"] > 100   # it really acted
    assert np.max(np.abs(r.raw("i_m"))) <= i_max * (1 + 1e-12)       # never beyond it
    # the events are located by bisection to ~1e-16 s on a degree-24 Taylor series of the
    # exact trajectory (remainder ~1e-26); the adaptive reference resolves the kinks to
    # its tolerance: agreement ~1e-11 of the step, 1e-9 allowed
    assert err <= 1e-9 * AMPLITUDE


@pytest.mark.slow
@pytest.mark.parametrize("strat", ["pid", "intelligent"])
@pytest.mark.parametrize("scen", ["step", "dynamic"])
def test_full_horizon(scen, strat):
    """5 s with the 2.5 s jerk load against DOP853 at rtol 1e-12 (LSODA at rtol 1e-10 is
    itself 1-2.5e-8 off, too coarse for the 1e-8 target)."""
    err, ff, _r = _errors(SCENARIOS[scen], strat, **TIGHT)
    # the speed issue's agreement target: max |theta_c error| <= 1e-8 of the step
    assert err <= 1e-8 * AMPLITUDE
    assert ff <= 0.01


def test_exact_step_is_the_linear_plant():
    """plant_matrices reproduces plant_rhs (the one right-hand side) to rounding."""
    from hasctl.plant import layout, rhs
    from hasctl.simulation.discrete import plant_matrices
    p = layout.pack_parameters(TABLE5, PlantOptions(limits=False))
    A, B = plant_matrices(p)
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = rng.normal(size=8) * [1e-3, 1e-2, 1e6, 1e-3, 1e-2, 10, 1e-3, 1e-2]
        u = rng.normal(size=3) * [0.1, 50.0, 1e3]
        dx = rhs.plant_derivative(x, u, p)
        xsv = TABLE5.sha.valve_gain * u[0]
        lin = A @ x + B @ np.array([xsv, u[1], u[2]])
        np.testing.assert_allclose(lin, dx, rtol=1e-12, atol=1e-12 * np.abs(dx).max())


def test_discretisation_against_scipy_expm():
    """The balanced Taylor exponential agrees with scipy's on the balanced problem."""
    import scipy.linalg

    from hasctl.plant import layout
    from hasctl.simulation import discrete
    p = layout.pack_parameters(TABLE5, PlantOptions())
    A, B = discrete.plant_matrices(p)
    M = discrete._generator(A, B, 1e-4) * 1e-4
    Mb, dvec = discrete._balance(M)
    ref = (dvec[:, None] * scipy.linalg.expm(Mb)) / dvec[None, :]
    E = discrete.expm_balanced(M)
    # both exponentials of the same balanced matrix: rounding, relative to each row's size
    scale = np.abs(ref).max(axis=1, keepdims=True)
    assert np.all(np.abs(E - ref) <= 1e-12 * scale)
    assert dataclasses.is_dataclass(discrete.discretise(p, 1e-4, np.zeros(5), 10))
