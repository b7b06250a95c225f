"""Analyses of one model: the linear loops and the nonlinear loop's measured response.

Two kinds live here, over the same loops:

- **linear** (no simulation): margins, gang of four, command response, envelopes, the
  frozen-gain robustness standard (:mod:`.frozen`, assembled by :mod:`.loop`), parameter
  sensitivity of the margins (:mod:`.sensitivity`), feed-forward benefit, the pre-check;
- **measured on the nonlinear loop** (they run the engine, a layer below): the sine stream
  (:mod:`.sweep`), the broadband estimate (:mod:`.broadband`), fault, load-rejection and
  mismatch metrics of paired runs (:mod:`.fault_metrics`, :mod:`.load_rejection`,
  :mod:`.mismatch`), the trajectory bound and the survivors' gains.

The top-level ``analyses/`` folder of the repository holds scripts that write studies
with this package; it is not part of it.

Every analysis is a function returning a result object with the data,
``.plot()`` (a python-control ``ControlPlot``: ``.figure``, ``.axes``, ``.lines``; matplotlib
is imported lazily) and
``.to_dict()`` (JSON-ready, infinite values as None plus a flag).
Frequency responses are evaluated directly (:func:`freqresp`), so nothing
depends on whether slycot is installed (docs/model.md, pitfall 1).
"""

from .closedloop import CommandResponse, GangOfFour, command_response, gang_of_four
from .envelope import GainEnvelope, gain_envelope
from .feedforward_benefit import FeedforwardAnalysis, feedforward_analysis
from .frequency import freqresp, log_grid, plant_bode
from .interconnect import broken_loop, closed_loop, closed_loop_poles, is_stable, pid_ss
from .linear_study import LinearStudy, linear_study
from .margin_sensitivity import SensitivityResult, parameter_sensitivity
from .margins import LoopMargins, loop_margins, margins_from_response, python_control_margins
from .requirements import DEFAULT_REQUIREMENTS, Requirements, check_requirements
from .stability import LoopAnalysis, loop_analysis

__all__ = [
    "freqresp", "log_grid", "plant_bode",
    "pid_ss", "closed_loop", "broken_loop", "closed_loop_poles", "is_stable",
    "LoopMargins", "loop_margins", "margins_from_response", "python_control_margins",
    "Requirements", "DEFAULT_REQUIREMENTS", "check_requirements",
    "LoopAnalysis", "loop_analysis",
    "GangOfFour", "gang_of_four", "CommandResponse", "command_response",
    "FeedforwardAnalysis", "feedforward_analysis",
    "GainEnvelope", "gain_envelope",
    "SensitivityResult", "parameter_sensitivity",
    "LinearStudy", "linear_study",
]
