"""Validated, packed runs: :func:`prepare` turns a scenario, a strategy and a plant into
an immutable :class:`Job`, everything the compiled loop of :mod:`.engine` needs (the
public names stay importable from :mod:`hasctl.simulation.engine`).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from ..controllers.design import DesignModel
from ..controllers.kernels.layout import pack_controller
from ..controllers.monitoring import (
    NO_REFERENCE,
    MonitorSettings,
    pack_monitor,
    solo_strategy,
)
from ..controllers.strategies import Strategy
from ..errors import ParameterError, SimulationError
from ..parameters import TABLE5, HASParameters
from ..plant.faults import F_BYPASS, F_INHIBIT, FAULT_CODES, PLANT_FAULTS
from ..plant.layout import N_STATES, pack_parameters
from ..plant.options import PlantOptions
from ..plant.sensor_model import N_SENSOR, noise_samples
from .discrete import Discretisation, discretise
from .divergence import divergence_bounds
from .fault_spec import PRESSURE_FAULTS, pack_fault
from .injection import pack_injection
from .scenarios import Scenario

__all__ = ["prepare", "Job", "MIN_SAMPLES_PER_MODE", "fastest_mode_hz", "DEFAULT_OPTIONS"]

MIN_SAMPLES_PER_MODE = 10.0
"""The controller rate must be at least this many times the plant's fastest mode [Hz]."""
DEFAULT_OPTIONS = PlantOptions()
"""Default plant options (linear valve law, paper efficiency, limits on)."""
NO_NOISE = np.zeros((1, N_SENSOR))
"""The noise array of ideal sensors (never read by the loop)."""
NO_NOISE.setflags(write=False)
_PLANT_FAULT_KINDS = tuple(k for k, c in FAULT_CODES.items() if c in PLANT_FAULTS)
"""Fault kinds that change the plant's equations (RK4 after the onset)."""


@functools.lru_cache(maxsize=64)
def fastest_mode_hz(params: HASParameters, options: PlantOptions) -> float:
    """Fastest open-loop mode of the linear plant [Hz] (|eigenvalue| / 2 pi).

    Parameters
    ----------
    params : HASParameters
        Parameter set.
    options : PlantOptions
        Modelling options.
    """
    from ..plant.linear import linear_model
    a = linear_model(params, options)[0]
    return float(np.max(np.abs(np.linalg.eigvals(a)))) / (2 * np.pi)


def check_representable(params: HASParameters, options: PlantOptions,
                        sample_rate: float) -> float:
    """Refuse a plant whose fastest mode the sampled loop cannot represent.

    Parameters
    ----------
    params : HASParameters
        The simulated plant's parameters (SI).
    options : PlantOptions
        Its modelling options.
    sample_rate : float
        The loop's sample rate [Hz] (10 kHz by default).

    Returns
    -------
    float
        The fastest mode [Hz] (:func:`fastest_mode_hz`), at most ``sample_rate /``
        :data:`MIN_SAMPLES_PER_MODE`.

    Raises
    ------
    ParameterError
        The fastest mode is above that bound. The message names the parameter that
        puts it there (the field that differs from Table 5 and whose Table 5 value alone
        brings the mode back within the bound; else the one furthest from Table 5 in
        decades), its value, unit and Table 5 value, and the sample rate; with Table 5
        values only it names the sample rate.
    """
    f_max = fastest_mode_hz(params, options)
    limit = sample_rate / MIN_SAMPLES_PER_MODE
    if f_max <= limit:
        return f_max
    culprit = _mode_culprit(params, options, limit)
    if culprit is None:
        raise ParameterError(
            f"scenario.sample_rate = {sample_rate:g} Hz is too low for this plant: its "
            f"fastest mode is {f_max:.0f} Hz; allowed >= {MIN_SAMPLES_PER_MODE:g} x "
            f"{f_max:.0f} = {MIN_SAMPLES_PER_MODE * f_max:.0f} Hz")
    from ..errors import in_words
    sec, fname, value, unit, default = culprit
    name = in_words(f"{sec}.{fname}", f"[{sec}] {fname}")
    raise ParameterError(
        f"{name} = {value:g} {unit} gives the plant a mode at {f_max:.4g} Hz, which the "
        f"{sample_rate / 1e3:g} kHz loop cannot represent; allowed: a plant whose every mode "
        f"is at most {limit:g} Hz (the sample rate / {MIN_SAMPLES_PER_MODE:g}; Table 5: "
        f"{fname} = {default:g} {unit})")


