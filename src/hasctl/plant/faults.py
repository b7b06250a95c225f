"""Fault models of the plant and of the sensor layer, as compiled functions.

The equations are in docs/model.md, section 'Faults'; the scenario data (the
:class:`~hasctl.simulation.fault_spec.Fault` dataclass, its kinds, the TOML table) are in
:mod:`hasctl.simulation.fault_spec`. This module holds the one layout of the packed fault
vector ``fp`` that the engine's loop reads, the kind codes, and the compiled pieces:

- :func:`faulted_rhs` - the right-hand side of the faulted plant (supply loss, EMA
  power loss with open or shorted windings, jammed screw): :func:`plant_rhs` with the
  faulted terms replaced;
- (:func:`hasctl.simulation.plant_step.fault_rk4_step` integrates it with RK4 after
  the onset);
- :func:`fault_onset` - the state changes at the onset sample (a seized screw stops,
  open windings carry no current);
- :func:`sensor_fault` - bias, drift or a stuck value on the measured SHA or EMA
  position (what the controller reads; the plant is untouched);
- :func:`passivate` - the lane modes the flight-control computer commands
  (docs/model.md, 'Monitoring and reconfiguration'): the SHA's mode valve to bypass
  (damping mode), the EMA's drive inhibited (free-wheeling, the standby EMA) or the EMA
  declutched (a failed EMA, jammed or not); :func:`hasctl.simulation.engine` calls it
  at a reconfiguration and for the standby lane of active/standby operation.

The faulted right-hand side reads the *fault* (its kind, once ``fp[F_ON]`` is set at
the onset sample) and the *commanded lane modes* (``fp[F_BYPASS]``, ``fp[F_INHIBIT]``,
``fp[F_DECLUTCH]``), kept apart so that switching a standby lane back on never removes
a fault.

Timing rule (docs/model.md, 'Faults'): a fault acts from the first controller sample
``t_k = k dt >= t_f``; its onset sample index is ``F_K0``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._jit import njit
from .layout import (
    IU_M,
    IX_IM,
    IX_PF,
    IX_VC,
    IX_VM,
    IX_VS,
    IX_XC,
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

if TYPE_CHECKING:
    import numpy as np

__all__ = ["N_FAULT", "F_KIND", "F_K0", "F_SIZE", "F_GB", "F_HOLD", "F_T0", "F_ON",
           "F_BYPASS", "F_INHIBIT", "F_DECLUTCH", "FAULT_CODES", "PLANT_FAULTS",
           "SENSOR_FAULTS", "VALVE_BIAS", "faulted_rhs", "fault_onset", "sensor_fault",
           "passivate", "reconfigure", "modes_commanded"]

# packed fault vector (one per run; F_HOLD, F_ON and the lane modes are written by the loop)
F_KIND, F_K0, F_SIZE, F_GB, F_HOLD, F_T0, F_ON, F_BYPASS, F_INHIBIT, F_DECLUTCH = range(10)
N_FAULT = 10
"""Length of the packed fault vector: kind code [-], onset sample index [-], size [fault
unit], bypass conductance ``1/R_b`` [m^3/(s*Pa)], held measurement [m], onset time [s],
fault acting (0/1), commanded lane modes (0/1): SHA bypass (damping mode), EMA drive
inhibited (free-wheeling), EMA declutched."""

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
def faulted_rhs(x: np.ndarray, u: np.ndarray, p: np.ndarray, fp: np.ndarray, dx: np.ndarray
               ) -> None:
    """Write d(state)/dt of the faulted or reconfigured plant into ``dx`` (docs/model.md,
    'Faults' and 'Monitoring and reconfiguration').

    Parameters
    ----------
    x : ndarray, shape (8,)
        State [SI].
    u : ndarray, shape (3,)
        ``[u_sv [A], u_m [V], F_air [N]]``; with the EMA unpowered ``u_m`` is ignored.
    p : ndarray
        Packed plant parameters.
    fp : ndarray, shape (N_FAULT,)
        Packed fault: its kind acts once ``fp[F_ON]`` is set; the commanded lane modes
        ``fp[F_BYPASS]``, ``fp[F_INHIBIT]``, ``fp[F_DECLUTCH]`` act whenever set. All
        clear: the healthy :func:`plant_rhs`.
    dx : ndarray, shape (8,)
        Output [SI/s].

    Notes
    -----
    Damping mode (``sha-supply-loss`` or the bypass commanded): the valve flow ``Q`` of
    Eq. 9 is replaced by the bypass flow ``-p_f / R_b`` (``fp[F_GB] = 1/R_b``, the whole
    chamber-to-chamber path with the cross-piston leakage inside it); compressibility as
    in Eq. 10. Open windings (``ema-power-loss`` or the drive inhibited): ``i_m' = 0``
    (the current is zeroed when the mode starts). ``ema-power-loss-shorted``: ``u_m = 0``
    with the armature circuit intact and no drive current limiter. ``ema-jam``:
    ``x_m' = v_m' = 0``. Declutched: the EMA's rod follows the attachment with no force
    (``x_m = x_c``, ``v_m = v_c`` from the declutch on, :func:`passivate`), so
    ``x_m' = v_c``, ``v_m' = v_c'`` and ``F_m = k_ms (x_m - x_c) = 0`` exactly; the
    motor and screw behind the clutch are no longer part of the model.
    """
    on = fp[F_ON] != 0.0
    kind = int(fp[F_KIND]) if on else NONE
    declutch = fp[F_DECLUTCH] != 0.0
    damp = kind == SUPPLY_LOSS or fp[F_BYPASS] != 0.0
    open_w = kind == POWER_OPEN or fp[F_INHIBIT] != 0.0 or declutch
    short_w = kind == POWER_SHORT and not open_w
    if open_w or short_w:
        um = u[IU_M]
        u[IU_M] = 0.0
        plant_rhs(x, u, p, dx)
        u[IU_M] = um
    else:
        plant_rhs(x, u, p, dx)
    if damp:
        dx[IX_PF] = p[P_G4EV] * (-fp[F_GB] * x[IX_PF] - p[P_AREA] * x[IX_VS])
    if declutch:
        dx[IX_XM] = x[IX_VC]
        dx[IX_VM] = dx[IX_VC]
        dx[IX_IM] = 0.0
        return
    if open_w:
        dx[IX_IM] = 0.0
    elif short_w:
        dx[IX_IM] = (-p[P_KE] * p[P_NKIN] * x[IX_VM] - p[P_R] * x[IX_IM]) * p[P_INV_L]
    if kind == JAM:
        dx[IX_XM] = 0.0
        dx[IX_VM] = 0.0


@njit
def modes_commanded(fp: np.ndarray) -> bool:
    """True when a lane mode is commanded (``fp[F_BYPASS]``, ``F_INHIBIT``, ``F_DECLUTCH``).

    Parameters
    ----------
    fp : ndarray, shape (N_FAULT,)
        Packed fault.

    Returns
    -------
    bool
    """
    return fp[F_BYPASS] != 0.0 or fp[F_INHIBIT] != 0.0 or fp[F_DECLUTCH] != 0.0


@njit
def passivate(x: np.ndarray, fp: np.ndarray, lane: int, mode: int) -> None:
    """Command a lane mode (docs/model.md, 'Monitoring and reconfiguration'), in place.

    Parameters
    ----------
    x : ndarray, shape (8,)
        Plant state at the sample [SI]; changed by an EMA mode that cuts its current or
        declutches it.
    fp : ndarray, shape (N_FAULT,)
        Packed fault; its lane-mode entries are written.
    lane : int
        0 SHA, 1 EMA.
    mode : int
        1 passive (SHA: mode valve to bypass; EMA: drive inhibited, windings open,
        ``i_m = 0``), 2 EMA declutched (``i_m = 0``, the rod joins the attachment:
        ``x_m = x_c``, ``v_m = v_c``), 0 active again (clears the SHA bypass or the EMA
        inhibit; a declutch is permanent).
    """
    if lane == 0:
        fp[F_BYPASS] = 1.0 if mode != 0 else 0.0
        return
    if mode == 0:
        fp[F_INHIBIT] = 0.0
    elif mode == 1:
        fp[F_INHIBIT] = 1.0
        x[IX_IM] = 0.0
    else:
        fp[F_DECLUTCH] = 1.0
        x[IX_IM] = 0.0
        x[IX_XM] = x[IX_XC]
        x[IX_VM] = x[IX_VC]


@njit
def fault_onset(x: np.ndarray, fp: np.ndarray) -> None:
    """Apply the state change of the onset sample to ``x`` in place.

    Parameters
    ----------
    x : ndarray, shape (8,)
        Plant state at the onset sample [SI].
    fp : ndarray, shape (N_FAULT,)
        Packed fault; ``fp[F_ON]`` is set (the fault acts from here on).

    Notes
    -----
    ``ema-jam``: the screw seizes, ``v_m = 0`` (its kinetic energy is lost in the
    seizure); ``ema-power-loss`` (open windings): ``i_m = 0``. Other kinds: nothing.
    """
    fp[F_ON] = 1.0
    if fp[F_DECLUTCH] != 0.0:      # a declutched EMA: its faults no longer reach the surface
        return
    kind = int(fp[F_KIND])
    if kind == JAM:
        x[IX_VM] = 0.0
    elif kind == POWER_OPEN:
        x[IX_IM] = 0.0


@njit
def sensor_fault(y: np.ndarray, fp: np.ndarray, first: bool, t: float) -> None:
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


@njit
def reconfigure(x: np.ndarray, fp: np.ndarray, failed: int) -> None:
    """Passivate the failed lane and make the other one active (docs/model.md, 'Monitoring
    and reconfiguration'), in place.

    Parameters
    ----------
    x : ndarray, shape (8,)
        Plant state at the sample [SI].
    fp : ndarray, shape (N_FAULT,)
        Packed fault; its lane modes are written.
    failed : int
        0: the SHA failed (mode valve to bypass; a standby EMA's drive enabled);
        1: the EMA failed (declutched; a standby SHA's bypass closed).
    """
    if failed == 0:
        passivate(x, fp, 0, 1)
        passivate(x, fp, 1, 0)
    else:
        passivate(x, fp, 1, 2)
        passivate(x, fp, 0, 0)
