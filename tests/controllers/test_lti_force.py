"""A user's LTI force controller (loops ``"sha_force"``, ``"ema_force"``) against numbers
derived independently of the block:

(a) the kernel's force PID at its mid-range gains, written by hand as a 2-state discrete
    state space (derivation in :func:`_kernel_force_pid`), reproduces the built-in run to
    1e-12 while no limit acts;
(b) the frozen discrete loop (the robustness standard) with those blocks as LTI force
    controllers has the same loop transfer as with the built-in force PIDs (which share one
    block there), to 1e-9 on the margin grid;
(c) refusals: no force loop, a discrete dt other than the loop's, a controller of another
    loop, extra inputs.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from hasctl import TABLE5
from hasctl.analysis.frozen import (
    frozen_gains,
    frozen_loop,
    frozen_margins,
    margin_grid,
    reachable_gain_sets,
)
from hasctl.controllers.lti import lti_controller
from hasctl.controllers.strategies import get_strategy, strategy_from_dict
from hasctl.errors import ParameterError
from hasctl.plant import Plant
from hasctl.simulation.engine import simulate
from hasctl.simulation.layout import COUNT_NAMES
from hasctl.simulation.scenarios import Command, JerkLoad, Scenario

DT = 1e-4
BASE = get_strategy("pid+traj+ff+force")      # fixed position PIDs, force PIDs at K' = 0.5
SMALL = Scenario("small-step", Command("step", amplitude=1e-3), load=JerkLoad(enabled=False),
                 duration=0.3)
COLUMNS = ("x_s", "x_m", "x_c", "u_sv", "u_m", "u_11", "u_21")


def _mid(pair):
    """K' = 0.5 of a (min, max) range (Eq. 21), as the kernel uses it without scheduling."""
    lo, hi = pair
    return lo + 0.5 * (hi - lo)


def _kernel_force_pid(strategy, actuator, dt=DT):
    """The kernel's force PID of one actuator (controllers/kernels/pid.py) as a discrete
    state space, derived by hand.

    u_k = kp e_k + I_k + kd d_k,  I_{k+1} = I_k + ki dt e_k,
    d_k = a d_{k-1} + b (e_k - e_{k-1}) (a, b: Tustin of omega_f s/(s + omega_f)).
    With y_k = a d_{k-1} - b e_{k-1}: d_k = y_k + b e_k and
    y_{k+1} = a d_k - b e_k = a y_k + b (a - 1) e_k. States (I, y), both zero at rest:
    A = diag(1, a), B = (ki dt, b (a - 1)), C = (1, kd), D = kp + kd b.
    """
    fp = strategy.force
    kp, ki, kd = (_mid(getattr(fp, f"{actuator}_{k}")) for k in ("kp", "ki", "kd"))
    w = fp.omega_d
    a = (2.0 - w * dt) / (2.0 + w * dt)
    b = 2.0 * w / (2.0 + w * dt)
    return control.ss([[1.0, 0.0], [0.0, a]], [[ki * dt], [b * (a - 1.0)]], [[1.0, kd]],
                      [[kp + kd * b]], dt)


def _own_force(strategy):
    return strategy.replace(
        name="force-as-lti",
        sha_force_controller=lti_controller(_kernel_force_pid(strategy, "sha"), "sha_force"),
        ema_force_controller=lti_controller(_kernel_force_pid(strategy, "ema"), "ema_force"))


def _run(strategy):
    r = simulate(SMALL, strategy)
    hit = {n: c for n, c in zip(COUNT_NAMES, r.counts, strict=True)
           if c and (n.startswith("lim_") or n.startswith("aw_"))}
    assert not hit, f"a limit or the anti-windup acted: {hit}"
    return {c: r.raw(c) for c in COLUMNS}, r


def test_discrete_force_pid_block_reproduces_builtin_force_pid():
    ref, _ = _run(BASE)
    got, r = _run(_own_force(BASE))
    assert np.max(np.abs(ref["u_11"])) > 0.0 and np.max(np.abs(ref["u_21"])) > 0.0
    for c in COLUMNS:
        scale = np.max(np.abs(ref[c]))
        err = np.max(np.abs(got[c] - ref[c]))
        # 1e-12: the same difference equations evaluated in another order (a 2-state
        # realisation instead of the kernel's 3 scalars); rounding ~1e-16 per sample over
        # 3000 samples of a stable loop stays orders of magnitude below it
        assert err <= 1e-12 * scale, f"{c}: max error {err:.3g} > 1e-12 x {scale:.3g}"
    # the force gains are logged as 0 for an own force controller (not the PID's)
    assert np.all(r.raw("Kp_fsha") == 0.0) and np.all(r.raw("Ki_fema") == 0.0)


