"""Small helpers shared by the package's figures (legends, phase display).

They change how a figure is drawn, never what is computed; matplotlib is passed in as
axes, never imported at module level (physics never imports plotting).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["legend_outside", "legend_below", "wrapped_phase_deg", "visible_points",
           "control_plot", "figure_grid"]


def legend_outside(ax: Any, **kwargs: Any) -> Any:
    """Put the legend of ``ax`` to the right of the axes, where it covers no curve.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes with labelled artists.
    **kwargs
        Passed on to :meth:`matplotlib.axes.Axes.legend` (default ``fontsize="small"``).

    Returns
    -------
    matplotlib.legend.Legend or None
        None if nothing is labelled.
    """
    return _legend(ax, kwargs, loc="upper left", bbox_to_anchor=(1.02, 1.0))


def legend_below(ax: Any, ncol: int = 3, **kwargs: Any) -> Any:
    """Put the legend of ``ax`` under the axes (below its x label), covering no curve.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes with labelled artists.
    ncol : int
        Legend columns.
    **kwargs
        Passed on to :meth:`matplotlib.axes.Axes.legend` (default ``fontsize="small"``).

    Returns
    -------
    matplotlib.legend.Legend or None
        None if nothing is labelled.
    """
    return _legend(ax, kwargs, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=ncol)


def _legend(ax: Any, kwargs: dict, **placement: Any) -> Any:
    """The legend of ``ax`` at ``placement`` (small font unless ``kwargs`` says), or None
    if nothing is labelled."""
    if not ax.get_legend_handles_labels()[0]:
        return None
    kwargs.setdefault("fontsize", "small")
    return ax.legend(borderaxespad=0.0, **placement, **kwargs)


def wrapped_phase_deg(w: ArrayLike, response: ArrayLike
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Phase of a frequency response wrapped into [-360, 0) deg, for display.

    Parameters
    ----------
    w : array_like
        Increasing frequencies [rad/s].
    response : array_like of complex
        Frequency response at ``w``.

    Returns
    -------
    (w, phase) : tuple of ndarray
        Frequencies [rad/s] and phase [deg] in [-360, 0); where the wrapping jumps, a
        point (geometric mean frequency, NaN phase) is inserted so that no vertical line
        is drawn.
    """
    w = np.asarray(w, dtype=float)
    ph = np.degrees(np.unwrap(np.angle(np.asarray(response))))
    wrapped = np.mod(ph, 360.0) - 360.0
    jumps = np.nonzero(np.abs(np.diff(wrapped)) > 180.0)[0]
    return (np.insert(w, jumps + 1, np.sqrt(w[jumps] * w[jumps + 1])),
            np.insert(wrapped, jumps + 1, np.nan))


def visible_points(t: ArrayLike, y: ArrayLike, buckets: int = 2000
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The samples of a long series a figure can show: each bucket's minimum and maximum.

    A 5 s run at 10 kHz has 50 000 samples, some 70 per pixel of a 7.5-inch figure: drawing
    them all costs time and shows nothing more. The series is cut into ``buckets`` runs of
    consecutive samples and each keeps its smallest and its largest sample, in time order,
    so every peak and the envelope of every oscillation stay where they were (a line
    through them covers the same pixels at the figure's resolution).

    Parameters
    ----------
    t, y : array_like
        Times [s] and values (any unit), same length.
    buckets : int
        Runs kept (at least the figure's width in pixels); series up to ``4 buckets``
        samples are returned unchanged.

    Returns
    -------
    t, y : ndarray
        At most ``2 buckets + 2`` samples (the first and the last sample always kept).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    n = y.size
    if n <= 4 * buckets or not np.all(np.isfinite(y)):
        return t, y
    k = -(-n // buckets)                       # samples per bucket (the last one shorter)
    rows = -(-n // k)
    padded = np.concatenate([y, np.full(rows * k - n, y[-1])]).reshape(rows, k)
    base = np.arange(rows) * k
    keep = np.unique(np.concatenate([[0, n - 1], base + padded.argmin(axis=1),
                                     base + padded.argmax(axis=1)]))
    keep = keep[keep < n]
    return t[keep], y[keep]


def control_plot(fig: Any, axes: Any = None) -> Any:
    """The figure as python-control's ``ControlPlot``: every ``plot()`` of a result object
    returns one (``.figure``, ``.axes`` and ``.lines`` as arrays of one shape).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The drawn figure.
    axes : array_like of matplotlib.axes.Axes, optional
        The figure's panels in their layout (rows, columns); default: ``fig.axes`` as one
        column. Twin axes not in ``axes`` stay reachable through ``.figure``.

    Returns
    -------
    control.ControlPlot
        ``lines[i, j]`` is the list of lines drawn in ``axes[i, j]``.
    """
    import control
    ax = np.asarray(fig.axes if axes is None else axes, dtype=object)
    ax = ax.reshape(-1, 1) if ax.ndim == 1 else ax
    lines = np.empty(ax.shape, dtype=object)
    for idx, a in np.ndenumerate(ax):
        lines[idx] = list(a.get_lines())
    return control.ControlPlot(lines, ax, fig)


def figure_grid(rows: int, cols: int, figsize: tuple, pyplot: bool = False) -> tuple:
    """A figure and its axes grid (always 2-D): through pyplot (to show it) or a bare Agg
    figure (to save it; the caller's matplotlib backend is left alone).

    Parameters
    ----------
    rows, cols : int
        Panels.
    figsize : tuple of float
        Figure size (width, height) [inch].
    pyplot : bool
        Create it through pyplot.

    Returns
    -------
    (figure, axes) : tuple
        ``axes[i, j]`` is the panel in row i, column j.
    """
    if pyplot:
        import matplotlib.pyplot as plt
        return plt.subplots(rows, cols, figsize=figsize, squeeze=False)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, cols, squeeze=False)
