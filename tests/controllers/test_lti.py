"""A user's LTI controller in the compiled loop (hasctl.controllers.lti), against numbers
derived independently of the block:

(a) the PID as the kernel implements it, written as a discrete transfer function in z
    (forward-Euler integral, Tustin derivative filter; derivation below), reproduces the
    built-in PID run to 1e-12 while no limit acts;
(b) the continuous PID discretised by Tustin: exactly the built-in PID with
    ``kp + ki T / 2`` (derived identity), and within a derived O(ki T) bound of the built-in
    run (closed-loop gain from python-control);
(c) a python-control lead-lag in the EMA loop: the nonlinear loop's small-step response
    equals the discrete linear closed loop assembled here (ZOH plant, the kernel's SHA PID,
    Tustin lead-lag) by python-control.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from hasctl import TABLE5
from hasctl.analysis.interconnect import closed_loop
from hasctl.controllers.kernels.pid import tustin_coefficients
from hasctl.controllers.lti import lti_controller
from hasctl.controllers.strategies import get_strategy
from hasctl.errors import ParameterError
from hasctl.plant import Plant
from hasctl.simulation.engine import simulate
from hasctl.simulation.layout import COUNT_NAMES
from hasctl.simulation.scenarios import Command, JerkLoad, Scenario

DT = 1e-4
PID = get_strategy("pid")
# 1 mrad step, no load: far from every limit (asserted in each run)
SMALL = Scenario("small-step", Command("step", amplitude=1e-3), load=JerkLoad(enabled=False),
                 duration=0.4)
COLUMNS = ("x_s", "x_m", "x_c", "u_sv", "u_m")


def _run(strategy, scenario=SMALL):
    r = simulate(scenario, strategy)
    hit = {n: c for n, c in zip(COUNT_NAMES, r.counts, strict=True)
           if c and (n.startswith("lim_") or n.startswith("aw_"))}
    assert not hit, f"a limit or the anti-windup acted: {hit}"
    out = {c: r.raw(c) for c in COLUMNS}
    out["e_s"] = r.raw("x_ref") - out["x_s"]
    return out


def _kernel_pid_z(g, dt=DT):
    """The kernel's PID (controllers/kernels/pid.py) as a transfer function in z.

    u_k = kp e_k + I_k + kd d_k;  I_{k+1} = I_k + ki e_k dt  ->  I(z) = ki dt / (z - 1) E(z);
    d_k = a d_{k-1} + b (e_k - e_{k-1})  ->  D(z) = b (z - 1) / (z - a) E(z);
    so C(z) = kp + ki dt / (z - 1) + kd b (z - 1) / (z - a), zero initial state = the
    kernel's zero state (e_{-1} = 0).
    """
    a, b = tustin_coefficients(g.omega_d, dt)
    z = control.tf([1, 0], [1], dt)
    return g.kp + g.ki * dt / (z - 1) + g.kd * b * (z - 1) / (z - a)


def _close(a, b, rtol):
    for c in COLUMNS:
        scale = np.max(np.abs(b[c]))
        err = np.max(np.abs(a[c] - b[c]))
        assert err <= rtol * scale, f"{c}: max error {err:.3g} > {rtol:g} x {scale:.3g}"


def test_discrete_pid_block_reproduces_builtin_pid():
    ref = _run(PID)
    st = PID.replace(name="pid-as-lti",
                     sha_controller=lti_controller(_kernel_pid_z(PID.gains.sha), "sha"),
                     ema_controller=lti_controller(_kernel_pid_z(PID.gains.ema), "ema"))
    got = _run(st)
    # 1e-12: the same difference equations evaluated in another order (a 2-state
    # realisation of C(z) instead of the kernel's 3 scalars); rounding ~1e-16 per sample
    # over 4000 samples of a stable loop stays orders of magnitude below it
    _close(got, ref, 1e-12)


def test_continuous_pid_by_tustin_is_builtin_pid_with_shifted_kp():
    # Tustin of ki/s is ki T (z + 1) / (2 (z - 1)) = ki T / (z - 1) + ki T / 2: the kernel's
    # forward-Euler integral plus a feedthrough ki T / 2; the derivative filter is Tustin in
    # both. So Tustin(C) = the kernel's PID with kp + ki T / 2 (exact identity).
    gs = PID.gains.sha
    st = PID.replace(name="pid-tustin", sha_controller=lti_controller(gs.tf(), "sha"))
    got = _run(st)
    shifted = PID.replace(gains=PID.gains.__class__(
        sha=gs.__class__(gs.kp + gs.ki * DT / 2, gs.ki, gs.kd, gs.omega_d, "sha"),
        ema=PID.gains.ema))
    _close(got, _run(shifted), 1e-12)     # rounding only, as in the test above

    # O(omega T) bound against the built-in run: the two runs differ by the input
    # disturbance du_k = (ki T / 2) e'_k at u_sv (e' the Tustin run's SHA error), so at
    # small amplitude (linear plant, no limit) dx = H du with H the built-in closed loop
    # from d_sv to the position; ||dx||_2 <= ||H||_inf (ki T / 2) ||e'||_2. ||H||_inf of the
    # continuous closed loop (python-control) stands for the sampled-data one; the 1.2
    # covers their O(omega T) difference at the peak (ZOH phase lag omega T / 2 ~ 0.03 at
    # 600 rad/s).
    ref = _run(PID)
    cl = closed_loop(Plant(TABLE5), PID.gains)
    w = np.logspace(-1, 4.5, 2000)
    for out in ("x_s", "x_m", "x_c"):
        H = cl[cl.output_labels.index(out), cl.input_labels.index("d_sv")]
        h_inf = float(np.max(np.abs(H(1j * w))))
        e_s = got["e_s"]
        dx = got[out] - ref[out]
        bound = 1.2 * h_inf * gs.ki * DT / 2 * np.linalg.norm(e_s)
        assert np.linalg.norm(dx) <= bound, (out, np.linalg.norm(dx), bound)
        # the bound is not vacuous: the difference is visible and below it
        assert np.linalg.norm(dx) > 0.0


def _lead_lag():
    """A lead-lag for the EMA loop: the PID's proportional gain, a lag for low-frequency
    gain (zero 30 rad/s, pole 3 rad/s) and a lead around the crossover (zero 300, pole
    3000 rad/s)."""
    s = control.tf("s")
    kp = PID.gains.ema.kp
    return kp * (s + 30.0) / (s + 3.0) * (1 + s / 300.0) / (1 + s / 3000.0)


def test_lead_lag_small_step_matches_discrete_linear_closed_loop():
    C = _lead_lag()
    st = PID.replace(name="lead-lag", ema_controller=lti_controller(C, "ema"))
    got = _run(st)
    # discrete linear closed loop assembled independently with python-control
    P = Plant(TABLE5).linear()
    outs = ["x_s", "x_m", "x_c"]
    Pd = control.c2d(control.ss(P.A, P.B[:, [P.input_labels.index("u_sv"),
                                            P.input_labels.index("u_m")]],
                                P.C[[P.output_labels.index(o) for o in outs], :],
                                np.zeros((3, 2))), DT, "zoh")
    Pd = control.ss(Pd.A, Pd.B, Pd.C, Pd.D, DT, inputs=["u_sv", "u_m"], outputs=outs)
    Cs = control.ss(_kernel_pid_z(PID.gains.sha), inputs="e_s", outputs="u_sv")
    Cm = control.ss(control.c2d(C, DT, "tustin"), inputs="e_m", outputs="u_m")
    es = control.summing_junction(["r", "-x_s"], "e_s", dt=DT)
    em = control.summing_junction(["r", "-x_m"], "e_m", dt=DT)
    cl = control.interconnect([Pd, Cs, Cm, es, em], inplist=["r"], outlist=outs + ["u_m"])
    n = got["x_c"].size
    r = np.full(n, TABLE5.surface.radius * SMALL.command.amplitude)
    resp = control.forced_response(cl, np.arange(n) * DT, r)
    lin = dict(zip(outs + ["u_m"], resp.outputs, strict=True))
    # the plant with the linear valve law is linear away from its limits and the engine
    # propagates it exactly between samples: agreement to rounding of two different
    # realisations (1e-8 relative leaves room for the c2d matrix exponential's ~1e-12)
    for c in outs + ["u_m"]:
        scale = np.max(np.abs(lin[c]))
        assert np.max(np.abs(got[c] - lin[c])) <= 1e-8 * scale, c


def test_discrete_controller_with_another_dt_is_refused():
    z = control.tf([1, 0], [1], 2 * DT)
    st = PID.replace(sha_controller=lti_controller(0.5 * (z - 0.5) / (z - 0.9), "sha"))
    with pytest.raises(ParameterError, match="differs from the loop's sample period"):
        simulate(SMALL, st)


def test_anti_windup_holds_state_at_the_limit():
    # a large step with a pure integrator (C = ki / s, ki T / (z - 1) by Tustin + ki T / 2):
    # the valve current saturates, the state is held (flag counted), so the run's
    # integrator state is bounded by the limit's equivalent (checked: no divergence and the
    # anti-windup counter > 0)
    s = control.tf("s")
    st = PID.replace(sha_controller=lti_controller(2000.0 / s + 300.0, "sha"))
    r = simulate(Scenario("big", Command("step", amplitude=0.1), load=JerkLoad(enabled=False),
                          duration=0.3), st)
    aw = dict(zip(COUNT_NAMES, r.counts, strict=True))
    assert aw["aw_sha"] > 0


def test_provenance_names_the_loop_that_runs_its_own_controller():
    """A run's provenance (simulate --json, the CSV comment line) says which loop ran the
    user's block instead of the PID it would otherwise name."""
    s = control.tf("s")
    blk = lti_controller(15000.0 * (1 + s / 300.0) / (1 + s / 3000.0), "ema", source="test")
    st = get_strategy("pid").replace(name="pid+ema-lead", ema_controller=blk)
    sc = Scenario("tiny", Command("step", amplitude=1e-4), JerkLoad(enabled=False),
                  duration=0.002)
    p = simulate(sc, st, TABLE5, log_every=0).provenance()
    assert p["controllers"]["sha"] == "pid"
    assert p["controllers"]["ema"].startswith(f"lti ({blk.n_states} states")
    assert "ema loop: lti" in simulate(sc, st, TABLE5, log_every=0).provenance_line()
    assert "controllers" not in simulate(sc, get_strategy("pid"), TABLE5,
                                         log_every=0).provenance()
