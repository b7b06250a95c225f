"""Control strategies as data: which components are on, and their gains.

A :class:`Strategy` is a small frozen object. :data:`STRATEGIES` holds

- ``"pid"`` - the PID baseline: parallel PID with filtered derivative per
  actuator on the raw command (no trajectory, feed-forward or force loop),
  with the stored PSO-tuned gains (``hasctl/data/pid_gains.toml``);
- ``"intelligent"`` - the paper's nested-loop controller (Figure 2): trajectory
  generator, feed-forward, fuzzy-scheduled PID position loops, fuzzy force loops,
  with the stored PSO-tuned ranges (``hasctl/data/intelligent_tuning.toml``);
- every ablation in between, named ``"pid+" + "+".join(components)`` with the
  components in the order ``traj, ff, fuzzy, force`` (e.g. ``"pid+traj+ff"``),
  plus the aliases ``"intelligent-no-<component>"`` for removing one component
  (removing ``traj`` also removes ``ff``: the feed-forward needs the trajectory's
  derivatives); all of them carry the tuned intelligent strategy's gains, ranges
  and scalings, so each differs from ``intelligent`` only in its components;
- ``"classical"`` - the ``pid+traj+ff`` structure (trajectory generator,
  feed-forward, fixed PIDs) as tuned by the fair-comparison protocol
  (``hasctl/data/classical_tuning.toml``); until that file exists, the
  ``pid+traj+ff`` ablation above, renamed;
- ``"pid-hand-tuned"`` and ``"intelligent-hand-tuned"`` - the same structures with
  the hand-tuned gains (:data:`~hasctl.controllers.gains.HAND_TUNED`) and the
  default ranges around them;
- ``"pid-step-only"``, ``"classical-step-only"`` and ``"intelligent-step-only"`` -
  the sets tuned on the step alone before the fair protocol
  (``hasctl/data/*_step_only.toml``; classical = ``pid+traj+ff`` with the stored
  step-only PID gains and the step-only intelligent file's other settings).

Strategies are read from TOML with :func:`load_strategy`::

    base = "intelligent"        # optional: start from a named strategy
    name = "my-run"
    trajectory = true
    feedforward = true
    fuzzy = true
    force_loop = false
    ff_load = "predicted"       # or "measured"
    [trajectory_params]  omega = 40.0 ...
    [gains.sha] kp = 80.0 ...   (as hasctl.controllers.gains)
    [ranges]    sha_kp = [40.0, 120.0] ...
    [scaling]   g_e = 1e4, g_de = 500
    [force]     d_f1 = 2e-3 ...

A file written by ``hasctl tune`` is a strategy file too: its ``[tuning]`` table (the
record of how it was made) is read past, and a tuned PID gain file (``name``, ``source``,
``[sha]``, ``[ema]``, as ``pid_gains.toml``) is the ``pid`` strategy with those gains
(:func:`tuned_file_as_strategy`).

Instead of a ``[gains]`` table, ``gains = "file.toml"`` (a gain file in its own layout,
``[sha]``/``[ema]`` as ``hasctl tune`` writes it; relative to the strategy file); and a
loop's own LTI position controller (:mod:`hasctl.controllers.lti`, docs/controllers.md)::

    [controllers.sha]
    num = [0.05, 40.0, 2000.0]     # descending powers of s: error [m] -> [A]
    den = [0.001, 1.0, 0.0]        # dt = 1e-4 for a discrete controller (powers of z)
    [controllers.ema]
    ss = "ema.npz"                 # arrays A, B, C, D (relative to the strategy file)

and an actuator's own LTI force controller (needs ``force_loop = true``; error-only: the
force error e_fs or e_fm [N] -> u_11 [A] or u_21 [V])::

    [controllers.sha_force]
    num = [2e-4, 0.05]             # descending powers of s: force error [N] -> [A]
    den = [1.0, 0.0]
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._toml import read_toml, replace_from_table
from ..errors import (
    ParameterError,
    check_real,
    check_text,
    checked_replace,
    shorten,
    suggest,
    with_source,
)
from ..parameters import parameters_from_dict
from ..plant.options import PlantOptions
from .design import DesignModel
from .force import DEFAULT_FORCE, DEFAULT_SCALING, ForceLoopParams, PositionScaling
from .gains import HAND_TUNED, GainSet, gains_from_dict
from .lti import LTIController, controller_from_table
from .python_controller import PythonController
from .ranges import DEFAULT_RANGES, GainRanges
from .trajectory import TrajectoryParams

__all__ = ["Strategy", "STRATEGIES", "COMPONENTS", "get_strategy", "load_strategy",
           "strategy_from_dict", "design_from_dict", "structure", "tuned_file_as_strategy"]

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


_STRUCTURES = _structures()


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
    if name not in _STRUCTURES:
        raise ParameterError(f"strategy structure '{name}' is unknown"
                             f"{suggest(name, _STRUCTURES)}; allowed: {', '.join(_STRUCTURES)}")
    return _STRUCTURES[name]


def _as_structure(tuned: Strategy, name: str, st: Strategy) -> Strategy:
    """``tuned``'s gains and parameters with the component flags of structure ``st``."""
    return tuned.replace(name=name, trajectory=st.trajectory, feedforward=st.feedforward,
                         fuzzy=st.fuzzy, force_loop=st.force_loop, ff_load=st.ff_load)


