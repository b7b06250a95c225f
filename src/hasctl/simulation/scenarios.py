"""Scenarios as data: command signal, jerk load, duration, controller sample rate.

:data:`SCENARIOS` holds the paper's two test cases (Section 5):

- ``"step"`` - a 30 mrad step of the surface command at t = 0, 5 s long;
- ``"dynamic"`` - the paper's unnamed "dynamic signal"; we choose a 30 mrad,
  1 Hz sinusoid starting at t = 0 (docs/assumptions.md);

plus ``"sine"``, ``"chirp"`` (0.1 -> 3 Hz) and ``"multisine"`` (0.5, 1, 2 Hz).
Each has the jerk load of :class:`JerkLoad` at 2.5 s: a force on the surface
attachment (opposing positive motion) that rises linearly in ``rise_time``
(a constant force rate, the "jerk" edge), is held for ``hold_time`` and is
released linearly in ``fall_time``.

TOML layout (:func:`load_scenario`; unknown keys are rejected)::

    base = "step"          # optional, a named scenario to start from
    name = "my-step"
    duration = 5.0         # [s]
    sample_rate = 10000.0  # controller rate [Hz]
    substeps = 1           # RK4 steps per controller sample (when RK4 is used)
    integrator = "exact"   # or "rk4" (the previous integrator)
    [command]  kind = "step", amplitude = 0.03 [rad], start_time, frequency [Hz],
               f_end [Hz], frequencies [Hz, list]
    [load]     enabled, start_time [s], amplitude [N], rise_time, hold_time, fall_time [s]
    [sensors]  preset = "ideal" (default) or "typical", then any of
               position_noise_rms [m], force_noise_rms [N] (white noise, RMS per sample),
               position_resolution [m], force_resolution [N] (quantisation steps, 0 = none),
               seed (integer >= 0); the fields override the preset
               (:class:`hasctl.plant.sensor_model.SensorModel`)
    [fault]    kind, time [s] (in [0, duration)), size [kind unit; only for the kinds with
               one, then required], monitor (default true)
               (:class:`hasctl.simulation.fault_spec.Fault`; no table: a healthy run)
    operation = "active-active"   # or "sha-active" / "ema-active": the other lane in
                                  # standby (hasctl.controllers.monitoring.OPERATIONS)
    monitor = true         # optional: monitors on (or off) whatever the fault says
    [injection] channel = "u_sv" or "u_m", amplitude [A or V], frequency [Hz]: a sine
               added at that plant input (:mod:`hasctl.simulation.injection`)

The written form (:meth:`Scenario.to_toml`) lists every sensor field and no preset; it
omits ``[sensors]`` for the default (ideal sensors, seed 0), so files written before the option
existed read and write the same. ``[fault]`` is written only for a scenario with a fault,
``operation`` only when not active/active, ``monitor`` only when set, ``[injection]``
only with one.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._toml import read_toml, replace_from_table
from ..controllers.monitoring import check_operation
from ..errors import (
    ParameterError,
    check_real,
    check_table,
    check_text,
    checked_replace,
    shorten,
    suggest,
    with_source,
)
from ..plant.sensor_model import SensorModel
from .fault_spec import Fault, fault_from_table
from .injection import Injection, injection_from_table

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["Command", "JerkLoad", "Scenario", "SCENARIOS", "get_scenario", "load_scenario",
           "scenario_from_dict"]

_KINDS = ("step", "sine", "chirp", "multisine")
INTEGRATORS = ("exact", "rk4")


@dataclass(frozen=True)
class Command:
    """Surface angle command theta_ref(t).

    Attributes
    ----------
    kind : {"step", "sine", "chirp", "multisine"}
        Signal type.
    amplitude : float
        Step height or peak amplitude [rad] (default 0.03 = 30 mrad).
    start_time : float
        Time the signal starts [s]; zero before.
    frequency : float
        Sine frequency, chirp start frequency [Hz].
    f_end : float
        Chirp end frequency at the end of the run [Hz].
    frequencies : tuple of float
        Multisine frequencies [Hz]; each component has ``amplitude/len`` so the
        peak never exceeds ``amplitude``.
    """

    kind: str = "step"
    amplitude: float = 0.03
    start_time: float = 0.0
    frequency: float = 1.0
    f_end: float = 3.0
    frequencies: tuple = (0.5, 1.0, 2.0)

    def __post_init__(self):
        if not isinstance(self.kind, str) or self.kind not in _KINDS:
            raise ParameterError("command.kind = "
                                 f"{shorten(self.kind)}{suggest(str(self.kind), _KINDS)}"
                                 f" is not allowed; allowed: {', '.join(_KINDS)}")
        check_real("command.amplitude", self.amplitude, "rad", low=-0.5, high=0.5,
                   low_open=False)
        check_real("command.start_time", self.start_time, "s", low=0.0, low_open=False)
        check_real("command.frequency", self.frequency, "Hz", low=0.0)
        check_real("command.f_end", self.f_end, "Hz", low=0.0)
        if not isinstance(self.frequencies, (tuple, list)) or not self.frequencies:
            raise ParameterError(f"command.frequencies = {shorten(self.frequencies)} is not "
                                 "allowed; "
                                 "allowed: a non-empty list of frequencies in Hz, each > 0")
        object.__setattr__(self, "frequencies", tuple(
            check_real("command.frequencies[]", f, "Hz", low=0.0) for f in self.frequencies))

    def evaluate(self, t: ArrayLike, duration: float = 5.0) -> np.ndarray:
        """theta_ref [rad] at times ``t`` [s] (chirp sweeps over ``duration``)."""
        t = np.asarray(t, dtype=float)
        tau = t - self.start_time
        on = tau >= 0.0
        a = self.amplitude
        if self.kind == "step":
            y = np.full_like(t, a)
        elif self.kind == "sine":
            y = a * np.sin(2 * np.pi * self.frequency * tau)
        elif self.kind == "chirp":
            span = max(duration - self.start_time, 1e-12)
            k = (self.f_end - self.frequency) / span
            y = a * np.sin(2 * np.pi * (self.frequency * tau + 0.5 * k * tau**2))
        else:
            n = len(self.frequencies)
            # summed term by term from zero: the same additions, in the same order, as the
            # built-in sum() this replaced (bit-identical), with an array type for mypy
            y = np.zeros_like(t)
            for f in self.frequencies:
                y = y + a / n * np.sin(2 * np.pi * f * tau)
        return np.where(on, y, 0.0)

    def to_dict(self) -> dict:
        """JSON/TOML-ready dict."""
        d = dataclasses.asdict(self)
        d["frequencies"] = list(self.frequencies)
        return d


@dataclass(frozen=True)
class JerkLoad:
    """Trapezoidal external load on the surface attachment (opposes positive motion).

    Attributes
    ----------
    enabled : bool
        Apply the load.
    start_time : float
        Onset [s] (paper: 2.5 s).
    amplitude : float
        Held force [N] (docs/assumptions.md: sized so that the PID baseline deviates
        by about the paper's 3 mrad).
    rise_time, fall_time : float
        Linear ramp durations [s] (> 0: a finite force rate).
    hold_time : float
        Duration at the full level [s].
    """

    enabled: bool = True
    start_time: float = 2.5
    amplitude: float = 3.5e3
    rise_time: float = 0.01
    hold_time: float = 1.0
    fall_time: float = 0.01

    def __post_init__(self):
        if not isinstance(self.enabled, bool):
            raise ParameterError(f"load.enabled = {shorten(self.enabled)} must be true or false")
        check_real("load.start_time", self.start_time, "s", low=0.0, low_open=False)
        check_real("load.amplitude", self.amplitude, "N", low=-1e7, high=1e7)
        check_real("load.rise_time", self.rise_time, "s", low=0.0)
        check_real("load.fall_time", self.fall_time, "s", low=0.0)
        check_real("load.hold_time", self.hold_time, "s", low=0.0, low_open=False)

    @property
    def end_time(self) -> float:
        """Time the load is fully released [s]."""
        return self.start_time + self.rise_time + self.hold_time + self.fall_time

    def as_array(self) -> np.ndarray:
        """``[start, rise, hold, fall, amplitude]`` for the compiled
        :func:`hasctl.simulation.load.load_force` (amplitude 0 if off)."""
        return np.array([self.start_time, self.rise_time, self.hold_time, self.fall_time,
                         self.amplitude if self.enabled else 0.0])

    def to_dict(self) -> dict:
        """JSON/TOML-ready dict."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Scenario:
    """One simulation case.

    Attributes
    ----------
    name : str
        Label.
    command : Command
        theta_ref(t).
    load : JerkLoad
        External load.
    duration : float
        Simulated time [s].
    sample_rate : float
        Controller sample rate [Hz] (default 10 kHz; the engine also checks it
        against the plant's fastest mode).
    substeps : int
        RK4 steps of the plant per controller sample (when RK4 is used).
    integrator : {"exact", "rk4"}
        How the plant is propagated between samples: ``"exact"`` (default; the exact
        discretisation of the linear-valve plant with its limiter events and load edges,
        :mod:`hasctl.simulation.discrete`; the orifice valve law is nonlinear and always
        uses RK4) or ``"rk4"`` (``substeps`` RK4 steps for every sample: the previous
        integrator, kept for comparison).
    sensors : SensorModel
        Noise and quantisation of the measured positions and forces (default ideal;
        :meth:`SensorModel.typical` for the protocol's levels).
    fault : Fault or None
        One fault with its onset (default None: healthy; :mod:`hasctl.simulation.fault_spec`).
    operation : str
        ``"active-active"`` (default), ``"sha-active"`` or ``"ema-active"`` (the other
        lane in standby; :data:`hasctl.controllers.monitoring.OPERATIONS`).
    monitor : bool or None
        Whether the fault monitors run (:attr:`monitoring`); None (default): they run
        when the scenario has a fault whose ``monitor`` is true.
    injection : Injection or None
        A sine added at a plant input (default None; :mod:`hasctl.simulation.injection`).
    """

    name: str = "custom"
    command: Command = field(default_factory=Command)
    load: JerkLoad = field(default_factory=JerkLoad)
    duration: float = 5.0
    sample_rate: float = 10_000.0
    substeps: int = 1
    integrator: str = "exact"
    sensors: SensorModel = field(default_factory=SensorModel)
    fault: Fault | None = None
    operation: str = "active-active"
    monitor: bool | None = None
    injection: Injection | None = None

    def __post_init__(self):
        check_text("scenario.name", self.name)
        check_real("scenario.duration", self.duration, "s", low=0.0, high=3600.0)
        check_real("scenario.sample_rate", self.sample_rate, "Hz", low=0.0, high=1e7)
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, int) or not (
                1 <= self.substeps <= 1000):
            raise ParameterError(f"scenario.substeps = {shorten(self.substeps)} must be an integer "
                                 "in [1, 1000]")
        if not isinstance(self.integrator, str) or self.integrator not in INTEGRATORS:
            raise ParameterError(
                f"scenario.integrator = {shorten(self.integrator)}"
                f"{suggest(str(self.integrator), INTEGRATORS)} is not allowed; allowed: "
                f"{', '.join(INTEGRATORS)}")
        if not isinstance(self.command, Command) or not isinstance(self.load, JerkLoad):
            raise ParameterError("scenario.command must be a Command and scenario.load a JerkLoad")
        if not isinstance(self.sensors, SensorModel):
            raise ParameterError(f"scenario.sensors = {shorten(self.sensors)} must be a "
                                 "SensorModel (hasctl.plant.sensor_model)")
        if self.fault is not None and not isinstance(self.fault, Fault):
            raise ParameterError(f"scenario.fault = {shorten(self.fault)} must be a Fault "
                                 "(hasctl.simulation.fault_spec) or None")
        check_operation(self.operation)
        if self.injection is not None:
            if not isinstance(self.injection, Injection):
                raise ParameterError(f"scenario.injection = {shorten(self.injection)} must be "
                                     "an Injection (hasctl.simulation.injection) or None")
            if self.injection.frequency >= 0.5 * self.sample_rate:
                raise ParameterError(
                    f"scenario '{self.name}': injection.frequency = "
                    f"{self.injection.frequency:g} Hz is at or above the Nyquist frequency "
                    f"{0.5 * self.sample_rate:g} Hz; allowed < {0.5 * self.sample_rate:g} Hz")
        if self.monitor is not None and not isinstance(self.monitor, bool):
            raise ParameterError(f"scenario.monitor = {shorten(self.monitor)} must be true, "
                                 "false or left out")
        if self.fault is not None and self.fault.time >= self.duration:
            raise ParameterError(
                f"scenario '{self.name}': fault.time = {self.fault.time:g} s is at or after "
                f"the run's end, duration = {self.duration:g} s; allowed fault.time in "
                "[0, duration)")
        if self.load.enabled and self.load.end_time > self.duration + 1e-12:
            raise ParameterError(
                f"scenario '{self.name}': load window {self.load.start_time:g}-"
                f"{self.load.end_time:g} s ends beyond the run's end, duration = "
                f"{self.duration:g} s; allowed: load.start_time + rise_time + hold_time + "
                "fall_time <= duration")
        if self.command.start_time >= self.duration:
            raise ParameterError(
                f"scenario '{self.name}': command.start_time = {self.command.start_time:g} s "
                f"is at or after the run's end, duration = {self.duration:g} s; allowed "
                "command.start_time < duration")
        nyq = 0.5 * self.sample_rate
        c = self.command
        used = {"step": [], "sine": [("command.frequency", c.frequency)],
                "chirp": [("command.frequency", c.frequency), ("command.f_end", c.f_end)],
                "multisine": [(f"command.frequencies[{i}]", f)
                              for i, f in enumerate(c.frequencies)]}[c.kind]
        for name, f in used:
            if f >= nyq:
                raise ParameterError(
                    f"scenario '{self.name}': {name} = {f:g} Hz is at or above the Nyquist "
                    f"frequency {nyq:g} Hz of the {self.sample_rate:g} Hz sample rate; "
                    f"allowed < {nyq:g} Hz")
        n = self.duration * self.sample_rate
        if abs(n - round(n)) > 1e-6 * max(n, 1.0):
            raise ParameterError(f"scenario.duration = {self.duration:g} s is not a whole "
                                 f"number of samples at {self.sample_rate:g} Hz")

    @property
    def monitoring(self) -> bool:
        """Whether the fault monitors run: :attr:`monitor` if set, else the fault's
        ``monitor`` flag (False for a healthy scenario)."""
        if self.monitor is not None:
            return self.monitor
        return self.fault is not None and self.fault.monitor

    @property
    def dt(self) -> float:
        """Controller sample period [s]."""
        return 1.0 / self.sample_rate

    @property
    def n_samples(self) -> int:
        """Number of controller samples."""
        return int(round(self.duration * self.sample_rate))

    def replace(self, **changes: Any) -> Scenario:
        """Return a copy with fields replaced (validated again; unknown names refused)."""
        return checked_replace(self, changes)

    def to_toml(self) -> str:
        """TOML text that :func:`load_scenario` reads back to an equal scenario."""
        from .._toml import dumps
        return dumps(self.to_dict())

    def to_dict(self) -> dict:
        """JSON/TOML-ready dict (``sensors`` only when not the default: the module docstring)."""
        d = {"name": self.name, "duration": self.duration, "sample_rate": self.sample_rate,
             "substeps": self.substeps, "integrator": self.integrator,
             "command": self.command.to_dict(),
             "load": self.load.to_dict()}
        if self.sensors != SensorModel():
            d["sensors"] = self.sensors.to_dict()
        if self.fault is not None:
            d["fault"] = self.fault.to_dict()
        if self.operation != "active-active":
            d["operation"] = self.operation
        if self.monitor is not None:
            d["monitor"] = self.monitor
        if self.injection is not None:
            d["injection"] = self.injection.to_dict()
        return d


