"""Model-inversion feed-forward along the trajectory (paper Eq. 18, 19, corrected).

SHA (Eq. 18 with the Laplace ``s`` the print drops, DESIGN.md section 2): with
the load pressure ``p = (m_j a + B_j v + F_s)/A_j`` that moves the piston along
the trajectory, the valve must deliver ``Q = A_j v + (v_j/4E_j) dp/dt + k_ce p``::

    u_sv = (1/(k_sv k_sq)) [A v + (1/A) ((v_j/4E_j)(m j + B a + dF_s/dt)
                                         + k_ce (m a + B v + F_s))]

EMA (Eq. 19, same inversion of Eq. 12-15 with the plant's N_kin/N_force)::

    i   = (j_m N_kin a + B_m N_kin v + F_m/N_force) / k_t
    u_m = k_e N_kin v + R_m i + L_m (j_m N_kin j + B_m N_kin a + dF_m/dt / N_force) / k_t

``v, a, j`` are the trajectory's velocity, acceleration and jerk
(:mod:`hasctl.controllers.trajectory`), ``F`` and ``dF/dt`` the actuator's load
force and its rate. The loop uses the *predicted* load share by default (each
actuator carries half of ``M_c a_tr + K_aero x_tr``), see
:func:`predicted_share`.
"""

from __future__ import annotations

from .._jit import njit
from ..plant import rhs

__all__ = ["ff_sha", "ff_ema", "predicted_share"]


@njit
def ff_sha(v, a, j, f, df, p):
    """SHA feed-forward valve current [A] (corrected Eq. 18).

    Parameters
    ----------
    v, a, j : float
        Trajectory velocity [m/s], acceleration [m/s^2], jerk [m/s^3].
    f, df : float
        SHA load force [N] and its rate [N/s].
    p : ndarray
        Packed plant parameters (:func:`hasctl.plant.pack_parameters`).

    Returns
    -------
    float
        Valve current [A].
    """
    area = p[rhs.P_AREA]
    kce = p[rhs.P_KSC] + p[rhs.P_KAC]
    c_h = p[rhs.P_VOL] / (4.0 * p[rhs.P_E])
    m = p[rhs.P_MJ]
    bj = p[rhs.P_BJ]
    load = m * a + bj * v + f
    dload = m * j + bj * a + df
    q = area * v + (c_h * dload + kce * load) / area
    return q / (p[rhs.P_KSV] * p[rhs.P_KSQ])


@njit
def ff_ema(v, a, j, f, df, p):
    """EMA feed-forward motor voltage [V] (corrected Eq. 19).

    Parameters
    ----------
    v, a, j : float
        Trajectory velocity [m/s], acceleration [m/s^2], jerk [m/s^3].
    f, df : float
        EMA load force [N] and its rate [N/s].
    p : ndarray
        Packed plant parameters.

    Returns
    -------
    float
        Motor voltage [V].
    """
    nk = p[rhs.P_NKIN]
    nf = p[rhs.P_NFORCE]
    kt = p[rhs.P_KT]
    jm = p[rhs.P_JM]
    bm = p[rhs.P_BM]
    i = (jm * nk * a + bm * nk * v + f / nf) / kt
    di = (jm * nk * j + bm * nk * a + df / nf) / kt
    return p[rhs.P_KE] * nk * v + p[rhs.P_R] * i + p[rhs.P_L] * di


@njit
def predicted_share(x, v, a, j, p):
    """Predicted load force per actuator and its rate along the trajectory.

    Parameters
    ----------
    x, v, a, j : float
        Trajectory position [m], velocity, acceleration, jerk [SI].
    p : ndarray
        Packed plant parameters.

    Returns
    -------
    f : float
        Half of ``M_c a + K_aero x`` [N] (paper Eq. 4, 7 with equal sharing).
    df : float
        Its rate, half of ``M_c j + K_aero v`` [N/s].

    Notes
    -----
    Uses only the trajectory, so the feed-forward stays a pure feed-forward;
    the external (unknown) load is left to the feedback loops.
    """
    mc = p[rhs.P_MC]
    ka = p[rhs.P_KAERO]
    return 0.5 * (mc * a + ka * x), 0.5 * (mc * j + ka * v)
