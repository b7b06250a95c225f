"""The one right-hand side of the coupled plant, as pure compiled functions.

State, input and parameter layouts: :mod:`hasctl.plant.layout`.

The parameters are packed into one float64 vector by
:func:`hasctl.plant.layout.pack_parameters` (indices ``P_*`` there), so that
the same function serves :meth:`hasctl.Plant.nonlinear` (python-control),
the linearisation checks and the compiled simulation engine. The functions
hold no state and allocate nothing (except :func:`plant_derivative`).

Equations (paper numbering, corrected as in docs/model.md)::

    x_sv  = k_sv sat(u_sv)                           Eq. 8  (+ stroke limit)
    Q     = k_sq x_sv - k_sc p_f                     Eq. 9  (linear law), or
    Q     = k_sq x_sv sqrt(dp/(p_s - p_r)) - k_sc p_f        (orifice law)
    (V/4E) dp_f/dt = Q - k_ac p_f - A v_s            Eq. 10
    m_j dv_s/dt    = A p_f - B_j v_s - F_s           Eq. 10
    L di_m/dt      = u_m - k_e N_kin v_m - R i_m     Eq. 12, 15
    j_m N_kin dv_m/dt = k_t i_m - B_m N_kin v_m - F_m / N_force     Eq. 13-15
    M_c dv_c/dt    = F_s + F_m - K_aero x_c - F_air  Eq. 4, 7
    F_s = k_s (x_s - x_c),  F_m = k_ms (x_m - x_c)   Eq. 5, 6

``N_kin`` (omega_m = N_kin dx_m/dt) and ``N_force`` (T_L = F_m / N_force)
encode where the transmission efficiency enters: the paper's form has
``N_kin = N_force = eta k_gm``; the physical form ``N_kin = k_gm``,
``N_force = eta k_gm``.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from .layout import (
    IU_AIR,
    IU_M,
    IU_SV,
    IX_IM,
    IX_PF,
    IX_VC,
    IX_VM,
    IX_VS,
    IX_XC,
    IX_XM,
    IX_XS,
    N_STATES,
    P_AREA,
    P_BJ,
    P_BM,
    P_G4EV,
    P_IM_MAX,
    P_INV_JN,
    P_INV_L,
    P_INV_MC,
    P_INV_MJ,
    P_INV_NF,
    P_ISV_MAX,
    P_KAC,
    P_KAERO,
    P_KE,
    P_KMS,
    P_KS,
    P_KSC,
    P_KSQ,
    P_KSV,
    P_KT,
    P_LIMITS,
    P_NKIN,
    P_PR,
    P_PS,
    P_R,
    P_UM_MAX,
    P_VALVE_LAW,
    P_XSV_MAX,
    VALVE_ORIFICE,
)

__all__ = ["plant_rhs", "plant_derivative", "actuator_forces",
           "limit_activity", "valve_flow", "held_inputs", "connection_forces", "held",
           "limit_flags"]


@njit
def _sat(v, lim):
    if v > lim:
        return lim
    if v < -lim:
        return -lim
    return v


@njit
def _sign(v):
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return -1.0
    return 0.0


@njit
def valve_flow(x_sv: float, p_f: float, p: np.ndarray) -> float:
    """Servo-valve load flow [m^3/s] for spool position ``x_sv`` [m] and load pressure [Pa].

    Linear law (paper Eq. 9) or turbulent orifice law calibrated so that its
    null-point flow gain equals ``k_sq``; ``k_sc`` is kept as leakage in both.
    The orifice pressure drop uses a signed square root so that a load
    pressure above supply reverses the flow instead of being clipped.
    """
    if p[P_VALVE_LAW] == VALVE_ORIFICE:
        ps = p[P_PS] - p[P_PR]
        dp = ps - _sign(x_sv) * p_f
        root = math.sqrt(abs(dp) / ps)
        if dp < 0.0:
            root = -root
        q = p[P_KSQ] * x_sv * root
    else:
        q = p[P_KSQ] * x_sv
    return q - p[P_KSC] * p_f


@njit
def held_inputs(u: np.ndarray, p: np.ndarray) -> tuple[float, float]:
    """Spool position [m] and motor voltage [V] the plant sees for commands ``u``.

    With limits enabled the valve current and the motor voltage are saturated, then
    the spool stroke (Eq. 8 with the servo amplifier and the mechanical stop).

    Parameters
    ----------
    u : ndarray, shape (3,)
        ``[u_sv [A], u_m [V], F_air [N]]``.
    p : ndarray
        Packed parameters.

    Returns
    -------
    (float, float)
        ``x_sv`` [m], ``u_m`` [V].
    """
    return held(u[IU_SV], u[IU_M], p[P_KSV], p[P_ISV_MAX], p[P_XSV_MAX], p[P_UM_MAX],
                p[P_LIMITS] != 0.0)


@njit
def held(u_sv: float, u_m: float, ksv: float, isv_max: float, xsv_max: float, um_max: float,
         limits: bool) -> tuple[float, float]:
    """The scalar form of :func:`held_inputs`: ``(x_sv [m], u_m [V])``.

    Parameters
    ----------
    u_sv, u_m : float
        Commanded valve current [A] and motor voltage [V].
    ksv : float
        Valve gain [m/A].
    isv_max, xsv_max, um_max : float
        Current [A], stroke [m] and voltage [V] limits.
    limits : bool
        Whether the limits act.

    Returns
    -------
    (float, float)
    """
    if limits:
        u_sv = _sat(u_sv, isv_max)
        u_m = _sat(u_m, um_max)
    x_sv = ksv * u_sv
    if limits:
        x_sv = _sat(x_sv, xsv_max)
    return x_sv, u_m


@njit
def plant_rhs(x: np.ndarray, u: np.ndarray, p: np.ndarray, dx: np.ndarray) -> None:
    """Write d(state)/dt of the coupled SHA + EMA + surface into ``dx``.

    Parameters
    ----------
    x : ndarray, shape (8,)
        State in the layout of the module docstring, SI units.
    u : ndarray, shape (3,)
        ``[u_sv [A], u_m [V], F_air [N]]``.
    p : ndarray, shape (N_PARAMS,)
        Packed parameters (:func:`hasctl.plant.layout.pack_parameters`).
    dx : ndarray, shape (8,)
        Output, derivatives in SI units per second.

    Notes
    -----
    Paper Eq. 4-10 and 12-15, corrected as in docs/model.md. With limits
    enabled, the valve current, the spool stroke and the motor voltage are
    saturated, and the motor current is held at its limit by an ideal drive
    current limiter (d i_m/dt may not push |i_m| further beyond the limit).
    """
    limits = p[P_LIMITS] != 0.0
    v_s = x[IX_VS]
    p_f = x[IX_PF]
    v_m = x[IX_VM]
    i_m = x[IX_IM]
    x_c = x[IX_XC]
    v_c = x[IX_VC]
    x_sv, u_m = held_inputs(u, p)

    f_s, f_m = actuator_forces(x, p)

    # SHA, Eq. 8-10
    q = valve_flow(x_sv, p_f, p)
    dx[IX_XS] = v_s
    dx[IX_VS] = (p[P_AREA] * p_f - p[P_BJ] * v_s - f_s) * p[P_INV_MJ]
    dx[IX_PF] = p[P_G4EV] * (q - p[P_KAC] * p_f - p[P_AREA] * v_s)

    # EMA, Eq. 12-15
    di = (u_m - p[P_KE] * p[P_NKIN] * v_m - p[P_R] * i_m) * p[P_INV_L]
    if limits:
        if i_m >= p[P_IM_MAX] and di > 0.0:
            di = 0.0
        elif i_m <= -p[P_IM_MAX] and di < 0.0:
            di = 0.0
    dx[IX_XM] = v_m
    dx[IX_VM] = (p[P_KT] * i_m - p[P_BM] * p[P_NKIN] * v_m - f_m * p[P_INV_NF]) * p[P_INV_JN]
    dx[IX_IM] = di

    # surface, Eq. 4-7
    dx[IX_XC] = v_c
    dx[IX_VC] = (f_s + f_m - p[P_KAERO] * x_c - u[IU_AIR]) * p[P_INV_MC]


@njit
def plant_derivative(x: np.ndarray, u: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Return d(state)/dt as a new array (allocating wrapper of :func:`plant_rhs`).

    Parameters
    ----------
    x : ndarray, shape (8,)
        State [SI].
    u : ndarray, shape (3,)
        Inputs ``[u_sv [A], u_m [V], F_air [N]]``.
    p : ndarray, shape (N_PARAMS,)
        Packed parameters.

    Returns
    -------
    ndarray, shape (8,)
        Derivatives [SI/s].
    """
    dx = np.empty(N_STATES)
    plant_rhs(x, u, p, dx)
    return dx