def _build_all() -> dict[str, Strategy]:
    from .tuned import (
        data_path,
        read_intelligent_tuning,
        read_tuned_gains,
        tuned_classical,
        tuned_pid_gains,
    )
    tuned = read_intelligent_tuning(data_path("intelligent"), bases=_STRUCTURES)[0]
    out = {}
    for name, st in _STRUCTURES.items():
        if name == "pid":
            out[name] = st.replace(gains=tuned_pid_gains())
        else:
            out[name] = _as_structure(tuned, name, st)
    classical = tuned_classical()
    out["classical"] = (_as_structure(tuned, "classical", _STRUCTURES["pid+traj+ff"])
                        if classical is None else classical)
    out["pid-hand-tuned"] = _STRUCTURES["pid"].replace(name="pid-hand-tuned")
    out["intelligent-hand-tuned"] = _STRUCTURES["intelligent"].replace(
        name="intelligent-hand-tuned")
    step_pid = read_tuned_gains(data_path("pid", protocol="step-only"))[0]
    step_int = read_intelligent_tuning(data_path("intelligent", protocol="step-only"),
                                       bases=_STRUCTURES)[0]
    out["pid-step-only"] = _STRUCTURES["pid"].replace(name="pid-step-only", gains=step_pid)
    out["classical-step-only"] = _as_structure(step_int, "classical-step-only",
                                               _STRUCTURES["pid+traj+ff"]).replace(
        gains=step_pid)
    out["intelligent-step-only"] = step_int.replace(name="intelligent-step-only")
    return out




def get_strategy(name: str) -> Strategy:
    """Return the named strategy, or raise ParameterError with the close match.

    Parameters
    ----------
    name : str
        A key of :data:`STRATEGIES`.

    Returns
    -------
    Strategy
        With its gains in [A/m, V/m, ...] (:mod:`hasctl.controllers.gains`).
    """
    if not isinstance(name, str) or name not in STRATEGIES:
        raise ParameterError(f"strategy {shorten(name)} is unknown{suggest(name, STRATEGIES)}; "
                             f"allowed: {', '.join(STRATEGIES)}")
    return STRATEGIES[name]


_KEYS = ("base", "name", "trajectory", "feedforward", "fuzzy", "force_loop", "ff_load",
         "schedule_rate", "gains", "ranges", "trajectory_params", "scaling", "force", "design",
         "controllers")
_DESIGN_KEYS = ("name", "params", "options")