def test_frozen_discrete_loop_with_force_lti_equals_builtin_force_pids():
    own = _own_force(BASE)
    fg_pid, fg_lti = frozen_gains(BASE), frozen_gains(own)
    assert fg_pid.force_controllers is None
    assert fg_lti.force_controllers == (own.sha_force_controller, own.ema_force_controller)
    lin = Plant(TABLE5).linear()
    w = margin_grid(DT, quick=True)
    for loop in ("sha", "ema"):
        ref = _direct(*frozen_loop(lin, TABLE5, fg_pid, loop, DT)[:4], w)
        got = _direct(*frozen_loop(lin, TABLE5, fg_lti, loop, DT)[:4], w)
        # 1e-9: the same transfer functions through two realisations of the loop (the
        # shared force block against two own blocks), one LU solve per frequency of
        # matrices whose entries span 15 decades: measured 2e-13 relative
        err = np.max(np.abs(got - ref) / np.abs(ref))
        assert err <= 1e-9, f"{loop}: relative error {err:.3g}"
        m_pid = frozen_margins(lin, TABLE5, fg_pid, loop, dt=DT)
        m_lti = frozen_margins(lin, TABLE5, fg_lti, loop, dt=DT)
        # the robustness verdict: the extra neutral integrator mode of two own force blocks
        # (z = 1, no input moves) is left out as for the PIDs, so both loops are stable
        assert m_pid.stable and m_lti.stable
        # 1e-6: margins read off the same L on the same grid (interpolated crossings)
        assert m_lti.phase_margin_deg == pytest.approx(m_pid.phase_margin_deg, rel=1e-6)


def _direct(A, b, c, d, w):
    """``L(e^{j w dt})`` by one linear solve per frequency (no eigen-decomposition)."""
    n = A.shape[0]
    return np.array([c @ np.linalg.solve(zk * np.eye(n) - A, b) + d
                     for zk in np.exp(1j * w * DT)])


def test_reachable_sets_of_a_scheduled_strategy_carry_the_force_blocks():
    fuzzy = get_strategy("intelligent")
    own = fuzzy.replace(ema_force_controller=lti_controller(
        _kernel_force_pid(fuzzy, "ema"), "ema_force"))
    sets = reachable_gain_sets(own, n_interior=2)
    assert all(fg.force_controllers == (None, own.ema_force_controller) for fg in sets)


def test_toml_round_trip_keeps_the_force_controllers():
    own = _own_force(BASE)
    import tomllib
    text = own.to_toml()
    assert "[controllers.sha_force]" in text and "[controllers.ema_force]" in text
    back = strategy_from_dict(tomllib.loads(text))
    assert back.sha_force_controller == own.sha_force_controller
    assert back.ema_force_controller == own.ema_force_controller
    assert back == own


def test_refusals():
    c = lti_controller(_kernel_force_pid(BASE, "sha"), "sha_force")
    with pytest.raises(ParameterError, match="needs force_loop = true"):
        get_strategy("pid").replace(sha_force_controller=c)
    with pytest.raises(ParameterError, match="sha_force_controller must be an LTIController"):
        BASE.replace(sha_force_controller=lti_controller(control.tf([1.0], [1.0]), "sha"))
    with pytest.raises(ParameterError, match="loop 'ema_force'"):
        BASE.replace(ema_force_controller=c)
    with pytest.raises(ParameterError, match="error-only"):
        lti_controller(control.ss([[-1.0]], [[1.0, 0.0]], [[1.0]], [[0.0, 0.0]]),
                       "sha_force", inputs=("e", "F"))
    with pytest.raises(ParameterError, match="allowed: 'sha', 'ema'"):
        lti_controller(control.tf([1.0], [1.0]), "sha-force")
    z2 = _kernel_force_pid(BASE, "sha", dt=2 * DT)
    st = BASE.replace(sha_force_controller=lti_controller(z2, "sha_force"))
    with pytest.raises(ParameterError, match="sha_force.dt .* differs from the loop's"):
        simulate(SMALL, st)
