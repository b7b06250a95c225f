"""The tuning problems: what is searched, how a point becomes a strategy, what is feasible.

The three strategies of the fair comparison are tuned by the same optimiser on the
same cost with the same budget (:mod:`hasctl.tuning.run`); this module defines
their search spaces (:class:`~hasctl.tuning.space.SearchSpace`) and constraints:

- ``"pid"``: kp, ki, kd of both loops (omega_d fixed), log10 box
  ``[g/PID_FACTOR, g*PID_FACTOR]`` around :data:`HAND_TUNED`;
- ``"classical"`` (the ``pid+traj+ff`` structure: trajectory generator,
  feed-forward, fixed PIDs): the same six PID gains in the same box, plus
  ``omega_tr`` in ``[OMEGA_TR_LOW, omega_max]`` (log10) and ``zeta_tr`` in
  :data:`ZETA_TR_BOUNDS` (linear);
- ``"intelligent"``: K_min/K_max factors around the *tuned* PID gains, the
  position schedulers' input gains ``g_e``, ``g_de``, the force schedulers'
  ``D_f1``, ``D_f2`` and a common factor on the force-gain ranges
  (:data:`INTELLIGENT_SPACE`), plus ``omega_tr`` and ``zeta_tr`` as for classical.

``omega_max`` is :func:`hasctl.analysis.trajectory_bound.omega_tr_bound` of the design
model (the plant parameters of the tuning) at the lowest damping of the box, on the
evaluation step (:func:`omega_tr_max`; 22.3 rad/s for Table 5, set by the
feed-forward's current limit), computed when the problem is built.

Constraint (one robustness standard for all three, before simulation): a candidate is
feasible only if :func:`hasctl.analysis.frozen.is_robust` holds: every loop broken at
``u_sv`` and at ``u_m`` is stable with GM >= 6 dB and PM >= 45 deg (configurable,
:class:`hasctl.tuning.settings.TuneSettings`) at every frozen gain set the strategy
can reach (one set for fixed gains; the scheduler's corners, centre and
:data:`N_INTERIOR` interior points for the intelligent strategy). The cheap check runs
first: the linear coupled closed loop with both PID loops closed
(:func:`closed_loop_stable`; for the intelligent strategy at the four corners of the
ranges). An infeasible candidate is rejected by the optimiser's ``constraint``
(never simulated, cost +inf, counted as ``n_rejected``), the one mechanism.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..analysis.frozen import is_robust
from ..analysis.loop_stability import (  # noqa: F401
    closed_loop_stable,
    closed_loop_stable_poles,
    corner_gains,
)
from ..analysis.requirements import DEFAULT_REQUIREMENTS
from ..controllers.gains import HAND_TUNED, GainSet
from ..controllers.ranges import ranges_around
from ..controllers.strategies import Strategy, structure
from ..controllers.trajectory import OMEGA_TR, ZETA_TR, TrajectoryParams
from ..errors import ParameterError
from ..parameters import TABLE5
from .search import (  # noqa: F401  (their old path)
    INTELLIGENT_SPACE,
    PID_FACTOR,
    PID_SPACE,
    Problem,
    intelligent_strategy,
    pid_strategy,
)
from .space import SearchSpace

if TYPE_CHECKING:
    from collections.abc import Callable

    import control

    from ..analysis.requirements import Requirements
    from ..parameters import HASParameters

__all__ = ["PID_FACTOR", "PID_SPACE", "INTELLIGENT_SPACE", "OMEGA_TR_LOW", "ZETA_TR_BOUNDS",
           "N_INTERIOR", "Problem", "pid_problem", "classical_problem",
           "intelligent_problem", "make_problem", "pid_strategy", "classical_strategy",
           "intelligent_strategy", "trajectory_space", "omega_tr_max", "closed_loop_stable",
           "closed_loop_stable_poles", "corner_gains", "robust_feasible"]

OMEGA_TR_LOW = 5.0
"""Lower bound of the trajectory's natural frequency omega_tr [rad/s]."""

ZETA_TR_BOUNDS = (0.7, 1.3)
"""Bounds of the trajectory's damping zeta_tr [-]."""

