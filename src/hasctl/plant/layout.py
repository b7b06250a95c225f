"""Layouts of the plant's packed vectors: state, input, measurement and parameters.

This module is the one home of every index into the float64 vectors that the
compiled plant (:mod:`hasctl.plant.rhs`), the sensor layer
(:mod:`hasctl.plant.sensors`), the controller kernels and the engine pass
around, and of :func:`pack_parameters`, the only function that fills the
parameter vector. It imports neither numba nor python-control.

State (SI units)::

    0 x_s  SHA piston position [m]        4 v_m  EMA screw velocity [m/s]
    1 v_s  SHA piston velocity [m/s]      5 i_m  EMA armature current [A]
    2 p_f  SHA load pressure [Pa]         6 x_c  surface position at attachment [m]
    3 x_m  EMA screw position [m]         7 v_c  surface velocity [m/s]

Input: ``u = [u_sv [A], u_m [V], F_air [N]]``, ``F_air`` the external
air-load/disturbance force at the attachment (it opposes positive motion, Eq. 4).

Measurement (what the flight-control computer sees through its sensors,
:mod:`hasctl.plant.sensors`): ``y = [x_s, x_m, F_s, F_m, v_s, v_m]``.

Parameters: the ``P_*`` indices below; the entries after ``P_LIMITS`` are
derived quantities (defined on the parameter dataclasses and
:class:`~hasctl.plant.options.PlantOptions`) packed so that the compiled code
multiplies instead of dividing. The same layout serves the controller's
*design model* (the parameters the controller believes in).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..parameters import HASParameters
    from .options import PlantOptions

__all__ = ["STATE_NAMES", "STATE_UNITS", "INPUT_NAMES", "INPUT_UNITS", "N_STATES",
           "N_INPUTS", "LIMIT_NAMES", "N_LIMITS", "MEAS_NAMES", "MEAS_UNITS", "N_MEAS",
           "N_PARAMS", "VALVE_LINEAR", "VALVE_ORIFICE", "pack_parameters"]

STATE_NAMES = ("x_s", "v_s", "p_f", "x_m", "v_m", "i_m", "x_c", "v_c")
STATE_UNITS = ("m", "m/s", "Pa", "m", "m/s", "A", "m", "m/s")
N_STATES = len(STATE_NAMES)
IX_XS, IX_VS, IX_PF, IX_XM, IX_VM, IX_IM, IX_XC, IX_VC = range(N_STATES)

INPUT_NAMES = ("u_sv", "u_m", "F_air")
INPUT_UNITS = ("A", "V", "N")
N_INPUTS = len(INPUT_NAMES)
IU_SV, IU_M, IU_AIR = range(N_INPUTS)

MEAS_NAMES = ("x_s", "x_m", "F_s", "F_m", "v_s", "v_m")
MEAS_UNITS = ("m", "m", "N", "N", "m/s", "m/s")
N_MEAS = len(MEAS_NAMES)
IY_XS, IY_XM, IY_FS, IY_FM, IY_VS, IY_VM = range(N_MEAS)

LIMIT_NAMES = ("lim_isv", "lim_xsv", "lim_um", "lim_im")
"""Flags of :func:`hasctl.plant.rhs.limit_activity`: valve current [A], spool stroke [m],
motor voltage [V], motor current [A] limit active (1.0) or not (0.0)."""
N_LIMITS = len(LIMIT_NAMES)

# parameter-vector layout
(P_KSV, P_KSQ, P_KSC, P_AREA, P_VOL, P_MJ, P_BJ, P_E, P_KAC, P_KS, P_PS, P_PR,
 P_ISV_MAX, P_XSV_MAX,
 P_KE, P_L, P_R, P_KT, P_JM, P_BM, P_NKIN, P_NFORCE, P_KMS, P_UM_MAX, P_IM_MAX,
 P_MC, P_KAERO,
 P_VALVE_LAW, P_LIMITS,
 P_INV_MJ, P_G4EV, P_INV_L, P_INV_JN, P_INV_NF, P_INV_MC,
 P_KCE, P_CH, P_JN, P_SHARE_S, P_SHARE_M) = range(40)
N_PARAMS = 40
"""Length of the packed parameter vector."""

VALVE_LINEAR = 0.0
VALVE_ORIFICE = 1.0


def pack_parameters(params: HASParameters, options: PlantOptions | None = None) -> np.ndarray:
    """Pack a parameter set and options into the float64 vector of the compiled code.

    Parameters
    ----------
    params : HASParameters
        Validated parameter set (SI).
    options : PlantOptions, optional
        Modelling options (default ``PlantOptions()``).

    Returns
    -------
    ndarray, shape (N_PARAMS,)
        Layout given by the ``P_*`` indices of this module; every entry in SI
        units (e.g. bulk modulus [Pa]), flags as 0.0/1.0 [-]; derived entries
        (``1/m_j``, ``4E/V``, ``1/L_m``, ``1/(j_m N_kin)``, ``1/N_force``,
        ``1/M_c``, ``k_ce``, ``V/(4E)``, ``j_m N_kin``, the two load shares)
        from the dataclass properties that define them.
    """
    from .options import PlantOptions
    options = PlantOptions() if options is None else options
    s, e, c = params.sha, params.ema, params.surface
    n_kin, n_force = options.ema_ratios(e)
    jn = options.ema_inertia(e)
    p = np.zeros(N_PARAMS)
    p[P_KSV] = s.valve_gain
    p[P_KSQ] = s.flow_gain
    p[P_KSC] = s.flow_pressure_gain
    p[P_AREA] = s.piston_area
    p[P_VOL] = s.chamber_volume
    p[P_MJ] = s.piston_mass
    p[P_BJ] = s.damping
    p[P_E] = s.bulk_modulus
    p[P_KAC] = s.leakage
    p[P_KS] = s.connection_stiffness
    p[P_PS] = s.supply_pressure
    p[P_PR] = s.return_pressure
    p[P_ISV_MAX] = s.max_current
    p[P_XSV_MAX] = s.max_spool_stroke
    p[P_KE] = e.back_emf_constant
    p[P_L] = e.inductance
    p[P_R] = e.resistance
    p[P_KT] = e.torque_constant
    p[P_JM] = e.rotor_inertia
    p[P_BM] = e.damping
    p[P_NKIN] = n_kin
    p[P_NFORCE] = n_force
    p[P_KMS] = e.connection_stiffness
    p[P_UM_MAX] = e.max_voltage
    p[P_IM_MAX] = e.max_current
    p[P_MC] = c.equivalent_mass
    p[P_KAERO] = c.aero_stiffness
    p[P_VALVE_LAW] = VALVE_ORIFICE if options.valve_law == "orifice" else VALVE_LINEAR
    p[P_LIMITS] = 1.0 if options.limits else 0.0
    p[P_INV_MJ] = 1.0 / s.piston_mass
    p[P_G4EV] = s.pressure_rate_gain
    p[P_INV_L] = 1.0 / e.inductance
    p[P_INV_JN] = 1.0 / jn
    p[P_INV_NF] = 1.0 / n_force
    p[P_INV_MC] = 1.0 / c.equivalent_mass
    p[P_KCE] = s.total_flow_pressure
    p[P_CH] = s.hydraulic_compliance
    p[P_JN] = jn
    p[P_SHARE_S], p[P_SHARE_M] = params.load_shares
    return p
