"""Ranges of the fuzzy-scheduled position-loop gains (paper Eq. 21).

The fuzzy scheduler returns ``K'_z`` in about [0.1, 1.15] (Table 2 output
sets); the gain applied is ``K_z = (K_zmax - K_zmin) K'_z + K_zmin``. The
paper gives no K_zmin/K_zmax. :data:`DEFAULT_RANGES` spans 0.5x to 1.5x the
hand-tuned gains, so that at rest (error and rate in the ZE sets, output M
with centroid 0.5) the scheduled gains equal :data:`HAND_TUNED` exactly and
the scheduler can halve or raise them by half (docs/assumptions.md).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ParameterError, check_real
from .gains import HAND_TUNED, GainSet, PIDGains

__all__ = ["GainRanges", "DEFAULT_RANGES", "ranges_around"]

_FIELDS = {"sha_kp": "A/m", "sha_ki": "A/(m*s)", "sha_kd": "A*s/m",
           "ema_kp": "V/m", "ema_ki": "V/(m*s)", "ema_kd": "V*s/m"}


@dataclass(frozen=True)
class GainRanges:
    """(K_min, K_max) of each scheduled position-loop gain (Eq. 21).

    Attributes
    ----------
    sha_kp, sha_ki, sha_kd : tuple of float
        SHA ranges [A/m, A/(m s), A s/m], ``0 <= min <= max``.
    ema_kp, ema_ki, ema_kd : tuple of float
        EMA ranges [V/m, V/(m s), V s/m], ``0 <= min <= max``.
    """

    sha_kp: tuple
    sha_ki: tuple
    sha_kd: tuple
    ema_kp: tuple
    ema_ki: tuple
    ema_kd: tuple

    def __post_init__(self):
        for name, unit in _FIELDS.items():
            val = getattr(self, name)
            if not isinstance(val, (tuple, list)) or len(val) != 2:
                raise ParameterError(
                    f"ranges.{name} = {val!r} must be a (min, max) pair in {unit}")
            lo = check_real(f"ranges.{name}[0]", val[0], unit, low=0.0, low_open=False)
            hi = check_real(f"ranges.{name}[1]", val[1], unit, low=0.0, low_open=False)
            if hi < lo:
                raise ParameterError(
                    f"ranges.{name} = ({lo:g}, {hi:g}) {unit}: max must be >= min")
            object.__setattr__(self, name, (lo, hi))

    def gains_at(self, kprime_sha, kprime_ema) -> GainSet:
        """Gains at the scheduler outputs ``K'`` (Eq. 21).

        Parameters
        ----------
        kprime_sha, kprime_ema : float or sequence of 3 floats
            ``K'`` of each loop, one value for P, I and D or ``(K'_p, K'_i, K'_d)`` [-].

        Returns
        -------
        GainSet
            With ``omega_d`` of :data:`HAND_TUNED`.
        """
        out = {}
        for act, kp in (("sha", kprime_sha), ("ema", kprime_ema)):
            kk = tuple(kp) if isinstance(kp, (tuple, list)) else (kp, kp, kp)
            if len(kk) != 3:
                raise ParameterError(f"K'_{act} = {kp!r} must be one number or three")
            vals = []
            for z, k in zip(("kp", "ki", "kd"), kk, strict=True):
                lo, hi = getattr(self, f"{act}_{z}")
                vals.append((hi - lo) * float(k) + lo)
            out[act] = PIDGains(*vals, getattr(HAND_TUNED, act).omega_d, act)
        return GainSet(out["sha"], out["ema"], name="scheduled", source="GainRanges.gains_at")

    def as_list(self) -> list[float]:
        """Flat ``[sha_kp_min, sha_kp_max, sha_ki_min, ..., ema_kd_max]``."""
        return [v for name in _FIELDS for v in getattr(self, name)]

    def to_dict(self) -> dict:
        """Return ``{field: [min, max]}``."""
        return {name: list(getattr(self, name)) for name in _FIELDS}


def ranges_around(gains: GainSet = HAND_TUNED, low: float = 0.5, high: float = 1.5) -> GainRanges:
    """Ranges ``(low*K, high*K)`` around a gain set.

    Parameters
    ----------
    gains : GainSet
        Centre gains.
    low, high : float
        Factors [-], ``0 <= low <= high``.

    Returns
    -------
    GainRanges
    """
    lo = check_real("low", low, "-", low=0.0, low_open=False)
    hi = check_real("high", high, "-", low=lo, low_open=False)
    kw = {}
    for act in ("sha", "ema"):
        g = getattr(gains, act)
        for z in ("kp", "ki", "kd"):
            k = getattr(g, z)
            kw[f"{act}_{z}"] = (lo * k, hi * k)
    return GainRanges(**kw)


DEFAULT_RANGES = ranges_around(HAND_TUNED, 0.5, 1.5)
"""0.5x-1.5x the hand-tuned gains; mid-range (K' = 0.5) equals HAND_TUNED."""
