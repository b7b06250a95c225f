"""Fault metrics from a paired run: the same scenario with its fault and without it.

The scenario is run twice on the same plant, strategy, options and design model - once
with its ``fault`` (:class:`hasctl.simulation.fault_spec.Fault`), once healthy
(``fault = None``) - both logged at every sample. With ``t_f`` the fault's onset time and
"after the onset" the samples ``t_k >= t_f`` (the fault acts from the first of them,
docs/model.md, section 'Faults'); times are delays from ``t_f``:

==============================  ==========================================================
``fault_transient_deviation_mrad``  max after the onset of
                                    ``|theta_c(faulted) - theta_c(healthy)|`` [mrad]
``fault_force_fight_peak_kN``   max after the onset of ``|F_fight(faulted)|`` [kN],
                                ``F_fight = F_s - F_m``
``fault_detection_time_s``      delay from ``t_f`` to the first monitor trip [s]
                                (:attr:`SimulationResult.events`); None without a trip
                                (also for an unmonitored run)
``fault_recovery_time_s``       delay from ``t_f`` to the first sample after which the
                                deviation stays below :data:`RECOVERY_MRAD` (0.5 mrad) to
                                the end [s]; 0.0 if it never reaches it; None if it is
                                above it at the last sample (never recovered)
``steady_force_fight_kN``       mean ``F_fight(faulted)`` over the last
                                :data:`STEADY_WINDOW_S` (0.5 s) of the run [kN], signed
``sha_force_peak_kN``           max after the onset of ``|F_s(faulted)|`` [kN]
``ema_force_peak_kN``           max after the onset of ``|F_m(faulted)|`` [kN]
``sha_stall_force_kN``          ``A_j (p_s - p_r)`` [kN] (the SHA's force limit with the
                                orifice valve law)
``ema_stall_force_kN``          ``k_t N_force i_m,max`` [kN] (the EMA's at its current
                                limit; ``N_force`` of the run's efficiency option)
==============================  ==========================================================
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from ..parameters import TABLE5

if TYPE_CHECKING:
    from ..controllers.design import DesignModel
    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions
    from ..simulation.results import SimulationResult
    from ..simulation.scenarios import Scenario

__all__ = ["FAULT_METRICS", "RECOVERY_MRAD", "STEADY_WINDOW_S", "healthy_scenario",
           "run_fault_pair", "fault_metrics", "stall_forces"]

FAULT_METRICS = ("fault_transient_deviation_mrad", "fault_force_fight_peak_kN",
                 "fault_detection_time_s", "fault_recovery_time_s", "steady_force_fight_kN",
                 "sha_force_peak_kN", "sha_stall_force_kN", "ema_force_peak_kN",
                 "ema_stall_force_kN")
"""Names of the fault metrics (units in the names)."""
RECOVERY_MRAD = 0.5
"""Deviation below which the surface counts as recovered [mrad]."""
STEADY_WINDOW_S = 0.5
"""Window at the end of the run of ``steady_force_fight_kN`` [s]."""


def healthy_scenario(scenario: Scenario) -> Scenario:
    """The scenario without its fault (every other field equal).

    Parameters
    ----------
    scenario : Scenario
        A scenario with a fault (times [s]).

    Returns
    -------
    Scenario
        Named ``"<name> (healthy)"``, ``fault = None``.
    """
    from ..simulation.scenarios import Scenario
    if not isinstance(scenario, Scenario) or scenario.fault is None:
        raise ParameterError("scenario must be a Scenario with a fault (scenario.fault is "
                             "None or not a Scenario)")
    return scenario.replace(name=f"{scenario.name} (healthy)", fault=None)


def run_fault_pair(scenario: Scenario, strategy: Strategy, params: HASParameters = TABLE5,
                   options: PlantOptions | None = None, design: DesignModel | None = None
                  ) -> tuple[SimulationResult, SimulationResult]:
    """Simulate a scenario with and without its fault (full-rate logs).

    Parameters
    ----------
    scenario : Scenario
        With a fault (onset [s], size [kind unit]).
    strategy : Strategy
        Controller.
    params : HASParameters
        Simulated plant (SI, default Table 5).
    options : PlantOptions, optional
        Plant options (default the engine's).
    design : DesignModel, optional
        Controller's design model (default as :func:`hasctl.simulation.simulate`).

    Returns
    -------
    (SimulationResult, SimulationResult)
        ``(faulted, healthy)``.
    """
    from ..simulation.engine import DEFAULT_OPTIONS, simulate
    options = DEFAULT_OPTIONS if options is None else options
    healthy_sc = healthy_scenario(scenario)
    faulted = simulate(scenario, strategy, params, options, log_every=1, design=design)
    healthy = simulate(healthy_sc, strategy, params, options, log_every=1,
                       design=faulted.design)
    return faulted, healthy


def stall_forces(params: HASParameters, options: PlantOptions) -> tuple[float, float]:
    """``(A_j (p_s - p_r), k_t N_force i_m,max)`` [N]: the SHA's and the EMA's stall forces.

    Parameters
    ----------
    params : HASParameters
        Parameter set (SI).
    options : PlantOptions
        Options (the EMA force ratio ``N_force`` [rad/m]).

    Returns
    -------
    (float, float)
        SHA and EMA stall force [N].
    """
    s, e = params.sha, params.ema
    _n_kin, n_force = options.ema_ratios(e)
    return (s.piston_area * (s.supply_pressure - s.return_pressure),
            e.torque_constant * n_force * e.max_current)


def _check_pair(faulted, healthy):
    from ..simulation.results import SimulationResult
    for label, r in (("faulted", faulted), ("healthy", healthy)):
        if not isinstance(r, SimulationResult):
            raise ParameterError(f"{label} must be a SimulationResult, got {type(r).__name__}")
        if r.log_every != 1:
            raise ParameterError(f"{label} run: log_every = {r.log_every}; allowed 1 (the "
                                 "fault metrics use every sample)")
    if faulted.scenario.fault is None:
        raise ParameterError("faulted run has no fault (scenario.fault is None)")
    if healthy.scenario.fault is not None:
        raise ParameterError(f"healthy run has a fault ({healthy.scenario.fault.label()})")
    a, b = faulted.job, healthy.job
    if not (faulted.scenario.replace(name="x", fault=None) == healthy.scenario.replace(name="x")
            and np.array_equal(a.p, b.p) and np.array_equal(a.d, b.d)
            and np.array_equal(a.cp, b.cp)):
        raise ParameterError("the two runs are not a pair: allowed the same scenario, plant, "
                             "design model and controller with only the fault removed")


def fault_metrics(faulted: SimulationResult, healthy: SimulationResult) -> dict:
    """The fault metrics of the module docstring from a pair of runs.

    Parameters
    ----------
    faulted, healthy : SimulationResult
        A pair (:func:`run_fault_pair`), both logged at every sample.

    Returns
    -------
    dict
        Metric name -> value ([mrad], [kN], [s]; None where the module docstring says).
    """
    from ..simulation.metrics import peak_abs as _peak
    _check_pair(faulted, healthy)
    assert faulted.scenario.fault is not None  # for the type checker: _check_pair refused None
    t = faulted.t
    t_f = faulted.scenario.fault.time
    after = t >= t_f - 1e-9 * faulted.scenario.dt
    dev = np.abs(faulted.signal("theta_c") - healthy.signal("theta_c"))[after]
    fight = faulted.signal("F_fight")
    above = np.flatnonzero(dev >= RECOVERY_MRAD)
    ta = t[after]
    if above.size == 0:
        recovery = 0.0
    elif above[-1] == dev.size - 1:
        recovery = None
    else:
        recovery = float(ta[above[-1] + 1] - t_f)
    last = t >= t[-1] - STEADY_WINDOW_S + 0.5 * faulted.scenario.dt
    t_det = faulted.events["detection_time_s"]
    detection = None if t_det is None else float(t_det - t_f)
    f_sha, f_ema = stall_forces(faulted.params, faulted.options)
    return {"fault_transient_deviation_mrad": _peak(dev),
            "fault_force_fight_peak_kN": _peak(fight[after]),
            "fault_detection_time_s": detection,
            "fault_recovery_time_s": recovery,
            "steady_force_fight_kN": float(np.mean(fight[last])),
            "sha_force_peak_kN": _peak(faulted.signal("F_s")[after]),
            "sha_stall_force_kN": f_sha * 1e-3,
            "ema_force_peak_kN": _peak(faulted.signal("F_m")[after]),
            "ema_stall_force_kN": f_ema * 1e-3}
