"""Analytic small-signal matrices of the plant (Eq. 4-15): their one home.

:func:`plant_matrices` writes ``(A, B)`` from the packed parameter vector (the
expressions of :func:`hasctl.plant.rhs.plant_rhs`); :func:`linear_matrices` selects
a configuration from it. The tests check that ``control.linearize`` of the
nonlinear system reproduces them.
The linearisation is about a trim point with the piston centred, zero load
pressure and all limits inactive. For the ``orifice`` valve law the flow gain
and flow-pressure coefficient at a non-zero operating load pressure are given
by :func:`orifice_coefficients`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from . import layout as lay
from .layout import STATE_NAMES, pack_parameters

if TYPE_CHECKING:
    from ..parameters import HASParameters, SHAParameters
    from .options import PlantOptions

__all__ = ["plant_matrices", "linear_matrices", "orifice_coefficients", "output_matrix",
           "linear_model"]

_FULL = STATE_NAMES

ModelMatrices = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[str], list[str],
                      list[str]]
"""``(A, B, C, D, states, inputs, outputs)`` of a linear plant (SI; names of each signal)."""


def orifice_coefficients(sha: SHAParameters, load_pressure: float) -> tuple[float, float]:
    """Flow gain and flow-pressure coefficient of the orifice law at a steady operating point.

    Parameters
    ----------
    sha : SHAParameters
        Valve data; ``flow_gain`` is the null-point flow gain k_sq [m^2/s].
    load_pressure : float
        Operating load pressure p_L [Pa], ``0 <= p_L < p_s - p_r``.

    Returns
    -------
    k_q : float
        ``dQ/dx_sv`` at the operating point [m^2/s].
    k_c : float
        ``-dQ/dp_f`` at the operating point [m^3/(s*Pa)], including the
        valve leakage ``k_sc``.

    Notes
    -----
    With ``Q = k_sq x_sv sqrt((p_s - p_r - p_L)/(p_s - p_r)) - k_sc p_L`` and
    the piston at rest, the spool sits at the opening that passes the leakage
    flow ``(k_sc + k_ac) p_L``. Differentiating gives
    ``k_q = k_sq sqrt(1 - p_L/ps')`` and
    ``k_c = k_sc + k_sq x_sv0 / (2 ps' sqrt(1 - p_L/ps'))`` with
    ``ps' = p_s - p_r`` (Merritt, *Hydraulic Control Systems*, 1967, ch. 5).
    """
    ps = sha.supply_pressure - sha.return_pressure
    if not 0.0 <= load_pressure < ps:
        from ..errors import ParameterError
        raise ParameterError(
            f"load_pressure = {load_pressure:g} Pa is out of range; allowed [0, {ps:g}) Pa "
            f"(below supply minus return pressure)")
    r = math.sqrt(1.0 - load_pressure / ps)
    k_q = sha.flow_gain * r
    x_sv0 = sha.total_flow_pressure * load_pressure / k_q
    k_c = sha.flow_pressure_gain + sha.flow_gain * x_sv0 / (2.0 * ps * r)
    return k_q, k_c


def plant_matrices(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of the linear-valve plant from the packed vector; ``B`` columns
    ``[x_sv [m], u_m [V], F_air [N]]``.

    The one home of the plant matrices (Eq. 4-15 linearised), written with divisions
    (the right-hand side :func:`hasctl.plant.rhs.plant_rhs` multiplies by the packed
    reciprocals instead), so ``A x + B u`` equals the right-hand side to rounding
    when no limit acts (checked in the tests). The sampled-data discretisation
    (:mod:`hasctl.simulation.discrete`), :func:`linear_matrices` (and through it the
    linear model and the degraded modes) all build on it. Rows in the state layout
    of :mod:`hasctl.plant.layout` [SI/s].

    Parameters
    ----------
    p : ndarray
        Packed parameters (:func:`hasctl.plant.layout.pack_parameters`).
    """
    A = np.zeros((8, 8))
    B = np.zeros((8, 3))
    # SHA (Eq. 8-10)
    A[0, 1] = 1.0
    A[1, 0] = -p[lay.P_KS] / p[lay.P_MJ]
    A[1, 1] = -p[lay.P_BJ] / p[lay.P_MJ]
    A[1, 2] = p[lay.P_AREA] / p[lay.P_MJ]
    A[1, 6] = p[lay.P_KS] / p[lay.P_MJ]
    g = p[lay.P_G4EV]
    A[2, 1] = -g * p[lay.P_AREA]
    A[2, 2] = -g * (p[lay.P_KSC] + p[lay.P_KAC])  # k_ce at the operating point
    B[2, 0] = g * p[lay.P_KSQ]
    # EMA (Eq. 12-15)
    jn = p[lay.P_JN]
    A[3, 4] = 1.0
    A[4, 3] = -p[lay.P_KMS] / (p[lay.P_NFORCE] * jn)
    A[4, 4] = -p[lay.P_BM] * p[lay.P_NKIN] / jn
    A[4, 5] = p[lay.P_KT] / jn
    A[4, 6] = p[lay.P_KMS] / (p[lay.P_NFORCE] * jn)
    A[5, 4] = -p[lay.P_KE] * p[lay.P_NKIN] / p[lay.P_L]
    A[5, 5] = -p[lay.P_R] / p[lay.P_L]
    B[5, 1] = 1.0 / p[lay.P_L]
    # surface (Eq. 4-7)
    mc = p[lay.P_MC]
    A[6, 7] = 1.0
    A[7, 0] = p[lay.P_KS] / mc
    A[7, 3] = p[lay.P_KMS] / mc
    A[7, 6] = -(p[lay.P_KS] + p[lay.P_KMS] + p[lay.P_KAERO]) / mc
    B[7, 2] = -1.0 / mc
    return A, B