SCENARIOS: dict[str, Scenario] = {
    "step": Scenario("step", Command("step")),
    "dynamic": Scenario("dynamic", Command("sine", frequency=1.0)),
    "sine": Scenario("sine", Command("sine", frequency=1.0)),
    "chirp": Scenario("chirp", Command("chirp", frequency=0.1, f_end=3.0)),
    "multisine": Scenario("multisine", Command("multisine")),
}
"""Named scenarios (module docstring)."""


def get_scenario(name: str) -> Scenario:
    """Return the named scenario or raise ParameterError with the close match.

    Parameters
    ----------
    name : str
        A key of :data:`SCENARIOS`.

    Returns
    -------
    Scenario
        Command amplitude in [rad], times in [s], rate in [Hz].
    """
    if not isinstance(name, str) or name not in SCENARIOS:
        raise ParameterError(f"scenario {shorten(name)} is unknown{suggest(name, SCENARIOS)}; "
                             f"allowed: {', '.join(SCENARIOS)}")
    return SCENARIOS[name]


_TOP = ("base", "name", "duration", "sample_rate", "substeps", "integrator", "command", "load",
        "sensors", "fault", "operation", "monitor", "injection")


def _sensors_from_table(data, base: SensorModel, source: str) -> SensorModel:
    """The ``[sensors]`` table: an optional ``preset`` (with the table's ``seed``), then the
    fields it sets [m, N]."""
    if not isinstance(data, dict):
        raise ParameterError(f"{source}: [sensors] must be a table, not "
                             f"{type(data).__name__} {shorten(data)}")
    data = dict(data)
    if "preset" in data:
        name = data.pop("preset")
        try:
            base = SensorModel.preset(name, data.get("seed", 0))
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc}") from None
    names = ["preset", *(f.name for f in dataclasses.fields(SensorModel))]
    for k in data:
        if k not in names:
            raise ParameterError(f"{source}: unknown key sensors.{k}{suggest(k, names)}; "
                                 f"allowed: {', '.join(names)}")
    return base.replace(**data)



