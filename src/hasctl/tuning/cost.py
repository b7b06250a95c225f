"""Engine-agnostic tuning cost: surface tracking ITAE plus a weighted force-fight integral.

The cost works on sampled signals, as returned by any simulation engine, so that
the PSO's ``cost_batch`` can be ``simulate_many`` followed by :func:`tracking_cost`
on the stacked results.
"""

from __future__ import annotations

import math
import numbers
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, check_real, shorten
from ..simulation.metrics import itae as _itae
from ..simulation.metrics import trapezoid_integral as _trapezoid

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import ArrayLike

__all__ = ["tracking_cost", "COST_DEFINITION", "protocol_cost_definition"]

COST_DEFINITION = ("J = ITAE + weight_ff * IAF; ITAE = int (t - t0) |theta_ref - theta_c| dt "
                   "[mrad s^2], IAF = int |F_fight| dt [kN s], weight_ff [mrad s/kN], "
                   "trapezoidal rule on the samples")
"""One-line statement of the per-scenario cost ``J_s`` (``[tuning] cost_definition``)."""


def protocol_cost_definition(scenario_names: Sequence[str], scenario_weights: Sequence[float]
                            ) -> str:
    """One-line statement of the fair-comparison cost: a weighted sum of per-scenario costs.

    Parameters
    ----------
    scenario_names : sequence of str
        Names of the tuning scenarios (e.g. ``("tune-step", "tune-dynamic")``).
    scenario_weights : sequence of float
        Weight ``c_s`` [-] of each scenario's cost, finite and >= 0, one per name.

    Returns
    -------
    str
        ``"J = sum_s c_s J_s over s in {name (c = ...), ...}; J_s = <COST_DEFINITION>"``:
        its digest is the ``cost_definition`` entry of a tuning checkpoint, so a change of
        scenarios or weights refuses an old checkpoint.
    """
    names = [str(n) for n in scenario_names]
    weights = list(scenario_weights)
    if not names or len(names) != len(weights):
        raise ParameterError(f"protocol_cost_definition: {len(names)} scenario names and "
                             f"{len(weights)} scenario weights [-]; allowed equal, >= 1")
    for n, c in zip(names, weights, strict=True):
        check_real(f"scenario weight of {n}", c, "-", low=0.0, low_open=False)
    terms = ", ".join(f"{n} (c = {float(c):g})" for n, c in zip(names, weights, strict=True))
    return (f"J = sum_s c_s J_s over s in {{{terms}}}; J_s = "
            f"{COST_DEFINITION.removeprefix('J = ')}")


