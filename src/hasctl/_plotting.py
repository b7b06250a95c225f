"""Small helpers shared by the package's figures (legends, phase display).

They change how a figure is drawn, never what is computed; matplotlib is passed in as
axes, never imported at module level (physics never imports plotting).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["legend_outside", "legend_below", "wrapped_phase_deg"]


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
    if not ax.get_legend_handles_labels()[0]:
        return None
    kwargs.setdefault("fontsize", "small")
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                     **kwargs)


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
    if not ax.get_legend_handles_labels()[0]:
        return None
    kwargs.setdefault("fontsize", "small")
    return ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), borderaxespad=0.0,
                     ncol=ncol, **kwargs)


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
