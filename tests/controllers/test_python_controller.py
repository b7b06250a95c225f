"""The Python-callable position controller (hasctl.controllers.python_controller).

The reference is the kernel's PID written out here in plain Python from its documented
difference equations (controllers/kernels/pid.py: Tustin derivative filter, forward-Euler
integral after the output), not from the engine: a callable implementing them must give
the built-in PID's run. Sub-second scenarios: the callable path is slow.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from hasctl.controllers import LoopControllers, PythonController, get_strategy
from hasctl.controllers.kernels.pid import tustin_coefficients
from hasctl.errors import ParameterError, SimulationError
from hasctl.plant.sensor_model import SensorModel
from hasctl.simulation.engine import simulate
from hasctl.simulation.fault_spec import Fault
from hasctl.simulation.layout import COUNT_NAMES
from hasctl.simulation.scenarios import Command, JerkLoad, Scenario

DT = 1e-4
PID = get_strategy("pid")
# 1 mrad step, no load: far from every limit (asserted in each run)
SMALL = Scenario("small-step", Command("step", amplitude=1e-3), load=JerkLoad(enabled=False),
                 duration=0.15)
COLUMNS = ("x_s", "x_m", "x_c", "u_sv", "u_m")


class KernelPID:
    """The kernel's PID as documented: d_k = a d_{k-1} + b (e_k - e_{k-1});
    u_k = kp e_k + I_k + kd d_k; I_{k+1} = I_k + ki e_k dt (no anti-windup: no limit acts)."""

    def __init__(self, g):
        self.g = g
        self.a, self.b = tustin_coefficients(g.omega_d, DT)
        self.calls = 0
        self.reset()

    def reset(self):
        self.i = self.e_prev = self.d = 0.0
        self.calls = 0

    def __call__(self, t, e, y):
        g = self.g
        self.d = self.a * self.d + self.b * (e - self.e_prev)
        u = g.kp * e + self.i + g.kd * self.d
        self.i += g.ki * e * DT
        self.e_prev = e
        self.calls += 1
        return u


def module_level_law(t, e, y):
    """A picklable callable (module level)."""
    return 10.0 * e


def _python_pid(base, loops=("sha", "ema")):
    ctrls = {}
    for loop in loops:
        f = KernelPID(getattr(base.gains, loop))
        ctrls[f"{loop}_controller"] = PythonController(f, loop, reset=f.reset)
    return base.replace(name=base.name + "-python", **ctrls), ctrls


def _no_limit(r):
    hit = {n: c for n, c in zip(COUNT_NAMES, r.counts, strict=True)
           if c and (n.startswith("lim_") or n.startswith("aw_"))}
    assert not hit, f"a limit or the anti-windup acted: {hit}"


def _close(got, ref):
    for c in COLUMNS:
        a, b = got.raw(c), ref.raw(c)
        scale = np.max(np.abs(b))
        # 1e-12: the same IEEE operations in the same order (Python floats and the
        # compiled kernel, no fastmath); any slip (a sample's delay, a wrong error, the
        # filter's sign) gives differences of order 1e-3 and more
        assert np.max(np.abs(a - b)) <= 1e-12 * scale, c


@pytest.mark.parametrize("base, scenario", [
    ("pid", SMALL),
    # the trajectory generator's reference (the error the callable gets), feed-forward
    # and force loop added to its output, noisy sensors
    # and a sensor fault (the measurement pre-pass on copies of the state and fault)
    ("pid+traj+ff+force", SMALL.replace(
        name="noisy-stuck", sensors=SensorModel.typical(seed=3),
        fault=Fault("sha-sensor-stuck", time=0.05, monitor=False))),
])
# the stuck sensor's pressure warning is about the linear valve law, not this comparison
@pytest.mark.filterwarnings("ignore:fault sha-sensor-stuck on the linear valve law")
def test_callable_pid_reproduces_builtin_pid(base, scenario):
    ref = simulate(scenario, get_strategy(base))
    st, ctrls = _python_pid(get_strategy(base))
    got = simulate(scenario, st)
    _no_limit(ref)
    _no_limit(got)
    _close(got, ref)
    for c in ctrls.values():     # called exactly once per sample
        assert c.fn.calls == scenario.n_samples
    assert np.all(got.raw("Kp_sha") == 0.0)     # the loop ran the callable, not the PID
    again = simulate(scenario, st)      # reset before the run: the same run again
    assert np.array_equal(again.raw("u_sv"), got.raw("u_sv"))


def test_y_holds_measurements_and_previous_commands_and_limits():
    # a hard P law on a big step: the valve current limit acts, so the flags are non-trivial
    seen = []

    def law(t, e, y):
        seen.append(dict(y, t=t, e=e))
        return 200.0 * e

    sc = Scenario("big", Command("step", amplitude=0.05), load=JerkLoad(enabled=False),
                  duration=0.03)
    r = simulate(sc, PID.replace(sha_controller=PythonController(law, "sha")))
    n = sc.n_samples
    assert len(seen) == n
    t = np.array([s["t"] for s in seen])
    assert np.array_equal(t, r.raw("t"))
    x_s = np.array([s["x_s"] for s in seen])
    assert np.array_equal(x_s, r.raw("x_s"))      # ideal sensors: the state itself
    e = np.array([s["e"] for s in seen])
    assert np.array_equal(e, r.raw("x_ref") - x_s)
    for key, col in (("u_sv_prev", "u_sv"), ("u_m_prev", "u_m"),
                     ("lim_isv_prev", "lim_isv"), ("lim_um_prev", "lim_um")):
        got = np.array([s[key] for s in seen])
        assert got[0] == 0.0
        assert np.array_equal(got[1:], r.raw(col)[:-1]), key
    assert np.any(r.raw("lim_isv") == 1.0)      # the flag comparison is not vacuous


def test_exception_in_callable_is_one_line_simulation_error():
    def law(t, e, y):
        if t >= 0.0123:
            raise ZeroDivisionError("boom\nsecond line")
        return 0.0

    with pytest.raises(SimulationError) as info:
        simulate(SMALL, PID.replace(ema_controller=PythonController(law, "ema")))
    msg = str(info.value)
    assert "\n" not in msg
    assert "t = 0.0123 s" in msg and "ZeroDivisionError" in msg and "controllers.ema" in msg


@pytest.mark.parametrize("value, match", [
    (float("nan"), "u = nan V"), (float("inf"), "u = inf V"),
    (np.array([1.0]), "ndarray"), (None, "NoneType"), (True, "bool"), (1j, "complex")])
def test_bad_return_is_refused(value, match):
    def law(t, e, y):
        return value if t >= 0.002 else 0.0

    with pytest.raises(ParameterError, match=match) as info:
        simulate(SMALL, PID.replace(ema_controller=PythonController(law, "ema")))
    assert "t = 0.002 s" in str(info.value) and "\n" not in str(info.value)


def test_not_covered_is_refused():
    st = PID.replace(ema_controller=PythonController(module_level_law, "ema"))
    for sc in (SMALL.replace(operation="sha-active"), SMALL.replace(monitor=True)):
        with pytest.raises(ParameterError, match="Python"):
            simulate(sc, st)
    with pytest.raises(ParameterError, match="TOML file cannot hold"):
        st.to_toml()
    with pytest.raises(ParameterError, match="no transfer function"):
        LoopControllers.from_strategy(st)
    with pytest.raises(ParameterError, match="not callable"):
        PythonController(3.0, "ema")


def test_pickling():
    st = PID.replace(ema_controller=PythonController(module_level_law, "ema"))
    back = pickle.loads(pickle.dumps(st))
    assert back.ema_controller.fn is module_level_law
    lam = PID.replace(ema_controller=PythonController(lambda t, e, y: e, "ema"))
    with pytest.raises(ParameterError, match="cannot be pickled"):
        pickle.dumps(lam)
