"""One Monte Carlo run: the sampled plant of run ``k`` simulated with every strategy.

:class:`StudySpec` is everything that defines a study (scenario, strategies, uncertainty,
study seed, sensor noise, whether the linear margins are computed); :func:`run_point`
evaluates run ``k`` for every strategy and returns one row per strategy (the columns of
:func:`columns`); :func:`run_chunk` does it for a range of runs (the unit of work sent to
a worker process or a Dask worker: it returns rows only, small values).

Run ``k`` draws its uniform numbers from ``SeedSequence(seed, spawn_key=(k,))``
(:func:`hasctl.montecarlo.uncertainty.run_uniforms`), so its rows depend on nothing but
``(spec, k)``: not on the worker count, the executor, the order of completion or a
resumption. Every strategy sees the same plant and the same sensor-noise seed (common
random numbers). Each controller's design model is the nominal one
(:data:`hasctl.analysis.mismatch.NOMINAL_DESIGN`): the plant is sampled, the
controllers are not re-designed for it.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..errors import ParameterError, SimulationError, one_line
from .uncertainty import Uncertainty, run_uniforms

if TYPE_CHECKING:
    from collections.abc import Iterable

    from ..parameters import HASParameters
    from ..simulation.scenarios import Scenario

__all__ = ["StudySpec", "run_point", "run_chunk", "columns", "LINEAR_COLUMNS",
           "STATUS_OK", "STATUS_SIMULATION_ERROR", "STATUS_INVALID_SAMPLE", "STATUS_ERROR",
           "NOISE_CHOICES", "EXTRA_METRICS", "run_inputs", "engine_metrics"]

STATUS_OK = "ok"
STATUS_SIMULATION_ERROR = "simulation-error"
"""The run diverged or hit the wall-time cap (:class:`~hasctl.errors.SimulationError`)."""
STATUS_INVALID_SAMPLE = "invalid-sample"
"""The sampled values do not make a valid parameter set (a consistency check failed)."""
STATUS_ERROR = "error"
"""Any other failure (a bug): recorded with its message, the batch goes on."""

NOISE_CHOICES = ("ideal", "typical")
"""Sensor models of a study (:class:`hasctl.plant.sensor_model.SensorModel` presets)."""

LINEAR_COLUMNS = ("lin_gm_sha_db", "lin_pm_sha_deg", "lin_gm_ema_db", "lin_pm_ema_deg",
                  "lin_stable")
"""Linear loop-at-a-time margins of the sampled plant with the strategy's frozen gains
(:func:`hasctl.analysis.frozen.frozen_margins`): gain margin [dB], phase margin [deg] of
each loop, and 1/0 for a strictly stable closed loop."""

EXTRA_METRICS = ("final_force_fight_kN",)
"""Metrics added to the engine's: the force fight ``k_s (x_s - x_c) - k_ms (x_m - x_c)`` at
the final state [kN] (the static balance of a sensor-offset study)."""


@dataclass(frozen=True)
class StudySpec:
    """Everything that defines a Monte Carlo study (the rows depend on it and ``k`` only).

    Attributes
    ----------
    scenario : Scenario
        The simulated case (times [s], load [N]).
    strategies : tuple of str
        Strategy names (:data:`hasctl.controllers.STRATEGIES`).
    uncertainty : Uncertainty
        The parameter distributions (SI units).
    seed : int
        Study seed (>= 0).
    noise : str
        ``"ideal"`` or ``"typical"`` sensors (the noise seed of run k is drawn from its
        seed sequence).
    linear : bool
        Whether the linear margins :data:`LINEAR_COLUMNS` are computed per sample.
    metrics : tuple of str
        The metric columns (the engine's metrics of the scenario plus
        :data:`EXTRA_METRICS`).
    """

    scenario: Scenario
    strategies: tuple
    uncertainty: Uncertainty
    seed: int = 0
    noise: str = "ideal"
    linear: bool = True
    metrics: tuple = ()


def columns(spec: StudySpec) -> list[str]:
    """The columns of ``runs.csv``, in order [-].

    Parameters
    ----------
    spec : StudySpec
        The study.

    Returns
    -------
    list of str
        ``index, strategy, status, message``, the sampled parameters (``section.field``,
        SI units), ``noise_seed``, the metrics (units in their names), the linear margins
        (if on), ``wall_time_s``.
    """
    cols = ["index", "strategy", "status", "message"]
    cols += [d.name for d in spec.uncertainty.distributions]
    cols += ["noise_seed", *spec.metrics]
    if spec.linear:
        cols += list(LINEAR_COLUMNS)
    return cols + ["wall_time_s"]


@functools.lru_cache(maxsize=32)
def _strategy(name: str):
    from ..analysis.mismatch import NOMINAL_DESIGN
    from ..controllers.strategies import get_strategy
    return get_strategy(name).replace(design=NOMINAL_DESIGN)


def run_inputs(spec: StudySpec, k: int, strategy: str) -> tuple:
    """What run ``k`` simulates for one strategy: ``(scenario, strategy, values, params)``.

    Parameters
    ----------
    spec : StudySpec
        The study.
    k : int
        Run index (>= 0).
    strategy : str
        Strategy name.

    Returns
    -------
    tuple
        The scenario (with run k's sensor-noise seed), the strategy (nominal design
        model), the sampled values ``{section.field: value}`` [SI] and the noise seed [-].
        The parameter set itself is ``spec.uncertainty.params(values)`` (it may raise
        ParameterError for an invalid sample).
    """
    u, noise_seed = run_uniforms(spec.seed, k, len(spec.uncertainty.random))
    values = spec.uncertainty.values(u)
    sc = spec.scenario
    if spec.noise != "ideal":
        from ..plant.sensor_model import SensorModel
        sc = sc.replace(sensors=SensorModel.preset(spec.noise, noise_seed))
    return sc, _strategy(strategy), values, noise_seed


def _linear(strategy, params) -> dict:
    from ..analysis.frozen import frozen_gains, frozen_margins
    from ..plant import Plant
    lin = Plant(params).linear()
    fg = frozen_gains(strategy)
    out, stable = {}, True
    for loop in ("sha", "ema"):
        m = frozen_margins(lin, params, fg, loop)
        out[f"lin_gm_{loop}_db"] = float(m.gain_margin_db)
        out[f"lin_pm_{loop}_deg"] = float(m.phase_margin_deg)
        stable &= bool(m.stable)
    out["lin_stable"] = 1 if stable else 0
    return out


def _final_fight(res, params) -> float:
    """Force fight ``F_s - F_m`` at the run's final state [kN] (the one force function)."""
    from ..plant.layout import pack_parameters
    from ..plant.rhs import actuator_forces
    f_s, f_m = actuator_forces(res.final_state, pack_parameters(params))
    return (f_s - f_m) * 1e-3


