"""Controllers: gain sets, trajectory generator, PID, feed-forward, force loop, strategies."""

from .gains import HAND_TUNED, GainSet, PIDGains, load_gains
from .ranges import DEFAULT_RANGES, GainRanges
from .strategies import STRATEGIES, Strategy, get_strategy, load_strategy
from .trajectory import OMEGA_TR, ZETA_TR, TrajectoryParams

__all__ = ["PIDGains", "GainSet", "HAND_TUNED", "load_gains", "GainRanges", "DEFAULT_RANGES",
           "Strategy", "STRATEGIES", "get_strategy", "load_strategy", "TrajectoryParams",
           "OMEGA_TR", "ZETA_TR"]
