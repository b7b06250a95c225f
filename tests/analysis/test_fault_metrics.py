"""Fault runs against numbers derived independently of the simulation.

1. A constant position-sensor offset under the intelligent strategy (force loops on):
   the steady force fight from the integrators' steady-state conditions, worked out by
   hand below, against ``steady_force_fight_kN``; and the same offset under pid and
   classical (position loops only) for the comparison the force loop is there for.
2. ``ema-power-loss``: the sampled nonlinear loop (pid strategy, EMA windings open)
   against the linear survivor loop ``sha_ema_freewheel`` of the same gains, both
   continuous (python-control) and sampled exactly as the compiled controller does.

Every tolerance says where it comes from; the mutation that makes each check fail is
noted beside it (each was tried).
"""

from __future__ import annotations

import dataclasses
import functools
from types import SimpleNamespace

import control
import numpy as np
import pytest
from scipy.linalg import expm

from hasctl import TABLE5
from hasctl.analysis.fault_metrics import STEADY_WINDOW_S, fault_metrics, run_fault_pair
from hasctl.analysis.frozen import FrozenGains, frozen_loop, plant_visible_poles
from hasctl.analysis.interconnect import closed_loop, closed_loop_poles, survivor_closed_loop
from hasctl.controllers.gains import GainSet
from hasctl.controllers.strategies import get_strategy
from hasctl.plant import Plant
from hasctl.simulation import simulate
from hasctl.simulation.fault_spec import Fault
from hasctl.simulation.layout import COUNT_NAMES
from hasctl.simulation.scenarios import Command, JerkLoad, Scenario

NO_LOAD = JerkLoad(enabled=False)
K_S, K_MS = TABLE5.sha.connection_stiffness, TABLE5.ema.connection_stiffness
COMPLIANCE = 1.0 / K_S + 1.0 / K_MS        # the two connection springs in series [m/N]

# ---------------------------------------------------------------------------------------
# 1. Sensor offset, intelligent strategy
# ---------------------------------------------------------------------------------------
B = 1e-4          # offset [m] (1 mrad of the surface at r_c = 0.1 m)
T_F = 2.0         # onset [s]: the 30 mrad step at t = 0 has settled (checked below)
DUR = 12.0        # run length [s]: 10 s of fault for poles near -1.2 rad/s

# numpy >= 2.0 calls it trapezoid; numpy 1.26 (the supported minimum) only trapz
_trapezoid = getattr(np, "trapezoid", None) or np.trapz  # noqa: NPY201


GAIN_NAMES = ("Kp_sha", "Ki_sha", "Kd_sha", "Kp_ema", "Ki_ema", "Kd_ema",
              "Kp_fsha", "Ki_fsha", "Kd_fsha", "Kp_fema", "Ki_fema", "Kd_fema")
WINDOW_SIGNALS = ("x_s", "x_ref", "u_1", "u_11")


@functools.cache
def _bias_case(name: str, kind: str) -> SimpleNamespace:
    """The paired run's metrics and what the tests read of it (the full logs, 50 MB a
    run, are not kept)."""
    sc = Scenario("bias", Command("step"), NO_LOAD, duration=DUR,
                  fault=Fault(kind, T_F, B, monitor=False))
    faulted, healthy = run_fault_pair(sc, get_strategy(name))
    t = faulted.t
    win = t >= t[-1] - STEADY_WINDOW_S + 0.5 * sc.dt     # the metric's window
    return SimpleNamespace(
        metrics=fault_metrics(faulted, healthy), counts=faulted.counts.copy(),
        end={n: float(faulted.signal(n)[-1]) for n in GAIN_NAMES},
        t=t[win].copy(), win={n: faulted.signal(n)[win].copy() for n in WINDOW_SIGNALS},
        theta_healthy_onset=float(healthy.signal("theta_c")[np.searchsorted(t, T_F)]))


def _intelligent_hand_fight(case, kind):
    """Steady F_fight = F_s - F_m [N] from the integrators' conditions (see the test)."""
    g = case.end
    alpha = g["Ki_fsha"] / g["Ki_sha"] + g["Ki_fema"] / g["Ki_ema"]
    sign = 1.0 if kind == "ema-sensor-bias" else -1.0
    return sign * 2.0 * B / (COMPLIANCE + alpha), alpha


