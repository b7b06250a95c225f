"""Reference integration of the sampled-data loop with scipy's solve_ivp.

The controllers are stepped by the same compiled ``controller_step`` the engine
uses (called from Python); between samples the plant is integrated by
``scipy.integrate.solve_ivp`` with tight tolerances instead of the engine's
fixed-step RK4. Only the integrator differs, so the comparison measures the
engine's integration error.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from hasctl.controllers.loop import N_OUT, N_WORK, controller_step
from hasctl.errors import SimulationError
from hasctl.plant.rhs import plant_derivative
from hasctl.simulation.engine import prepare
from hasctl.simulation.scenarios import load_force

# absolute tolerances per state, ~1e-9 of each state's scale in these runs:
# x [m] ~ 3e-3, v [m/s] ~ 0.1, p_f [Pa] ~ 1e7, i_m [A] ~ 10
ATOL = np.array([1e-12, 1e-10, 1e-3, 1e-12, 1e-10, 1e-9, 1e-12, 1e-10])


def reference_run(scenario, strategy, params, options, method="Radau", rtol=1e-10,
                  atol=ATOL):
    """Return (t, x_c, F_fight) at every sample (state before that sample's update)."""
    job = prepare(scenario, strategy, params, options)
    p, cp, cs = job["p"], job["cp"], job["cs"].copy()
    tables, cmd, lp, dt = job["tables"], job["cmd"], job["lp"], job["dt"]
    x = np.zeros(8)
    out = np.zeros(N_OUT)
    ws = np.zeros(N_WORK)
    n = scenario.n_samples
    t_log = np.empty(n)
    xc = np.empty(n)
    fight = np.empty(n)
    for k in range(n):
        t = k * dt
        controller_step(cmd[k], x, p, cp, cs, *tables, out, ws)
        t_log[k] = t
        xc[k] = x[6]
        fight[k] = p[9] * (x[0] - x[6]) - p[22] * (x[3] - x[6])
        u0, u1 = out[0], out[1]

        def f(tt, xx, u0=u0, u1=u1):
            return plant_derivative(xx, np.array([u0, u1, load_force(tt, lp)]), p)

        sol = solve_ivp(f, (t, t + dt), x, method=method, rtol=rtol, atol=atol)
        if not sol.success:
            raise SimulationError(f"reference solver {method} failed at t = {t:.6g} s "
                                  f"(sample of {dt:g} s): {sol.message}")
        if not np.all(np.isfinite(sol.y[:, -1])):
            raise SimulationError(f"reference solver {method}: non-finite state at "
                                  f"t = {t + dt:.6g} s")
        x = sol.y[:, -1].copy()
    return t_log, xc, fight
