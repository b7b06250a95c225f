"""Fuzzy force controller of each actuator (paper Figure 5, Tables 3-4) - parameters.

Each actuator has a PID on its force error relative to equal load sharing::

    F_ref = (F_s + F_m)/2,   e_fs = F_ref - F_s = -F_fight/2,   e_fm = F_ref - F_m = +F_fight/2

whose output (``u_11`` [A] for the SHA, ``u_21`` [V] for the EMA) is added to the
position controller's output. With fuzzy scheduling the gains follow Eq. 21,
``K = (K_max - K_min) K' + K_min``, with ``K'`` from the force scheduler driven
by ``D_f1 e_f`` and ``D_f2 de_f/dt``; without scheduling the mid-range gains
(``K' = 0.5``) are used. The compiled step is in :mod:`hasctl.controllers.kernels.step`.

Sizing (docs/assumptions.md): the fight obeys approximately
``dF_fight/dt = k (v_s - v_m)``; the SHA converts current to velocity with
``k_sv k_sq / A_j = 0.75 (m/s)/A`` and the EMA voltage to velocity with
``1/(k_e N) = 5.5e-3 (m/s)/V``, so proportional gains ``K_ph`` [A/N] and
``K_pm`` [V/N] close a fight loop of bandwidth about
``k/2 (0.75 K_ph + 5.5e-3 K_pm)`` [rad/s].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..errors import ParameterError, check_real, shorten
from .gains import gain_unit

__all__ = ["ForceLoopParams", "PositionScaling", "DEFAULT_FORCE", "DEFAULT_SCALING"]

_RANGE_UNITS = {f"{a}_{t}": gain_unit(a, t, "N") for a in ("sha", "ema")
                for t in ("kp", "ki", "kd")}


@dataclass(frozen=True)
class ForceLoopParams:
    """Input gains and gain ranges of the force controllers.

    Attributes
    ----------
    d_f1 : float
        Force-error input gain D_f1 [1/N] (force error -> fuzzy units of Table 4).
    d_f2 : float
        Force-error-rate input gain D_f2 [s/N].
    omega_d : float
        Corner of the filtered force-error rate [rad/s].
    sha_kp, sha_ki, sha_kd : tuple of float
        (min, max) SHA force gains [A/N, A/(N s), A s/N].
    ema_kp, ema_ki, ema_kd : tuple of float
        (min, max) EMA force gains [V/N, V/(N s), V s/N].
    """

    d_f1: float = 2.0e-3
    d_f2: float = 1.0e-5
    omega_d: float = 1000.0
    sha_kp: tuple = (1.0e-6, 3.0e-6)
    sha_ki: tuple = (1.0e-5, 3.0e-5)
    sha_kd: tuple = (0.0, 0.0)
    ema_kp: tuple = (1.0e-4, 3.0e-4)
    ema_ki: tuple = (1.0e-3, 3.0e-3)
    ema_kd: tuple = (0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "d_f1", check_real("force.d_f1", self.d_f1, "1/N", low=0.0))
        object.__setattr__(self, "d_f2", check_real("force.d_f2", self.d_f2, "s/N", low=0.0))
        object.__setattr__(self, "omega_d", check_real("force.omega_d", self.omega_d,
                                                       "rad/s", low=0.0))
        for name, unit in _RANGE_UNITS.items():
            val = getattr(self, name)
            if not isinstance(val, (tuple, list)) or len(val) != 2:
                raise ParameterError(f"force.{name} = {shorten(val)} must be a (min, max) pair "
                                     f"in {unit}")
            lo = check_real(f"force.{name}[0]", val[0], unit, low=0.0, low_open=False)
            hi = check_real(f"force.{name}[1]", val[1], unit, low=lo, low_open=False)
            object.__setattr__(self, name, (lo, hi))

    def as_list(self) -> list[float]:
        """Flat ranges ``[sha_kp_min, sha_kp_max, ..., ema_kd_max]``."""
        return [v for name in _RANGE_UNITS for v in getattr(self, name)]

    def to_dict(self) -> dict:
        """JSON-ready dict of all fields."""
        d: dict[str, Any] = {"d_f1": self.d_f1, "d_f2": self.d_f2, "omega_d": self.omega_d}
        d.update({name: list(getattr(self, name)) for name in _RANGE_UNITS})
        return d


@dataclass(frozen=True)
class PositionScaling:
    """Input scaling of the position schedulers (Table 2 universes).

    Attributes
    ----------
    g_e : float
        Position-error gain [1/m]: ``G_e e_p`` in fuzzy units; default 1e4, so the
        outermost peaks (+-10) correspond to +-1 mm (+-10 mrad at the surface).
    g_de : float
        Error-rate gain [s/m]; default 500, so +-50 corresponds to +-0.1 m/s
        (close to the trajectory's 0.12 m/s velocity limit).
    """

    g_e: float = 1.0e4
    g_de: float = 500.0

    def __post_init__(self):
        object.__setattr__(self, "g_e", check_real("scaling.g_e", self.g_e, "1/m", low=0.0))
        object.__setattr__(self, "g_de", check_real("scaling.g_de", self.g_de, "s/m", low=0.0))

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {"g_e": self.g_e, "g_de": self.g_de}


DEFAULT_FORCE = ForceLoopParams()
DEFAULT_SCALING = PositionScaling()
