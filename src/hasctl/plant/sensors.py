"""The sensor layer: what the flight-control computer measures of the plant.

The controllers never read the plant's state or its parameters; they read the
measurement vector ``y`` (layout :data:`hasctl.plant.layout.MEAS_NAMES`) that
:func:`measure` writes once per controller sample from the true state:

========  ======  =====================================================
``x_s``   m       SHA piston position (LVDT)
``x_m``   m       EMA screw position (LVDT / resolver)
``F_s``   N       SHA attachment force (load cell), ``k_s (x_s - x_c)``
``F_m``   N       EMA attachment force (load cell), ``k_ms (x_m - x_c)``
``v_s``   m/s     SHA piston velocity
``v_m``   m/s     EMA screw velocity
========  ======  =====================================================

The forces are the true plant's (:func:`hasctl.plant.rhs.actuator_forces`
with the plant's stiffnesses), not the controller's estimate.

Realistic sensors (:class:`SensorModel`, the scenario's ``sensors``): after
:func:`measure`, :func:`corrupt` adds white noise to the four channels the
controllers read (:data:`SENSOR_CHANNELS`: the two positions and the two forces) and
then rounds each to its quantisation step (round to nearest). The velocity channels
stay ideal: no controller reads them (:mod:`hasctl.controllers.kernels.step`). The
noise enters only the controller's measurements, never the plant's state.

The default is ideal sensors (no noise, no quantisation: every number as before);
:meth:`SensorModel.typical` is the protocol's level (``docs/model.md``, "Sensors"),
stated per sample at the 10 kHz loop rate and as the equivalent one-sided density
``rms / sqrt(f_s / 2)``:

========================  =========================  ===================  ==============
channel                   white noise, RMS/sample    density at 10 kHz    quantisation
========================  =========================  ===================  ==============
positions (LVDT)          2.5e-6 m (0.01 % of        3.5e-8 m/sqrt(Hz)    16 bit over
                          +-25 mm)                                        +-25 mm: 0.763 um
forces (load cells)       10 N (0.02 % of +-50 kN)   0.14 N/sqrt(Hz)      16 bit over
                                                                          +-50 kN: 1.53 N
velocities                ideal (not read)           -                    -
========================  =========================  ===================  ==============

The noise sequence is a pure function of ``(seed, channel, sample index)``:
:func:`noise_samples` draws channel ``c`` from ``numpy.random.default_rng([seed, c])``,
so channels are independent, a run's first samples do not depend on its length,
and the same seed gives the bit-identical run.
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from .layout import IX_VM, IX_VS, IX_XM, IX_XS, IY_FM, IY_FS, IY_VM, IY_VS, IY_XM, IY_XS
from .rhs import actuator_forces
from .sensor_model import (
    N_SENSOR,
    SENSOR_CHANNELS,
    SENSOR_PRESETS,
    SensorModel,
    noise_samples,
    quantise_array,
)

__all__ = ["measure", "corrupt", "quantise", "SensorModel", "SENSOR_CHANNELS",
           "SENSOR_PRESETS", "noise_samples", "quantise_array"]

assert (IY_XS, IY_XM, IY_FS, IY_FM) == tuple(range(N_SENSOR))


@njit
def measure(x: np.ndarray, p: np.ndarray, y: np.ndarray) -> None:
    """Write the measurement vector of state ``x`` into ``y`` (ideal sensors).

    Parameters
    ----------
    x : ndarray, shape (8,)
        True plant state [SI].
    p : ndarray
        The *plant's* packed parameters (the forces are physical).
    y : ndarray, shape (N_MEAS,)
        Output: ``[x_s [m], x_m [m], F_s [N], F_m [N], v_s [m/s], v_m [m/s]]``.
    """
    f_s, f_m = actuator_forces(x, p)
    y[IY_XS] = x[IX_XS]
    y[IY_XM] = x[IX_XM]
    y[IY_FS] = f_s
    y[IY_FM] = f_m
    y[IY_VS] = x[IX_VS]
    y[IY_VM] = x[IX_VM]


@njit
def quantise(v: float, q: float) -> float:
    """``v`` rounded to the nearest multiple of ``q`` (halves up); ``q <= 0``: ``v``.

    Parameters
    ----------
    v : float
        Value [channel unit, m or N].
    q : float
        Quantisation step [same unit]; 0 for none.

    Returns
    -------
    float
        ``floor(v / q + 0.5) q`` [same unit].
    """
    if q > 0.0:
        return np.floor(v / q + 0.5) * q
    return v


@njit
def corrupt(y: np.ndarray, noise: np.ndarray, k: int, quanta: np.ndarray) -> None:
    """Add sample ``k``'s noise to the channels of :data:`SENSOR_CHANNELS`, then quantise.

    Parameters
    ----------
    y : ndarray, shape (N_MEAS,)
        Ideal measurements (:func:`measure`), changed in place [SI].
    noise : ndarray, shape (n_samples, 4)
        Noise of every sample and channel (:func:`noise_samples`) [m, m, N, N].
    k : int
        Sample index [-].
    quanta : ndarray, shape (4,)
        Quantisation step of each channel [m, m, N, N] (0: none).
    """
    for c in range(N_SENSOR):
        y[c] = quantise(y[c] + noise[k, c], quanta[c])
