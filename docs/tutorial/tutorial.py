"""
From parameters to report
=========================

One pass through hasctl: load and alter a parameter set, build the coupled plant, check
the linear margins of the PID loops, run one nonlinear sampled-data simulation, compare
the three control strategies, and write the report with ``hasctl report``.

Everything here is public API (:doc:`../api/index`); the command line has the same
operations (:doc:`../../cli`). This page is executed when the documentation is built.
"""

# %%
# Parameters
# ----------
# ``TABLE5`` is the source paper's Table 5 in SI units. ``replace`` returns a validated
# copy (``section__field`` names); a TOML file overrides the fields it names and takes the
# rest from Table 5. A value outside its allowed range raises a one-line
# ``ParameterError`` naming the quantity, the value, its unit and what is allowed.
import tempfile
from pathlib import Path

import hasctl

p = hasctl.TABLE5
print(f"SHA bulk modulus {p.sha.bulk_modulus:.3g} Pa, surface inertia {p.surface.inertia} kg m^2")

aerated = p.replace(sha__bulk_modulus=5.6e8)          # entrained air: a softer oil column

work = Path(tempfile.mkdtemp(prefix="hasctl-tutorial-"))
(work / "params.toml").write_text("[surface]\ninertia = 7.0  # kg m^2\n")
heavier = hasctl.load_parameters(work / "params.toml")
print(f"from TOML: surface inertia {heavier.surface.inertia} kg m^2, "
      f"bulk modulus {heavier.sha.bulk_modulus:.3g} Pa (from Table 5)")

try:
    p.replace(sha__bulk_modulus=-1.0)
except hasctl.ParameterError as exc:
    print("ParameterError:", exc)

# %%
# The plant
# ---------
# ``Plant`` couples the SHA, the EMA and the surface. ``linear()`` is the analytic
# small-signal model as a python-control ``StateSpace`` (inputs valve current ``u_sv``
# [A], motor voltage ``u_m`` [V], air load ``F_air`` [N]).
import numpy as np

plant = hasctl.Plant(p)
lin = plant.linear()
print("inputs:", lin.input_labels)
print("outputs:", lin.output_labels)
poles = np.sort_complex(lin.poles())
print(f"fastest open-loop pole: {np.max(np.abs(poles)):.4g} rad/s")

# %%
# Linear margins
# --------------
# Loop-at-a-time margins of each position loop with the stored PSO-tuned PID gains, the
# other loop closed (the project's requirement: GM >= 6 dB, PM >= 45 deg).
from hasctl.analysis import loop_margins

for loop in ("sha", "ema"):
    m = loop_margins(plant, loop=loop, other="closed", quick=True)
    print(f"{loop}: GM {m.gain_margin_db:.2f} dB, PM {m.phase_margin_deg:.1f} deg")
cplt = m.plot()       # Bode and Nyquist of the EMA loop (a python-control ControlPlot)

# %%
# One simulation
# --------------
# The nonlinear sampled-data loop at 10 kHz: the 30 mrad step with the jerk load, the
# intelligent strategy (trajectory generator, feed-forward, fuzzy-scheduled PIDs, force
# loops). The first run compiles the engine (numba); later runs take milliseconds.
from hasctl.controllers import STRATEGIES
from hasctl.simulation import SCENARIOS

r = hasctl.simulate(SCENARIOS["step"], STRATEGIES["intelligent"])
metrics = r.metrics()
print(f"initial force fight peak {metrics['initial_force_fight_peak_kN']:.3f} kN")
print(r.provenance_line())
cplt = r.plot()      # a python-control ControlPlot, like every result object's plot()

# %%
# Compare strategies
# ------------------
# The same scenario with the three strategies of the fair comparison, in one batch
# (``simulate_many`` returns the results in job order).
names = ("pid", "classical", "intelligent")
runs = hasctl.simulate_many([(SCENARIOS["step"], STRATEGIES[s]) for s in names])
keys = ("initial_force_fight_peak_kN", "force_fight_rms_kN")
print(f"{'strategy':12s}" + "".join(f"{k:>32s}" for k in keys))
for name, run in zip(names, runs, strict=True):
    m = run.metrics()
    print(f"{name:12s}" + "".join(f"{m[k]:32.3f}" for k in keys))

import matplotlib.pyplot as plt

fig, ax = plt.subplots(figsize=(8, 3.5))
for name, run in zip(names, runs, strict=True):
    ax.plot(run.t, run.signal("F_fight"), label=name)
ax.set_xlabel("time [s]")
ax.set_ylabel("force fight [kN]")
ax.set_title("30 mrad step with the jerk load")
ax.legend()
fig.tight_layout()

# %%
# The report
# ----------
# ``hasctl report`` computes everything (model summary, linear analyses, the fair
# comparison) and writes one folder atomically; ``--quick`` shortens every analysis and
# scenario (the committed ``reports/`` folder is the full run). The same from Python:
# ``hasctl.report.write_report(out)``.
from hasctl.cli import main

out = work / "report"
rc = main(["report", "--quick", "--out", str(out)])
print("exit code", rc)
print(sorted(f.name for f in out.iterdir())[:12], "...")

# %%
# The temporary folder of this page is removed again.
import shutil

shutil.rmtree(work)
