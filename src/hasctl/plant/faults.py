"""Fault models of the plant and of the sensor layer, as compiled functions.

The equations are in docs/model.md, section 'Faults'; the scenario data (the
:class:`~hasctl.simulation.faults.Fault` dataclass, its kinds, the TOML table) are in
:mod:`hasctl.simulation.faults`. This module holds the one layout of the packed fault
vector ``fp`` that the engine's loop reads, the kind codes, and the compiled pieces:

- :func:`faulted_rhs` - the right-hand side of the faulted plant (supply loss, EMA
  power loss with open or shorted windings, jammed screw): :func:`plant_rhs` with the
  faulted terms replaced;
- (:func:`hasctl.simulation.plant_step.fault_rk4_step` integrates it with RK4 after
  the onset);
- :func:`fault_onset` - the state changes at the onset sample (a seized screw stops,
  open windings carry no current);
- :func:`sensor_fault` - bias, drift or a stuck value on the measured SHA or EMA
  position (what the controller reads; the plant is untouched).

Timing rule (docs/model.md, 'Faults'): a fault acts from the first controller sample
``t_k = k dt >= t_f``; its onset sample index is ``F_K0``.
"""

from __future__ import annotations

from .._jit import njit
from .layout import (
    IU_M,
    IX_IM,
    IX_PF,
    IX_VM,
    IX_VS,
    IX_XM,
    IY_XM,
    IY_XS,
    P_AREA,
    P_G4EV,
    P_INV_L,
    P_KE,
    P_NKIN,
    P_R,
)
from .rhs import plant_rhs

__all__ = ["N_FAULT", "F_KIND", "F_K0", "F_SIZE", "F_GB", "F_HOLD", "F_T0", "FAULT_CODES",
           "PLANT_FAULTS", "SENSOR_FAULTS", "VALVE_BIAS", "faulted_rhs",
           "fault_onset", "sensor_fault"]

# packed fault vector (one per run; F_HOLD is written by the loop)
F_KIND, F_K0, F_SIZE, F_GB, F_HOLD, F_T0 = range(6)
N_FAULT = 6
"""Length of the packed fault vector: kind code [-], onset sample index [-], size [fault
unit], bypass conductance ``1/R_b`` [m^3/(s*Pa)], held measurement [m], onset time [s]."""

NONE = 0
SUPPLY_LOSS = 1
POWER_OPEN = 2
POWER_SHORT = 3
JAM = 4
SHA_BIAS = 5
EMA_BIAS = 6
SHA_DRIFT = 7
EMA_DRIFT = 8
SHA_STUCK = 9
EMA_STUCK = 10
VALVE_BIAS = 11

FAULT_CODES = {"sha-supply-loss": SUPPLY_LOSS, "ema-power-loss": POWER_OPEN,
               "ema-power-loss-shorted": POWER_SHORT, "ema-jam": JAM,
               "sha-sensor-bias": SHA_BIAS, "ema-sensor-bias": EMA_BIAS,
               "sha-sensor-drift": SHA_DRIFT, "ema-sensor-drift": EMA_DRIFT,
               "sha-sensor-stuck": SHA_STUCK, "ema-sensor-stuck": EMA_STUCK,
               "sha-valve-bias": VALVE_BIAS}
"""Kind name -> code of ``fp[F_KIND]`` (0: no fault)."""
PLANT_FAULTS = (SUPPLY_LOSS, POWER_OPEN, POWER_SHORT, JAM)
"""Codes that change the plant's equations (integrated with RK4 after the onset)."""
SENSOR_FAULTS = (SHA_BIAS, EMA_BIAS, SHA_DRIFT, EMA_DRIFT, SHA_STUCK, EMA_STUCK)
"""Codes that change a measured position only."""


