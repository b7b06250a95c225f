"""Speed, accuracy and memory of the simulation engine (issue 10), printed, not asserted.

Run:  python benchmarks/bench_engine.py [--quick]

Prints one table with every figure of issue 10: the measured value (median of N runs,
N printed, and the minimum), the target, and where there is one the same figure of the
*previous path* measured in this run: ``integrator="rk4"`` with the full log, the
engine's path before the exact discretisation. Times are CPU seconds of this process
(``time.process_time``, one core) of the warm default call, e.g.
``simulate(SCENARIOS["step"], STRATEGIES["intelligent"])``; the calls of a figure and of
its previous path alternate, so a busy host slows both alike (it is noisy: +-50 %).
Then the same calls with a decimated log (``log_every=10``) and without one
(``log_every=0``), for the choice of the default; the agreement with a DOP853 solve of
the continuous plant (``tests/_reference.py``, as ``tests/simulation/test_engine_reference.py``);
``import hasctl`` and ``hasctl --help`` in fresh processes; the peak memory (VmHWM) of a
metrics-only run in a fresh process with the floor that numba sets (importing it and
running a trivial compiled function); the per-sample ratio against the python-control +
scikit-fuzzy peer (``benchmarks/bench_peer.py``); and the overhead of ``simulate_many``.
``--quick`` takes fewer repetitions, a 0.5-s reference horizon, a shorter peer horizon
and no cold-cache compile (under a minute).

Where the time went (warm 5-s step, 50 000 samples; perf sampling of the compiled code
with a symbol map of numba's functions, and variants of the loop with one part removed,
timed in one process; min CPU ms on the noisy 2-core host, d7a9ac9 = before this work)
------------------------------------------------------------------------------------

========================================  =================  ====================
piece                                     PID (intelligent)  after
                                          at d7a9ac9
========================================  =================  ====================
numba reference counting: every array     ~5.5 (~6) ms,      0: the loop is
variable of the (numba-)inlined           48 % of the run    compiled with
controller step cost an atomic incref                        ``_nrt=False`` (no
and decref per sample (NRT_incref /                          allocation inside;
NRT_decref, ~20 atomics per sample)                          work arrays passed in,
                                                             fuzzy work arrays on
                                                             the stack)
``np.zeros`` of the 20.8 MB log          ~1.4 ms (11 %)     0: ``np.empty`` (the
(memset)                                                     loop writes every
                                                             entry)
writing the log rows: each new cache     ~2.1 ms            ~0.6 (0.7) ms: rows
line's read-for-ownership stalled the                        prefetched 8 ahead
loop                                                         (``llvm.prefetch``)
``k % log_every`` per sample             ~0.1 ms            0: next row tracked
``prepare``: command samples, fuzzy      0.6 ms per call    0.07 ms: both cached
tables rebuilt per call                                      (read-only)
trajectory generator (intelligent):      ~1.3 ms            ~0.4 ms: its gains
RK4 result returned through memory on                        packed once, step
its serial chain, 10 divisions a sample                      inlined
fuzzy schedulers at 1 kHz (intelligent): ~2 ms              ~1.3 ms: strengths
rule strengths recomputed per output,                        once per block, each
each e-membership once per de set                            membership once
metric accumulation (every sample,       ~0.7 ms            unchanged (same sums
compensated sums, two divisions)                             in the same order)
plant update ``D^T z`` (12 x 8), limit   ~1.5 ms            unchanged: its sum
flags, counts, measurements                                  order is the result's
========================================  =================  ====================

What is left is mostly latency: the sample-to-sample chain measurement -> PID ->
hold -> ``x_{k+1} = D^T z`` (the held inputs enter first, so the 12-term sums cannot
start earlier without changing their rounding), the trajectory generator's RK4 chain
and the divisions by model parameters in the feed-forward and the metrics, which the
bit-identity rule keeps (``a / b`` is not ``a * (1 / b)`` in floating point).

Memory: a metrics-only 5-s run peaks about 8 MB above numba's own floor. Loading even
one cached compiled function makes numba import and register all its implementations
(``target_context.refresh()``, ~60 MB on top of the ~90 MB of ``import numba``), so
~155 MB is the floor of any in-process use of the compiled engine; the table prints it
next to the run's figure (target 150 MB: below that floor, not reachable with numba).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

_HWM = """
def _hwm():
    for line in open('/proc/self/status'):
        if line.startswith('VmHWM'):
            return int(line.split()[1]) / 1024
