"""Figures equivalent to the paper's Figures 6-11 (pid, classical, intelligent; regions marked).

matplotlib is imported inside the functions (physics never imports plotting).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from pathlib import Path

    from matplotlib.figure import Figure

__all__ = ["PAPER_FIGURES", "comparison_figure", "write_paper_figures", "check_figure_path",
           "save_figure"]


def check_figure_path(path: str | Path, what: str = "--out") -> str:
    """Refuse a figure file matplotlib cannot write, before any work.

    Parameters
    ----------
    path : str or pathlib.Path
        The figure file; its extension selects the format.
    what : str
        The option that named it, for the message.

    Returns
    -------
    str
        The format (the extension, lower case).

    Raises
    ------
    ParameterError
        No extension, an unsupported one, or a path that is a folder.
    """
    from pathlib import Path

    from matplotlib.backend_bases import FigureCanvasBase

    from ..errors import ParameterError
    from ..fs import check_file_target
    check_file_target(path, what)
    fmt = Path(path).suffix.lower().lstrip(".")
    allowed = sorted(FigureCanvasBase.get_supported_filetypes())
    if fmt not in allowed:
        raise ParameterError(f"{what} {path}: figure format {fmt or '(none)'!r} is not "
                             f"supported; allowed extensions: {', '.join(allowed)}")
    return fmt


def save_figure(fig: Figure, path: str | Path, dpi: int = 110) -> None:
    """Write a figure atomically (a temporary file in the same folder, then a rename).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (closed afterwards).
    path : str or pathlib.Path
        Target file; the extension selects the format (:func:`check_figure_path`).
    dpi : int
        Resolution [dots per inch] of raster formats.
    """
    import os
    import tempfile
    from pathlib import Path

    import matplotlib.pyplot as plt

    from ..fs import new_file_mode
    p = Path(path)
    fmt = check_figure_path(p)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=f".{fmt}", dir=p.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=dpi, format=fmt)
        os.chmod(tmp, new_file_mode())
        os.replace(tmp, p)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    finally:
        plt.close(fig)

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


def write_paper_figures(runs: dict, out_dir: Path, dpi: int = 100) -> dict:
    """Write the six comparison PNGs of :data:`PAPER_FIGURES`.

    Parameters
    ----------
    runs : dict
        scenario -> ``{"pid", "classical", "intelligent"}`` -> SimulationResult.
    out_dir : pathlib.Path
        Folder.
    dpi : int
        Resolution [dots per inch].

    Returns
    -------
    dict
        stem -> file name.
    """
    import matplotlib.pyplot as plt
    files = {}
    for stem, num, sc, qty, title in PAPER_FIGURES:
        fig = comparison_figure(runs[sc], qty, f"{title} (cf. paper Fig. {num})")
        name = f"{stem}.png"
        fig.savefig(out_dir / name, dpi=dpi)
        plt.close(fig)
        files[stem] = name
    return files