def linear_matrices(params: HASParameters, options: PlantOptions, *, sha: bool = True,
                    ema: bool = True, surface: str = "free", flow_gain: float | None = None,
                    flow_pressure: float | None = None
                    ) -> tuple[np.ndarray, np.ndarray, list[str], list[str]]:
    """State-space matrices (A, B, state names, input names) of a plant configuration.

    Parameters
    ----------
    params : HASParameters
        Parameter set (SI).
    options : PlantOptions
        Where the EMA efficiency enters (kinematic and force ratios N_kin,
        N_force [rad/m], :meth:`PlantOptions.ema_ratios`).
    sha, ema : bool
        Which actuators are attached.
    surface : {"free", "blocked"}
        ``"blocked"`` holds x_c = v_c = 0 (the surface states are removed).
    flow_gain, flow_pressure : float, optional
        Valve flow gain [m^2/s] and flow-pressure coefficient k_sc
        [m^3/(s*Pa)] to use instead of Table-5's (orifice operating point).

    Returns
    -------
    A : ndarray
    B : ndarray
    states : list of str
    inputs : list of str
    """
    p = pack_parameters(params, options)
    if flow_gain is not None:
        p[lay.P_KSQ] = flow_gain
    if flow_pressure is not None:
        p[lay.P_KSC] = flow_pressure
    # a detached actuator has no spring on the surface (Eq. 4)
    if not sha:
        p[lay.P_KS] = 0.0
    if not ema:
        p[lay.P_KMS] = 0.0
    A, B = plant_matrices(p)
    B[:, 0] *= p[lay.P_KSV]  # spool position x_sv = k_sv u_sv: the input is the valve current
    free = surface == "free"
    keep = ([0, 1, 2] if sha else []) + ([3, 4, 5] if ema else []) + ([6, 7] if free else [])
    inputs = (["u_sv"] if sha else []) + (["u_m"] if ema else []) + (["F_air"] if free else [])
    in_idx = {"u_sv": 0, "u_m": 1, "F_air": 2}
    A = A[np.ix_(keep, keep)]
    B = B[np.ix_(keep, [in_idx[n] for n in inputs])]
    return A, B, [_FULL[k] for k in keep], inputs


def output_matrix(params: HASParameters, states: list[str]) -> tuple[np.ndarray, list[str]]:
    """Output matrix C and names for the states plus theta_c and the forces.

    Parameters
    ----------
    params : HASParameters
        Parameter set (SI).
    states : list of str
        State names of the realisation.

    Returns
    -------
    C : ndarray
    outputs : list of str
        The states, then ``theta_c`` [rad] (if the surface is free), ``F_s``,
        ``F_m`` [N] (for attached actuators) and ``F_fight`` [N] (both attached).
    """
    n = len(states)
    idx = {name: k for k, name in enumerate(states)}
    rows = [np.eye(n)[k] for k in range(n)]
    outputs = list(states)
    if "x_c" in idx:
        r = np.zeros(n)
        r[idx["x_c"]] = 1.0 / params.surface.radius
        rows.append(r)
        outputs.append("theta_c")

    def force(pos, k):
        r = np.zeros(n)
        r[idx[pos]] = k
        if "x_c" in idx:
            r[idx["x_c"]] = -k
        return r

    f = {}
    if "x_s" in idx:
        f["F_s"] = force("x_s", params.sha.connection_stiffness)
    if "x_m" in idx:
        f["F_m"] = force("x_m", params.ema.connection_stiffness)
    for name, r in f.items():
        rows.append(r)
        outputs.append(name)
    if len(f) == 2:
        rows.append(f["F_s"] - f["F_m"])
        outputs.append("F_fight")
    return np.array(rows), outputs


def linear_model(params: HASParameters, options: PlantOptions, *, sha: bool = True,
                 ema: bool = True, surface: str = "free", load_pressure: float = 0.0
                ) -> ModelMatrices:
    """Matrices and signal names of a plant configuration (numpy only; :class:`Plant`
    wraps them in a ``control.StateSpace``).

    Parameters
    ----------
    params : HASParameters
        Parameter set (SI).
    options : PlantOptions
        Valve law, efficiency placement.
    sha, ema : bool
        Which actuators are attached.
    surface : {"free", "blocked"}
        Boundary condition at the attachment.
    load_pressure : float
        SHA operating load pressure [Pa] (orifice valve law only).

    Returns
    -------
    A, B, C, D : ndarray
    states, inputs, outputs : list of str
    """
    from ..errors import ParameterError, shorten
    if surface not in ("free", "blocked"):
        raise ParameterError(
            f"surface = {shorten(surface)} is not allowed; allowed: 'free', 'blocked'")
    kq = kc = None
    if options.valve_law == "orifice":
        kq, kc = orifice_coefficients(params.sha, load_pressure)
    elif load_pressure != 0.0:
        raise ParameterError(
            f"load_pressure = {load_pressure:g} Pa needs valve_law='orifice'; the "
            f"linear valve law has no operating-point dependence")
    A, B, states, inputs = linear_matrices(params, options, sha=sha, ema=ema, surface=surface,
                                           flow_gain=kq, flow_pressure=kc)
    C, outputs = output_matrix(params, states)
    D = np.zeros((C.shape[0], B.shape[1]))
    return A, B, C, D, states, inputs, outputs
