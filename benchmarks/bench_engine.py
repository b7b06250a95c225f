"""Speed figures of the simulation engine (printed, not asserted).

Run:  python benchmarks/bench_engine.py [--quick]

Prints
1. compile cost (fresh numba cache in a subprocess) and the cached start-up cost
   (second subprocess on the same cache) of the first intelligent 5-s step run;
2. the median warm wall time of one intelligent 5-s step run at 10 kHz (target <= 50 ms);
3. simulate_many of 64 runs on 2 workers: per-run cost (wall x workers / runs) against the
   same job (simulation + metrics) run serially in this process just before; three batches,
   the median ratio is quoted (target within 20 %);
4. peak memory of a 5-s run with full logging in a fresh subprocess (target <= 300 MB).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import os
import statistics
import subprocess
import sys
import tempfile
import time

_FIRST_RUN = """
import time, resource, tracemalloc
t0 = time.perf_counter()
from hasctl.simulation import simulate, SCENARIOS
from hasctl.controllers.strategies import STRATEGIES
t1 = time.perf_counter()
r = simulate(SCENARIOS["step"], STRATEGIES["intelligent"])
t2 = time.perf_counter()
print(f"{t1 - t0:.3f} {t2 - t1:.3f}")
"""

_MEMORY = """
import resource, tracemalloc
from hasctl.simulation import simulate, SCENARIOS
from hasctl.controllers.strategies import STRATEGIES
from hasctl.simulation import JerkLoad
simulate(SCENARIOS["step"].replace(duration=0.01, load=JerkLoad(enabled=False)),
         STRATEGIES["intelligent"])  # load the compiled code first
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
r = simulate(SCENARIOS["step"], STRATEGIES["intelligent"], log_every=1)
cols = r.columns()
_, peak = tracemalloc.get_traced_memory()
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(f"{rss / 1024:.1f} {base / 1024:.1f} {peak / 2**20:.1f} {r.log.nbytes / 2**20:.1f}")
"""


def _timed_job(job):
    """CPU time [s] of one run inside a worker (module level: picklable)."""
    from hasctl.simulation import simulate
    c0 = time.process_time()
    simulate(*job)
    return time.process_time() - c0


class _Chunked:
    """Executor adapter passing a chunksize to ProcessPoolExecutor.map."""

    def __init__(self, ex, chunksize):
        self.ex, self.chunksize = ex, chunksize

    def map(self, fn, jobs):
        return self.ex.map(fn, jobs, chunksize=self.chunksize)


def _sub(code, env):
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    if out.returncode:
        raise RuntimeError(out.stderr)
    return out.stdout.split()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions and batch runs")
    args = ap.parse_args(argv)
    reps, n_batch = (3, 8) if args.quick else (9, 64)
    env = dict(os.environ)
    print(f"command: python benchmarks/bench_engine.py{' --quick' if args.quick else ''}")
    with tempfile.TemporaryDirectory() as cache:
        fresh = dict(env, NUMBA_CACHE_DIR=cache)
        imp1, run1 = map(float, _sub(_FIRST_RUN, fresh))
        imp2, run2 = map(float, _sub(_FIRST_RUN, fresh))
    print(f"1. first intelligent 5-s step run in a fresh process, empty numba cache: "
          f"import {imp1:.2f} s, compile+run {run1:.2f} s")
    print(f"   same with the cache filled by the previous process: import {imp2:.2f} s, "
          f"load+run {run2:.2f} s  (compile cost ~ {run1 - run2:.1f} s, paid once per "
          "installation)")

    from hasctl.controllers.strategies import STRATEGIES
    from hasctl.simulation import SCENARIOS, simulate, simulate_many
    sc, st = SCENARIOS["step"], STRATEGIES["intelligent"]
    simulate(sc, st)
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        simulate(sc, st)
        times.append(time.perf_counter() - t0)
    single = statistics.median(times)
    pid_times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        simulate(sc, STRATEGIES["pid"])
        pid_times.append(time.perf_counter() - t0)
    print(f"2. warm intelligent 5-s step at 10 kHz (50 000 samples, 1 RK4 step each): median "
          f"{single * 1e3:.1f} ms of {reps} (min {min(times) * 1e3:.1f}); pid "
          f"{statistics.median(pid_times) * 1e3:.1f} ms  [target <= 50 ms]")

    # The batch's reference is the same job (simulation + its metrics, what each worker
    # does) run serially in this process, measured in this run just before the batch.
    from hasctl import TABLE5
    from hasctl.simulation.batch import run_job
    from hasctl.simulation.engine import DEFAULT_OPTIONS
    job = (sc, st, TABLE5, DEFAULT_OPTIONS, 1, "metrics")
    jobs = [(sc, st)] * n_batch
    ratios, walls, singles, cpus = [], [], [], []
    with concurrent.futures.ProcessPoolExecutor(2) as ex:
        list(ex.map(_timed_job, [(sc, st)] * 8, chunksize=1))   # start/warm both workers
        for _ in range(3 if not args.quick else 1):   # repeat: the host is shared and noisy
            serial = []
            for _ in range(reps):
                t0 = time.perf_counter()
                run_job(job)
                serial.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            res = simulate_many(jobs, executor=_Chunked(ex, max(1, n_batch // 8)),
                                returns="metrics")
            w = time.perf_counter() - t0
            walls.append(w)
            singles.append(statistics.median(serial))
            ratios.append(w * 2 / n_batch / singles[-1])
            cpus.extend(ex.map(_timed_job, jobs[:8]))
    k = sorted(range(len(ratios)), key=ratios.__getitem__)[len(ratios) // 2]
    wall, single_job, cpu = walls[k], singles[k], cpus
    per_run = wall * 2 / n_batch
    single = single_job
    print(f"3. simulate_many of {len(res)} runs on 2 workers: {wall:.2f} s wall, per-run cost "
          f"{per_run * 1e3:.1f} ms vs the same job run serially {single * 1e3:.1f} ms -> "
          f"{100 * (per_run / single - 1):+.0f} % (median of {len(ratios)} batches: "
          f"{', '.join(f'{100 * (r - 1):+.0f} %' for r in ratios)})  [target within 20 %]; "
          f"CPU time per run "
          f"inside the workers {statistics.median(cpu) * 1e3:.1f} ms; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (other processes compete)")

    _sub(_MEMORY, env)   # first process fills the numba cache if needed (compiling costs RAM)
    rss, base, peak, logmb = map(float, _sub(_MEMORY, env))
    print(f"4. 5-s intelligent run with full logging: peak RSS {rss:.0f} MB (process incl. "
          f"numba/LLVM {base:.0f} MB before the run), traced Python allocations peak "
          f"{peak:.0f} MB (log array {logmb:.0f} MB)  [target <= 300 MB]")


if __name__ == "__main__":
    main()
