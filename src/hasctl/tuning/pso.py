"""Seeded global-best particle-swarm optimisation (PSO) with checkpoint/resume.

The optimiser is generic: it minimises any ``cost_batch(X) -> costs`` that
evaluates a whole swarm at once, so that in hasctl one iteration is one
``simulate_many`` call spread over worker processes. It knows nothing about the
plant; gains, bounds, costs and constraints come from the caller.

Two classic variants are provided:

``"constriction"`` (default)
    Clerc, M., Kennedy, J. (2002), "The particle swarm - explosion, stability,
    and convergence in a multidimensional complex space", *IEEE Trans. Evol.
    Comput.* 6(1), 58-73. ``v <- chi (v + c1 r1 (p - x) + c2 r2 (g - x))`` with
    ``c1 = c2 = 2.05``, ``phi = c1 + c2 = 4.1`` and
    ``chi = 2 / |2 - phi - sqrt(phi^2 - 4 phi)| = 0.72984``.
``"inertia"``
    Shi, Y., Eberhart, R. (1998), "A modified particle swarm optimizer",
    *Proc. IEEE ICEC*, 69-73. ``v <- w v + c1 r1 (p - x) + c2 r2 (g - x)`` with
    ``c1 = c2 = 2.0`` and ``w`` decreasing linearly from 0.9 to 0.4 over
    ``max_iter`` iterations.

Choices documented in ``docs/assumptions.md`` (section "PSO tuner").
"""

from __future__ import annotations

import math
import numbers
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, shorten, suggest
from .checkpoint import load_checkpoint, write_checkpoint
from .pso_result import PSOHistory, PSOResult

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from numpy.typing import ArrayLike

__all__ = ["PSOHistory", "PSOResult", "pso_minimize", "constriction_factor", "VARIANTS"]

VARIANTS = ("constriction", "inertia")
BOUNDARIES = ("reflect", "clamp")
CITATIONS = {
    "constriction": "Clerc & Kennedy (2002), IEEE Trans. Evol. Comput. 6(1), 58-73",
    "inertia": "Shi & Eberhart (1998), Proc. IEEE ICEC, 69-73",
}


def constriction_factor(phi: float) -> float:
    """Clerc-Kennedy constriction factor ``chi`` for ``phi = c1 + c2 > 4``.

    Parameters
    ----------
    phi : float
        Sum of the acceleration coefficients [-]; must exceed 4.

    Returns
    -------
    float
        ``chi = 2 / |2 - phi - sqrt(phi^2 - 4 phi)|`` [-] (Clerc & Kennedy 2002,
        Eq. 4.15 of their "type 1''" constriction); 0.72984 for ``phi = 4.1``.
    """
    if not phi > 4.0:
        raise ParameterError(f"pso: c1 + c2 = {shorten(phi)} (dimensionless) must be > 4 for the "
                             "constriction variant (Clerc & Kennedy 2002)")
    return 2.0 / abs(2.0 - phi - math.sqrt(phi * phi - 4.0 * phi))


# ---------------------------------------------------------------------------------------------
# optimiser
# ---------------------------------------------------------------------------------------------

