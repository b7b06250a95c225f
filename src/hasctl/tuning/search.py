"""The tuning problem's type, the search spaces shared by the protocols, and how a point
of them becomes a strategy (:mod:`hasctl.tuning.problems`: the fair protocol's problems;
:mod:`hasctl.tuning.step_only`: the step-only protocol's).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from ..controllers.force import ForceLoopParams, PositionScaling
from ..controllers.gains import HAND_TUNED, GainSet
from ..controllers.ranges import ranges_around
from ..controllers.strategy import Strategy, structure
from .space import SearchSpace

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["PID_FACTOR", "PID_SPACE", "INTELLIGENT_SPACE", "Problem", "pid_strategy",
           "intelligent_strategy"]

PID_FACTOR = 5.0
"""Half-width of the PID log box: each gain in ``[g/5, 5 g]`` around HAND_TUNED [-]."""

PID_SPACE = SearchSpace.around(HAND_TUNED, factor=PID_FACTOR)
"""kp, ki, kd of both loops in ``[g/5, 5 g]`` around :data:`HAND_TUNED`, log10 search."""

INTELLIGENT_SPACE = SearchSpace(
    names=("range_low", "range_high", "g_e", "g_de", "d_f1", "d_f2", "force_scale"),
    lower=(0.2, 1.0, 1e3, 50.0, 2e-4, 1e-6, 0.1),
    upper=(1.0, 3.0, 1e5, 5e3, 2e-2, 1e-4, 10.0),
    log=(False, False, True, True, True, True, True),
    units=("-", "-", "1/m", "s/m", "1/N", "s/N", "-"),
    meanings=("K_min = range_low x tuned PID gain", "K_max = range_high x tuned PID gain",
              "position-error input gain", "position-error-rate input gain",
              "force-error input gain D_f1", "force-error-rate input gain D_f2",
              "factor on all force-gain ranges"))
"""The intelligent strategy's fuzzy design variables (names, bounds, scale, units, meaning);
its tuning problem adds :func:`trajectory_space`."""


@dataclasses.dataclass(frozen=True)
class Problem:
    """One tuning problem.

    Attributes
    ----------
    name : str
        ``"pid"``, ``"classical"`` or ``"intelligent"``.
    space : SearchSpace
        The box searched.
    build : callable
        Search-space position -> Strategy.
    feasible : callable
        Position -> bool (the robustness constraint, module docstring).
    start : Strategy
        The starting point reported beside the optimum.
    constraint : str
        Statement of the constraint (enters the checkpoint fingerprint).
    x_start : ndarray or None
        The starting point in search coordinates (``build(x_start)`` is ``start`` up to
        the round-off of ``10**log10``), or None where the start is no point of the
        space; :func:`hasctl.tuning.run.tune` keeps it when the swarm finds nothing
        better.
    """

    name: str
    space: SearchSpace
    build: Callable
    feasible: Callable
    start: Strategy
    constraint: str = "linear closed-loop stability"
    x_start: np.ndarray | None = None


def pid_strategy(gains: GainSet) -> Strategy:
    """The ``pid`` baseline strategy with the given gains.

    Parameters
    ----------
    gains : GainSet
        PID gains [A/m, ... as ``hasctl.controllers.gains``].

    Returns
    -------
    Strategy
    """
    return structure("pid").replace(gains=gains)


def intelligent_strategy(x: ArrayLike, pid_gains: GainSet) -> Strategy:
    """The ``intelligent`` strategy at a point of :data:`INTELLIGENT_SPACE`.

    Parameters
    ----------
    x : array_like, shape (7,)
        Physical values ``range_low [-], range_high [-], g_e [1/m], g_de [s/m],
        d_f1 [1/N], d_f2 [s/N], force_scale [-]``.
    pid_gains : GainSet
        Centre gains of the scheduled ranges (the tuned PID gains).

    Returns
    -------
    Strategy
        ``intelligent`` with ``gains = pid_gains`` (used by the ablations without
        fuzzy scheduling), ranges ``(range_low K, range_high K)`` (paper Eq. 21),
        scaled fuzzy inputs and force ranges.
    """
    lo, hi, g_e, g_de, d_f1, d_f2, fs = (float(v) for v in np.asarray(x, dtype=float))
    base = structure("intelligent")
    f0 = base.force
    force = ForceLoopParams(d_f1=d_f1, d_f2=d_f2, omega_d=f0.omega_d,
                            **{k: (fs * getattr(f0, k)[0], fs * getattr(f0, k)[1])
                               for k in ("sha_kp", "sha_ki", "sha_kd", "ema_kp", "ema_ki",
                                         "ema_kd")})
    return base.replace(gains=pid_gains, ranges=ranges_around(pid_gains, lo, hi),
                        scaling=PositionScaling(g_e=g_e, g_de=g_de), force=force)
