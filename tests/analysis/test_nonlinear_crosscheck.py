"""Linear closed-loop step response vs the nonlinear plant's small-signal response.

The nonlinear closed loop is built from ``Plant.nonlinear()`` (the compiled right-hand
side) and the PID blocks with ``control.interconnect``, simulated with
``control.input_output_response`` using LSODA and tight tolerances (default RK45 is
wrong on this stiff model, docs/model.md, pitfall 2). Limits are disabled and the command
is small (0.1 mrad), so the two must agree.
"""

import control
import numpy as np
import pytest

from hasctl.analysis.closedloop import command_system
from hasctl.analysis.interconnect import pid_ss
from hasctl.controllers import HAND_TUNED
from hasctl.plant import Plant, PlantOptions

THETA = 1e-4  # rad: 10 um at the actuators, far below every limit


def _nonlinear_step(valve_law):
    plant = Plant(options=PlantOptions(limits=False, valve_law=valve_law))
    sys = control.interconnect(
        [plant.nonlinear(), pid_ss(HAND_TUNED.sha), pid_ss(HAND_TUNED.ema),
         control.summing_junction(["x_ref", "-x_s"], "e_s", name="sum_e_s"),
         control.summing_junction(["x_ref", "-x_m"], "e_m", name="sum_e_m"),
         control.summing_junction(["c_sv"], "u_sv", name="sum_u_sv"),
         control.summing_junction(["c_m"], "u_m", name="sum_u_m")],
        inplist=["x_ref", "F_air"], outlist=["theta_c", "F_fight"], inputs=["x_ref", "F_air"],
        outputs=["theta_c", "F_fight"], check_unused=False)
    t = np.linspace(0.0, 0.2, 2001)
    u = np.vstack([np.full_like(t, plant.params.surface.radius * THETA), np.zeros_like(t)])
    r = control.input_output_response(
        sys, t, u, solve_ivp_method="LSODA",
        solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-13, "max_step": 1e-3})
    return t, np.asarray(r.outputs) / THETA


def _linear_step(t):
    r = control.step_response(command_system(gains=HAND_TUNED), T=t)
    y = np.asarray(r.outputs)
    return y[:, 0, :] if y.ndim == 3 else y


@pytest.mark.parametrize("valve_law, tol_theta, tol_fight", [
    # linear valve law: the nonlinear rhs is then linear with limits off, so only the
    # LSODA tolerance (rtol 1e-9) separates the two: 1e-6 of the unit response
    ("linear", 1e-6, 1e-6),
    # orifice law: linearisation at null equals the linear law; the O(amplitude)
    # nonlinearity at 0.1 mrad leaves ~5e-5 in theta and ~1e-3 relative in F_fight
    ("orifice", 1e-3, 1e-2),
])
def test_small_signal_step(valve_law, tol_theta, tol_fight):
    t, y = _nonlinear_step(valve_law)
    yl = _linear_step(t)
    assert np.max(np.abs(y[0] - yl[0])) < tol_theta
    assert np.max(np.abs(y[1] - yl[1])) < tol_fight * np.max(np.abs(yl[1]))
    assert np.max(yl[0]) > 1.0  # the comparison covers the overshoot (8.6 %)
