"""Controllers: gain sets, fuzzy schedulers, trajectory generator, PID, feed-forward, strategies."""

from .fuzzy import FORCE, POSITION, FuzzyScheduler
from .gains import HAND_TUNED, GainSet, PIDGains, load_gains
from .ranges import DEFAULT_RANGES, KPRIME_UNIVERSE, GainRanges
from .strategies import STRATEGIES, Strategy, get_strategy, load_strategy
from .trajectory import OMEGA_TR, ZETA_TR, TrajectoryParams

__all__ = ["PIDGains", "GainSet", "HAND_TUNED", "load_gains", "FuzzyScheduler", "POSITION",
           "FORCE", "GainRanges", "DEFAULT_RANGES", "KPRIME_UNIVERSE", "Strategy", "STRATEGIES",
           "get_strategy", "load_strategy", "TrajectoryParams", "OMEGA_TR", "ZETA_TR"]