def _mode_culprit(params, options, limit_hz):
    """``(section, field, value, unit, Table 5 value)`` of the parameter behind a mode above
    ``limit_hz`` [Hz], or None when every field has its Table 5 value."""
    from ..parameters import _decades_from_default
    ref, got = TABLE5.to_dict(), params.to_dict()
    changed = [f"{sec}.{k}" for sec, fields in got.items() for k, v in fields.items()
               if ref[sec].get(k) != v]
    if not changed:
        return None
    changed.sort(key=lambda q: -_decades_from_default(params, q))
    pick = changed[0]
    for q in changed:
        sec, k = q.split(".")
        try:
            back = params.replace(**{f"{sec}__{k}": ref[sec][k]})
        except ParameterError:      # the others alone are not a valid set
            continue
        if fastest_mode_hz(back, options) <= limit_hz:
            pick = q
            break
    sec, k = pick.split(".")
    section = getattr(params, sec)
    fdef = {f.name: f for f in dataclasses.fields(section)}[k]
    return sec, k, getattr(section, k), fdef.metadata["unit"], ref[sec][k]


@dataclasses.dataclass(frozen=True, eq=False)
class Job:
    """One validated run, packed for the compiled loop (returned by :func:`prepare`).

    The arrays are read-only; :func:`simulate` copies the initial states.

    Attributes
    ----------
    scenario, strategy, params, options
        What is run: the scenario, the controller, the simulated plant.
    design : DesignModel
        What the controller believes (packed as ``d``).
    design_source : str
        Where the design model came from: ``"plant"`` (default: the simulated
        plant's own parameters and options), ``"strategy"`` or ``"run"``.
    p : ndarray
        Packed plant parameters (:mod:`hasctl.plant.layout`).
    d : ndarray
        Packed design model (same layout).
    cp : ndarray
        Packed controller parameters (:mod:`hasctl.controllers.kernels.layout`).
    cs0 : ndarray
        Initial controller state.
    tables : tuple of ndarray
        Fuzzy tables ``(fz_in, fz_rules, fz_out, fz_same)``.
    cmd : ndarray
        Command ``x_r = r_c theta_ref`` at each sample [m].
    lp : ndarray
        Load parameters (:meth:`JerkLoad.as_array`).
    dt : float
        Sample period [s].
    x0 : ndarray
        Initial plant state [SI].
    mode : int
        Plant propagation: 1 exact (:mod:`.discrete`), 0 RK4 for every sample
        (``scenario.integrator == "rk4"`` or the orifice valve law).
    disc : Discretisation or None
        The exact discretisation (None in RK4 mode).
    bounds : ndarray, shape (8,)
        The divergence envelope ``|x_i| <= bounds[i]`` of the simulated plant
        (:func:`hasctl.simulation.divergence.divergence_bounds`) [state units].
    sensors_on : int
        1 when the scenario's sensors are not ideal (the loop then corrupts the
        measurements), 0 otherwise (the layer is skipped).
    sensor_noise : ndarray, shape (n_samples, 4) or (1, 4)
        Noise added to the measured ``x_s, x_m, F_s, F_m`` at each sample [m, m, N, N]
        (:func:`hasctl.plant.sensor_model.noise_samples`); one row of zeros for ideal
        sensors.
    sensor_quanta : ndarray, shape (4,)
        Quantisation steps of those channels [m, m, N, N] (0: none).
    fault : ndarray, shape (N_FAULT,)
        The packed fault (:func:`hasctl.simulation.fault_spec.pack_fault`; all zeros for a
        healthy run; the standby lane's mode set for active/standby operation).
        Read-only: :func:`simulate` copies it (the loop stores a stuck sensor's value and
        the lane modes in it).
    monitor : ndarray, shape (N_MP,)
        The packed monitor settings (:func:`hasctl.controllers.monitoring.pack_monitor`;
        ``monitor[MP_ON] = 0``: the monitors do not run).
    cp_solo : ndarray
        Packed controller of the survivor after a reconfiguration, and of the active
        lane in active/standby operation
        (:func:`hasctl.controllers.monitoring.solo_strategy`).
    injection : ndarray, shape (n_samples,) or (1,)
        The injected samples [A or V] (:func:`hasctl.simulation.injection.pack_injection`).
    inject_channel : int
        0 none, 1 ``u_sv``, 2 ``u_m``.
    reference : ndarray, shape (n_samples, 2) or (1, 2)
        The lane positions the design model predicts [m]
        (:func:`hasctl.simulation.reference.reference_positions`, filled in by
        :func:`~hasctl.simulation.engine.simulate`; one row of zeros from :func:`prepare`
        and when the monitors do not run).
    """

    scenario: Scenario
    strategy: Strategy
    params: HASParameters
    options: PlantOptions
    design: DesignModel
    design_source: str
    p: np.ndarray
    d: np.ndarray
    cp: np.ndarray
    cs0: np.ndarray
    tables: tuple
    cmd: np.ndarray
    lp: np.ndarray
    dt: float
    x0: np.ndarray
    mode: int
    disc: Discretisation | None
    bounds: np.ndarray
    sensors_on: int
    sensor_noise: np.ndarray
    sensor_quanta: np.ndarray
    fault: np.ndarray
    monitor: np.ndarray
    cp_solo: np.ndarray
    reference: np.ndarray
    injection: np.ndarray
    inject_channel: int

    @property
    def n_samples(self) -> int:
        """Number of controller samples of the run."""
        return self.scenario.n_samples


