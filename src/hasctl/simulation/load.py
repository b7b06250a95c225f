"""The external (jerk) load as a compiled function of time (:class:`~.scenarios.JerkLoad`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._jit import njit

if TYPE_CHECKING:
    import numpy as np

__all__ = ["load_force", "trapezoid"]


@njit
def load_force(t: float, lp: np.ndarray) -> float:
    """Jerk-load force [N] at time ``t`` [s] for ``lp = JerkLoad.as_array()``.

    Parameters
    ----------
    t : float
        Time [s].
    lp : ndarray, shape (5,)
        ``[start [s], rise [s], hold [s], fall [s], amplitude [N]]``.

    Returns
    -------
    float
        Force [N]; trapezoid with linear edges (constant force rate).
    """
    return trapezoid(t, lp[0], lp[1], lp[2], lp[3], lp[4])


@njit
def trapezoid(t: float, start: float, rise: float, hold: float, fall: float, amp: float) -> float:
    """The trapezoidal load [N] at ``t`` [s] (the scalar form of :func:`load_force`).

    Parameters
    ----------
    t : float
        Time [s].
    start, rise, hold, fall : float
        Onset and edge/hold durations [s].
    amp : float
        Held force [N].

    Returns
    -------
    float
        Force [N].
    """
    tau = t - start
    if tau <= 0.0:
        return 0.0
    if tau < rise:
        return amp * tau / rise
    tau -= rise
    if tau <= hold:
        return amp
    tau -= hold
    if tau < fall:
        return amp * (1.0 - tau / fall)
    return 0.0
