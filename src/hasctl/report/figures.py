"""Figures equivalent to the paper's Figures 6-11 (pid, classical, intelligent; regions marked).

matplotlib is imported inside the functions (physics never imports plotting).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..output import check_figure_path, save_figure  # noqa: F401  (their one home)

if TYPE_CHECKING:
    from pathlib import Path

    from matplotlib.figure import Figure

__all__ = ["PAPER_FIGURES", "comparison_figure", "write_paper_figures", "check_figure_path",
           "save_figure"]


PAPER_FIGURES = (
    # (file stem, paper figure, scenario, quantity, title)
    ("fig06_step_tracking", 6, "step", "tracking", "Tracking response, step command"),
    ("fig07_step_tracking_error", 7, "step", "error", "Tracking error, step command"),
    ("fig08_step_force_fight", 8, "step", "fight", "Force fighting, step command"),
    ("fig09_dynamic_tracking", 9, "dynamic", "tracking", "Tracking response, dynamic command"),
    ("fig10_dynamic_tracking_error", 10, "dynamic", "error",
     "Tracking error, dynamic command"),
    ("fig11_dynamic_force_fight", 11, "dynamic", "fight", "Force fighting, dynamic command"),
)
"""(stem, paper figure number, scenario, quantity, title) of each comparison figure."""

_STYLE: dict[str, dict[str, Any]] = {
    "pid": {"color": "tab:red", "ls": "-", "label": "pid (PSO-tuned)"},
    "classical": {"color": "tab:blue", "ls": "-.",
                  "label": "classical (trajectory + feed-forward + PID)"},
    "intelligent": {"color": "k", "ls": "--", "label": "intelligent (PSO-tuned ranges)"}}
"""Line style of each compared strategy (drawn in this order when present)."""


def _keys(runs):
    return [k for k in _STYLE if k in runs]


def _regions(ax, scenario):
    t_on, t_off = scenario.load.start_time, scenario.load.end_time
    ax.axvspan(0.0, t_on, color="tab:blue", alpha=0.06, lw=0)
    ax.axvspan(t_on, t_off, color="tab:orange", alpha=0.12, lw=0)
    ax.axvspan(t_off, scenario.duration, color="tab:green", alpha=0.06, lw=0)
    y = ax.get_ylim()[1]
    for x, txt in ((0.5 * t_on, "initial"), (0.5 * (t_on + t_off), "jerk load"),
                   (0.5 * (t_off + scenario.duration), "after")):
        ax.text(x, y, txt, ha="center", va="top", fontsize="small", color="0.3")


def comparison_figure(runs: dict, quantity: str, title: str = "") -> Figure:
    """One paper-style comparison plot of a scenario.

    Parameters
    ----------
    runs : dict
        ``{"pid", "classical", "intelligent"} -> SimulationResult`` of one scenario (any
        of them; at least ``"pid"``).
    quantity : {"tracking", "error", "fight"}
        Surface angle theta_c with the command [mrad], tracking error
        theta_ref - theta_c [mrad], or force fight F_s - F_m [kN].
    title : str
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure
        Regions: initial (before the load), jerk load (load window), after.
    """
    import matplotlib.pyplot as plt

    from .._plotting import legend_below, visible_points
    fig, ax = plt.subplots(figsize=(7.5, 4.4))
    first = runs["pid"]
    if quantity == "tracking":
        ax.plot(*visible_points(first.t, first.signal("theta_ref")), color="0.5", lw=1.0,
                label="command")
    for key in _keys(runs):
        r = runs[key]
        if quantity == "tracking":
            y = r.signal("theta_c")
        elif quantity == "error":
            y = r.signal("theta_ref") - r.signal("theta_c")
        elif quantity == "fight":
            y = r.signal("F_fight")
        else:
            raise ValueError(f"quantity = {quantity!r}; allowed tracking, error, fight")
        ax.plot(*visible_points(r.t, y), lw=1.0, **_STYLE[key])   # 50 000 samples: the
        # bucket minima and maxima draw the same pixels
    unit = {"tracking": "surface angle [mrad]", "error": "tracking error [mrad]",
            "fight": "force fight F_s - F_m [kN]"}[quantity]
    ax.set_ylabel(unit)
    ax.set_xlabel("t [s]")
    ax.set_xlim(0.0, first.scenario.duration)
    if quantity == "error":
        # the step's initial 30 mrad error would hide the rest: scale to t > 0.2 s
        import numpy as np
        err = {k: runs[k].signal("theta_ref") - runs[k].signal("theta_c") for k in _keys(runs)}
        late = [np.max(np.abs(e[runs[k].t > 0.2])) for k, e in err.items()]
        lim = 1.25 * max(max(late), 0.1)
        ax.set_ylim(-lim, lim)
        peak = max(np.max(np.abs(e)) for e in err.values())
        if peak > lim:  # say where and how far the curves leave the axes
            ax.text(0.995, 0.02, f"clipped at +-{lim:.3g} mrad (scaled to t > 0.2 s); "
                    f"largest error {peak:.3g} mrad", transform=ax.transAxes, ha="right",
                    va="bottom", fontsize="x-small", color="0.25",
                    bbox={"facecolor": "white", "edgecolor": "0.6", "alpha": 0.85})
    _regions(ax, first.scenario)
    legend_below(ax, ncol=2)
    ax.set_title(title, fontsize="medium")
    fig.tight_layout()
    return fig


def write_paper_figures(runs: dict, out_dir: Path, dpi: int | None = None) -> dict:
    """Write the six comparison PNGs of :data:`PAPER_FIGURES`.

    Parameters
    ----------
    runs : dict
        scenario -> ``{"pid", "classical", "intelligent"}`` -> SimulationResult.
    out_dir : pathlib.Path
        Folder.
    dpi : int, optional
        Resolution [dots per inch]; default the one policy,
        :data:`hasctl.output.FIGURE_DPI`.

    Returns
    -------
    dict
        stem -> file name.
    """
    from ..output import FIGURE_DPI
    files = {}
    for stem, num, sc, qty, title in PAPER_FIGURES:
        fig = comparison_figure(runs[sc], qty, f"{title} (cf. paper Fig. {num})")
        files[stem] = save_figure(fig, out_dir / f"{stem}.png", dpi or FIGURE_DPI)
    return files