def _spring_balance_fight(kind):
    """Steady F_fight [N] of position loops alone (tests/simulation/test_faults.py)."""
    sign = 1.0 if kind == "ema-sensor-bias" else -1.0
    return sign * 2.0 * B / COMPLIANCE


def _frozen_slowest_pole(case, strategy):
    """Slowest plant-visible closed-loop pole [rad/s] with the gains of the last sample."""
    g = case.end
    base = strategy.gains
    gains = GainSet(dataclasses.replace(base.sha, kp=g["Kp_sha"], ki=g["Ki_sha"],
                                        kd=g["Kd_sha"]),
                    dataclasses.replace(base.ema, kp=g["Kp_ema"], ki=g["Ki_ema"],
                                        kd=g["Kd_ema"]), "end of run")
    fg = FrozenGains(gains, ((g["Kp_fsha"], g["Ki_fsha"], g["Kd_fsha"]),
                             (g["Kp_fema"], g["Ki_fema"], g["Kd_fema"]),
                             strategy.force.omega_d), "end of run")
    _A, _b, _c, _d, a_cl = frozen_loop(Plant(TABLE5).linear(), TABLE5, fg, "sha")
    return max(p.real for p in plant_visible_poles(a_cl, fg))


@pytest.mark.parametrize("kind", ["sha-sensor-bias", "ema-sensor-bias"])
def test_intelligent_sensor_bias_steady_fight_from_the_integrators(kind):
    r"""Steady force fight of a position-sensor offset b with the force loops on.

    Derivation (no external load, K_aero = 0, ideal sensors; ``sha-sensor-bias``: the
    controller reads y_s = x_s + b, y_m = x_m; F_s = k_s (x_s - x_c),
    F_m = k_ms (x_m - x_c), F_fight = D = F_s - F_m).

    The controller has four integrators, each integrating the product K_i e
    (hasctl/controllers/kernels/pid.py): position SHA on e_s = x_ref - y_s, position EMA
    on e_m = x_ref - y_m, force SHA on e_fs = (F_s + F_m)/2 - F_s = -D/2 and force EMA
    on e_fm = +D/2. Each actuator's input is the *sum* of its two PIDs,
    u_sv = u_1 + u_11, u_m = u_2 + u_21. "Every integrator at rest" would ask
    e_s = e_m = 0 and D = 0: x_s = x_ref - b, x_m = x_ref and F_s = F_m, and with the
    surface balance F_s + F_m = 0 also F_s = F_m = 0, i.e. x_s = x_c = x_m - which
    contradicts x_s - x_m = -b. Four integrators, two actuator inputs: there is no such
    equilibrium. What a steady state needs is constant *inputs* (the plant at rest asks
    a fixed u_sv, u_m), so only the sum of each actuator's integrals must stop:

        Ki_s e_s + Ki_fs e_fs = 0,        Ki_m e_m + Ki_fm e_fm = 0

    while the two integrals of one actuator ramp against each other for ever (the
    neutral controller modes of hasctl.analysis.frozen). With the scheduled gains at
    their end-of-run values (read from the log):

        x_s = x_ref - b - (Ki_fs/Ki_s) D/2,          x_m = x_ref + (Ki_fm/Ki_m) D/2
        x_s - x_m = -b - alpha D/2,    alpha = Ki_fs/Ki_s + Ki_fm/Ki_m  [m/N]

    and from the springs with F_s = -F_m = D/2:
    x_s - x_m = F_s/k_s - F_m/k_ms = (D/2) (1/k_s + 1/k_ms). Together

        D = -2 b / (1/k_s + 1/k_ms + alpha)

    (``ema-sensor-bias``: y_m = x_m + b, the same with +2b). alpha = 0 (no force
    integrator) gives the spring balance -2 b k_s k_ms / (k_s + k_ms) of the pid test.
    The package's steady_force_fight_kN is the mean of F_s - F_m over the last 0.5 s.
    """
    st = get_strategy("intelligent")
    case = _bias_case("intelligent", kind)
    m = case.metrics
    hand, alpha = _intelligent_hand_fight(case, kind)
    hand_kn = hand * 1e-3
    # the healthy step has settled at the onset: within 0.1 % of its 30 mrad
    assert case.theta_healthy_onset == pytest.approx(30.0, rel=1e-3)
    # no actuator limit and no anti-windup hold: the loop is linear but for the scheduling,
    # whose gains the derivation reads at the end of the run. A fuzzy input may saturate
    # for a few samples in a transient (the step or the fault onset; the set tuned under
    # the discrete standard has a 40x larger derivative input gain g_de: 2-3 samples), which
    # moves the gains only while it lasts; 10 samples (1 ms) of 30 000 bound it
    counts = dict(zip(COUNT_NAMES, case.counts, strict=True))
    assert not any(counts[k] for k in ("lim_isv", "lim_xsv", "lim_um", "lim_im", "aw_sha",
                                       "aw_ema")), counts
    assert all(v <= 10 for k, v in counts.items() if k.startswith("fzlim")), counts
    # Tolerance from the slowest plant-visible pole sigma of the loop frozen at the end
    # gains (-1.26 rad/s sha, -1.29 ema; the fight's tail is seen to shrink 3.5x per
    # second, the same rate): the deviation from the steady value decays like
    # exp(sigma (t - t_f)) from an initial mismatch of the size of D (F_fight = 0 at the
    # onset); at the start of the 0.5-s window that is exp(sigma (DUR - 0.5 - T_F)) =
    # 6e-6 / 5e-6; a factor 10 covers the modal participation and the gain scheduling's
    # own slow drift. Observed 4e-6 / 2e-6.
    # Mutations that fail: alpha = 0 (spring balance, 10 kN vs 5.19 kN); alpha with the
    # SHA term only (8.3 kN); the force gains at their mid-range K' = 0.5 instead of the
    # logged ones (5.176 kN, 0.36 %); in a copy of the kernel, the force error's sign
    # flipped (SHA current saturates, 13.1 kN) or the force integral gain set to zero
    # (9.98 kN: the spring balance, 10 kN, up to a slower tail).
    sigma = _frozen_slowest_pole(case, st)
    assert -2.0 < sigma < -0.5
    tol = 10 * np.exp(sigma * (DUR - STEADY_WINDOW_S - T_F))
    assert tol < 1e-3
    assert m["steady_force_fight_kN"] == pytest.approx(hand_kn, rel=tol)
    assert alpha > 0.0

    # The structure behind it: the SHA's position integral keeps ramping at Ki_s e_s
    # (not zero), and its force integral ramps the other way, their sum (u_sv) at rest.
    w = case.win
    e_s = w["x_ref"] - (w["x_s"] + (B if kind == "sha-sensor-bias" else 0.0))
    rate = np.polyfit(case.t, w["u_1"], 1)[0]          # [A/s]
    rate_f = np.polyfit(case.t, w["u_11"], 1)[0]
    rate_hand = case.end["Ki_sha"] * e_s[-1]       # = Ki_fs D/2, -0.024 A/s (sha)
    assert abs(rate_hand) > 1e-3
    # the window's transient share of these slopes is ~|sigma| x 1e-5 of the ramp, the
    # gains drift by < 1e-5 over it: 1e-3 relative
    assert rate == pytest.approx(rate_hand, rel=1e-3)
    assert rate_f == pytest.approx(-rate_hand, rel=1e-3)


