"""Controllers: PID gain sets, trajectory, fuzzy schedulers, feed-forward, force loops."""

from .fuzzy import FORCE, POSITION, FuzzyScheduler
from .gains import HAND_TUNED, GainSet, PIDGains, load_gains
from .ranges import DEFAULT_RANGES, KPRIME_UNIVERSE, GainRanges

__all__ = ["PIDGains", "GainSet", "HAND_TUNED", "load_gains", "FuzzyScheduler", "POSITION",
           "FORCE", "GainRanges", "DEFAULT_RANGES", "KPRIME_UNIVERSE"]
