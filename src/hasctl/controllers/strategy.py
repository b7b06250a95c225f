"""The :class:`Strategy` object (which components are on, and their gains) and the named
structures (:data:`STRUCTURES`: every component combination with the hand-tuned gains).

Plain data: nothing here reads a file. The named strategies with their stored tuned sets
are :data:`hasctl.controllers.strategies.STRATEGIES` (the registry).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any

from ..errors import ParameterError, check_real, check_text, checked_replace, shorten, suggest
from .design import DesignModel
from .force import DEFAULT_FORCE, DEFAULT_SCALING, ForceLoopParams, PositionScaling
from .gains import HAND_TUNED, GainSet
from .lti import LTIController
from .python_controller import PythonController
from .ranges import DEFAULT_RANGES, GainRanges
from .trajectory import TrajectoryParams

__all__ = ["Strategy", "COMPONENTS", "STRUCTURES", "structure"]

COMPONENTS = ("traj", "ff", "fuzzy", "force")
_FF_LOADS = ("predicted", "measured")


@dataclass(frozen=True)
class Strategy:
    """One controller configuration.

    Attributes
    ----------
    name : str
        Label.
    trajectory : bool
        Use the trajectory generator (Eq. 17); otherwise the loops track the raw command.
    feedforward : bool
        Add the model-inversion feed-forward (Eq. 18-19); needs ``trajectory``.
    fuzzy : bool
        Schedule the position (and force) PID gains with the fuzzy schedulers (Eq. 20-22).
    force_loop : bool
        Add the force controllers' outputs u_11, u_21 (Figure 5).
    gains : GainSet
        Fixed position-loop gains (used when ``fuzzy`` is off).
    ranges : GainRanges
        Scheduled position-gain ranges (Eq. 21, used when ``fuzzy`` is on).
    trajectory_params : TrajectoryParams
        omega_tr [rad/s], zeta_tr [-] and the limits [m/s, m/s^2].
    scaling : PositionScaling
        Input gains of the position schedulers.
    force : ForceLoopParams
        D_f1, D_f2 and the force-gain ranges.
    ff_load : {"predicted", "measured"}
        Load force fed to the feed-forward: the predicted equal share of the
        surface's inertia (and air spring) load, or the measured actuator force
        with its numerically differentiated rate (the paper's literal form).
    schedule_rate : float
        Update rate of the fuzzy schedulers [Hz] (default 1000 Hz): the
        scheduled gains K' are re-inferred every ``fs / schedule_rate``-th
        controller sample and held in between, while the PIDs, the
        feed-forward and the force loops run at the full sample rate ``fs``.
        Must divide ``fs`` (checked when the run is prepared); a value equal
        to ``fs`` schedules at every sample (docs/assumptions.md).
    design : DesignModel or None
        The plant the controller is designed for (its feed-forward model, anti-windup
        limits, load share). None (default): the simulated plant's own parameters and
        options, i.e. a perfect model (:mod:`hasctl.controllers.design`).
    sha_controller, ema_controller : LTIController, PythonController or None
        A user's position controller replacing that loop's PID (fixed or scheduled: the
        loop is then no longer scheduled): an LTI controller, run as a discrete
        state-space block in the compiled loop (:mod:`hasctl.controllers.lti`), or a
        Python callable called every sample, slowly
        (:mod:`hasctl.controllers.python_controller`); docs/controllers.md. None: the PID.
    sha_force_controller, ema_force_controller : LTIController or None
        A user's force controller (loop ``"sha_force"`` or ``"ema_force"``,
        :func:`hasctl.controllers.lti.lti_controller`) replacing that actuator's force PID
        (fixed at mid-range or scheduled: it is then no longer scheduled): error-only, from
        the force error ``e_fs`` or ``e_fm`` [N] to ``u_11`` [A] or ``u_21`` [V], run as a
        discrete state-space block in the compiled loop. Needs ``force_loop``. None: the PID.
    """

    name: str = "custom"
    trajectory: bool = False
    feedforward: bool = False
    fuzzy: bool = False
    force_loop: bool = False
    gains: GainSet = HAND_TUNED
    ranges: GainRanges = DEFAULT_RANGES
    trajectory_params: TrajectoryParams = field(default_factory=TrajectoryParams)
    scaling: PositionScaling = DEFAULT_SCALING
    force: ForceLoopParams = DEFAULT_FORCE
    ff_load: str = "predicted"
    schedule_rate: float = 1000.0
    design: DesignModel | None = None
    sha_controller: LTIController | PythonController | None = None
    ema_controller: LTIController | PythonController | None = None
    sha_force_controller: LTIController | None = None
    ema_force_controller: LTIController | None = None

    def __post_init__(self):
        check_text("strategy.name", self.name)
        for key in ("trajectory", "feedforward", "fuzzy", "force_loop"):
            if not isinstance(getattr(self, key), bool):
                raise ParameterError(
                    f"strategy.{key} = {shorten(getattr(self, key))} must be true or false")
        if self.feedforward and not self.trajectory:
            raise ParameterError(
                f"strategy '{self.name}': feedforward = true needs trajectory = true "
                "(the feed-forward uses the trajectory's velocity, acceleration and jerk)")
        if self.ff_load not in _FF_LOADS:
            raise ParameterError(
                "strategy.ff_load = "
                f"{shorten(self.ff_load)}{suggest(str(self.ff_load), _FF_LOADS)} "
                f"is not allowed; allowed: {', '.join(_FF_LOADS)}")
        object.__setattr__(self, "schedule_rate", check_real(
            "strategy.schedule_rate", self.schedule_rate, "Hz", low=0.0))
        checks = (("gains", GainSet), ("ranges", GainRanges),
                  ("trajectory_params", TrajectoryParams), ("scaling", PositionScaling),
                  ("force", ForceLoopParams))
        for key, cls in checks:
            if not isinstance(getattr(self, key), cls):
                raise ParameterError(f"strategy.{key} must be a {cls.__name__}")
        if self.design is not None and not isinstance(self.design, DesignModel):
            raise ParameterError("strategy.design must be a DesignModel or None")
        for loop in ("sha", "ema"):
            c = getattr(self, f"{loop}_controller")
            if c is not None and (not isinstance(c, (LTIController, PythonController))
                                  or c.loop != loop):
                raise ParameterError(f"strategy.{loop}_controller must be an LTIController "
                                     f"(hasctl.controllers.lti_controller) or a "
                                     f"PythonController of loop '{loop}', or None")
        for loop in ("sha_force", "ema_force"):
            c = getattr(self, f"{loop}_controller")
            if c is None:
                continue
            if not isinstance(c, LTIController) or c.loop != loop:
                raise ParameterError(f"strategy.{loop}_controller must be an LTIController of "
                                     f"loop '{loop}' (hasctl.controllers.lti_controller(sys, "
                                     f"'{loop}')), or None")
            if not self.force_loop:
                raise ParameterError(f"strategy '{self.name}': {loop}_controller needs "
                                     "force_loop = true (it replaces that actuator's force "
                                     "PID); allowed: force_loop = true, or no force controller")

    def check_rates(self, sample_rate: float) -> None:
        """Refuse settings that contradict the controller's sample rate.

        Parameters
        ----------
        sample_rate : float
            Controller sample rate f_s [Hz].

        Raises
        ------
        ParameterError
            A scheduler rate above f_s (the schedulers cannot run faster than the loop),
            or a derivative-filter corner omega_d at or above the Nyquist frequency
            pi f_s [rad/s] (the Tustin filter cannot represent it).
        """
        if self.fuzzy and self.schedule_rate > sample_rate:
            raise ParameterError(
                f"strategy.schedule_rate = {self.schedule_rate:g} Hz is above the controller "
                f"sample rate {sample_rate:g} Hz; allowed <= the sample rate (the schedulers "
                "update every n-th sample)")
        nyq = math.pi * sample_rate
        corners = [("gains.sha.omega_d", self.gains.sha.omega_d),
                   ("gains.ema.omega_d", self.gains.ema.omega_d)]
        if self.force_loop:
            corners.append(("force.omega_d", self.force.omega_d))
        for name, w in corners:
            if w >= nyq:
                raise ParameterError(
                    f"strategy.{name} = {w:g} rad/s is at or above the Nyquist frequency "
                    f"pi f_s = {nyq:g} rad/s of the {sample_rate:g} Hz loop; allowed "
                    f"< {nyq:g} rad/s")

    @property
    def components(self) -> tuple[str, ...]:
        """The enabled components, in the order of :data:`COMPONENTS`."""
        flags = (self.trajectory, self.feedforward, self.fuzzy, self.force_loop)
        return tuple(c for c, f in zip(COMPONENTS, flags, strict=True) if f)

    def replace(self, **changes: Any) -> Strategy:
        """Return a copy with fields replaced (validated again; unknown names refused)."""
        return checked_replace(self, changes)

    def _repr_html_(self) -> str:
        """Notebook display: components, rates, gains with their units."""
        from ..display import strategy_html
        return strategy_html(self)

    def to_toml(self) -> str:
        """TOML text that :func:`load_strategy` reads back to an equal strategy.

        Raises
        ------
        ParameterError
            A loop runs a Python controller (a TOML file cannot hold a callable).
        """
        from .._toml import dumps
        if self.python_loops:
            raise ParameterError(
                f"strategy '{self.name}': loop '{self.python_loops[0]}' runs a Python "
                "controller, which a "
                "TOML file cannot hold; allowed in TOML: PIDs and LTI controllers")
        return dumps(self.to_dict())

    def to_dict(self) -> dict:
        """JSON/TOML-ready dict of every field."""
        return {"name": self.name, "trajectory": self.trajectory,
                "feedforward": self.feedforward, "fuzzy": self.fuzzy,
                "force_loop": self.force_loop, "ff_load": self.ff_load,
                "schedule_rate": self.schedule_rate,
                "gains": self.gains.to_dict(), "ranges": self.ranges.to_dict(),
                "trajectory_params": self.trajectory_params.to_dict(),
                "scaling": self.scaling.to_dict(), "force": self.force.to_dict(),
                **({"design": self.design.to_dict()} if self.design is not None else {}),
                **({"controllers": self.controllers_dict()} if self.has_lti else {})}

    @property
    def has_lti(self) -> bool:
        """True when a loop (position or force) runs a user's own controller (LTI or Python)
        instead of its PID."""
        return any(c is not None for c in self.own_controllers.values())

    @property
    def own_controllers(self) -> dict[str, LTIController | PythonController | None]:
        """``{loop: controller or None}`` for ``"sha"``, ``"ema"``, ``"sha_force"``,
        ``"ema_force"`` (None: that loop's PID)."""
        return {loop: getattr(self, f"{loop}_controller")
                for loop in ("sha", "ema", "sha_force", "ema_force")}

    @property
    def python_loops(self) -> tuple[str, ...]:
        """The loops (``"sha"``, ``"ema"``) that run a :class:`PythonController`."""
        return tuple(loop for loop in ("sha", "ema")
                     if isinstance(getattr(self, f"{loop}_controller"), PythonController))

    def controllers_dict(self) -> dict:
        """The ``[controllers]`` table: ``{loop: controller.to_dict()}`` of the own loops."""
        return {loop: c.to_dict() for loop, c in self.own_controllers.items() if c is not None}


def _structures() -> dict[str, Strategy]:
    """Every named structure with the hand-tuned gains and default ranges."""
    out = {}
    for traj, ff, fz, fc in itertools.product((False, True), repeat=4):
        if ff and not traj:
            continue
        flags = (traj, ff, fz, fc)
        comps = [c for c, f in zip(COMPONENTS, flags, strict=True) if f]
        name = "pid+" + "+".join(comps) if comps else "pid"
        if all(flags):
            name = "intelligent"
        out[name] = Strategy(name=name, trajectory=traj, feedforward=ff, fuzzy=fz,
                             force_loop=fc)
    full = out["intelligent"]
    out["intelligent-no-traj"] = full.replace(name="intelligent-no-traj", trajectory=False,
                                              feedforward=False)
    out["intelligent-no-ff"] = full.replace(name="intelligent-no-ff", feedforward=False)
    out["intelligent-no-fuzzy"] = full.replace(name="intelligent-no-fuzzy", fuzzy=False)
    out["intelligent-no-force"] = full.replace(name="intelligent-no-force", force_loop=False)
    out["intelligent-measured-ff"] = full.replace(name="intelligent-measured-ff",
                                                  ff_load="measured")
    return out


STRUCTURES = _structures()
"""Every named structure (hand-tuned gains, default ranges): built without reading a file."""


def structure(name: str) -> Strategy:
    """A named strategy structure with the hand-tuned gains and the default parameters.

    The starting point of tuning (so that a tuning problem does not depend on the
    stored tuned sets) and of the hand-tuned variants.

    Parameters
    ----------
    name : str
        A key of :data:`STRATEGIES` other than the ``*-hand-tuned`` ones.

    Returns
    -------
    Strategy
        Gains :data:`~hasctl.controllers.gains.HAND_TUNED` [A/m, V/m, ...].
    """
    if name not in STRUCTURES:
        raise ParameterError(f"strategy structure '{name}' is unknown"
                             f"{suggest(name, STRUCTURES)}; allowed: {', '.join(STRUCTURES)}")
    return STRUCTURES[name]