_CMD_CACHE_SAMPLES = 1 << 20
"""Command arrays up to this many samples are kept (:func:`_command_samples`)."""


def _command_samples(command, duration, n, dt, r_c):
    """The command ``x_r = r_c theta_ref(k dt)`` [m] of samples ``0..n-1``, read-only; the
    last few of at most ``_CMD_CACHE_SAMPLES`` samples are kept (repeated runs of one
    scenario, as in tuning and batches, share them), keyed on the command's value and on
    its ``evaluate`` function (a replaced method is evaluated anew)."""
    if n <= _CMD_CACHE_SAMPLES:
        return _command_samples_cached(type(command).evaluate, command, duration, n, dt, r_c)
    return _command_samples_new(type(command).evaluate, command, duration, n, dt, r_c)


def _command_samples_new(evaluate, command, duration, n, dt, r_c):
    t = np.arange(n) * dt
    cmd = np.ascontiguousarray(r_c * evaluate(command, t, duration))
    cmd.setflags(write=False)
    return cmd


_command_samples_cached = functools.lru_cache(maxsize=8)(_command_samples_new)


def _resolve_design(strategy, params, options, design):
    if design is not None:
        if not isinstance(design, DesignModel):
            raise ParameterError(f"design must be a DesignModel, got {type(design).__name__}")
        return design, "run"
    if strategy.design is not None:
        return strategy.design, "strategy"
    return DesignModel(params, options), "plant"


