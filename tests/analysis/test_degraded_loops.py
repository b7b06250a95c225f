"""Survivor loops with the other lane passive: margins and the EMA power-loss step response.

The step response of the SHA alone on the surface with a free-wheeling EMA is checked
against ``scipy.integrate.solve_ivp`` of the linear equations written out here by hand
(docs/model.md Eq. 4-15 and section 'Degraded modes (linear)'), not taken from the package.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hasctl import TABLE5
from hasctl.analysis.interconnect import broken_loop, loop_label, survivor_closed_loop
from hasctl.analysis.margins import loop_margins, python_control_margins
from hasctl.analysis.stability import CASES, loop_analysis
from hasctl.controllers.gains import HAND_TUNED
from hasctl.controllers.tuned import DEFAULT_GAINS

S, E, C = TABLE5.sha, TABLE5.ema, TABLE5.surface
N = E.efficiency * E.transmission_ratio  # "paper" efficiency: N_kin = N_force [rad/m]


def test_labels_and_cases():
    assert loop_label("sha", "passive") == "sha_ema_freewheel"
    assert loop_label("ema", "passive") == "ema_sha_damping"
    assert loop_label("sha", "detached") == "sha_alone"  # the old meaning is unchanged
    assert CASES["sha_ema_freewheel"] == ("sha", "passive")
    assert CASES["ema_sha_damping"] == ("ema", "passive")


@pytest.mark.parametrize("loop", ["sha", "ema"])
def test_passive_margins_match_python_control(loop):
    m = loop_margins(None, DEFAULT_GAINS, loop, "passive")
    ref = python_control_margins(broken_loop(None, DEFAULT_GAINS, loop, "passive"))
    assert m.name == loop_label(loop, "passive") and m.stable
    # two numerical paths (grid + brentq vs polynomial roots of a time-scaled tf):
    # 1e-3 dB / 1e-3 deg / 1e-5 relative is far below anything reported (0.01 dB, 0.1 deg)
    assert m.gain_margin_db == pytest.approx(ref["gain_margin_db"], abs=1e-3)
    assert m.phase_margin_deg == pytest.approx(ref["phase_margin_deg"], abs=1e-3)
    assert m.gain_crossover_rad_s == pytest.approx(ref["gain_crossover_rad_s"], rel=1e-5)


def test_passive_lane_changes_the_loop():
    """The free-wheeling EMA's 1452 kg on the surface lowers the SHA's crossover and PM.

    Today's gains: SHA alone (EMA detached) PM 29.5 deg; with the EMA free-wheeling
    12.6 deg (the issue's concern). The EMA with the SHA damping the surface
    (c_b = 7e4 N s/m) gains phase against the EMA alone (23.9 -> 50.4 deg).
    """
    la = loop_analysis(None, DEFAULT_GAINS, quick=True)
    mg = la.margins
    assert mg["sha_ema_freewheel"].gain_crossover_rad_s < mg["sha_alone"].gain_crossover_rad_s
    assert mg["sha_ema_freewheel"].phase_margin_deg < mg["sha_alone"].phase_margin_deg
    assert mg["ema_sha_damping"].phase_margin_deg > mg["ema_alone"].phase_margin_deg
    d = la.to_dict()
    assert set(d["loops"]) == set(CASES) and set(d["requirements"]["checks"]) == set(CASES)


def _hand_rhs(g):
    """SHA + PID on x_s, free-wheeling EMA, surface; states
    [x_s, v_s, p_f, x_m, v_m, x_c, v_c, z (int e), q (derivative filter)]."""
    gh = 4 * S.bulk_modulus / S.chamber_volume
    kce = S.flow_pressure_gain + S.leakage
    mc = C.equivalent_mass
    jn = E.rotor_inertia * N
    wd = g.omega_d

    def rhs(t, y, x_ref=1e-3):
        x_s, v_s, p_f, x_m, v_m, x_c, v_c, z, q = y
        e = x_ref - x_s
        u = g.kp * e + g.ki * z + g.kd * wd * (e - q)  # kd s/(1+s/wd) = kd wd (1 - wd/(s+wd))
        f_s = S.connection_stiffness * (x_s - x_c)
        f_m = E.connection_stiffness * (x_m - x_c)
        return [v_s, (S.piston_area * p_f - S.damping * v_s - f_s) / S.piston_mass,
                gh * (S.flow_gain * S.valve_gain * u - kce * p_f - S.piston_area * v_s),
                v_m, (-E.damping * N * v_m - f_m / N) / jn,
                v_c, (f_s + f_m) / mc, e, wd * (e - q)]
    return rhs


@pytest.mark.parametrize("gains", [DEFAULT_GAINS, HAND_TUNED], ids=["stored", "hand"])
def test_ema_power_loss_step_matches_solve_ivp(gains):
    """x_ref step of 1 mm to the SHA loop with the EMA free-wheeling: theta_c(t)."""
    sys = survivor_closed_loop(None, gains, "sha")
    t = np.linspace(0.0, 0.5, 501)
    y = control.forced_response(sys, t, np.vstack([1e-3 * np.ones_like(t), 0 * t])).outputs
    th = y[list(sys.output_labels).index("theta_c")]
    xs = y[list(sys.output_labels).index("x_s")]
    sol = solve_ivp(_hand_rhs(gains.sha), (0.0, 0.5), np.zeros(9), t_eval=t, method="Radau",
                    rtol=1e-10, atol=1e-15)
    assert sol.success
    th_ref = sol.y[5] / C.radius
    # a 1 mm step is 10 mrad of the surface; the two integrations (matrix exponential vs
    # Radau at rtol 1e-10) agree to ~4e-14 rad: tolerance 1e-6 of the final value.
    # Mutation tried: the EMA's reflected inertia left out of the hand model
    # (rotor_inertia x 1e-3, a massless free-wheeling screw) -> 49 % (stored gains) and
    # 25 % (hand-tuned) of the peak apart, fails.
    assert np.max(np.abs(th - th_ref)) <= 1e-6 * 1e-2
    assert np.max(np.abs(xs - sol.y[0])) <= 1e-6 * 1e-3
    # integral action on a rigid surface: the closed loop's DC gain from x_ref [m] to
    # theta_c [rad] is exactly 1/radius (10 mrad per mm; rounding of the DC solve, 1e-9),
    # and by 0.5 s the response is within 10 % of it (the stored gains, PM ~12 deg with the
    # EMA free-wheeling, still ring: 5.2 % off; hand-tuned 1.2 %)
    dc = np.asarray(control.dcgain(sys))[list(sys.output_labels).index("theta_c"), 0]
    assert dc * 1e-3 == pytest.approx(1e-2, rel=1e-9)
    assert th[-1] == pytest.approx(1e-2, rel=0.10)
