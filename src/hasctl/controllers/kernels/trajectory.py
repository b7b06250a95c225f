"""Compiled trajectory generator (paper Eq. 17; parameters and the derivation of the
jerk in :mod:`hasctl.controllers.trajectory`)."""

from __future__ import annotations

import math

import numpy as np

from ..._jit import njit

__all__ = ["trajectory_gains", "trajectory_derivs", "sample_jerk", "trajectory_step",
           "generate"]


@njit
def trajectory_gains(omega: float, zeta: float) -> tuple[float, float]:
    """The generator's gains ``(omega / (2 zeta), 2 zeta omega)`` [1/s, rad/s].

    Packed once per run (:func:`hasctl.controllers.kernels.layout.pack_controller`), so
    that no sample divides; the same floating-point values as written out in Eq. 17.
    """
    return omega / (2.0 * zeta), 2.0 * zeta * omega


@njit
def trajectory_derivs(x_tr: float, v_tr: float, x_r: float, omega: float, zeta: float,
                      v_max: float, a_max: float, r_rate: float = 0.0) -> tuple[float, float]:
    """Acceleration and jerk of the generator at state ``(x_tr, v_tr)`` (Eq. 17).

    Parameters
    ----------
    x_tr, v_tr : float
        Generator position [m] and velocity [m/s].
    x_r : float
        Command [m], held constant over the sample.
    r_rate : float
        Command rate [m/s] used in the jerk (module docstring); 0 inside a sample.
    omega, zeta : float
        omega_tr [rad/s], zeta_tr [-].
    v_max, a_max : float
        Velocity [m/s] and acceleration [m/s^2] limits.

    Returns
    -------
    a_tr : float
        Acceleration [m/s^2].
    j_tr : float
        Analytic jerk da_tr/dt [m/s^3].
    """
    kv, ka = trajectory_gains(omega, zeta)
    return _derivs(x_tr, v_tr, x_r, kv, ka, v_max, a_max, r_rate)


@njit
def _derivs(x_tr, v_tr, x_r, kv, ka, v_max, a_max, r_rate):
    # trajectory_derivs with its gains kv = omega / (2 zeta), ka = 2 zeta omega
    v_lin = kv * (x_r - x_tr)
    v_sat = abs(v_lin) > v_max
    v_cmd = math.copysign(v_max, v_lin) if v_sat else v_lin
    a_lin = ka * (v_cmd - v_tr)
    if abs(a_lin) > a_max:
        return math.copysign(a_max, a_lin), 0.0
    dv_cmd = 0.0 if v_sat else kv * (r_rate - v_tr)
    return a_lin, ka * (dv_cmd - a_lin)


@njit(inline="always")
def sample_jerk(x_tr: float, v_tr: float, x_r: float, x_r_prev: float, dt: float, kv: float,
                ka: float, vm: float, am: float) -> tuple[float, float]:
    """Acceleration and sample-averaged jerk at a controller sample.

    Parameters
    ----------
    x_tr, v_tr : float
        Generator state [m, m/s].
    x_r, x_r_prev : float
        Command of this and of the previous sample [m].
    dt : float
        Sample period [s].
    kv, ka : float
        Gains :func:`trajectory_gains` [1/s, rad/s].
    vm, am : float
        Velocity [m/s] and acceleration [m/s^2] limits.

    Returns
    -------
    a_tr : float
        Acceleration after the command update [m/s^2].
    j_tr : float
        Analytic jerk plus the acceleration jump of the update over ``dt`` [m/s^3].
    """
    a, j = _derivs(x_tr, v_tr, x_r, kv, ka, vm, am, 0.0)
    a_old, _ = _derivs(x_tr, v_tr, x_r_prev, kv, ka, vm, am, 0.0)
    return a, j + (a - a_old) / dt


@njit(inline="always")
def trajectory_step(x0: float, v0: float, x_r: float, dt: float, dt6: float, kv: float,
                    ka: float, vm: float, am: float) -> tuple[float, float]:
    """The generator's state one sample later (classical RK4).

    Parameters
    ----------
    x0, v0 : float
        ``x_tr [m], v_tr [m/s]`` at the sample.
    x_r : float
        Command [m] held over the sample.
    dt, dt6 : float
        Sample period and ``dt / 6`` [s].
    kv, ka, vm, am : float
        Gains [1/s, rad/s] and limits [m/s, m/s^2], as for :func:`sample_jerk`.

    Returns
    -------
    (float, float)
        ``x_tr, v_tr`` at the next sample [m, m/s].
    """
    a1, _ = _derivs(x0, v0, x_r, kv, ka, vm, am, 0.0)
    a2, _ = _derivs(x0 + 0.5 * dt * v0, v0 + 0.5 * dt * a1, x_r, kv, ka, vm, am, 0.0)
    v2 = v0 + 0.5 * dt * a1
    a3, _ = _derivs(x0 + 0.5 * dt * v2, v0 + 0.5 * dt * a2, x_r, kv, ka, vm, am, 0.0)
    v3 = v0 + 0.5 * dt * a2
    a4, _ = _derivs(x0 + dt * v3, v0 + dt * a3, x_r, kv, ka, vm, am, 0.0)
    v4 = v0 + dt * a3
    return (x0 + dt6 * (v0 + 2.0 * v2 + 2.0 * v3 + v4),
            v0 + dt6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4))


@njit
def generate(x_r: np.ndarray, dt: float, tp: np.ndarray) -> np.ndarray:
    """Run the generator over ``x_r`` [m]: rows ``x_tr, v_tr, a_tr, j_tr`` [SI] per sample;
    ``tp = [omega, zeta, v_max, a_max]`` (:meth:`TrajectoryParams.as_array`)."""
    n = x_r.shape[0]
    out = np.empty((n, 4))
    kv, ka = trajectory_gains(tp[0], tp[1])
    vm, am = tp[2], tp[3]
    dt6 = dt / 6.0
    xt = 0.0
    vt = 0.0
    prev = 0.0
    for k in range(n):
        a, j = sample_jerk(xt, vt, x_r[k], prev, dt, kv, ka, vm, am)
        prev = x_r[k]
        out[k, 0] = xt
        out[k, 1] = vt
        out[k, 2] = a
        out[k, 3] = j
        xt, vt = trajectory_step(xt, vt, x_r[k], dt, dt6, kv, ka, vm, am)
    return out
