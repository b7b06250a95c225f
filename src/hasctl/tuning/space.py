"""The search space of the tuner: a box over named design variables, log10 or linear.

:class:`SearchSpace` is the one type for every tuning problem: PID gains
(names from :data:`GAIN_NAMES`, ``"sha.kp"`` ...; :meth:`SearchSpace.to_gains`
maps a position to a :class:`GainSet`) and any other design variable (the
intelligent strategy's range factors and input gains, with their units).

PID gains of the two loops span many decades (SHA kp ~ 1e2 A/m, EMA ki ~ 1e4
V/(m s)), so the default search coordinate of a gain is ``log10(gain)``: a
particle's step then means the same *relative* change for every gain, and the
box ``[g/f, g f]`` around a nominal gain is symmetric.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..controllers.gains import HAND_TUNED, GainSet, gain_unit
from ..errors import ParameterError, shorten, suggest

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import ArrayLike

__all__ = ["SearchSpace", "GAIN_NAMES"]

GAIN_NAMES = tuple(f"{a}.{g}" for a in ("sha", "ema") for g in ("kp", "ki", "kd", "omega_d"))


@dataclass(frozen=True)
class SearchSpace:
    """A box over named design variables, in physical units, searched in log10 or linear scale.

    Attributes
    ----------
    names : tuple of str
        Variables searched: PID gains from ``GAIN_NAMES`` (``"sha.kp"``, ...,
        ``"ema.omega_d"``) or, with ``units`` given, any names.
    lower, upper : tuple of float
        Physical bounds of each variable [its unit].
    log : tuple of bool
        Per variable: search ``log10(value)`` (True, needs ``lower > 0``) or the value.
    units : tuple of str
        Unit of each variable; default the gain units (then every name must be a gain).
    meanings : tuple of str
        One line per variable for reports (optional).
    """

    names: tuple
    lower: tuple
    upper: tuple
    log: tuple = ()
    units: tuple = ()
    meanings: tuple = ()

    def __post_init__(self):
        names = tuple(self.names)
        if not names:
            raise ParameterError("SearchSpace.names is empty; allowed a non-empty subset of "
                                 f"{', '.join(GAIN_NAMES)} or named variables with units")
        if not self.units:
            for n in names:
                if n not in GAIN_NAMES:
                    raise ParameterError(f"SearchSpace.names: unknown gain '{n}'"
                                         f"{suggest(str(n), GAIN_NAMES)}; allowed: "
                                         f"{', '.join(GAIN_NAMES)} (or give units)")
            units = tuple(gain_unit(*n.split(".")) for n in names)
        else:
            units = tuple(self.units)
        meanings = tuple(self.meanings) if self.meanings else ("",) * len(names)
        if len(units) != len(names) or len(meanings) != len(names):
            raise ParameterError(f"SearchSpace: names ({len(names)}), units ({len(units)}) and "
                                 f"meanings ({len(meanings)}) must have equal lengths")
        if len(set(names)) != len(names):
            raise ParameterError(f"SearchSpace.names {names} contains duplicates")
        log = self.log if self.log != () else True
        log = (bool(log),) * len(names) if isinstance(log, bool) else tuple(log)
        lower, upper = tuple(self.lower), tuple(self.upper)
        if not len(lower) == len(upper) == len(log) == len(names):
            raise ParameterError(f"SearchSpace: names ({len(names)}), lower ({len(lower)}), "
                                 f"upper ({len(upper)}) and log ({len(log)}) must have equal "
                                 "lengths")
        lo_out, hi_out = [], []
        for n, lo, hi, lg, unit in zip(names, lower, upper, log, units, strict=True):
            for side, v in (("lower", lo), ("upper", hi)):
                if isinstance(v, bool) or not isinstance(v, numbers.Real) or \
                        not math.isfinite(v):
                    raise ParameterError(f"SearchSpace.{side} of {n} = {shorten(v)} {unit}; "
                                         "allowed "
                                         "a finite real")
            lo, hi = float(lo), float(hi)
            # log10 needs > 0; a derivative corner omega_d must be > 0 anyway
            strict = lg or n.endswith("omega_d")
            if (strict and not lo > 0.0) or lo < 0.0:
                need = "> 0 (log scale or omega_d)" if strict else ">= 0"
                raise ParameterError(f"SearchSpace.lower of {n} = {lo:g} {unit}; allowed "
                                     f"{need}")
            if not lo < hi:
                raise ParameterError(f"SearchSpace bounds of {n} = [{lo:g}, {hi:g}] {unit}; "
                                     "allowed lower < upper")
            lo_out.append(lo)
            hi_out.append(hi)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "lower", tuple(lo_out))
        object.__setattr__(self, "upper", tuple(hi_out))
        object.__setattr__(self, "log", log)
        object.__setattr__(self, "units", units)
        object.__setattr__(self, "meanings", meanings)

    @classmethod
    def around(cls, gains: GainSet = HAND_TUNED,
               names: Sequence[str] = GAIN_NAMES[:3] + GAIN_NAMES[4:7], factor: float = 10.0
              ) -> SearchSpace:
        """Log-scale box ``[g / factor, g * factor]`` around the gains of a set.

        Parameters
        ----------
        gains : GainSet
            Nominal gains (each selected gain must be > 0).
        names : sequence of str
            Gains to search (default: kp, ki, kd of both loops).
        factor : float
            Ratio of the upper bound to the nominal gain, > 1 [-].
        """
        if isinstance(factor, bool) or not isinstance(factor, numbers.Real) or \
                not math.isfinite(factor) or factor <= 1.0:
            raise ParameterError(f"SearchSpace.around: factor = {shorten(factor)}; allowed a "
                                 "finite "
                                 "real > 1")
        nominal = [_get(gains, n) for n in names]
        for n, g in zip(names, nominal, strict=True):
            if not g > 0:
                raise ParameterError(f"SearchSpace.around: nominal {n} = {g:g} must be > 0 for a "
                                     "log-scale box")
        return cls(tuple(names), tuple(g / factor for g in nominal),
                   tuple(g * factor for g in nominal), True)

    @property
    def dim(self) -> int:
        """Number of searched variables."""
        return len(self.names)

    @property
    def bounds(self) -> np.ndarray:
        """Box in search coordinates, shape (dim, 2) (log10 of the value where ``log``)."""
        lo = np.array(self.lower)
        hi = np.array(self.upper)
        lg = np.array(self.log)
        return np.c_[np.where(lg, np.log10(lo), lo), np.where(lg, np.log10(hi), hi)]

    def to_physical(self, x: ArrayLike) -> np.ndarray:
        """Search coordinates (..., dim) -> values in physical units (..., dim) [their units]."""
        x = np.asarray(x, dtype=float)
        if x.shape[-1:] != (self.dim,):
            raise ParameterError(f"SearchSpace: position has shape {x.shape}; last axis must be "
                                 f"{self.dim} ({', '.join(self.names)})")
        return np.where(np.array(self.log), 10.0 ** x, x)

    def from_gains(self, gains: GainSet) -> np.ndarray:
        """The searched gains of a set, in search coordinates, shape (dim,)."""
        g = np.array([_get(gains, n) for n in self.names])
        with np.errstate(divide="ignore"):
            return np.where(np.array(self.log), np.log10(g), g)

    def to_gains(self, x: ArrayLike, base: GainSet = HAND_TUNED, name: str = "pso-candidate",
                 source: str = "") -> GainSet:
        """Gain set with the searched gains from position ``x`` (dim,), the rest from ``base``.

        A value outside the box is rejected (ParameterError), never clipped.
        """
        phys = self.to_physical(x)
        if phys.ndim != 1:
            raise ParameterError(f"SearchSpace.to_gains: one position (dim,) expected, got "
                                 f"shape {phys.shape}")
        # tolerance 1e-9 relative: 10**log10(g) round-off at the box edges
        lo = np.array(self.lower) * (1 - 1e-9)
        hi = np.array(self.upper) * (1 + 1e-9)
        bad = np.flatnonzero((phys < lo) | (phys > hi))
        if bad.size:
            i = int(bad[0])
            raise ParameterError(f"SearchSpace.to_gains: {self.names[i]} = {phys[i]:g} is "
                                 f"outside [{self.lower[i]:g}, {self.upper[i]:g}]")
        new: dict[str, dict] = {"sha": {}, "ema": {}}
        for n, v in zip(self.names, phys, strict=True):
            act, g = n.split(".")
            new[act][g] = float(v)
        return dataclasses.replace(
            base, sha=dataclasses.replace(base.sha, **new["sha"]),
            ema=dataclasses.replace(base.ema, **new["ema"]), name=name, source=source)

    def to_dict(self) -> dict:
        """JSON-ready description (names, physical bounds, scale, units)."""
        return {"names": list(self.names), "lower": list(self.lower),
                "upper": list(self.upper), "log": list(self.log), "units": list(self.units)}


def _get(gains: GainSet, name: str) -> float:
    if name not in GAIN_NAMES:
        raise ParameterError(f"unknown gain '{name}'{suggest(str(name), GAIN_NAMES)}; allowed: "
                             f"{', '.join(GAIN_NAMES)}")
    act, g = name.split(".")
    return float(getattr(getattr(gains, act), g))
