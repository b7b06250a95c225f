"""The compiled sampled-data simulation engine.

The controllers (:func:`hasctl.controllers.loop.controller_step`) run at the
scenario's fixed sample rate; their commands are held constant (zero-order
hold) while the continuous plant, :func:`hasctl.plant.rhs.plant_rhs` (the same
function as :meth:`hasctl.Plant.nonlinear`), is integrated to the next sample
with ``substeps`` classical RK4 steps. The jerk load is evaluated at the RK4
stage times (it is continuous, not sampled). The whole loop is one numba
function (``cache=True``), run in chunks so that a wall-time cap can stop a
runaway run between chunks.

Accuracy: checked against a ``solve_ivp`` (Radau, rtol 1e-10) integration of
the same sampled-data loop in ``tests/test_engine_reference.py``.
"""

from __future__ import annotations

import functools
import time

import numpy as np

from .._jit import njit
from ..controllers.loop import N_OUT, N_WORK, controller_step, pack_controller
from ..controllers.strategies import Strategy
from ..errors import ParameterError, SimulationError
from ..parameters import TABLE5, HASParameters
from ..plant import PlantOptions, pack_parameters
from ..plant.rhs import P_KMS, P_KS, STATE_NAMES, limit_activity, plant_rhs
from .scenarios import Scenario, load_force

__all__ = ["simulate", "prepare", "N_LOG", "LOG_COLUMNS", "N_COUNTS", "COUNT_NAMES",
           "MIN_SAMPLES_PER_MODE", "fastest_mode_hz"]

from ..controllers.loop import OUTPUT_NAMES as _ON  # noqa: E402

LOG_COLUMNS = ("t", "x_r") + STATE_NAMES + ("F_s", "F_m", "F_load", "lim_isv", "lim_xsv",
                                             "lim_um", "lim_im") + _ON
"""Raw log columns, SI units (controller outputs as in OUTPUT_NAMES)."""
N_LOG = len(LOG_COLUMNS)
_L_OUT = 17
COUNT_NAMES = ("lim_isv", "lim_xsv", "lim_um", "lim_im",
               "fzlim_pos_e_sha", "fzlim_pos_de_sha", "fzlim_pos_e_ema", "fzlim_pos_de_ema",
               "fzlim_force_e_sha", "fzlim_force_de_sha", "fzlim_force_e_ema",
               "fzlim_force_de_ema", "aw_sha", "aw_ema")
N_COUNTS = len(COUNT_NAMES)
MIN_SAMPLES_PER_MODE = 10.0
"""The controller rate must be at least this many times the plant's fastest mode [Hz]."""
_CHUNK = 5000
DEFAULT_OPTIONS = PlantOptions()
"""Default plant options (linear valve law, paper efficiency, limits on)."""


@njit
def _rk4_sample(x, u, p, t0, dt, nsub, lp, w):
    h = dt / nsub
    k1, k2, k3, k4, xt = w[0], w[1], w[2], w[3], w[4]
    for s in range(nsub):
        t = t0 + s * h
        u[2] = load_force(t, lp)
        plant_rhs(x, u, p, k1)
        for i in range(8):
            xt[i] = x[i] + 0.5 * h * k1[i]
        u[2] = load_force(t + 0.5 * h, lp)
        plant_rhs(xt, u, p, k2)
        for i in range(8):
            xt[i] = x[i] + 0.5 * h * k2[i]
        plant_rhs(xt, u, p, k3)
        for i in range(8):
            xt[i] = x[i] + h * k3[i]
        u[2] = load_force(t + h, lp)
        plant_rhs(xt, u, p, k4)
        for i in range(8):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit
def _run_chunk(k0, k1, x, p, cp, cs, fz_in, fz_rules, fz_out, fz_same, cmd, lp, dt, nsub,
               log_every, log, counts):
    """Samples k0..k1-1; returns (status, index): 0 ok, 1 non-finite state (index = state)."""
    out = np.zeros(N_OUT)
    u = np.zeros(3)
    flags = np.zeros(4)
    w = np.zeros((5, 8))
    ws = np.zeros(N_WORK)
    for k in range(k0, k1):
        t = k * dt
        controller_step(cmd[k], x, p, cp, cs, fz_in, fz_rules, fz_out, fz_same, out, ws)
        u[0] = out[0]
        u[1] = out[1]
        u[2] = load_force(t, lp)
        limit_activity(x, u, p, flags)
        for q in range(4):
            counts[q] += flags[q]
        for q in range(8):
            counts[4 + q] += out[27 + q]
        counts[12] += out[25]
        counts[13] += out[26]
        if k % log_every == 0:
            r = k // log_every
            log[r, 0] = t
            log[r, 1] = cmd[k]
            for i in range(8):
                log[r, 2 + i] = x[i]
            log[r, 10] = p[P_KS] * (x[0] - x[6])
            log[r, 11] = p[P_KMS] * (x[3] - x[6])
            log[r, 12] = u[2]
            for q in range(4):
                log[r, 13 + q] = flags[q]
            for q in range(N_OUT):
                log[r, 17 + q] = out[q]
        _rk4_sample(x, u, p, t, dt, nsub, lp, w)
        for i in range(8):
            if not np.isfinite(x[i]):
                return 1, k, i
    return 0, k1, -1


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
    from ..plant import Plant
    a = np.asarray(Plant(params, options).linear().A)
    return float(np.max(np.abs(np.linalg.eigvals(a)))) / (2 * np.pi)


