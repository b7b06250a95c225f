"""Batches of simulations over a map/executor interface.

:func:`simulate_many` runs a list of jobs ``(scenario, strategy, params[, options])``
through ``executor.map`` - by default a local
``concurrent.futures.ProcessPoolExecutor`` with 2 workers (this machine's
cores). Anything with a ``map(fn, iterable)`` method works (a
``ThreadPoolExecutor``, the builtin-``map`` wrapper :class:`SerialExecutor`, or
a distributed executor such as dask's or mpi4py's ``MPIPoolExecutor``), so
sweeps, PSO and Monte-Carlo studies can be moved to a cluster unchanged. The
engine is deterministic, so results do not depend on the executor, and they
come back in job order.
"""

from __future__ import annotations

import concurrent.futures
import os

from ..errors import ParameterError
from ..parameters import TABLE5
from .engine import DEFAULT_OPTIONS, simulate

__all__ = ["simulate_many", "SerialExecutor", "run_job"]

_RETURNS = ("result", "metrics")


class SerialExecutor:
    """An executor that runs jobs one after another in this process (``map`` = builtin map).

    Results are the same SimulationResult objects (SI units, display units such as [mrad]
    in their CSV) as from any other executor.
    """

    def map(self, fn, *iterables, **_kwargs):
        """Apply ``fn`` to the jobs in order.

        Parameters
        ----------
        fn : callable
            Function of one job.
        *iterables : iterable
            The jobs.
        **_kwargs
            Ignored (e.g. ``chunksize``).
        """
        return map(fn, *iterables)


def run_job(job):
    """Run one job tuple; module-level so that process pools can pickle it.

    Parameters
    ----------
    job : tuple
        ``(scenario, strategy, params, options, log_every, returns)``.

    Returns
    -------
    SimulationResult or dict
        The result, or its metrics (e.g. ``initial_force_fight_peak_kN`` [kN]) when
        ``returns == "metrics"``.
    """
    scenario, strategy, params, options, log_every, returns = job
    res = simulate(scenario, strategy, params, options, log_every=log_every)
    return res.metrics() if returns == "metrics" else res


def simulate_many(jobs, executor=None, workers=None, log_every: int = 1,
                  returns: str = "result") -> list:
    """Run many simulations, in job order.

    Parameters
    ----------
    jobs : iterable of tuple
        ``(scenario, strategy)``, ``(scenario, strategy, params)`` or
        ``(scenario, strategy, params, options)``; params default to Table 5.
    executor : object with ``map``, optional
        Where to run; default a ``ProcessPoolExecutor(workers)`` created and shut
        down by this call.
    workers : int, optional
        Worker processes of the default executor (default 2, the machine's cores).
    log_every : int
        Logging decimation of every run.
    returns : {"result", "metrics"}
        Return full :class:`SimulationResult` objects, or only their metrics dicts
        (much less data to send back from worker processes: a 5-s run logs ~20 MB).

    Returns
    -------
    list
        One entry per job, in job order (metrics in the paper's units, e.g. [kN], [mrad]).

    Notes
    -----
    Each run is the sampled-data loop of :func:`hasctl.simulation.simulate` (paper
    Section 5); nothing is shared between runs.
    """
    if returns not in _RETURNS:
        raise ParameterError(f"returns = {returns!r} is not allowed; allowed: "
                             f"{', '.join(_RETURNS)}")
    packed = []
    for i, job in enumerate(jobs):
        if not isinstance(job, (tuple, list)) or not 2 <= len(job) <= 4:
            raise ParameterError(f"jobs[{i}] must be (scenario, strategy[, params[, options]])")
        sc, st = job[0], job[1]
        params = job[2] if len(job) > 2 and job[2] is not None else TABLE5
        opts = job[3] if len(job) > 3 and job[3] is not None else DEFAULT_OPTIONS
        packed.append((sc, st, params, opts, log_every, returns))
    if executor is not None:
        if not hasattr(executor, "map"):
            raise ParameterError("executor must have a map(fn, iterable) method")
        return list(executor.map(run_job, packed))
    if workers is None:
        workers = min(2, os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers = {workers!r} must be an integer >= 1")
    chunk = max(1, len(packed) // (4 * workers))
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as ex:
        return list(ex.map(run_job, packed, chunksize=chunk))