def scenario_from_dict(data: dict, source: str = "scenario") -> Scenario:
    """Build a scenario from a dict (TOML layout of the module docstring).

    Parameters
    ----------
    data : dict
        Keys as in the module docstring (amplitude [rad], times [s], rates [Hz], load [N]).
    source : str
        Origin used in error messages.

    Returns
    -------
    Scenario

    Raises
    ------
    ParameterError
        Unknown keys (with the close match) or invalid values.
    """
    data = check_table(data, source, "a scenario", _TOP)
    base = get_scenario(data.get("base", "step"))
    kw = {k: data[k] for k in ("name", "duration", "sample_rate", "substeps", "integrator",
                               "operation", "monitor") if k in data}
    if "command" in data:
        kw["command"] = replace_from_table(Command, data["command"], base.command, "command",
                                           source)
    if "load" in data:
        kw["load"] = replace_from_table(JerkLoad, data["load"], base.load, "load", source)
    if "sensors" in data:
        kw["sensors"] = _sensors_from_table(data["sensors"], base.sensors, source)
    for key, reader in (("fault", fault_from_table), ("injection", injection_from_table)):
        if key in data:
            try:
                kw[key] = reader(data[key], source)
            except ParameterError as exc:
                msg = str(exc)
                raise ParameterError(msg if msg.startswith(source) else f"{source}: {msg}"
                                     ) from None
    return base.replace(**kw)


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario from a TOML file.

    Parameters
    ----------
    path : str or pathlib.Path
        TOML file.

    Returns
    -------
    Scenario
        Amplitude [rad], times [s], sample rate [Hz], load [N].
    """
    p = Path(path)
    data = read_toml(p, "scenario", f"is empty; expected at least one of {', '.join(_TOP)} "
                                    "(an empty or truncated file is rejected)")
    try:
        return scenario_from_dict(data, source=str(p))
    except ParameterError as exc:
        raise with_source(exc, p) from None