@pytest.mark.parametrize("kind", ["sha-sensor-bias", "ema-sensor-bias"])
def test_force_loop_halves_the_steady_sensor_bias_fight(kind):
    """pid and classical settle at the spring balance (2b k_s k_ms/(k_s + k_ms) = 10 kN
    for b = 0.1 mm); the intelligent strategy's force integrators cut it by the factor
    (1/k_s + 1/k_ms) / (1/k_s + 1/k_ms + alpha) = 0.52 (sha) / 0.50 (ema), not to zero:
    the position integrators still want the offset, and the two kinds of integral
    action share the actuator input in the ratio of their gains.
    """
    spring_kn = _spring_balance_fight(kind) * 1e-3
    fights = {}
    for name in ("pid", "classical"):
        st = get_strategy(name)
        fights[name] = _bias_case(name, kind).metrics["steady_force_fight_kN"]
        # slowest closed-loop pole (-0.94 pid, -0.62 classical) as in the test of
        # tests/simulation/test_faults.py: 10 exp(sigma (DUR - 0.5 - T_F)) = 8e-4 / 2.7e-2.
        # Fails if the spring balance is computed with k_s alone (2 b k_s, 20 kN).
        sigma = max(p.real for p in closed_loop_poles(closed_loop(gains=st.gains)))
        tol = 10 * np.exp(sigma * (DUR - STEADY_WINDOW_S - T_F))
        assert fights[name] == pytest.approx(spring_kn, rel=tol)
    case = _bias_case("intelligent", kind)
    fights["intelligent"] = case.metrics["steady_force_fight_kN"]
    _hand, alpha = _intelligent_hand_fight(case, kind)
    ratio = fights["intelligent"] / fights["pid"]
    # what the physics says: same sign, smaller by C/(C + alpha), alpha > 0; the 2 %
    # covers the classical run's residual (2.7e-2 bound, observed < 1e-3) - pid's ratio
    # is checked to its 1e-3
    assert np.sign(fights["intelligent"]) == np.sign(spring_kn)
    assert abs(fights["intelligent"]) < min(abs(fights["pid"]), abs(fights["classical"]))
    assert ratio == pytest.approx(COMPLIANCE / (COMPLIANCE + alpha), rel=1e-3)
    assert fights["intelligent"] / fights["classical"] == pytest.approx(
        COMPLIANCE / (COMPLIANCE + alpha), rel=2e-2)
    print(kind, {k: round(v, 4) for k, v in fights.items()}, f"ratio {ratio:.4f}")


