"""Overhead of the PSO itself (no simulation) per iteration, with and without checkpoints.

Run:  python benchmarks/pso_overhead.py

Prints medians of 5 runs of ``pso_minimize`` on a trivial cost (the sphere), 24 particles,
8 dimensions, 60 iterations: the time the optimiser adds to every ``simulate_many`` call of
a tuning run. The ratio to one closed-loop simulation is what matters; compare with the
engine's benchmark figures.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from hasctl.tuning import pso_minimize


def sphere(X):
    return np.sum(X**2, axis=1)


def run(checkpoint=None):
    t0 = time.perf_counter()
    r = pso_minimize(sphere, [[-1.0, 1.0]] * 8, n_particles=24, max_iter=60, patience=None,
                     checkpoint=checkpoint)
    return (time.perf_counter() - t0) / (r.n_iter + 1)


def main():
    plain = [run() for _ in range(5)]
    with tempfile.TemporaryDirectory() as d:
        ck = [run(Path(d) / "ck.json") for _ in range(5)]
    m_plain, m_ck = statistics.median(plain), statistics.median(ck)
    print("PSO overhead per iteration (24 particles, 8 dims, 60 iterations, median of 5):")
    print(f"  without checkpoint: {1e3 * m_plain:8.3f} ms")
    print(f"  with checkpoint:    {1e3 * m_ck:8.3f} ms  (ratio {m_ck / m_plain:.1f}x, "
          "atomic JSON write + fsync per iteration)")


if __name__ == "__main__":
    main()
