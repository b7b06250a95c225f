"""Batches of simulations over a map/executor interface.

:func:`simulate_many` runs a list of jobs ``(scenario, strategy, params[, options])``
through ``executor.map`` - by default a local
``concurrent.futures.ProcessPoolExecutor`` with one worker per core. Anything
with a ``map(fn, iterable)`` method works (a ``ThreadPoolExecutor``, the
builtin-``map`` wrapper :class:`SerialExecutor`, or a distributed executor such
as dask's or mpi4py's ``MPIPoolExecutor``), so sweeps, PSO and Monte-Carlo
studies can be moved to a cluster unchanged. The engine is deterministic, so
results do not depend on the executor, and they come back in job order.

Each run can be reduced in the worker (``reduce=``: the result object becomes
a small value before it travels back) and a failed run can be returned as its
:class:`~hasctl.errors.SimulationError` instead of stopping the batch
(``errors="return"``; ``errors="capture"`` returns any exception of a job, e.g. a
ParameterError of one bad job, in its place).

``stream=True`` returns an iterator of ``(index, value)`` pairs in the order the runs
complete (a long batch can be written out as it goes); ``progress(done, total)`` is called
after each completed run.
"""

from __future__ import annotations

import concurrent.futures
from typing import TYPE_CHECKING, Any

from ..errors import ParameterError, SimulationError, check_choice, shorten
from ..parameters import TABLE5
from .engine import DEFAULT_OPTIONS, simulate
from .workers import available_cpus, local_workers

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Iterator, Sequence

__all__ = ["simulate_many", "SerialExecutor", "run_job", "run_jobs", "default_workers"]

_RETURNS = ("result", "metrics")
_ERRORS = ("raise", "return", "capture")


class SerialExecutor:
    """An executor that runs jobs one after another in this process (``map`` = builtin map).

    Results are the same SimulationResult objects (SI units, display units such as [mrad]
    in their CSV) as from any other executor.
    """

    def map(self, fn: Callable[..., Any], *iterables: Iterable[Any], **_kwargs: Any
            ) -> Iterator[Any]:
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


def default_workers() -> int:
    """Worker processes of the default pool: the CPUs available to this process [-]."""
    return available_cpus()


def run_job(job: tuple) -> object:
    """Run one packed job; module-level so that process pools can pickle it.

    Parameters
    ----------
    job : tuple
        ``(scenario, strategy, params, options, log_every, returns, reduce, errors)``.

    Returns
    -------
    object
        ``reduce(result)`` if ``reduce`` is given, else the SimulationResult or its
        metrics (e.g. ``initial_force_fight_peak_kN`` [kN]) when ``returns == "metrics"``;
        with ``errors == "return"`` a failed run gives its SimulationError instead.
    """
    scenario, strategy, params, options, log_every, returns, reduce, errors = job
    try:
        res = simulate(scenario, strategy, params, options, log_every=log_every)
        if reduce is not None:
            return reduce(res)
        return res.metrics() if returns == "metrics" else res
    except SimulationError as exc:
        if errors in ("return", "capture"):
            return exc
        raise
    except Exception as exc:
        if errors == "capture":
            return exc
        raise


def run_jobs(indexed: list[tuple]) -> list[tuple]:
    """Run ``[(index, packed job), ...]`` (one task of a streaming batch).

    Parameters
    ----------
    indexed : list of tuple
        ``(index, job)`` with ``job`` as for :func:`run_job`.

    Returns
    -------
    list of tuple
        ``(index, value)`` per job (metrics in their units, e.g. [kN]).
    """
    return [(i, run_job(j)) for i, j in indexed]


