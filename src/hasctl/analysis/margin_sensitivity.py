"""Parameter sensitivity of the loop margins and the closed-loop bandwidth.

:func:`parameter_sensitivity` varies one plant parameter group at a time
(:data:`hasctl.analysis.perturb.PERTURBATIONS`: bulk modulus, attachment
stiffness, surface inertia, valve flow gain, motor constants) by the given
factors (default -20, -10, +10, +20 %), and, for the ``orifice`` valve law,
the SHA operating load pressure from 0 to 80 % of the supply pressure
(the valve's flow gain falls and its flow-pressure coefficient rises with
load, :func:`hasctl.plant.linear.orifice_coefficients`). For each case it
reports the loop-at-a-time margins of both loops (other loop closed) and the
-3 dB bandwidth of theta_ref -> theta_c, as a table and a tornado plot.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..controllers.gains import GainSet
from ..controllers.tuned import DEFAULT_GAINS
from ..parameters import TABLE5, HASParameters
from ..plant import Plant, PlantOptions
from .closedloop import command_system
from .frequency import bandwidth, freqresp, log_grid, response_function
from .interconnect import broken_loop_direct, is_stable
from .margins import closed_loop_from_broken, json_float, margins_from_response
from .perturb import PERTURBATIONS, perturbed

if TYPE_CHECKING:
    from collections.abc import Sequence

    import control
    from matplotlib.figure import Figure

__all__ = ["SensitivityResult", "parameter_sensitivity", "METRICS", "METRIC_LABELS",
           "LOAD_FRACTIONS"]

METRICS = ("sha_gm_db", "sha_pm_deg", "sha_ms", "ema_gm_db", "ema_pm_deg", "ema_ms",
           "bandwidth_rad_s")
"""Metrics per case: SHA and EMA GM [dB], PM [deg], Ms [-]; command bandwidth [rad/s]."""

METRIC_LABELS = {"sha_gm_db": ("SHA GM", "dB"), "sha_pm_deg": ("SHA PM", "deg"),
                 "sha_ms": ("SHA Ms", "-"), "ema_gm_db": ("EMA GM", "dB"),
                 "ema_pm_deg": ("EMA PM", "deg"), "ema_ms": ("EMA Ms", "-"),
                 "bandwidth_rad_s": ("bandwidth", "rad/s")}
"""(readable name, unit) of each of :data:`METRICS`."""

LOAD_FRACTIONS = (0.0, 0.2, 0.4, 0.6, 0.8)
"""SHA operating load pressure as a fraction of supply pressure [-] (orifice valve law)."""


def _metrics(plant: Plant, gains: GainSet, w, load_pressure=0.0) -> dict:
    lin = plant.linear(load_pressure=load_pressure)
    out = {}
    stable = True
    for loop in ("sha", "ema"):
        sys = broken_loop_direct(lin, gains, loop)
        m = margins_from_response(response_function(sys, 0, "L"), w)
        out[f"{loop}_gm_db"] = m.gain_margin_db
        out[f"{loop}_pm_deg"] = m.phase_margin_deg
        out[f"{loop}_ms"] = m.sensitivity_peak
        if loop == "sha":
            stable = is_stable(np.linalg.eigvals(closed_loop_from_broken(sys)))
    wb = log_grid(1e-1, 1e4, 800)
    cs = command_system(plant, gains) if load_pressure == 0.0 else None
    if cs is None:  # orifice operating point: rebuild the command system at that pressure
        from .closedloop import _command_from_closed
        from .interconnect import closed_loop
        cs = _command_from_closed(closed_loop(plant, gains, load_pressure=load_pressure),
                                  plant.params.surface.radius)
    bw = bandwidth(wb, freqresp(cs, wb, 0, "theta_c"))
    out["bandwidth_rad_s"] = np.nan if bw is None else bw
    out["stable"] = stable
    return out


class SensitivityResult:
    """Margins and bandwidth per parameter case (result of :func:`parameter_sensitivity`).

    Attributes
    ----------
    nominal : dict
        Metrics (:data:`METRICS`: gain margins [dB], phase margins [deg], sensitivity
        peaks [-], command bandwidth [rad/s]) of the nominal plant, plus ``stable``.
    cases : dict
        ``(parameter, factor [-]) -> metrics``; for the load-pressure sweep the key is
        ``("load_pressure", fraction of supply [-])``.
    factors : tuple of float
        Parameter scale factors [-] of the sweep.
    load_fractions : tuple of float
        SHA operating load pressures as fractions of the supply pressure [-] (orifice law).
    """

    def __init__(self, nominal: Any, cases: Any, factors: Any, load_fractions: Any) -> None:
        self.nominal, self.cases = nominal, cases
        self.factors, self.load_fractions = factors, load_fractions

    def parameters(self) -> list:
        """Parameter names in the order analysed."""
        return list(dict.fromkeys(k[0] for k in self.cases))

    def to_dict(self) -> dict:
        """JSON-ready table: ``nominal`` and ``cases[param][factor] -> metrics``."""
        def clean(m):
            return {k: (bool(v) if k == "stable" else json_float(v)) for k, v in m.items()}
        cases: dict = {}
        for (p, f), m in self.cases.items():
            cases.setdefault(p, {})[f"{f:g}"] = clean(m)
        return {"metrics": list(METRICS), "units": {
            "sha_gm_db": "dB", "sha_pm_deg": "deg", "sha_ms": "-", "ema_gm_db": "dB",
            "ema_pm_deg": "deg", "ema_ms": "-", "bandwidth_rad_s": "rad/s"},
            "factors": list(self.factors), "load_fractions_of_supply": list(self.load_fractions),
            "nominal": clean(self.nominal), "cases": cases,
            "all_stable": bool(self.nominal["stable"]
                               and all(m["stable"] for m in self.cases.values()))}

    def swing(self, param: str, metric: str) -> tuple[float, float]:
        """(lowest, highest) value of ``metric`` over the cases of ``param``."""
        vals = [m[metric] for (p, _), m in self.cases.items() if p == param]
        return float(np.min(vals)), float(np.max(vals))

    def plot(self, fig: Figure | None = None,
             metrics: Any = ("sha_pm_deg", "ema_gm_db", "ema_pm_deg",
                                  "bandwidth_rad_s")
            ) -> control.ControlPlot:
        """Tornado plot: change of each metric from nominal over each parameter's range."""
        import matplotlib.pyplot as plt

        from .._plotting import control_plot
        fig = fig or plt.figure(figsize=(11, 5), layout="constrained")
        axs = fig.subplots(1, len(metrics), sharey=True)
        params = self.parameters()
        m0 = metrics[0]
        width = [np.ptp(self.swing(p, m0)) for p in params]
        order = list(np.argsort(width))  # one order for all panels (shared y axis)
        y = np.arange(len(params))
        for ax, met in zip(np.atleast_1d(axs), metrics, strict=True):
            nom = self.nominal[met]
            lo = [self.swing(params[i], met)[0] - nom for i in order]
            hi = [self.swing(params[i], met)[1] - nom for i in order]
            ax.barh(y, np.subtract(hi, lo), left=lo, color="C0")
            ax.axvline(0, color="k", lw=0.6)
            ax.set_yticks(y, [params[i] for i in order])
            name, unit = METRIC_LABELS[met]
            ax.set_title(f"{name}\n(nominal {nom:.3g} {unit})", fontsize=9)
            ax.set_xlabel(f"change from nominal [{unit}]")
        fig.suptitle(f"parameter sensitivity (factors {', '.join(f'{f:g}' for f in self.factors)}"
                     f"; orifice load pressure 0..{max(self.load_fractions):g} p_s)")
        return control_plot(fig, np.atleast_1d(axs).reshape(1, -1))


