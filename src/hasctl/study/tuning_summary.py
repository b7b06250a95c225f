"""The tuning behind the compared strategies, summarised for the report."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..controllers.tuned import (
    WEIGHTS,
    data_path,
    read_intelligent_tuning,
    read_strategy_tuning,
    read_tuned_gains,
)
from ..tuning.store import convergence

if TYPE_CHECKING:
    from ..parameters import HASParameters

__all__ = ["tuning_summary", "SIDES"]

SIDES = ("pid", "classical", "intelligent")
"""The tuned sides of the comparison, in the protocol's tuning order."""


def _meta(side: str, tag: str):
    p = data_path(side, tag)
    if not p.is_file():
        return p, None
    if side == "pid":
        return p, read_tuned_gains(p)[1]
    if side == "classical":
        return p, read_strategy_tuning(p)[1]
    return p, read_intelligent_tuning(p)[1]


def _file_row(p, meta) -> dict:
    return {"file": f"hasctl/data/{p.name}", "seed": meta["seed"], "cost": meta["cost"],
            "n_evaluations": meta["n_evaluations"], "n_rejected": meta["n_rejected"],
            "n_nonfinite": meta["n_nonfinite"], "n_iter": meta["n_iter"],
            "stop_reason": meta["stop_reason"], "command": meta["command"],
            "n_particles": meta["pso"]["n_particles"], "max_iter": meta["pso"]["max_iter"],
            "scenario": meta.get("scenario"), "cost_definition": meta.get("cost_definition")}


def tuned_variables(strategy) -> dict:
    """The tuned design variables of one compared strategy, for ``results.json``.

    Parameters
    ----------
    strategy : Strategy
        A compared strategy.

    Returns
    -------
    dict
        ``gains`` (kp [A/m] or [V/m], ki, kd per loop), and for the trajectory strategies
        ``omega_tr`` [rad/s] and ``zeta_tr`` [-]; for the scheduled one also ``ranges``,
        ``scaling`` (g_e [1/m], g_de [s/m]) and ``force`` (the force loops' settings).
    """
    out = {"gains": strategy.gains.to_dict()}
    if strategy.trajectory:
        out["omega_tr"] = strategy.trajectory_params.omega
        out["zeta_tr"] = strategy.trajectory_params.zeta
    if strategy.fuzzy:
        out["ranges"] = strategy.ranges.to_dict()
        out["scaling"] = strategy.scaling.to_dict()
    if strategy.force_loop:
        out["force"] = strategy.force.to_dict()
    return out


def tuning_summary(strategies: dict, params: HASParameters, retuned: bool, executor: Any = None,
                   fresh: dict | None = None) -> dict:
    """What the tuning of the compared sides did: files, seeds, evaluations, convergence,
    the protocol cost of each side's start point and optimum recomputed in this run, and
    the tuned variables.

    Parameters
    ----------
    strategies : dict
        ``{"pid", "classical", "intelligent"}`` -> Strategy (the compared sets).
    params : HASParameters
        Plant parameters.
    retuned : bool
        Whether the default weight's sets were retuned in this run.
    executor : object with ``map``, optional
        Where to evaluate the costs (default serial).
    fresh : dict, optional
        side -> PSOResult of a retuning in this run.

    Returns
    -------
    dict
        ``files``, ``retuned``, ``convergence_best_cost`` [mrad s^2 per iteration],
        ``weight_default`` [mrad s/kN], ``scenario`` (the tuning scenarios),
        ``cost_before``, ``cost_after`` (per side: ``cost`` [mrad s^2] and its terms per
        scenario), ``start_points`` and, per side, its tuned variables
        (:func:`tuned_variables`: ``omega_tr`` [rad/s], ``zeta_tr`` for the trajectory
        strategies).
    """
    from ..plant import Plant
    from ..tuning.problems import make_problem
    from ..tuning.run import evaluate_protocol_cost
    from ..tuning.settings import TUNE_SCENARIOS
    files = {}
    for tag in WEIGHTS:
        for side in SIDES:
            p, meta = _meta(side, tag)
            if meta is not None:
                files[f"{side}_{tag}"] = _file_row(p, meta)
    curves = {}
    for side in SIDES:
        _p, meta = _meta(side, "default")
        if meta is not None:
            curves[side] = convergence(meta).tolist()
    for side, res in (fresh or {}).items():
        curves[side] = res.history.best_cost.tolist()
        s = res.settings
        files.setdefault(f"{side}_default", {}).update({
            "file": "(retuned in this run, not stored)", "seed": s["seed"],
            "cost": res.cost_best, "n_evaluations": res.n_evaluations,
            "n_rejected": res.n_rejected, "n_nonfinite": res.n_nonfinite,
            "n_iter": res.n_iter, "stop_reason": res.stop_reason,
            "n_particles": s["n_particles"], "max_iter": s["max_iter"],
            "command": "hasctl report --retune"})
    lin = Plant(params).linear()
    starts = {"pid": make_problem("pid", lin, params).start,
              "classical": make_problem("classical", lin, params).start,
              "intelligent": make_problem("intelligent", lin, params,
                                          pid_gains=strategies["classical"].gains).start}
    costs = evaluate_protocol_cost([starts[k] for k in SIDES] + [strategies[k] for k in SIDES],
                                   WEIGHTS["default"], params=params, executor=executor)
    out = {"files": files, "retuned": retuned, "convergence_best_cost": curves,
           "weight_default": WEIGHTS["default"],
           "scenario": {sc.name: sc.to_dict() for sc in TUNE_SCENARIOS},
           "cost_before": dict(zip(SIDES, costs[:3], strict=True)),
           "cost_after": dict(zip(SIDES, costs[3:], strict=True)),
           "start_points": {"pid": "HAND_TUNED gains",
                            "classical": "HAND_TUNED gains, omega_tr = min(default, bound), "
                                         "default zeta_tr",
                            "intelligent": "ranges 0.5x-1.5x the tuned classical gains, "
                                           "default input gains, force ranges and "
                                           "trajectory"}}
    for side in SIDES:
        out[side] = tuned_variables(strategies[side])
    return out
