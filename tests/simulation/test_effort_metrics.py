"""The effort metrics of every run (:mod:`hasctl.simulation.metrics`): RMS and peak of
the commanded valve current u_sv and motor voltage u_m, RMS and peak of the motor current
i_m, the peaks over their limits, the time at each limit; accumulated in the loop (so a
metrics-only run has them), checked against the full-rate log and by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hasctl import TABLE5
from hasctl.controllers.strategies import STRATEGIES
from hasctl.simulation import SCENARIOS, Command, JerkLoad, simulate

SCEN = SCENARIOS["step"].replace(duration=0.8, load=JerkLoad(start_time=0.6, hold_time=0.05))
# lowered limits: the valve current, the voltage and the motor current limits all act
# during the 3 mm step (as in tests/simulation/test_engine_metrics.py)
LIMITED = TABLE5.replace(sha__max_current=0.1, ema__max_voltage=15.0, ema__max_current=10.0)
NEW = ("effort_sha_max_over_limit", "effort_ema_max_over_limit", "motor_current_rms_A",
       "motor_current_max_A", "motor_current_max_over_limit")


@pytest.fixture(scope="module", params=["pid", "intelligent"])
def limited(request):
    return simulate(SCEN, STRATEGIES[request.param], params=LIMITED)


def test_effort_metrics_from_the_logged_columns(limited):
    """Independent numpy from the full-rate log columns (not compute_metrics)."""
    r = limited
    m = r.metrics()
    u_sv, u_m, i_m = r.raw("u_sv"), r.raw("u_m"), r.raw("i_m")
    assert u_sv.size == SCEN.n_samples        # full-rate log: every sample
    want = {
        "effort_sha_rms_A": math.sqrt(np.mean(u_sv**2)),
        "effort_sha_max_A": np.max(np.abs(u_sv)),
        "effort_ema_rms_V": math.sqrt(np.mean(u_m**2)),
        "effort_ema_max_V": np.max(np.abs(u_m)),
        "motor_current_rms_A": math.sqrt(np.mean(i_m**2)),
        "motor_current_max_A": np.max(np.abs(i_m)),
        "effort_sha_max_over_limit": np.max(np.abs(u_sv)) / 0.1,
        "effort_ema_max_over_limit": np.max(np.abs(u_m)) / 15.0,
        "motor_current_max_over_limit": np.max(np.abs(i_m)) / 10.0,
    }
    for name, v in want.items():
        # maxima and ratios are the same doubles up to one division; the RMS differ by the
        # summation error of 8000 squares (pairwise vs compensated, <= 13 eps = 1.5e-15)
        # and the square root: 4e-15 relative; a sample missed or taken from the wrong
        # state moves them by >= 1e-5
        assert math.isclose(m[name], v, rel_tol=4e-15), (name, m[name], v)
    for lim in ("isv", "xsv", "um", "im"):
        # the time at a limit is its logged flag summed times dt (integers times 1e-4 s)
        t = float(np.sum(r.raw(f"lim_{lim}")) * SCEN.dt)
        assert math.isclose(m[f"time_at_limit_{lim}_s"], t, rel_tol=1e-15), lim
    # the lowered limits act in the PID run (the intelligent one stays off the current
    # limit): the cases are not trivial
    assert m["time_at_limit_isv_s"] > 0 and m["time_at_limit_um_s"] > 0
    if r.strategy.name != "pid":
        return
    assert m["time_at_limit_isv_s"] > 0 and m["time_at_limit_um_s"] > 0
    assert m["time_at_limit_im_s"] > 0 and m["effort_ema_max_over_limit"] > 1.0


def test_held_motor_current_peaks_at_its_limit_by_hand():
    """While the current limiter holds i_m the state is set to +-i_max exactly
    (engine: ``xn[IX_IM] = clamp * im_max``), so the peak is 10 A and the ratio 1 exactly,
    and it never exceeds the limit at a sample."""
    m = simulate(SCEN, STRATEGIES["pid"], params=LIMITED, log_every=0).metrics()
    assert m["time_at_limit_im_s"] > 0
    assert m["motor_current_max_A"] == 10.0
    assert m["motor_current_max_over_limit"] == 1.0
    assert 0.0 < m["motor_current_rms_A"] < 10.0


def test_at_rest_every_effort_is_zero_by_hand():
    """No command, no load: the loop stays at rest, every effort is exactly 0."""
    sc = SCEN.replace(command=Command("step", amplitude=0.0), load=JerkLoad(enabled=False))
    m = simulate(sc, STRATEGIES["pid"], log_every=0).metrics()
    for name in ("effort_sha_rms_A", "effort_sha_max_A", "effort_ema_rms_V",
                 "effort_ema_max_V", *NEW):
        assert m[name] == 0.0, name
    for lim in ("isv", "xsv", "um", "im"):
        assert m[f"time_at_limit_{lim}_s"] == 0.0


def test_metrics_only_runs_have_them_and_the_defaults_use_table5_limits():
    full = simulate(SCEN, STRATEGIES["pid"])
    only = simulate(SCEN, STRATEGIES["pid"], log_every=0)
    assert full.metrics() == only.metrics()        # the same loop, every sample
    m = only.metrics()
    assert set(NEW) <= set(m)
    # Table 5 limits: 0.2 A (sha.max_current), 270 V, 40 A (ema); ratio = peak / limit
    assert only.effort_limits() == (TABLE5.sha.max_current, TABLE5.ema.max_voltage,
                                    TABLE5.ema.max_current)
    assert m["motor_current_max_over_limit"] == m["motor_current_max_A"] / \
        TABLE5.ema.max_current