def parameter_sensitivity(params: HASParameters = TABLE5, gains: GainSet = DEFAULT_GAINS, *,
                          factors: Sequence[float] = (0.8, 0.9, 1.1, 1.2),
                          load_fractions: Sequence[float] = LOAD_FRACTIONS, quick: bool = False
                         ) -> SensitivityResult:
    """Margins and bandwidth as plant parameters vary one at a time.

    Parameters
    ----------
    params : HASParameters
        Nominal parameters (default Table 5).
    gains : GainSet
        PID gains (fixed).
    factors : sequence of float
        Multipliers of each parameter group [-].
    load_fractions : sequence of float
        Operating load pressure / supply pressure [-] for the orifice valve law.
    quick : bool
        Coarser frequency grid.

    Returns
    -------
    SensitivityResult
    """
    w = log_grid(1e-3, 1e5, 1000 if quick else 2000)
    nominal = _metrics(Plant(params), gains, w)
    cases = {}
    for name in PERTURBATIONS:
        for f in factors:
            cases[(name, float(f))] = _metrics(Plant(perturbed(params, name, f)), gains, w)
    orifice = Plant(params, PlantOptions(valve_law="orifice"))
    for fr in load_fractions:
        cases[("load_pressure", float(fr))] = _metrics(
            orifice, gains, w, load_pressure=fr * params.sha.supply_pressure)
    return SensitivityResult(nominal, cases, tuple(factors), tuple(load_fractions))
