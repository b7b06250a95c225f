"""Analytic small-signal plants of the degraded (passive-lane) modes.

One lane has failed and is passive; the other (the survivor) still drives the
surface (docs/model.md, section 'Degraded modes (linear)'):

- SHA in **damping mode** (hydraulic supply lost): the mode valve cuts the servo
  valve off the cylinder and joins the two chambers through a laminar
  restrictor. The valve flow of Eq. 9 (``k_sq x_sv - k_sc p_f``) is replaced by
  the bypass flow ``-p_f / R_b``; compressibility ``4 E_j / v_j`` and the piston
  balance stay as in Eq. 10. ``R_b`` is the laminar resistance of the whole
  chamber-to-chamber path (restrictor in parallel with the cross-piston leakage
  ``k_ac`` of Eq. 10), so that the steady-state damping of the hydraulic path is
  ``c_b = A_j^2 R_b`` [N s/m].
- EMA **free-wheeling** (drive unpowered, windings open): ``i_m = 0``, no
  current state, no torque, no back-EMF current; the rotor's reflected inertia
  and friction stay on the surface through the screw spring ``k_ms``.

The matrices are those of :func:`hasctl.plant.linear.linear_model` (one home for
Eq. 4-15) with only the rows the failure changes rewritten.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError, check_real, shorten
from ..parameters import FAULT_PARAMETERS, FaultParameters
from .linear import ModelMatrices, linear_model, output_matrix

if TYPE_CHECKING:
    from ..parameters import HASParameters, SHAParameters
    from .options import PlantOptions

__all__ = ["SHA_BYPASS_DAMPING", "SHA_MODES", "EMA_MODES", "bypass_conductance",
           "degraded_model"]

SHA_BYPASS_DAMPING = FAULT_PARAMETERS.bypass_damping
"""Steady-state damping coefficient c_b = A_j^2 R_b of the SHA in damping mode [N s/m]:
the default of :data:`hasctl.parameters.FAULT_PARAMETERS` (its one home; 7.0e4, sized so
that the 3.5 kN design load moves the passivated surface at no more than 0.05 m/s at the
attachment). A function argument everywhere (``bypass_damping``)."""

SHA_MODES = ("active", "damping")
"""States of the SHA lane: ``"active"`` (Eq. 8-10), ``"damping"`` (bypass, no supply)."""

EMA_MODES = ("active", "freewheel")
"""States of the EMA lane: ``"active"`` (Eq. 12-15), ``"freewheel"`` (unpowered, open)."""


def bypass_conductance(sha: SHAParameters, bypass_damping: float = SHA_BYPASS_DAMPING
                      ) -> tuple[float, float]:
    """Chamber-to-chamber conductance of the SHA in damping mode, and the restrictor's share.

    Parameters
    ----------
    sha : SHAParameters
        Piston area A_j [m^2] and cross-piston leakage k_ac [m^3/(s*Pa)].
    bypass_damping : float
        Steady-state damping c_b = A_j^2 R_b of the hydraulic path [N s/m].

    Returns
    -------
    g_b : float
        ``1/R_b = A_j^2 / c_b`` [m^3/(s*Pa)], the whole path between the chambers.
    g_restrictor : float
        ``1/R_b - k_ac`` [m^3/(s*Pa)], the laminar restrictor alone (the leakage
        of Eq. 10 is the rest of the path).

    Raises
    ------
    ParameterError
        If ``c_b`` exceeds ``A_j^2 / k_ac`` (the leakage alone already damps less):
        no restrictor can give it.
    """
    c_b = check_real("bypass_damping", bypass_damping, "N*s/m", low=0.0)
    g_b = FaultParameters(bypass_damping=c_b).bypass_conductance(sha)
    g_r = g_b - sha.leakage
    return g_b, g_r


def degraded_model(params: HASParameters, options: PlantOptions, *, sha: str = "active",
                   ema: str = "active", bypass_damping: float = SHA_BYPASS_DAMPING,
                   load_pressure: float = 0.0
                  ) -> ModelMatrices:
    """Matrices and signal names of the coupled plant with one or both lanes passive.

    Parameters
    ----------
    params : HASParameters
        Parameter set (SI).
    options : PlantOptions
        Valve law, efficiency placement (EMA ratios N_kin, N_force [rad/m]).
    sha : {"active", "damping"}
        State of the SHA lane; ``"damping"`` removes the input ``u_sv`` [A].
    ema : {"active", "freewheel"}
        State of the EMA lane; ``"freewheel"`` removes the state ``i_m`` [A] and
        the input ``u_m`` [V].
    bypass_damping : float
        c_b = A_j^2 R_b [N s/m] of the damping mode (:data:`SHA_BYPASS_DAMPING`).
    load_pressure : float
        Operating load pressure of an active SHA [Pa] (orifice valve law only).

    Returns
    -------
    A, B, C, D : ndarray
    states, inputs, outputs : list of str
        Surface free; the inputs and states of the passive lane are removed,
        the outputs are those of :func:`~hasctl.plant.linear.output_matrix`.

    Notes
    -----
    Damping mode: ``p_f' = (4 E_j / v_j) (-p_f / R_b - A_j v_s)``. Free-wheeling:
    ``j_m N_kin v_m' = -B_m N_kin v_m - k_ms (x_m - x_c) / N_force``.
    """
    if sha not in SHA_MODES:
        raise ParameterError(f"sha = {shorten(sha)} is not allowed; allowed: 'active', "
                             "'damping'")
    if ema not in EMA_MODES:
        raise ParameterError(f"ema = {shorten(ema)} is not allowed; allowed: 'active', "
                             "'freewheel'")
    A, B, _, _, states, inputs, _ = linear_model(params, options,
                                                 load_pressure=load_pressure)
    keep_s = list(range(len(states)))
    keep_u = list(range(len(inputs)))
    if sha == "damping":
        g_b, _ = bypass_conductance(params.sha, bypass_damping)
        k = states.index("p_f")
        A[k, k] = -params.sha.pressure_rate_gain * g_b
        keep_u.remove(inputs.index("u_sv"))
    if ema == "freewheel":
        keep_s.remove(states.index("i_m"))
        keep_u.remove(inputs.index("u_m"))
    A = A[np.ix_(keep_s, keep_s)]
    B = B[np.ix_(keep_s, keep_u)]
    states = [states[k] for k in keep_s]
    inputs = [inputs[k] for k in keep_u]
    C, outputs = output_matrix(params, states)
    D = np.zeros((C.shape[0], B.shape[1]))
    return A, B, C, D, states, inputs, outputs
