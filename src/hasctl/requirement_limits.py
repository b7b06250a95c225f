"""The stability-margin requirement's default limits: the one home of the numbers.

Gain margin >= 6 dB and phase margin >= 45 deg, the classic flight-control guidance
(MIL-F-9490D, 1975, section 3.1.3.6; its successor SAE AS94900), read on the loop as
implemented at the 10 kHz controller rate. :class:`hasctl.analysis.requirements.Requirements`
(the check), :class:`hasctl.tuning.settings.TuneSettings` (the tuning constraint), the
Monte Carlo's ``P(GM < 6 dB)`` and the report texts read them from here. A light module
(no solver, no compiler), so that the command line can show the defaults.
"""

from __future__ import annotations

__all__ = ["GAIN_MARGIN_DB", "PHASE_MARGIN_DEG", "SAMPLE_TIME_S", "SOURCE", "limits_text"]

GAIN_MARGIN_DB = 6.0
"""Least gain margin [dB] of every loop."""

PHASE_MARGIN_DEG = 45.0
"""Least phase margin [deg] of every loop."""

SAMPLE_TIME_S = 1e-4
"""Sample period [s] of the discrete-time loop the margins are read on (the 10 kHz loop)."""

SOURCE = "MIL-F-9490D / SAE AS94900 guidance (configurable)"
"""Where the limits come from (shown in the report)."""


def limits_text(gain_margin_db: float = GAIN_MARGIN_DB,
                phase_margin_deg: float = PHASE_MARGIN_DEG) -> str:
    """The limits as the report texts write them.

    Parameters
    ----------
    gain_margin_db : float
        Gain margin [dB].
    phase_margin_deg : float
        Phase margin [deg].

    Returns
    -------
    str
        E.g. ``"6 dB / 45 deg"``.
    """
    return f"{gain_margin_db:g} dB / {phase_margin_deg:g} deg"
