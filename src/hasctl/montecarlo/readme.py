"""``README.md`` and figures of a Monte Carlo study folder.

Figures: ``fig_hist.png`` (histogram of each headline metric per strategy),
``fig_cdf.png`` (empirical distribution functions), ``fig_scatter.png`` (each headline
metric against its dominant parameter: the one with the largest absolute rank correlation,
over the first strategy's runs). Each file is written atomically (the one figure saver,
:func:`hasctl.output.save_figure`). The renderer of the study: it reads the statistics
(:mod:`.stats`) and the stored folder (:mod:`.store`) and is imported by nothing of them.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._plotting import figure_grid
from ..output import fmt, save_figure
from .stats import HEADLINE
from .store import read_runs

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .runs import StudySpec

__all__ = ["write_readme", "histogram_figure", "dominant_parameter"]


def _ok(data, s, m):
    st = np.asarray(data["strategy"])
    ok = (st == s) & (np.asarray(data["status"]) == "ok")
    x = np.asarray(data[m], dtype=float)[ok]
    return x[np.isfinite(x)]


def _legend(ax):
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, "no finite values", transform=ax.transAxes, ha="center")


def histogram_figure(data: dict, spec: StudySpec, metric: str | None = None, pyplot: bool = True
                    ) -> Figure:
    """Histograms of metrics per strategy.

    Parameters
    ----------
    data : dict
        Columns of ``runs.csv`` (:func:`hasctl.montecarlo.store.read_runs`).
    spec : StudySpec
        The study.
    metric : str, optional
        One metric (e.g. ``"load_max_deviation_mrad"`` [mrad]); default every headline one.
    pyplot : bool
        Create it through pyplot (to show it) or as a bare figure (to save it).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..errors import check_choice
    if metric is not None:
        check_choice("metric", metric, spec.metrics)
    ms = [metric] if metric else [m for m in HEADLINE if m in spec.metrics]
    fig, axes = figure_grid(len(ms), 1, (7, 2.4 * len(ms)), pyplot)
    for ax, m in zip(axes[:, 0], ms, strict=True):
        for s in spec.strategies:
            x = _ok(data, s, m)
            if x.size:
                ax.hist(x, bins=min(50, max(5, x.size // 10)), histtype="step", label=s)
        ax.set_xlabel(m)
        ax.set_ylabel("runs")
        _legend(ax)
    fig.tight_layout()
    return fig


def _cdf_figure(data, spec):
    ms = [m for m in HEADLINE if m in spec.metrics]
    fig, axes = figure_grid(len(ms), 1, (7, 2.4 * len(ms)), False)
    for ax, m in zip(axes[:, 0], ms, strict=True):
        for s in spec.strategies:
            x = np.sort(_ok(data, s, m))
            if x.size:
                ax.step(x, np.arange(1, x.size + 1) / x.size, where="post", label=s)
        ax.set_xlabel(m)
        ax.set_ylabel("P(metric <= x)")
        _legend(ax)
    fig.tight_layout()
    return fig


def dominant_parameter(data: dict, spec: StudySpec, strategy: str, metric: str) -> tuple:
    """The sampled parameter most rank-correlated with a metric over one strategy's runs.

    Parameters
    ----------
    data : dict
        Columns of ``runs.csv``.
    spec : StudySpec
        The study.
    strategy, metric : str
        Which runs and which metric (its unit in its name, e.g. [kN]).

    Returns
    -------
    tuple
        ``(parameter name, Spearman rank correlation [-])``, or ``(None, nan)``.
    """
    from scipy.stats import spearmanr
    st = np.asarray(data["strategy"])
    ok = (st == strategy) & (np.asarray(data["status"]) == "ok")
    y = np.asarray(data[metric], dtype=float)[ok]
    best, rho = None, float("nan")
    for p in spec.uncertainty.names:
        x = np.asarray(data[p], dtype=float)[ok]
        fin = np.isfinite(x) & np.isfinite(y)
        if fin.sum() < 3 or np.ptp(x[fin]) == 0 or np.ptp(y[fin]) == 0:
            continue
        r = float(spearmanr(x[fin], y[fin]).statistic)
        if best is None or abs(r) > abs(rho):
            best, rho = p, r
    return best, rho


def _scatter_figure(data, spec):
    ms = [m for m in HEADLINE if m in spec.metrics]
    fig, axes = figure_grid(len(ms), 1, (7, 2.4 * len(ms)), False)
    st = np.asarray(data["strategy"])
    ok_all = np.asarray(data["status"]) == "ok"
    for ax, m in zip(axes[:, 0], ms, strict=True):
        p, rho = dominant_parameter(data, spec, spec.strategies[0], m)
        if p is None:
            ax.set_title(f"{m}: no varying parameter")
            continue
        for s in spec.strategies:
            sel = (st == s) & ok_all
            ax.plot(np.asarray(data[p])[sel], np.asarray(data[m], dtype=float)[sel], ".",
                    ms=2, label=s)
        ax.set_xlabel(f"{p} (rank correlation {rho:+.2f}, {spec.strategies[0]})")
        ax.set_ylabel(m)
        _legend(ax)
    fig.tight_layout()
    return fig


def _ci(c, spec=".4g"):
    return f"[{fmt(c[0], spec)}, {fmt(c[1], spec)}]"


def write_readme(out: str | Path, spec: StudySpec, n: int, doc: dict) -> None:
    """Write ``README.md`` and the three figures into the study folder.

    Parameters
    ----------
    out : str or pathlib.Path
        The folder.
    spec : StudySpec
        The study.
    n : int
        Runs.
    doc : dict
        The summary (:func:`hasctl.montecarlo.stats.summarise`; metric units, e.g. [kN]).
    """
    from ..fs import atomic_write_text
    out = Path(out)
    data = read_runs(out, spec)
    save_figure(histogram_figure(data, spec, pyplot=False), out / "fig_hist.png")
    save_figure(_cdf_figure(data, spec), out / "fig_cdf.png")
    save_figure(_scatter_figure(data, spec), out / "fig_scatter.png")
    L = [f"# Monte Carlo study: {n} sampled plants x {len(spec.strategies)} strategies", "",
         f"Scenario `{spec.scenario.name}`, strategies {', '.join(spec.strategies)}, study "
         f"seed {spec.seed}, sensors `{spec.noise}`, uncertainty `{spec.uncertainty.source}` "
         f"({len(spec.uncertainty.random)} drawn parameters). Every controller keeps the "
         "nominal (Table 5) design model; the plant is sampled. Run k draws from "
         f"`SeedSequence({spec.seed}, spawn_key=(k,))`; reproduce it with "
         "`hasctl simulate --from-montecarlo <this folder> --run k --strategy S`.", "",
         "Statistics over the runs with status `ok`; 95 % intervals (mean, std: percentile "
         "bootstrap; quantiles: order statistics; exceedance: Wilson). Layout of "
         "`summary.json`: docs/montecarlo.md.", ""]
    for m in [m for m in HEADLINE if m in spec.metrics]:
        L += [f"## {m}", "", "| strategy | n | mean [95 % CI] | std | p50 | p95 [95 % CI] | "
              "p99 | max |", "|---|---|---|---|---|---|---|---|"]
        for s in spec.strategies:
            d = doc[s][m]
            if d["n"] == 0:
                L.append(f"| {s} | 0 | | | | | | |")
                continue
            L.append(f"| {s} | {d['n']} | {fmt(d['mean']['value'])} {_ci(d['mean']['ci'])} | "
                     f"{fmt(d['std']['value'])} | {fmt(d['p50']['value'])} | "
                     f"{fmt(d['p95']['value'])} {_ci(d['p95']['ci'])} | "
                     f"{fmt(d['p99']['value'])} | {fmt(d['max']['value'])} |")
        L.append("")
    L += ["## Exceedance", "", "| strategy | metric | threshold | P(exceed) [95 % Wilson] |",
          "|---|---|---|---|"]
    for s, ms in doc["exceedance"].items():
        for m, e in ms.items():
            L.append(f"| {s} | {m} | {e['threshold']:g} {e['unit']} | {e['k']}/{e['n']} = "
                     f"{fmt(e['p'], '.3g')} {_ci(e['ci'], '.3g')} |")
    L.append("")
    if doc["linear"]:
        L += ["## Linear robust stability (same samples)", "",
              "| strategy | P(GM < 6 dB) | P(PM < 45 deg) | P(unstable) | min GM [dB] | "
              "min PM [deg] |", "|---|---|---|---|---|---|"]
        for s, d in doc["linear"].items():
            L.append(f"| {s} | {fmt(d['gm_below_6_db']['p'], '.3g')} "
                     f"{_ci(d['gm_below_6_db']['ci'], '.3g')} | "
                     f"{fmt(d['pm_below_45_deg']['p'], '.3g')} "
                     f"{_ci(d['pm_below_45_deg']['ci'], '.3g')} | "
                     f"{fmt(d['unstable']['p'], '.3g')} | {fmt(d['min_gm_db'])} | "
                     f"{fmt(d['min_pm_deg'])} |")
        L.append("")
    if doc["paired"]:
        L += ["## Paired differences (common random numbers)", "",
              "| pair | metric | mean difference [95 % CI] | P(a < b) |", "|---|---|---|---|"]
        for pair, ms in doc["paired"].items():
            for m, d in ms.items():
                L.append(f"| {pair} | {m} | {fmt(d['mean'])} {_ci(d['ci'])} | "
                         f"{fmt(d['p_a_below_b'], '.3g')} |")
        L.append("")
    L += ["## Failed runs", ""]
    for s, d in doc["failed"].items():
        L.append(f"- {s}: {d['count']} of {n}" + (
            " (" + ", ".join(f"{k}: {v}" for k, v in d["by_status"].items()) + ")"
            if d["count"] else ""))
    L += ["", "## Figures", "", "![histograms](fig_hist.png)", "", "![CDFs](fig_cdf.png)", "",
          "![dominant parameters](fig_scatter.png)", ""]
    atomic_write_text(out / "README.md", "\n".join(L))