@njit
def actuator_forces(x: np.ndarray, p: np.ndarray) -> tuple[float, ...]:
    """Return ``(F_s, F_m)`` [N]: ``k (x_actuator - x_c)`` of each attachment (Eq. 5, 6).

    The one implementation of the connection forces: the right-hand side, the
    nonlinear model's outputs, the sensor layer and the engine's log use it.

    Parameters
    ----------
    x : ndarray, shape (8,)
        State [SI].
    p : ndarray
        Packed parameters.

    Returns
    -------
    tuple of float
        SHA force ``k_s (x_s - x_c)`` and EMA force ``k_ms (x_m - x_c)`` [N].
    """
    return connection_forces(x[IX_XS], x[IX_XM], x[IX_XC], p[P_KS], p[P_KMS])


@njit
def connection_forces(x_s: float, x_m: float, x_c: float, k_s: float, k_ms: float
                     ) -> tuple[float, float]:
    """``(k_s (x_s - x_c), k_ms (x_m - x_c))`` [N]: the scalar form of :func:`actuator_forces`.

    Parameters
    ----------
    x_s, x_m, x_c : float
        SHA, EMA and surface positions at the attachment [m].
    k_s, k_ms : float
        Connection stiffnesses [N/m].

    Returns
    -------
    (float, float)
        ``F_s``, ``F_m`` [N].
    """
    return k_s * (x_s - x_c), k_ms * (x_m - x_c)


