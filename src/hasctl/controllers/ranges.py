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
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError, check_real, shorten
from .gains import HAND_TUNED, GainSet, PIDGains, gain_unit

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = ["GainRanges", "DEFAULT_RANGES", "ranges_around", "KPRIME_UNIVERSE"]

KPRIME_UNIVERSE = (0.1, 1.15)
"""Output universe of the normalised gain ``K'`` [-] (Table 2)."""

_FIELDS = {f"{a}_{t}": gain_unit(a, t) for a in ("sha", "ema") for t in ("kp", "ki", "kd")}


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
                    f"ranges.{name} = {shorten(val)} must be a (min, max) pair in {unit}")
            lo = check_real(f"ranges.{name}[0]", val[0], unit, low=0.0, low_open=False)
            hi = check_real(f"ranges.{name}[1]", val[1], unit, low=0.0, low_open=False)
            if hi < lo:
                raise ParameterError(
                    f"ranges.{name} = ({lo:g}, {hi:g}) {unit}: max must be >= min")
            object.__setattr__(self, name, (lo, hi))

    def gains_at(self, kprime_sha: float | Sequence[float], kprime_ema: float | Sequence[float]
                ) -> GainSet:
        """Gains at the scheduler outputs ``K'`` (Eq. 21).

        Parameters
        ----------
        kprime_sha, kprime_ema : float or sequence of 3 floats
            ``K'`` of each loop, one value for P, I and D or ``(K'_p, K'_i, K'_d)`` [-].

        Returns
        -------
        GainSet
            With ``omega_d`` of :data:`HAND_TUNED`.

        Raises
        ------
        ParameterError
            If a ``K'`` lies outside ``[0, 1.15]`` (nothing is clipped).
        """
        out = {}
        for act, kp in (("sha", kprime_sha), ("ema", kprime_ema)):
            kk = tuple(np.atleast_1d(kp)) if np.ndim(kp) == 1 else (kp, kp, kp)
            if len(kk) != 3:
                raise ParameterError(f"K'_{act} = {shorten(kp)} must be one number or three")
            vals = []
            for z, k in zip(("kp", "ki", "kd"), kk, strict=True):
                # K' = 0 gives K_min by Eq. 21; the scheduler's outputs lie in
                # KPRIME_UNIVERSE, anything above its top is an error
                k = check_real(f"K'_{act}.{z}", k, "-", low=0.0,
                               high=KPRIME_UNIVERSE[1], low_open=False)
                lo, hi = getattr(self, f"{act}_{z}")
                vals.append((hi - lo) * k + lo)
            kp_, ki_, kd_ = vals
            out[act] = PIDGains(kp_, ki_, kd_, getattr(HAND_TUNED, act).omega_d, act)
        return GainSet(out["sha"], out["ema"], name="scheduled", source="GainRanges.gains_at")

    @classmethod
    def scaled(cls, gains: GainSet = HAND_TUNED, low: float = 0.5,
               high: float = 1.5) -> GainRanges:
        """Ranges ``(low*K, high*K)`` around ``gains`` (see :func:`ranges_around`).

        Parameters
        ----------
        gains : GainSet
            Centre gains.
        low, high : float
            Factors [-].

        Returns
        -------
        GainRanges
        """
        return ranges_around(gains, low, high)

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
