"""The paper's Section 5 comparison, made fair: ``pid``, ``classical`` and ``intelligent``
(each tuned under docs/assumptions.md's protocol), with paired runs for the load-induced
metrics, the out-of-sample command, the step-only tuning row, the component chain,
imperfect models, noisy sensors, worst-case margins, ablation and sensitivity - all
through :func:`hasctl.simulation.simulate_many` (:mod:`hasctl.study.fair`).

:func:`run_comparison` returns a :class:`ComparisonResult`; rendering it is the
business of :mod:`hasctl.report`.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

from ..controllers.strategies import Strategy
from ..controllers.tuned import WEIGHTS, tuned_classical, tuned_intelligent, tuned_pid_gains
from ..errors import ParameterError
from ..parameters import TABLE5
from ..simulation import SerialExecutor, get_scenario, simulate_many
from ..tuning.problems import pid_strategy
from .paper import CLAIMS, evaluate_claims

if TYPE_CHECKING:
    from collections.abc import Callable

    from ..parameters import HASParameters

__all__ = ["LOAD_FACTORS", "ABLATION", "NOISE_SEED", "OUT_OF_SAMPLE", "ComparisonResult",
           "comparison_scenarios", "comparison_strategies", "ablation_strategies",
           "run_comparison"]

LOAD_FACTORS = (0.5, 1.0, 2.0)
"""Jerk-load size factors of the sensitivity study [-] (x the default 3.5 kN)."""

NOISE_SEED = 1576
"""Seed of the noise study's sensor model (docs/assumptions.md, protocol)."""

OUT_OF_SAMPLE = "multisine"
"""The command never in a tuning cost (0.5, 1, 2 Hz, 30 mrad, the jerk load)."""

ABLATION = (("pid", "PID"), ("pid+traj", "+ trajectory"), ("pid+traj+ff", "+ feed-forward"),
            ("pid+traj+ff+fuzzy", "+ fuzzy scheduling"), ("intelligent", "+ force loop"))
"""(key, label) of the ablation chain; each adds one component to the previous row."""


@dataclasses.dataclass(frozen=True, eq=False)
class ComparisonResult:
    """Every simulation of the paper's comparison and what it shows (:func:`run_comparison`).

    Attributes
    ----------
    runs : dict
        scenario -> strategy (``"pid"``, ``"intelligent"``) -> SimulationResult.
    time_domain : dict
        scenario -> strategy -> metrics (units in the key names, e.g. [kN], [mrad]).
    ablation : dict
        scenario -> ablation key (:data:`ABLATION`) -> metrics.
    weights : dict
        weight tag -> scenario -> strategy -> metrics (PSO-weight sensitivity).
    loads : dict
        load factor [-] -> scenario -> strategy -> metrics (jerk-load size sensitivity).
    scenarios, strategies, ablation_strategies, weight_strategies : dict
        What was run.
    claims : list of dict
        The paper's claims, intelligent against pid, judged on ``time_domain``
        (:func:`~.paper.evaluate_claims`).
    verdicts : dict
        ``"classical"``, ``"intelligent"`` (against pid) and ``"intelligent_vs_classical"``
        -> :func:`~.paper.judge_claims` (raw and induced claims, tuning spread).
    out_of_sample : dict
        strategy -> metrics on :data:`OUT_OF_SAMPLE` (paired, induced metrics included).
    step_only : dict
        scenario -> strategy -> metrics of the step-only-protocol sets (paired).
    contributions : list of dict
        The component chain (:func:`~.fair.contributions`).
    mismatch : dict
        case -> strategy -> scenario -> row (:func:`hasctl.analysis.mismatch.evaluate_mismatch`).
    noise : dict
        strategy -> scenario -> metrics with the typical sensors (paired).
    robustness, robustness_step_only : dict
        strategy -> worst-case margins over its reachable frozen gain sets
        (:func:`~.fair.robustness_table`: GM [dB], PM [deg], Ms [-]).
    mismatch_verdicts : dict
        case -> ``{"classical", "intelligent"}`` -> the claims judged against pid on that
        case (with the nominal tuning spread), or None when a run of the case failed.
    scheduler_noise : dict
        scenario -> :func:`~.fair.scheduler_noise` of the intelligent strategy (gain
        jitter [%], input-limit counts, predicted derivative-input noise).
    """

    runs: dict
    time_domain: dict
    ablation: dict
    weights: dict
    loads: dict
    scenarios: dict
    strategies: dict
    ablation_strategies: dict
    weight_strategies: dict
    claims: list
    verdicts: dict = dataclasses.field(default_factory=dict)
    out_of_sample: dict = dataclasses.field(default_factory=dict)
    step_only: dict = dataclasses.field(default_factory=dict)
    contributions: list = dataclasses.field(default_factory=list)
    mismatch: dict = dataclasses.field(default_factory=dict)
    noise: dict = dataclasses.field(default_factory=dict)
    robustness: dict = dataclasses.field(default_factory=dict)
    robustness_step_only: dict = dataclasses.field(default_factory=dict)
    mismatch_verdicts: dict = dataclasses.field(default_factory=dict)
    scheduler_noise: dict = dataclasses.field(default_factory=dict)

    def _repr_html_(self) -> str:
        """Notebook display: the headline metrics and the paper's claims."""
        from ..display import comparison_html
        return comparison_html(self)


