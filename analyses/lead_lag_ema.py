"""
Lead-lag controller for the EMA loop
====================================

Design a lead-lag position controller for the EMA with python-control, check its
loop-at-a-time margins with hasctl (the SHA loop closed with its stored PID), run it in
the compiled 10 kHz nonlinear loop against the built-in ``pid`` and ``intelligent``
strategies on the step scenario, and write the three runs to MATLAB ``.mat`` files.

``python analyses/lead_lag_ema.py [--out DIR]`` (default: a new temporary folder, so a
documentation build writes nothing into the repository). docs/controllers.md.
"""

# %%
# Design: the stored PID's proportional gain, a lag (zero 30 rad/s, pole 3 rad/s) for
# low-frequency gain and a lead (zero 300 rad/s, pole 3000 rad/s) around the crossover.
# Error [m] -> motor voltage [V].
import argparse
import tempfile
import time
from pathlib import Path

import control

from hasctl import TABLE5, simulate
from hasctl.analysis.frozen import robustness
from hasctl.analysis.margins import loop_margins
from hasctl.controllers import LoopControllers, get_strategy, lti_controller
from hasctl.simulation.scenarios import get_scenario

parser = argparse.ArgumentParser(description="Lead-lag controller for the EMA loop")
parser.add_argument("--out", type=Path, default=None,
                    help="output folder (default: a new temporary folder)")
args, _unknown = parser.parse_known_args()      # sphinx-gallery passes its own arguments
out = args.out if args.out is not None else Path(tempfile.mkdtemp(prefix="lead_lag_ema_"))

pid = get_strategy("pid")
s = control.tf("s")
C = pid.gains.ema.kp * (s + 30.0) / (s + 3.0) * (1 + s / 300.0) / (1 + s / 3000.0)
lead_lag = lti_controller(C, "ema", source="analyses/lead_lag_ema.py")

# %%
# Margins with hasctl: the EMA loop broken at the motor voltage, the SHA loop closed.
for label, ctrl in (("pid", pid.gains), ("lead-lag", LoopControllers.of(pid.gains,
                                                                        ema=lead_lag))):
    m = loop_margins(None, ctrl, "ema")
    print(f"EMA loop, {label:8s}: GM {m.gain_margin_db:5.2f} dB, PM "
          f"{m.phase_margin_deg:5.1f} deg, Ms {m.sensitivity_peak:.3f}, "
          f"stable {m.stable} (continuous time)")

# %%
# The robustness standard of the comparison reads the discrete-time loop as the compiled
# loop runs it (10 kHz, the lead-lag discretised by Tustin): margins of both loops.
own = get_strategy("pid").replace(name="pid+lead-lag-ema", ema_controller=lead_lag)
rob = robustness(own, TABLE5)
for loop in ("sha", "ema"):
    wk = rob.worst[loop]
    print(f"{loop} loop, discrete: GM {wk['gain_margin_db']:5.2f} dB, PM "
          f"{wk['phase_margin_deg']:5.1f} deg; meets 6 dB / 45 deg: {rob.meets}")

# %%
# The nonlinear loop: the lead-lag replaces the EMA PID of the ``pid`` strategy and runs
# as a Tustin-discretised state-space block inside the compiled loop.
strategies = {"pid": pid, "intelligent": get_strategy("intelligent"),
              "lead_lag": own}
scenario = get_scenario("step")
simulate(scenario, strategies["lead_lag"], log_every=0)   # compile once
runs = {}
t0 = time.perf_counter()
for name, st in strategies.items():
    runs[name] = r = simulate(scenario, st)
    met = r.metrics()
    print(f"{name:12s} " + ", ".join(f"{k} {met[k]:.3g}" for k in (
        "initial_force_fight_peak_kN", "load_max_deviation_mrad") if k in met))
print(f"three runs in {time.perf_counter() - t0:.2f} s")

# %%
# Write the runs: one ``.mat`` file per strategy (``SimulationResult.to_mat``: a column
# vector per signal, ``t``, ``theta_c``, ..., in display units, and a struct ``units``);
# in MATLAB ``load('lead_lag.mat'); plot(t, theta_c)``.
out.mkdir(parents=True, exist_ok=True)
for name, r in runs.items():
    print(f"written: {r.to_mat(out / f'{name}.mat')}")
