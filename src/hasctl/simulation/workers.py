"""How many local worker processes a batch may use (a light module: no compiler)."""

from __future__ import annotations

import os
import warnings

from ..errors import HasctlWarning, check_int

__all__ = ["available_cpus", "local_workers", "MAX_WORKERS"]

MAX_WORKERS = 4096
"""Largest worker count accepted at all (beyond it a value is a typo, not a machine)."""


def available_cpus() -> int:
    """The CPUs this process may run on [-] (its affinity mask, not the machine's count)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def local_workers(workers: int | None, name: str = "workers") -> int:
    """A local worker count, capped at the CPUs available to this process (with a warning).

    Parameters
    ----------
    workers : int or None
        Requested worker processes; ``None`` means all available CPUs.
    name : str
        How the value was given, for messages (e.g. ``"--workers"``).

    Returns
    -------
    int
        ``min(workers, available_cpus())``. A remote executor (dask, MPI) is never
        capped: this applies only to the local process pool.

    Raises
    ------
    ParameterError
        Not an integer in [1, 4096].

    Warns
    -----
    HasctlWarning
        When the request is capped (more local processes than CPUs only add
        start-up cost and contention).
    """
    n_cpu = available_cpus()
    if workers is None:
        return n_cpu
    w = check_int(name, workers, low=1, high=MAX_WORKERS)
    if w > n_cpu:
        warnings.warn(f"{name} = {w} exceeds the {n_cpu} CPUs available to this process; "
                      f"using {n_cpu} local workers", HasctlWarning, stacklevel=2)
        return n_cpu
    return w
