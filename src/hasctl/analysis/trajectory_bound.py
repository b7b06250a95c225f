"""How fast a trajectory both actuators can follow: the bound on omega_tr (paper Section 4.1).

The paper sets the trajectory generator "at a frequency that both SHA and EMA can
follow". Three limits make that precise (docs/assumptions.md, "Evaluation protocol");
the bound is the smallest:

1. **Rate authority.** The unsaturated generator (Eq. 17) answers a step of height
   ``X`` with a peak velocity ``X omega_tr p(zeta_tr)``, where ``p(zeta)`` is the peak
   of the normalised step response's derivative (:func:`peak_velocity_factor`,
   ``p(1) = 1/e``). It must not exceed the slower actuator's no-load speed at its input
   limit: the SHA's ``k_sv i_sv,max k_sq / A_j`` (full valve current, Eq. 8-10), the
   EMA's ``u_m,max / (k_e N_kin)`` (full voltage, Eq. 13-15).
2. **Feed-forward demand.** On the evaluation step, the feed-forward's valve current
   and motor voltage (Eq. 18-19 along the generated trajectory, its velocity and
   acceleration limits included) must stay within ``i_sv,max`` and ``u_m,max``: the
   largest such ``omega_tr`` (bisection, :func:`feedforward_bound`).
3. **Feedback bandwidth.** No faster than the slower position loop can follow on its
   own: the -3 dB bandwidth of ``x/x_ref`` of each actuator's PID loop with the other
   actuator detached (surface free), at the given gains (:func:`loop_bandwidths`).

Each bound is evaluated at the lowest damping of the search box (the most
demanding).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..controllers.design import DesignModel
    from ..controllers.gains import GainSet
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions
    from ..simulation.scenarios import Scenario

__all__ = ["peak_velocity_factor", "no_load_speeds", "rate_bound", "feedforward_bound",
           "loop_bandwidths", "omega_tr_bound"]


def peak_velocity_factor(zeta: float) -> float:
    """Peak of ``v(t) / (X omega)`` for the step response of ``omega^2/(s^2 + 2 zeta omega s +
    omega^2)`` [-].

    Parameters
    ----------
    zeta : float
        Damping ratio [-], > 0.

    Returns
    -------
    float
        ``exp(-zeta t*/sqrt(1 - zeta^2)) ...`` in closed form: for ``zeta < 1`` the peak is
        at ``omega_d t* = atan(sqrt(1 - zeta^2)/zeta)`` and equals
        ``exp(-zeta atan(sqrt(1-zeta^2)/zeta)/sqrt(1-zeta^2))``; ``1/e`` at ``zeta = 1``;
        for ``zeta > 1`` the peak of the difference of the two exponentials.
    """
    z = float(zeta)
    if abs(z - 1.0) < 1e-9:
        return math.exp(-1.0)
    if z < 1.0:
        s = math.sqrt(1.0 - z * z)
        return math.exp(-z * math.atan2(s, z) / s)
    s = math.sqrt(z * z - 1.0)
    p1, p2 = z - s, z + s          # poles / omega (both > 0)
    t = math.log(p2 / p1) / (p2 - p1)
    return (math.exp(-p1 * t) - math.exp(-p2 * t)) / (2.0 * s)


def no_load_speeds(params: HASParameters, options: PlantOptions) -> dict:
    """No-load speed of each actuator at its input limit [m/s].

    Parameters
    ----------
    params : HASParameters
        Parameter set (SI).
    options : PlantOptions
        Efficiency placement (the EMA's N_kin).

    Returns
    -------
    dict
        ``{"sha": k_sv i_sv,max k_sq / A_j, "ema": u_m,max / (k_e N_kin)}`` [m/s].
    """
    s, e = params.sha, params.ema
    n_kin, _ = options.ema_ratios(e)
    return {"sha": s.valve_gain * s.max_current * s.flow_gain / s.piston_area,
            "ema": e.max_voltage / (e.back_emf_constant * n_kin)}


def rate_bound(params: HASParameters, options: PlantOptions, step_m: float, zeta: float) -> float:
    """Largest omega_tr [rad/s] whose unsaturated step velocity the slower actuator follows.

    Parameters
    ----------
    params : HASParameters
        Parameter set (SI).
    options : PlantOptions
        Plant options.
    step_m : float
        Step height at the attachment [m] (``r_c theta``).
    zeta : float
        Damping ratio of the generator [-].

    Returns
    -------
    float
        ``min(v_sha, v_ema) / (step_m p(zeta))`` [rad/s].
    """
    v = min(no_load_speeds(params, options).values())
    return v / (abs(step_m) * peak_velocity_factor(zeta))


def _ff_peaks(omega, zeta, design, scenario):
    from ..controllers.strategies import structure
    from ..controllers.trajectory import TrajectoryParams
    from ..simulation.engine import simulate
    st = structure("pid+traj+ff").replace(
        trajectory_params=TrajectoryParams(omega=omega, zeta=zeta))
    r = simulate(scenario, st, design.params, design.options)
    return float(np.max(np.abs(r.signal("u_ff_sv")))), float(np.max(np.abs(r.signal("u_ff_m"))))


def feedforward_bound(design: DesignModel, scenario: Scenario, zeta: float,
                      omega_max: float = 1000.0, rtol: float = 1e-3) -> float:
    """Largest omega_tr [rad/s] whose feed-forward on ``scenario`` stays within the limits.

    The feed-forward depends on the trajectory only (Eq. 18-19 along it, with the
    predicted load share), so one run of the ``pid+traj+ff`` structure per trial value
    measures it exactly.

    Parameters
    ----------
    design : DesignModel
        The controller's design model (its parameters and options).
    scenario : Scenario
        The evaluation step (its load switched off inside: the feed-forward does not
        see it in the predicted-share mode).
    zeta : float
        Damping ratio [-].
    omega_max : float
        Upper end of the search [rad/s]; returned if even it stays within the limits.
    rtol : float
        Relative width of the final bisection bracket [-].

    Returns
    -------
    float
        [rad/s]
    """
    import dataclasses
    sc = scenario.replace(load=dataclasses.replace(scenario.load, enabled=False))
    lim_i, lim_u = design.params.sha.max_current, design.params.ema.max_voltage

    def ok(w):
        i_pk, u_pk = _ff_peaks(w, zeta, design, sc)
        return i_pk <= lim_i and u_pk <= lim_u
    if ok(omega_max):
        return omega_max
    lo, hi = 1.0, omega_max
    if not ok(lo):
        return 0.0
    while hi - lo > rtol * lo:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def loop_bandwidths(params: HASParameters, options: PlantOptions, gains: GainSet) -> dict:
    """-3 dB bandwidth of each actuator's position loop alone (other detached) [rad/s].

    Parameters
    ----------
    params, options : HASParameters, PlantOptions
        Parameter set (SI) and plant options.
    gains : GainSet
        PID gains [A/m, V/m, ...].

    Returns
    -------
    dict
        ``{"sha": ..., "ema": ...}`` [rad/s], from the closed loop ``C P / (1 + C P)``
        with ``P = x/u`` of :func:`hasctl.analysis.interconnect.broken_loop` (detached).
    """
    from ..plant import Plant
    from .frequency import bandwidth, log_grid, response_function
    from .interconnect import broken_loop
    plant = Plant(params, options)
    w = log_grid(1e-1, 1e4, 4000)
    out = {}
    for loop in ("sha", "ema"):
        sys = broken_loop(plant, gains, loop, "detached")
        L = response_function(sys, 0, "L")(w)
        T = L / (1.0 + L)
        out[loop] = bandwidth(w, T)
    return out


def omega_tr_bound(design: DesignModel, gains: GainSet, scenario: Scenario, zeta: float) -> dict:
    """The three bounds and the resulting largest omega_tr (module docstring).

    Parameters
    ----------
    design : DesignModel
        Parameters and options the bound is derived from (the nominal model).
    gains : GainSet
        PID gains of the bandwidth bound [A/m, V/m, ...].
    scenario : Scenario
        The evaluation step (its amplitude [rad] sets the step height ``r_c theta``).
    zeta : float
        Lowest damping of the search box [-].

    Returns
    -------
    dict
        ``rate_rad_s``, ``feedforward_rad_s``, ``bandwidth_sha_rad_s``,
        ``bandwidth_ema_rad_s``, ``no_load_speed_sha_m_s``, ``no_load_speed_ema_m_s``
        and ``omega_max_rad_s`` (their minimum).
    """
    p, o = design.params, design.options
    step = scenario.command.amplitude * p.surface.radius
    v = no_load_speeds(p, o)
    bw = loop_bandwidths(p, o, gains)
    out = {"no_load_speed_sha_m_s": v["sha"], "no_load_speed_ema_m_s": v["ema"],
           "rate_rad_s": rate_bound(p, o, step, zeta),
           "feedforward_rad_s": feedforward_bound(design, scenario, zeta),
           "bandwidth_sha_rad_s": bw["sha"], "bandwidth_ema_rad_s": bw["ema"]}
    out["omega_max_rad_s"] = min(out["rate_rad_s"], out["feedforward_rad_s"],
                                 bw["sha"], bw["ema"])
    return out