N_INTERIOR = 16
"""Interior points of the reachable gain sets in the constraint [-]: the default of
:func:`hasctl.analysis.frozen.robustness`, so the constraint and the reported worst-case
margins check the same sets."""


def classical_strategy(gains: GainSet, omega: float, zeta: float) -> Strategy:
    """The ``classical`` strategy: trajectory + feed-forward + fixed PIDs (``pid+traj+ff``).

    Parameters
    ----------
    gains : GainSet
        PID gains [A/m, ... as ``hasctl.controllers.gains``].
    omega : float
        Trajectory natural frequency omega_tr [rad/s].
    zeta : float
        Trajectory damping zeta_tr [-].

    Returns
    -------
    Strategy
        Named ``"classical"``; no fuzzy scheduling, no force loop.
    """
    return structure("pid+traj+ff").replace(
        name="classical", gains=gains,
        trajectory_params=TrajectoryParams(omega=float(omega), zeta=float(zeta)))


def omega_tr_max(params: HASParameters = TABLE5, gains: GainSet = HAND_TUNED,
                 zeta: float = ZETA_TR_BOUNDS[0]) -> float:
    """Upper bound of omega_tr in the search: the largest omega_tr both actuators can follow.

    Parameters
    ----------
    params : HASParameters
        The design model's parameters (SI; default Table 5).
    gains : GainSet
        PID gains of the bandwidth bound [A/m, V/m, ...].
    zeta : float
        Lowest damping of the box [-].

    Returns
    -------
    float
        ``omega_tr_bound(DesignModel(params), gains, SCENARIOS["step"], zeta)
        ["omega_max_rad_s"]`` [rad/s].
    """
    return _omega_tr_max(params, gains, float(zeta))


@functools.cache
def _omega_tr_max(params, gains, zeta):
    from ..analysis.trajectory_bound import omega_tr_bound
    from ..controllers.design import DesignModel
    from ..simulation.scenarios import get_scenario
    return float(omega_tr_bound(DesignModel(params), gains, get_scenario("step"),
                                zeta)["omega_max_rad_s"])


def trajectory_space(omega_max: float) -> SearchSpace:
    """The trajectory's design variables: omega_tr (log10) and zeta_tr (linear).

    Parameters
    ----------
    omega_max : float
        Upper bound of omega_tr [rad/s] (:func:`omega_tr_max`), > :data:`OMEGA_TR_LOW`.

    Returns
    -------
    SearchSpace
        ``omega_tr`` in ``[5, omega_max]`` rad/s, ``zeta_tr`` in ``[0.7, 1.3]``.
    """
    w = float(omega_max)
    if not w > OMEGA_TR_LOW:
        raise ParameterError(f"omega_tr upper bound = {w:g} rad/s; allowed > {OMEGA_TR_LOW:g} "
                             "rad/s (the trajectory bound of the design model is too low)")
    return SearchSpace(("omega_tr", "zeta_tr"), (OMEGA_TR_LOW, ZETA_TR_BOUNDS[0]),
                       (w, ZETA_TR_BOUNDS[1]), (True, False), ("rad/s", "-"),
                       ("trajectory natural frequency omega_tr", "trajectory damping zeta_tr"))


def _join(a: SearchSpace, b: SearchSpace) -> SearchSpace:
    return SearchSpace(a.names + b.names, a.lower + b.lower, a.upper + b.upper, a.log + b.log,
                       a.units + b.units, a.meanings + b.meanings)


def robust_feasible(strategy: Strategy, lin: control.StateSpace, params: HASParameters,
                    requirements: Requirements | None = None, n_interior: int = N_INTERIOR) -> bool:
    """The constraint: cheap stability first, then the margins at every reachable set.

    Parameters
    ----------
    strategy : Strategy
        Candidate (gains [A/m, V/m, ...], ranges, force ranges).
    lin : control.StateSpace
        Coupled linear plant (SI).
    params : HASParameters
        Its parameters.
    requirements : Requirements, optional
        GM [dB] and PM [deg] limits (default 6 dB, 45 deg).
    n_interior : int
        Interior points of a scheduled strategy's reachable sets.

    Returns
    -------
    bool
        :func:`hasctl.analysis.frozen.is_robust` on the loop the requirements name
        (``sample_time_s``: the discrete-time loop as implemented, by default); for the
        continuous standard (``sample_time_s = None``) :func:`closed_loop_stable` at the
        fixed gains (or the four range corners) first, a cheap filter of the same test.
    """
    req = DEFAULT_REQUIREMENTS if requirements is None else requirements
    if req.sample_time_s is None:
        cheap = corner_gains(strategy) if strategy.fuzzy else [strategy.gains]
        if not all(closed_loop_stable(lin, g) for g in cheap):
            return False
    return is_robust(strategy, lin, params, req, n_interior=n_interior)


