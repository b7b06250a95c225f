"""Discrete parallel PID with filtered derivative and conditional integration.

The controllers run at the fixed sample period ``dt`` of the flight-control
computer. Each PID is state-explicit: its state is ``[I, e_prev, d]`` (three entries
of the controller state vector, :mod:`.layout`) with

- ``I`` the integral term [controller output units], advanced by forward
  Euler *after* the output of the sample is formed, ``I += K_i e dt``
  (integrating the product ``K_i e`` keeps gain scheduling bumpless);
- ``e_prev`` the previous error;
- ``d`` the filtered error rate [error units/s], the Tustin (bilinear)
  discretisation of ``omega_d s / (s + omega_d)``::

      d_k = a d_{k-1} + b (e_k - e_{k-1}),
      a = (2 - omega_d dt)/(2 + omega_d dt),  b = 2 omega_d/(2 + omega_d dt)

  Tustin maps the stable filter pole to a stable discrete pole for every
  ``dt`` and keeps its DC gain exact.

The output is ``u = K_p e + I + K_d d`` (paper Eq. 20 with the gains of the
sample). Anti-windup is conditional integration: when the actuator command of
the sample exceeds its limit and the error would drive it further out, the
integrator is held and a flag is returned; the limit itself is applied by the
plant (whose limit flags are logged), never silently by the controller.

The functions take and return scalars: the compiled step keeps its state in local
variables within a sample (no array arguments, so no call overhead in the 10 kHz loop).
"""

from __future__ import annotations

from ..._jit import njit

__all__ = ["tustin_coefficients", "filtered_rate", "pid_output", "pid_integrate"]


@njit
def tustin_coefficients(omega_d: float, dt: float) -> tuple[float, float]:
    """Coefficients ``(a, b)`` of the Tustin derivative filter ``omega_d s/(s + omega_d)``.

    Parameters
    ----------
    omega_d : float
        Filter corner [rad/s].
    dt : float
        Sample period [s].

    Returns
    -------
    tuple of float
        ``a`` [-] and ``b`` [1/s].
    """
    den = 2.0 + omega_d * dt
    return (2.0 - omega_d * dt) / den, 2.0 * omega_d / den


@njit
def filtered_rate(d_prev: float, e: float, e_prev: float, a: float, b: float) -> float:
    """The filtered error rate of this sample: ``d = a d_prev + b (e - e_prev)``.

    Parameters
    ----------
    d_prev : float
        Filtered rate of the previous sample [error units/s].
    e, e_prev : float
        Error of this and of the previous sample.
    a, b : float
        Tustin coefficients (:func:`tustin_coefficients`) [-], [1/s].

    Returns
    -------
    float
        Filtered error rate [error units/s].
    """
    return a * d_prev + b * (e - e_prev)


@njit
def pid_output(e: float, integral: float, d: float, kp: float, kd: float) -> float:
    """PID output ``K_p e + I + K_d d`` for this sample (paper Eq. 20).

    Parameters
    ----------
    e : float
        Error.
    integral : float
        Integral term ``I`` [A or V].
    d : float
        Filtered error rate of this sample.
    kp, kd : float
        Proportional and derivative gains of this sample.

    Returns
    -------
    float
        Controller output [A or V].
    """
    return kp * e + integral + kd * d


@njit
def pid_integrate(integral: float, e: float, ki: float, dt: float, u_total: float,
                  u_max: float, limits_on: bool) -> tuple[float, bool]:
    """Advance the integral unless the command is saturated in the error's direction.

    Parameters
    ----------
    integral : float
        Integral term ``I`` [A or V].
    e : float
        Error of this sample.
    ki : float
        Integral gain of this sample.
    dt : float
        Sample period [s].
    u_total : float
        Total actuator command of this sample [A or V].
    u_max : float
        Actuator command limit [A or V].
    limits_on : bool
        Whether the (design model's) limits are enabled (no anti-windup otherwise).

    Returns
    -------
    (float, bool)
        The new integral term and whether it was held (anti-windup active).
    """
    inc = ki * e * dt
    if limits_on and abs(u_total) >= u_max and inc * u_total > 0.0:
        return integral, True
    return integral + inc, False
