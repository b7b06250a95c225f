"""A user's LTI controller in the linear analyses (hasctl.controllers.lti.LoopControllers,
hasctl.analysis.user_loop), against independent numbers:

- an LTI object equal to the PID's C(s) gives the PID's margins, gang of four and frozen
  envelope (the same transfer function through another realisation);
- the margins of a lead-lag EMA loop equal python-control's ``stability_margins`` on the
  user's own loop ``C * P`` (no hasctl signal names);
- a deliberately non-minimal controller and a non-minimal user loop are detected (states
  removed, warning) and give the margins of their minimal form.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from hasctl.analysis.closedloop import gang_of_four
from hasctl.analysis.envelope import gain_envelope
from hasctl.analysis.interconnect import broken_loop
from hasctl.analysis.margins import loop_margins
from hasctl.analysis.user_loop import loop_transfer_margins
from hasctl.controllers.lti import LoopControllers, lti_controller, minimal_realisation
from hasctl.controllers.strategies import get_strategy
from hasctl.errors import HasctlWarning

GAINS = get_strategy("pid").gains
S = control.tf("s")
LEAD_LAG = GAINS.ema.kp * (S + 30.0) / (S + 3.0) * (1 + S / 300.0) / (1 + S / 3000.0)

# margins of one transfer function through two realisations: the crossover searches
# converge to xtol 1e-13 (log10 w) on responses equal to ~1e-12 relative -> 1e-7
MARGIN_TOL = 1e-7


def _same_margins(a, b, tol=MARGIN_TOL):
    for k in ("gain_margin_db", "phase_margin_deg", "sensitivity_peak",
              "gain_crossover_rad_s"):
        assert getattr(a, k) == pytest.approx(getattr(b, k), rel=tol), k


@pytest.mark.parametrize("loop", ["sha", "ema"])
def test_pid_as_lti_gives_the_pid_margins_and_gang_of_four(loop):
    g = getattr(GAINS, loop)
    pair = LoopControllers.of(GAINS, **{loop: g.tf()})
    _same_margins(loop_margins(None, pair, loop), loop_margins(None, GAINS, loop))
    w = np.logspace(-1, 4, 50)
    a, b = gang_of_four(None, pair, loop, w=w), gang_of_four(None, GAINS, loop, w=w)
    # C(jw) from the realisation vs the formula: rounding of a 2x2 solve, 1e-10
    np.testing.assert_allclose(a.C, b.C, rtol=1e-10)
    np.testing.assert_allclose(a.P, b.P, rtol=1e-10)


def test_envelope_with_an_lti_loop_matches_pointwise_margins():
    from hasctl.analysis.envelope import envelope_points
    from hasctl.analysis.requirements import Requirements
    from hasctl.controllers.ranges import DEFAULT_RANGES
    env = gain_envelope(n_interior=0, quick=True, controllers={"ema": LEAD_LAG},
                        requirements=Requirements(sample_time_s=None))   # continuous
    pts, _ = envelope_points(0)
    for j in (0, len(pts) - 1):
        gs = DEFAULT_RANGES.gains_at(pts[j][:3], pts[j][3:])
        pair = LoopControllers.of(gs, ema=LEAD_LAG)
        for loop in ("sha", "ema"):
            m = loop_margins(None, pair, loop, quick=True)
            # the envelope's direct assembly and grid vs broken_loop and loop_margins' grid:
            # both refine the crossings by root finding, so they agree far below 1e-6
            assert env.gm_db[loop][j] == pytest.approx(m.gain_margin_db, rel=1e-6)
            assert env.pm_deg[loop][j] == pytest.approx(m.phase_margin_deg, rel=1e-6)


def _plant_responses(w, params, options, dt, outputs=("x_s", "x_m")):
    """The ZOH plant's ``P_d(e^{jwT})`` from (u_sv, u_m) to ``outputs``, shape (len(w), n_o,
    2): python-control's own c2d of the linear plant, evaluated by a direct solve (the
    reference of the test below, independent of the package's loop assembler)."""
    from hasctl.plant import Plant
    P = Plant(params, options).linear()
    ins = [list(P.input_labels).index(u) for u in ("u_sv", "u_m")]
    outs = [list(P.output_labels).index(o) for o in outputs]
    Pd = control.c2d(control.ss(np.asarray(P.A), np.asarray(P.B)[:, ins],
                                np.asarray(P.C)[outs], np.asarray(P.D)[np.ix_(outs, ins)]),
                     dt, method="zoh")
    A, B, C, D = (np.asarray(m, dtype=float) for m in (Pd.A, Pd.B, Pd.C, Pd.D))
    eye = np.eye(A.shape[0])
    return np.array([C @ np.linalg.solve(z * eye - A, B) + D
                     for z in np.exp(1j * np.asarray(w, dtype=float) * dt)])


