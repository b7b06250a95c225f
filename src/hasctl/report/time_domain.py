"""Renderer of the time-domain report: ``time_domain.md`` and its figures.

:func:`render_time_domain_report` writes a computed
:class:`~hasctl.study.comparison.ComparisonResult` (and the tuning summary) into a
folder it is given; it computes nothing.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..output import save_figure
from ..study.comparison import ABLATION
from .figures import write_paper_figures
from .text import time_domain_lines

if TYPE_CHECKING:
    from ..study.comparison import ComparisonResult

__all__ = ["render_time_domain_report"]


def render_time_domain_report(comp: ComparisonResult, tuning: dict, folder: str | Path, quick: bool
                             ) -> dict:
    """Write the paper's figures 6-11, the ablation and convergence figures and
    ``time_domain.md`` into ``folder``.

    Parameters
    ----------
    comp : ComparisonResult
        The comparison (:func:`hasctl.study.run_comparison`).
    tuning : dict
        :func:`hasctl.study.tuning_summary.tuning_summary` (costs [mrad s^2]).
    folder : str or pathlib.Path
        Existing folder to write into.
    quick : bool
        Quick mode (stated in the text).

    Returns
    -------
    dict
        Figure key -> file name.
    """
    tmp = Path(folder)
    figs = write_paper_figures(comp.runs, tmp)
    figs.update(_extra_figures(comp, tmp))
    figs["tuning_convergence"] = _convergence_figure(tuning["convergence_best_cost"], tmp)
    (tmp / "time_domain.md").write_text(
        "\n".join(time_domain_lines(comp, comp.claims, tuning, figs, quick)) + "\n",
        encoding="utf-8")
    return figs


def _convergence_figure(curves, tmp):
    import matplotlib.pyplot as plt
    import numpy as np

    from .._plotting import legend_outside
    fig, ax = plt.subplots(figsize=(7.5, 3.4))
    for side, y in curves.items():
        y = np.asarray(y, dtype=float)
        y[~np.isfinite(y)] = np.nan  # iterations with no feasible candidate: not drawn
        if y.size:
            ax.plot(np.arange(y.size), y, marker=".", label=side)
    ax.set_xlabel("PSO iteration (0 = initial swarm)")
    ax.set_ylabel("best cost [mrad s^2]")
    ax.set_title("Tuning convergence, default weight", fontsize="medium")
    legend_outside(ax)
    fig.tight_layout()
    return save_figure(fig, tmp / "tuning_convergence.png")


def _extra_figures(comp, tmp):
    import matplotlib.pyplot as plt
    import numpy as np

    from .._plotting import legend_outside
    from .fair_text import metric_label
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.0))
    for ax, metric in ((axs[0], "initial_force_fight_peak_kN"),
                       (axs[1], "tracking_error_rms_after_load_mrad")):
        x = np.arange(len(ABLATION))
        for j, s in enumerate(("step", "dynamic")):
            vals = [comp.ablation[s][k][metric] for k, _l in ABLATION]
            ax.bar(x + 0.4 * j - 0.2, vals, width=0.4, label=s)
        ax.set_xticks(x, [lab for _k, lab in ABLATION], rotation=20, fontsize="small")
        ax.set_ylabel(metric_label(metric, "step"), fontsize="small")
    legend_outside(axs[1], title="scenario")
    fig.suptitle("Ablation: each row adds one component to the previous one",
                 fontsize="medium")
    fig.tight_layout()
    return {"ablation": save_figure(fig, tmp / "ablation.png")}
