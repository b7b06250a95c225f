"""The controller's design model is separate from the simulated plant.

A strategy's feed-forward inverts its *design model*; the plant it runs on may differ.
The change in tracking error that a plant/model mismatch causes is predicted by the
linear analysis (``analysis.feedforward_benefit``: PID + the nominal feed-forward on
the perturbed linear plant) - checked here against the nonlinear sampled-data loop.
"""

from __future__ import annotations

import numpy as np
import pytest

from hasctl import TABLE5
from hasctl.analysis.feedforward_benefit import (
    _responses,
    feedforward_filters,
    trajectory_filter,
)
from hasctl.analysis.perturb import perturbed
from hasctl.controllers import STRATEGIES, DesignModel
from hasctl.plant import Plant, PlantOptions
from hasctl.simulation import Command, JerkLoad, Scenario, simulate

F0 = 0.5          # Hz: a slow sine
AMP = 0.005       # rad: 0.5 mm at the actuators, far from every limit
N_PER = 6         # periods simulated; the last two are analysed
SC = Scenario("slow-sine", Command("sine", amplitude=AMP, frequency=F0),
              JerkLoad(enabled=False), duration=N_PER / F0)
ST = STRATEGIES["pid+traj+ff"]    # trajectory + feed-forward + fixed PID: no scheduling


def _first_harmonic(res):
    """First harmonic of x_tr - x_c over the last two periods, per unit x_r [-]."""
    w = 2 * np.pi * F0
    t = res.t
    e = res.raw("x_tr") - res.raw("x_c")
    sel = t >= (N_PER - 2) / F0
    return 2 * np.mean(e[sel] * np.exp(-1j * w * t[sel])) / (TABLE5.surface.radius * AMP)


def _predicted(plant_params):
    """(x_tr - x_c)/x_r of the linear loop with the nominal feed-forward, as the first
    harmonic of a sine command (the phasor of sin is -j)."""
    w = np.array([2 * np.pi * F0])
    gtr = trajectory_filter(w, ST.trajectory_params.omega, ST.trajectory_params.zeta)
    ff = feedforward_filters(w, TABLE5)          # the design model: Table 5
    err, _fight = _responses(Plant(plant_params), ST.gains, w, gtr, ff)
    return -1j * err[0]


@pytest.mark.parametrize("name, factor", [("valve_flow_gain", 0.85),
                                          ("motor_constants", 1.2),
                                          ("surface_inertia", 1.5)])
def test_mismatch_error_agrees_with_linear_prediction(name, factor):
    plant = perturbed(TABLE5, name, factor)
    nominal = simulate(SC, ST, TABLE5)
    mism = simulate(SC, ST, plant, design=DesignModel(TABLE5))
    assert mism.job.design_source == "run" and mism.design.params == TABLE5
    d_sim = _first_harmonic(mism) - _first_harmonic(nominal)
    d_lin = _predicted(plant) - _predicted(TABLE5)
    # The change caused by the mismatch: the sampled-data loop differs from the
    # continuous model by the zero-order hold, a delay of T/2 = 50 us; its relative effect
    # on a closed-loop response is at most w_bw T / 2 with w_bw ~ 90 rad/s the command
    # bandwidth (frequency report) -> 4.5e-3; the effects common to both runs (trajectory
    # discretisation, nominal residual) cancel in the difference; the last two of six
    # periods are settled (the same to 1e-6 with ten periods). Allowed: 1e-2.
    assert abs(d_sim - d_lin) <= 1e-2 * abs(d_lin)
    # and the mismatch is what changed: with the design model = the perturbed plant the
    # feed-forward is perfect again; where the mismatch dominates the nominal residual
    # (valve, motor), the error falls back by more than tenfold
    if abs(d_lin) > 10 * abs(_predicted(TABLE5)):
        matched = simulate(SC, ST, plant)      # default design model: the plant itself
        assert abs(_first_harmonic(matched)) < 0.1 * abs(_first_harmonic(mism))


def test_default_design_model_is_the_plant():
    a = simulate(SC.replace(duration=0.2), ST, TABLE5)
    b = simulate(SC.replace(duration=0.2), ST, TABLE5, design=DesignModel(TABLE5))
    assert a.job.design_source == "plant" and b.job.design_source == "run"
    assert np.array_equal(a.log, b.log)       # same numbers, bit for bit


def test_design_model_options_are_the_controllers():
    # the controller's anti-windup believes its design model's limits, not the plant's
    st = ST.replace(design=DesignModel(TABLE5, PlantOptions(limits=False), name="no limits"))
    r = simulate(SC.replace(duration=0.1), st, TABLE5)
    assert r.job.design_source == "strategy" and r.job.d[-1] == r.job.p[-1]
    assert r.to_dict(series=False)["design_model"]["name"] == "no limits"
    from hasctl.plant import layout
    assert r.job.d[layout.P_LIMITS] == 0.0 and r.job.p[layout.P_LIMITS] == 1.0


def test_strategy_with_design_round_trips_through_toml(tmp_path):
    from hasctl.controllers import load_strategy
    dm = DesignModel(TABLE5.replace(sha__bulk_modulus=6e8), PlantOptions(valve_law="orifice"),
                     name="aerated oil")
    st = ST.replace(design=dm)
    f = tmp_path / "s.toml"
    f.write_text(st.to_toml())
    back = load_strategy(f)
    assert back.design.params.sha.bulk_modulus == 6e8
    assert back.design.options == dm.options and back.design.name == "aerated oil"
