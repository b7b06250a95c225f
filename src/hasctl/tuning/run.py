"""``hasctl tune``: PSO tuning of the fair comparison's three strategies.

The fair-comparison protocol: ``pid``, ``classical`` (trajectory + feed-forward +
fixed PIDs) and ``intelligent`` are tuned by the same optimiser
(:func:`hasctl.tuning.pso_minimize`, constriction variant) with the same budget
(:data:`DEFAULT_SETTINGS`) on the same cost,
``J = sum_s c_s (ITAE_s + w IAF_s)`` over :data:`TUNE_SCENARIOS` (the 30 mrad step and
the 1 Hz sine, each with its jerk load, cut at 4 s) with ``c_s =``
:data:`SCENARIO_WEIGHTS` (1 and 1) and ``w =`` :data:`DEFAULT_WEIGHT`
(:func:`hasctl.tuning.cost.protocol_cost_definition`), under one robustness
constraint (:mod:`hasctl.tuning.problems`). Every swarm is evaluated with one
:func:`hasctl.simulation.simulate_many` call over all (candidate, scenario) pairs; the
cost is reduced in the worker (``reduce=``), so only three numbers per run travel
back. A run that diverges (SimulationError) costs +inf and is counted
(``n_nonfinite``). The stored files are written by :mod:`hasctl.tuning.store`, with the
optimum's worst-case margins (:func:`hasctl.analysis.frozen.robustness`) and, for the
trajectory strategies, its omega_tr and zeta_tr.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from ..controllers.gains import GainSet
from ..controllers.tuned import DEFAULT_WEIGHT, WEIGHTS, tuned_pid_gains
from ..errors import ParameterError, SimulationError, check_choice
from ..fs import check_file_target
from ..parameters import TABLE5
from ..plant import Plant
from ..provenance import digest, source_digest
from ..simulation.batch import SerialExecutor, simulate_many
from ..simulation.scenarios import Scenario
from ..simulation.workers import local_workers
from .cost import protocol_cost_definition, tracking_cost
from .problems import make_problem
from .pso import pso_minimize
from .settings import (
    DEFAULT_SETTINGS,
    QUICK_SCENARIOS,
    SCENARIO_WEIGHTS,
    STRATEGY_NAMES,
    TUNE_SCENARIO,
    TUNE_SCENARIOS,
    TuneSettings,
    quick_settings,
)
from .store import append_history, write_strategy_tuning, write_tuned_gains

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..simulation.results import SimulationResult
    from .problems import Problem

__all__ = ["TUNE_SCENARIO", "TUNE_SCENARIOS", "SCENARIO_WEIGHTS", "TuneSettings",
           "DEFAULT_SETTINGS", "STRATEGY_NAMES", "tune", "evaluate_cost",
           "evaluate_protocol_cost", "cost_terms", "problem_fingerprint", "command_line",
           "default_centre"]

def default_centre(weight: str, protocol: str = "fair") -> GainSet:
    """Centre of the intelligent ranges when none is given.

    Parameters
    ----------
    weight : str
        Tag of :data:`WEIGHTS`.
    protocol : {"fair", "step-only"}
        The tuning protocol.

    Returns
    -------
    GainSet
        The stored tuned classical gains (fair protocol, tuning order pid -> classical ->
        intelligent), else the stored tuned PID gains (step-only protocol, or before the
        classical file exists) [A/m, V/m, ...].
    """
    from ..controllers.tuned import tuned_classical
    if protocol == "fair":
        classical = tuned_classical(weight)
        if classical is not None:
            return classical.gains
    return tuned_pid_gains(weight)


def cost_terms(result: SimulationResult | SimulationError, weight: float) -> dict:
    """Reduce one run to its tuning-cost terms (in the worker: ``simulate_many(reduce=)``).

    Parameters
    ----------
    result : SimulationResult or SimulationError
        The run, or the error of a run that diverged.
    weight : float
        Force-fight weight [mrad s/kN].

    Returns
    -------
    dict
        ``cost`` [mrad s^2], ``itae_mrad_s2``, ``iaf_kN_s`` and ``failed`` (the error
        message of a diverged run, whose terms are +inf, or None).
    """
    if isinstance(result, SimulationError):
        return {"cost": math.inf, "itae_mrad_s2": math.inf, "iaf_kN_s": math.inf,
                "failed": str(result)}
    rc = result.params.surface.radius
    d = tracking_cost(result.t, result.raw("x_r") / rc, result.raw("x_c") / rc,
                      result.raw("F_s") - result.raw("F_m"), weight, nonfinite="inf",
                      return_terms=True)
    d["failed"] = None
    return d


def evaluate_cost(strategies: Sequence[Strategy], weight: float = DEFAULT_WEIGHT,
                  scenario: Scenario = TUNE_SCENARIO, params: HASParameters = TABLE5,
                  executor: Any = None) -> list[dict]:
    """Cost terms of several strategies on the tuning scenario (one ``simulate_many`` call).

    Parameters
    ----------
    strategies : sequence of Strategy
        Candidates.
    weight : float
        Force-fight weight [mrad s/kN].
    scenario : Scenario
        Tuning scenario (default :data:`TUNE_SCENARIO`).
    params : HASParameters
        Plant parameters.
    executor : object with ``map``, optional
        Where to run (default serial in this process).

    Returns
    -------
    list of dict
        Per strategy :func:`cost_terms` (``cost`` [mrad s^2] ...).
    """
    jobs = [(scenario, s, params) for s in strategies]
    out = simulate_many(jobs, executor=SerialExecutor() if executor is None else executor,
                        reduce=_CostOf(float(weight)), errors="return")
    return [cost_terms(r, weight) if isinstance(r, SimulationError) else r for r in out]


def evaluate_protocol_cost(strategies: Sequence[Strategy], weight: float = DEFAULT_WEIGHT,
                           scenarios: Sequence[Scenario] = TUNE_SCENARIOS,
                           scenario_weights: Sequence[float] = SCENARIO_WEIGHTS,
                           params: HASParameters = TABLE5, executor: Any = None) -> list[dict]:
    """Fair-protocol cost of several strategies: ``sum_s c_s J_s`` (one ``simulate_many`` call).

    Parameters
    ----------
    strategies : sequence of Strategy
        Candidates.
    weight : float
        Force-fight weight ``w`` [mrad s/kN].
    scenarios : sequence of Scenario
        Tuning scenarios (default :data:`TUNE_SCENARIOS`).
    scenario_weights : sequence of float
        ``c_s`` [-], one per scenario (default :data:`SCENARIO_WEIGHTS`).
    params : HASParameters
        Plant parameters.
    executor : object with ``map``, optional
        Where to run (default serial in this process).

    Returns
    -------
    list of dict
        Per strategy ``cost`` [mrad s^2] (the weighted sum; +inf if any run diverged),
        ``scenarios`` (per scenario name its :func:`cost_terms`) and ``failed`` (the
        first error message or None).
    """
    scenarios = tuple(scenarios)
    cw = [float(c) for c in scenario_weights]
    protocol_cost_definition([sc.name for sc in scenarios], cw)  # checks the weights
    strategies = list(strategies)
    jobs = [(sc, s, params) for s in strategies for sc in scenarios]
    out = simulate_many(jobs, executor=SerialExecutor() if executor is None else executor,
                        reduce=_CostOf(float(weight)), errors="return")
    out = [cost_terms(r, weight) if isinstance(r, SimulationError) else r for r in out]
    res = []
    k = len(scenarios)
    for i in range(len(strategies)):
        terms = out[i * k:(i + 1) * k]
        total = math.fsum(c * t["cost"] for c, t in zip(cw, terms, strict=True)) \
            if all(math.isfinite(t["cost"]) for t in terms) else math.inf
        failed = next((t["failed"] for t in terms if t["failed"]), None)
        res.append({"cost": total, "failed": failed,
                    "scenarios": {sc.name: t for sc, t in zip(scenarios, terms, strict=True)}})
    return res


class _CostOf:
    """Picklable ``reduce`` of :func:`evaluate_cost`: :func:`cost_terms` at one weight."""

    def __init__(self, weight):
        self.weight = weight

    def __call__(self, result):
        return cost_terms(result, self.weight)


def tune(strategy: str = "pid", weight: str = "default", settings: TuneSettings = DEFAULT_SETTINGS,
         *, out: str | Path | Literal[False] | None = None, params: HASParameters = TABLE5,
         workers: int | None = None, progress: Callable[..., Any] | None = None,
         checkpoint: str | Path | None = None, resume: bool = False,
         scenario: Scenario | Sequence[Scenario] | None = None,
         scenario_weights: Sequence[float] | None = None, pid_gains: GainSet | None = None,
         command: str | None = None, protocol: str = "fair") -> dict:
    """PSO-tune one strategy of the fair comparison and write its TOML file.

    Parameters
    ----------
    strategy : {"pid", "classical", "intelligent"}
        What to tune (module docstring; search spaces in :mod:`hasctl.tuning.problems`).
    weight : str
        Tag of :data:`WEIGHTS`: the cost's force-fight weight [mrad s/kN].
    settings : TuneSettings
        Swarm size, iterations, seed, early stopping, robustness requirement (GM [dB],
        PM [deg]).
    out : str or pathlib.Path or False
        Output TOML; ``False`` writes nothing (required: the package data is never
        written implicitly).
    params : HASParameters
        Plant parameters (also the design model of the omega_tr bound).
    workers : int, optional
        Worker processes of ``simulate_many`` (1: serial in this process; default the
        CPUs available to this process).
    progress : callable, optional
        ``progress(iteration, max_iter, best_cost)``.
    checkpoint : str or pathlib.Path, optional
        PSO checkpoint file; with ``resume`` the run continues from it.
    resume : bool
        Continue from ``checkpoint``.
    scenario : Scenario or sequence of Scenario, optional
        Tuning scenarios (default :data:`TUNE_SCENARIOS`, or :data:`TUNE_SCENARIO` alone
        for the step-only protocol; tests use shorter ones).
    scenario_weights : sequence of float, optional
        ``c_s`` [-] per scenario (default :data:`SCENARIO_WEIGHTS` for the default
        scenarios, else 1 each).
    pid_gains : GainSet, optional
        Centre gains of the intelligent ranges (default the stored tuned PID gains
        of the same weight).
    command : str, optional
        The command stored in the file as the way to regenerate it.
    protocol : {"fair", "step-only"}
        ``"step-only"``: the protocol of the ``*_step_only.toml`` files
        (:mod:`hasctl.tuning.step_only`: pid or intelligent, stability constraint only, no
        trajectory variables, the step scenario alone).

    Returns
    -------
    dict
        ``result`` (PSOResult), ``strategy`` (the tuned Strategy), ``cost_before`` and
        ``cost_after`` (cost terms of the starting point and of the best point [mrad s^2],
        per scenario under ``scenarios``), ``robustness`` (worst-case margins of the
        optimum, :meth:`hasctl.analysis.frozen.Robustness.to_dict`), ``n_failed``
        (diverged runs in this session), ``path`` (written file or None), ``weight``,
        ``kept_start`` (bool: the starting point is the result, since the swarm found
        nothing better; a result is never worse than a feasible start) and ``note``
        (why, or why a result worse than an infeasible start is returned; None when
        the swarm beat the start; the file's ``notes`` say it too).

    Notes
    -----
    Cost: :func:`hasctl.tuning.cost.protocol_cost_definition`; optimiser: Clerc &
    Kennedy constriction PSO.
    """
    from ..analysis.frozen import robustness
    check_choice("tuning weight tag", weight, WEIGHTS)
    check_choice("tuning strategy", strategy, STRATEGY_NAMES)
    check_choice("tuning protocol", protocol, ("fair", "step-only"))
    if scenario is None:
        scenario = TUNE_SCENARIOS if protocol == "fair" else TUNE_SCENARIO
    if out is None:
        raise ParameterError("tune(out=...) is required: a file to write, or False; the "
                             "package data is never written implicitly (hasctl tune "
                             "--out-dir src/hasctl/data from a source checkout)")
    scenarios: tuple[Scenario, ...] = ((scenario,) if isinstance(scenario, Scenario)
                                       else tuple(scenario))
    if scenario_weights is None:
        scenario_weights = SCENARIO_WEIGHTS if scenarios == TUNE_SCENARIOS else \
            (1.0,) * len(scenarios)
    cw = tuple(float(c) for c in scenario_weights)
    definition0 = protocol_cost_definition([sc.name for sc in scenarios], cw)
    w = WEIGHTS[weight]
    req = settings.requirements
    lin = Plant(params).linear()
    if strategy == "intelligent" and pid_gains is None:
        pid_gains = default_centre(weight, protocol)
    prob = make_problem(strategy, lin, params, req,
                        pid_gains=pid_gains if strategy == "intelligent" else None,
                        protocol=protocol)
    space, build, start = prob.space, prob.build, prob.start
    names = list(space.names)
    failed = []

    def cost_of(strats, ex):
        return evaluate_protocol_cost(strats, w, scenarios, cw, params, ex)

    def run_batch(ex):
        def cost_batch(X):
            res = cost_of([build(x) for x in X], ex)
            failed.extend(r["failed"] for r in res if r["failed"])
            return np.array([r["cost"] for r in res])
        return cost_batch

    def constraint(X):
        return np.array([prob.feasible(x) for x in X], dtype=bool)

    import concurrent.futures
    workers = local_workers(workers)
    if checkpoint is not None:
        check_file_target(checkpoint, "checkpoint")
    if out:
        check_file_target(out, "out")
    problem = problem_fingerprint(strategy, weight, w, params, scenarios, prob, cw)
    pool = (concurrent.futures.ProcessPoolExecutor(max_workers=workers) if workers > 1
            else SerialExecutor())
    try:
        before = cost_of([start], pool)[0]
        res = pso_minimize(run_batch(pool), space.bounds, n_particles=settings.n_particles,
                           max_iter=settings.max_iter, seed=settings.seed, tol=settings.tol,
                           patience=settings.patience, names=names, progress=progress,
                           checkpoint=checkpoint, resume=resume, constraint=constraint,
                           problem=problem)
        keep, note = _against_start(res, before["cost"], prob)
        if keep:
            res = dataclasses.replace(res, x_best=np.array(prob.x_start, dtype=float),
                                      stop_message=f"{res.stop_message}; {note}")
        if not res.feasible and not keep:
            raise SimulationError(
                f"no feasible candidate among {res.n_evaluations + res.n_rejected} "
                f"({res.n_rejected} rejected by the constraint '{prob.constraint}', "
                f"{res.n_nonfinite} non-finite) and the starting point does not meet it "
                "either; allowed: a larger swarm or more iterations")
        best = build(res.x_best)
        after = cost_of([best], pool)[0]
        if keep:
            res = dataclasses.replace(res, cost_best=after["cost"])
    finally:
        if hasattr(pool, "shutdown"):
            pool.shutdown()
    rob = robustness(best, params, requirements=req).to_dict()
    cmd = command or command_line(strategy, weight, settings, protocol,
                                  quick=scenarios == QUICK_SCENARIOS and
                                  settings == quick_settings(settings))
    definition = (f"{definition0}; weight_ff = {w:g} mrad s/kN (tag '{weight}'); "
                  f"scenarios {', '.join(f'{sc.name} ({sc.duration:g} s)' for sc in scenarios)}"
                  f"; constraint {prob.constraint}")
    path = None
    if out is not False:
        path = Path(out)
        meta = {"cost_definition": definition, "command": cmd, "parameter_names": names,
                "scenario": " + ".join(sc.name for sc in scenarios),
                "notes": f"weight_ff = {w!r}; scenario weights = {list(cw)}; cost at the "
                         f"starting point = {before['cost']:.6g}; n_particles = "
                         f"{settings.n_particles}, max_iter = {settings.max_iter}"
                         + ("" if note is None else f"; {note}"),
                "robustness": rob,
                "scenario_costs": {k: v["cost"] for k, v in after["scenarios"].items()}}
        if best.trajectory:
            meta["omega_tr_rad_s"] = best.trajectory_params.omega
            meta["zeta_tr"] = best.trajectory_params.zeta
        if strategy == "pid":
            write_tuned_gains(path, best.gains, res, meta)
        else:
            write_strategy_tuning(path, best, res, meta, space.to_physical(res.x_best),
                                  base="pid+traj+ff" if strategy == "classical"
                                  else "intelligent")
        append_history(path, res)
    return {"result": res, "strategy": best, "cost_before": before, "cost_after": after,
            "robustness": rob, "n_failed": len(failed), "path": path, "weight": w,
            "kept_start": keep, "note": note}


def _against_start(res, start_cost: float, prob: Problem) -> tuple[bool, str | None]:
    """The result against the starting point: ``(keep the start, note)``.

    The start is kept when it is a point of the search space (``prob.x_start``), meets
    the constraint, has a finite cost [mrad s^2] and the swarm found no feasible point
    or none cheaper: a tuning never returns a result worse than a feasible start. A
    result worse than a start that cannot be kept is returned with a note saying so.
    """
    if res.feasible and not res.cost_best > start_cost:
        return False, None
    swarm = (f"the swarm's best cost {res.cost_best:.6g} mrad s^2 is above the starting "
             f"point's {start_cost:.6g}" if res.feasible else
             "the swarm found no feasible point")
    if (prob.x_start is not None and math.isfinite(start_cost)
            and prob.feasible(np.asarray(prob.x_start, dtype=float))):
        return True, f"kept the starting point ({swarm})"
    if not res.feasible:
        return False, None
    why = ("is no point of the search space" if prob.x_start is None else
           "has no finite cost" if not math.isfinite(start_cost) else
           f"does not meet the constraint '{prob.constraint}'")
    return False, (f"worse than the starting point: {swarm}, and the starting point "
                   f"{why} (a larger budget finds better points)")


def problem_fingerprint(strategy: str, weight_tag: str, weight: float, params: HASParameters,
                        scenario: Scenario | Sequence[Scenario], prob: Problem,
                        scenario_weights: Sequence[float] | None = None) -> dict:
    """What a tuning checkpoint belongs to: every setting that changes the problem.

    Parameters
    ----------
    strategy : str
        ``"pid"``, ``"classical"`` or ``"intelligent"``.
    weight_tag : str
        Tag of :data:`WEIGHTS`.
    weight : float
        Force-fight weight of the cost [mrad s/kN].
    params : HASParameters
        Plant parameters (SI); their values enter as a digest.
    scenario : Scenario or sequence of Scenario
        Tuning scenarios; their TOML texts enter as a digest.
    prob : Problem
        The problem: its starting strategy (the base, e.g. the PID gains the
        intelligent ranges are centred on), search space and constraint.
    scenario_weights : sequence of float, optional
        ``c_s`` [-] per scenario (default 1 each); with the scenario names they make
        the cost definition (:func:`hasctl.tuning.cost.protocol_cost_definition`).

    Returns
    -------
    dict
        ``strategy``, ``weight_tag``, ``weight_mrad_s_per_kN``, ``parameters``,
        ``scenario``, ``strategy_base``, ``search_space``, ``constraint``,
        ``cost_definition`` (digests
        of 16 hex characters where the value is large) and ``source_digest`` (SHA-256 of
        the package's sources, :func:`hasctl.provenance.source_digest`).
    """
    sp = prob.space
    scenarios: tuple[Scenario, ...] = ((scenario,) if isinstance(scenario, Scenario)
                                       else tuple(scenario))
    cw = (1.0,) * len(scenarios) if scenario_weights is None else tuple(scenario_weights)
    return {
        "strategy": strategy,
        "weight_tag": weight_tag,
        "weight_mrad_s_per_kN": float(weight),
        "parameters": digest(params.to_dict()),
        "scenario": " + ".join(f"{sc.name} {digest(sc.to_toml())}" for sc in scenarios),
        "strategy_base": f"{prob.start.name} {digest(prob.start.to_toml())}",
        "search_space": digest({"names": list(sp.names), "lower": list(sp.lower),
                                "upper": list(sp.upper), "log": list(sp.log)}),
        "constraint": prob.constraint,
        "cost_definition": digest(protocol_cost_definition([sc.name for sc in scenarios],
                                                           [float(c) for c in cw])),
        "source_digest": source_digest(),
    }


def command_line(strategy: str = "pid", weight: str = "default",
                 settings: TuneSettings = DEFAULT_SETTINGS, protocol: str = "fair", *,
                 quick: bool = False, params_file: str | None = None,
                 all_dir: str | None = None) -> str:
    """The ``hasctl tune`` command that regenerates a tuned file: every setting that
    changes the result (not ``--out``, ``--workers``, ``--checkpoint``).

    Parameters
    ----------
    strategy, weight, protocol : str
        As for :func:`tune`.
    settings : TuneSettings
        Budget, seed, robustness requirement (GM [dB], PM [deg]).
    quick : bool
        The run used ``--quick`` (its budget and 1-s scenarios): recorded as ``--quick``
        (which sets the budget) instead of ``--particles``/``--iterations``.
    params_file : str, optional
        The ``--params`` file of the run.
    all_dir : str, optional
        The run was ``--all --out-dir all_dir`` and this file depends on it (the
        intelligent ranges centred on that run's classical gains).

    Returns
    -------
    str
    """
    import shlex
    parts = ["hasctl tune"]
    if all_dir is not None:
        parts.append("--all")
    elif strategy != "pid":
        parts.append(f"--strategy {strategy}")
    if protocol != "fair":
        parts.append(f"--protocol {protocol}")
    if weight != "default":
        parts.append(f"--weight {weight}")
    d = DEFAULT_SETTINGS
    if quick:
        parts.append("--quick")
        if settings.seed != d.seed:
            parts.append(f"--seed {settings.seed}")
    elif (settings.n_particles, settings.max_iter, settings.seed) != \
            (d.n_particles, d.max_iter, d.seed):
        parts.append(f"--particles {settings.n_particles} --iterations {settings.max_iter} "
                     f"--seed {settings.seed}")
    if (settings.gain_margin_db, settings.phase_margin_deg) != \
            (d.gain_margin_db, d.phase_margin_deg):
        parts.append(f"--gain-margin {_exact(settings.gain_margin_db)} --phase-margin "
                     f"{_exact(settings.phase_margin_deg)}")
    if params_file is not None:
        parts.append(f"--params {shlex.quote(str(params_file))}")
    if all_dir is not None:
        parts.append(f"--out-dir {shlex.quote(str(all_dir))}")
    return " ".join(parts)


def _exact(v: float) -> str:
    """``v`` in the shortest text that reads back to the same float (``6`` for 6.0)."""
    g = f"{v:g}"
    return g if float(g) == v else repr(float(v))
