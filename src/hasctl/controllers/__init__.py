"""Controllers: configuration, compiled kernels and the fuzzy schedulers.

- configuration (plain data, no compiler): :mod:`.gains` (PID gain sets),
  :mod:`.ranges` (scheduled gain ranges, Eq. 21), :mod:`.force` (force-loop and
  scheduler input gains), :mod:`.trajectory` (generator parameters, Eq. 17),
  :mod:`.design` (the controller's design model), :mod:`.lti` (a user's LTI
  position controller), :mod:`.python_controller` (a user's Python callable, the slow
  escape hatch), :mod:`.strategies` (which
  components are on, :data:`STRATEGIES`);
- :mod:`.kernels` - the compiled controller step and its packed layouts;
- :mod:`.fuzzy` - the fuzzy schedulers (Tables 1-4), a sub-package.
"""

from .design import DesignModel
from .gains import HAND_TUNED, GainSet, PIDGains, load_gains
from .lti import LoopControllers, LTIController, lti_controller
from .python_controller import PythonController
from .ranges import DEFAULT_RANGES, KPRIME_UNIVERSE, GainRanges
from .strategies import STRATEGIES, Strategy, get_strategy, load_strategy
from .trajectory import OMEGA_TR, ZETA_TR, TrajectoryParams


def __getattr__(name):
    # the fuzzy sub-package loads the compiler; import it only when asked for
    if name in ("FuzzyScheduler", "POSITION", "FORCE"):
        from . import fuzzy
        return getattr(fuzzy, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["PIDGains", "GainSet", "HAND_TUNED", "load_gains", "GainRanges", "DEFAULT_RANGES",
           "KPRIME_UNIVERSE", "TrajectoryParams", "OMEGA_TR", "ZETA_TR", "Strategy",
           "STRATEGIES", "get_strategy", "load_strategy", "FuzzyScheduler", "POSITION",
           "FORCE", "DesignModel", "LTIController", "LoopControllers", "lti_controller",
           "PythonController"]
