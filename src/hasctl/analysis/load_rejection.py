"""Load-induced metrics from a paired run: the same run with and without its jerk load.

The run's own load metrics (:mod:`hasctl.simulation.metrics`) measure the tracking
error and the force fight *during* the load region, which for a moving command also
contains what the controller does without any load. The paired metrics here remove
that part: the scenario is run twice on the same plant, strategy, options and design
model - once as given, once with its load disabled (``JerkLoad(enabled=False)``, which
keeps ``load.start_time`` and so the same regions) - and the difference is taken sample
by sample:

``load_induced_deviation_mrad``       max over the load region of
                                      ``|theta_c(loaded) - theta_c(unloaded)|`` [mrad],
                                      ``theta_c = x_c / r_c``
``load_induced_force_fight_peak_kN``  max over the load region of
                                      ``|F_fight(loaded) - F_fight(unloaded)|`` [kN],
                                      ``F_fight = F_s - F_m`` as in the run's metrics

The load region is that of the run's metrics (:func:`~hasctl.simulation.metrics.load_region`:
``load.start_time <= t`` to the end of the run). Both runs must log every sample
(``log_every=1``), so that the maxima use every sample as the run's metrics do.

For many runs, :func:`paired_metrics` is a ``reduce`` for
:func:`hasctl.simulation.simulate_many`: in the worker it runs the unloaded twin of
each (loaded) result and returns the run's metrics plus the induced ones.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError, SimulationError, one_line, shorten
from ..metric_lists import LOAD_INDUCED_METRICS
from ..parameters import TABLE5

if TYPE_CHECKING:
    from ..controllers.design import DesignModel
    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions
    from ..simulation.results import SimulationResult
    from ..simulation.scenarios import Scenario

__all__ = ["INDUCED_METRICS", "unloaded_scenario", "run_pair", "induced_response",
           "induced_metrics", "paired_metrics", "PairFailed"]

INDUCED_METRICS = LOAD_INDUCED_METRICS
"""Names of the paired metrics (units in the names: [mrad], [kN])."""


def unloaded_scenario(scenario: Scenario) -> Scenario:
    """The scenario with its jerk load disabled (same onset, so the same metric regions).

    Parameters
    ----------
    scenario : Scenario
        The loaded scenario (times [s], load [N]).

    Returns
    -------
    Scenario
        Named ``"<name> (unloaded)"``; ``load.enabled = False``, every other field equal.
    """
    from ..simulation.scenarios import Scenario
    if not isinstance(scenario, Scenario):
        raise ParameterError(f"scenario must be a Scenario, got {type(scenario).__name__} "
                             f"{shorten(scenario)}")
    return scenario.replace(name=f"{scenario.name} (unloaded)",
                            load=dataclasses.replace(scenario.load, enabled=False))


def run_pair(scenario: Scenario, strategy: Strategy, params: HASParameters = TABLE5,
             options: PlantOptions | None = None, design: DesignModel | None = None
            ) -> tuple[SimulationResult, SimulationResult]:
    """Simulate a scenario with and without its load (full-rate logs).

    Parameters
    ----------
    scenario : Scenario
        The loaded scenario (load [N], times [s]).
    strategy : Strategy
        Controller.
    params : HASParameters
        Simulated plant (SI units, default Table 5).
    options : PlantOptions, optional
        Simulated plant's options (default the engine's).
    design : DesignModel, optional
        Controller's design model (default as :func:`hasctl.simulation.simulate`).

    Returns
    -------
    (SimulationResult, SimulationResult)
        ``(loaded, unloaded)``; both runs use the same design model.
    """
    from ..simulation.engine import DEFAULT_OPTIONS, simulate
    options = DEFAULT_OPTIONS if options is None else options
    loaded = simulate(scenario, strategy, params, options, log_every=1, design=design)
    unloaded = simulate(unloaded_scenario(scenario), strategy, params, options, log_every=1,
                        design=loaded.design)
    return loaded, unloaded


def _check_pair(loaded, unloaded):
    from ..simulation.results import SimulationResult
    for label, r in (("loaded", loaded), ("unloaded", unloaded)):
        if not isinstance(r, SimulationResult):
            raise ParameterError(f"{label} must be a SimulationResult, got "
                                 f"{type(r).__name__}")
        if r.log_every != 1:
            raise ParameterError(
                f"{label} run: log_every = {r.log_every}; allowed 1 (the induced metrics "
                "use every sample, as the run's metrics do)")
    a, b = loaded.job, unloaded.job
    sa, sb = a.scenario, b.scenario
    same = {"command": sa.command == sb.command, "duration [s]": sa.duration == sb.duration,
            "sample_rate [Hz]": sa.sample_rate == sb.sample_rate,
            "integrator": sa.integrator == sb.integrator and sa.substeps == sb.substeps,
            "load.start_time [s]": sa.load.start_time == sb.load.start_time,
            "plant parameters and options": np.array_equal(a.p, b.p),
            "design model": np.array_equal(a.d, b.d),
            "controller": (np.array_equal(a.cp, b.cp) and np.array_equal(a.cs0, b.cs0)
                           and all(np.array_equal(x, y)
                                   for x, y in zip(a.tables, b.tables, strict=True)))}
    bad = [k for k, ok in same.items() if not ok]
    if bad:
        raise ParameterError(f"the two runs are not a pair: they differ in {', '.join(bad)}; "
                             "allowed: the same run with only the load amplitude changed")
    if b.lp[4] != 0.0:
        raise ParameterError(f"unloaded run has a load amplitude of {b.lp[4]:g} N; allowed 0 N "
                             "(load.enabled = false or load.amplitude = 0)")


def induced_response(loaded: SimulationResult, unloaded: SimulationResult) -> dict:
    """Sample-by-sample difference loaded minus unloaded, over the whole run.

    Parameters
    ----------
    loaded, unloaded : SimulationResult
        A pair (:func:`run_pair`), both logged at every sample.

    Returns
    -------
    dict
        ``"t"`` [s], ``"theta_c"`` [mrad] and ``"F_fight"`` [kN] (the differences, signed:
        loaded minus unloaded), ``"load_region"`` (bool mask of the metrics' load region).

    Raises
    ------
    ParameterError
        The runs are not a pair (different plant, controller, design model, command or
        timing; a load in the "unloaded" run; a decimated log).
    """
    from ..simulation.metrics import load_region
    _check_pair(loaded, unloaded)
    t = loaded.t
    return {"t": t,
            "theta_c": loaded.signal("theta_c") - unloaded.signal("theta_c"),
            "F_fight": loaded.signal("F_fight") - unloaded.signal("F_fight"),
            "load_region": load_region(t, loaded.scenario.load.start_time)}


def induced_metrics(loaded: SimulationResult, unloaded: SimulationResult) -> dict:
    """The load-induced metrics of the module docstring from a pair of runs.

    Parameters
    ----------
    loaded, unloaded : SimulationResult
        As for :func:`induced_response`.

    Returns
    -------
    dict
        ``load_induced_deviation_mrad`` [mrad], ``load_induced_force_fight_peak_kN`` [kN];
        NaN for an empty load region (as the run's metrics).
    """
    from ..simulation.metrics import peak_abs as _peak
    d = induced_response(loaded, unloaded)
    m = d["load_region"]
    return {"load_induced_deviation_mrad": _peak(d["theta_c"][m]),
            "load_induced_force_fight_peak_kN": _peak(d["F_fight"][m])}


class PairFailed(SimulationError):
    """The unloaded twin of a run failed (raised or returned by :func:`paired_metrics`).

    The message names the run and the error; values in it carry their units (e.g. [s]).
    """


def paired_metrics(result: SimulationResult, errors: str = "return") -> dict | PairFailed:
    """A ``reduce`` for ``simulate_many``: the run's metrics plus the induced metrics.

    Runs the unloaded twin of ``result`` (same plant, options, strategy and design model;
    :func:`unloaded_scenario`) in the worker and returns
    ``{**result.metrics(), **induced_metrics(result, twin)}``. Use it with
    ``simulate_many(..., log_every=1, reduce=paired_metrics)``.

    Parameters
    ----------
    result : SimulationResult
        The loaded run, logged at every sample.
    errors : {"return", "raise"}
        If the twin fails with a SimulationError: return a :class:`PairFailed` (like
        ``simulate_many(errors="return")`` does for the loaded run) or raise it.

    Returns
    -------
    dict or PairFailed
        Metric name -> value (units in the names, e.g. [mrad], [kN]).
    """
    from ..simulation.engine import simulate
    if errors not in ("return", "raise"):
        raise ParameterError(f"errors = {shorten(errors)} is not allowed; allowed: return, raise")
    if getattr(result, "log_every", None) != 1:      # refused before the twin is run
        _check_pair(result, result)
    try:
        twin = simulate(unloaded_scenario(result.scenario), result.strategy, result.params,
                        result.options, log_every=1, design=result.design)
    except SimulationError as exc:
        fail = PairFailed(one_line(f"unloaded twin of scenario '{result.scenario.name}', "
                                   f"strategy '{result.strategy.name}' failed: {exc}"))
        if errors == "raise":
            raise fail from exc
        return fail
    return {**result.metrics(), **induced_metrics(result, twin)}
