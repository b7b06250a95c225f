"""The physical envelope of the plant: where a run that leaves it is declared diverged.

A closed loop that is unstable but stays finite until the end of a run would give
metrics of order 1e52 and exit 0. The engine therefore checks every state against a
bound at every sample; the first state outside stops the run with a
:class:`~hasctl.errors.SimulationError` naming the time, the state, its value and
the bound, so that nothing from such a run reaches a metric, a CSV, a report or a
tuning cost (a tuning candidate that diverges counts as infeasible).

The bounds are far beyond anything the hardware can do, so that no physical run comes
near them (docs/reliability.md, "Divergence envelope")::

    travel (half a turn)   |x_s|, |x_m|, |x_c| <= pi r_c
    velocities             |v_s|, |v_m|, |v_c| <= 100 v_nl   (v_nl: the faster no-load speed)
    SHA load pressure      |p_f|               <= 10 p_s
    EMA armature current   |i_m|               <= 100 i_m,max

with the no-load speeds ``v_nl,SHA = k_sq x_sv,max / A_j`` (full spool opening, no
load, Eq. 9-10) and ``v_nl,EMA = u_m,max / (k_e N_kin)`` (full voltage, no load,
Eq. 13-15); for Table 5, ``pi r_c`` = 0.314 m, ``v_nl`` = 1.48 m/s (EMA), ``10 p_s`` =
207 MPa, ``100 i_m,max`` = 4 kA. A stored energy bound follows from these (kinetic
and hydraulic energy are bounded by the velocity and pressure bounds), so no
separate energy test is needed. The bounds hold with the limits switched off too:
without them a run can leave the physical envelope, and is then stopped.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..plant.layout import N_STATES, STATE_NAMES, STATE_UNITS

if TYPE_CHECKING:
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions

__all__ = ["ENVELOPE_FACTORS", "divergence_bounds", "describe_crossing"]

ENVELOPE_FACTORS = {"travel_half_turns": 0.5, "velocity": 100.0, "pressure": 10.0,
                    "current": 100.0}
"""Multipliers of the envelope: travel in turns of the surface (0.5: pi r_c), velocity
over the no-load speed, pressure over the supply pressure, current over the limit."""


def no_load_speeds(params, options) -> tuple[float, float]:
    """No-load speeds of the SHA and the EMA [m/s].

    Parameters
    ----------
    params : HASParameters
        Parameter set (SI).
    options : PlantOptions
        Efficiency placement (the EMA's kinematic ratio).

    Returns
    -------
    tuple of float
        ``(k_sq x_sv,max / A_j, u_m,max / (k_e N_kin))`` [m/s].
    """
    s, e = params.sha, params.ema
    n_kin, _ = options.ema_ratios(e)
    return (s.flow_gain * s.max_spool_stroke / s.piston_area,
            e.max_voltage / (e.back_emf_constant * n_kin))


def divergence_bounds(params: HASParameters, options: PlantOptions) -> np.ndarray:
    """Bound on ``|x_i|`` for each state of the plant (module docstring).

    Parameters
    ----------
    params : HASParameters
        The simulated plant's parameters (SI).
    options : PlantOptions
        Plant options.

    Returns
    -------
    ndarray, shape (8,)
        In the state units of :mod:`hasctl.plant.layout` ([m], [m/s], [Pa], [A]).
    """
    f = ENVELOPE_FACTORS
    travel = 2.0 * math.pi * f["travel_half_turns"] * params.surface.radius
    v = f["velocity"] * max(no_load_speeds(params, options))
    p = f["pressure"] * params.sha.supply_pressure
    i = f["current"] * params.ema.max_current
    b = np.array([travel, v, p, travel, v, i, travel, v])
    assert b.shape == (N_STATES,)
    return b


def describe_crossing(t: float, state: int, value: float, bound: float) -> str:
    """The message of a run stopped at the envelope.

    Parameters
    ----------
    t : float
        Time of the sample [s].
    state : int
        Index of the state (:data:`hasctl.plant.layout.STATE_NAMES`).
    value, bound : float
        The state's value and its bound, in its unit.

    Returns
    -------
    str
    """
    name, unit = STATE_NAMES[state], STATE_UNITS[state]
    return (f"simulation diverged: {name} = {value:.4g} {unit} at t = {t:.6g} s is outside "
            f"the physical envelope |{name}| <= {bound:.4g} {unit} "
            "(hasctl.simulation.divergence); no result is returned")
