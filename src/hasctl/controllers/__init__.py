"""Controllers: PID gain sets and gain ranges (later: trajectory, fuzzy, feed-forward, force)."""

from .gains import HAND_TUNED, GainSet, PIDGains, load_gains
from .ranges import DEFAULT_RANGES, KPRIME_UNIVERSE, GainRanges

__all__ = ["PIDGains", "GainSet", "HAND_TUNED", "load_gains", "GainRanges", "DEFAULT_RANGES",
           "KPRIME_UNIVERSE"]
