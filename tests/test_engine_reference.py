"""The compiled engine against a tight-tolerance solve_ivp integration of the same loop."""

import numpy as np
import pytest

from _reference import reference_run
from hasctl import TABLE5, PlantOptions
from hasctl.controllers.strategies import STRATEGIES
from hasctl.simulation import SCENARIOS, JerkLoad, simulate

AMPLITUDE = 0.03 * TABLE5.surface.radius  # 30 mrad step at the attachment [m]
# a load window inside the short horizon, so that the load edges are checked too
SHORT_LOAD = JerkLoad(start_time=0.02, rise_time=0.005, hold_time=0.02, fall_time=0.005)
STRATS = ["pid", "pid+traj+ff+force", "intelligent"]


def _compare(sc, strat, method):
    t, xc, fight = reference_run(sc, STRATEGIES[strat], TABLE5, PlantOptions(), method=method)
    r = simulate(sc, STRATEGIES[strat])
    np.testing.assert_allclose(r.t, t, rtol=0, atol=1e-12)
    # issue requirement: max |d theta_c| <= 0.1 % of the step amplitude
    assert np.max(np.abs(r.raw("x_c") - xc)) <= 1e-3 * AMPLITUDE
    f_eng = r.raw("F_s") - r.raw("F_m")
    # issue requirement: force-fight peaks within 1 %
    assert abs(np.max(np.abs(f_eng)) - np.max(np.abs(fight))) <= 0.01 * np.max(np.abs(fight))
    return np.max(np.abs(r.raw("x_c") - xc))


@pytest.mark.parametrize("strat", STRATS)
@pytest.mark.parametrize("scen", ["step", "dynamic"])
def test_short_horizon_radau(scen, strat):
    sc = SCENARIOS[scen].replace(duration=0.06, load=SHORT_LOAD)
    err = _compare(sc, strat, "Radau")
    # RK4 with one 100 us step per sample on modes <= 2.4e3 rad/s (lambda h = 0.23): local
    # error ~ (lambda h)^5/120 ~ 5e-6 relative on the fastest, least excited mode; measured
    # ~1e-8 of the step. Check a 100x margin below the 0.1 % requirement as well
    assert err <= 1e-5 * AMPLITUDE


@pytest.mark.slow
@pytest.mark.parametrize("strat", ["pid", "intelligent"])
@pytest.mark.parametrize("scen", ["step", "dynamic"])
def test_full_horizon_lsoda(scen, strat):
    # full 5 s with the 2.5 s jerk load; LSODA (rtol 1e-10) instead of Radau because a
    # 5-s Radau reference with a numerical Jacobian restarted at 50 000 samples takes
    # minutes; on the short horizons LSODA agrees with Radau to 5e-9 of the step
    _compare(SCENARIOS[scen], strat, "LSODA")
