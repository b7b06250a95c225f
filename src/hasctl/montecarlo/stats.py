"""Statistics of a Monte Carlo study: the layout of ``summary.json`` (docs/montecarlo.md).

Over the runs whose status is ``ok`` (the failed ones are counted in ``failed``)::

    {"study": {...},                                  # n, seed, scenario, strategies, ...
     "<strategy>": {"<metric>": {"n": ..,
         "mean": {"value", "ci": [lo, hi]},           # percentile bootstrap, 95 %
         "std":  {"value", "ci": [lo, hi]},           # percentile bootstrap, 95 %
         "p5" | "p50" | "p95" | "p99": {"value", "ci": [lo, hi]},   # order statistics
         "max": {"value", "ci": [max, null]}}},       # the sample max: a lower bound only
     "exceedance": {"<strategy>": {"<metric>": {"threshold", "unit", "reason", "k", "n",
                                                "p", "ci": [lo, hi]}}},        # Wilson
     "worst": {"<strategy>": {"<metric>": [{"index", "value", "seed", "spawn_key"}, ...]}},
     "paired": {"<a> - <b>": {"<metric>": {"n", "mean", "ci", "std", "p_a_below_b",
                                           "p_ci"}}},
     "linear": {"<strategy>": {"gm_below_6_db": {"k", "n", "p", "ci"},
                               "pm_below_45_deg": {...}, "unstable": {...}}},
     "failed": {"<strategy>": {"<status>": count, "runs": [{"index", "status",
                                                             "message"}, ...]}}}

Confidence level 95 % throughout. The bootstrap resamples the runs (B = 1000, its generator
seeded from the study seed, so the summary is reproducible). The order-statistic interval
of the q-quantile is ``[x_(l), x_(u)]`` with ``l, u`` the 2.5 % and 97.5 % points of the
Binomial(n, q) count of samples below the quantile (distribution-free; None where n is too
small for the bound to exist). The Wilson interval of a proportion k/n is
``(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)``, z = 1.959964.
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..analysis.requirements import DEFAULT_REQUIREMENTS as REQ
from ..metric_lists import MONTECARLO_METRICS
from ..output import clean_json

if TYPE_CHECKING:
    from pathlib import Path

    from .runs import StudySpec

__all__ = ["summarise", "wilson", "quantile_ci", "bootstrap_ci", "THRESHOLDS",
           "HEADLINE", "Z95"]

Z95 = 1.959963984540054
"""Two-sided 95 % point of the standard normal [-]."""

B_BOOT = 1000
"""Bootstrap resamples [-]."""

QUANTILES = {"p5": 0.05, "p50": 0.50, "p95": 0.95, "p99": 0.99}

HEADLINE = MONTECARLO_METRICS
"""Metrics of the tables, figures, paired differences and worst runs."""

THRESHOLDS = {
    "initial_force_fight_peak_kN": (5.0, "kN", "a synchronisation fight of 5 kN is 1.4 "
                                    "times the 3.5 kN design load: structural fatigue of the "
                                    "attachments"),
    "load_force_fight_peak_kN": (3.0, "kN", "a load-induced fight near the 3.5 kN design "
                                 "load: the two actuators spend their force on each other"),
    "load_max_deviation_mrad": (3.0, "mrad", "10 % of the 30 mrad step command: the surface "
                                "visibly leaves its commanded position under the gust"),
    "tracking_error_rms_before_load_mrad": (5.0, "mrad", "the trajectory strategies' "
                                            "nominal 4.1 mrad plus 20 %: a slower response "
                                            "than designed"),
    "effort_sha_max_over_limit": (1.0, "-", "the commanded valve current reaches its 0.2 A "
                                  "limit: the servo valve saturates"),
}
"""Exceedance thresholds: metric -> (value, unit, reason) (docs/montecarlo.md)."""


def wilson(k: int, n: int, z: float = Z95) -> list:
    """Wilson score interval of a proportion k/n.

    Parameters
    ----------
    k, n : int
        Successes and trials [-].
    z : float
        Normal quantile of the level [-].

    Returns
    -------
    list of float
        ``[lo, hi]`` [-] (None, None for n = 0).
    """
    if n == 0:
        return [None, None]
    p = k / n
    den = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return [max(0.0, c - h), min(1.0, c + h)]


def quantile_ci(x: np.ndarray, q: float, level: float = 0.95) -> tuple:
    """The sample q-quantile and its distribution-free order-statistic interval.

    Parameters
    ----------
    x : ndarray
        Samples (finite) [any unit].
    q : float
        Probability in (0, 1) [-].
    level : float
        Confidence level [-].

    Returns
    -------
    tuple
        ``(value, [lo, hi])`` [unit of x]; ``value`` is numpy's linear-interpolation
        quantile; an end of the interval is None when n is too small to bound it.
    """
    from scipy.stats import binom
    xs = np.sort(np.asarray(x, dtype=float))
    n = xs.size
    if n == 0:
        return None, [None, None]
    a = (1 - level) / 2
    lo_i = int(binom.ppf(a, n, q))          # P(count < lo_i) <= a: x_(lo_i) (1-based)
    hi_i = int(binom.ppf(1 - a, n, q)) + 1
    lo = float(xs[lo_i - 1]) if lo_i >= 1 else None
    hi = float(xs[hi_i - 1]) if hi_i <= n else None
    return float(np.quantile(xs, q)), [lo, hi]


def bootstrap_ci(x: np.ndarray, rng: np.random.Generator, stat: str = "mean", b: int = B_BOOT,
                 level: float = 0.95) -> list:
    """Percentile-bootstrap interval of the mean or the standard deviation.

    Parameters
    ----------
    x : ndarray
        Samples [unit].
    rng : numpy.random.Generator
        Source of the resamples.
    stat : {"mean", "std"}
        The statistic (std with ddof = 1).
    b : int
        Resamples.
    level : float
        Confidence level [-].

    Returns
    -------
    list of float
        ``[lo, hi]`` [unit of x] (None, None for fewer than 2 samples).
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    if n < 2:
        return [None, None]
    out = np.empty(b)
    step = max(1, 2_000_000 // n)
    for i in range(0, b, step):
        m = min(b, i + step) - i
        s = x[rng.integers(0, n, size=(m, n))]
        out[i:i + m] = s.mean(axis=1) if stat == "mean" else s.std(axis=1, ddof=1)
    a = (1 - level) / 2
    return [float(np.quantile(out, a)), float(np.quantile(out, 1 - a))]


def _metric_stats(x, rng) -> dict:
    n = x.size
    d: dict[str, Any] = {"n": int(n)}
    if n == 0:
        return d
    d["mean"] = {"value": float(np.mean(x)), "ci": bootstrap_ci(x, rng, "mean")}
    d["std"] = {"value": float(np.std(x, ddof=1)) if n > 1 else None,
                "ci": bootstrap_ci(x, rng, "std")}
    for k, q in QUANTILES.items():
        v, ci = quantile_ci(x, q)
        d[k] = {"value": v, "ci": ci}
    d["max"] = {"value": float(np.max(x)), "ci": [float(np.max(x)), None]}
    return d


def summarise(out: str | Path, spec: StudySpec, n: int) -> dict:
    """The summary of a finished study (module docstring's layout).

    Parameters
    ----------
    out : str or pathlib.Path
        The study's folder (reads ``runs.csv``).
    spec : StudySpec
        The study.
    n : int
        Runs.

    Returns
    -------
    dict
        JSON-ready (no NaN: missing values are None); metric values in their units
        ([kN], [mrad], ...), probabilities [-].
    """
    from .runs import LINEAR_COLUMNS, STATUS_OK
    from .store import read_runs
    data = read_runs(out, spec)
    idx = np.asarray(data["index"])
    strat = np.asarray(data["strategy"])
    status = np.asarray(data["status"])
    rng = np.random.default_rng(np.random.SeedSequence(spec.seed, spawn_key=(2**32,)))
    doc: dict = {"study": {"n": n, "seed": spec.seed, "scenario": spec.scenario.name,
                           "strategies": list(spec.strategies), "noise": spec.noise,
                           "uncertainty": spec.uncertainty.source,
                           "parameters": spec.uncertainty.names,
                           "confidence_level": 0.95, "bootstrap_resamples": B_BOOT}}
    per: dict = {}
    for s in spec.strategies:
        sel = (strat == s)
        ok = sel & (status == STATUS_OK)
        order = np.argsort(idx[ok], kind="stable")
        per[s] = {"ok": ok, "index": idx[ok][order]}
        doc[s] = {}
        for m in spec.metrics:
            x = np.asarray(data[m], dtype=float)[ok][order]
            x = x[np.isfinite(x)]
            doc[s][m] = _metric_stats(x, rng)
    doc["exceedance"] = {}
    for s in spec.strategies:
        doc["exceedance"][s] = {}
        for m, (thr, unit, reason) in THRESHOLDS.items():
            if m not in spec.metrics:
                continue
            x = np.asarray(data[m], dtype=float)[per[s]["ok"]]
            x = x[np.isfinite(x)]
            k = int(np.sum(x > thr))
            doc["exceedance"][s][m] = {"threshold": thr, "unit": unit, "reason": reason,
                                       "k": k, "n": int(x.size),
                                       "p": k / x.size if x.size else None,
                                       "ci": wilson(k, int(x.size))}
    doc["worst"] = {}
    for s in spec.strategies:
        doc["worst"][s] = {}
        for m in HEADLINE:
            if m not in spec.metrics:
                continue
            x = np.asarray(data[m], dtype=float)[per[s]["ok"]]
            ii = idx[per[s]["ok"]]
            fin = np.isfinite(x)
            top = np.argsort(-x[fin], kind="stable")[:5]
            doc["worst"][s][m] = [{"index": int(ii[fin][j]), "value": float(x[fin][j]),
                                   "seed": spec.seed, "spawn_key": [int(ii[fin][j])]}
                                  for j in top]
    doc["paired"] = {}
    for a, b in itertools.combinations(spec.strategies, 2):
        key = f"{a} - {b}"
        doc["paired"][key] = {}
        for m in HEADLINE:
            if m not in spec.metrics:
                continue
            va = _by_index(data, m, per[a])
            vb = _by_index(data, m, per[b])
            common = sorted(set(va) & set(vb))
            d = np.array([va[k] - vb[k] for k in common])
            d = d[np.isfinite(d)]
            k_below = int(np.sum(d < 0))
            doc["paired"][key][m] = {
                "n": int(d.size), "mean": float(np.mean(d)) if d.size else None,
                "ci": bootstrap_ci(d, rng, "mean"),
                "std": float(np.std(d, ddof=1)) if d.size > 1 else None,
                "p_a_below_b": k_below / d.size if d.size else None,
                "p_ci": wilson(k_below, int(d.size))}
    doc["linear"] = {}
    if spec.linear:
        for s in spec.strategies:
            ok = per[s]["ok"]
            gm = np.minimum(np.asarray(data["lin_gm_sha_db"])[ok],
                            np.asarray(data["lin_gm_ema_db"])[ok])
            pm = np.minimum(np.asarray(data["lin_pm_sha_deg"])[ok],
                            np.asarray(data["lin_pm_ema_deg"])[ok])
            unst = np.asarray(data["lin_stable"])[ok] == 0
            nn = int(ok.sum())
            doc["linear"][s] = {
                "gain_set": "the strategy's frozen gains (scheduled strategies: the "
                            "mid-range point, hasctl.analysis.frozen.frozen_gains)",
                # the requirement's one home (the key names spell its default values)
                "gm_below_6_db": _prop(int(np.sum(gm < REQ.gain_margin_db)), nn),
                "pm_below_45_deg": _prop(int(np.sum(pm < REQ.phase_margin_deg)), nn),
                "unstable": _prop(int(np.sum(unst)), nn),
                "min_gm_db": float(np.min(gm)) if nn else None,
                "min_pm_deg": float(np.min(pm)) if nn else None}
        assert set(LINEAR_COLUMNS) <= set(data)
    doc["failed"] = {}
    msg = np.asarray(data["message"])
    for s in spec.strategies:
        sel = (strat == s) & (status != STATUS_OK)
        counts: dict = {}
        for st in status[sel]:
            counts[str(st)] = counts.get(str(st), 0) + 1
        runs: list[dict[str, Any]] = [{"index": int(i), "status": str(st), "message": str(mm)}
                for i, st, mm in zip(idx[sel], status[sel], msg[sel], strict=True)]
        runs.sort(key=lambda r: r["index"])
        doc["failed"][s] = {"count": int(sel.sum()), "by_status": counts, "runs": runs[:50]}
    return clean_json(doc)  # type: ignore[return-value]


def _prop(k, n):
    return {"k": k, "n": n, "p": k / n if n else None, "ci": wilson(k, n)}


def _by_index(data, m, per):
    x = np.asarray(data[m], dtype=float)[per["ok"]]
    ii = np.asarray(data["index"])[per["ok"]]
    return dict(zip(ii.tolist(), x.tolist(), strict=True))
