"""Strict stability of the coupled linear loop with both PIDs closed, and the frozen gain
sets at the corners of a scheduled strategy's ranges it is checked at.

Used by the linear pre-check of a run (:mod:`hasctl.analysis.precheck`) and by the tuning
constraints (:mod:`hasctl.tuning.problems`, :mod:`hasctl.tuning.step_only`).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from .interconnect import broken_loop_direct, is_stable
from .margins import closed_loop_from_broken

if TYPE_CHECKING:
    import control

    from ..controllers.gains import GainSet
    from ..controllers.strategies import Strategy

__all__ = ["closed_loop_stable", "closed_loop_stable_poles", "corner_gains"]


def closed_loop_stable(lin: control.StateSpace, gains: GainSet) -> bool:
    """True if the linear coupled loop with both PIDs at ``gains`` [A/m, V/m, ...] is
    strictly stable.

    Parameters
    ----------
    lin, gains
        As :func:`closed_loop_stable_poles`.

    Returns
    -------
    bool
    """
    return closed_loop_stable_poles(lin, gains)[0]


def closed_loop_stable_poles(lin: control.StateSpace, gains: GainSet) -> tuple[bool, np.ndarray]:
    """Stability and poles of the linear coupled loop with both PIDs at ``gains``.

    Parameters
    ----------
    lin : control.StateSpace
        Coupled linear plant (:meth:`hasctl.Plant.linear`).
    gains : GainSet
        PID gains [A/m, V/m, ...].

    Returns
    -------
    stable : bool
        Strictly stable (:func:`hasctl.analysis.interconnect.is_stable`).
    poles : ndarray of complex
        Closed-loop poles [rad/s].
    """
    sys = broken_loop_direct(lin, gains, "sha")
    poles = np.linalg.eigvals(closed_loop_from_broken(sys))
    return is_stable(poles), poles


def corner_gains(strategy: Strategy) -> list[GainSet]:
    """The four frozen gain sets at the corners of a strategy's ranges (K_min / K_max).

    Parameters
    ----------
    strategy : Strategy
        A scheduled strategy (its ``ranges`` [A/m, V/m, ...]).

    Returns
    -------
    list of GainSet
        SHA at min/max x EMA at min/max.
    """
    r = strategy.ranges
    out = []
    for a in (0, 1):
        for b in (0, 1):
            sha = dataclasses.replace(strategy.gains.sha, kp=r.sha_kp[a], ki=r.sha_ki[a],
                                      kd=r.sha_kd[a])
            ema = dataclasses.replace(strategy.gains.ema, kp=r.ema_kp[b], ki=r.ema_ki[b],
                                      kd=r.ema_kd[b])
            out.append(dataclasses.replace(strategy.gains, sha=sha, ema=ema))
    return out
