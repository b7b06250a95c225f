"""The Dask path of the Monte Carlo study: a LocalCluster of 2 processes gives the same rows,
bit for bit, as the local process pool (hasctl[dask])."""

from __future__ import annotations

import csv

import pytest

pytest.importorskip("distributed")

from hasctl.errors import ParameterError  # noqa: E402
from hasctl.montecarlo import monte_carlo  # noqa: E402
from hasctl.montecarlo.uncertainty import uncertainty_from_dict  # noqa: E402
from hasctl.simulation import SCENARIOS, JerkLoad  # noqa: E402

SHORT = SCENARIOS["step"].replace(name="short", duration=1.0,
                                  load=JerkLoad(start_time=0.5, hold_time=0.2))
UNC = uncertainty_from_dict({"sha": {"bulk_modulus": {
    "distribution": "normal", "unit": "Pa", "std": 8e7, "low": 5.6e8, "high": 1.04e9}},
    "ema": {"rotor_inertia": {"distribution": "uniform", "unit": "kg*m^2", "low": 1e-3,
                              "high": 1.3e-3}}})


def _rows(out):
    with open(out / "runs.csv", newline="") as f:
        rows = list(csv.reader(f))
    i = rows[0].index("wall_time_s")          # the one machine-dependent column
    return [r[:i] + r[i + 1:] for r in rows]


@pytest.mark.slow  # a cluster start: 40-70 s on a loaded 2-core machine
def test_local_cluster_matches_local_pool(tmp_path):
    kw = dict(n=16, scenario=SHORT, strategies=("pid", "intelligent"), seed=21,
              uncertainty=UNC, chunk=3, progress=False)
    monte_carlo(out=tmp_path / "pool", workers=2, **kw)
    monte_carlo(out=tmp_path / "dask", dask_local=2, **kw)
    a, b = _rows(tmp_path / "pool"), _rows(tmp_path / "dask")
    assert len(a) == 1 + 16 * 2
    assert a == b                   # bit-identical: repr of every float, same run order


@pytest.mark.slow  # a cluster start: 40-70 s on a loaded 2-core machine
def test_local_cluster_starts_when_the_default_dashboard_port_is_taken():
    # another Dask on the machine holds 8787 (here: this test, if the port is free; if it
    # is not, someone else does - the condition under test either way). With warnings as
    # errors, distributed's "Port 8787 is already in use" warning would stop the cluster.
    import socket

    from hasctl.simulation.cluster import dask_client
    holder = socket.socket()
    try:
        holder.bind(("127.0.0.1", 8787))
        holder.listen(1)
    except OSError:
        holder.close()
        holder = None
    try:
        client, close = dask_client(n_local=1)
        try:
            assert client.submit(abs, -3).result(timeout=120) == 3
        finally:
            close()
    finally:
        if holder is not None:
            holder.close()


def test_dask_arguments():
    with pytest.raises(ParameterError, match="exclude each other"):
        monte_carlo(2, SHORT, ("pid",), uncertainty=UNC, dask="tcp://x:1", dask_local=2)


@pytest.mark.slow  # a cluster start: 40-70 s on a loaded 2-core machine
def test_sweep_on_a_local_cluster_matches_serial():
    """Each frequency of a sine-stream sweep is one job of simulate_many: the Dask
    executor gives the same points, bit for bit, as the serial run."""
    from hasctl.analysis.sweep import sine_stream
    from hasctl.simulation.cluster import dask_client
    freqs = [5.0, 50.0, 400.0]
    ser = sine_stream("ema", 0.5, freqs, workers=1)
    client, close = dask_client(n_local=2)
    try:
        got = sine_stream("ema", 0.5, freqs, executor=client.get_executor(pure=False))
    finally:
        close()
    assert got.points == ser.points        # dataclass equality: every float identical