def _constraint_text(req):
    where = ("continuous-time loop" if req.sample_time_s is None else
             f"discrete-time loop at dt = {req.sample_time_s:g} s")
    return (f"is_robust: stable, GM >= {req.gain_margin_db:g} dB, PM >= "
            f"{req.phase_margin_deg:g} deg at u_sv and u_m ({where}), every reachable "
            f"frozen gain set (n_interior = {N_INTERIOR})")


def _robust_problem(name: str, space: SearchSpace, build: Callable[[Any], Strategy],
                    lin: control.StateSpace, params: HASParameters,
                    requirements: Requirements | None, start: Strategy, x_start: Any
                    ) -> Problem:
    """The :class:`Problem` of ``build`` on ``space`` under :func:`robust_feasible` (the
    requirements' margins on ``lin``, default 6 dB / 45 deg), starting at ``start``."""
    req = DEFAULT_REQUIREMENTS if requirements is None else requirements

    def feasible(x):
        return robust_feasible(build(x), lin, params, req)

    return Problem(name, space, build, feasible, start, _constraint_text(req), x_start)


def _with_trajectory(inner: SearchSpace, params: HASParameters, omega_max: float | None
                     ) -> tuple[SearchSpace, float]:
    """``inner`` followed by the trajectory's omega_tr and zeta_tr, and the omega_tr bound
    [rad/s] (default :func:`omega_tr_max` of ``params``)."""
    w_max = omega_tr_max(params) if omega_max is None else float(omega_max)
    return _join(inner, trajectory_space(w_max)), w_max


def pid_problem(lin: control.StateSpace, params: HASParameters = TABLE5,
                requirements: Requirements | None = None) -> Problem:
    """The PID baseline's tuning problem on the linear plant ``lin``.

    Parameters
    ----------
    lin : control.StateSpace
        Coupled linear plant (SI units).
    params : HASParameters
        Its parameters (the robustness constraint; default Table 5).
    requirements : Requirements, optional
        GM [dB] / PM [deg] of the constraint (default 6 dB, 45 deg).

    Returns
    -------
    Problem
    """
    space = PID_SPACE

    def build(x):
        return pid_strategy(space.to_gains(x, name="pso-tuned", source="hasctl tune"))

    return _robust_problem("pid", space, build, lin, params, requirements,
                           pid_strategy(HAND_TUNED), space.from_gains(HAND_TUNED))


def classical_problem(lin: control.StateSpace, params: HASParameters = TABLE5,
                      requirements: Requirements | None = None, omega_max: float | None = None
                     ) -> Problem:
    """The classical strategy's tuning problem: six PID gains + omega_tr, zeta_tr.

    Parameters
    ----------
    lin : control.StateSpace
        Coupled linear plant (SI units).
    params : HASParameters
        Its parameters (design model of the omega_tr bound and of the constraint).
    requirements : Requirements, optional
        GM [dB] / PM [deg] of the constraint (default 6 dB, 45 deg).
    omega_max : float, optional
        Upper omega_tr bound [rad/s] (default :func:`omega_tr_max` of ``params``).

    Returns
    -------
    Problem
    """
    space, w_max = _with_trajectory(PID_SPACE, params, omega_max)
    k = PID_SPACE.dim

    def build(x):
        x = np.asarray(x, dtype=float)
        omega, zeta = space.to_physical(x)[k:]
        return classical_strategy(PID_SPACE.to_gains(x[:k], name="pso-tuned",
                                                     source="hasctl tune"), omega, zeta)

    start = classical_strategy(HAND_TUNED, min(OMEGA_TR, w_max), ZETA_TR)
    x_start = np.r_[PID_SPACE.from_gains(HAND_TUNED), math.log10(min(OMEGA_TR, w_max)),
                    ZETA_TR]
    return _robust_problem("classical", space, build, lin, params, requirements, start,
                           x_start)


