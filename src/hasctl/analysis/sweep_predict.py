"""The sine-stream sweep's linear prediction: the loop as implemented, and its margins.

The prediction is the loop as implemented: the plant discretised with a zero-order
hold at the loop rate (:func:`hasctl.analysis.loop.zoh`) and each PID as the kernel
computes it, ``C(z) = k_p + k_i T/(z - 1) + k_d b (z - 1)/(z - a)``
(:func:`hasctl.controllers.gains.discrete_pid_response`: forward-Euler integral updated
after the output, Tustin derivative filter), no extra computation delay (the command of
sample k is computed from the measurement of sample k). The continuous prediction uses
``C(s)`` and ``P(s)``. Every loop here is the one assembler's
(:func:`hasctl.analysis.loop.frozen_loop`, :func:`~hasctl.analysis.loop.command_loop`);
the tests compare them with independent transfer-function and ``control.interconnect``
assemblies. Re-exported by :mod:`hasctl.analysis.sweep`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from ..parameters import TABLE5

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..controllers.gains import GainSet, PIDGains
    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions
    from .margins import LoopMargins

__all__ = ["discrete_pid_response", "loop_response", "strategy_loop_response",
           "command_response_linear", "nyquist_grid", "discrete_margins",
           "discrete_closed_loop_poles"]


def discrete_pid_response(g: PIDGains, w: ArrayLike, dt: float) -> np.ndarray:
    """``C(e^{j w T})`` of the PID as the kernel implements it [A/m or V/m].

    Parameters
    ----------
    g : PIDGains
        Gains (kp, ki, kd, omega_d [rad/s]).
    w : array_like
        Frequencies [rad/s].
    dt : float
        Sample period [s].

    Returns
    -------
    ndarray of complex
    """
    from ..controllers.gains import discrete_pid_response as response
    return response(g.kp, g.ki, g.kd, g.omega_d, dt, w)


def _linear(params, options):
    """The coupled linear plant (:meth:`hasctl.plant.Plant.linear`) of ``params``, ``options``."""
    from ..plant import Plant
    from ..plant.options import PlantOptions
    return Plant(params, PlantOptions() if options is None else options).linear()


def loop_response(loop: str, w: ArrayLike, gains: GainSet, params: HASParameters = TABLE5,
                  options: PlantOptions | None = None, dt: float | None = None) -> np.ndarray:
    """The loop broken at one plant input with the other loop closed, ``L = C P_eff``.

    Parameters
    ----------
    loop : {"sha", "ema"}
        Break point (``u_sv`` [A] or ``u_m`` [V]).
    w : array_like
        Frequencies [rad/s].
    gains : GainSet
        PID gains.
    params : HASParameters
        Plant parameters (SI).
    options : PlantOptions, optional
        Plant options (default ``PlantOptions()``).
    dt : float, optional
        Sample period [s]: the discrete-time loop as implemented; None: continuous.

    Returns
    -------
    ndarray of complex
        ``L`` [-] (negative-feedback convention, ``S = 1/(1 + L)``).
    """
    if loop not in ("sha", "ema"):
        raise ParameterError(f"loop = {loop!r} is not allowed; allowed: 'sha', 'ema'")
    from .loop import FrozenGains, frozen_loop, loop_frequency_function
    A, b, c, d, _ = frozen_loop(_linear(params, options), params, FrozenGains(gains, None, "pid"),
                                loop, dt)
    return loop_frequency_function(A, b, c, d, dt)(np.asarray(w, dtype=float))


def strategy_loop_response(loop: str, w: ArrayLike, strategy: Strategy,
                           params: HASParameters = TABLE5, options: PlantOptions | None = None,
                           dt: float | None = None) -> np.ndarray:
    """The loop of a fixed-gain strategy broken at one plant input, force loops included.

    The frozen loop of :func:`hasctl.analysis.frozen.frozen_loop` (the other position
    loop and, when on, both force loops closed); for a ``pid`` strategy the same response
    as :func:`loop_response`, which assembles it independently from transfer functions.

    Parameters
    ----------
    loop : {"sha", "ema"}
        Break point.
    w : array_like
        Frequencies [rad/s].
    strategy : Strategy
        A strategy that does not schedule (``strategy.fuzzy`` False).
    params : HASParameters
        Plant (SI).
    options : PlantOptions, optional
        Plant options.
    dt : float, optional
        Sample period [s] (the discrete-time loop as implemented); None: continuous.

    Returns
    -------
    ndarray of complex
        ``L`` [-] (negative-feedback convention).
    """
    from ..plant import Plant
    from ..plant.options import PlantOptions
    from .frozen import frozen_gains
    from .loop import frozen_loop, loop_frequency_function
    if strategy.fuzzy:
        raise ParameterError(f"strategy {strategy.name!r} schedules its gains: it has no "
                             "single loop; allowed a fixed-gain strategy")
    lin = Plant(params, PlantOptions() if options is None else options).linear()
    A, b, c, d, _ = frozen_loop(lin, params, frozen_gains(strategy), loop, dt)
    return loop_frequency_function(A, b, c, d, dt)(np.asarray(w, dtype=float))


def command_response_linear(w: ArrayLike, gains: GainSet, params: HASParameters = TABLE5,
                            options: PlantOptions | None = None, dt: float | None = None
                           ) -> np.ndarray:
    """``theta_c / theta_ref`` of the pid loops (both fed the same reference) [-].

    Parameters
    ----------
    w, gains, params, options, dt
        Frequencies [rad/s], PID gains, plant (SI), plant options, sample period [s]
        (discrete loop as implemented; None: continuous), as :func:`loop_response`.

    Returns
    -------
    ndarray of complex
    """
    from .loop import FrozenGains, command_loop, loop_frequency_function
    A, b, c, d = command_loop(_linear(params, options), params, FrozenGains(gains, None, "pid"),
                              "x_c", dt)
    return loop_frequency_function(A, b, c, d, dt)(np.asarray(w, dtype=float))


def nyquist_grid(dt: float, n: int) -> np.ndarray:
    """Log grid from 0.01 rad/s to just below the Nyquist frequency ``pi/dt`` [rad/s].

    Parameters
    ----------
    dt : float
        Sample period [s].
    n : int
        Points [-].

    Returns
    -------
    ndarray
    """
    from .loop import MARGIN_GRID_NYQUIST_FRACTION
    return np.geomspace(1e-2, MARGIN_GRID_NYQUIST_FRACTION * np.pi / dt, n)


def discrete_margins(loop: str, gains: GainSet, params: HASParameters = TABLE5,
                     options: PlantOptions | None = None, dt: float = 1e-4, quick: bool = False
                    ) -> LoopMargins:
    """Margins of the discrete-time loop as implemented (module docstring).

    Parameters
    ----------
    loop : {"sha", "ema"}
        Break point.
    gains : GainSet
        PID gains.
    params : HASParameters
        Plant (SI).
    options : PlantOptions, optional
        Plant options.
    dt : float
        Sample period [s]; the search grid stops below the Nyquist frequency ``pi/dt``
        (the discrete response repeats beyond it).
    quick : bool
        Coarser grid.

    Returns
    -------
    LoopMargins
        GM [dB], PM [deg], crossovers [rad/s], delay margin [s], Ms [-].
    """
    from .margins import N_FULL, N_QUICK, margins_from_response
    w = nyquist_grid(dt, N_QUICK if quick else N_FULL)
    z = discrete_closed_loop_poles(gains, params, options, dt)
    return margins_from_response(
        lambda x: loop_response(loop, x, gains, params, options, dt=dt), w,
        name=f"{loop} (discrete, dt = {dt:g} s)", poles=np.log(z.astype(complex)) / dt,
        gains=getattr(gains, loop).to_dict())


def discrete_closed_loop_poles(gains: GainSet, params: HASParameters = TABLE5,
                               options: PlantOptions | None = None, dt: float = 1e-4) -> np.ndarray:
    """Poles ``z`` of the discrete-time loop as implemented, both PIDs closed.

    Parameters
    ----------
    gains, params, options, dt
        PID gains, plant (SI), plant options and sample period [s], as
        :func:`discrete_margins` takes them.

    Returns
    -------
    ndarray of complex
        Eigenvalues of the closed loop's transition matrix [-] (stable: ``|z| < 1``;
        ``log(z)/dt`` is the equivalent continuous pole [rad/s]).

    Notes
    -----
    The closed-loop transition matrix of :func:`hasctl.analysis.loop.frozen_loop` with
    ``dt``: plant ``x' = A_d x + B_d u`` (zero-order hold), each PID as the kernel runs it
    (:func:`~hasctl.controllers.gains.discrete_pid_matrices`), ``e = -x`` (zero reference).
    """
    from .loop import FrozenGains, frozen_loop
    *_, A_cl = frozen_loop(_linear(params, options), params, FrozenGains(gains, None, "pid"),
                           "sha", dt)
    return np.linalg.eigvals(A_cl)