def prepare(scenario: Scenario, strategy: Strategy, params: HASParameters = TABLE5,
            options: PlantOptions = DEFAULT_OPTIONS) -> dict:
    """Validate a run and pack everything the compiled loop needs.

    Parameters
    ----------
    scenario, strategy, params, options
        As for :func:`simulate`.

    Returns
    -------
    dict
        ``p, cp, cs, tables, cmd (x_r at each sample [m]), lp, dt, x0``.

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
    f_max = fastest_mode_hz(params, options)
    if scenario.sample_rate < MIN_SAMPLES_PER_MODE * f_max:
        raise ParameterError(
            f"scenario.sample_rate = {scenario.sample_rate:g} Hz is too low for this plant: "
            f"its fastest mode is {f_max:.0f} Hz; allowed >= {MIN_SAMPLES_PER_MODE:g} x "
            f"{f_max:.0f} = {MIN_SAMPLES_PER_MODE * f_max:.0f} Hz")
    h_lam = 2 * np.pi * f_max / (scenario.sample_rate * scenario.substeps)
    if h_lam > 1.0:
        raise ParameterError(
            f"scenario.substeps = {scenario.substeps} gives an RK4 step of "
            f"{1e6 / (scenario.sample_rate * scenario.substeps):.1f} us, too long for the "
            f"plant's fastest mode ({f_max:.0f} Hz); allowed: step x |lambda_max| <= 1")
    dt = scenario.dt
    p = pack_parameters(params, options)
    cp, cs, tables = pack_controller(strategy, dt)
    t = np.arange(scenario.n_samples) * dt
    cmd = params.surface.radius * scenario.command.evaluate(t, scenario.duration)
    lp = scenario.load.as_array()
    for label, arr in (("plant parameter vector p", p), ("controller parameters", cp),
                       ("controller state", cs), ("command x_r", cmd), ("load", lp)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            k = int(bad[0])
            where = f"t = {k * dt:.6g} s" if label == "command x_r" else f"index {k}"
            raise SimulationError(
                f"{label} has a non-finite entry at {where} ({arr.flat[k]}; {bad.size} such "
                "entries); the compiled loop would turn it into garbage, so the run is refused")
    return {"p": p, "cp": cp, "cs": cs, "tables": tables, "cmd": np.ascontiguousarray(cmd),
            "lp": lp, "dt": dt, "x0": np.zeros(8)}


def simulate(scenario: Scenario, strategy: Strategy, params: HASParameters = TABLE5,
             options: PlantOptions = DEFAULT_OPTIONS, log_every: int = 1,
             max_wall_time: float = 600.0, max_samples: int = 100_000_000):
    """Simulate one scenario with one strategy on the nonlinear plant.

    Parameters
    ----------
    scenario : Scenario
        Command, load, duration, controller rate, RK4 substeps.
    strategy : Strategy
        Controller configuration.
    params : HASParameters
        Plant parameters (default Table 5); the feed-forward uses the same (perfect model).
    options : PlantOptions
        Valve law, efficiency placement, limits.
    log_every : int
        Keep every ``log_every``-th sample in the result (metrics use the logged samples;
        limit and fuzzy-input counts use every sample).
    max_wall_time : float
        Wall-time cap [s]; exceeded -> SimulationError.
    max_samples : int
        Sample-count cap; a longer scenario -> ParameterError.

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        A state became non-finite (names the time and the state) or the wall-time cap hit.

    Notes
    -----
    Paper Section 5 (the sampled-data loop of Figure 2 with Eq. 17-22).
    """
    from .results import SimulationResult
    if isinstance(log_every, bool) or not isinstance(log_every, int) or log_every < 1:
        raise ParameterError(f"log_every = {log_every!r} must be an integer >= 1")
    job = prepare(scenario, strategy, params, options)
    n = scenario.n_samples
    if n > max_samples:
        raise ParameterError(f"scenario has {n} samples; allowed <= max_samples = {max_samples}")
    x = job["x0"].copy()
    cs = job["cs"]
    n_log = (n - 1) // log_every + 1
    log = np.zeros((n_log, N_LOG))
    counts = np.zeros(N_COUNTS)
    t0 = time.perf_counter()
    for k0 in range(0, n, _CHUNK):
        k1 = min(n, k0 + _CHUNK)
        status, k, i = _run_chunk(k0, k1, x, job["p"], job["cp"], cs, *job["tables"],
                                  job["cmd"], job["lp"], job["dt"], scenario.substeps,
                                  log_every, log, counts)
        if status != 0:
            raise SimulationError(
                f"simulation diverged: state {STATE_NAMES[i]} became non-finite at "
                f"t = {(k + 1) * job['dt']:.6g} s (scenario '{scenario.name}', strategy "
                f"'{strategy.name}')")
        if time.perf_counter() - t0 > max_wall_time:
            raise SimulationError(
                f"simulation stopped at t = {k1 * job['dt']:.6g} s: wall-time cap "
                f"max_wall_time = {max_wall_time:g} s exceeded")
    wall = time.perf_counter() - t0
    return SimulationResult(scenario=scenario, strategy=strategy, params=params,
                            options=options, log=log, counts=counts, log_every=log_every,
                            final_state=x.copy(), wall_time=wall)