def intelligent_problem(lin: control.StateSpace, pid_gains: GainSet, params: HASParameters = TABLE5,
                        requirements: Requirements | None = None, omega_max: float | None = None
                       ) -> Problem:
    """The intelligent strategy's tuning problem, ranges centred on ``pid_gains``.

    Parameters
    ----------
    lin : control.StateSpace
        Coupled linear plant (SI units).
    pid_gains : GainSet
        Centre of the scheduled ranges (the tuned PID gains) [A/m, V/m, ...].
    params : HASParameters
        Its parameters (design model of the omega_tr bound and of the constraint).
    requirements : Requirements, optional
        GM [dB] / PM [deg] of the constraint (default 6 dB, 45 deg).
    omega_max : float, optional
        Upper omega_tr bound [rad/s] (default :func:`omega_tr_max` of ``params``).

    Returns
    -------
    Problem
    """
    space, w_max = _with_trajectory(INTELLIGENT_SPACE, params, omega_max)
    k = INTELLIGENT_SPACE.dim

    def build(x):
        phys = space.to_physical(x)
        return intelligent_strategy(phys[:k], pid_gains).replace(
            trajectory_params=TrajectoryParams(omega=float(phys[k]), zeta=float(phys[k + 1])))

    start = structure("intelligent").replace(
        gains=pid_gains, ranges=ranges_around(pid_gains, 0.5, 1.5),
        trajectory_params=TrajectoryParams(omega=min(OMEGA_TR, w_max), zeta=ZETA_TR))
    # the same point in search coordinates: ranges 0.5-1.5, the structure's scheduler
    # input gains and force-loop settings (force_scale 1), the start's trajectory
    sc, f0 = start.scaling, start.force
    x_start = np.r_[0.5, 1.5, np.log10([sc.g_e, sc.g_de, f0.d_f1, f0.d_f2, 1.0]),
                    math.log10(min(OMEGA_TR, w_max)), ZETA_TR]
    return _robust_problem("intelligent", space, build, lin, params, requirements, start,
                           x_start)


def make_problem(strategy: str, lin: control.StateSpace, params: HASParameters = TABLE5,
                 requirements: Requirements | None = None, pid_gains: GainSet | None = None,
                 protocol: str = "fair") -> Problem:
    """The tuning problem of one strategy of the fair comparison (or of the step-only one).

    Parameters
    ----------
    strategy : {"pid", "classical", "intelligent"}
        What is tuned.
    lin : control.StateSpace
        Coupled linear plant (SI units).
    params : HASParameters
        Its parameters.
    requirements : Requirements, optional
        GM [dB] / PM [deg] of the constraint (default 6 dB, 45 deg).
    pid_gains : GainSet, optional
        Centre gains of the intelligent ranges [A/m, V/m, ...] (required for
        ``"intelligent"``).
    protocol : {"fair", "step-only"}
        ``"step-only"``: :func:`hasctl.tuning.step_only.step_only_problem` (no trajectory
        variables, stability constraint only).

    Returns
    -------
    Problem
    """
    if protocol == "step-only":
        from .step_only import step_only_problem
        return step_only_problem(strategy, lin, pid_gains)
    if protocol != "fair":
        raise ParameterError(f"tuning protocol '{protocol}' is not allowed; allowed: fair, "
                             "step-only")
    if strategy == "pid":
        return pid_problem(lin, params, requirements)
    if strategy == "classical":
        return classical_problem(lin, params, requirements)
    if strategy == "intelligent":
        if pid_gains is None:
            raise ParameterError("make_problem('intelligent'): pid_gains (the centre of the "
                                 "ranges [A/m, V/m, ...]) is required")
        return intelligent_problem(lin, pid_gains, params, requirements)
    raise ParameterError(f"tuning strategy '{strategy}' is unknown; allowed: pid, classical, "
                         "intelligent")
