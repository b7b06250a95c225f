"""Dask clusters for batches of runs (``pip install "hasctl[dask]"``).

``--dask ADDRESS`` connects to an existing scheduler; ``--dask-local N`` starts a
``distributed.LocalCluster`` of N single-threaded worker processes without a dashboard,
on free ports only (another cluster on the machine, e.g. on the default 8787, is no
obstacle).
:func:`dask_client` gives the client (a frequency sweep maps its frequencies over the
client's ``get_executor()`` through :func:`~hasctl.simulation.simulate_many`);
:func:`dask_executor` gives the submit/wait interface of a Monte Carlo study, whose tasks
are chunks of runs (:func:`hasctl.montecarlo.runs.run_chunk`) returning their rows only.
The caller runs one simulation before the cluster starts, so the compiled code is in the
on-disk cache and every worker loads it instead of compiling (and the package's
stale-cache guard, which hashes the sources, finds them unchanged and clears nothing).
"""

from __future__ import annotations

from ..errors import ParameterError, shorten

__all__ = ["dask_client", "dask_executor"]


def dask_client(address: str | None = None, n_local: int | None = None) -> tuple:
    """A Dask client on a scheduler or a new local cluster, and how to close both.

    Parameters
    ----------
    address : str, optional
        Scheduler address (``tcp://host:8786``).
    n_local : int, optional
        Worker processes of a local cluster (one thread each, no dashboard) [-].

    Returns
    -------
    tuple
        ``(client, close)``; ``close()`` closes the client and any local cluster.

    Raises
    ------
    ParameterError
        dask.distributed is not installed, or the scheduler cannot be reached.
    """
    try:
        import distributed
    except ImportError:
        raise ParameterError("--dask/--dask-local need dask.distributed: pip install "
                             "'hasctl[dask]'") from None
    cluster = None
    try:
        if address is not None:
            client = distributed.Client(address, timeout="20s")
        else:
            # no dashboard; the scheduler's small HTTP server (health routes), which
            # distributed otherwise puts on the fixed port 8787 and moves with a warning
            # when another cluster holds it, listens on a free loopback port instead
            cluster = distributed.LocalCluster(
                n_workers=n_local, threads_per_worker=1, processes=True,
                dashboard_address=None,
                scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
            client = distributed.Client(cluster)
    except OSError as exc:
        if cluster is not None:
            cluster.close()
        raise ParameterError(f"--dask {shorten(address)}: cannot reach the scheduler "
                             f"({shorten(str(exc))})") from None

    def close():
        client.close()
        if cluster is not None:
            cluster.close()
    return client, close


def dask_executor(address: str | None = None, n_local: int | None = None) -> tuple:
    """``(submit, wait_first, close, n_workers)`` on a Dask cluster.

    Parameters
    ----------
    address : str, optional
        Scheduler address (``tcp://host:8786``).
    n_local : int, optional
        Worker processes of a local cluster (one thread each).

    Returns
    -------
    tuple
        ``submit(fn, *args) -> future``, ``wait_first(futures) -> done futures``,
        ``close(cancel)`` and the number of workers [-].

    Raises
    ------
    ParameterError
        dask.distributed is not installed, or the scheduler cannot be reached.
    """
    client, close_client = dask_client(address, n_local)
    import distributed
    n = max(1, len(client.scheduler_info().get("workers", {})) or (n_local or 1))

    def submit(fn, *args):
        return client.submit(fn, *args, pure=False)

    def wait_first(futs):
        return distributed.wait(futs, return_when="FIRST_COMPLETED").done

    def close(cancel):
        close_client()
    return submit, wait_first, close, n
