"""Frozen-gain analysis over the fuzzy gain-scheduling envelope.

The fuzzy schedulers move each PID gain inside ``[K_min, K_max]`` via
``K = (K_max - K_min) K' + K_min`` with ``K'`` in ``[0.1, 1.15]`` (Table 2,
Eq. 21/22; :class:`hasctl.controllers.GainRanges`). :func:`gain_envelope`
freezes the gains at every corner of ``K'`` in ``{0.1, 1.15}^6`` (all six
gains) and at interior points (a seeded Latin-hypercube sample), and computes
for each frozen set the loop-at-a-time margins of both loops and the stability
of the coupled closed loop.

Frozen-gain stability is necessary, NOT sufficient, for stability of the
time-varying (scheduled) loop: fast gain variation can destabilise a loop that
is stable for every frozen value.
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..controllers.lti import LoopControllers
from ..controllers.ranges import DEFAULT_RANGES, KPRIME_UNIVERSE, GainRanges
from ..plant import Plant
from .frequency import log_grid, response_function
from .frozen import (
    MARGIN_GRID_NYQUIST_FRACTION,
    FrozenGains,
    frozen_loop,
    loop_frequency_function,
    plant_visible_poles,
)
from .interconnect import broken_loop_direct, is_stable
from .margins import closed_loop_from_broken, json_float, margins_from_response
from .requirements import DEFAULT_REQUIREMENTS, Requirements

if TYPE_CHECKING:
    import control
    from matplotlib.figure import Figure

    from ..controllers.gains import GainSet

__all__ = ["GainEnvelope", "gain_envelope", "envelope_points", "STATEMENT"]

STATEMENT = ("Frozen-gain stability is necessary, not sufficient, for stability of the "
             "time-varying (fuzzy-scheduled) loop: a loop that is stable for every frozen "
             "gain can still be destabilised by fast gain variation.")

_NAMES = ("sha_kp", "sha_ki", "sha_kd", "ema_kp", "ema_ki", "ema_kd")


def envelope_points(n_interior: int = 64, seed: int = 20231576) -> tuple[np.ndarray, np.ndarray]:
    """Normalised gains ``K'`` to analyse: all 64 corners, the centre, interior samples.

    Parameters
    ----------
    n_interior : int
        Number of Latin-hypercube interior points (``scipy.stats.qmc``).
    seed : int
        Seed of the sample (fixed: reports are reproducible).

    Returns
    -------
    points : ndarray, shape (64 + 1 + n_interior, 6)
        ``K'`` of ``sha_kp, sha_ki, sha_kd, ema_kp, ema_ki, ema_kd`` [-].
    is_corner : ndarray of bool
    """
    lo, hi = KPRIME_UNIVERSE
    corners = np.array(list(itertools.product((lo, hi), repeat=6)))
    centre = np.full((1, 6), 0.5 * (lo + hi))
    pts = [corners, centre]
    if n_interior > 0:
        from scipy.stats import qmc
        pts.append(lo + (hi - lo) * qmc.LatinHypercube(d=6, seed=seed).random(n_interior))
    points = np.vstack(pts)
    is_corner = np.zeros(len(points), bool)
    is_corner[:len(corners)] = True
    return points, is_corner


class GainEnvelope:
    """Margins over the gain envelope (result of :func:`gain_envelope`).

    Attributes
    ----------
    points : ndarray, shape (n, 6)
        ``K'`` values [-] (columns ``sha_kp ... ema_kd``).
    is_corner : ndarray of bool
    gm_db, pm_deg, ms : dict of str -> ndarray
        Per loop (``"sha"``, ``"ema"``, other loop closed): gain margin [dB],
        phase margin [deg], peak sensitivity [-] at each point.
    stable : ndarray of bool
        Coupled closed loop (both loops closed) stable at each point.
    ranges : GainRanges
    requirements : Requirements
    """

    def __init__(self, points: Any, is_corner: Any, gm_db: Any, pm_deg: Any, ms: Any, stable: Any,
                 ranges: Any, requirements: Any) -> None:
        self.points, self.is_corner = points, is_corner
        self.gm_db, self.pm_deg, self.ms, self.stable = gm_db, pm_deg, ms, stable
        self.ranges, self.requirements = ranges, requirements

    def worst(self) -> dict:
        """Worst case per loop: min GM, min PM, max Ms and the ``K'`` where each occurs."""
        out = {}
        for loop in ("sha", "ema"):
            d: dict[str, Any] = {}
            for key, arr, fn in (("gain_margin_db", self.gm_db[loop], np.argmin),
                                 ("phase_margin_deg", self.pm_deg[loop], np.argmin),
                                 ("sensitivity_peak", self.ms[loop], np.argmax)):
                k = int(fn(arr))
                d[key] = json_float(arr[k])
                d[f"{key}_at_kprime"] = dict(zip(_NAMES, map(float, self.points[k]),
                                                 strict=True))
            d["meets_requirement_everywhere"] = bool(
                np.all(self.gm_db[loop] >= self.requirements.gain_margin_db)
                and np.all(self.pm_deg[loop] >= self.requirements.phase_margin_deg)
                and np.all(self.stable))
            out[loop] = d
        return out

    def to_dict(self) -> dict:
        """JSON-ready summary: counts, stability, worst cases, the ranges, the statement."""
        return {"n_points": int(len(self.points)), "n_corners": int(self.is_corner.sum()),
                "all_frozen_stable": bool(np.all(self.stable)),
                "n_unstable": int(np.sum(~self.stable)),
                "worst": self.worst(), "ranges": self.ranges.to_dict(),
                "kprime_universe": list(KPRIME_UNIVERSE), "statement": STATEMENT,
                "sample_time_s": self.requirements.sample_time_s}

    def plot(self, fig: Figure | None = None) -> control.ControlPlot:
        """PM vs GM of every frozen point for both loops (corners marked); returns a
        ``control.ControlPlot`` (``.figure``: the matplotlib Figure)."""
        import matplotlib.pyplot as plt

        from .._plotting import control_plot, legend_below
        fig = fig or plt.figure(figsize=(10, 5.2), layout="constrained")
        axs = fig.subplots(1, 2)
        for ax, loop in zip(axs, ("sha", "ema"), strict=True):
            gm = np.where(np.isfinite(self.gm_db[loop]), self.gm_db[loop], np.nan)
            for sel, lab, mk in ((self.is_corner, "corners", "s"),
                                 (~self.is_corner, "interior/centre", "o")):
                ax.scatter(gm[sel], self.pm_deg[loop][sel], s=12, marker=mk, label=lab)
            if np.any(~self.stable):
                ax.scatter(gm[~self.stable], self.pm_deg[loop][~self.stable], s=40,
                           facecolors="none", edgecolors="r", label="closed loop unstable")
            req = self.requirements
            ax.axvline(req.gain_margin_db, color="k", ls="--", lw=0.6,
                       label=f"required GM {req.gain_margin_db:g} dB")
            ax.axhline(req.phase_margin_deg, color="k", ls=":", lw=0.8,
                       label=f"required PM {req.phase_margin_deg:g} deg")
            ax.set_xlabel("gain margin [dB]")
            ax.set_ylabel("phase margin [deg]")
            ax.set_title(f"loop {loop} (other loop closed)")
            legend_below(ax, ncol=2, fontsize=7)
        fig.suptitle("frozen-gain envelope (necessary, not sufficient, for the scheduled loop)")
        return control_plot(fig, [list(axs)])


