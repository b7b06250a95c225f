"""Gang of four and command response against independent computations."""

import numpy as np
import pytest
import scipy.integrate

from hasctl.analysis import closed_loop, freqresp
from hasctl.analysis.closedloop import command_response, command_system, gang_of_four


@pytest.mark.parametrize("loop", ["sha", "ema"])
def test_gang_of_four_matches_full_interconnection(loop):
    # T, PS, CS from the broken loop (L = C P formula) must equal the transfer
    # functions of the fully closed interconnection (a different assembly)
    w = np.logspace(-2, 4, 200)
    g = gang_of_four(loop=loop, w=w)
    cl = closed_loop()
    r, d, x, u = (("x_ref_s", "d_sv", "x_s", "u_sv") if loop == "sha"
                  else ("x_ref_m", "d_m", "x_m", "u_m"))
    # both are double-precision evaluations of 12-state models: 1e-7 relative
    np.testing.assert_allclose(g.T, freqresp(cl, w, r, x), rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(g.PS, freqresp(cl, w, d, x), rtol=1e-7, atol=1e-14)
    np.testing.assert_allclose(g.CS, freqresp(cl, w, r, u), rtol=1e-7, atol=1e-9)


def test_step_response_against_radau():
    sys = command_system()
    res = command_response(t_final=0.5)
    A, B, C = np.asarray(sys.A), np.asarray(sys.B)[:, 0], np.asarray(sys.C)
    sol = scipy.integrate.solve_ivp(lambda t, x: A @ x + B, (0, 0.5), np.zeros(A.shape[0]),
                                    method="Radau", rtol=1e-10, atol=1e-14, t_eval=res.t,
                                    jac=lambda t, x: A)
    y = C @ sol.y
    # Radau at rtol 1e-10 vs exact ZOH (expm) solution: agreement to ~1e-7 of the peak
    np.testing.assert_allclose(res.step_theta, y[0], atol=1e-6)
    np.testing.assert_allclose(res.step_fight, y[1], atol=1e-6 * np.max(np.abs(y[1])))
    # rise time 10-90 % from the Radau samples (dt = 1e-4 s resolution)
    yf = 1.0
    t10 = res.t[np.argmax(y[0] >= 0.1 * yf)]
    t90 = res.t[np.argmax(y[0] >= 0.9 * yf)]
    assert res.step_info["RiseTime"] == pytest.approx(t90 - t10, abs=2e-4)  # 2 samples
    assert res.step_info["Overshoot"] == pytest.approx(100 * (y[0].max() - 1), abs=1e-3)


def test_bandwidth_against_root_refinement():
    from scipy.optimize import brentq
    res = command_response()
    sys = command_system()

    def mag_db(lw):
        return 20 * np.log10(abs(freqresp(sys, [10 ** lw], 0, "theta_c")[0])) + 3.0
    lo = np.log10(res.bandwidth_3db_rad_s) - 0.05
    wb = 10 ** brentq(mag_db, lo, lo + 0.1, xtol=1e-12)
    # the report interpolates linearly in log w between 0.6 %-spaced grid points
    assert res.bandwidth_3db_rad_s == pytest.approx(wb, rel=1e-3)
    assert res.dc_theta == pytest.approx(1.0, abs=1e-9)  # integrators: zero DC error


def test_sha_sees_blocked_load_with_ema_loop_closed():
    """Hand model of the report's explanation: at DC the EMA integrator pins x_m = 0, so the
    SHA pushes on the series attachments k_eff = k_s k_ms/(k_s + k_ms); the valve flow then
    only feeds leakage: x_s/u_sv(0) = k_sq k_sv A / (k_ce k_eff)."""
    from hasctl.parameters import TABLE5 as p
    g = gang_of_four(loop="sha", w=np.array([1e-7]))
    k_eff = 1 / (1 / p.sha.connection_stiffness + 1 / p.ema.connection_stiffness)
    k_ce = p.sha.flow_pressure_gain + p.sha.leakage
    ref = p.sha.flow_gain * p.sha.valve_gain * p.sha.piston_area / (k_ce * k_eff)
    # residual dynamics at 1e-7 rad/s are ~1e-6 relative (slowest pole 0.21 rad/s)
    assert abs(g.P[0]) == pytest.approx(ref, rel=1e-5)
