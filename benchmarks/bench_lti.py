"""Cost of a user's LTI controller block in the compiled loop, printed, not asserted.

Run: python benchmarks/bench_lti.py [--repeat N]

The 5-s step scenario (50 000 samples, metrics only) with the ``pid`` strategy, then
with both PIDs replaced by LTI blocks of the same controllers (the kernel's PID written
in z: 2 states each, ``tests/test_lti_controllers.py``) and with an 8-state LTI block in
the EMA loop (the 2-state PID in series with six unit-DC first-order lags at 20 000
rad/s). Times are CPU seconds (``time.process_time``) of warm calls, the three variants
alternating so that a busy host slows them alike; medians of N (default 7) and the ratio
against the built-in PID run of the same round. docs/controllers.md.

The Python-callable escape hatch is not implemented yet, so there is no figure for it.
"""

import argparse
import statistics
import time

import control

from hasctl import simulate
from hasctl.controllers import get_strategy, lti_controller
from hasctl.controllers.kernels.pid import tustin_coefficients
from hasctl.simulation.scenarios import get_scenario

DT = 1e-4


def _pid_z(g):
    a, b = tustin_coefficients(g.omega_d, DT)
    z = control.tf([1, 0], [1], DT)
    return g.kp + g.ki * DT / (z - 1) + g.kd * b * (z - 1) / (z - a)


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
    sc = get_scenario("step")
    for st in variants.values():
        simulate(sc, st, log_every=0)                      # compile, warm
    times = {k: [] for k in variants}
    for _ in range(n):
        for k, st in variants.items():
            t0 = time.process_time()
            simulate(sc, st, log_every=0)
            times[k].append(time.process_time() - t0)
    ref = statistics.median(times["pid (built-in)"])
    print(f"5-s step, 50 000 samples, metrics only; medians of {n} warm runs (CPU s)")
    print(f"{'variant':24s} {'median s':>9s} {'min s':>8s} {'runs/s':>8s} {'x pid':>6s}")
    for k, v in times.items():
        med = statistics.median(v)
        print(f"{k:24s} {med:9.4f} {min(v):8.4f} {1 / med:8.1f} {med / ref:6.2f}")


if __name__ == "__main__":
    main()
