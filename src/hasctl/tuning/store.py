"""Writing tuned controller sets as TOML files with the metadata that regenerates them.

A tuned PID file is a normal gain file (sections ``[sha]`` and ``[ema]`` with
``kp, ki, kd, omega_d``, readable by :func:`hasctl.controllers.gains.load_gains`)
plus a ``[tuning]`` table (seed, cost, cost definition, the command that
regenerates it, date, bounds, best position, counts, stop reason, the PSO
settings in ``[tuning.pso]``, the convergence in ``[tuning.history]`` and the
numerical environment that wrote it in ``[tuning.environment]``
(:func:`hasctl.provenance.environment`: where it is equal, the same code regenerates
the file bit for bit). A
tuned intelligent file is a strategy file (:mod:`hasctl.controllers.strategies`)
plus the same ``[tuning]`` table. Every file is written by the package's one
TOML writer (:func:`hasctl._toml.dumps`) and replaced atomically; the readers
are in :mod:`hasctl.controllers.tuned`.
"""

from __future__ import annotations

import datetime as _dt
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._toml import dumps, read_toml
from ..controllers.gains import GainSet
from ..controllers.tuned import read_intelligent_tuning, read_strategy_tuning, read_tuned_gains
from ..errors import ParameterError, check_table, shorten
from ..fs import atomic_write_text
from ..provenance import environment

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..controllers.strategies import Strategy
    from .pso_result import PSOResult

__all__ = ["write_tuned_gains", "write_intelligent_tuning", "write_strategy_tuning",
           "append_history", "convergence", "read_tuned_gains", "read_intelligent_tuning",
           "read_strategy_tuning", "META_KEYS"]

META_KEYS = ("cost_definition", "command", "parameter_names", "scenario", "notes", "date",
             "robustness", "scenario_costs", "omega_tr_rad_s", "zeta_tr")
_RESULT_META = ("robustness", "scenario_costs", "omega_tr_rad_s", "zeta_tr")
"""Optional result entries copied into ``[tuning]``: the optimum's worst-case margins
(``robustness``; non-finite margins as ``"inf"``), its cost per scenario [mrad s^2] and,
for the trajectory strategies, omega_tr [rad/s] and zeta_tr [-]."""
_REQUIRED_META = ("cost_definition", "command")
_PSO_KEYS = ("variant", "citation", "n_particles", "max_iter", "w_start", "w_end", "c1", "c2",
             "vmax_fraction", "boundary", "tol", "patience")


