"""The plant: nonlinear rhs vs analytic linear model, hand-derived coefficients, options."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.signal

import hasctl
from hasctl import TABLE5, ParameterError, Plant, PlantOptions
from hasctl.plant import rhs

S, E, C = TABLE5.sha, TABLE5.ema, TABLE5.surface


def _rel_close(a, b, rtol):
    """Element-wise comparison scaled by the largest entry of each row."""
    a, b = np.asarray(a), np.asarray(b)
    scale = np.maximum(np.max(np.abs(b), axis=1, keepdims=True), 1e-300)
    return np.max(np.abs(a - b) / scale) <= rtol


@pytest.mark.parametrize("options", [PlantOptions(), PlantOptions(valve_law="orifice"),
                                     PlantOptions(efficiency="physical"),
                                     PlantOptions(limits=False)])
def test_linearize_nonlinear_equals_analytic_linear(options):
    plant = Plant(TABLE5, options)
    lin = plant.linear()
    # trim point: everything centred and at rest, any common position is an equilibrium
    x0 = np.zeros(8)
    x0[[0, 3, 6]] = 2e-3
    num = control.linearize(plant.nonlinear(), x0, np.zeros(3), copy_names=True)
    # The model is linear about this point (limits inactive, orifice law has zero
    # pressure-flow slope at null), so central/forward differences are exact up to
    # rounding of O(1e-16 * |x| / eps): 1e-6 relative per row is ample.
    for M in ("A", "B", "C", "D"):
        a = getattr(num, M)
        b = getattr(lin, M)
        if not np.any(b):
            assert np.max(np.abs(a)) < 1e-6
        else:
            assert _rel_close(a, b, 1e-6), M
    assert list(num.output_labels) == list(lin.output_labels)


def test_one_rigid_body_mode(plant):
    ev = np.linalg.eigvals(plant.linear().A)
    # the smallest non-rigid mode is ~140 rad/s; 1e-6 rad/s separates a true zero
    # from rounding (|ev| of the rigid mode here is ~1e-9 or less)
    assert np.sum(np.abs(ev) < 1e-6) == 1
    assert np.all(ev.real[np.abs(ev) >= 1e-6] < 0)
    # with the air-load spring the assembly is held: no zero mode
    ev2 = np.linalg.eigvals(Plant(TABLE5.replace(surface__aero_stiffness=1e6)).linear().A)
    assert np.sum(np.abs(ev2) < 1e-6) == 0


def _sha_blocked_den():
    """Corrected Eq. 11 (docs/model.md, 'SHA third-order form'), x_c = 0: monic char. poly."""
    m, B, A, V, E4 = S.piston_mass, S.damping, S.piston_area, S.chamber_volume, 4 * S.bulk_modulus
    ks, kce = S.connection_stiffness, S.flow_pressure_gain + S.leakage
    return np.array([1.0,
                     (E4 * m * kce + B * V) / (m * V),
                     (E4 * A**2 + E4 * B * kce + ks * V) / (m * V),
                     E4 * ks * kce / (m * V)]), A * E4 * S.flow_gain * S.valve_gain / (m * V)


def test_sha_blocked_tf_hand_coefficients(plant, slycot_mode):
    den, sigma1 = _sha_blocked_den()
    tf = plant.sha_tf("blocked")
    # hand coefficients are exact algebra; 1e-9 relative covers the balancing and
    # time-scaling round trip in ss_to_tf (condition of a 3rd-order companion form)
    np.testing.assert_allclose(tf.den[0][0], den, rtol=1e-9)
    np.testing.assert_allclose(tf.num[0][0], [sigma1], rtol=1e-9)


def test_third_order_form_has_same_poles(plant):
    """Corrected Eq. 11 in companion form (states x_s, x_s', x_s'') vs first-order form."""
    den, _ = _sha_blocked_den()
    comp = np.array([[0, 1, 0], [0, 0, 1], [-den[3], -den[2], -den[1]]])
    p3 = np.sort_complex(np.linalg.eigvals(comp))
    p1 = np.sort_complex(np.linalg.eigvals(plant.sha_linear("blocked").A))
    # two independent eigen-solves of 3x3 matrices with entries spanning 1e9:
    # agreement to 1e-9 of the largest pole magnitude is rounding level
    np.testing.assert_allclose(p3, p1, atol=1e-9 * np.max(np.abs(p1)))


def test_ema_blocked_tf_matches_paper_eq16(plant, slycot_mode):
    """Paper's f2, sigma2 (Eq. 16; docs/model.md, 'EMA transfer function') with x_c = 0."""
    N = E.efficiency * E.transmission_ratio
    L, R, J, Bm = E.inductance, E.resistance, E.rotor_inertia, E.damping
    ke, kt, kms = E.back_emf_constant, E.torque_constant, E.connection_stiffness
    den = [1.0, (Bm * L + J * R) / (J * L),
           (kt * ke * N**2 + L * kms + R * Bm * N**2) / (L * J * N**2),
           R * kms / (L * J * N**2)]
    sigma2 = kt / (L * J * N)
    tf = plant.ema_tf("blocked")
    np.testing.assert_allclose(tf.den[0][0], den, rtol=1e-9)  # as above
    np.testing.assert_allclose(tf.num[0][0], [sigma2], rtol=1e-9)


@pytest.mark.parametrize("inp, out", [("u_sv", "x_c"), ("u_m", "F_fight"), ("F_air", "theta_c"),
                                      ("u_sv", "F_s")])
def test_coupled_tf_frequency_response_matches_direct_solve(plant, slycot_mode, inp, out):
    """ss_to_tf vs C (jwI - A)^-1 B computed directly with numpy (second route)."""
    lin = plant.linear()
    tf = plant.tf(inp, out)
    i = list(lin.input_labels).index(inp)
    o = list(lin.output_labels).index(out)
    for w in (3.0, 90.0, 480.0, 2000.0, 9000.0):
        direct = lin.C[o] @ np.linalg.solve(1j * w * np.eye(8) - lin.A, lin.B[:, i])
        got = np.polyval(tf.num[0][0], 1j * w) / np.polyval(tf.den[0][0], 1j * w)
        # both are O(1e-12)-accurate evaluations; 1e-7 relative allows for the
        # polynomial evaluation near the lightly damped 500 rad/s resonance
        assert abs(got - direct) <= 1e-7 * abs(direct), w
    # the denominator's roots are the open-loop eigenvalues (rigid-body mode included)
    roots = np.sort_complex(np.roots(tf.den[0][0]))
    ev = np.sort_complex(np.linalg.eigvals(lin.A))
    np.testing.assert_allclose(roots, ev, atol=1e-6 * np.max(np.abs(ev)))


def test_scipy_path_of_python_control_agrees_without_slycot(plant, monkeypatch):
    """Without slycot python-control uses scipy.signal.ss2tf: right (docs/model.md, pitfall 1)."""
    import sys

    import control.exception
    monkeypatch.setitem(sys.modules, "slycot", None)
    monkeypatch.setattr(control.exception, "slycot_installed", False)
    ref = control.tf(plant.sha_linear("blocked")[0, 0])
    ours = plant.sha_tf("blocked")
    np.testing.assert_allclose(ours.den[0][0], ref.den[0][0], rtol=1e-8)  # scipy rounding
    num_ref = np.trim_zeros(np.where(np.abs(ref.num[0][0]) < 1e-6 * np.max(
        np.abs(ref.num[0][0])), 0, ref.num[0][0]), "f")
    np.testing.assert_allclose(ours.num[0][0], num_ref, rtol=1e-8)


def test_scipy_ss2tf_on_unscaled_model_gives_same_static_gain(plant):
    """Independent route: scipy.signal.ss2tf on the SI realisation (no balancing)."""
    sys_ = plant.sha_linear("blocked")
    num, den = scipy.signal.ss2tf(sys_.A, sys_.B, sys_.C[[0]], sys_.D[[0]])
    k_ref = num[0][-1] / den[-1]
    k_ours = plant.sha_tf("blocked").dcgain()
    # DC gain A k_sq k_sv /(k_ce k_s) ~ 3.3e-4 m/A; scipy's unbalanced poly() loses
    # a few digits on 1e9-scale coefficients, hence 1e-6
    assert k_ours == pytest.approx(k_ref, rel=1e-6)
    hand = S.piston_area * S.flow_gain * S.valve_gain / (S.total_flow_pressure *
                                                         S.connection_stiffness)
    assert k_ours == pytest.approx(hand, rel=1e-9)


@pytest.mark.parametrize("efficiency", ["paper", "physical"])
def test_efficiency_placement_no_load_speed(efficiency):
    """EMA alone on the free surface, steady velocity per volt, derived by hand.

    Steady state: i = (u - k_e N_kin v)/R and k_t i = B_m N_kin v (no load force at
    constant velocity), so v/u = k_t / (N_kin (R B_m + k_t k_e)).
    """
    plant = Plant(TABLE5, PlantOptions(efficiency=efficiency))
    n_kin = E.transmission_ratio * (E.efficiency if efficiency == "paper" else 1.0)
    hand = E.torque_constant / (n_kin * (E.resistance * E.damping
                                         + E.torque_constant * E.back_emf_constant))
    tf = plant.ema_tf("free", output="v_m")  # has a cancelling pole/zero at s = 0
    v_over_u = abs(np.polyval(tf.num[0][0], 1e-3j) / np.polyval(tf.den[0][0], 1e-3j))
    # at 1e-3 rad/s, three decades below the slowest pole (~120 rad/s), the
    # response equals the static gain to (1e-3/120)^2 ~ 1e-10; 1e-8 allows rounding
    assert v_over_u == pytest.approx(hand, rel=1e-8)


def test_orifice_flow_law_hand_values():
    p = Plant(TABLE5, PlantOptions(valve_law="orifice")).p
    ps = S.supply_pressure - S.return_pressure
    x_sv, p_f = 2e-5, 5e6
    hand = S.flow_gain * x_sv * np.sqrt((ps - p_f) / ps) - S.flow_pressure_gain * p_f
    assert rhs.valve_flow(x_sv, p_f, p) == pytest.approx(hand, rel=1e-14)
    # negative opening: the pressure drop is ps + p_f
    hand_neg = S.flow_gain * -x_sv * np.sqrt((ps + p_f) / ps) - S.flow_pressure_gain * p_f
    assert rhs.valve_flow(-x_sv, p_f, p) == pytest.approx(hand_neg, rel=1e-14)
    # load pressure above supply reverses the flow (signed root), it is not clipped
    assert rhs.valve_flow(x_sv, 1.2 * ps, p) < 0
    # null-point flow gain equals k_sq (calibration), by central difference
    h = 1e-9
    gain = (rhs.valve_flow(h, 0.0, p) - rhs.valve_flow(-h, 0.0, p)) / (2 * h)
    assert gain == pytest.approx(S.flow_gain, rel=1e-9)


def test_orifice_operating_point_coefficients_by_finite_difference():
    from hasctl.plant.linear import orifice_coefficients
    p = Plant(TABLE5, PlantOptions(valve_law="orifice")).p
    pl = 0.5 * (S.supply_pressure - S.return_pressure)
    kq, kc = orifice_coefficients(S, pl)
    x0 = S.total_flow_pressure * pl / kq
    # the operating point is a steady state: valve flow equals the leakage k_ac p_L
    assert rhs.valve_flow(x0, pl, p) == pytest.approx(S.leakage * pl, rel=1e-9)
    hx, hp = 1e-9, 1.0
    kq_fd = (rhs.valve_flow(x0 + hx, pl, p) - rhs.valve_flow(x0 - hx, pl, p)) / (2 * hx)
    kc_fd = -(rhs.valve_flow(x0, pl + hp, p) - rhs.valve_flow(x0, pl - hp, p)) / (2 * hp)
    assert kq == pytest.approx(kq_fd, rel=1e-6)  # central differences, O(h^2) + rounding
    assert kc == pytest.approx(kc_fd, rel=1e-5)
    with pytest.raises(ParameterError, match="load_pressure"):
        orifice_coefficients(S, 2 * S.supply_pressure)


def test_limits_are_explicit_saturations():
    on = Plant(TABLE5, PlantOptions(limits=True))
    off = Plant(TABLE5, PlantOptions(limits=False))
    x = np.zeros(8)
    big = np.array([1.0, 1000.0, 0.0])  # 1 A, 1000 V: beyond both limits
    sat = np.array([S.max_current, E.max_voltage, 0.0])
    np.testing.assert_array_equal(on.derivative(x, big), on.derivative(x, sat))
    assert not np.allclose(off.derivative(x, big), off.derivative(x, sat))
    # spool stroke: raise the current limit so that the stroke limit binds
    p2 = TABLE5.replace(sha__max_current=10.0)
    pl2 = Plant(p2)
    stroke_current = S.max_spool_stroke / S.valve_gain
    np.testing.assert_array_equal(pl2.derivative(x, np.array([5.0, 0, 0])),
                                  pl2.derivative(x, np.array([stroke_current, 0, 0])))
    flags = np.zeros(4)
    rhs.limit_activity(x, big, on.p, flags)
    np.testing.assert_array_equal(flags, [1, 0, 1, 0])
    # motor current at its limit and the voltage pushing further: held
    x_i = np.zeros(8)
    x_i[5] = E.max_current
    assert on.derivative(x_i, np.array([0, 200.0, 0]))[5] == 0.0
    assert off.derivative(x_i, np.array([0, 200.0, 0]))[5] > 0.0
    # ... but it may always decrease
    assert on.derivative(x_i, np.array([0, -200.0, 0]))[5] < 0.0


def test_air_load_sign_and_spring():
    plant = Plant(TABLE5.replace(surface__aero_stiffness=2e6))
    x = np.zeros(8)
    x[6] = 1e-3  # surface displaced, actuators too -> no connection force
    x[0] = x[3] = 1e-3
    d = plant.derivative(x, np.array([0, 0, 1000.0]))
    # M_c dv_c/dt = -K_aero x_c - F_air = -2e6*1e-3 - 1000 = -3000 N
    assert d[7] == pytest.approx(-3000.0 / 600.0, rel=1e-12)


def test_nonlinear_small_signal_matches_linear_response(plant):
    """input_output_response of nlsys vs forced_response of linear(), tight LSODA."""
    t = np.linspace(0, 0.05, 501)
    u = np.zeros((3, t.size))
    u[0] = 0.02 * np.sin(2 * np.pi * 20 * t)   # 20 mA, far below the 0.2 A limit
    u[1] = 5.0 * np.sin(2 * np.pi * 7 * t)     # 5 V
    nl = control.input_output_response(plant.nonlinear(), t, u, np.zeros(8),
                                       solve_ivp_method="LSODA",
                                       solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-14,
                                                         "max_step": 1e-4})
    lin = control.forced_response(plant.linear(), t, u, np.zeros(8))
    k = list(plant.linear().output_labels).index("F_fight")
    ref = lin.outputs[k]
    # the plant is linear at small signal; forced_response interpolates inputs
    # linearly between samples (exact for ZOH-free smooth inputs to ~(dt w)^2 =
    # 1e-3 relative at 20 Hz with dt = 1e-4 s), hence 1 % of the peak
    assert np.max(np.abs(nl.outputs[k] - ref)) <= 1e-2 * np.max(np.abs(ref))


def test_plant_bad_input():
    with pytest.raises(ParameterError, match="valve_law = 'orifise'.*did you mean 'orifice'"):
        PlantOptions(valve_law="orifise")
    with pytest.raises(ParameterError, match="efficiency"):
        PlantOptions(efficiency="ideal")
    with pytest.raises(ParameterError, match="must be a HASParameters"):
        Plant({"sha": {}})
    with pytest.raises(ParameterError, match="surface = 'fixed'"):
        hasctl.Plant().sha_linear("fixed")
    with pytest.raises(ParameterError, match="shape"):
        hasctl.Plant().derivative(np.zeros(7), np.zeros(3))
    with pytest.raises(ParameterError, match="needs valve_law='orifice'"):
        hasctl.Plant().linear(load_pressure=1e6)
    with pytest.raises(ParameterError, match="unknown output signal 'F_fite'.*'F_fight'"):
        hasctl.Plant().tf("u_sv", "F_fite")
