"""Requirement check of the loops' stability margins.

Default limits (their one home: :mod:`hasctl.requirement_limits`): gain margin >= 6 dB
and phase margin >= 45 deg, the classic flight-control guidance (MIL-F-9490D, 1975,
section 3.1.3.6; its successor SAE AS94900). Both thresholds are configurable
(:class:`Requirements`); a loop also fails when its closed loop is unstable, whatever
its margins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import check_real
from ..requirement_limits import GAIN_MARGIN_DB, PHASE_MARGIN_DEG, SAMPLE_TIME_S, SOURCE
from .margins import LoopMargins

__all__ = ["Requirements", "RequirementCheck", "check_requirements", "DEFAULT_REQUIREMENTS"]


@dataclass(frozen=True)
class Requirements:
    """Margin requirements.

    Attributes
    ----------
    gain_margin_db : float
        Minimum gain margin [dB] (default 6).
    phase_margin_deg : float
        Minimum phase margin [deg] (default 45).
    source : str
        Where the limits come from (shown in the report).
    sample_time_s : float or None
        The loop the robustness standard reads the margins on
        (:func:`hasctl.analysis.frozen.robustness`, the tuning constraint): the
        discrete-time loop as implemented at this sample period [s] (default 1e-4 s, the
        10 kHz loop: zero-order hold, the kernel's PID discretisation; validated against
        the sine-stream estimate of the nonlinear loop, docs/frequency_response.md), or
        None for the continuous-time loop (the standard until the discrete one was
        validated; docs/tuning.md).
    """

    gain_margin_db: float = GAIN_MARGIN_DB
    phase_margin_deg: float = PHASE_MARGIN_DEG
    source: str = SOURCE
    sample_time_s: float | None = SAMPLE_TIME_S

    def __post_init__(self):
        object.__setattr__(self, "gain_margin_db", check_real(
            "requirements.gain_margin_db", self.gain_margin_db, "dB", low=0.0, low_open=False))
        object.__setattr__(self, "phase_margin_deg", check_real(
            "requirements.phase_margin_deg", self.phase_margin_deg, "deg", low=0.0,
            low_open=False, high=180.0))
        if self.sample_time_s is not None:
            object.__setattr__(self, "sample_time_s", check_real(
                "requirements.sample_time_s", self.sample_time_s, "s", low=0.0))


DEFAULT_REQUIREMENTS = Requirements()


@dataclass
class RequirementCheck:
    """Pass/fail of one loop (result of :func:`check_requirements`).

    Attributes
    ----------
    loop : str
        Loop label.
    passed : bool
        All checks passed.
    reasons : list of str
        Why it failed (empty if passed): unstable closed loop, gain margin [dB] or
        phase margin [deg] below the limit (with the crossover frequency [rad/s]),
        or a margin that could not be computed.
    """

    loop: str
    passed: bool
    reasons: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """``{"loop", "passed", "reasons"}``."""
        return {"loop": self.loop, "passed": self.passed, "reasons": list(self.reasons)}


def check_requirements(margins: LoopMargins,
                       req: Requirements = DEFAULT_REQUIREMENTS) -> RequirementCheck:
    """Check one loop's margins against the requirements.

    Parameters
    ----------
    margins : LoopMargins
        Margins of the loop (with closed-loop stability).
    req : Requirements
        Limits (default gain margin >= 6 [dB], phase margin >= 45 [deg]).

    Returns
    -------
    RequirementCheck
        ``passed`` and the reasons of a failure. An infinite margin passes; a NaN or
        missing margin fails. An unstable closed loop fails regardless of the margins,
        and so do margins voided by the realisation check (hidden unstable or fixed
        modes, an ill-conditioned closed loop: :mod:`hasctl.analysis.realisation`).
    """
    reasons = []
    if margins.stable is False:
        n = int(np.sum(margins.poles.real >= 0)) if margins.poles.size else 0
        txt = (f"closed loop unstable ({n} eigenvalue(s) of the closed-loop A matrix with "
               f"Re >= 0); margins are meaningless")
        if margins.open_loop_unstable:
            txt += (f"; the broken loop L itself has {margins.open_loop_unstable} unstable "
                    f"pole(s), i.e. the rest of the system (the other loop) is unstable")
        reasons.append(txt)
    rc = getattr(margins, "realisation", None)
    if rc is not None and not rc.margins_valid:
        reasons.append("margins void: " + "; ".join(rc.warnings))
    gm, pm = margins.gain_margin_db, margins.phase_margin_deg
    if gm is None or pm is None:
        reasons.append("margin missing (None)")
        gm = math.nan if gm is None else gm
        pm = math.nan if pm is None else pm
    if not gm >= req.gain_margin_db:
        reasons.append(f"gain margin {gm:.2f} dB < {req.gain_margin_db:g} dB "
                       f"(at {margins.phase_crossover_rad_s:.4g} rad/s)")
    if not pm >= req.phase_margin_deg:
        reasons.append(f"phase margin {pm:.2f} deg < {req.phase_margin_deg:g} deg "
                       f"(at {margins.gain_crossover_rad_s:.4g} rad/s)")
    if math.isnan(gm) or math.isnan(pm):
        reasons.append("margin could not be computed (NaN)")
    return RequirementCheck(margins.name, not reasons, reasons)
