"""Simulate one scenario with one strategy: :func:`simulate`, the public entry point.

:func:`prepare` (:mod:`.job`) validates a run and packs it into an immutable :class:`Job`;
the monitors' design-model reference is computed next (:mod:`.reference`), and
:func:`simulate` runs the job (:func:`.runner.run_job`, through the compiled sampled-data
loop of :mod:`.loop`: sensors, controllers, zero-order hold, RK4 plant) and wraps the log
in a :class:`~hasctl.simulation.results.SimulationResult`.

Accuracy: checked against a ``solve_ivp`` (Radau, rtol 1e-10) integration of
the same sampled-data loop in ``tests/test_engine_reference.py``.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from ..errors import ParameterError, check_real, shorten
from ..parameters import TABLE5, HASParameters
from .compiled_loop import N_WORK  # noqa: F401  (its old path)
from .job import (
    DEFAULT_OPTIONS,
    MIN_SAMPLES_PER_MODE,
    Job,
    fastest_mode_hz,
    prepare,
)
from .reference import reference_positions
from .runner import run_job

if TYPE_CHECKING:
    from ..controllers.design import DesignModel
    from ..controllers.monitoring import MonitorSettings
    from ..controllers.strategies import Strategy
    from ..plant.options import PlantOptions
    from .results import SimulationResult
    from .scenarios import Scenario

__all__ = ["simulate", "prepare", "Job", "MIN_SAMPLES_PER_MODE", "fastest_mode_hz",
           "DEFAULT_OPTIONS"]


def simulate(scenario: Scenario, strategy: Strategy, params: HASParameters = TABLE5,
             options: PlantOptions = DEFAULT_OPTIONS, log_every: int | None = 1,
             max_wall_time: float = 600.0, max_samples: int = 100_000_000,
             design: DesignModel | None = None, monitor: MonitorSettings | None = None
             ) -> SimulationResult:
    """Simulate one scenario with one strategy on the nonlinear plant.

    Parameters
    ----------
    scenario : Scenario
        Command, load, duration, controller rate, RK4 substeps.
    strategy : Strategy
        Controller configuration.
    params : HASParameters
        Parameters of the simulated plant (default Table 5).
    options : PlantOptions
        Valve law, efficiency placement, limits of the simulated plant.
    log_every : int or None
        Keep every ``log_every``-th sample in the result's time series; 0 or None keeps
        none (metrics only). The metrics and counts always use every sample.
    max_wall_time : float
        Wall-time cap [s]; exceeded -> SimulationError.
    max_samples : int
        Sample-count cap; a longer scenario -> ParameterError.
    design : DesignModel, optional
        The controller's design model; default the strategy's (``strategy.design``) or,
        if that is None, the simulated plant's own ``params`` and ``options``.
    monitor : MonitorSettings, optional
        Thresholds and persistence times of the fault monitors (default
        :data:`hasctl.controllers.monitoring.DEFAULT_MONITOR`); they run when
        ``scenario.monitoring`` is true.

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        A state became non-finite (names the time and the state) or the wall-time cap hit.

    Notes
    -----
    Paper Section 5 (the sampled-data loop of Figure 2 with Eq. 17-22).
    """
    log_every = 0 if log_every is None else log_every
    if isinstance(log_every, bool) or not isinstance(log_every, int) or log_every < 0:
        raise ParameterError(f"log_every = {shorten(log_every)} must be an integer >= 1 (or "
                             "0/None: "
                             "no time series, metrics only)")
    check_real("max_wall_time", max_wall_time, "s", low=0.0, low_open=False)
    job = prepare(scenario, strategy, params, options, design, monitor)
    if scenario.monitoring:     # what the monitors compare with: a design-model run
        job = dataclasses.replace(job, reference=reference_positions(scenario, strategy,
                                                                     job.design))
    return run_job(job, log_every, max_wall_time, max_samples)