def prepare(scenario: Scenario, strategy: Strategy, params: HASParameters = TABLE5,
            options: PlantOptions = DEFAULT_OPTIONS, design: DesignModel | None = None,
            monitor: MonitorSettings | None = None) -> Job:
    """Validate a run and pack everything the compiled loop needs.

    Parameters
    ----------
    scenario, strategy, params, options, design, monitor
        As for :func:`simulate`.

    Returns
    -------
    Job
        The packed, read-only run (SI units; command ``x_r`` [m] per sample).

    Raises
    ------
    ParameterError
        Wrong types, or a sample rate below ``MIN_SAMPLES_PER_MODE`` times the plant's
        fastest mode (the zero-order hold would then excite it; the RK4 substeps
        must also resolve it).
    SimulationError
        A packed array (parameters, controller data, command samples, load) holds
        a non-finite value (names the array and the index or time).
    """
    if not isinstance(scenario, Scenario):
        raise ParameterError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    if not isinstance(strategy, Strategy):
        raise ParameterError(f"strategy must be a Strategy, got {type(strategy).__name__}")
    if not isinstance(params, HASParameters):
        raise ParameterError(f"params must be HASParameters, got {type(params).__name__}")
    if not isinstance(options, PlantOptions):
        raise ParameterError(f"options must be PlantOptions, got {type(options).__name__}")
    design, source = _resolve_design(strategy, params, options, design)
    f_max = check_representable(params, options, scenario.sample_rate)
    mode = 0 if scenario.integrator == "rk4" or options.valve_law == "orifice" else 1
    fault = scenario.fault
    plant_fault = fault is not None and fault.kind in _PLANT_FAULT_KINDS
    h_lam = 2 * np.pi * f_max / (scenario.sample_rate * scenario.substeps)
    standby = scenario.operation != "active-active"
    if (mode == 0 or plant_fault or standby or scenario.monitoring) and h_lam > 1.0:
        raise ParameterError(
            f"scenario.substeps = {scenario.substeps} gives an RK4 step of "
            f"{1e6 / (scenario.sample_rate * scenario.substeps):.1f} us, too long for the "
            f"plant's fastest mode ({f_max:.0f} Hz); allowed: step x |lambda_max| <= 1")
    if fault is not None and fault.kind in PRESSURE_FAULTS and options.valve_law == "linear":
        import warnings

        from ..errors import HasctlWarning, in_words
        use = in_words("options.valve_law = 'orifice'", "--valve-law orifice")
        warnings.warn(f"fault {fault.kind} on the linear valve law: its load pressure is "
                      f"unbounded (no supply limit); use {use} for meaningful pressures and "
                      "forces", HasctlWarning, stacklevel=3)
    dt = scenario.dt
    p = pack_parameters(params, options)
    d = pack_parameters(design.params, design.options)
    cp, cs, tables = pack_controller(strategy, dt)
    cmd = _command_samples(scenario.command, scenario.duration, scenario.n_samples, dt,
                           params.surface.radius)
    lp = scenario.load.as_array()
    for label, arr in (("plant parameter vector p", p), ("design model vector d", d),
                       ("controller parameters", cp), ("controller state", cs),
                       ("command x_r", cmd), ("load", lp)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            k = int(bad[0])
            where = f"t = {k * dt:.6g} s" if label == "command x_r" else f"index {k}"
            raise SimulationError(
                f"{label} has a non-finite entry at {where} ({arr.flat[k]}; {bad.size} such "
                "entries); the compiled loop would turn it into garbage, so the run is refused")
    x0 = np.zeros(N_STATES)
    bounds = divergence_bounds(params, options)
    for arr in (p, d, cp, cs, cmd, lp, x0, bounds, *tables):
        arr.setflags(write=False)
    disc = discretise(p, dt, lp, scenario.n_samples) if mode == 1 else None
    sensors = scenario.sensors
    on = 0 if sensors.ideal else 1
    noise = noise_samples(sensors, scenario.n_samples) if on else NO_NOISE
    quanta = sensors.quanta
    quanta.setflags(write=False)
    fp = pack_fault(fault, scenario.sample_rate, params,
                    bypass=standby or scenario.monitoring)
    if scenario.operation == "sha-active":
        fp[F_INHIBIT] = 1.0
    elif scenario.operation == "ema-active":
        fp[F_BYPASS] = 1.0
    fp.setflags(write=False)
    mp = pack_monitor(monitor, scenario.operation, dt, scenario.monitoring)
    mp.setflags(write=False)
    cp_solo = cp
    if (standby or scenario.monitoring) and strategy.has_lti:
        raise ParameterError(
            f"strategy '{strategy.name}' has its own (LTI or Python) position or force "
            "controller(s), "
            "which the survivor's "
            "reconfiguration does not cover; allowed: operation = 'active-active' without "
            "monitoring (docs/controllers.md)")
    if standby or scenario.monitoring:
        cp_solo = pack_controller(solo_strategy(strategy), dt)[0]
        cp_solo.setflags(write=False)
    reference = NO_REFERENCE    # a monitored run's: filled in by simulate (.reference)
    return Job(scenario=scenario, strategy=strategy, params=params, options=options,
               design=design, design_source=source, p=p, d=d, cp=cp, cs0=cs, tables=tables,
               cmd=cmd, lp=lp, dt=dt, x0=x0, mode=mode, disc=disc, bounds=bounds,
               sensors_on=on, sensor_noise=noise, sensor_quanta=quanta, fault=fp,
               monitor=mp, cp_solo=cp_solo, reference=reference,
               injection=pack_injection(scenario.injection, scenario.n_samples, dt),
               inject_channel=0 if scenario.injection is None else scenario.injection.code)
