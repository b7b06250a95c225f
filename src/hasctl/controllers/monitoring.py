"""Fault monitoring and reconfiguration of the flight-control computer: settings and data.

The monitors (compiled in :mod:`hasctl.controllers.kernels.monitor`) and the
reconfiguration they trigger are documented in docs/model.md, section 'Monitoring and
reconfiguration'. This module holds what the flight-control computer is given:

- :class:`MonitorSettings` - thresholds and persistence times (:data:`DEFAULT_MONITOR`);
- :data:`OPERATIONS` - active/active or active/standby (which lane is active);
- :func:`solo_strategy` - the survivor's controller after a reconfiguration: its position
  PID with the stored solo gains (:func:`hasctl.controllers.tuned_files.solo_gains`, designed
  by :mod:`hasctl.analysis.solo`; the same for every
  strategy), no feed-forward, no scheduling, no force loop (the trajectory generator,
  where the strategy has one, stays, so the reference stays smooth);
- the lane positions the design model predicts for the command, against which the
  per-lane monitors compare the measured positions, are computed where runs are prepared:
  :func:`hasctl.simulation.reference.reference_positions`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, check_real, shorten, suggest
from .tuned_files import solo_gains

if TYPE_CHECKING:
    from .strategies import Strategy

__all__ = ["MonitorSettings", "DEFAULT_MONITOR", "OPERATIONS", "check_operation",
           "pack_monitor", "solo_strategy", "NO_REFERENCE"]

OPERATIONS = ("active-active", "sha-active", "ema-active")
"""Operation of the pair: both lanes active (default), or one active and the other in
standby (passive, following the surface: the SHA's mode valve in bypass, or the EMA's drive
inhibited with its windings open); ``"sha-active"`` = SHA active, EMA standby."""


def check_operation(value: object) -> str:
    """``value`` if it is one of :data:`OPERATIONS`, else a one-line ParameterError.

    Parameters
    ----------
    value : object
        The operation to check (a name [-] of :data:`OPERATIONS`).

    Returns
    -------
    str
        ``value``.
    """
    if not isinstance(value, str) or value not in OPERATIONS:
        raise ParameterError(f"scenario.operation = {shorten(value)}"
                             f"{suggest(str(value), OPERATIONS)} is not allowed; allowed: "
                             f"{', '.join(OPERATIONS)}")
    return value


@dataclass(frozen=True)
class MonitorSettings:
    """Thresholds and persistence times of the monitors (docs/model.md, 'Monitoring and
    reconfiguration', where each value's reason is given).

    Attributes
    ----------
    force_fight : float
        Threshold on the measured ``|F_s - F_m|`` [N].
    force_fight_time : float
        Persistence [s].
    discrepancy : float
        Threshold on ``|x_s - x_m|`` measured [m].
    discrepancy_time : float
        Persistence [s].
    lane : float
        Threshold on a lane's ``|x_lane - x_hat_lane|`` [m].
    lane_time : float
        Persistence [s].
    confirm_time : float
        Window after a detection in which a lane monitor may isolate [s].
    primary : str
        The lane kept on a detection no lane monitor isolates, ``"sha"`` (default) or
        ``"ema"`` [-]; the other lane is passivated.
    """

    force_fight: float = 11.0e3
    force_fight_time: float = 0.05
    discrepancy: float = 0.11e-3
    discrepancy_time: float = 0.05
    lane: float = 0.63e-3
    lane_time: float = 0.05
    confirm_time: float = 0.1
    primary: str = "sha"

    def __post_init__(self):
        for f, unit in (("force_fight", "N"), ("discrepancy", "m"), ("lane", "m")):
            check_real(f"monitor.{f}", getattr(self, f), unit, low=0.0)
        for f in ("force_fight_time", "discrepancy_time", "lane_time", "confirm_time"):
            check_real(f"monitor.{f}", getattr(self, f), "s", low=0.0, low_open=False,
                       high=60.0)
        if self.primary not in ("sha", "ema"):
            raise ParameterError(f"monitor.primary = {shorten(self.primary)} is not allowed; "
                                 "allowed: 'sha', 'ema'")

    def replace(self, **changes: Any) -> MonitorSettings:
        """A copy with fields replaced (validated again).

        Parameters
        ----------
        **changes
            Field name -> value ([N], [m], [s]).

        Returns
        -------
        MonitorSettings
        """
        return dataclasses.replace(self, **changes)


DEFAULT_MONITOR = MonitorSettings()
"""The default settings (docs/model.md, 'Monitoring and reconfiguration')."""

NO_REFERENCE = np.zeros((1, 2))
"""Reference of an unmonitored run (never read)."""
NO_REFERENCE.setflags(write=False)


def _samples(time_s: float, dt: float) -> float:
    return float(max(1, int(round(time_s / dt))))


def pack_monitor(settings: MonitorSettings | None, operation: str, dt: float,
                 on: bool) -> np.ndarray:
    """The packed monitor parameters of :mod:`hasctl.controllers.kernels.monitor`.

    Parameters
    ----------
    settings : MonitorSettings or None
        Thresholds [N, m] and times [s] (None: :data:`DEFAULT_MONITOR`).
    operation : str
        One of :data:`OPERATIONS`.
    dt : float
        Controller sample period [s] (persistence times become sample counts, at least 1).
    on : bool
        Whether the monitors run.

    Returns
    -------
    ndarray, shape (N_MP,)
    """
    from .kernels.monitor import (  # the compiled layouts: loaded with the engine
        MP_CONFIRM_N,
        MP_FF,
        MP_FF_N,
        MP_LANE,
        MP_LANE_N,
        MP_ON,
        MP_PD,
        MP_PD_N,
        MP_PRIMARY,
        MP_STANDBY,
        N_MP,
    )
    s = DEFAULT_MONITOR if settings is None else settings
    if not isinstance(s, MonitorSettings):
        raise ParameterError(f"monitor settings must be MonitorSettings, got "
                             f"{type(s).__name__}")
    mp = np.zeros(N_MP)
    mp[MP_ON] = 1.0 if on else 0.0
    mp[MP_FF], mp[MP_FF_N] = s.force_fight, _samples(s.force_fight_time, dt)
    mp[MP_PD], mp[MP_PD_N] = s.discrepancy, _samples(s.discrepancy_time, dt)
    mp[MP_LANE], mp[MP_LANE_N] = s.lane, _samples(s.lane_time, dt)
    mp[MP_CONFIRM_N] = _samples(s.confirm_time, dt)
    mp[MP_STANDBY] = 0.0 if check_operation(operation) == "active-active" else 1.0
    mp[MP_PRIMARY] = 0.0 if s.primary == "sha" else 1.0
    return mp


def solo_strategy(strategy: Strategy) -> Strategy:
    """The survivor's controller after a reconfiguration (module docstring).

    Parameters
    ----------
    strategy : Strategy
        The strategy of the pair.

    Returns
    -------
    Strategy
        Named ``"<name> solo"``: fixed PIDs with the solo gains
        (:func:`hasctl.controllers.tuned_files.solo_gains`, kp [A/m, V/m], ki, kd), the strategy's
        trajectory generator, no feed-forward, no fuzzy scheduling, no force loop.
    """
    return dataclasses.replace(strategy, name=f"{strategy.name} solo", feedforward=False,
                               fuzzy=False, force_loop=False, gains=solo_gains())


def __getattr__(name: str) -> Any:
    # Deprecated path (issue 23): the design-model reference is a simulation run, computed
    # where runs are prepared, hasctl.simulation.reference.reference_positions. Looked up by
    # name (importlib, not an import statement: no arrow from this layer up to the one that
    # runs simulations); removed in the next release.
    if name == "reference_positions":
        import importlib
        import warnings
        warnings.warn("hasctl.controllers.monitoring.reference_positions moved to "
                      "hasctl.simulation.reference.reference_positions; the old path is "
                      "removed in the next release", DeprecationWarning, stacklevel=2)
        return importlib.import_module("hasctl.simulation.reference").reference_positions
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