"""

_MEM_RUN = _HWM + """
import sys
from hasctl.simulation import simulate, SCENARIOS
from hasctl.controllers.strategies import STRATEGIES
integrator, log_every = sys.argv[1], int(sys.argv[2])
r = simulate(SCENARIOS["step"].replace(integrator=integrator), STRATEGIES["intelligent"],
             log_every=log_every)
r.metrics()
print(_hwm())
"""

_MEM_FLOORS = {
    "import numpy": "import numpy",
    "import numba": "import numba",
    "import numba + compile a trivial njit function": (
        "import numba\n@numba.njit\ndef f(x):\n    return x + 1\nf(1)"),
    "import numba + a trivial njit function from its cache": (
        "import numba\n@numba.njit(cache=True)\ndef f(x):\n    return x + 1\nf(1)"),
}

_IMPORT = "import time\nt0 = time.perf_counter()\nimport hasctl\nprint(time.perf_counter() - t0)"


def _run(args, env=None, cwd=None):
    out = subprocess.run(args, env=env, capture_output=True, text=True, cwd=cwd)
    if out.returncode:
        raise RuntimeError(f"{args}: {out.stderr[-2000:]}")
    return out.stdout


def _py(code, *args, env=None):
    return _run([sys.executable, "-c", code, *map(str, args)], env=env, cwd=tempfile.gettempdir())


def _script(code, path):
    Path(path).write_text(code, encoding="utf-8")
    return path


def _interleaved(calls, reps):
    """CPU ms of each call, alternating; every call once before (compile / cache load)."""
    for fn in calls.values():
        fn()
    out = {k: [] for k in calls}
    for _ in range(reps):
        for k, fn in calls.items():
            c0 = time.process_time()
            fn()
            out[k].append((time.process_time() - c0) * 1e3)
    return out


def _med(v):
    return statistics.median(v)


class Table:
    """Rows of (figure, measured, target, met, previous path, ratio), printed aligned."""

    HEAD = ("figure", "measured", "target", "met", "previous path, same run", "ratio")

    def __init__(self):
        self.rows = []

    def add(self, figure, measured, target="-", met=None, prev="-", ratio="-"):
        self.rows.append((figure, measured, target,
                          "-" if met is None else ("yes" if met else "NO"), prev, ratio))

    def section(self, title):
        self.rows.append((title,))

    def print(self):
        full = [r for r in self.rows if len(r) > 1]
        w = [max(len(str(r[i])) for r in full + [self.HEAD]) for i in range(6)]
        w[0] = min(w[0], 62)
        line = "  ".join("-" * x for x in w)
        print(line)
        print("  ".join(h.ljust(x) for h, x in zip(self.HEAD, w, strict=False)))
        print(line)
        for r in self.rows:
            if len(r) == 1:
                print(r[0])
                continue
            text = str(r[0])
            first = True
            while text:
                cut = len(text) if len(text) <= w[0] else text.rfind(" ", 0, w[0]) + 1 or w[0]
                part, text = text[:cut].rstrip(), text[cut:]
                cells = (part,) + (r[1:] if first else ("",) * 5)
                print("  ".join(str(c).ljust(x) for c, x in zip(cells, w, strict=False)).rstrip())
                first = False
        print(line)


def _timing(table, reps):
    from hasctl.controllers.strategies import STRATEGIES
    from hasctl.simulation import SCENARIOS, simulate
    sc = SCENARIOS["step"]
    rk4 = sc.replace(integrator="rk4")
    per_sample = {}
    for name, target in (("intelligent", 12.0), ("pid", 8.0)):
        st = STRATEGIES[name]
        calls = {"default": lambda st=st: simulate(sc, st),
                 "rk4": lambda st=st: simulate(rk4, st),
                 "every10": lambda st=st: simulate(sc, st, log_every=10),
                 "metrics": lambda st=st: simulate(sc, st, log_every=0)}
        t = _interleaved(calls, reps)
        d, p = _med(t["default"]), _med(t["rk4"])
        per_sample[name] = (d * 1e-3 / sc.n_samples, p * 1e-3 / rk4.n_samples)
        before = {"intelligent": 37, "pid": 30}[name]
        table.add(f"warm 5-s {name} step, default call (exact, full log) [ms CPU]; "
                  f"{before} ms before issue 10",
                  f"{d:.1f} (median of {reps}; min {min(t['default']):.1f})",
                  f"<= {target:g}", d <= target, f"{p:.1f} (rk4, full log)", f"{p / d:.1f}x")
        for key, label in (("every10", "log_every=10 (decimated log)"),
                           ("metrics", "log_every=0 (metrics only)")):
            v = _med(t[key])
            table.add(f"  same, {label} [ms CPU]",
                      f"{v:.1f} (median of {reps}; min {min(t[key]):.1f})", "-", None,
                      f"{p:.1f}", f"{p / v:.1f}x")
    return per_sample


def _agreement(table, quick):
    sys.path.insert(0, str(ROOT / "tests"))
    import numpy as np

    from _reference import ATOL, reference_run
    from hasctl import TABLE5, PlantOptions
    from hasctl.controllers.strategies import STRATEGIES
    from hasctl.simulation import SCENARIOS, JerkLoad, simulate
    if quick:
        base = SCENARIOS["step"].replace(duration=0.5, load=JerkLoad(
            start_time=0.2, rise_time=0.005, hold_time=0.02, fall_time=0.005))
        cases, horizon = [("intelligent", base)], "0.5-s step, 30-ms load at 0.2 s (quick)"
    else:
        cases = [("intelligent", SCENARIOS["step"]), ("pid", SCENARIOS["step"])]
        horizon = "5-s step with the jerk load"
    for name, sc in cases:
        st = STRATEGIES[name]
        c0 = time.perf_counter()
        _t, xc, _f = reference_run(sc, st, TABLE5, PlantOptions(), method="DOP853", rtol=1e-12,
                                   atol=ATOL / 100)
        wall = time.perf_counter() - c0
        step = sc.command.amplitude * TABLE5.surface.radius
        new = np.max(np.abs(simulate(sc, st).raw("x_c") - xc)) / step
        old = np.max(np.abs(simulate(sc.replace(integrator="rk4"), st).raw("x_c") - xc)) / step
        table.add(f"agreement with DOP853 (rtol 1e-12) of the continuous plant, {name}, "
                  f"{horizon}: max |theta_c error| / step (reference {wall:.0f} s wall)",
                  f"{new:.1e}", "<= 1e-8", new <= 1e-8, f"{old:.1e} (rk4)",
                  f"{old / new:,.0f}x" if new > 0 else "-")


def _startup(table, reps):
    exe = Path(sys.executable).with_name("hasctl")
    helpcmd = [str(exe), "--help"] if exe.exists() else [sys.executable, "-m", "hasctl", "--help"]
    _py(_IMPORT)
    imp = sorted(float(_py(_IMPORT)) for _ in range(reps))
    hlp = []
    for _ in range(reps):
        c0 = time.perf_counter()
        _run(helpcmd, cwd=tempfile.gettempdir())
        hlp.append(time.perf_counter() - c0)
    table.add("import hasctl in a fresh process [s wall, the import only]; 1.25 s before",
              f"{_med(imp):.2f} (median of {reps}; min {min(imp):.2f})", "<= 0.3",
              _med(imp) <= 0.3)
    table.add(f"{' '.join(Path(c).name if i == 0 else c for i, c in enumerate(helpcmd))} "
              "[s wall, whole process]; 2.4 s before",
              f"{_med(hlp):.2f} (median of {reps}; min {min(hlp):.2f})", "<= 0.5",
              _med(hlp) <= 0.5)


def _memory(table, quick):
    env = dict(os.environ)
    _py(_MEM_RUN, "exact", 0, env=env)      # fill the numba cache if needed
    run = float(_py(_MEM_RUN, "exact", 0, env=env))
    prev = float(_py(_MEM_RUN, "rk4", 1, env=env))
    full = float(_py(_MEM_RUN, "exact", 1, env=env))
    floors = {}
    with tempfile.TemporaryDirectory() as d:
        fenv = dict(env, NUMBA_CACHE_DIR=str(Path(d) / "cache"))
        for label, code in _MEM_FLOORS.items():
            path = _script(code + "\n" + _HWM + "\nprint(_hwm())\n", Path(d) / "floor.py")
            if "cache" in label:
                _run([sys.executable, str(path)], env=fenv)
            floors[label] = float(_run([sys.executable, str(path)], env=fenv))
        cold = None
        if not quick:
            c0 = time.perf_counter()
            cold = float(_py(_MEM_RUN, "exact", 0, env=dict(env, NUMBA_CACHE_DIR=str(
                Path(d) / "cold"))))
            cold_s = time.perf_counter() - c0
    floor = floors["import numba + a trivial njit function from its cache"]
    table.add("peak memory (VmHWM) of a 5-s intelligent run, metrics only (log_every=0), "
              "fresh process, compiled code from the cache [MB]; 286 MB before (with the "
              "compiler)", f"{run:.0f}", "<= 150", run <= 150, f"{prev:.0f} (rk4, full log)",
              f"{prev / run:.2f}x")
    table.add("  of which numba's floor (import numba + one trivial cached njit function) "
              "[MB]", f"{floor:.0f}", "-", None, "-", "-")
    table.add("  same run with the full log (20.8 MB) [MB]", f"{full:.0f}")
    for label in ("import numpy", "import numba", "import numba + compile a trivial njit function"):
        table.add(f"  floor: {label} [MB]", f"{floors[label]:.0f}")
    if cold is not None:
        table.add("  same metrics-only run with an empty numba cache (compiles the engine) "
                  f"[MB]; {cold_s:.0f} s wall", f"{cold:.0f}")


def _peer(table, per_sample, quick):
    sys.path.insert(0, str(HERE))
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import bench_peer
    from hasctl.controllers.strategies import STRATEGIES
    horizon = 0.01 if quick else 0.03
    eng, prev = per_sample["intelligent"]
    ratio, peer_s, _e, _res = bench_peer.per_sample_ratio(STRATEGIES["intelligent"], horizon,
                                                          engine_s=eng)
    table.add("per-sample ratio against the python-control + scikit-fuzzy peer, "
              f"intelligent (peer {peer_s * 1e3:.2f} ms/sample CPU over "
              f"{horizon * 1e3:.0f} ms of the step, engine {eng * 1e9:.0f} ns/sample: the "
              "default 5-s call); 6,500-8,800x before", f"{ratio:,.0f}x",
              f">= {bench_peer.PEER_TARGET:,}x", ratio >= bench_peer.PEER_TARGET,
              f"{peer_s / prev:,.0f}x (rk4, full log)", f"{prev / eng:.1f}x")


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


def _batch(table, quick):
    """simulate_many of n runs on 2 workers: per-run cost (wall x workers / runs) against the
    same job (simulation + metrics, what each worker does) run serially just before."""
    from hasctl import TABLE5
    from hasctl.controllers.strategies import STRATEGIES
    from hasctl.simulation import SCENARIOS, simulate_many
    from hasctl.simulation.batch import run_job
    from hasctl.simulation.engine import DEFAULT_OPTIONS
    sc, st = SCENARIOS["step"], STRATEGIES["intelligent"]
    n_batch, rounds, reps = (16, 1, 5) if quick else (64, 3, 9)
    job = (sc, st, TABLE5, DEFAULT_OPTIONS, 1, "metrics", None, "raise")
    jobs = [(sc, st)] * n_batch
    ratios, per_run, serial_med = [], [], []
    with concurrent.futures.ProcessPoolExecutor(2) as ex:
        list(ex.map(_timed_job, [(sc, st)] * 8, chunksize=1))   # start and warm both workers
        for _ in range(rounds):
            serial = []
            for _ in range(reps):
                t0 = time.perf_counter()
                run_job(job)
                serial.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            simulate_many(jobs, executor=_Chunked(ex, max(1, n_batch // 8)), returns="metrics")
            w = time.perf_counter() - t0
            per_run.append(w * 2 / n_batch)
            serial_med.append(_med(serial))
            ratios.append(per_run[-1] / serial_med[-1])
    k = sorted(range(rounds), key=ratios.__getitem__)[rounds // 2]
    table.add(f"simulate_many of {n_batch} intelligent runs on 2 workers: per-run cost "
              "(wall x 2 / runs) against the same job run serially [ms wall]; median of "
              f"{rounds} batch(es), load average {os.getloadavg()[0]:.1f}",
              f"{per_run[k] * 1e3:.1f} vs {serial_med[k] * 1e3:.1f} "
              f"({100 * (ratios[k] - 1):+.0f} %)", "within 20 %", abs(ratios[k] - 1) <= 0.2)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="fewer repetitions, short reference and peer horizons (< 1 min)")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    reps = 7 if args.quick else 21
    print(f"command: python benchmarks/bench_engine.py{' --quick' if args.quick else ''}  "
          f"({os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}; "
          f"{shutil.which('hasctl') and 'hasctl installed' or 'hasctl via -m'})")
    table = Table()
    table.section("speed (warm, CPU time of this process)")
    per_sample = _timing(table, reps)
    table.section("accuracy")
    _agreement(table, args.quick)
    table.section("start-up (fresh processes)")
    _startup(table, 3 if args.quick else 7)
    table.section("memory (fresh processes)")
    _memory(table, args.quick)
    table.section("against the peer, batches")
    _peer(table, per_sample, args.quick)
    _batch(table, args.quick)
    table.print()
    print(f"previous path = integrator='rk4' with the full log (log_every=1), measured in "
          f"this run; ratio = previous / measured. Total {time.perf_counter() - t_start:.0f} s.")


if __name__ == "__main__":
    main()
