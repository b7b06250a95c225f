"""Model-inversion feed-forward along the trajectory (paper Eq. 18, 19, corrected), compiled.

SHA (Eq. 18 with the Laplace ``s`` the print drops, docs/model.md, section
'Feed-forward'): with the load pressure ``p = (m_j a + B_j v + F_s)/A_j`` that
moves the piston along the trajectory, the valve must deliver
``Q = A_j v + (v_j/4E_j) dp/dt + k_ce p``::

    u_sv = (1/(k_sv k_sq)) [A v + (1/A) ((v_j/4E_j)(m j + B a + dF_s/dt)
                                         + k_ce (m a + B v + F_s))]

EMA (Eq. 19, same inversion of Eq. 12-15 with N_kin/N_force)::

    i   = (j_m N_kin a + B_m N_kin v + F_m/N_force) / k_t
    u_m = k_e N_kin v + R_m i + L_m (j_m N_kin j + B_m N_kin a + dF_m/dt / N_force) / k_t

``v, a, j`` are the trajectory's velocity, acceleration and jerk
(:mod:`hasctl.controllers.kernels.trajectory`), ``F`` and ``dF/dt`` the
actuator's load force and its rate. Every parameter comes from the packed
*design model* ``d`` (layout :mod:`hasctl.plant.layout`): what the controller
believes, not the simulated plant. By default the load is the predicted share
of the surface's inertia and air-spring load (:func:`predicted_share`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..._jit import njit
from ...plant.layout import (
    P_AREA,
    P_BJ,
    P_BM,
    P_CH,
    P_JN,
    P_KAERO,
    P_KCE,
    P_KE,
    P_KSQ,
    P_KSV,
    P_KT,
    P_L,
    P_MC,
    P_MJ,
    P_NFORCE,
    P_NKIN,
    P_R,
    P_SHARE_M,
    P_SHARE_S,
)

if TYPE_CHECKING:
    import numpy as np

__all__ = ["ff_sha", "ff_ema", "predicted_share"]


@njit(inline="always")
def _inertial_load(m: float, b: float, v: float, a: float, j: float, f: float,
                   df: float) -> tuple[float, float]:
    """``m a + b v + f`` and its rate ``m j + b a + df/dt``: what moves an inertia with
    viscous damping along the trajectory against a load (both inversions' one law).

    Parameters
    ----------
    m, b : float
        SHA: piston mass ``m_j`` [kg] and damping ``B_j`` [N*s/m]. EMA, at the rotor:
        ``j_m N_kin`` [kg m^2 rad/m] and ``B_m N_kin`` [N m s/m].
    v, a, j : float
        Trajectory velocity [m/s], acceleration [m/s^2], jerk [m/s^3].
    f, df : float
        SHA: load force [N] and its rate [N/s]. EMA: the load torque ``F_m/N_force``
        [N m] and its rate [N m/s].

    Returns
    -------
    load, dload : float
        SHA: piston force [N] and its rate [N/s]; EMA: motor torque [N m] and its rate
        [N m/s].
    """
    return m * a + b * v + f, m * j + b * a + df


@njit
def ff_sha(v: float, a: float, j: float, f: float, df: float, d: np.ndarray) -> float:
    """SHA feed-forward valve current [A] (corrected Eq. 18).

    Parameters
    ----------
    v, a, j : float
        Trajectory velocity [m/s], acceleration [m/s^2], jerk [m/s^3].
    f, df : float
        SHA load force [N] and its rate [N/s].
    d : ndarray
        Packed design model (:func:`hasctl.plant.layout.pack_parameters`).

    Returns
    -------
    float
        Valve current [A].
    """
    area = d[P_AREA]
    load, dload = _inertial_load(d[P_MJ], d[P_BJ], v, a, j, f, df)
    q = area * v + (d[P_CH] * dload + d[P_KCE] * load) / area
    return q / (d[P_KSV] * d[P_KSQ])


@njit
def ff_ema(v: float, a: float, j: float, f: float, df: float, d: np.ndarray) -> float:
    """EMA feed-forward motor voltage [V] (corrected Eq. 19).

    Parameters
    ----------
    v, a, j, f, df, d
        As for :func:`ff_sha` (trajectory [m/s, m/s^2, m/s^3], design model), with
        ``f, df`` the EMA's load force [N] and its rate [N/s].

    Returns
    -------
    float
        Motor voltage [V].
    """
    nk = d[P_NKIN]
    nf = d[P_NFORCE]
    kt = d[P_KT]
    load, dload = _inertial_load(d[P_JN], d[P_BM] * nk, v, a, j, f / nf, df / nf)
    i = load / kt
    di = dload / kt
    return d[P_KE] * nk * v + d[P_R] * i + d[P_L] * di


@njit
def predicted_share(x: float, v: float, a: float, j: float, d: np.ndarray
                    ) -> tuple[float, float, float, float]:
    """Predicted load force of each actuator and its rate along the trajectory.

    Parameters
    ----------
    x, v, a, j : float
        Trajectory position [m], velocity, acceleration, jerk [SI].
    d : ndarray
        Packed design model.

    Returns
    -------
    f_s, df_s, f_m, df_m : float
        Each actuator's share (:attr:`hasctl.HASParameters.load_shares`, by
        connection stiffness) of ``M_c a + K_aero x`` [N] and of its rate
        ``M_c j + K_aero v`` [N/s] (paper Eq. 4, 7).

    Notes
    -----
    Uses only the trajectory, so the feed-forward stays a pure feed-forward;
    the external (unknown) load is left to the feedback loops.
    """
    mc = d[P_MC]
    ka = d[P_KAERO]
    load = mc * a + ka * x
    rate = mc * j + ka * v
    return d[P_SHARE_S] * load, d[P_SHARE_S] * rate, d[P_SHARE_M] * load, d[P_SHARE_M] * rate
