"""Ranges [K_min, K_max] of the fuzzily scheduled PID gains (Eq. 20-22).

The fuzzy schedulers (Tables 1-4) output a normalised gain ``K'`` in the
output universe of Table 2, ``[0.1, 1.15]``, and the applied gain is

    K = (K_max - K_min) K' + K_min          (Eq. 21/22)

The paper does not give ``K_min``/``K_max``. Default (:data:`DEFAULT_RANGES`):
``K_min = 0.5`` and ``K_max = 1.5`` times the hand-tuned gain
(:data:`hasctl.controllers.HAND_TUNED`) for ``kp``, ``ki`` and ``kd`` of each
actuator, so ``K' = 0.5`` gives the hand-tuned gain. Because the universe
reaches ``K' = 1.15``, the applied gain spans ``[0.6, 1.65]`` times the
hand-tuned value. ``omega_d`` is not scheduled.

Units: SHA ``kp`` [A/m], ``ki`` [A/(m s)], ``kd`` [A s/m]; EMA ``kp`` [V/m],
``ki`` [V/(m s)], ``kd`` [V s/m].
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..errors import ParameterError, check_real
from .gains import HAND_TUNED, GainSet

__all__ = ["KPRIME_UNIVERSE", "GainRanges", "DEFAULT_RANGES"]

KPRIME_UNIVERSE = (0.1, 1.15)
"""Output universe of the normalised gain ``K'`` [-] (Table 2)."""

_FIELDS = ("sha_kp", "sha_ki", "sha_kd", "ema_kp", "ema_ki", "ema_kd")
_UNITS = {"sha_kp": "A/m", "sha_ki": "A/(m*s)", "sha_kd": "A*s/m",
          "ema_kp": "V/m", "ema_ki": "V/(m*s)", "ema_kd": "V*s/m"}


@dataclass(frozen=True)
class GainRanges:
    """``(K_min, K_max)`` of every scheduled gain.

    Attributes
    ----------
    sha_kp, sha_ki, sha_kd : tuple of float
        SHA ``(min, max)`` [A/m], [A/(m s)], [A s/m].
    ema_kp, ema_ki, ema_kd : tuple of float
        EMA ``(min, max)`` [V/m], [V/(m s)], [V s/m].
    base : GainSet
        Supplies ``omega_d`` (not scheduled), name and source.
    """

    sha_kp: tuple
    sha_ki: tuple
    sha_kd: tuple
    ema_kp: tuple
    ema_ki: tuple
    ema_kd: tuple
    base: GainSet = HAND_TUNED

    def __post_init__(self):
        for f in _FIELDS:
            v = getattr(self, f)
            if not isinstance(v, (tuple, list)) or len(v) != 2:
                raise ParameterError(f"ranges.{f} = {v!r} must be a (min, max) pair in "
                                     f"{_UNITS[f]}")
            lo = check_real(f"ranges.{f}[0]", v[0], _UNITS[f], low=0.0, low_open=False)
            hi = check_real(f"ranges.{f}[1]", v[1], _UNITS[f], low=lo, low_open=False)
            object.__setattr__(self, f, (lo, hi))

    @classmethod
    def scaled(cls, gains: GainSet = HAND_TUNED, low: float = 0.5,
               high: float = 1.5) -> GainRanges:
        """Ranges ``(low, high) x`` each gain of ``gains`` [-]."""
        kw = {}
        for f in _FIELDS:
            act, k = f.split("_")
            g = getattr(getattr(gains, act), k)
            kw[f] = (low * g, high * g)
        return cls(base=gains, **kw)

    def gains_at(self, kprime_sha, kprime_ema) -> GainSet:
        """Applied gains for normalised gains ``K'`` (Eq. 21/22).

        Parameters
        ----------
        kprime_sha, kprime_ema : sequence of 3 float
            ``(K'_p, K'_i, K'_d)`` of each actuator, in :data:`KPRIME_UNIVERSE`.

        Returns
        -------
        GainSet
            ``K = (K_max - K_min) K' + K_min`` for each gain; ``omega_d`` from ``base``.

        Raises
        ------
        ParameterError
            If a ``K'`` lies outside ``[0.1, 1.15]`` (nothing is clipped).
        """
        out = {}
        for act, kp in (("sha", kprime_sha), ("ema", kprime_ema)):
            if len(kp) != 3:
                raise ParameterError(f"kprime_{act} = {kp!r} must have 3 values (p, i, d)")
            vals = {}
            for k, x in zip(("kp", "ki", "kd"), kp, strict=True):
                x = check_real(f"kprime_{act}.{k}", x, "-", low=KPRIME_UNIVERSE[0],
                               high=KPRIME_UNIVERSE[1], low_open=False)
                lo, hi = getattr(self, f"{act}_{k}")
                vals[k] = (hi - lo) * x + lo
            out[act] = dataclasses.replace(getattr(self.base, act), **vals)
        return dataclasses.replace(self.base, name=f"{self.base.name} (scheduled)", **out)

    def to_dict(self) -> dict:
        """``{field: [min, max]}`` (units in the module docstring)."""
        return {f: list(getattr(self, f)) for f in _FIELDS}


DEFAULT_RANGES = GainRanges.scaled(HAND_TUNED, 0.5, 1.5)
"""Default ranges: 0.5 .. 1.5 x the hand-tuned gains (docs/assumptions.md)."""