@njit
def faulted_rhs(x, u, p, fp, dx):
    """Write d(state)/dt of the faulted plant into ``dx`` (docs/model.md, 'Faults').

    Parameters
    ----------
    x : ndarray, shape (8,)
        State [SI].
    u : ndarray, shape (3,)
        ``[u_sv [A], u_m [V], F_air [N]]``; for an EMA power loss ``u_m`` is ignored.
    p : ndarray
        Packed plant parameters.
    fp : ndarray, shape (N_FAULT,)
        Packed fault; ``fp[F_KIND]`` one of :data:`PLANT_FAULTS` (anything else: the
        healthy :func:`plant_rhs`).
    dx : ndarray, shape (8,)
        Output [SI/s].

    Notes
    -----
    ``sha-supply-loss``: the valve flow ``Q`` of Eq. 9 is replaced by the bypass flow
    ``-p_f / R_b`` (``fp[F_GB] = 1/R_b``, the whole chamber-to-chamber path with the
    cross-piston leakage inside it); compressibility as in Eq. 10.
    ``ema-power-loss`` (open windings): ``i_m' = 0`` (the current is zero from the
    onset, :func:`fault_onset`). ``ema-power-loss-shorted``: ``u_m = 0`` with the
    armature circuit intact and no drive current limiter. ``ema-jam``:
    ``x_m' = v_m' = 0``.
    """
    kind = int(fp[F_KIND])
    if kind == POWER_OPEN or kind == POWER_SHORT:
        um = u[IU_M]
        u[IU_M] = 0.0
        plant_rhs(x, u, p, dx)
        u[IU_M] = um
    else:
        plant_rhs(x, u, p, dx)
    if kind == SUPPLY_LOSS:
        dx[IX_PF] = p[P_G4EV] * (-fp[F_GB] * x[IX_PF] - p[P_AREA] * x[IX_VS])
    elif kind == POWER_OPEN:
        dx[IX_IM] = 0.0
    elif kind == POWER_SHORT:
        dx[IX_IM] = (-p[P_KE] * p[P_NKIN] * x[IX_VM] - p[P_R] * x[IX_IM]) * p[P_INV_L]
    elif kind == JAM:
        dx[IX_XM] = 0.0
        dx[IX_VM] = 0.0


@njit
def fault_onset(x, fp):
    """Apply the state change of the onset sample to ``x`` in place.

    Parameters
    ----------
    x : ndarray, shape (8,)
        Plant state at the onset sample [SI].
    fp : ndarray, shape (N_FAULT,)
        Packed fault.

    Notes
    -----
    ``ema-jam``: the screw seizes, ``v_m = 0`` (its kinetic energy is lost in the
    seizure); ``ema-power-loss`` (open windings): ``i_m = 0``. Other kinds: nothing.
    """
    kind = int(fp[F_KIND])
    if kind == JAM:
        x[IX_VM] = 0.0
    elif kind == POWER_OPEN:
        x[IX_IM] = 0.0


@njit
def sensor_fault(y, fp, first, t):
    """Corrupt the measured position of a sensor fault in place (after noise, quantisation).

    Parameters
    ----------
    y : ndarray, shape (N_MEAS,)
        Measurements of this sample [SI].
    fp : ndarray, shape (N_FAULT,)
        Packed fault; ``fp[F_HOLD]`` is written at the onset of a stuck sensor.
    first : bool
        True at the onset sample.
    t : float
        Sample time [s].

    Notes
    -----
    Bias: ``y + b`` [m]; drift: ``y + r (t - t_f)`` [m/s x s]; stuck: the value measured
    at the onset sample, held.
    """
    kind = int(fp[F_KIND])
    if kind == SHA_BIAS or kind == SHA_DRIFT or kind == SHA_STUCK:
        c = IY_XS
    elif kind == EMA_BIAS or kind == EMA_DRIFT or kind == EMA_STUCK:
        c = IY_XM
    else:
        return
    if kind == SHA_BIAS or kind == EMA_BIAS:
        y[c] += fp[F_SIZE]
    elif kind == SHA_DRIFT or kind == EMA_DRIFT:
        y[c] += fp[F_SIZE] * (t - fp[F_T0])
    else:
        if first:
            fp[F_HOLD] = y[c]
        y[c] = fp[F_HOLD]