def _plain(v):
    """Python scalars and lists only (numpy scalars and tuples are not TOML types)."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_plain(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if not math.isfinite(f):
            raise ParameterError(f"tuned file: value {f} is not finite")
        return f
    return v


def _result_meta(meta: dict) -> dict:
    """The optional result entries of ``meta``, TOML-ready (None -> ``"inf"``)."""
    def clean(v):
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        return "inf" if v is None else v
    return {k: clean(meta[k]) for k in _RESULT_META if k in meta}


def write_tuned_gains(path: str | Path, gain_set: GainSet, result: PSOResult, meta: dict) -> Path:
    """Write a tuned gain set and its PSO metadata to TOML, atomically.

    Parameters
    ----------
    path : str or pathlib.Path
        Destination ``.toml`` file (replaced atomically; parent folders created).
    gain_set : GainSet
        The gains to store (SHA [A/m, A/(m s), A s/m, rad/s], EMA [V/m, ...]).
    result : PSOResult
        The optimisation that produced them; must be feasible (finite cost).
    meta : dict
        ``cost_definition`` (str, required) and ``command`` (str, required: the
        command that regenerates the file); optional ``parameter_names`` (list of
        str, one per bound), ``scenario``, ``notes``, ``date`` (ISO 8601 string;
        default: now, UTC), ``robustness`` (worst-case margins, dict; None values are
        stored as ``"inf"``), ``scenario_costs`` [mrad s^2 per scenario name],
        ``omega_tr_rad_s`` [rad/s], ``zeta_tr`` [-].

    Returns
    -------
    pathlib.Path
        The written file.
    """
    if not isinstance(gain_set, GainSet):
        raise ParameterError(f"write_tuned_gains: gain_set must be a GainSet, "
                             f"got {type(gain_set).__name__}")
    if not getattr(result, "feasible", False):
        raise ParameterError("write_tuned_gains: result has no feasible candidate "
                             "(cost_best = inf); refusing to store gains that were never "
                             "successfully evaluated")
    check_table(meta, "write_tuned_gains", "meta", META_KEYS, key_format="meta.{}")
    for k in _REQUIRED_META:
        if not isinstance(meta.get(k), str) or not meta[k].strip():
            raise ParameterError(f"write_tuned_gains: meta['{k}'] must be a non-empty string")
    s = result.settings
    names = meta.get("parameter_names", s.get("names"))
    if names is not None and (not isinstance(names, (list, tuple)) or len(names) != s["dim"]
                              or not all(isinstance(n, str) for n in names)):
        raise ParameterError(f"write_tuned_gains: parameter_names = {shorten(names)}; allowed a "
                             "list "
                             f"of {s['dim']} strings (one per bound)")
    from .._version import __version__

    tuning = {
        "seed": s["seed"],
        "cost": float(result.cost_best),
        "cost_definition": meta["cost_definition"],
        "command": meta["command"],
        "date": meta.get("date") or _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "hasctl_version": __version__,
        # where the same code regenerates this file bit for bit (docs/reliability.md)
        "environment": environment(),
    }
    for k in ("scenario", "notes"):
        if k in meta:
            if not isinstance(meta[k], str):
                raise ParameterError(f"write_tuned_gains: meta['{k}'] must be a string")
            tuning[k] = meta[k]
    if names is not None:
        tuning["parameter_names"] = list(names)
    tuning.update(_result_meta(meta))
    tuning.update({
        "bounds": s["bounds"], "x_best": result.x_best.tolist(), "n_iter": result.n_iter,
        "n_evaluations": result.n_evaluations, "n_rejected": result.n_rejected,
        "n_nonfinite": result.n_nonfinite, "stop_reason": result.stop_reason,
    })
    pso = {k: s[k] for k in _PSO_KEYS if k in s and s[k] is not None}

    doc = {"name": gain_set.name, "source": "hasctl tune",
           "sha": gain_set.sha.to_dict(), "ema": gain_set.ema.to_dict(),
           "tuning": {**tuning, "pso": pso}}
    header = ("PSO-tuned PID gains for hasctl (units: docs of hasctl.controllers.gains).\n"
              "Regenerate with:\n  " + " ".join(meta["command"].split()) + "\n"
              "tuning.pso: patience absent = no early stopping")
    p = Path(path)
    atomic_write_text(p, dumps(_plain(doc), header=header))
    return p


def write_intelligent_tuning(path: str | Path, strategy: Strategy, result: PSOResult, meta: dict,
                             x_phys: ArrayLike) -> Path:
    """Write a tuned intelligent strategy and its PSO metadata to TOML, atomically.

    Parameters
    ----------
    path : str or pathlib.Path
        Destination file.
    strategy : Strategy
        The tuned strategy (gains [A/m, V/m, ...], ranges, scaling, force loops).
    result : PSOResult
        The optimisation that produced it.
    meta : dict
        As for :func:`write_tuned_gains`.
    x_phys : array_like
        The best point in physical units (its search space's units).

    Returns
    -------
    pathlib.Path
    """
    return write_strategy_tuning(path, strategy, result, meta, x_phys, base="intelligent")


def write_strategy_tuning(path: str | Path, strategy: Strategy, result: PSOResult, meta: dict,
                          x_phys: ArrayLike, base: str = "intelligent") -> Path:
    """Write a tuned strategy (intelligent or classical) and its PSO metadata to TOML.

    Parameters
    ----------
    path : str or pathlib.Path
        Destination file (replaced atomically).
    strategy : Strategy
        The tuned strategy (gains [A/m, V/m, ...], ranges, scaling, force loops and,
        if it uses the trajectory generator, ``trajectory_params`` [rad/s, -, m/s,
        m/s^2], written so that they round-trip exactly).
    result : PSOResult
        The optimisation that produced it.
    meta : dict
        As for :func:`write_tuned_gains` (``scenario``, ``notes`` and
        ``parameter_names`` required here).
    x_phys : array_like
        The best point in physical units (its search space's units).
    base : {"intelligent", "pid+traj+ff"}
        The structure the file is read onto (:func:`read_strategy_tuning`).

    Returns
    -------
    pathlib.Path
    """
    allowed = ("intelligent", "pid+traj+ff")
    if base not in allowed:
        raise ParameterError(f"write_strategy_tuning: base = {shorten(base)}; allowed: "
                             f"{', '.join(allowed)}")
    s = result.settings
    tuning = {"seed": s["seed"], "cost": float(result.cost_best),
              "cost_definition": meta["cost_definition"], "command": meta["command"],
              "scenario": meta["scenario"], "notes": meta["notes"],
              "parameter_names": meta["parameter_names"],
              "x_physical": [float(v) for v in np.asarray(x_phys, dtype=float)],
              "bounds": s["bounds"],
              "x_best": result.x_best.tolist(), "n_iter": result.n_iter,
              "n_evaluations": result.n_evaluations, "n_rejected": result.n_rejected,
              "n_nonfinite": result.n_nonfinite, "stop_reason": result.stop_reason,
              # where the same code regenerates this file bit for bit (docs/reliability.md)
              "environment": environment()}
    tuning.update(_result_meta(meta))
    tuning["pso"] = {k: s[k] for k in ("variant", "n_particles", "max_iter", "c1", "c2",
                                       "vmax_fraction", "boundary", "tol", "patience")
                     if s.get(k) is not None}
    name = "intelligent" if base == "intelligent" else "classical"
    doc = {"base": base, "name": name,
           "gains": {"name": "pso-tuned", "source": "hasctl tune",
                     "sha": strategy.gains.sha.to_dict(), "ema": strategy.gains.ema.to_dict()}}
    if strategy.trajectory:
        doc["trajectory_params"] = strategy.trajectory_params.to_dict()
    if base == "intelligent":
        doc.update({"ranges": strategy.ranges.to_dict(), "scaling": strategy.scaling.to_dict(),
                    "force": strategy.force.to_dict()})
    doc["tuning"] = tuning
    what = "the intelligent strategy" if base == "intelligent" else \
        "the classical strategy (trajectory + feed-forward + fixed PIDs)"
    header = (f"PSO-tuned {what} (hasctl.controllers strategy TOML\n"
              "layout plus [tuning]). Regenerate with:\n  " + meta["command"])
    p = Path(path)
    atomic_write_text(p, dumps(_plain(doc), header=header))
    return p


def append_history(path: str | Path, result: PSOResult) -> None:
    """Add ``[tuning.history]`` (convergence per iteration) to a written tuning file.

    Parameters
    ----------
    path : str or pathlib.Path
        A file written by :func:`write_tuned_gains` or :func:`write_strategy_tuning`.
    result : PSOResult
        Its optimisation; best cost per iteration [mrad s^2] (``"inf"`` while none
        was feasible), evaluations, rejected and non-finite counts.
    """
    p = Path(path)
    text = p.read_text(encoding="utf-8")
    header = "".join(line + "\n" for line in text.splitlines() if line.startswith("#"))
    doc = read_toml(p, "tuned")
    h = result.history
    doc["tuning"]["history"] = {
        "best_cost": [float(v) if math.isfinite(v) else "inf" for v in h.best_cost],
        "evaluations": [int(v) for v in h.evaluations],
        "rejected": [int(v) for v in h.rejected], "nonfinite": [int(v) for v in h.nonfinite]}
    atomic_write_text(p, header + dumps(_plain(doc)))


def convergence(meta: dict) -> np.ndarray:
    """Best cost per iteration from a tuning file's ``[tuning]`` table.

    Parameters
    ----------
    meta : dict
        The ``[tuning]`` table (from :func:`read_tuned_gains` or
        :func:`read_intelligent_tuning`).

    Returns
    -------
    ndarray
        Global best cost after each iteration [mrad s^2] (``inf`` while none feasible);
        empty if the file has no history.
    """
    hist = meta.get("history", {}).get("best_cost", [])
    return np.array([float(v) for v in hist])