def simulate_many(jobs: Iterable[tuple], executor: Any = None, workers: int | None = None,
                  log_every: int | Sequence[int] = 1, returns: str = "result",
                  reduce: Callable[..., Any] | None = None, errors: str = "raise",
                  stream: bool = False, progress: Callable[..., Any] | None = None) -> Any:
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
        Worker processes of the default executor (default :func:`default_workers`,
        the CPUs available to this process); 1 runs the jobs in this process.
    log_every : int or sequence of int
        Logging decimation of every run, or one per job (e.g. a frequency sweep logs
        each frequency's run at its own rate) [samples].
    returns : {"result", "metrics"}
        Return full :class:`SimulationResult` objects, or only their metrics dicts
        (much less data to send back from worker processes: a 5-s run logs ~20 MB).
    reduce : callable, optional
        ``reduce(result) -> value`` applied in the worker to each run (must be
        picklable for process pools, e.g. a module-level function or a
        ``functools.partial`` of one); overrides ``returns``.
    errors : {"raise", "return", "capture"}
        A run that fails with :class:`~hasctl.errors.SimulationError` stops the
        batch (``"raise"``) or is returned in its place as the exception object
        (``"return"``), so that one diverged run does not lose the others;
        ``"capture"`` returns any exception of a job (a ParameterError too).
    stream : bool
        Return an iterator of ``(index, value)`` in order of completion instead of the
        list (the default pool, or an executor with ``submit``, runs the jobs in chunks;
        an executor with ``map`` only yields in job order).
    progress : callable, optional
        ``progress(done, total)`` after each completed run [-].

    Returns
    -------
    list or iterator
        One entry per job, in job order (metrics in the paper's units, e.g. [kN], [mrad]);
        with ``stream`` the ``(index, value)`` pairs as they complete.

    Notes
    -----
    Each run is the sampled-data loop of :func:`hasctl.simulation.simulate` (paper
    Section 5); nothing is shared between runs.
    """
    check_choice("returns =", returns, _RETURNS)
    check_choice("errors =", errors, _ERRORS)
    if reduce is not None and not callable(reduce):
        raise ParameterError(f"reduce = {shorten(reduce)} must be a callable of one result")
    jobs = list(jobs)
    if isinstance(log_every, (list, tuple)):
        if len(log_every) != len(jobs):
            raise ParameterError(f"log_every has {len(log_every)} entries for {len(jobs)} "
                                 "jobs; allowed one integer, or one per job")
        every = list(log_every)
    else:
        every = [log_every] * len(jobs)
    packed = []
    for i, job in enumerate(jobs):
        if not isinstance(job, (tuple, list)) or not 2 <= len(job) <= 4:
            raise ParameterError(f"jobs[{i}] must be (scenario, strategy[, params[, options]])")
        sc, st = job[0], job[1]
        params = job[2] if len(job) > 2 and job[2] is not None else TABLE5
        opts = job[3] if len(job) > 3 and job[3] is not None else DEFAULT_OPTIONS
        packed.append((sc, st, params, opts, every[i], returns, reduce, errors))
    if progress is not None and not callable(progress):
        raise ParameterError(f"progress = {shorten(progress)} must be a callable "
                             "progress(done, total)")
    if stream or progress is not None:
        it = _stream(packed, executor, workers)
        if stream:
            return _counted(it, len(packed), progress)
        out = [None] * len(packed)
        for i, v in _counted(it, len(packed), progress):
            out[i] = v
        return out
    if executor is not None:
        if not hasattr(executor, "map"):
            raise ParameterError("executor must have a map(fn, iterable) method")
        return list(executor.map(run_job, packed))
    workers = local_workers(workers)
    if workers == 1:      # in this process: no pickling, no start-up cost
        return list(map(run_job, packed))
    chunk = max(1, len(packed) // (4 * workers))
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as ex:
        return list(ex.map(run_job, packed, chunksize=chunk))


def _counted(it, total, progress):
    done = 0
    for item in it:
        done += 1
        if progress is not None:
            progress(done, total)
        yield item


def _stream(packed, executor, workers):
    """``(index, value)`` pairs as they complete."""
    indexed = list(enumerate(packed))
    if executor is not None:
        if not hasattr(executor, "submit"):
            if not hasattr(executor, "map"):
                raise ParameterError("executor must have a map(fn, iterable) method")
            yield from zip(range(len(packed)), executor.map(run_job, packed), strict=True)
            return
        futs = [executor.submit(run_jobs, [ij]) for ij in indexed]
        for f in concurrent.futures.as_completed(futs):
            yield from f.result()
        return
    workers = local_workers(workers)
    if workers == 1:
        for i, j in indexed:
            yield i, run_job(j)
        return
    size = max(1, len(indexed) // (4 * workers))
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as ex:
        futs = [ex.submit(run_jobs, indexed[k:k + size]) for k in range(0, len(indexed), size)]
        try:
            for f in concurrent.futures.as_completed(futs):
                yield from f.result()
        finally:
            for f in futs:
                f.cancel()