# ---------------------------------------------------------------------------------------
# 2. EMA power loss: the SHA alone with the free-wheeling EMA on the surface
# ---------------------------------------------------------------------------------------
STEP_RAD = 1e-3       # 1 mrad: x_ref = 0.1 mm, u_sv peaks ~0.03 A << the 0.2 A limit
T_PL, T_STEP, DUR_PL = 0.2, 0.5, 2.0      # power lost 0.3 s before the step [s]


def _power_loss_run(substeps):
    sc = Scenario("power-loss step", Command("step", amplitude=STEP_RAD, start_time=T_STEP),
                  NO_LOAD, duration=DUR_PL, substeps=substeps,
                  fault=Fault("ema-power-loss", T_PL, monitor=False))
    return simulate(sc, get_strategy("pid"))


def _sampled_survivor_step(P, g, x_ref, n, dt):
    """The survivor loop sampled as the compiled controller does it, from rest.

    Plant: ZOH-exact discretisation of ``P`` (input u_sv). Controller
    (hasctl/controllers/kernels/pid.py): measure x_s(t_k), u_k = kp e_k + I_k + kd d_k,
    Tustin derivative d_k = a d_{k-1} + b (e_k - e_{k-1}), integral updated after the
    output (I_{k+1} = I_k + ki e_k dt), u_k held over [t_k, t_k+1). Returns x_s(t_k) and
    theta_c(t_k) for k = 0..n-1 with the step at k = 0.
    """
    A = np.asarray(P.A, dtype=float)
    b_u = np.asarray(P.B, dtype=float)[:, list(P.input_labels).index("u_sv")]
    ns = A.shape[0]
    M = np.zeros((ns + 1, ns + 1))
    M[:ns, :ns], M[:ns, ns] = A, b_u
    E = expm(M * dt)
    ad, bd = E[:ns, :ns], E[:ns, ns]
    out = list(P.output_labels)
    c_x = np.asarray(P.C, dtype=float)[out.index("x_s")]
    c_th = np.asarray(P.C, dtype=float)[out.index("theta_c")]
    a_f = (2 - g.omega_d * dt) / (2 + g.omega_d * dt)
    b_f = 2 * g.omega_d / (2 + g.omega_d * dt)
    x = np.zeros(ns)
    integ = e_prev = d_prev = 0.0
    xs, th = np.empty(n), np.empty(n)
    for k in range(n):
        xs[k], th[k] = c_x @ x, c_th @ x
        e = x_ref - xs[k]
        d = a_f * d_prev + b_f * (e - e_prev)
        u = g.kp * e + integ + g.kd * d
        integ += g.ki * e * dt
        e_prev, d_prev = e, d
        x = ad @ x + bd * u
    return xs, th