def comparison_scenarios(quick: bool = False) -> dict:
    """The step and dynamic scenarios of the comparison (paper Section 5).

    Parameters
    ----------
    quick : bool
        Short horizons for tests: 3 s runs with a 0.3 s load hold (load still at 2.5 s).

    Returns
    -------
    dict
        ``{"step": Scenario, "dynamic": Scenario}``.
    """
    return {name: _shortened(get_scenario(name), quick) for name in ("step", "dynamic")}


def _shortened(sc, quick: bool):
    """``sc``, or in quick mode its 3-s version with a 0.3-s load hold."""
    if not quick:
        return sc
    return sc.replace(duration=3.0, load=dataclasses.replace(sc.load, hold_time=0.3))


def comparison_strategies(weight: str = "default") -> dict:
    """The three compared strategies with the stored PSO-tuned sets of one weight.

    Parameters
    ----------
    weight : str
        Tag of :data:`hasctl.controllers.tuned.WEIGHTS` whose stored tuning to use.

    Returns
    -------
    dict
        ``{"pid", "classical", "intelligent"}`` -> Strategy. Without a stored classical
        set for the weight (the sensitivity weights keep their step-only files),
        classical is the intelligent file's trajectory + feed-forward with its PID gains.
    """
    intel = tuned_intelligent(weight)
    classical = tuned_classical(weight)
    if classical is None:
        classical = intel.replace(name="classical", fuzzy=False, force_loop=False)
    return {"pid": pid_strategy(tuned_pid_gains(weight)), "classical": classical,
            "intelligent": intel}


def ablation_strategies(intelligent: Strategy) -> dict:
    """The ablation chain of :data:`ABLATION` built from the tuned intelligent strategy.

    Parameters
    ----------
    intelligent : Strategy
        Full strategy (its ``gains`` are the tuned PID gains, used while fuzzy is off).

    Returns
    -------
    dict
        key -> Strategy; every row has the same gains, ranges and scalings.
    """
    flags = {"pid": (False, False, False, False), "pid+traj": (True, False, False, False),
             "pid+traj+ff": (True, True, False, False),
             "pid+traj+ff+fuzzy": (True, True, True, False),
             "intelligent": (True, True, True, True)}
    return {k: intelligent.replace(name=k, trajectory=f[0], feedforward=f[1], fuzzy=f[2],
                                   force_loop=f[3]) for k, f in flags.items()}


