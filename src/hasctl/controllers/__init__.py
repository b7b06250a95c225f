"""Controllers: PID gain sets and gain ranges (later: trajectory, fuzzy, feed-forward, force)."""

from .gains import HAND_TUNED, GainSet, PIDGains, load_gains

__all__ = ["PIDGains", "GainSet", "HAND_TUNED", "load_gains"]
