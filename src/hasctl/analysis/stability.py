"""Loop-at-a-time stability analysis of both PID loops, with the requirement check.

:func:`loop_analysis` breaks each loop of the coupled plant in turn
(:func:`hasctl.analysis.interconnect.broken_loop`): the SHA loop at ``u_sv`` with the
EMA loop closed, the EMA loop at ``u_m`` with the SHA loop closed, and the
single-actuator cases (the other actuator detached, surface free) and the degraded
cases (the other actuator attached but passive: EMA free-wheeling, SHA in damping
mode, :mod:`hasctl.plant.degraded`). For each it
computes the margins (:func:`hasctl.analysis.margins.loop_margins`), the
closed-loop poles and the requirement check.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..controllers.gains import GainSet
from ..controllers.tuned import DEFAULT_GAINS
from ..plant import Plant
from .interconnect import closed_loop, closed_loop_poles, is_stable
from .margins import LoopMargins, loop_margins
from .requirements import DEFAULT_REQUIREMENTS, Requirements, check_requirements

if TYPE_CHECKING:
    import control
    from matplotlib.figure import Figure

__all__ = ["LoopAnalysis", "loop_analysis", "CASES"]

CASES = {"sha": ("sha", "closed"), "ema": ("ema", "closed"),
         "sha_alone": ("sha", "detached"), "ema_alone": ("ema", "detached"),
         "sha_ema_freewheel": ("sha", "passive"), "ema_sha_damping": ("ema", "passive")}
"""Loop label -> (broken loop, state of the other actuator)."""


class LoopAnalysis:
    """Margins, closed-loop poles and requirement checks of all loops.

    Attributes
    ----------
    margins : dict of str -> LoopMargins
        Keys of :data:`CASES`.
    checks : dict of str -> RequirementCheck
    poles : ndarray
        Poles of the coupled closed loop (both loops closed) [rad/s].
    stable : bool
        Coupled closed loop stable.
    requirements : Requirements
    gains : GainSet
    """

    def __init__(self, margins: Any, checks: Any, poles: Any, requirements: Any, gains: Any
                ) -> None:
        self.margins = margins
        self.checks = checks
        self.poles = poles
        self.stable = is_stable(poles)
        self.requirements = requirements
        self.gains = gains

    def to_dict(self) -> dict:
        """JSON-ready: ``loops`` (per case margins + gains), ``requirements``, ``closed_loop``."""
        slow = self.poles[np.argmax(self.poles.real)]
        return {
            "loops": {k: m.to_dict() for k, m in self.margins.items()},
            "requirements": {"gain_margin_db": self.requirements.gain_margin_db,
                             "phase_margin_deg": self.requirements.phase_margin_deg,
                             "source": self.requirements.source,
                             "checks": {k: c.to_dict() for k, c in self.checks.items()}},
            "closed_loop": {"stable": self.stable,
                            "poles_rad_s": [[float(p.real), float(p.imag)] for p in self.poles],
                            "slowest_pole_rad_s": [float(slow.real), float(slow.imag)]},
        }

    def plot(self, fig: Figure | None = None) -> control.ControlPlot:
        """Bode/Nyquist of the two loop-at-a-time loops (``sha``, ``ema``).

        Parameters
        ----------
        fig : matplotlib.figure.Figure, optional
            Figure to draw into (default: a new 11 x 9 in figure).

        Returns
        -------
        control.ControlPlot
            ``.figure``, ``.axes`` (shape (3, 2): magnitude, phase, Nyquist of the sha
            and the ema loop, :meth:`LoopMargins.plot`), ``.lines``, ``.legend``.
        """
        import control
        import matplotlib.pyplot as plt
        fig = fig or plt.figure(figsize=(11, 9), layout="constrained")
        sub = np.asarray(fig.subfigures(2, 1))
        sha, ema = self.margins["sha"].plot(sub[0]), self.margins["ema"].plot(sub[1])
        return control.ControlPlot(np.concatenate([sha.lines, ema.lines], axis=1),
                                   np.concatenate([sha.axes, ema.axes], axis=1), fig,
                                   legend=np.concatenate([sha.legend, ema.legend], axis=1))


def loop_analysis(plant: Plant | None = None, gains: GainSet = DEFAULT_GAINS, *,
                  requirements: Requirements = DEFAULT_REQUIREMENTS, quick: bool = False,
                  load_pressure: float = 0.0) -> LoopAnalysis:
    """Loop-at-a-time margins of both PID loops of the coupled plant, and single-actuator cases.

    Parameters
    ----------
    plant : Plant, optional
        Default ``Plant()`` (Table 5, Eq. 4-15 corrected).
    gains : GainSet
        PID gains (default hand-tuned).
    requirements : Requirements
        Margin limits (default GM >= 6 dB, PM >= 45 deg).
    quick : bool
        Coarser search grid.
    load_pressure : float
        SHA operating load pressure [Pa] (orifice valve law only).

    Returns
    -------
    LoopAnalysis
    """
    plant = Plant() if plant is None else plant
    margins: dict[str, LoopMargins] = {}
    for key, (loop, other) in CASES.items():
        margins[key] = loop_margins(plant, gains, loop, other, quick=quick, name=key,
                                    load_pressure=load_pressure)
    checks = {k: check_requirements(m, requirements) for k, m in margins.items()}
    poles = closed_loop_poles(closed_loop(plant, gains, load_pressure=load_pressure))
    return LoopAnalysis(margins, checks, poles, requirements, gains)