def _scaled_load(sc, factor):
    return sc.replace(name=f"{sc.name}-load-x{factor:g}",
                      load=dataclasses.replace(sc.load, amplitude=sc.load.amplitude * factor))




def _noisy(scen: dict) -> dict:
    from ..plant.sensor_model import SensorModel
    return {k: sc.replace(name=f"{sc.name}-noisy", sensors=SensorModel.typical(NOISE_SEED))
            for k, sc in scen.items()}


def _by_strategy(table: dict) -> dict:
    """scenario -> strategy -> x  as  strategy -> scenario -> x."""
    out: dict = {}
    for sc, row in table.items():
        for k, v in row.items():
            out.setdefault(k, {})[sc] = v
    return out


def _mismatch_verdicts(mismatch: dict, scen: dict, spread: dict) -> dict:
    """The claims re-judged on each mismatch case (nominal tuning spread)."""
    from .paper import judge_claims
    out: dict[str, Any] = {}
    for case, by_strategy in mismatch.items():
        rows = [by_strategy[k][sc] for k in by_strategy for sc in scen]
        if any(r.get("status", "ok") != "ok" for r in rows):
            out[case] = None
            continue
        td = {sc: {k: by_strategy[k][sc] for k in by_strategy} for sc in scen}
        out[case] = {k: judge_claims(td, k, "pid", spread[("pid", k)])
                     for k in ("classical", "intelligent")}
    return out


