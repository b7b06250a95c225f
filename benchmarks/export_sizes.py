"""Sizes and write/read times of a run's time series as CSV, NPZ and MAT.

Usage::

    python benchmarks/export_sizes.py [--runs N]

The 5-s ``step`` run with the ``intelligent`` strategy (what ``hasctl simulate`` runs by
default), logged at the full 10 kHz (``--log-every 1``, the default) and at 1 kHz
(``--log-rate 1000``), written by the writers of ``hasctl simulate --format csv|npz|mat``.
Prints each file's size and the median write and read (``load_result``) times of N runs,
with the ratio against the CSV (the slower reference, written before the other formats
existed).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path


def _median_time(fn, runs):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args(argv)
    from hasctl.controllers.strategies import STRATEGIES
    from hasctl.simulation import SCENARIOS, simulate
    from hasctl.simulation.export import FORMATS, load_result, write
    print("log rate  format        bytes   size/csv  write [s]  read [s]  read/csv")
    with tempfile.TemporaryDirectory() as d:
        for every, label in ((1, "10 kHz"), (10, "1 kHz")):
            ts = simulate(SCENARIOS["step"], STRATEGIES["intelligent"],
                          log_every=every).series()
            ref = {}
            for fmt in FORMATS:
                path = Path(d) / f"timeseries.{fmt}"
                tw = _median_time(lambda p=path, f=fmt, s=ts: write(s, p, f), args.runs)
                tr = _median_time(lambda p=path: load_result(p), args.runs)
                size = path.stat().st_size
                ref.setdefault("size", size)
                ref.setdefault("read", tr)
                print(f"{label:8s}  {fmt:6s}  {size:11,d}  {size / ref['size']:8.3f}  "
                      f"{tw:9.3f}  {tr:8.3f}  {tr / ref['read']:8.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