def design_from_dict(data: dict, source: str = "design") -> DesignModel:
    """Build a design model from a ``[design]`` table.

    Parameters
    ----------
    data : dict
        ``name`` (str), ``params`` (a parameter table ``{sha: {...}, ema: {...},
        surface: {...}}`` in SI units overriding Table 5) and ``options``
        (``valve_law``, ``efficiency``, ``limits``).
    source : str
        Origin used in error messages.

    Returns
    -------
    DesignModel
    """
    if not isinstance(data, dict):
        raise ParameterError(f"{source}: [design] must be a table, got {type(data).__name__}")
    for k in data:
        if k not in _DESIGN_KEYS:
            raise ParameterError(f"{source}: unknown key design.{k}{suggest(k, _DESIGN_KEYS)}; "
                                 f"allowed: {', '.join(_DESIGN_KEYS)}")
    params = parameters_from_dict(data.get("params", {}), source=f"{source} [design.params]")
    opts = data.get("options", {})
    if not isinstance(opts, dict):
        raise ParameterError(f"{source}: [design.options] must be a table")
    allowed = ("valve_law", "efficiency", "limits")
    for k in opts:
        if k not in allowed:
            raise ParameterError(f"{source}: unknown key design.options.{k}"
                                 f"{suggest(k, allowed)}; allowed: {', '.join(allowed)}")
    name = data.get("name", "")
    if not isinstance(name, str):
        raise ParameterError(f"{source}: design.name = {shorten(name)} must be a string")
    return DesignModel(params, PlantOptions(**opts), name=name)




def _gains_file(name, base, source, base_dir) -> GainSet:
    """The gain set of ``gains = "file.toml"`` (relative to ``base_dir``)."""
    from .gains import load_gains
    from .tuned import read_tuned_gains
    if not name:
        raise ParameterError(f"{source}: gains = {shorten(name)} must be a [gains] table or "
                             "the name of a gain file (\"file.toml\")")
    path = Path(name) if base_dir is None else Path(base_dir) / name
    if not path.is_file():
        raise ParameterError(f"{source}: gains file {shorten(str(path))} not found; allowed: "
                             "a gain file ([sha], [ema] as hasctl tune writes it)")
    data = read_toml(path, "gain")
    if isinstance(data.get("tuning"), dict):
        return read_tuned_gains(path)[0]
    return load_gains(path, base=base)


def _controllers(table, source, base_dir) -> dict:
    if not isinstance(table, dict):
        raise ParameterError(f"{source}: [controllers] must be a table with [controllers.sha], "
                             "[controllers.ema], [controllers.sha_force] and/or "
                             f"[controllers.ema_force], got {type(table).__name__}")
    out = {}
    loops = ("sha", "ema", "sha_force", "ema_force")
    for loop, t in table.items():
        if loop not in loops:
            raise ParameterError(f"{source}: unknown table [controllers.{shorten(loop)}]"
                                 f"{suggest(str(loop), loops)}; allowed: {', '.join(loops)}")
        out[f"{loop}_controller"] = controller_from_table(t, loop, source, base_dir)
    return out


