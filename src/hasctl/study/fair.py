"""The fair comparison (docs/assumptions.md, "Fair comparison protocol").

``pid``, ``classical`` and ``intelligent``, each tuned by the same PSO on the same
two-scenario cost under one robustness standard, compared on

- the paper's raw metrics and the load-induced ones from paired runs without the load
  (:mod:`hasctl.analysis.load_rejection`), in and out of sample;
- the tuning spread: how much the tuning protocol alone moves a metric (fair against
  step-only tuning of the same strategy), below which a difference between strategies is
  not called meaningful;
- the per-component contributions (trajectory + feed-forward: ``pid`` -> ``classical``;
  fuzzy scheduling + force loops: ``classical`` -> ``intelligent``);
- imperfect models (:mod:`hasctl.analysis.mismatch`) and noisy sensors;
- worst-case margins over every frozen gain set each strategy can reach
  (:mod:`hasctl.analysis.frozen`).

Everything here computes; :mod:`hasctl.report` renders.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..errors import ParameterError
from ..parameters import TABLE5

if TYPE_CHECKING:
    from collections.abc import Iterable

    from ..analysis.requirements import Requirements
    from ..parameters import HASParameters
    from ..simulation.results import SimulationResult

__all__ = ["FAIR", "STEP_ONLY", "CONTRIBUTIONS", "step_only_strategies",
           "paired_results", "paired_table", "pair_spread", "contributions",
           "robustness_table", "scheduler_noise"]

FAIR = ("pid", "classical", "intelligent")
"""The strategies of the headline, in the order of the component chain."""

STEP_ONLY = {k: f"{k}-step-only" for k in FAIR}
"""The previous protocol's stored sets (step-only cost, stability-only constraint): the
sensitivity row that measures the tuning spread."""

CONTRIBUTIONS = (("pid", "classical", "trajectory + feed-forward"),
                 ("classical", "intelligent", "fuzzy scheduling + force loops"))
"""(from, to, what the step adds) of the component chain."""


def step_only_strategies() -> dict:
    """The same three strategies with the previous protocol's stored sets.

    Parameters
    ----------
    (none)

    Returns
    -------
    dict
        ``{"pid", "classical", "intelligent"}`` -> Strategy (``*-step-only``).
    """
    from ..controllers.strategies import get_strategy
    return {k: get_strategy(v).replace(name=k) for k, v in STEP_ONLY.items()}


def paired_results(scenarios: dict, strategies: dict, params: HASParameters = TABLE5,
                   executor: Any = None, workers: int | None = None) -> tuple[dict, dict]:
    """Loaded runs with their full logs and their load-induced metrics.

    Parameters
    ----------
    scenarios : dict
        name -> Scenario (times [s], load [N]).
    strategies : dict
        key -> Strategy.
    params : HASParameters
        The simulated plant (SI).
    executor : object with ``map``, optional
        For :func:`~hasctl.simulation.simulate_many`.
    workers : int, optional
        Worker processes of the default pool.

    Returns
    -------
    runs : dict
        scenario -> key -> SimulationResult of the loaded run (logged at every sample).
    metrics : dict
        scenario -> key -> the run's metrics plus ``load_induced_deviation_mrad`` [mrad] and
        ``load_induced_force_fight_peak_kN`` [kN] against its unloaded twin.
    """
    from ..analysis.load_rejection import induced_metrics, unloaded_scenario
    from ..simulation import simulate_many
    keys = [(s, k) for s in scenarios for k in strategies]
    jobs = [(scenarios[s], strategies[k], params) for s, k in keys]
    twins = [(unloaded_scenario(scenarios[s]), strategies[k], params) for s, k in keys]
    res = simulate_many(jobs + twins, executor=executor, workers=workers, log_every=1)
    runs: dict[str, dict] = {s: {} for s in scenarios}
    mets: dict[str, dict] = {s: {} for s in scenarios}
    for (s, k), loaded, twin in zip(keys, res[:len(keys)], res[len(keys):], strict=True):
        runs[s][k] = loaded
        mets[s][k] = {**loaded.metrics(), **induced_metrics(loaded, twin)}
    return runs, mets


def paired_table(scenarios: dict, strategies: dict, params: HASParameters = TABLE5,
                 executor: Any = None, workers: int | None = None) -> dict:
    """Metrics and load-induced metrics of every scenario x strategy (metrics only).

    Parameters
    ----------
    scenarios, strategies, params, executor, workers
        As for :func:`paired_results` (times [s], load [N], SI plant).

    Returns
    -------
    dict
        scenario -> key -> metrics (units in the names) or, for a run that failed,
        ``{"status": "simulation-error", "error": message}``.
    """
    from ..analysis.load_rejection import paired_metrics
    from ..errors import SimulationError
    from ..simulation import simulate_many
    keys = [(s, k) for s in scenarios for k in strategies]
    out = simulate_many([(scenarios[s], strategies[k], params) for s, k in keys],
                        executor=executor, workers=workers, log_every=1,
                        reduce=paired_metrics, errors="return")
    table: dict[str, dict] = {s: {} for s in scenarios}
    for (s, k), m in zip(keys, out, strict=True):
        table[s][k] = ({"status": "simulation-error", "error": str(m)}
                       if isinstance(m, SimulationError) else m)
    return table


def pair_spread(fair: dict, step_only: dict, a: str, b: str, metrics: Iterable[str]) -> dict:
    """Tuning spread of a pair of strategies: how much the protocol alone moves a metric.

    Parameters
    ----------
    fair, step_only : dict
        scenario -> strategy -> metrics of the fair and the step-only tuning.
    a, b : str
        The two strategies compared.
    metrics : iterable of str
        Metric names (units in the names, e.g. [kN], [mrad]).

    Returns
    -------
    dict
        scenario -> metric -> ``max(|a_fair - a_step|, |b_fair - b_step|)`` [metric unit]
        (NaN when a value is missing or failed: no difference is then called meaningful).
    """
    out: dict[str, dict] = {}
    for sc in fair:
        out[sc] = {}
        for m in metrics:
            widths = []
            for k in (a, b):
                x, y = fair[sc][k].get(m), step_only[sc][k].get(m)
                widths.append(abs(x - y) if x is not None and y is not None
                              else float("nan"))
            out[sc][m] = float("nan") if any(w != w for w in widths) else max(widths)
    return out


def contributions(fair: dict, step_only: dict, metrics: Iterable[str]) -> list[dict]:
    """The component chain: what each step of :data:`CONTRIBUTIONS` changes.

    Parameters
    ----------
    fair, step_only : dict
        scenario -> strategy -> metrics (fair and step-only tuning).
    metrics : iterable of str
        Metric names (units in the names).

    Returns
    -------
    list of dict
        Per step, scenario and metric: ``from, to, adds, scenario, metric, before, after,
        change`` (after - before) [metric unit], ``spread`` [metric unit] and
        ``meaningful`` (``|change| > spread``).
    """
    metrics = tuple(metrics)
    rows = []
    for a, b, adds in CONTRIBUTIONS:
        spread = pair_spread(fair, step_only, a, b, metrics)
        for sc in fair:
            for m in metrics:
                x, y = fair[sc][a][m], fair[sc][b][m]
                w = spread[sc][m]
                rows.append({"from": a, "to": b, "adds": adds, "scenario": sc, "metric": m,
                             "before": x, "after": y, "change": y - x, "spread": w,
                             "meaningful": bool(abs(y - x) > w)})
    return rows


def robustness_table(strategies: dict, params: HASParameters = TABLE5,
                     requirements: Requirements | None = None) -> dict:
    """Worst-case margins of each strategy over the frozen gain sets it can reach.

    Parameters
    ----------
    strategies : dict
        key -> Strategy.
    params : HASParameters
        The design model's parameters (SI) the linear loops are built on.
    requirements : Requirements, optional
        Default gain margin >= 6 [dB], phase margin >= 45 [deg].

    Returns
    -------
    dict
        key -> ``{"sha": {...}, "ema": {...}, "n_gain_sets", "all_stable",
        "meets_requirement"}``;
        each loop with the worst ``gain_margin_db`` [dB], ``phase_margin_deg`` [deg] and
        ``sensitivity_peak`` [-] (None for an infinite margin).
    """
    from ..analysis.frozen import robustness
    if not isinstance(strategies, dict):
        raise ParameterError("robustness_table: strategies must be a dict key -> Strategy")
    out = {}
    for k, st in strategies.items():
        out[k] = robustness(st, params, requirements=requirements).to_dict()
    return out


SCHEDULED_GAINS = ("Kp_sha", "Kp_ema", "Kp_fsha", "Kp_fema")
"""Logged scheduled gains whose jitter under sensor noise :func:`scheduler_noise` reports."""


def scheduler_noise(ideal: SimulationResult, noisy: SimulationResult) -> dict:
    """What sensor noise does to the fuzzy schedulers: the jitter of the scheduled gains
    and how often the inputs reach their universe limits.

    Parameters
    ----------
    ideal, noisy : SimulationResult
        The same run with ideal and with noisy sensors (logged at every sample).

    Returns
    -------
    dict
        Per gain of :data:`SCHEDULED_GAINS`: ``jitter_rms_percent`` (RMS of noisy - ideal
        over the mean |gain| [%]) and ``mean_change_percent`` [%]; ``inputs_limited`` the
        fuzzy-input limit counts (ideal, noisy) [samples]; ``de_noise_rms_predicted`` the
        position scheduler's derivative-input noise predicted from the sensor model
        [universe units]: ``g_de sigma_eff b sqrt(2 / (1 + a))`` with the Tustin
        derivative's ``a = (2 - w h)/(2 + w h)``, ``b = 2 w/(2 + w h)`` and
        ``sigma_eff^2 = sigma^2 + q^2/12`` of the position sensor.
    """
    import math

    import numpy as np
    out: dict[str, Any] = {}
    for g in SCHEDULED_GAINS:
        x, y = ideal.raw(g), noisy.raw(g)
        scale = float(np.mean(np.abs(x)))
        out[g] = {"jitter_rms_percent": 100.0 * float(np.sqrt(np.mean((y - x) ** 2))) / scale
                  if scale else float("nan"),
                  "mean_change_percent": 100.0 * float(np.mean(y) - np.mean(x)) / scale
                  if scale else float("nan")}
    mi, mn = ideal.metrics(), noisy.metrics()
    out["inputs_limited"] = {k: [mi[k], mn[k]] for k in mi
                             if k.startswith("fuzzy_inputs_limited_")}
    sens = noisy.scenario.sensors
    st = noisy.job.strategy
    h = noisy.scenario.dt
    w = st.gains.sha.omega_d
    a, b = (2 - w * h) / (2 + w * h), 2 * w / (2 + w * h)
    sigma = math.sqrt(sens.position_noise_rms ** 2 + sens.position_resolution ** 2 / 12)
    out["de_noise_rms_predicted"] = st.scaling.g_de * sigma * b * math.sqrt(2 / (1 + a))
    out["g_de_s_per_m"] = st.scaling.g_de
    return out