def gain_envelope(plant: Plant | None = None, ranges: GainRanges = DEFAULT_RANGES, *,
                  n_interior: int = 64, quick: bool = False,
                  requirements: Requirements = DEFAULT_REQUIREMENTS,
                  controllers: dict | None = None) -> GainEnvelope:
    """Frozen-gain margins and closed-loop stability over the fuzzy gain envelope.

    Parameters
    ----------
    plant : Plant, optional
        Default ``Plant()`` (Table 5).
    ranges : GainRanges
        ``[K_min, K_max]`` of each gain (default 0.5 .. 1.5 x hand-tuned).
    n_interior : int
        Interior Latin-hypercube points (in addition to the 64 corners and the centre).
    quick : bool
        Coarser frequency grid (1e-3 .. 1e5 rad/s, 1000 points instead of 2000).
    requirements : Requirements
        Limits used for ``meets_requirement_everywhere``, and the loop the margins are
        read on (``sample_time_s``: the discrete-time loop as implemented at that period
        [s], the default, on a grid from 1e-3 rad/s to just below Nyquist; None: the
        continuous-time loop).
    controllers : dict, optional
        ``{"sha": ..., "ema": ...}``: a loop's own LTI controller (or control LTI object,
        error -> command) replacing its frozen PID at every point (that loop is then not
        scheduled; :class:`hasctl.controllers.lti.LoopControllers`); in the discrete
        standard it runs as the compiled loop runs it (Tustin at the loop period, or its
        own discrete form).

    Returns
    -------
    GainEnvelope
    """
    plant = Plant() if plant is None else plant
    lin = plant.linear()
    points, is_corner = envelope_points(n_interior)
    dt = requirements.sample_time_s
    top = 1e5 if dt is None else min(1e5, MARGIN_GRID_NYQUIST_FRACTION * math.pi / dt)
    w = log_grid(1e-3, top, 1000 if quick else 2000)
    gm = {k: np.empty(len(points)) for k in ("sha", "ema")}
    pm = {k: np.empty(len(points)) for k in ("sha", "ema")}
    ms = {k: np.empty(len(points)) for k in ("sha", "ema")}
    stable = np.empty(len(points), bool)
    for j, kp in enumerate(points):
        gains: GainSet | LoopControllers = ranges.gains_at(kp[:3], kp[3:])
        if controllers:
            gains = LoopControllers.of(gains, **controllers)
        for loop in ("sha", "ema"):
            if dt is not None:
                fg = FrozenGains(gains, None, "envelope")
                A, b, c, d, A_cl = frozen_loop(lin, plant.params, fg, loop, dt)
                m = margins_from_response(loop_frequency_function(A, b, c, d, dt), w)
                if loop == "sha":
                    stable[j] = is_stable(plant_visible_poles(A_cl, fg, dt))
            else:
                sys = broken_loop_direct(lin, gains, loop)
                m = margins_from_response(response_function(sys, 0, "L"), w)
                if loop == "sha":
                    stable[j] = is_stable(np.linalg.eigvals(closed_loop_from_broken(sys)))
            gm[loop][j] = m.gain_margin_db
            pm[loop][j] = m.phase_margin_deg
            ms[loop][j] = m.sensitivity_peak
    for table in (gm, pm):
        for v in table.values():
            v[~np.isfinite(v)] = math.inf
    return GainEnvelope(points, is_corner, gm, pm, ms, stable, ranges, requirements)