def pso_minimize(cost_batch: Callable[..., Any], bounds: ArrayLike, *, n_particles: int = 24,
                 max_iter: int = 60, seed: int = 0, variant: str = "constriction",
                 w: float | tuple[float, float] | None = None, c1: float | None = None,
                 c2: float | None = None, vmax_fraction: float = 0.2, boundary: str = "reflect",
                 tol: float = 1e-6, patience: int | None = 20, names: Sequence[str] | None = None,
                 progress: Callable[..., Any] | None = None, checkpoint: str | Path | None = None,
                 resume: bool = False, constraint: Callable[..., Any] | None = None,
                 problem: dict | None = None) -> PSOResult:
    """Minimise ``cost_batch`` over a box with a seeded global-best particle swarm.

    Parameters
    ----------
    cost_batch : callable
        ``cost_batch(X) -> costs`` with ``X`` of shape ``(m, dim)`` (a copy; ``m``
        may be smaller than ``n_particles`` when ``constraint`` rejects some) and
        ``costs`` of shape ``(m,)``. NaN and +-inf costs are treated as ``+inf``
        (infeasible) and counted in ``n_nonfinite``.
    bounds : array_like, shape (dim, 2)
        Lower and upper bound of every coordinate, finite, ``lo < hi``.
    n_particles : int
        Swarm size, >= 2.
    max_iter : int
        Maximum number of swarm updates after the initial swarm, >= 1.
    seed : int
        Seed of the ``numpy.random.Generator(PCG64(seed))``, >= 0.
    variant : {"constriction", "inertia"}
        Velocity rule (see the module docstring for the citations).
    w : float or (float, float), optional
        Constriction: the factor ``chi`` (default from ``c1 + c2``, 0.72984).
        Inertia: a constant weight or ``(w_start, w_end)`` decreasing linearly
        (default ``(0.9, 0.4)``).
    c1, c2 : float, optional
        Cognitive and social coefficients (defaults 2.05 / 2.0 by variant).
    vmax_fraction : float
        Velocity clamp as a fraction of each coordinate's range, in (0, 1].
    boundary : {"reflect", "clamp"}
        How a particle that leaves the box is put back: mirrored at the bound with
        its velocity component reversed, or set onto the bound with that velocity
        component zeroed. A property of the search, not a clipping of user values.
    tol : float
        Relative improvement of the global best below which an iteration counts
        as stalled, >= 0.
    patience : int or None
        Stop after this many consecutive stalled iterations (None: never).
    names : sequence of str, optional
        Coordinate names (for plots and the stored settings).
    progress : callable, optional
        ``progress(iteration, max_iter, best_cost)`` after every iteration, e.g.
        :class:`hasctl.tuning.progress.TerminalProgress`.
    checkpoint : str or path, optional
        JSON file rewritten atomically after every iteration with the full state.
    resume : bool
        Continue from ``checkpoint`` if it exists (its settings must match this
        call's, else ParameterError); a finished checkpoint returns its result.
    constraint : callable, optional
        ``constraint(X) -> bool array (n_particles,)``; False rows are rejected
        before evaluation (cost ``inf``, counted in ``n_rejected``).
    problem : dict, optional
        JSON-ready description of what ``cost_batch`` computes (e.g. the cost weight,
        a digest of the parameters, the scenario, the search space, the source
        digest: :func:`hasctl.tuning.run.problem_fingerprint`). Stored in the
        checkpoint; a resume is refused when any entry differs, naming it.

    Returns
    -------
    PSOResult

    Notes
    -----
    Same seed and inputs give bit-identical results; a run interrupted (e.g. by
    KeyboardInterrupt inside ``cost_batch``) and resumed from its checkpoint
    gives the same result as an uninterrupted one.
    """
    if not callable(cost_batch):
        raise ParameterError(f"pso: cost_batch = {shorten(cost_batch)} is not callable")
    if constraint is not None and not callable(constraint):
        raise ParameterError(f"pso: constraint = {shorten(constraint)} is not callable (or None)")
    if progress is not None and not callable(progress):
        raise ParameterError(f"pso: progress = {shorten(progress)} is not callable (or None)")
    s = _make_settings(bounds, n_particles, max_iter, seed, variant, w, c1, c2, vmax_fraction,
                       boundary, tol, patience, names, constraint is not None)
    s["problem"] = _json_problem(problem)
    ckpt = Path(checkpoint) if checkpoint is not None else None
    if resume and ckpt is None:
        raise ParameterError("pso: resume=True needs checkpoint=<path>")

    lo = np.array([b[0] for b in s["bounds"]])
    hi = np.array([b[1] for b in s["bounds"]])
    vmax = s["vmax_fraction"] * (hi - lo)
    n, dim = s["n_particles"], s["dim"]

    st = load_checkpoint(ckpt, s) if resume and ckpt is not None and ckpt.exists() else None
    rng = np.random.Generator(np.random.PCG64(s["seed"]))
    if st is None:
        x = lo + rng.random((n, dim)) * (hi - lo)
        v = (2.0 * rng.random((n, dim)) - 1.0) * vmax
        cost, counts, mean = _evaluate(cost_batch, constraint, x)
        ib = int(np.argmin(cost))
        st = {"iteration": 0, "x": x, "v": v, "pbest_x": x.copy(), "pbest_cost": cost.copy(),
              "gbest_x": x[ib].copy(), "gbest_cost": float(cost[ib]), "stall": 0,
              "stop_reason": None, "stop_message": "",
              "hist": {"best_cost": [], "mean_cost": [], "best_x": [], "evaluations": [],
                       "rejected": [], "nonfinite": []}}
        _record(st, mean, counts)
        st["rng"] = rng.bit_generator.state
        if ckpt is not None:
            write_checkpoint(ckpt, s, st)
        if progress is not None:
            progress(0, s["max_iter"], st["gbest_cost"])
    else:
        try:
            rng.bit_generator.state = st["rng"]
        except (TypeError, ValueError, KeyError) as exc:
            raise ParameterError(f"pso checkpoint {ckpt}: invalid PCG64 RNG state "
                                 f"({exc}); delete it or run without resume") from None

    while st["stop_reason"] is None:
        it = st["iteration"] + 1
        x, v = st["x"], st["v"]
        r1 = rng.random((n, dim))
        r2 = rng.random((n, dim))
        social = s["c2"] * r2 * (st["gbest_x"] - x)
        cognitive = s["c1"] * r1 * (st["pbest_x"] - x)
        if s["variant"] == "constriction":
            v = s["w_start"] * (v + cognitive + social)
        else:
            frac = (it - 1) / max(s["max_iter"] - 1, 1)
            wk = s["w_start"] + (s["w_end"] - s["w_start"]) * frac
            v = wk * v + cognitive + social
        v = np.clip(v, -vmax, vmax)
        x, v = _keep_inside(x + v, v, lo, hi, s["boundary"])
        cost, counts, mean = _evaluate(cost_batch, constraint, x)

        better = cost < st["pbest_cost"]
        st["pbest_x"] = np.where(better[:, None], x, st["pbest_x"])
        st["pbest_cost"] = np.where(better, cost, st["pbest_cost"])
        old = st["gbest_cost"]
        ib = int(np.argmin(st["pbest_cost"]))
        if st["pbest_cost"][ib] < old:
            st["gbest_cost"] = float(st["pbest_cost"][ib])
            st["gbest_x"] = st["pbest_x"][ib].copy()
        new = st["gbest_cost"]
        improved = (new < old) if not math.isfinite(old) else (old - new > s["tol"] * abs(old))
        st["stall"] = 0 if improved else st["stall"] + 1
        st["x"], st["v"], st["iteration"] = x, v, it
        _record(st, mean, counts)
        if s["patience"] is not None and st["stall"] >= s["patience"]:
            st["stop_reason"] = "stalled"
            st["stop_message"] = (
                f"stalled: the global best ({new:.6g}) improved by no more than "
                f"tol = {s['tol']:g} (relative) for {s['patience']} iterations; "
                f"stopped at iteration {it} of {s['max_iter']}")
        elif it >= s["max_iter"]:
            st["stop_reason"] = "max_iter"
            st["stop_message"] = f"max_iter: completed all {s['max_iter']} iterations"
        st["rng"] = rng.bit_generator.state
        if ckpt is not None:
            write_checkpoint(ckpt, s, st)
        if progress is not None:
            progress(it, s["max_iter"], new)
    return _result(s, st)


