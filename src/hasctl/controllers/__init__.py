"""Controllers: PID gain sets, fuzzy schedulers (and trajectory, feed-forward, force loops)."""

from .fuzzy import FORCE, POSITION, FuzzyScheduler
from .gains import HAND_TUNED, GainSet, PIDGains, load_gains

__all__ = ["PIDGains", "GainSet", "HAND_TUNED", "load_gains", "FuzzyScheduler", "POSITION", "FORCE"]
