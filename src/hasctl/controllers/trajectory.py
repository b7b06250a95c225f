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
two states (exact to O(dt^5) per step between limit switches). This module holds
its parameters; the compiled functions are in
:mod:`hasctl.controllers.kernels.trajectory`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..errors import check_real

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import ArrayLike

__all__ = ["OMEGA_TR", "ZETA_TR", "V_MAX", "A_MAX", "TrajectoryParams", "generate_trajectory"]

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
        """Return ``[omega, zeta, v_max, a_max]`` (ndarray) for the compiled functions."""
        import numpy as np
        return np.array([self.omega, self.zeta, self.v_max, self.a_max])


def generate_trajectory(x_r: ArrayLike, dt: float, params: TrajectoryParams | None = None
                       ) -> np.ndarray:
    """Run the generator over a sampled command (paper Eq. 17).

    Parameters
    ----------
    x_r : array_like, shape (n,)
        Command at the sample instants [m].
    dt : float
        Sample period [s].
    params : TrajectoryParams, optional
        Generator parameters (default ``TrajectoryParams()``).

    Returns
    -------
    ndarray, shape (n, 4)
        Columns ``x_tr [m], v_tr [m/s], a_tr [m/s^2], j_tr [m/s^3]`` at each sample
        (values before the step taken at that sample).
    """
    import numpy as np

    from .kernels.trajectory import generate
    params = TrajectoryParams() if params is None else params
    x_r = np.asarray(x_r, dtype=float)
    dt = check_real("dt", dt, "s", low=0.0)
    return generate(x_r, dt, params.as_array())
