"""Speed and scale of the Monte Carlo study (issue 14): printed, never asserted.

Usage::

    python benchmarks/bench_montecarlo.py [--repeats R] [--strategies pid] [--quick]

Printed (medians of ``--repeats`` studies each; warm: the compiled code is in the cache;
start-up excluded: a rate is measured from the first written chunk to the last one, so
pool or cluster start-up and the summary are not in it):

- runs per second [run x strategy / s] at N = 200 and N = 2000 with every local worker,
  and their ratio (cost linear in N: the rate does not fall with N);
- parallel efficiency ``rate(2 workers) / (2 rate(1 worker))`` at N = 2000 (issue target
  >= 85 %);
- peak resident memory [MiB] of the study process while it writes the rows, at
  N = 200 and N = 2000 (each in a fresh process; the target is independence of N);
- the Dask path against the local pool at 2 workers (``--dask-local 2``): rate ratio,
  overhead ``1 - rate_dask / rate_pool`` (issue target <= 15 %).

The two comparisons alternate their configurations (a, b, a, b, ...) and print the median
of the pair ratios, so that other work on a shared machine biases neither side.

``--quick`` uses N = 50 and 200 instead of 200 and 2000 (a smoke run).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def _rate(n, strategies, out, **kw):
    """Rows per second between the first and the last written chunk."""
    from hasctl.montecarlo import monte_carlo
    marks = []
    monte_carlo(n, "step", strategies, seed=1, out=out,
                progress=lambda d: marks.append((d, time.perf_counter())), **kw)
    (d0, t0), (d1, t1) = marks[0], marks[-1]
    return (d1 - d0) * len(strategies) / (t1 - t0)


def _paired(n, strategies, repeats, kw_a, kw_b):
    """Median rates of two configurations measured alternately (a, b, a, b, ...), so that a
    drift of the machine's other load biases neither; and the median of the pair ratios."""
    ra, rb = [], []
    for _ in range(repeats):
        for kw, acc in ((kw_a, ra), (kw_b, rb)):
            with tempfile.TemporaryDirectory() as d:
                acc.append(_rate(n, strategies, os.path.join(d, "mc"), **kw))
    return (statistics.median(ra), statistics.median(rb),
            statistics.median(b / a for a, b in zip(ra, rb, strict=True)))


def _median_rate(n, strategies, repeats, **kw):
    rates = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as d:
            rates.append(_rate(n, strategies, os.path.join(d, "mc"), **kw))
    return statistics.median(rates), rates


_MEM = """
import json, resource, sys
from hasctl.montecarlo import monte_carlo
n = int(sys.argv[1])
monte_carlo(n, "step", tuple(sys.argv[3].split(",")), seed=1, out=sys.argv[2], workers=1,
            chunk=1, progress=False, stop_after=n - 1)   # rows only, no summary
print(json.dumps({"maxrss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def _peak_mib(n, strategies):
    with tempfile.TemporaryDirectory() as d:
        r = subprocess.run([sys.executable, "-c", _MEM, str(n), os.path.join(d, "mc"),
                            ",".join(strategies)], check=True, capture_output=True,
                           text=True, env={**os.environ, "MPLBACKEND": "Agg"})
    return json.loads(r.stdout.strip().splitlines()[-1])["maxrss_kib"] / 1024


def main(argv=None) -> int:
    """Print the measurements of the module docstring; return 0."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--strategies", default="pid",
                    help="comma-separated strategies of every study (default pid)")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    from hasctl.simulation.workers import available_cpus
    strategies = tuple(args.strategies.split(","))
    n_small, n_large = (50, 200) if args.quick else (200, 2000)
    cpus = available_cpus()
    print(f"bench_montecarlo: scenario step, strategies {', '.join(strategies)}, linear "
          f"margins on, {cpus} CPUs, medians of {args.repeats}; load average "
          f"{os.getloadavg()[0]:.2f} (other work on the machine distorts every rate)")
    with tempfile.TemporaryDirectory() as d:       # warm the numba cache
        _rate(4, strategies, os.path.join(d, "w"), workers=1)
    r_small, _ = _median_rate(n_small, strategies, args.repeats, workers=cpus)
    r_large, _ = _median_rate(n_large, strategies, args.repeats, workers=cpus)
    print(f"runs/s ({cpus} workers): N = {n_small}: {r_small:.1f}, N = {n_large}: "
          f"{r_large:.1f}, ratio {r_large / r_small:.3f} (1 = cost linear in N)")
    r1, r2, q = _paired(n_large, strategies, args.repeats, {"workers": 1}, {"workers": 2})
    print(f"parallel efficiency at N = {n_large} (alternating runs): 1 worker {r1:.1f} "
          f"runs/s, 2 workers {r2:.1f} runs/s, efficiency (median of pair ratios / 2) "
          f"{q / 2:.1%} (target >= 85 %)")
    m_small, m_large = _peak_mib(n_small, strategies), _peak_mib(n_large, strategies)
    print(f"peak memory while writing rows: N = {n_small}: {m_small:.1f} MiB, "
          f"N = {n_large}: {m_large:.1f} MiB, ratio {m_large / m_small:.3f} "
          "(1 = independent of N)")
    try:
        import distributed  # noqa: F401
    except ImportError:
        print("dask: not installed (pip install 'hasctl[dask]'); skipped; load average "
              f"{os.getloadavg()[0]:.2f}")
        return 0
    rp, rd, q = _paired(n_large, strategies, args.repeats, {"workers": 2}, {"dask_local": 2})
    print(f"dask-local 2 vs local pool 2 at N = {n_large} (alternating runs): {rd:.1f} vs "
          f"{rp:.1f} runs/s, median pair ratio {q:.3f}, overhead {1 - q:.1%} "
          "(target <= 15 %)")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
