"""Fault runs against numbers derived independently of the simulation.

1. A constant position-sensor offset under the intelligent strategy (force loops on):
   the steady force fight from the integrators' steady-state conditions, worked out by
   hand below, against ``steady_force_fight_kN``; and the same offset under pid and
   classical (position loops only) for the comparison the force loop is there for.

Every tolerance says where it comes from; the mutation that makes each check fail is
noted beside it (each was tried).
"""

from __future__ import annotations

import dataclasses
import functools
from types import SimpleNamespace

import numpy as np
import pytest

from hasctl import TABLE5
from hasctl.analysis.fault_metrics import STEADY_WINDOW_S, fault_metrics, run_fault_pair
from hasctl.analysis.frozen import FrozenGains, frozen_loop, plant_visible_poles
from hasctl.analysis.interconnect import closed_loop, closed_loop_poles
from hasctl.controllers.gains import GainSet
from hasctl.controllers.strategies import get_strategy
from hasctl.plant import Plant
from hasctl.simulation.faults import Fault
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


GAIN_NAMES = ("Kp_sha", "Ki_sha", "Kd_sha", "Kp_ema", "Ki_ema", "Kd_ema",
              "Kp_fsha", "Ki_fsha", "Kd_fsha", "Kp_fema", "Ki_fema", "Kd_fema")
WINDOW_SIGNALS = ("x_s", "x_ref", "u_1", "u_11")


@functools.cache
def _bias_case(name: str, kind: str) -> SimpleNamespace:
    """The paired run's metrics and what the tests read of it (the full logs, 50 MB a
    run, are not kept)."""
    sc = Scenario("bias", Command("step"), NO_LOAD, duration=DUR, fault=Fault(kind, T_F, B))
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
    """Steady F_fight [N] of position loops alone (tests/test_fault_models.py)."""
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
    # no limit, no limited fuzzy input, no anti-windup: the linear derivation applies
    assert not np.any(case.counts), dict(zip(COUNT_NAMES, case.counts, strict=True))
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
        # tests/test_fault_models.py: 10 exp(sigma (DUR - 0.5 - T_F)) = 8e-4 / 2.7e-2.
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