def run_comparison(params: HASParameters = TABLE5, quick: bool = False,
                   strategies: dict | None = None, weight_strategies: dict | None = None,
                   executor: Any = None, workers: int = 2,
                   progress: Callable[..., Any] | None = None, extended: bool = True
                  ) -> ComparisonResult:
    """Run every simulation of the comparison, its fair-protocol studies, ablation and
    sensitivity.

    Parameters
    ----------
    params : HASParameters
        Plant parameters.
    quick : bool
        Short horizons (:func:`comparison_scenarios`).
    strategies : dict, optional
        ``{"pid", "classical", "intelligent"}`` (default :func:`comparison_strategies`).
    weight_strategies : dict, optional
        weight tag -> the same three keys, for the weight sensitivity (default the stored
        tuned sets of every tag of ``WEIGHTS``).
    executor : object with ``map``, optional
        Executor for ``simulate_many``; default a process pool of ``workers``
        (``workers = 1``: serial).
    workers : int
        Worker processes of the default pool.
    progress : callable, optional
        ``progress(message)`` for stage messages.
    extended : bool
        Also run the out-of-sample command, the step-only row, the mismatch and noise
        studies and the worst-case margins (the report does; False for the core only).

    Returns
    -------
    ComparisonResult

    Notes
    -----
    Paper Section 5 (Figures 6-11); everything else is ours (docs/assumptions.md,
    "Fair comparison protocol").
    """
    from ..analysis.load_rejection import INDUCED_METRICS
    from ..analysis.mismatch import evaluate_mismatch
    from . import fair
    from .paper import judge_claims
    say = progress or (lambda _m: None)
    scen = comparison_scenarios(quick)
    strat = comparison_strategies() if strategies is None else strategies
    if set(strat) != set(fair.FAIR):
        raise ParameterError(f"run_comparison: strategies keys {sorted(strat)}; allowed "
                             "exactly 'pid', 'classical' and 'intelligent'")
    if weight_strategies is None:
        weight_strategies = {tag: (strat if tag == "default" else comparison_strategies(tag))
                             for tag in WEIGHTS}
    abl = ablation_strategies(strat["intelligent"])
    abl["pid"] = strat["pid"].replace(name="pid")
    if workers == 1 and executor is None:
        executor = SerialExecutor()
    say(f"time domain: {len(scen) * len(strat)} runs and their unloaded twins")
    runs, td = fair.paired_results(scen, strat, params, executor, workers)
    metric_jobs: list = []
    tags: list[tuple] = []
    for s in scen:
        for k in ("pid+traj", "pid+traj+ff", "pid+traj+ff+fuzzy"):
            metric_jobs.append((scen[s], abl[k], params))
            tags.append(("ablation", s, k))
        for tag, group in weight_strategies.items():
            if tag == "default":
                continue
            for k in fair.FAIR:
                metric_jobs.append((scen[s], group[k], params))
                tags.append(("weights", tag, s, k))
        for f in LOAD_FACTORS:
            if f == 1.0:
                continue
            for k in fair.FAIR:
                metric_jobs.append((_scaled_load(scen[s], f), strat[k], params))
                tags.append(("loads", f, s, k))
    say(f"ablation and sensitivity: {len(metric_jobs)} runs (metrics only)")
    mets = simulate_many(metric_jobs, executor=executor, workers=workers, returns="metrics")
    ablation = {s: {"pid": td[s]["pid"], "intelligent": td[s]["intelligent"]} for s in scen}
    sens: dict[str, dict] = {"weights": {tag: {s: {} for s in scen} for tag in weight_strategies},
            "loads": {f: {s: {} for s in scen} for f in LOAD_FACTORS}}
    sens["weights"]["default"] = td
    sens["loads"][1.0] = td
    for tag, m in zip(tags, mets, strict=True):
        if tag[0] == "ablation":
            ablation[tag[1]][tag[2]] = m
        else:
            sens[tag[0]][tag[1]][tag[2]][tag[3]] = m
    extra: dict[str, Any] = {}
    if extended:
        say("out of sample, step-only row, noise: paired runs (metrics only)")
        extra["out_of_sample"] = _by_strategy(fair.paired_table(
            {OUT_OF_SAMPLE: _shortened(get_scenario(OUT_OF_SAMPLE), quick)}, strat, params,
            executor, workers))
        step_only = fair.paired_table(scen, fair.step_only_strategies(), params, executor,
                                      workers)
        extra["step_only"] = step_only
        noisy = _noisy(scen)
        extra["noise"] = _by_strategy(fair.paired_table(noisy, strat, params,
                                                        executor, workers))
        nr = simulate_many([(noisy[s], strat["intelligent"], params) for s in scen],
                           executor=executor, workers=workers, log_every=1)
        extra["scheduler_noise"] = {s: fair.scheduler_noise(runs[s]["intelligent"], r)
                                    for s, r in zip(scen, nr, strict=True)}
        say("model mismatch: 7 cases (paired runs)")
        extra["mismatch"] = evaluate_mismatch(strat, scen, executor=executor, workers=workers)
        say("worst-case margins over the reachable frozen gain sets")
        extra["robustness"] = fair.robustness_table(strat, params)
        extra["robustness_step_only"] = fair.robustness_table(fair.step_only_strategies(),
                                                              params)
        keys = tuple(dict.fromkeys(m for _i, _s, m, *_r in CLAIMS)) + INDUCED_METRICS
        spread = {(a, b): fair.pair_spread(td, step_only, a, b, keys)
                  for a, b in (("pid", "classical"), ("pid", "intelligent"),
                               ("classical", "intelligent"))}
        extra["verdicts"] = {
            "classical": judge_claims(td, "classical", "pid", spread[("pid", "classical")]),
            "intelligent": judge_claims(td, "intelligent", "pid",
                                        spread[("pid", "intelligent")]),
            "intelligent_vs_classical": judge_claims(
                td, "intelligent", "classical", spread[("classical", "intelligent")])}
        extra["contributions"] = fair.contributions(td, step_only, keys)
        extra["mismatch_verdicts"] = _mismatch_verdicts(extra["mismatch"], scen, spread)
    return ComparisonResult(runs=runs, time_domain=td, ablation=ablation,
                            weights=sens["weights"], loads=sens["loads"], scenarios=scen,
                            strategies=strat, ablation_strategies=abl,
                            weight_strategies=weight_strategies,
                            claims=evaluate_claims(td), **extra)
