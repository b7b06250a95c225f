"""Controllers: PID gain sets (later: trajectory, fuzzy, feed-forward, force loops)."""

from .gains import HAND_TUNED, GainSet, PIDGains, load_gains

__all__ = ["PIDGains", "GainSet", "HAND_TUNED", "load_gains"]