def run_point(spec: StudySpec, k: int) -> list[dict]:
    """Run ``k`` of the study for every strategy.

    Parameters
    ----------
    spec, k : StudySpec, int
        The study and the run index (>= 0), as :func:`run_inputs`.

    Returns
    -------
    list of dict
        One row per strategy (keys :func:`columns`; metrics in the units of their names,
        e.g. [kN], [mrad]; absent metrics for a failed run). A failure is a row with its
        status and one-line message, never an exception.
    """
    from ..simulation.engine import simulate
    rows = []
    u, noise_seed = run_uniforms(spec.seed, k, len(spec.uncertainty.random))
    values = spec.uncertainty.values(u)
    params: HASParameters | None
    bad: str | None
    try:
        params = spec.uncertainty.params(values)
        bad = None
    except ParameterError as exc:
        params, bad = None, one_line(exc)
    for name in spec.strategies:
        row = {"index": k, "strategy": name, "status": STATUS_OK, "message": "",
               **values, "noise_seed": noise_seed}
        t0 = time.perf_counter()
        if bad is not None or params is None:
            row.update(status=STATUS_INVALID_SAMPLE, message=bad)
        else:
            sc, st, _v, _s = run_inputs(spec, k, name)
            try:
                res = simulate(sc, st, params, log_every=0)
                met = res.metrics()
                row.update({m: met.get(m, math.nan) for m in spec.metrics
                            if m not in EXTRA_METRICS})
                row["final_force_fight_kN"] = _final_fight(res, params)
                if spec.linear:
                    row.update(_linear(st, params))
            except SimulationError as exc:
                row.update(status=STATUS_SIMULATION_ERROR, message=one_line(exc))
            except Exception as exc:  # recorded, never kills the batch
                row.update(status=STATUS_ERROR,
                           message=one_line(f"{type(exc).__name__}: {exc}"))
        row["wall_time_s"] = time.perf_counter() - t0
        rows.append(row)
    return rows


def run_chunk(spec: StudySpec, k0: int, k1: int) -> list[dict]:
    """Runs ``k0 <= k < k1`` (the unit of work of a worker): their rows, in order.

    Parameters
    ----------
    spec : StudySpec
        The study.
    k0, k1 : int
        First run and one past the last.

    Returns
    -------
    list of dict
        ``(k1 - k0) * len(spec.strategies)`` rows (:func:`run_point`; values in SI and
        the metrics' units, e.g. [kN]).
    """
    out = []
    for k in range(k0, k1):
        out += run_point(spec, k)
    return out


def engine_metrics(spec_scenario: Scenario, strategies: Iterable[str]) -> tuple:
    """The engine's metric names for a scenario (a nominal run of each strategy; this also
    loads the compiled code into the calling process).

    Parameters
    ----------
    spec_scenario : Scenario
        The scenario.
    strategies : iterable of str
        Strategy names.

    Returns
    -------
    tuple of str
        Metric names in first-seen order (units in the names, e.g. ``_kN``), then
        :data:`EXTRA_METRICS`.
    """
    from ..parameters import TABLE5
    from ..simulation.engine import simulate
    names: list[str] = []
    for s in strategies:
        met = simulate(spec_scenario, _strategy(s), TABLE5, log_every=0).metrics()
        names += [m for m in met if m not in names]
    return tuple(names) + EXTRA_METRICS