@njit
def limit_activity(x: np.ndarray, u: np.ndarray, p: np.ndarray, flags: np.ndarray) -> None:
    """Write which limits are active into ``flags`` (shape (4,), 1.0 active, else 0.0).

    Parameters
    ----------
    x : ndarray, shape (8,)
        State [SI].
    u : ndarray, shape (3,)
        Inputs as commanded (before saturation) [A, V, N].
    p : ndarray, shape (N_PARAMS,)
        Packed parameters.
    flags : ndarray, shape (4,)
        Output: valve current [A], spool stroke [m], motor voltage [V], motor
        current [A] limit active. All zero when limits are disabled.
    """
    f0, f1, f2, f3 = limit_flags(u[IU_SV], u[IU_M], x[IX_IM], p[P_KSV], p[P_ISV_MAX],
                                 p[P_XSV_MAX], p[P_UM_MAX], p[P_IM_MAX], p[P_LIMITS] != 0.0)
    flags[0], flags[1], flags[2], flags[3] = f0, f1, f2, f3


@njit
def limit_flags(u_sv: float, u_m: float, i_m: float, ksv: float, isv_max: float, xsv_max: float,
                um_max: float, im_max: float, limits: bool) -> tuple[float, ...]:
    """The scalar form of :func:`limit_activity`: four flags 1.0 (active) or 0.0.

    Parameters
    ----------
    u_sv, u_m : float
        Commanded valve current [A] and motor voltage [V].
    i_m : float
        Motor current [A].
    ksv : float
        Valve gain [m/A].
    isv_max, xsv_max, um_max, im_max : float
        Current [A], stroke [m], voltage [V] and motor-current [A] limits.
    limits : bool
        Whether the limits act (all flags 0.0 otherwise).

    Returns
    -------
    tuple of float
        Valve current, spool stroke, motor voltage, motor current limit active.
    """
    if not limits:
        return 0.0, 0.0, 0.0, 0.0
    f0 = 1.0 if abs(u_sv) > isv_max else 0.0
    f1 = 1.0 if abs(ksv * _sat(u_sv, isv_max)) > xsv_max else 0.0
    f2 = 1.0 if abs(u_m) > um_max else 0.0
    f3 = 1.0 if abs(i_m) >= im_max else 0.0
    return f0, f1, f2, f3