@pytest.mark.slow  # 18-23 s loaded
def test_discrete_envelope_with_an_lti_loop_matches_a_transfer_function_assembly():
    """The discrete standard runs the user's block as the compiled loop does (Tustin at
    1e-4 s): against L = C_own(z) (P_ii - P_io C_o P_oi / (1 + P_oo C_o)) built from the
    ZOH plant response and the block's own discrete response."""
    from hasctl.analysis.envelope import envelope_points
    from hasctl.analysis.margins import margins_from_response
    from hasctl.analysis.sweep import discrete_pid_response
    from hasctl.controllers.lti import lti_controller
    from hasctl.controllers.ranges import DEFAULT_RANGES
    from hasctl.parameters import TABLE5
    from hasctl.plant.options import PlantOptions
    dt = 1e-4
    env = gain_envelope(n_interior=0, quick=True, controllers={"ema": LEAD_LAG})
    blk = lti_controller(LEAD_LAG, "ema")
    Ad, Bd, Cd, Dd = blk.discrete(dt)
    pts, _ = envelope_points(0)
    j = len(pts) - 1
    gs = DEFAULT_RANGES.gains_at(pts[j][:3], pts[j][3:])

    def L_ema(w):
        P = _plant_responses(w, TABLE5, PlantOptions(), dt, ("x_s", "x_m"))
        z = np.exp(1j * np.asarray(w) * dt)
        cm = np.array([(Cd @ np.linalg.solve(x * np.eye(len(Ad)) - Ad, Bd) + Dd)[0, 0]
                       for x in z])
        cs = discrete_pid_response(gs.sha, w, dt)
        eff = P[:, 1, 1] - P[:, 1, 0] * cs * P[:, 0, 1] / (1.0 + P[:, 0, 0] * cs)
        return cm * eff
    w = np.geomspace(1e-3, 0.999 * np.pi / dt, 1000)
    ref = margins_from_response(L_ema, w)
    # two assemblies of one discrete loop, crossings refined by root finding: 1e-6
    assert env.gm_db["ema"][j] == pytest.approx(ref.gain_margin_db, rel=1e-6)
    assert env.pm_deg["ema"][j] == pytest.approx(ref.phase_margin_deg, rel=1e-6)


def _user_plant():
    """The EMA's effective plant u_m -> x_m with the SHA PID closed, minimal (the
    interconnection's EMA-controller states are unobservable in x_m and removed)."""
    bl = broken_loop(None, GAINS, "ema")
    k = list(bl.output_labels).index("x_m")
    A, B, C, D, _ = minimal_realisation(bl.A, bl.B, np.asarray(bl.C)[[k]],
                                        np.asarray(bl.D)[[k]])
    return control.ss(A, B, C, D)


@pytest.mark.slow  # 18-23 s loaded
def test_user_loop_margins_equal_python_control_on_the_users_own_loop():
    L = control.ss(LEAD_LAG) * _user_plant()
    r = loop_transfer_margins(L, name="ema-lead-lag")
    # python-control's margins of an frd of the user's own L, evaluated by python-control
    # (StateSpace.__call__) on 5000 points per decade: its linear interpolation between
    # points limits the agreement to ~1e-4 (tolerance 1e-3). (The polynomial method on
    # control.tf(L) overflows in SI units for this 10th-order loop.)
    w = np.logspace(-3, 5, 40001)
    gm, pm, _sm, _wpc, wgc, _ = control.stability_margins(
        control.frd(np.squeeze(L(1j * w)), w))
    assert r.margins.gain_margin_db == pytest.approx(20 * np.log10(gm), rel=1e-3)
    assert r.margins.phase_margin_deg == pytest.approx(pm, rel=1e-3)
    assert r.margins.gain_crossover_rad_s == pytest.approx(wgc, rel=1e-3)
    # and hasctl's broken loop with the LTI controller gives the same loop
    _same_margins(r.margins, loop_margins(None, LoopControllers.of(GAINS, ema=LEAD_LAG), "ema"),
                  1e-6)
    assert r.minimal and r.margins.stable


def test_non_minimal_controller_detected_and_gives_minimal_margins():
    C = control.ss(LEAD_LAG)
    n = C.nstates
    # append an uncontrollable state (pole -50 rad/s, never driven, seen in the output)
    A = np.block([[np.asarray(C.A), np.zeros((n, 1))], [np.zeros((1, n)), -50.0 * np.eye(1)]])
    B = np.vstack([np.asarray(C.B), [[0.0]]])
    Cm = np.hstack([np.asarray(C.C), [[1.0]]])
    nm = control.ss(A, B, Cm, C.D)
    with pytest.warns(HasctlWarning, match="non-minimal realisation, 1 of 3"):
        ctl = lti_controller(nm, "ema")
    assert ctl.removed_states == 1 and ctl.n_states == n
    _same_margins(loop_margins(None, LoopControllers.of(GAINS, ema=ctl), "ema"),
                  loop_margins(None, LoopControllers.of(GAINS, ema=LEAD_LAG), "ema"))
    # the same non-minimal controller in a user's own loop: detected, hidden mode -50
    with pytest.warns(HasctlWarning, match="non-minimal"):
        r = loop_transfer_margins(nm * _user_plant())
    assert r.removed_states == 1
    assert r.hidden_modes[0] == pytest.approx(-50.0, rel=1e-9)
    assert r.margins_valid
    _same_margins(r.margins, loop_transfer_margins(C * _user_plant()).margins)


def test_hidden_unstable_mode_voids_the_margins():
    C = control.ss(LEAD_LAG)
    n = C.nstates
    A = np.block([[np.asarray(C.A), np.zeros((n, 1))], [np.zeros((1, n)), 5.0 * np.eye(1)]])
    nm = control.ss(A, np.vstack([np.asarray(C.B), [[0.0]]]),
                    np.hstack([np.asarray(C.C), [[1.0]]]), C.D)
    with pytest.warns(HasctlWarning):
        r = loop_transfer_margins(nm * _user_plant())
    assert r.hidden_modes[0] == pytest.approx(5.0, rel=1e-9) and not r.margins_valid
