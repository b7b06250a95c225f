"""The runner of a prepared job: the compiled loop (:mod:`.loop`) in chunks, the wall-time
cap, the Python-controller path, and the result.

:func:`run_job` is what :func:`hasctl.simulation.engine.simulate` and the monitors'
design-model reference (:mod:`.reference`) run.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from ..controllers.kernels.layout import C_LTI_M, C_LTI_S, O_UM, O_USV
from ..controllers.kernels.monitor import (
    new_monitor_state,
)
from ..controllers.kernels.step import position_errors
from ..controllers.python_controller import PREVIOUS, checked_command
from ..errors import ParameterError, SimulationError, one_line, shorten
from ..plant.layout import (
    LIMIT_NAMES,
    MEAS_NAMES,
    N_LIMITS,
    N_MEAS,
    STATE_NAMES,
)
from .discrete import Discretisation
from .divergence import describe_crossing
from .job import NO_NOISE, Job
from .layout import (
    K_LIM0,
    N_COUNTS,
    N_LOG,
    N_STATS,
)
from .metrics import new_accumulators

if TYPE_CHECKING:
    from .results import SimulationResult

from .compiled_loop import (
    _CHUNK,
    _NO_DISC,
    _W_OUT,
    N_WORK,
    _fault_flags,
    _NoDisc,
    _run_chunk,
    _sense,
)

__all__ = ["run_job"]


class _PythonLoops:
    """The Python-controller path (:mod:`hasctl.controllers.python_controller`).

    Each sample: the measurements (:func:`_sense` on copies of the state and the fault,
    so the compiled sample that follows starts from the same arrays), the position errors
    (:func:`~hasctl.controllers.kernels.step.position_errors`), each Python loop's call,
    its checked command written into its hold block's state; then the compiled loop
    (:func:`_run_chunk`) runs that one sample, the same code as every other run. The
    previous sample's commands and limit flags for ``y`` are read off the work space and
    the counters after it.
    """

    def __init__(self, job, strategy, x, cs, fp, wk, counts, sensors):
        self.job, self.x, self.cs, self.fp, self.wk, self.counts = job, x, cs, fp, wk, counts
        self.sensors = sensors      # (sens_on, noise, quanta) as the compiled loop gets them
        self.loops = []
        for loop in strategy.python_loops:
            ctrl = getattr(strategy, f"{loop}_controller")
            h = C_LTI_S if loop == "sha" else C_LTI_M
            self.loops.append((loop, ctrl, int(job.cp[h + 3])))   # the hold state's index
        self.k_fault, _, self.f_sens, _ = _fault_flags(job.fault, job.scenario.n_samples + 1)
        self.y = np.zeros(N_MEAS)
        self.prev = dict.fromkeys(PREVIOUS, 0.0)
        for loop, ctrl, _ in self.loops:
            if ctrl.reset is not None:
                try:
                    ctrl.reset()
                except Exception as exc:
                    raise SimulationError(
                        f"controllers.{loop}: the Python controller {ctrl.name}'s reset "
                        f"raised {type(exc).__name__}: {one_line(str(exc), 200)} before "
                        "t = 0 s") from exc

    def run(self, k0, k1, args):
        """Samples ``k0..k1-1``; returns what :func:`_run_chunk` returns."""
        job, y, wk, counts = self.job, self.y, self.wk, self.counts
        x, cs, fp = self.x, self.cs, self.fp
        sens_on, noise, quanta = self.sensors
        lim0 = K_LIM0
        for k in range(k0, k1):
            t = k * job.dt
            _sense(k, t, x.copy(), job.p, y, sens_on, noise, quanta, fp.copy(), self.f_sens,
                   self.k_fault)
            e_s, e_m = position_errors(job.cmd[k], y, job.cp, cs)
            seen = dict(zip(MEAS_NAMES, y.tolist(), strict=True))
            seen.update(self.prev)
            for loop, ctrl, slot in self.loops:
                try:
                    u = ctrl.fn(t, e_s if loop == "sha" else e_m, dict(seen))
                except Exception as exc:
                    raise SimulationError(
                        f"controllers.{loop}: the Python controller {ctrl.name} raised "
                        f"{type(exc).__name__}: {one_line(str(exc), 200)} at t = {t:.6g} s "
                        f"(sample {k})") from exc
                cs[slot] = checked_command(u, loop, ctrl.name, t)
            before = counts[lim0:lim0 + N_LIMITS].copy()
            status, kk, i = _run_chunk(k, k + 1, *args)
            if status != 0:
                return status, kk, i
            prev = self.prev
            prev["u_sv_prev"] = float(wk[_W_OUT + O_USV])
            prev["u_m_prev"] = float(wk[_W_OUT + O_UM])
            for j, name in enumerate(LIMIT_NAMES):
                prev[f"{name}_prev"] = float(counts[lim0 + j] - before[j])
        return 0, k1, -1


def run_job(job: Job, log_every: int, max_wall_time: float, max_samples: int
            ) -> SimulationResult:
    """Run a prepared job in the compiled loop (:func:`hasctl.simulation.engine.simulate`).

    Parameters
    ----------
    job : Job
        The run, from :func:`hasctl.simulation.job.prepare` (with its monitors' reference
        filled in when they run).
    log_every : int
        Keep every ``log_every``-th sample [-] (0: none; checked by the caller).
    max_wall_time : float
        Wall-time cap [s].
    max_samples : int
        Sample-count cap [-].

    Returns
    -------
    SimulationResult
    """
    from .results import SimulationResult
    scenario, strategy, params = job.scenario, job.strategy, job.params
    strategy.check_rates(scenario.sample_rate)
    n = scenario.n_samples
    if log_every > n:
        raise ParameterError(f"log_every = {shorten(log_every)} is larger than the run's {n} "
                             "samples; allowed an integer in [1, number of samples] (or 0/None)")
    if n > max_samples:
        raise ParameterError(f"scenario has {n} samples; allowed <= max_samples = {max_samples}")
    x = job.x0.copy()
    cs = job.cs0.copy()
    # the loop writes every entry of every logged row: no zero fill needed
    log = (np.empty(((n - 1) // log_every + 1, N_LOG)) if log_every > 0
           else np.zeros((1, N_LOG)))
    wk = np.zeros(N_WORK)
    counts = np.zeros(N_COUNTS)
    acc = new_accumulators()
    stats = np.zeros(N_STATS)
    lim = np.zeros(1, dtype=np.int64)
    dc: Discretisation | _NoDisc = job.disc if job.disc is not None else _NO_DISC
    r_c = params.surface.radius
    sens_on = job.sensors_on
    noise = job.sensor_noise if sens_on else NO_NOISE
    quanta = job.sensor_quanta if sens_on else NO_NOISE[0]
    fp = job.fault.copy()          # the loop stores a stuck sensor's value, lane modes in it
    ms = new_monitor_state()
    op = scenario.operation
    lane = np.array([0.0 if op == "ema-active" else 1.0, 0.0 if op == "sha-active" else 1.0,
                     0.0])
    args = (x, job.p, job.d, job.cp, cs, *job.tables, job.cmd, job.lp, job.dt,
            scenario.substeps, job.mode, dc.D, dc.DL, dc.M, dc.ML, dc.kbad, dc.corr, r_c,
            log_every, log, counts, acc, stats, lim, wk, job.bounds, sens_on, noise, quanta,
            fp, job.monitor, ms, job.reference, job.cp_solo, lane, job.injection,
            job.inject_channel)
    py = (_PythonLoops(job, strategy, x, cs, fp, wk, counts, (sens_on, noise, quanta))
          if strategy.python_loops else None)
    t0 = time.perf_counter()
    for k0 in range(0, n, _CHUNK):
        k1 = min(n, k0 + _CHUNK)
        if py is None:
            status, k, i = _run_chunk(k0, k1, *args)
        else:
            status, k, i = py.run(k0, k1, args)     # the same args, one sample at a time
        if status != 0:
            t_bad = (k + 1) * job.dt
            where = f"(scenario '{scenario.name}', strategy '{strategy.name}')"
            if not np.isfinite(x[i]):
                raise SimulationError(f"simulation diverged: state {STATE_NAMES[i]} became "
                                      f"non-finite at t = {t_bad:.6g} s {where}")
            raise SimulationError(f"{describe_crossing(t_bad, i, x[i], job.bounds[i])} "
                                  f"{where}")
        if time.perf_counter() - t0 > max_wall_time:
            raise SimulationError(
                f"simulation stopped at t = {k1 * job.dt:.6g} s: wall-time cap "
                f"max_wall_time = {max_wall_time:g} s exceeded")
    wall = time.perf_counter() - t0
    return SimulationResult(job=job, log=log if log_every > 0 else None, counts=counts,
                            log_every=log_every, final_state=x.copy(), wall_time=wall,
                            accumulators=acc, stats=stats, monitor_state=ms)