def _keep_inside(x, v, lo, hi, boundary):
    """Return positions inside ``[lo, hi]`` and the matching velocities."""
    if boundary == "reflect":
        # |v| <= vmax_fraction*(hi-lo) <= (hi-lo), so one mirror brings x back inside.
        below = x < lo
        x = np.where(below, 2.0 * lo - x, x)
        v = np.where(below, -v, v)
        above = x > hi
        x = np.where(above, 2.0 * hi - x, x)
        v = np.where(above, -v, v)
        return np.clip(x, lo, hi), v  # the clip only removes round-off of the mirror
    out = (x < lo) | (x > hi)
    return np.clip(x, lo, hi), np.where(out, 0.0, v)


def _evaluate(cost_batch, constraint, x):
    n = x.shape[0]
    if constraint is None:
        ok = np.ones(n, dtype=bool)
    else:
        ok = np.asarray(constraint(x.copy()))
        if ok.shape != (n,) or ok.dtype != np.bool_:
            raise ParameterError(f"pso: constraint(X) must return a bool array of shape ({n},), "
                                 f"got dtype {ok.dtype} shape {ok.shape}")
    cost = np.full(n, np.inf)
    m = int(ok.sum())
    n_nonfinite = 0
    if m:
        c = np.asarray(cost_batch(x[ok].copy()), dtype=float)
        if c.shape != (m,):
            raise ParameterError(f"pso: cost_batch(X) with X of shape ({m}, {x.shape[1]}) must "
                                 f"return shape ({m},), got {c.shape}")
        bad = ~np.isfinite(c)
        n_nonfinite = int(bad.sum())
        cost[ok] = np.where(bad, np.inf, c)
    finite = cost[np.isfinite(cost)]
    mean = float(finite.mean()) if finite.size else math.nan
    return cost, (m, n - m, n_nonfinite), mean