def tracking_cost(t: ArrayLike, theta_ref: ArrayLike, theta_c: ArrayLike, f_fight: ArrayLike,
                  weight_ff: float, *, t_origin: float | None = None,
                  window: tuple[float, float] | None = None, nonfinite: str = "raise",
                  return_terms: bool = False) -> Any:
    """Tracking-plus-force-fight cost of one run or a batch of runs.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], finite, strictly increasing, n >= 2.
    theta_ref : array_like, shape (..., n)
        Surface angle command [rad] (the reference the surface should follow).
    theta_c : array_like, shape (..., n)
        Surface angle [rad].
    f_fight : array_like, shape (..., n)
        Force fight ``F_fight = F_s - F_m`` [N].
    weight_ff : float
        Weight of the force-fight term [mrad s/kN], >= 0: 1 kN s of integrated force
        fight costs as much as ``weight_ff`` mrad s^2 of ITAE.
    t_origin : float, optional
        Time origin of the ITAE weight [s] (default ``t[0]``, the scenario start).
    window : (float, float), optional
        Integrate only over ``t_start <= t <= t_end`` [s] (samples inside the window;
        at least two). The ITAE weight is still ``t - t_origin``.
    nonfinite : {"raise", "inf"}
        A non-finite sample raises ParameterError naming signal and time, or makes
        that run's cost ``+inf`` (the PSO then counts it as non-finite/infeasible).
    return_terms : bool
        Also return the terms.

    Returns
    -------
    float or ndarray
        ``J = ITAE + weight_ff * IAF`` [mrad s^2]; an array of shape ``(...)`` for a
        batch. With ``return_terms``: a dict with ``"cost"``, ``"itae_mrad_s2"``,
        ``"iaf_kN_s"``.

    Notes
    -----
    ``ITAE = int (t - t0) |e(t)| dt`` with ``e = 1e3 (theta_ref - theta_c)`` [mrad], in
    [mrad s^2]; ``IAF = int |F_fight| dt / 1e3`` in [kN s]. The ITAE is the *tuning cost's
    ITAE term* of :func:`hasctl.simulation.metrics.itae` (trapezoidal, weighted from
    ``t_origin``; not the run metric ``itae_mrad_s2``, rectangles from t = 0). Both
    integrals use the trapezoidal rule on the samples of the integrand (error O(h^2) for
    smooth signals; sample finely enough that ``|e|`` and ``|F_fight|`` are resolved). The
    force-fight weight has to be chosen per scenario; state it (and the scenario) in the
    ``cost_definition`` metadata of a tuned gain file (:data:`COST_DEFINITION`).
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ParameterError(f"tracking_cost: t has shape {t.shape}; allowed 1-D with >= 2 "
                             "samples [s]")
    if not np.all(np.isfinite(t)):
        raise ParameterError("tracking_cost: t [s] contains non-finite values; allowed finite")
    if not np.all(np.diff(t) > 0):
        i = int(np.argmin(np.diff(t) > 0))
        raise ParameterError(f"tracking_cost: t is not strictly increasing at index {i} "
                             f"(t = {t[i]:g} s, next {t[i + 1]:g} s)")
    if isinstance(weight_ff, bool) or not isinstance(weight_ff, numbers.Real) or \
            not math.isfinite(weight_ff) or weight_ff < 0:
        raise ParameterError(f"tracking_cost: weight_ff = {shorten(weight_ff)} mrad s/kN; "
                             "allowed a "
                             "finite real >= 0")
    if nonfinite not in ("raise", "inf"):
        raise ParameterError(f"tracking_cost: nonfinite = {shorten(nonfinite)}; allowed "
                             "'raise', 'inf'")
    sig = {}
    for name, val in (("theta_ref", theta_ref), ("theta_c", theta_c), ("f_fight", f_fight)):
        a = np.asarray(val, dtype=float)
        if a.ndim < 1 or a.shape[-1] != t.size:
            raise ParameterError(f"tracking_cost: {name} has shape {a.shape}; its last axis "
                                 f"must have the {t.size} samples of t")
        sig[name] = a
    try:
        shape = np.broadcast_shapes(*(a.shape for a in sig.values()))
    except ValueError:
        raise ParameterError("tracking_cost: theta_ref, theta_c, f_fight shapes "
                             f"{[a.shape for a in sig.values()]} do not broadcast") from None
    t0 = t[0] if t_origin is None else _finite("t_origin", t_origin, "s")
    mask = np.ones(t.size, dtype=bool)
    if window is not None:
        if not isinstance(window, (tuple, list)) or len(window) != 2:
            raise ParameterError(f"tracking_cost: window = {shorten(window)}; allowed (t_start, "
                                 "t_end) "
                                 "[s]")
        a, b = _finite("window start", window[0], "s"), _finite("window end", window[1], "s")
        mask = (t >= a) & (t <= b)
        if not a < b or mask.sum() < 2:
            raise ParameterError(f"tracking_cost: window = ({a:g}, {b:g}) s holds "
                                 f"{int(mask.sum())} samples of t in [{t[0]:g}, {t[-1]:g}] s; "
                                 "allowed start < end with >= 2 samples inside")
    bad = np.zeros(shape[:-1], dtype=bool)
    for name, a in sig.items():
        fin = np.isfinite(a[..., mask])
        if not fin.all():
            if nonfinite == "raise":
                idx = np.argwhere(~fin)[0]
                k = np.flatnonzero(mask)[idx[-1]]
                run = "" if a.ndim == 1 else f" in run {tuple(int(z) for z in idx[:-1])}"
                raise ParameterError(f"tracking_cost: {name} is not finite at t = {t[k]:g} s"
                                     f"{run}")
            bad |= np.broadcast_to(~fin.all(axis=-1), shape[:-1])
    tw = t[mask]
    # rows flagged `bad` may produce nan/inf arithmetic here; they are set to +inf below
    with np.errstate(invalid="ignore", over="ignore"):
        err = 1e3 * np.abs(sig["theta_ref"][..., mask] - sig["theta_c"][..., mask])  # [mrad]
        itae = _itae(tw, err, rule="trapezoid", t_origin=t0)  # [mrad s^2], the cost's ITAE
        iaf = _trapezoid(np.abs(sig["f_fight"][..., mask]) / 1e3, tw)  # [kN s]
        itae = np.broadcast_to(itae, shape[:-1]).astype(float)
        iaf = np.broadcast_to(iaf, shape[:-1]).astype(float)
        cost = itae + float(weight_ff) * iaf
    cost = np.where(bad, np.inf, cost)
    itae = np.where(bad, np.inf, itae)
    iaf = np.where(bad, np.inf, iaf)
    if cost.ndim == 0:
        cost, itae, iaf = float(cost), float(itae), float(iaf)
    if return_terms:
        return {"cost": cost, "itae_mrad_s2": itae, "iaf_kN_s": iaf}
    return cost


def _finite(name, v, unit):
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
        raise ParameterError(f"tracking_cost: {name} = {shorten(v)} {unit}; allowed a finite real")
    return float(v)
