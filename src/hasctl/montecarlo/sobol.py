"""Global sensitivity: Sobol' first-order and total indices through SALib (``hasctl[sensitivity]``).

The sample is SALib's Saltelli/Sobol' design of the unit cube (``SALib.sample.sobol``,
scrambled, ``calc_second_order=False``): ``N (D + 2)`` points for a base sample ``N`` (a
power of two) and ``D`` drawn parameters. Each point is mapped to parameter values by the
uncertainty's inverse distribution functions (:meth:`Uncertainty.values`, the same
mapping as the Monte Carlo study), evaluated by a model, and the indices with their
bootstrap confidence intervals come from ``SALib.analyze.sobol`` (Jansen's total-index and
Saltelli's 2010 first-order estimators; the intervals are SALib's, 95 %).

The model is :class:`SimulationModel` (one strategy on one scenario, controllers on the
nominal design model, ideal sensors: noise would add variance no parameter explains) or any
picklable callable ``values -> {metric: value}`` (the Ishigami check of the tests runs
through this same path). A point whose evaluation fails is reported, and no index is
computed for that strategy: a sample with holes is not a Saltelli design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, SimulationError, check_int, one_line

if TYPE_CHECKING:
    from collections.abc import Callable
    from concurrent.futures import Executor
    from pathlib import Path

    from ..simulation.scenarios import Scenario
    from .uncertainty import Uncertainty

__all__ = ["sobol_study", "SimulationModel", "saltelli_runs", "SobolResult",
           "write_sobol_outputs", "sensitivity_study"]


def saltelli_runs(n: int, dim: int) -> int:
    """Model evaluations of the design: ``N (D + 2)`` [-].

    Parameters
    ----------
    n : int
        Base sample N.
    dim : int
        Drawn parameters D.

    Returns
    -------
    int
    """
    return n * (dim + 2)


@dataclass(frozen=True)
class SimulationModel:
    """The model of a Sobol' study: one strategy simulated on one scenario.

    Attributes
    ----------
    scenario : Scenario
        The case (times [s], load [N]; its sensors are used as they are).
    strategy : str
        Strategy name (its design model is set to the nominal one).
    uncertainty : Uncertainty
        Maps values to a parameter set (SI units).
    metrics : tuple of str
        Metrics returned (units in their names, e.g. ``_kN``).
    """

    scenario: Scenario
    strategy: str
    uncertainty: Uncertainty
    metrics: tuple

    def __call__(self, values: dict) -> dict:
        """Metrics of the plant ``values`` (``section.field -> value`` [SI]) [metric units]."""
        from ..simulation.engine import simulate
        from .runs import _final_fight, _strategy
        params = self.uncertainty.params(values)
        res = simulate(self.scenario, _strategy(self.strategy), params, log_every=0)
        met = res.metrics()
        met["final_force_fight_kN"] = _final_fight(res, params)
        return {m: met.get(m, math.nan) for m in self.metrics}


def _evaluate_chunk(model, uncertainty, u_rows):
    """Evaluate the model at unit-cube rows; a failure is ``(None, message)``."""
    out = []
    for u in u_rows:
        try:
            out.append((model(uncertainty.values(u)), ""))
        except (SimulationError, ParameterError) as exc:
            out.append((None, one_line(exc)))
        except Exception as exc:  # recorded, never kills the batch
            out.append((None, one_line(f"{type(exc).__name__}: {exc}")))
    return out


@dataclass
class SobolResult:
    """Sobol' indices of one model.

    Attributes
    ----------
    names : list of str
        Parameters (``section.field``).
    n : int
        Base sample N.
    runs : int
        Evaluations ``N (D + 2)``.
    indices : dict
        ``metric -> {"S1", "S1_conf", "ST", "ST_conf": {parameter: value}}`` [-] (None
        for a metric that is not finite at every point).
    failed : list of dict
        ``{"point", "message"}`` of the evaluations that failed (then ``indices`` is
        empty).
    """

    names: list
    n: int
    runs: int
    indices: dict
    failed: list

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {"parameters": self.names, "n": self.n, "runs": self.runs,
                "indices": self.indices, "failed": self.failed}


def sobol_study(model: Callable[..., Any], uncertainty: Uncertainty, n: int, seed: int = 0,
                workers: int = 1, executor: Executor | None = None, num_resamples: int = 200
               ) -> SobolResult:
    """First-order and total Sobol' indices of a model over an uncertainty.

    Parameters
    ----------
    model : callable
        ``values -> {metric: value}`` (picklable for a process pool), e.g.
        :class:`SimulationModel`.
    uncertainty : Uncertainty
        The drawn parameters (dimension D) and their distributions (SI units).
    n : int
        SALib's base sample N, a power of two.
    seed : int
        Seed of the scrambled Sobol' sequence and of SALib's bootstrap.
    workers : int
        Local worker processes (1: in this process).
    executor : concurrent.futures.Executor, optional
        Any executor with ``map`` (overrides ``workers``).
    num_resamples : int
        Bootstrap resamples of SALib's confidence intervals.

    Returns
    -------
    SobolResult
        Indices [-] with 95 % confidence half-widths (``*_conf``).

    Raises
    ------
    ParameterError
        ``n`` is not a power of two, or SALib is not installed.
    """
    try:
        from SALib.analyze import sobol as sobol_analyze
        from SALib.sample import sobol as sobol_sample
    except ImportError:
        raise ParameterError("the Sobol' study needs SALib: pip install "
                             "'hasctl[sensitivity]'") from None
    n = check_int("--n (Sobol' base sample)", n, low=2, high=2**24)
    if n & (n - 1):
        raise ParameterError(f"--n = {n} is not a power of two; allowed 2, 4, ..., "
                             f"{2 ** max(1, round(math.log2(n)))} ... (SALib's Sobol' "
                             "sequence is balanced only then)")
    names = uncertainty.names
    problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    u = sobol_sample.sample(problem, n, calc_second_order=False, scramble=True, seed=seed)
    chunks = [u[i:i + 64] for i in range(0, len(u), 64)]
    if executor is not None:
        parts = list(executor.map(_evaluate_chunk, [model] * len(chunks),
                                  [uncertainty] * len(chunks), chunks))
    elif workers > 1:
        import concurrent.futures
        with concurrent.futures.ProcessPoolExecutor(workers) as ex:
            parts = list(ex.map(_evaluate_chunk, [model] * len(chunks),
                                [uncertainty] * len(chunks), chunks))
    else:
        parts = [_evaluate_chunk(model, uncertainty, c) for c in chunks]
    results = [r for p in parts for r in p]
    failed = [{"point": i, "message": m} for i, (r, m) in enumerate(results) if r is None]
    indices: dict = {}
    if not failed:
        metrics = list(results[0][0])
        for m in metrics:
            y = np.array([r[m] for r, _m in results], dtype=float)
            if not np.all(np.isfinite(y)) or np.ptp(y) == 0.0:
                indices[m] = None       # not finite everywhere, or no variance to split
                continue
            # SALib seeds its bootstrap only for a truthy seed (``if seed:``): seed 0
            # would leave the intervals to the global random state, so pass seed + 1
            si = sobol_analyze.analyze(problem, y, calc_second_order=False,
                                       num_resamples=num_resamples, conf_level=0.95,
                                       seed=seed + 1)
            indices[m] = {k: {p: float(v) for p, v in zip(names, si[k], strict=True)}
                          for k in ("S1", "S1_conf", "ST", "ST_conf")}
    return SobolResult(names, n, len(u), indices, failed)


def write_sobol_outputs(folder: Path, doc: dict) -> None:
    """Write ``README.md`` (tables) and ``fig_sobol.png`` (indices per headline metric).

    Parameters
    ----------
    folder : pathlib.Path
        The (staging) output folder.
    doc : dict
        The content of ``sobol.json`` (indices [-] per strategy and metric).
    """
    from .._plotting import figure_grid
    from ..output import save_figure
    from .stats import HEADLINE
    strategies = list(doc["strategies"])
    ms = [m for m in HEADLINE if any((doc["strategies"][s]["indices"] or {}).get(m)
                                     for s in strategies)]
    L = [f"# Sobol' indices: N = {doc['n']}, {doc['runs_per_strategy']} runs per strategy",
         "", f"Scenario `{doc['scenario']}`, uncertainty `{doc['uncertainty']}`, seed "
         f"{doc['seed']}; first-order S1 and total ST with SALib's 95 % intervals "
         "(docs/montecarlo.md). Sensor noise off; controllers on the nominal design model.",
         ""]
    for s in strategies:
        r = doc["strategies"][s]
        L += [f"## {s}", ""]
        if r["failed"]:
            L += [f"{len(r['failed'])} of {r['runs']} runs failed; no index is computed over "
                  "a sample with holes. First: " + r["failed"][0]["message"], ""]
            continue
        for m in ms:
            ix = r["indices"].get(m)
            if ix is None:
                continue
            L += [f"### {m}", "", "| parameter | S1 | ST |", "|---|---|---|"]
            for p in r["parameters"]:
                L.append(f"| {p} | {ix['S1'][p]:.3f} +- {ix['S1_conf'][p]:.3f} | "
                         f"{ix['ST'][p]:.3f} +- {ix['ST_conf'][p]:.3f} |")
            L.append("")
    L += ["![Sobol' indices](fig_sobol.png)", ""]
    (folder / "README.md").write_text("\n".join(L), encoding="utf-8")
    rows = max(1, len(ms))
    fig, axes = figure_grid(rows, len(strategies), (4.5 * len(strategies), 2.8 * rows), False)
    for j, s in enumerate(strategies):
        r = doc["strategies"][s]
        for i in range(rows):
            ax = axes[i, j]
            ix = (r["indices"] or {}).get(ms[i]) if ms else None
            if ix is None:
                ax.text(0.5, 0.5, "not computed", transform=ax.transAxes, ha="center")
                continue
            names = r["parameters"]
            x = np.arange(len(names))
            ax.bar(x - 0.2, [ix["S1"][p] for p in names], 0.4,
                   yerr=[ix["S1_conf"][p] for p in names], label="S1")
            ax.bar(x + 0.2, [ix["ST"][p] for p in names], 0.4,
                   yerr=[ix["ST_conf"][p] for p in names], label="ST")
            ax.set_xticks(x, [p.replace(".", "\n", 1) for p in names], fontsize=6,
                          rotation=90)
            ax.set_title(f"{s}: {ms[i]}", fontsize=8)
            ax.legend(fontsize=6)
    fig.tight_layout()
    save_figure(fig, folder / "fig_sobol.png")


def sensitivity_study(out: str | Path, scenario: Scenario, strategies: list | tuple,
                      uncertainty: Uncertainty, n: int, seed: int = 0, workers: int = 1,
                      progress: Callable[[str], Any] | None = None) -> dict:
    """The Sobol' indices of every strategy, published into ``out`` (``hasctl sensitivity``).

    Parameters
    ----------
    out : str or pathlib.Path
        Output folder: ``sobol.json`` (this function's result), ``README.md`` and
        ``fig_sobol.png``, published all or nothing (:func:`hasctl.output.publish`).
    scenario : Scenario
        The case (times [s]; ideal sensors).
    strategies : list of str
        Strategy names, each one :class:`SimulationModel`.
    uncertainty : Uncertainty
        The drawn parameters (D of them) and their distributions (SI units).
    n : int
        SALib's base sample N, a power of two (``N (D + 2)`` runs per strategy).
    seed : int
        Seed of the Sobol' sequence.
    workers : int
        Local worker processes.
    progress : callable, optional
        ``progress(message)`` after each strategy (default: silent).

    Returns
    -------
    dict
        The content of ``sobol.json``: ``method``, ``n``, ``seed``, ``runs_per_strategy``,
        ``scenario``, ``uncertainty`` and ``strategies`` (name -> :meth:`SobolResult.to_dict`,
        indices [-]).
    """
    from ..output import publish, write_json
    from .runs import engine_metrics
    say = progress or (lambda _message: None)
    metrics = engine_metrics(scenario, strategies)
    doc: dict = {"method": "sobol", "n": n, "seed": seed,
                 "runs_per_strategy": saltelli_runs(n, len(uncertainty.random)),
                 "scenario": scenario.name, "uncertainty": uncertainty.source,
                 "strategies": {}}
    with publish(out, "sensitivity", last=("sobol.json",)) as stage:
        for s in strategies:
            model = SimulationModel(scenario, s, uncertainty, metrics)
            r = sobol_study(model, uncertainty, n, seed=seed, workers=workers)
            doc["strategies"][s] = r.to_dict()
            state = (f"{len(r.failed)} failed runs: indices not computed" if r.failed
                     else "indices computed")
            say(f"  {s}: {r.runs} runs, {state}")
        write_sobol_outputs(stage, doc)
        write_json(stage / "sobol.json", doc)
    return doc