def _record(st, mean, counts):
    h = st["hist"]
    h["best_cost"].append(st["gbest_cost"])
    h["mean_cost"].append(mean)
    h["best_x"].append(st["gbest_x"].tolist())
    h["evaluations"].append(counts[0])
    h["rejected"].append(counts[1])
    h["nonfinite"].append(counts[2])


def _result(s, st) -> PSOResult:
    h = st["hist"]
    hist = PSOHistory(
        iteration=np.arange(len(h["best_cost"])),
        best_cost=np.array(h["best_cost"], dtype=float),
        mean_cost=np.array(h["mean_cost"], dtype=float),
        best_x=np.array(h["best_x"], dtype=float).reshape(-1, s["dim"]),
        evaluations=np.array(h["evaluations"], dtype=int),
        rejected=np.array(h["rejected"], dtype=int),
        nonfinite=np.array(h["nonfinite"], dtype=int))
    settings = dict(s)
    settings["citation"] = CITATIONS[s["variant"]]
    return PSOResult(
        x_best=np.array(st["gbest_x"], dtype=float), cost_best=float(st["gbest_cost"]),
        n_iter=int(st["iteration"]), n_evaluations=int(hist.evaluations.sum()),
        n_rejected=int(hist.rejected.sum()), n_nonfinite=int(hist.nonfinite.sum()),
        stop_reason=st["stop_reason"], stop_message=st["stop_message"], history=hist,
        settings=settings)


# ---------------------------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------------------------

def _int(name, value, low, allowed):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(f"pso: {name} = {shorten(value)} must be an integer; allowed "
                             f"{allowed}")
    if value < low:
        raise ParameterError(f"pso: {name} = {value} is out of range; allowed {allowed}")
    return int(value)


def _real(name, value, ok, allowed):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
            not math.isfinite(value) or not ok(float(value)):
        raise ParameterError(f"pso: {name} = {shorten(value)} (dimensionless) is not allowed; "
                             f"allowed {allowed}")
    return float(value)