def test_ema_power_loss_step_is_the_linear_survivor_loop():
    """pid strategy, windings open at 0.2 s, a 1 mrad step at 0.5 s, no load.

    After the onset the nonlinear plant has i_m = 0 and no current equation; with the
    linear valve law (default options) and the surface and screw springs linear, it is
    the linear plant ``Plant().degraded_linear(sha="active", ema="freewheel")`` (the
    EMA's reflected inertia j_m N, friction B_m and screw spring stay on the surface).
    The EMA's position loop keeps computing u_m, which the open windings ignore. The
    system is at rest when the step comes (x_ref = 0 before it), so x_s(t) after the
    step is the survivor loop's step response from zero.
    """
    st = get_strategy("pid")
    g = st.gains.sha          # the stored pid gains (hasctl/data/pid_gains.toml)
    runs = {n: _power_loss_run(n) for n in (1, 4)}
    r = runs[1]
    assert not np.any(r.counts), dict(zip(COUNT_NAMES, r.counts, strict=True))   # no limit
    assert np.all(r.signal("i_m")[r.t >= T_PL] == 0.0)
    x_ref = r.signal("x_ref")
    k0 = int(np.flatnonzero(x_ref != 0.0)[0])
    assert r.t[k0] == pytest.approx(T_STEP)
    assert np.all(r.signal("x_s")[:k0] == 0.0)          # at rest before the step
    xr = float(x_ref[k0])
    assert xr == pytest.approx(STEP_RAD * TABLE5.surface.radius, rel=1e-12)
    n = r.t.size - k0
    dt = r.scenario.dt
    P = Plant().degraded_linear(sha="active", ema="freewheel")
    xs_d, th_d = _sampled_survivor_step(P, g, xr, n, dt)

    # (a) the sampled linear loop: what is left is the error of RK4 (the engine's
    # integrator of a faulted plant), which falls as h^4: 2.0e-6 of the step with one
    # 100-us step per sample, 7.5e-9 with four (ratio 262 ~ 4^4 = 256). Tolerances:
    # 1e-5 (one RK4 step, h |lambda_max| = 0.23) and 5e-8 (four), and the ratio at
    # least 100 - a modelling difference would not shrink with the step. Mutations that
    # fail: the EMA's reflected inertia x 1e-3 or its friction B_m x 2 in the linear
    # plant; the integral updated before the output in the sampled controller (1.5e-3);
    # the classical strategy's SHA gains in the linear loop; the nonlinear run with
    # shorted instead of open windings (back-EMF braking, 8.8e-4).
    err = {}
    for sub, run in runs.items():
        xs = run.signal("x_s")[k0:]
        err[sub] = np.max(np.abs(xs - xs_d)) / xr
        th = run.signal("theta_c")[k0:] * 1e-3       # [rad]
        assert np.max(np.abs(th - th_d)) / STEP_RAD < (1e-5 if sub == 1 else 5e-8)
    assert err[1] < 1e-5 and err[4] < 5e-8 and err[1] / err[4] > 100.0, err

    # (b) the continuous survivor loop (python-control) with the same gains. The sampled
    # loop differs from it by the ZOH (a delay of dt/2) and the forward-Euler integral
    # (another dt/2 on the integral term; the Tustin derivative has no first-order
    # delay): at most a delay tau = dt on the whole loop. To first order a loop delay
    # changes L to L (1 - s tau), the closed loop by delta T = -tau s T S, so the step
    # response by delta y = -tau (h_S * y'), |delta y| <= tau (1 + ||h_T||_1) max|y'|
    # with h_T = y' the impulse response (y the unit step response): 4.5 % of the step
    # for this lightly damped loop (PM 12.6 deg, ||h_T||_1 = 5.9). Observed 0.47 %.
    # Fails with the EMA's reflected inertia left out (49 %, tests/test_degraded_loops).
    sys = survivor_closed_loop(None, st.gains, "sha")
    tt = r.t[k0:] - r.t[k0]
    y = control.forced_response(sys, tt, np.vstack([xr * np.ones_like(tt), 0 * tt])).outputs
    labels = list(sys.output_labels)
    xs_c, vs_c = y[labels.index("x_s")], y[labels.index("v_s")]
    assert abs(xs_c[-1] / xr - 1) < 1e-3           # the continuous step has settled
    tau = dt
    bound = tau * (1 + _trapezoid(np.abs(vs_c), tt) / xr) * np.max(np.abs(vs_c)) / xr
    assert 0.01 < bound < 0.1
    assert np.max(np.abs(r.signal("x_s")[k0:] - xs_c)) / xr < bound
    # and the sampled linear loop lies as far from it as the nonlinear one (the same
    # sampling effect): equal to within the 1e-5 of (a)
    assert np.max(np.abs(xs_d - xs_c)) / xr == pytest.approx(
        np.max(np.abs(r.signal("x_s")[k0:] - xs_c)) / xr, abs=1e-5)
