"""Cost of a user's LTI controller block in the compiled loop, printed, not asserted.

Run: python benchmarks/bench_lti.py [--repeat N]

The 5-s step scenario (50 000 samples, metrics only) with the ``pid`` strategy, then
with both PIDs replaced by LTI blocks of the same controllers (the kernel's PID written
in z: 2 states each, ``tests/controllers/test_lti.py``) and with an 8-state LTI block in
the EMA loop (the 2-state PID in series with six unit-DC first-order lags at 20 000
rad/s). Times are CPU seconds (``time.process_time``) of warm calls, the three variants
alternating so that a busy host slows them alike; medians of N (default 7) and the ratio
against the built-in PID run of the same round. docs/controllers.md.

Then the Python-callable escape hatch (:class:`hasctl.PythonController`) on the step
scenario cut to 0.5 s without its load (which starts at 2.5 s; 5 000 samples, so the
table finishes in seconds): the built-in PID,
the same PID as LTI blocks, the EMA loop's PID as a Python callable (the kernel's
difference equations in plain Python, ``tests/controllers/test_python_controller.py``), both loops
as callables, and a trivial callable (``return 0.0``: the cost of the per-sample path
itself). Printed: medians of N, samples/s, microseconds per sample, the ratio to the
built-in PID.
"""

import argparse
import statistics
import time

import control

from hasctl import simulate
from hasctl.controllers import PythonController, get_strategy, lti_controller
from hasctl.controllers.kernels.pid import tustin_coefficients
from hasctl.simulation.scenarios import JerkLoad, get_scenario

DT = 1e-4


def _pid_z(g):
    a, b = tustin_coefficients(g.omega_d, DT)
    z = control.tf([1, 0], [1], DT)
    return g.kp + g.ki * DT / (z - 1) + g.kd * b * (z - 1) / (z - a)


class _KernelPID:
    """The kernel's PID in plain Python (Tustin derivative, forward-Euler integral)."""

    def __init__(self, g):
        self.g = g
        self.a, self.b = tustin_coefficients(g.omega_d, DT)
        self.reset()

    def reset(self):
        self.i = self.e_prev = self.d = 0.0

    def __call__(self, t, e, y):
        g = self.g
        self.d = self.a * self.d + self.b * (e - self.e_prev)
        u = g.kp * e + self.i + g.kd * self.d
        self.i += g.ki * e * DT
        self.e_prev = e
        return u


def _python(loop, g):
    f = _KernelPID(g)
    return PythonController(f, loop, reset=f.reset)


def _zero(t, e, y):
    return 0.0


def _timed(variants, sc, n):
    """Medians of ``n`` warm CPU times [s] per variant, the variants alternating."""
    for st in variants.values():
        simulate(sc, st, log_every=0)                      # compile, warm
    times = {k: [] for k in variants}
    for _ in range(n):
        for k, st in variants.items():
            t0 = time.process_time()
            simulate(sc, st, log_every=0)
            times[k].append(time.process_time() - t0)
    return times


def _callable_table(pid, n):
    sc = get_scenario("step").replace(duration=0.5, load=JerkLoad(enabled=False))
    g = pid.gains
    variants = {
        "pid (built-in)": pid,
        "pid as 2 LTI blocks": pid.replace(sha_controller=lti_controller(_pid_z(g.sha), "sha"),
                                           ema_controller=lti_controller(_pid_z(g.ema), "ema")),
        "EMA PID in Python": pid.replace(ema_controller=_python("ema", g.ema)),
        "both PIDs in Python": pid.replace(sha_controller=_python("sha", g.sha),
                                           ema_controller=_python("ema", g.ema)),
        "EMA 'return 0.0'": pid.replace(ema_controller=PythonController(_zero, "ema")),
    }
    times = _timed(variants, sc, n)
    ns = sc.n_samples
    ref = statistics.median(times["pid (built-in)"])
    print(f"\n0.5-s step, {ns} samples, metrics only; medians of {n} warm runs (CPU s)")
    print(f"{'variant':24s} {'median s':>9s} {'samples/s':>10s} {'us/sample':>10s} "
          f"{'x pid':>7s}")
    for k, v in times.items():
        med = statistics.median(v)
        print(f"{k:24s} {med:9.4f} {ns / med:10.3g} {1e6 * med / ns:10.3f} {med / ref:7.0f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    n = ap.parse_args().repeat
    pid = get_strategy("pid")
    s = control.tf("s")
    lag = 1.0
    for _ in range(6):
        lag = lag * (1.0 / (1 + s / 2.0e4))
    variants = {
        "pid (built-in)": pid,
        "pid as 2 LTI blocks": pid.replace(
            sha_controller=lti_controller(_pid_z(pid.gains.sha), "sha"),
            ema_controller=lti_controller(_pid_z(pid.gains.ema), "ema")),
        "EMA 8-state block": pid.replace(ema_controller=lti_controller(
            pid.gains.ema.tf() * lag, "ema")),
    }
    times = _timed(variants, get_scenario("step"), n)
    ref = statistics.median(times["pid (built-in)"])
    print(f"5-s step, 50 000 samples, metrics only; medians of {n} warm runs (CPU s)")
    print(f"{'variant':24s} {'median s':>9s} {'min s':>8s} {'runs/s':>8s} {'x pid':>6s}")
    for k, v in times.items():
        med = statistics.median(v)
        print(f"{k:24s} {med:9.4f} {min(v):8.4f} {1 / med:8.1f} {med / ref:6.2f}")
    _callable_table(pid, n)


if __name__ == "__main__":
    main()
