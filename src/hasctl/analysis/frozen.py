"""A strategy's controller with its gains frozen, as an LTI system, and its robustness.

The robustness standard of the comparison (docs/assumptions.md, "Evaluation
protocol") asks every strategy to meet the same loop-at-a-time requirement (gain and
phase margin) at **every frozen gain set it can reach**. This module provides

- :class:`FrozenGains`: the position PID gains of both loops and, when the force
  loops are on, the force PID gains of both actuators, all fixed;
- :func:`frozen_margins`: the margins of the loop broken at ``u_sv`` or ``u_m``
  with everything else closed (the other actuator's position loop **and both force
  loops**: Figure 5's ``e_fs = (F_s + F_m)/2 - F_s``, ``e_fm = (F_s + F_m)/2 - F_m``,
  each through ``C_f(s) = k_p + k_i/s + k_d s/(1 + s/omega_f)`` added to its
  actuator's input), assembled by :func:`hasctl.analysis.loop.frozen_loop` (the one loop
  assembler, re-exported here with its helpers);
- :func:`reachable_gain_sets`: the gain sets a strategy can reach: its gains if it
  does not schedule; otherwise every corner of the ranges mapped through the
  scheduler's whole output universe ``K' in [0.1, 1.15]`` (Eq. 21, ``K = K_min +
  K' (K_max - K_min)``: 64 corners of the six position gains, each combined with the
  force gains all at their lowest and all at their highest reachable values), the
  centre, and Latin-hypercube interior points;
- :func:`robustness`: the worst gain margin, phase margin and sensitivity peak of each
  loop over those sets, and whether the requirement holds at all of them.

The universe ``[0.1, 1.15]`` is that of Tables 2 and 4's consequent sets; the
centroid of the five sets cannot actually reach its ends (the centroid of the outer
sets alone is 0.18 and 0.95), so the reachable set used here is a superset: the
standard errs on the safe side.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..controllers.gains import GainSet
from ..controllers.ranges import KPRIME_UNIVERSE
from .interconnect import is_stable
from .loop import (  # noqa: F401  (the assembler's names stay importable from here)
    _MEASURED,
    MARGIN_GRID_NYQUIST_FRACTION,
    FrozenGains,
    _controller,
    _lti_block,
    _measurement_row,
    _plant,
    _variable,
    _visible,
    equivalent_poles,
    frozen_loop,
    loop_frequency_function,
    margin_grid,
    neutral_controller_modes,
    plant_visible_poles,
)
from .margins import margins_from_response

if TYPE_CHECKING:

    import control

    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions
    from .margins import LoopMargins
    from .requirements import Requirements

__all__ = ["FrozenGains", "frozen_gains", "frozen_loop", "frozen_margins",
           "neutral_controller_modes", "plant_visible_poles",
           "reachable_gain_sets", "robustness", "Robustness", "is_robust",
           "loop_frequency_function", "margin_grid", "equivalent_poles"]

_LOOPS = ("sha", "ema")


def frozen_gains(strategy: Strategy) -> FrozenGains:
    """The gains a non-scheduling strategy runs with (force loops at ``K' = 0.5``).

    Parameters
    ----------
    strategy : Strategy
        Any strategy; for a scheduling one this is its mid-range point.

    Returns
    -------
    FrozenGains
        Position gains in SI units (Kp [A/m] or [V/m], Ki [A/(m s)] or
        [V/(m s)], Kd [A s/m] or [V s/m]) and the force loops' gains.
    """
    force = None
    if strategy.force_loop:
        force = _force_at(strategy.force, 0.5, 0.5)
    return FrozenGains(_own_controllers(strategy, strategy.gains), force, "fixed gains",
                       _own_force(strategy))


def _own_force(strategy):
    """``(SHA, EMA)`` own LTI force controllers of a strategy, or None when it has none."""
    fc = (getattr(strategy, "sha_force_controller", None),
          getattr(strategy, "ema_force_controller", None))
    return None if fc == (None, None) else fc


def _own_controllers(strategy, gains):
    """``gains`` with the loops that run the strategy's own LTI blocks replaced."""
    if not getattr(strategy, "has_lti", False):
        return gains
    from ..controllers.lti import LoopControllers
    return LoopControllers.of(gains, strategy.sha_controller, strategy.ema_controller,
                              strategy.name)


def _force_at(fp, k_sha: float, k_ema: float):
    def at(name, k):
        lo, hi = getattr(fp, name)
        return lo + k * (hi - lo)
    return (tuple(at(f"sha_{z}", k_sha) for z in ("kp", "ki", "kd")),
            tuple(at(f"ema_{z}", k_ema) for z in ("kp", "ki", "kd")), fp.omega_d)


def reachable_gain_sets(strategy: Strategy, n_interior: int = 16, seed: int = 20231576
                        ) -> list[FrozenGains]:
    """Every frozen gain set the standard checks for a strategy (module docstring).

    Parameters
    ----------
    strategy : Strategy
        The strategy (its gains [A/m, ...], ranges and force ranges).
    n_interior : int
        Latin-hypercube interior points of a scheduled strategy (all twelve ``K'``
        drawn independently in the universe).
    seed : int
        Seed of the interior points.

    Returns
    -------
    list of FrozenGains
        One set for a fixed-gain strategy; ``64 x (2 or 1) + 1 + n_interior`` for a
        scheduled one.
    """
    if not strategy.fuzzy:
        return [frozen_gains(strategy)]
    lo_k, hi_k = KPRIME_UNIVERSE
    r = strategy.ranges
    out = []

    def position(ks):     # ks: six K' values (sha kp, ki, kd, ema kp, ki, kd)
        return r.gains_at(ks[:3], ks[3:])

    force_corners = [(lo_k, lo_k), (hi_k, hi_k)] if strategy.force_loop else [None]
    for ks in itertools.product((lo_k, hi_k), repeat=6):
        for fc in force_corners:
            force = None if fc is None else _force_at(strategy.force, *fc)
            tag = "".join("+" if k == hi_k else "-" for k in ks)
            ftag = "" if fc is None else (" force " + ("max" if fc[0] == hi_k else "min"))
            out.append(FrozenGains(_own_controllers(
                strategy, _with_corners(position(ks), strategy.gains)), force,
                f"K' corner {tag}{ftag}", _own_force(strategy)))
    mid = 0.5 * (lo_k + hi_k)
    out.append(FrozenGains(_own_controllers(strategy,
                                            _with_corners(position((mid,) * 6),
                                                          strategy.gains)),
                           _force_at(strategy.force, mid, mid) if strategy.force_loop
                           else None, "centre", _own_force(strategy)))
    rng = np.random.default_rng(seed)
    n = int(n_interior)
    if n > 0:
        # Latin hypercube in 12 dimensions: one stratum per point and dimension
        u = (np.argsort(rng.random((12, n)), axis=1).T + rng.random((n, 12))) / n
        ks_all = lo_k + u * (hi_k - lo_k)
        for j, ks in enumerate(ks_all):
            force = None
            if strategy.force_loop:
                fp = strategy.force
                force = (tuple(_lerp(getattr(fp, f"sha_{z}"), ks[6 + i])
                               for i, z in enumerate(("kp", "ki", "kd"))),
                         tuple(_lerp(getattr(fp, f"ema_{z}"), ks[9 + i])
                               for i, z in enumerate(("kp", "ki", "kd"))), fp.omega_d)
            out.append(FrozenGains(_own_controllers(
                strategy, _with_corners(position(ks[:6]), strategy.gains)), force,
                f"interior {j}", _own_force(strategy)))
    return out


def _lerp(pair, k):
    lo, hi = pair
    return lo + k * (hi - lo)


def _with_corners(g: GainSet, base: GainSet) -> GainSet:
    """``g`` with the derivative corners of ``base`` (the ranges carry kp, ki, kd only)."""
    return dataclasses.replace(
        g, sha=dataclasses.replace(g.sha, omega_d=base.sha.omega_d),
        ema=dataclasses.replace(g.ema, omega_d=base.ema.omega_d))


def frozen_margins(lin: control.StateSpace, params: HASParameters, fg: FrozenGains,
                   loop: str = "sha", w: np.ndarray | None = None, quick: bool = True,
                   dt: float | None = None) -> LoopMargins:
    """Loop-at-a-time margins of one frozen gain set.

    Parameters
    ----------
    lin : control.StateSpace
        Coupled linear plant (SI).
    params : HASParameters
        Its parameters.
    fg : FrozenGains
        The frozen controller.
    loop : {"sha", "ema"}
        Broken loop.
    w : ndarray, optional
        Frequency grid [rad/s].
    quick : bool
        Coarser default grid.
    dt : float, optional
        Sample period [s]: margins of the discrete-time loop as implemented (default
        grid up to the Nyquist frequency, :func:`margin_grid`); None: continuous.

    Returns
    -------
    LoopMargins
        With ``stable`` from the closed-loop poles.
    """
    A, b, c, d, A_cl = frozen_loop(lin, params, fg, loop, dt)
    w = margin_grid(dt, quick) if w is None else w
    return margins_from_response(loop_frequency_function(A, b, c, d, dt), w,
                                 name=f"{loop} ({fg.label})", quick=quick,
                                 poles=plant_visible_poles(A_cl, fg, dt))


@dataclass(frozen=True)
class Robustness:
    """Worst-case margins of a strategy over its reachable frozen gain sets.

    Attributes
    ----------
    worst : dict
        ``{"sha"|"ema": {"gain_margin_db", "phase_margin_deg", "sensitivity_peak",
        "worst_gain_margin_at", "worst_phase_margin_at"}}``: gain margin [dB],
        phase margin [deg], sensitivity peak Ms [-] and the gain sets where the
        worst margins occur.
    n_sets : int
        Gain sets checked.
    all_stable : bool
        Every closed loop strictly stable.
    meets : bool
        Every loop of every set meets the requirement (and is stable).
    sample_time_s : float or None
        The loop the margins are of: discrete-time at this period [s], or None for
        continuous-time.
    """

    worst: dict
    n_sets: int
    all_stable: bool
    meets: bool
    sample_time_s: float | None = None

    def to_dict(self) -> dict:
        """JSON-ready (infinite margins as None)."""
        def clean(v):
            return None if isinstance(v, float) and not math.isfinite(v) else v
        return {"n_gain_sets": self.n_sets, "all_stable": self.all_stable,
                "meets_requirement": self.meets, "sample_time_s": self.sample_time_s,
                **{k: {q: clean(v) for q, v in d.items()} for k, d in self.worst.items()}}


def robustness(strategy: Strategy, params: HASParameters, options: PlantOptions | None = None,
               requirements: Requirements | None = None, n_interior: int = 16,
               w: np.ndarray | None = None) -> Robustness:
    """Worst-case loop-at-a-time margins over every frozen gain set a strategy can reach.

    Parameters
    ----------
    strategy : Strategy
        The strategy.
    params : HASParameters
        Plant parameters (SI).
    options : PlantOptions, optional
        Plant options.
    requirements : Requirements, optional
        Default GM >= 6 dB, PM >= 45 deg
        (:data:`hasctl.analysis.requirements.DEFAULT_REQUIREMENTS`).
    n_interior : int
        Interior points of a scheduled strategy.
    w : ndarray, optional
        Frequency grid [rad/s] (default the quick margin grid, :func:`margin_grid`).

    Returns
    -------
    Robustness
        Of the loop the requirements name (``requirements.sample_time_s``: the
        discrete-time loop as implemented at that period, by default the 10 kHz loop;
        None: the continuous-time loop).
    """
    from ..plant import Plant
    from .requirements import DEFAULT_REQUIREMENTS
    req = DEFAULT_REQUIREMENTS if requirements is None else requirements
    dt = req.sample_time_s
    lin = (Plant(params) if options is None else Plant(params, options)).linear()
    sets = reachable_gain_sets(strategy, n_interior)
    worst: dict[str, dict[str, Any]] = {
        k: {"gain_margin_db": math.inf, "phase_margin_deg": math.inf, "sensitivity_peak": 0.0,
            "worst_gain_margin_at": "", "worst_phase_margin_at": ""} for k in _LOOPS}
    all_stable = True
    meets = True
    for fg in sets:
        for loop in _LOOPS:
            m = frozen_margins(lin, params, fg, loop, w=w, dt=dt)
            wk = worst[loop]
            gm = m.gain_margin_db if math.isfinite(m.gain_margin_db) else math.inf
            if gm < wk["gain_margin_db"]:
                wk["gain_margin_db"], wk["worst_gain_margin_at"] = gm, fg.label
            if m.phase_margin_deg < wk["phase_margin_deg"]:
                wk["phase_margin_deg"], wk["worst_phase_margin_at"] = m.phase_margin_deg, \
                    fg.label
            wk["sensitivity_peak"] = max(wk["sensitivity_peak"], m.sensitivity_peak)
            stable = bool(m.stable)
            all_stable &= stable
            meets &= stable and gm >= req.gain_margin_db and \
                m.phase_margin_deg >= req.phase_margin_deg
    return Robustness(worst, len(sets), all_stable, meets, dt)


def is_robust(strategy: Strategy, lin: control.StateSpace, params: HASParameters,
              requirements: Requirements, n_interior: int = 0, w: np.ndarray | None = None) -> bool:
    """True if every reachable frozen gain set meets the requirement (stops at the first
    failure: the tuning constraint).

    Parameters
    ----------
    strategy : Strategy
        Candidate.
    lin : control.StateSpace
        Coupled linear plant (SI).
    params : HASParameters
        Its parameters.
    requirements : Requirements
        GM [dB] and PM [deg] limits, and the loop they are read on
        (``sample_time_s``: discrete at that period [s], or None: continuous).
    n_interior : int
        Interior points (corners and centre always).
    w : ndarray, optional
        Frequency grid [rad/s] (default :func:`margin_grid`, quick).

    Returns
    -------
    bool
    """
    dt = requirements.sample_time_s
    w = margin_grid(dt, True) if w is None else w
    for fg in reachable_gain_sets(strategy, n_interior):
        for loop in _LOOPS:
            A, b, c, d, A_cl = frozen_loop(lin, params, fg, loop, dt)
            if not is_stable(plant_visible_poles(A_cl, fg, dt)):
                return False
            m = margins_from_response(loop_frequency_function(A, b, c, d, dt), w, quick=True)
            if not (m.gain_margin_db >= requirements.gain_margin_db
                    and m.phase_margin_deg >= requirements.phase_margin_deg):
                return False
    return True
