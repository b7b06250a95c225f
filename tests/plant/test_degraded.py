"""Degraded linear plants (SHA in damping mode, EMA free-wheeling) against hand numbers.

Every expected value here is derived by hand in this file (docs/model.md, section
'Degraded modes (linear)') or assembled independently with ``control.interconnect``
from blocks written out below, never taken from :mod:`hasctl.plant.degraded`.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from hasctl import TABLE5
from hasctl.errors import ParameterError
from hasctl.plant import Plant
from hasctl.plant.degraded import SHA_BYPASS_DAMPING, bypass_conductance

S, E, C = TABLE5.sha, TABLE5.ema, TABLE5.surface
N = E.efficiency * E.transmission_ratio  # N_kin = N_force, "paper" efficiency [rad/m]
C_B = 7.0e4  # the documented value [N s/m] (docs/model.md, "Faults"): 3.5 kN / 0.05 m/s
B_EM = E.damping * N * N  # EMA rotor friction reflected to the screw [N s/m]


def _resp(sys, w, inp, out):
    A, B, Cm, _ = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    i, o = list(sys.input_labels).index(inp), list(sys.output_labels).index(out)
    return np.array([Cm[o] @ np.linalg.solve(1j * x * np.eye(A.shape[0]) - A, B[:, i])
                     for x in np.atleast_1d(w)])


def test_constant_is_the_sizing_value():
    # 3.5 kN design load at 0.05 m/s at the attachment (0.5 rad/s at r_c = 0.1 m)
    assert SHA_BYPASS_DAMPING == pytest.approx(3.5e3 / 0.05, rel=1e-15)
    assert 0.05 / C.radius == pytest.approx(0.5)


def test_bypass_conductance_and_range():
    g_b, g_r = bypass_conductance(S, C_B)
    assert g_b == pytest.approx(S.piston_area ** 2 / C_B, rel=1e-15)  # 1/R_b = A_j^2/c_b
    assert g_r == pytest.approx(g_b - S.leakage, rel=1e-15)
    with pytest.raises(ParameterError, match="out of range"):  # leakage alone damps less
        bypass_conductance(S, 1.01 * S.piston_area ** 2 / S.leakage)


def test_damping_mode_impedance_tends_to_cb_plus_piston_damping():
    """-F_s/v_s(jw) of the passivated SHA -> c_b + B_j as w -> 0.

    By hand: piston m_j s v_s = A_j p_f - B_j v_s - F_s, continuity
    (v_j/4E_j) s p_f = -p_f/R_b - A_j v_s. So, exactly and whatever the surface does,
    Z(s) = -F_s/v_s = m_j s + B_j + A_j^2 / ((v_j/4E_j) s + 1/R_b), Z(0) = B_j + c_b.
    Residual bound: |Z(jw) - Z(0)| <= w m_j + c_b w/w_b, with w_b = (4E_j/v_j)/R_b the
    impedance's (slowest, only) pole, since |1/(jwC + G) - 1/G| <= (1/G)(w/w_b).
    Mutation tried: keeping the valve's k_sc in the damping mode
    (A[p_f, p_f] = -g (1/R_b + k_sc)) -> Z(0) = 4.5e4 instead of 8.0e4 N s/m, fails
    (so do the pole and velocity-gain tests below).
    """
    sys = Plant().degraded_linear("damping", "freewheel", bypass_damping=C_B)
    z0 = C_B + S.damping
    w_b = S.pressure_rate_gain * S.piston_area ** 2 / C_B  # ~503 rad/s
    for w in (1e-3, 1e-1, 1.0, 5.0):
        z = -_resp(sys, w, "F_air", "F_s")[0] / _resp(sys, w, "F_air", "v_s")[0]
        bound = w * S.piston_mass + C_B * w / w_b
        # 1e-9 * z0: rounding of the two solves (their ratio cancels the surface dynamics)
        assert abs(z - z0) <= bound + 1e-9 * z0, (w, z, z0, bound)
        if w >= 0.1:  # the residual is the predicted first-order term, not zero by accident
            assert abs(z - z0) >= 0.5 * bound


# ---------------------------------------------------------------- independent assembly
def _blocks(sha: str, ema: str, c_b=C_B):
    """The plant from one block per body, written from docs/model.md Eq. 4-15."""
    g = 4 * S.bulk_modulus / S.chamber_volume
    k_s, k_m = S.connection_stiffness, E.connection_stiffness
    # SHA: inputs u_sv, F_s; outputs x_s; states x_s, v_s, p_f
    leak = S.piston_area ** 2 / c_b if sha == "damping" else S.flow_pressure_gain + S.leakage
    flow = 0.0 if sha == "damping" else S.flow_gain * S.valve_gain
    a = [[0, 1, 0], [0, -S.damping / S.piston_mass, S.piston_area / S.piston_mass],
         [0, -g * S.piston_area, -g * leak]]
    b = [[0, 0], [0, -1 / S.piston_mass], [g * flow, 0]]
    sha_b = control.ss(a, b, [[1, 0, 0]], [[0, 0]], inputs=["u_sv", "F_s"], outputs=["x_s"],
                       name="sha")
    # EMA in screw coordinates: inputs u_m, F_m; states x_m, v_m (, i_m)
    jn = E.rotor_inertia * N
    if ema == "freewheel":
        a = [[0, 1], [0, -E.damping * N / jn]]
        b = [[0, 0], [0, -1 / (N * jn)]]
        cm = [[1, 0]]
    else:
        a = [[0, 1, 0], [0, -E.damping * N / jn, E.torque_constant / jn],
             [0, -E.back_emf_constant * N / E.inductance, -E.resistance / E.inductance]]
        b = [[0, 0], [0, -1 / (N * jn)], [1 / E.inductance, 0]]
        cm = [[1, 0, 0]]
    ema_b = control.ss(a, b, cm, [[0, 0]], inputs=["u_m", "F_m"], outputs=["x_m"], name="ema")
    mc = C.equivalent_mass
    surf = control.ss([[0, 1], [0, 0]], [[0, 0, 0], [1 / mc, 1 / mc, -1 / mc]],
                      [[1, 0], [0, 1]], np.zeros((2, 3)), inputs=["F_s", "F_m", "F_air"],
                      outputs=["x_c", "v_c"], name="surface")
    springs = control.ss([], [], [], [[k_s, 0, -k_s], [0, k_m, -k_m]],
                         inputs=["x_s", "x_m", "x_c"], outputs=["F_s", "F_m"], name="springs")
    return control.interconnect([sha_b, ema_b, surf, springs],
                                inplist=["u_sv", "u_m", "F_air"],
                                outlist=["x_s", "x_m", "x_c", "v_c", "F_s", "F_m"],
                                inputs=["u_sv", "u_m", "F_air"],
                                outputs=["x_s", "x_m", "x_c", "v_c", "F_s", "F_m"],
                                check_unused=False)


CASES = [("active", "freewheel"), ("damping", "active"), ("damping", "freewheel")]


@pytest.mark.parametrize("sha, ema", CASES)
def test_poles_match_independent_assembly(sha, ema):
    ref = _blocks(sha, ema)
    got = Plant().degraded_linear(sha, ema, bypass_damping=C_B)
    p_ref = np.sort_complex(np.linalg.eigvals(np.asarray(ref.A)))
    p_got = np.sort_complex(np.linalg.eigvals(np.asarray(got.A)))
    assert p_got.size == p_ref.size
    # eigenvalues of two 7-8 state realisations of one model: 1e-8 relative to the
    # fastest pole (~2.3e3 rad/s) covers rounding; the rigid-body pole is 0 +- 1e-9
    assert np.allclose(p_got, p_ref, rtol=0, atol=1e-8 * np.max(np.abs(p_ref)))
    w = np.array([1e-2, 10.0, 300.0, 2e3])
    for out in ("x_c", "F_s", "F_m"):
        ref_r = _resp(ref, w, "F_air", out)
        got_r = _resp(got, w, "F_air", out)
        assert np.allclose(got_r, ref_r, rtol=1e-7, atol=0)  # rounding of two solves


def test_velocity_gains_by_hand():
    """Low-frequency velocity gains: at constant velocity the springs carry constant force.

    Passive surface: F_air = -(c_b + B_j + B_m N^2) v. SHA active, EMA free-wheeling:
    A p_f = (B_j + B_em) v and k_sq k_sv u = k_ce p_f + A v. EMA active, SHA damping:
    u = [k_e N + R (B_m N + (c_b + B_j)/N)/k_t] v.
    Mutation tried: dropping the rotor friction of the free-wheeling EMA (A[v_m, v_m] = 0)
    changes the first two gains by 6 % and 10 %, fails.
    """
    w = np.array([1e-4])  # 1e-4 rad/s: residual ~ w/|slowest pole| ~ 3e-6 (poles >= 30 rad/s)
    p = Plant()
    sys = p.degraded_linear("damping", "freewheel", bypass_damping=C_B)
    v = (1j * w * _resp(sys, w, "F_air", "x_c"))[0]
    assert v.real == pytest.approx(-1 / (C_B + S.damping + B_EM), rel=1e-5)
    sys = p.degraded_linear("active", "freewheel")
    kce = S.total_flow_pressure
    hand = S.flow_gain * S.valve_gain / (S.piston_area + kce * (S.damping + B_EM) / S.piston_area)
    v = (1j * w * _resp(sys, w, "u_sv", "x_c"))[0]
    assert v.real == pytest.approx(hand, rel=1e-5)
    sys = p.degraded_linear("damping", "active", bypass_damping=C_B)
    volts = (E.back_emf_constant * N + E.resistance
             * (E.damping * N + (C_B + S.damping) / N) / E.torque_constant)
    v = (1j * w * _resp(sys, w, "u_m", "x_c"))[0]
    assert v.real == pytest.approx(1 / volts, rel=1e-5)


def test_signals_and_errors():
    p = Plant()
    sys = p.degraded_linear("active", "freewheel")
    assert "i_m" not in sys.state_labels and list(sys.input_labels) == ["u_sv", "F_air"]
    sys = p.degraded_linear("damping", "active")
    assert list(sys.input_labels) == ["u_m", "F_air"] and "F_fight" in sys.output_labels
    # both lanes active: exactly the coupled linear plant
    assert np.array_equal(np.asarray(p.degraded_linear().A), np.asarray(p.linear().A))
    with pytest.raises(ParameterError, match="allowed"):
        p.degraded_linear("bypass")
    with pytest.raises(ParameterError, match="allowed"):
        p.degraded_linear(ema="open")