def strategy_from_dict(data: dict, source: str = "strategy", bases: dict | None = None,
                       base_dir: str | Path | None = None) -> Strategy:
    """Build a strategy from a dict (the TOML layout of the module docstring).

    Parameters
    ----------
    data : dict
        Keys as in the module docstring; ``base`` names the starting strategy.
    source : str
        Origin used in error messages.
    bases : dict, optional
        Where ``base`` names are looked up (default :data:`STRATEGIES`).
    base_dir : str or pathlib.Path, optional
        Folder that file names (``gains = "file.toml"``, ``[controllers.<loop>] ss``) are
        relative to (the strategy file's folder; default the working directory).

    Returns
    -------
    Strategy
        Values in the units of the TOML layout (SI; gains in [A/m], [V/m], ...).

    Raises
    ------
    ParameterError
        Unknown keys (with the close match) or invalid values.
    """
    if not isinstance(data, dict):
        raise ParameterError(f"{source}: a strategy must be a table, not "
                             f"{type(data).__name__} {shorten(data)}")
    for k in data:
        if k not in _KEYS:
            raise ParameterError(f"{source}: unknown key '{k}'{suggest(k, _KEYS)}; "
                                 f"allowed: {', '.join(_KEYS)}")
    base_name = data.get("base", "pid")
    if bases is None:
        base = get_strategy(base_name)
    elif isinstance(base_name, str) and base_name in bases:
        base = bases[base_name]
    else:
        raise ParameterError(f"{source}: base {shorten(base_name)} is unknown"
                             f"{suggest(str(base_name), bases)}; allowed: {', '.join(bases)}")
    kw = {k: data[k] for k in ("name", "trajectory", "feedforward", "fuzzy", "force_loop",
                               "ff_load", "schedule_rate") if k in data}
    if isinstance(data.get("gains"), str):
        kw["gains"] = _gains_file(data["gains"], base.gains, source, base_dir)
    elif "gains" in data:
        kw["gains"] = gains_from_dict(data["gains"], base=base.gains, source=source)
    if "controllers" in data:
        kw.update(_controllers(data["controllers"], source, base_dir))
    for key, cls in (("ranges", GainRanges), ("trajectory_params", TrajectoryParams),
                     ("scaling", PositionScaling), ("force", ForceLoopParams)):
        if key in data:
            kw[key] = replace_from_table(cls, data[key], getattr(base, key), key, source)
    if "design" in data:
        kw["design"] = design_from_dict(data["design"], source)
    kw.setdefault("name", data.get("base", base.name) if "base" in data else "custom")
    return base.replace(**kw)


_GAIN_FILE_KEYS = ("name", "source", "sha", "ema")
"""Top-level keys of a gain file (``hasctl tune``'s PID output, ``solo_gains.toml``)."""


def tuned_file_as_strategy(data: dict) -> dict:
    """The strategy table of a file written by ``hasctl tune`` (or of any gain file).

    Parameters
    ----------
    data : dict
        The file's TOML content.

    Returns
    -------
    dict
        ``data`` without its ``[tuning]`` table (the record of the tuning, not a
        controller setting); a gain file (only ``name``, ``source``, ``[sha]``,
        ``[ema]`` besides ``[tuning]``) becomes ``base = "pid"`` with ``[gains]`` =
        the file's gains [A/m, V/m, ...]. Any other table is returned unchanged.
    """
    if not isinstance(data.get("tuning"), dict):
        return data
    out = {k: v for k, v in data.items() if k != "tuning"}
    if ("sha" in out or "ema" in out) and set(out) <= set(_GAIN_FILE_KEYS):
        return {"base": "pid", "name": "pid", "gains": out}
    return out


def load_strategy(path: str | Path) -> Strategy:
    """Read a strategy from a TOML file (layout in the module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        TOML file: the strategy layout, or a file written by ``hasctl tune``
        (:func:`tuned_file_as_strategy`).

    Returns
    -------
    Strategy
        Values in SI units (gains in [A/m], [V/m], ...).
    """
    p = Path(path)
    data = read_toml(p, "strategy", f"is empty; expected at least one of {', '.join(_KEYS)} "
                                    "(an empty or truncated file is rejected)")
    # a tuned file is read onto the bare structures (hand-tuned values), as the tuned
    # readers of hasctl.controllers.tuned do: the file alone defines the tuned values
    tuned = isinstance(data.get("tuning"), dict)
    try:
        st = strategy_from_dict(tuned_file_as_strategy(data), source=str(p),
                                base_dir=p.parent, bases=_STRUCTURES if tuned else None)
        if tuned:     # the gains name their file, as the tuned readers' do
            from .gains import with_file_source
            st = st.replace(gains=with_file_source(st.gains, p))
        return st
    except ParameterError as exc:
        raise with_source(exc, p) from None


STRATEGIES: dict[str, Strategy] = _build_all()
"""Named strategies: ``pid``, ``classical``, ``intelligent`` (PSO-tuned), every ablation, the
hand-tuned variants and the step-only sets (module docstring)."""
