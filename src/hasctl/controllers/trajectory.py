"""Trajectory generator of the intelligent controller (paper Eq. 17, Figure 3).

A second-order filter of the command ``x_r`` [m] (actuator linear units,
``x_r = r_c theta_ref``) with a velocity and an acceleration limit, written as
a cascade so that each limit acts on a physical signal::

    v_cmd = sat( omega/(2 zeta) (x_r - x_tr), v_max )          [m/s]
    a_tr  = sat( 2 zeta omega (v_cmd - v_tr),  a_max )          [m/s^2]
    dx_tr/dt = v_tr,  dv_tr/dt = a_tr

Without active limits this is exactly Eq. 17,
``a_tr = omega^2 (x_r - x_tr) - 2 zeta omega v_tr``. The jerk ``j_tr`` is the
analytic time derivative of ``a_tr`` along the generator's own state, so the
feed-forward gets x_tr''' without differencing the trajectory::

    j_tr = 0                                  if the acceleration limit is active
    j_tr = 2 zeta omega (dv_cmd/dt - a_tr)    otherwise, with
    dv_cmd/dt = 0 if the velocity limit is active, else omega/(2 zeta) (r_rate - v_tr)

The command is sampled and held: between samples ``r_rate = 0``, and at each
sample the command update makes ``a_tr`` jump (by ``omega^2 dx_r`` unsaturated,
from 0 to ``a_max`` at a large step). The jerk handed to the feed-forward is the
sample average, ``j_tr + (a_tr(x_r[k]) - a_tr(x_r[k-1]))/dt`` with both
accelerations evaluated from the generator's own law at its current state
(:func:`sample_jerk`). Leaving the jump out makes the jerk wrong by as much as
its own size on a 1 Hz sine (the EMA's ``L_m di/dt`` term then drifts the
open-loop position by ~0.2 mm per 0.1 s) and misses the current impulse an
acceleration step needs.

The generator is stepped once per controller sample with classical RK4 on its
two states (exact to O(dt^5) per step between limit switches).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit
from ..errors import check_real

__all__ = ["OMEGA_TR", "ZETA_TR", "V_MAX", "A_MAX", "TrajectoryParams",
           "trajectory_derivs", "sample_jerk", "trajectory_step", "generate_trajectory"]

OMEGA_TR = 40.0
"""Default natural frequency omega_tr [rad/s]: no faster than the hand-tuned
position loops (crossovers ~40-60 rad/s, closed-loop bandwidth higher) and more
than a decade below the 500 rad/s surface mode (docs/assumptions.md)."""
ZETA_TR = 1.0
"""Default damping zeta_tr [-]: critically damped, no overshoot."""
V_MAX = 0.12
"""Velocity limit [m/s] (paper Section 4.1)."""
A_MAX = 2.0
"""Acceleration limit [m/s^2] (paper Section 4.1, printed "m/s")."""


@dataclass(frozen=True)
class TrajectoryParams:
    """Parameters of the trajectory generator (Eq. 17).

    Attributes
    ----------
    omega : float
        Natural frequency omega_tr [rad/s], > 0.
    zeta : float
        Damping ratio zeta_tr [-], > 0.
    v_max : float
        Velocity limit [m/s], > 0.
    a_max : float
        Acceleration limit [m/s^2], > 0.
    """

    omega: float = OMEGA_TR
    zeta: float = ZETA_TR
    v_max: float = V_MAX
    a_max: float = A_MAX

    def __post_init__(self):
        for name, unit in (("omega", "rad/s"), ("zeta", "-"), ("v_max", "m/s"),
                           ("a_max", "m/s^2")):
            object.__setattr__(self, name, check_real(
                f"trajectory.{name}", getattr(self, name), unit, low=0.0))

    def to_dict(self) -> dict:
        """Return the four fields as a dict (units in the attribute docs)."""
        return {"omega": self.omega, "zeta": self.zeta, "v_max": self.v_max,
                "a_max": self.a_max}

    def as_array(self) -> np.ndarray:
        """Return ``[omega, zeta, v_max, a_max]`` for the compiled functions."""
        return np.array([self.omega, self.zeta, self.v_max, self.a_max])


@njit
def trajectory_derivs(x_tr, v_tr, x_r, omega, zeta, v_max, a_max, r_rate=0.0):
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
    v_lin = omega / (2.0 * zeta) * (x_r - x_tr)
    v_sat = abs(v_lin) > v_max
    v_cmd = math.copysign(v_max, v_lin) if v_sat else v_lin
    a_lin = 2.0 * zeta * omega * (v_cmd - v_tr)
    if abs(a_lin) > a_max:
        return math.copysign(a_max, a_lin), 0.0
    dv_cmd = 0.0 if v_sat else omega / (2.0 * zeta) * (r_rate - v_tr)
    return a_lin, 2.0 * zeta * omega * (dv_cmd - a_lin)


@njit
def sample_jerk(x_tr, v_tr, x_r, x_r_prev, dt, tp, to=0):
    """Acceleration and sample-averaged jerk at a controller sample.

    Parameters
    ----------
    x_tr, v_tr : float
        Generator state [m, m/s].
    x_r, x_r_prev : float
        Command of this and of the previous sample [m].
    dt : float
        Sample period [s].
    tp : ndarray
        ``tp[to:to+4] = [omega, zeta, v_max, a_max]``.
    to : int
        Offset of the generator parameters in ``tp``.

    Returns
    -------
    a_tr : float
        Acceleration after the command update [m/s^2].
    j_tr : float
        Analytic jerk plus the acceleration jump of the update over ``dt`` [m/s^3].
    """
    w, z, vm, am = tp[to], tp[to + 1], tp[to + 2], tp[to + 3]
    a, j = trajectory_derivs(x_tr, v_tr, x_r, w, z, vm, am)
    a_old, _ = trajectory_derivs(x_tr, v_tr, x_r_prev, w, z, vm, am)
    return a, j + (a - a_old) / dt


@njit
def trajectory_step(state, x_r, dt, tp, so=0, to=0):
    """Advance the generator by one sample with RK4, in place.

    Parameters
    ----------
    state : ndarray, shape (2,)
        ``[x_tr [m], v_tr [m/s]]``, updated in place.
    x_r : float
        Command [m] held over the sample.
    dt : float
        Sample period [s].
    tp : ndarray
        ``tp[to:to+4] = [omega [rad/s], zeta [-], v_max [m/s], a_max [m/s^2]]``.
    so, to : int
        Offsets of the state in ``state`` and of the parameters in ``tp`` (the
        compiled loop passes whole vectors instead of slices).
    """
    w, z, vm, am = tp[to], tp[to + 1], tp[to + 2], tp[to + 3]
    x0, v0 = state[so], state[so + 1]
    a1, _ = trajectory_derivs(x0, v0, x_r, w, z, vm, am)
    a2, _ = trajectory_derivs(x0 + 0.5 * dt * v0, v0 + 0.5 * dt * a1, x_r, w, z, vm, am)
    v2 = v0 + 0.5 * dt * a1
    a3, _ = trajectory_derivs(x0 + 0.5 * dt * v2, v0 + 0.5 * dt * a2, x_r, w, z, vm, am)
    v3 = v0 + 0.5 * dt * a2
    a4, _ = trajectory_derivs(x0 + dt * v3, v0 + dt * a3, x_r, w, z, vm, am)
    v4 = v0 + dt * a3
    state[so] = x0 + dt / 6.0 * (v0 + 2.0 * v2 + 2.0 * v3 + v4)
    state[so + 1] = v0 + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)


def generate_trajectory(x_r, dt: float, params: TrajectoryParams = TrajectoryParams()):
    """Run the generator over a sampled command (paper Eq. 17).

    Parameters
    ----------
    x_r : array_like, shape (n,)
        Command at the sample instants [m].
    dt : float
        Sample period [s].
    params : TrajectoryParams
        Generator parameters.

    Returns
    -------
    ndarray, shape (n, 4)
        Columns ``x_tr [m], v_tr [m/s], a_tr [m/s^2], j_tr [m/s^3]`` at each sample
        (values before the step taken at that sample).
    """
    x_r = np.asarray(x_r, dtype=float)
    dt = check_real("dt", dt, "s", low=0.0)
    tp = params.as_array()
    return _generate(x_r, dt, tp)


@njit
def _generate(x_r, dt, tp):
    n = x_r.shape[0]
    out = np.empty((n, 4))
    st = np.zeros(2)
    prev = 0.0
    for k in range(n):
        a, j = sample_jerk(st[0], st[1], x_r[k], prev, dt, tp)
        prev = x_r[k]
        out[k, 0] = st[0]
        out[k, 1] = st[1]
        out[k, 2] = a
        out[k, 3] = j
        trajectory_step(st, x_r[k], dt, tp)
    return out
