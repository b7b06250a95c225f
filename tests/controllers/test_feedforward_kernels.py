"""The compiled feed-forward kernels against the frequency-domain feed-forward filters.

``hasctl.controllers.kernels.inversion`` (``ff_sha``, ``ff_ema``, ``predicted_share``:
compiled, time domain, reading the packed design model) and
``hasctl.analysis.feedforward_benefit.feedforward_filters`` (numpy, ``u_ff/x_tr`` at
``s = j w``, reading the parameter dataclasses) are two implementations of the same
Eq. 18/19 (docs/model.md, section 'Feed-forward'). Along the complex exponential
trajectory ``x = X e^{st}`` (``X = 1``, ``t = 0``): ``v = s``, ``a = s^2``, ``j = s^3``;
the kernels are real and linear in ``(x, v, a, j)`` (through ``predicted_share``), so
``kernel(Re) + 1j kernel(Im)`` must equal the filter.

Each kernel is also checked once against the docstring's equations with Table 5's
numbers written out by hand, and the controller step is checked to feed the kernels
with its trajectory outputs and the right actuator's load.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hasctl.analysis.feedforward_benefit import feedforward_filters
from hasctl.controllers.kernels.inversion import ff_ema, ff_sha, predicted_share
from hasctl.controllers.kernels.layout import (
    N_OUT,
    O_ATR,
    O_FFM,
    O_FFS,
    O_JTR,
    O_U1,
    O_U2,
    O_UM,
    O_USV,
    O_VTR,
    O_XTR,
    pack_controller,
)
from hasctl.controllers.kernels.step import controller_step
from hasctl.controllers.strategies import STRATEGIES
from hasctl.parameters import TABLE5
from hasctl.plant import PlantOptions
from hasctl.plant.layout import N_MEAS, pack_parameters

# Table 5 with an air-load spring and unequal connection stiffnesses: the load shares are
# k_s/(k_s + k_ms) = 1/4 (SHA) and k_ms/(k_s + k_ms) = 3/4 (EMA); K_aero = 2e6 N/m puts
# sqrt(K_aero/M_c) = 58 rad/s among the test frequencies
LOADED = TABLE5.replace(surface__aero_stiffness=2.0e6, sha__connection_stiffness=1.0e8,
                        ema__connection_stiffness=3.0e8)
PARAMS = {"table5": TABLE5, "loaded": LOADED}
EFFICIENCY = ("paper", "physical")
W = (0.1, 1.0, 10.0, 58.0, 100.0, 1000.0)      # [rad/s]


def _kernels_at(w, d):
    """``u_sv_ff/x_tr`` [A/m] and ``u_m_ff/x_tr`` [V/m] of the kernels at ``s = j w``."""
    s = 1j * w
    u = []
    for part in (np.real, np.imag):
        x, v, a, j = (float(part(s ** n)) for n in range(4))
        f_s, df_s, f_m, df_m = predicted_share(x, v, a, j, d)
        u.append((ff_sha(v, a, j, f_s, df_s, d), ff_ema(v, a, j, f_m, df_m, d)))
    return complex(u[0][0], u[1][0]), complex(u[0][1], u[1][1])


@pytest.mark.parametrize("efficiency", EFFICIENCY)
@pytest.mark.parametrize("which", PARAMS)
def test_kernels_equal_frequency_domain_filters(which, efficiency):
    params, opts = PARAMS[which], PlantOptions(efficiency=efficiency)
    d = pack_parameters(params, opts)
    f_sha, f_ema = feedforward_filters(np.array(W), params, opts)
    for k, w in enumerate(W):
        k_sha, k_ema = _kernels_at(w, d)
        # same rational function, different order of operations: each side carries a few
        # roundings (<= 2^-53 = 1.1e-16 each) of terms no larger than 1.2 |u| (next test);
        # the worst cancellation is inside the load at 58 rad/s (M_c w^2 = 2.02e6 against
        # K_aero = 2e6: 1 %, i.e. x100), so <= ~1e-14; 1e-12 keeps a 100x margin (measured
        # 2.3e-16), while a dropped or wrong term changes u by > 1 % at some frequency
        assert abs(k_sha - f_sha[k]) <= 1e-12 * abs(f_sha[k]), (w, k_sha, f_sha[k])
        assert abs(k_ema - f_ema[k]) <= 1e-12 * abs(f_ema[k]), (w, k_ema, f_ema[k])


def test_every_term_matters_at_some_test_frequency():
    """The comparison above is only as strong as each term's weight: every term of the
    loaded SHA and EMA filters exceeds 1 % of |u_ff| at some w of W (hand-listed terms
    of Eq. 18/19, evaluated here with numpy from the dataclasses; measured minimum 1.8 %),
    and none exceeds 1.2 |u_ff| (no large cancellation between terms)."""
    p = LOADED
    sh, em, su = p.sha, p.ema, p.surface
    for eff in EFFICIENCY:
        n_kin = em.transmission_ratio * (em.efficiency if eff == "paper" else 1.0)
        n_force = em.efficiency * em.transmission_ratio
        for name, share in (("sha", 0.25), ("ema", 0.75)):
            biggest = {}
            for w in W:
                s = 1j * w
                load = share * (su.inertia / su.radius ** 2 * s ** 2 + su.aero_stiffness)
                if name == "sha":
                    c = sh.chamber_volume / (4 * sh.bulk_modulus)
                    kce = sh.flow_pressure_gain + sh.leakage
                    g = 1 / (sh.valve_gain * sh.flow_gain)
                    terms = [sh.piston_area * s, c * sh.piston_mass * s ** 3 / sh.piston_area,
                             c * sh.damping * s ** 2 / sh.piston_area,
                             c * s * load / sh.piston_area,
                             kce * sh.piston_mass * s ** 2 / sh.piston_area,
                             kce * sh.damping * s / sh.piston_area, kce * load / sh.piston_area]
                    terms = [g * t for t in terms]
                else:
                    kt = em.torque_constant
                    terms = [em.back_emf_constant * n_kin * s,
                             em.resistance * em.rotor_inertia * n_kin * s ** 2 / kt,
                             em.resistance * em.damping * n_kin * s / kt,
                             em.resistance * load / n_force / kt,
                             em.inductance * em.rotor_inertia * n_kin * s ** 3 / kt,
                             em.inductance * em.damping * n_kin * s ** 2 / kt,
                             em.inductance * s * load / n_force / kt]
                total = abs(sum(terms))
                for q, t in enumerate(terms):
                    biggest[q] = max(biggest.get(q, 0.0), abs(t) / total)
                    assert abs(t) <= 1.2 * total, (name, eff, w, q)
            assert min(biggest.values()) > 1e-2, (name, eff, biggest)


# ---- hand checks of the docstring equations, Table 5 numbers written out -------------

V, A, J, F, DF = 0.01, 0.2, 3.0, 500.0, 2.0e4   # [m/s], [m/s^2], [m/s^3], [N], [N/s]


def test_ff_sha_hand_value():
    d = pack_parameters(TABLE5, PlantOptions())
    # Table 5: k_sv 3.04e-4 m/A, k_sq 2.7 m^2/s, k_ce = 1.75e-11 + 1e-11 = 2.75e-11,
    # A_j 1.1e-3 m^2, v_j 1.1e-4 m^3, E_j 8e8 Pa, m_j 25 kg, B_j 1e4 N s/m
    load = 25 * A + 1e4 * V + F            # 5 + 100 + 500 = 605 N
    dload = 25 * J + 1e4 * A + DF          # 75 + 2000 + 20000 = 22075 N/s
    q = 1.1e-3 * V + (1.1e-4 / (4 * 8e8) * dload + 2.75e-11 * load) / 1.1e-3
    # = 1.1e-5 + (7.588281e-10 + 1.66375e-8) / 1.1e-3 = 2.6814844e-5 m^3/s
    u = q / (3.04e-4 * 2.7)                # = 2.6814844e-5 / 8.208e-4 = 0.03266916 A
    assert math.isclose(u, 0.03266916, rel_tol=1e-6)         # the 7 digits written above
    # the literals are the dataclass values, so only a few roundings apart: 1e-13
    assert math.isclose(ff_sha(V, A, J, F, DF, d), u, rel_tol=1e-13)


@pytest.mark.parametrize("efficiency, n_kin", [("paper", 0.9 * 1256.0),
                                               ("physical", 1256.0)])
def test_ff_ema_hand_value(efficiency, n_kin):
    d = pack_parameters(TABLE5, PlantOptions(efficiency=efficiency))
    n_force = 0.9 * 1256.0                 # eta_m k_gm = 1130.4 rad/m in both placements
    # Table 5: j_m 1.136e-3 kg m^2, B_m 4e-3 N m s/rad, k_t 0.64 N m/A, k_e 0.161 V s/rad,
    # R_m 0.54 ohm, L_m 4.13e-3 H
    i = (1.136e-3 * n_kin * A + 4e-3 * n_kin * V + F / n_force) / 0.64
    di = (1.136e-3 * n_kin * J + 4e-3 * n_kin * A + DF / n_force) / 0.64
    u = 0.161 * n_kin * V + 0.54 * i + 4.13e-3 * di
    # paper: i = (0.256827 + 0.045216 + 0.442321) / 0.64 = 1.163069 A,
    #        di = (3.852403 + 0.904320 + 17.692852) / 0.64 = 35.077461 A/s,
    #        u = 1.819944 + 0.628057 + 0.144870 = 2.592871 V
    if efficiency == "paper":
        assert math.isclose(u, 2.592871, rel_tol=1e-6)        # the 7 digits written above
    assert math.isclose(ff_ema(V, A, J, F, DF, d), u, rel_tol=1e-13)   # roundings only


def test_predicted_share_hand_value():
    d = pack_parameters(LOADED, PlantOptions())
    x = 1e-3
    f_s, df_s, f_m, df_m = predicted_share(x, V, A, J, d)
    # M_c = j_c / r_c^2 = 6 / 0.01 = 600 kg, K_aero = 2e6 N/m, shares 1/4 and 3/4:
    # load = 600 * 0.2 + 2e6 * 1e-3 = 2120 N, rate = 600 * 3 + 2e6 * 0.01 = 21800 N/s
    for got, want in ((f_s, 530.0), (df_s, 5450.0), (f_m, 1590.0), (df_m, 16350.0)):
        assert math.isclose(got, want, rel_tol=1e-14)   # 3-4 roundings of exact values


def test_equal_stiffness_shares_are_half():
    d = pack_parameters(TABLE5, PlantOptions())
    f_s, df_s, f_m, df_m = predicted_share(0.0, 0.0, A, J, d)
    # Table 5 (k_s = k_ms, K_aero = 0): half of M_c a = 60 N and of M_c j = 900 N/s each
    # (M_c = 6 / 0.1^2 carries the rounding of 0.1^2: 1e-15)
    for got, want in zip((f_s, df_s, f_m, df_m), (60.0, 900.0, 60.0, 900.0), strict=True):
        assert math.isclose(got, want, rel_tol=1e-15)
    assert f_s == f_m and df_s == df_m          # equal shares: bit-identical


# ---- the controller step feeds the kernels -------------------------------------------

def _ff_reference(v, a, j, f_s, df_s, f_m, df_m, params, efficiency):
    """Eq. 18/19 from the dataclasses (numpy, not the kernels)."""
    sh, em = params.sha, params.ema
    n_kin = em.transmission_ratio * (em.efficiency if efficiency == "paper" else 1.0)
    n_force = em.efficiency * em.transmission_ratio
    load = sh.piston_mass * a + sh.damping * v + f_s
    dload = sh.piston_mass * j + sh.damping * a + df_s
    q = sh.piston_area * v + (sh.chamber_volume / (4 * sh.bulk_modulus) * dload
                              + (sh.flow_pressure_gain + sh.leakage) * load) / sh.piston_area
    u_sv = q / (sh.valve_gain * sh.flow_gain)
    jn = em.rotor_inertia * n_kin
    i = (jn * a + em.damping * n_kin * v + f_m / n_force) / em.torque_constant
    di = (jn * j + em.damping * n_kin * a + df_m / n_force) / em.torque_constant
    u_m = em.back_emf_constant * n_kin * v + em.resistance * i + em.inductance * di
    return u_sv, u_m


@pytest.mark.parametrize("efficiency", EFFICIENCY)
def test_controller_step_feeds_predicted_loads_to_the_kernels(efficiency):
    """pid+traj+ff on a 1 mm step, measurements at the trajectory (zero position error):
    the step's u_ff_sv, u_ff_m equal Eq. 18/19 along its own trajectory outputs with the
    predicted shares of the *design model* (LOADED: 1/4 to the SHA, 3/4 to the EMA)."""
    dt = 1e-4
    st = STRATEGIES["pid+traj+ff"]
    cp, cs, tables = pack_controller(st, dt)
    d = pack_parameters(LOADED, PlantOptions(efficiency=efficiency))
    out = np.zeros(N_OUT)
    y = np.zeros(N_MEAS)
    m_c, k_a = 600.0, 2.0e6                    # LOADED surface [kg], [N/m]
    seen = 0
    for _k in range(200):
        x_tr = cs[0]                                         # trajectory state (layout S_TR)
        y[0] = y[1] = x_tr                                   # x_s = x_m = x_tr: no PID action
        controller_step(1e-3, y, d, cp, cs, *tables, out)
        assert out[O_XTR] == x_tr
        v, a, j = out[O_VTR], out[O_ATR], out[O_JTR]
        load, rate = m_c * a + k_a * x_tr, m_c * j + k_a * v
        u_sv, u_m = _ff_reference(v, a, j, 0.25 * load, 0.25 * rate, 0.75 * load,
                                  0.75 * rate, LOADED, efficiency)
        # same formula, different association of the products: 1e-12 relative
        assert math.isclose(out[O_FFS], u_sv, rel_tol=1e-12)
        assert math.isclose(out[O_FFM], u_m, rel_tol=1e-12)
        assert out[O_U1] == 0.0 and out[O_U2] == 0.0
        # no force loop: the command is the feed-forward alone (+ zero PID)
        assert out[O_USV] == out[O_FFS] and out[O_UM] == out[O_FFM]
        seen += abs(j) > 0 and abs(a) > 0
    assert seen > 100                          # the trajectory moved: jerk and acceleration


def test_measured_load_feedforward_uses_own_force_and_its_rate():
    """ff_load = "measured": each kernel gets its own measured force and the Tustin
    filtered rate, b F at the first sample from rest (b = 2 w_d / (2 + w_d dt))."""
    dt = 1e-4
    st = STRATEGIES["pid+traj+ff"].replace(ff_load="measured")
    cp, cs, tables = pack_controller(st, dt)
    d = pack_parameters(LOADED, PlantOptions())
    y = np.zeros(N_MEAS)
    y[2], y[3] = 300.0, -700.0                 # F_s, F_m [N]
    out = np.zeros(N_OUT)
    controller_step(0.0, y, d, cp, cs, *tables, out)   # trajectory at rest: v = a = j = 0
    w_d = st.force.omega_d
    b = 2 * w_d / (2 + w_d * dt)
    u_sv, u_m = _ff_reference(0.0, 0.0, 0.0, 300.0, b * 300.0, -700.0, -700.0 * b,
                              LOADED, "paper")
    assert math.isclose(out[O_FFS], u_sv, rel_tol=1e-12)   # roundings only
    assert math.isclose(out[O_FFM], u_m, rel_tol=1e-12)