def _json_problem(problem):
    if problem is None:
        return None
    if not isinstance(problem, dict):
        raise ParameterError(f"pso: problem = {shorten(problem)} must be a dict (or None)")
    import json
    try:
        return json.loads(json.dumps(problem, allow_nan=False))
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"pso: problem must be JSON-ready data ({exc})") from None


def _make_settings(bounds, n_particles, max_iter, seed, variant, w, c1, c2, vmax_fraction,
                   boundary, tol, patience, names, constrained) -> dict:
    try:
        b = np.array(bounds, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"pso: bounds = {shorten(bounds)} must be a (dim, 2) array of finite "
                             "reals [lower, upper]") from None
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] < 1:
        raise ParameterError(f"pso: bounds has shape {b.shape}; allowed (dim, 2) with dim >= 1, "
                             "one [lower, upper] row per coordinate")
    for i, (lo, hi) in enumerate(b):
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ParameterError(f"pso: bounds[{i}] = [{lo}, {hi}] is not finite; "
                                 "allowed finite lower < upper")
        if not lo < hi:
            raise ParameterError(f"pso: bounds[{i}] = [{lo:g}, {hi:g}]; allowed lower < upper")
    dim = b.shape[0]
    if variant not in VARIANTS:
        raise ParameterError(f"pso: variant = {shorten(variant)} is not allowed"
                             f"{suggest(str(variant), VARIANTS)};"
                             f" allowed: {', '.join(VARIANTS)}")
    if boundary not in BOUNDARIES:
        raise ParameterError(f"pso: boundary = {shorten(boundary)} is not allowed"
                             f"{suggest(str(boundary), BOUNDARIES)}; "
                             f"allowed: {', '.join(BOUNDARIES)}")
    pos = "> 0 and finite"
    if variant == "constriction":
        c1 = _real("c1", 2.05 if c1 is None else c1, lambda z: z > 0, pos)
        c2 = _real("c2", 2.05 if c2 is None else c2, lambda z: z > 0, pos)
        chi = constriction_factor(c1 + c2) if w is None else \
            _real("w (constriction factor chi)", w, lambda z: 0 < z < 1, "in (0, 1)")
        w_start = w_end = chi
    else:
        c1 = _real("c1", 2.0 if c1 is None else c1, lambda z: z > 0, pos)
        c2 = _real("c2", 2.0 if c2 is None else c2, lambda z: z > 0, pos)
        if w is None:
            w = (0.9, 0.4)
        ws = tuple(w) if isinstance(w, (tuple, list)) else (w, w)
        if len(ws) != 2:
            raise ParameterError(f"pso: w = {shorten(w)}; allowed a float or (w_start, w_end)")
        w_start = _real("w_start", ws[0], lambda z: 0 <= z < 1.2, "in [0, 1.2)")
        w_end = _real("w_end", ws[1], lambda z: 0 <= z < 1.2, "in [0, 1.2)")
    if names is not None:
        names = [str(nm) for nm in names]
        if len(names) != dim:
            raise ParameterError(f"pso: names has {len(names)} entries; allowed one per bound "
                                 f"row ({dim})")
    return {
        "dim": dim,
        "bounds": b.tolist(),
        "names": names,
        "n_particles": _int("n_particles", n_particles, 2, "an integer >= 2"),
        "max_iter": _int("max_iter", max_iter, 1, "an integer >= 1"),
        "seed": _int("seed", seed, 0, "an integer >= 0 (numpy PCG64 seed)"),
        "variant": variant,
        "w_start": w_start,
        "w_end": w_end,
        "c1": c1,
        "c2": c2,
        "vmax_fraction": _real("vmax_fraction", vmax_fraction, lambda z: 0 < z <= 1, "in (0, 1]"),
        "boundary": boundary,
        "tol": _real("tol", tol, lambda z: z >= 0, ">= 0 and finite"),
        "patience": None if patience is None else _int("patience", patience, 1,
                                                       "an integer >= 1 or None"),
        "constrained": bool(constrained),
    }
