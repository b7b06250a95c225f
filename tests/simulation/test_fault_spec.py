"""Fault models (issue 13 part 1) against independent numbers.

Each physics test compares with a hand value derived in the test (static spring balance,
damper coefficient, frozen screw) or with a solve_ivp integration of the faulted
equations written out here in numpy from docs/model.md, section 'Faults'. The
tolerances are commented; the mutations tried are listed in the branch's report. The
physics runs switch the fault monitors off (``monitor=False``): they test the faulted
plant, not the reconfiguration (tests/controllers/test_monitoring.py).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hasctl import TABLE5
from hasctl.analysis.fault_metrics import fault_metrics, run_fault_pair, stall_forces
from hasctl.analysis.interconnect import closed_loop, closed_loop_poles
from hasctl.controllers.kernels.layout import N_OUT, O_UM, O_USV
from hasctl.controllers.kernels.step import controller_step
from hasctl.controllers.strategies import get_strategy
from hasctl.errors import HasctlWarning, ParameterError
from hasctl.parameters import FAULT_PARAMETERS
from hasctl.plant import PlantOptions
from hasctl.plant.faults import FAULT_CODES
from hasctl.plant.layout import IX_PF, IX_VS, IX_XC, IX_XS, N_MEAS, N_STATES
from hasctl.plant.rhs import plant_derivative
from hasctl.plant.sensors import measure
from hasctl.simulation import simulate
from hasctl.simulation.engine import prepare
from hasctl.simulation.fault_spec import FAULT_KINDS, Fault, onset_sample
from hasctl.simulation.load import load_force
from hasctl.simulation.scenarios import (
    Command,
    JerkLoad,
    Scenario,
    get_scenario,
    scenario_from_dict,
)

NO_LOAD = JerkLoad(enabled=False)
ORIFICE = PlantOptions(valve_law="orifice")


def test_kind_tables_agree():
    assert set(FAULT_CODES) == set(FAULT_KINDS)


@pytest.mark.parametrize("name", ["pid", "classical"])
def test_sensor_bias_steady_fight_is_the_spring_balance(name):
    # Static balance. Both position loops integrate, no force loop: in steady state each
    # drives its *measured* position to the command, so with the SHA's sensor reading
    # x_s + b: x_s = x_ref - b, x_m = x_ref. No external load, K_aero = 0, so the surface
    # sits where k_s (x_s - x_c) + k_ms (x_m - x_c) = 0, i.e.
    # x_c = (k_s x_s + k_ms x_m) / (k_s + k_ms), and
    # F_s = k_s (x_s - x_c) = k_s k_ms (x_s - x_m) / (k_s + k_ms) = -k_s k_ms b / (k_s + k_ms),
    # F_m = -F_s, F_fight = F_s - F_m = -2 k_s k_ms b / (k_s + k_ms)  (-1 kN for b = 10 um).
    b, t_f, dur = 1e-5, 0.5, 15.0
    k_s, k_ms = TABLE5.sha.connection_stiffness, TABLE5.ema.connection_stiffness
    hand = -2 * k_s * k_ms * b / (k_s + k_ms) * 1e-3                  # [kN]
    st = get_strategy(name)
    sc = Scenario("bias", Command("step"), NO_LOAD, duration=dur,
                  fault=Fault("sha-sensor-bias", t_f, b, monitor=False))
    m = fault_metrics(*run_fault_pair(sc, st))
    # Tolerance from the slowest closed-loop pole sigma of the PID loops (linear model,
    # -0.94 rad/s pid, -0.62 rad/s classical): the fight's transient decays like
    # exp(sigma (t - t_f)) from an initial mismatch of the order of the fight itself; at
    # the start of the 0.5-s averaging window that is exp(sigma (dur - 0.5 - t_f)), 1.9e-6
    # (pid) and 1.6e-4 (classical); a factor 10 covers the modal participation.
    sigma = max(p.real for p in closed_loop_poles(closed_loop(gains=st.gains)))
    assert sigma < 0
    tol = 10 * np.exp(sigma * (dur - 0.5 - t_f))
    assert m["steady_force_fight_kN"] == pytest.approx(hand, rel=tol)


def test_supply_loss_makes_the_sha_a_damper():
    # Supply lost at 0.2 s, then a constant 1 kN pushes the surface. The EMA is detached
    # (k_ms = 1e-3 N/m: its force stays below 1e-5 N), so at steady velocity the surface
    # balance gives F_s = F_air and the piston's F_s = A_j p_f - B_j v; the chambers,
    # joined by the whole chamber-to-chamber path R_b (the bypass restrictor in parallel
    # with the cross-piston leakage), give A_j v = -p_f / R_b, so
    # F_s / v = -(A_j^2 R_b + B_j) = -(c_b + B_j) = -8.0e4 N s/m whatever k_ac is (the
    # restrictor is sized around the leakage, docs/model.md 'Faults').
    sc = Scenario("damp", Command("step", amplitude=0.0),
                  JerkLoad(start_time=0.5, amplitude=1e3, rise_time=0.01, hold_time=0.4,
                           fall_time=0.01), duration=1.0,
                  fault=Fault("sha-supply-loss", 0.2, monitor=False))
    for leak in (TABLE5.sha.leakage, 0.0):
        params = TABLE5.replace(ema__connection_stiffness=1e-3, sha__leakage=leak)
        s = params.sha
        hand = -(FAULT_PARAMETERS.bypass_damping + s.damping)
        r = simulate(sc, get_strategy("pid"), params)
        t = r.t
        win = (t > 0.8) & (t < 0.9)        # 0.3 s after the load edge: > 25 time constants
        ratio = r.signal("F_s")[win] * 1e3 / r.signal("v_s")[win]
        # the transient (time constant (M_c + m_j)/c ~ 12 ms) is gone to exp(-25); what is
        # left is RK4 and rounding at 1e-12 relative: 1e-8 is loose and still fails for a
        # 0.1 % change in c_b
        assert ratio == pytest.approx(hand, rel=1e-8)


def _jam_run(amplitude, t_jam, duration):
    sc = Scenario("jam", Command("step", amplitude=amplitude, start_time=0.5), NO_LOAD,
                  duration=duration, fault=Fault("ema-jam", t_jam, monitor=False))
    return simulate(sc, get_strategy("pid"), TABLE5, ORIFICE)


def test_jammed_ema_is_frozen_and_the_sha_force_bounded():
    r = _jam_run(0.03, 0.52, 3.0)      # jammed while moving; the SHA drives into it
    t = r.t
    after = t >= 0.52
    x_m, v_m = r.signal("x_m"), r.signal("v_m")
    assert np.all(x_m[after] == x_m[after][0])          # exactly frozen
    assert np.all(v_m[after] == 0.0)
    assert abs(v_m[np.flatnonzero(after)[0] - 1]) > 1e-3  # it was moving before
    s = TABLE5.sha
    dp0 = s.supply_pressure - s.return_pressure
    assert np.max(np.abs(r.signal("p_f") * 1e6)) <= dp0
    v_s = r.signal("v_s")
    a_s = np.gradient(v_s, t)
    # |F_s| = |A_j p_f - B_j v_s - m_j a_s| <= A_j dp0 + B_j |v_s| + m_j |a_s|; 1 % of the
    # stall force absorbs the finite-difference error of a_s
    bound = s.piston_area * dp0 + s.damping * np.abs(v_s) + s.piston_mass * np.abs(a_s)
    assert np.all(np.abs(r.signal("F_s") * 1e3) <= bound + 0.01 * s.piston_area * dp0)


def test_jammed_ema_settles_at_the_spring_balance():
    # A 0.5 mrad step (x_ref = 50 um), the screw seized at 0.52 s. The SHA's integrating
    # loop drives x_s to x_ref; the surface then sits where the springs balance,
    # x_c = (k_s x_ref + k_ms x_jam) / (k_s + k_ms), with F_s = k_s k_ms (x_ref - x_jam) /
    # (k_s + k_ms) well below the stall force (orifice law, valve not saturated).
    r = _jam_run(0.0005, 0.52, 8.0)
    k_s, k_ms = TABLE5.sha.connection_stiffness, TABLE5.ema.connection_stiffness
    x_ref = 0.0005 * TABLE5.surface.radius
    x_jam = r.signal("x_m")[np.searchsorted(r.t, 0.52)]
    x_c = (k_s * x_ref + k_ms * x_jam) / (k_s + k_ms)
    f_s = k_s * k_ms * (x_ref - x_jam) / (k_s + k_ms)
    xs, xc = r.final_state[IX_XS], r.final_state[IX_XC]
    # the settling rate read off this loop is ~1.24 1/s (the error falls by 3.5x per
    # second after the step): 7.5 s leave ~1e-4 of the initial 1 % -> 1e-5 relative at
    # the end; 2e-4 is the tolerance, a 20x margin
    assert xs == pytest.approx(x_ref, rel=2e-4)
    assert xc == pytest.approx(x_c, rel=2e-4)
    assert r.signal("F_s")[-1] * 1e3 == pytest.approx(f_s, rel=5e-3)  # a difference of x


def test_open_windings_carry_no_current():
    sc = Scenario("pl", Command("sine"), NO_LOAD, duration=0.3,
                  fault=Fault("ema-power-loss", 0.1, monitor=False))
    r = simulate(sc, get_strategy("pid"))
    after = r.t >= 0.1
    assert np.all(r.signal("i_m")[after] == 0.0)
    assert np.any(r.signal("i_m")[~after] != 0.0)


def test_onset_between_samples_acts_at_the_next_sample():
    # documented rule: a fault acts from the first sample t_k = k dt >= t_f
    assert onset_sample(1.0, 1e4) == 10000
    assert onset_sample(0.3, 1e4) == 3000            # 0.3 * 1e4 = 2999.9999999999995
    assert onset_sample(1.00005, 1e4) == 10001
    sc = Scenario("sine-jam", Command("sine"), NO_LOAD, duration=0.2,
                  fault=Fault("ema-jam", 0.10005, monitor=False))
    with pytest.warns(HasctlWarning, match="unbounded"):       # linear valve law
        r = simulate(sc, get_strategy("pid"))
    v_m = r.signal("v_m")
    k = int(np.flatnonzero(v_m == 0.0)[np.flatnonzero(v_m == 0.0) > 10][0])
    assert r.t[k] == pytest.approx(0.1001, abs=1e-9)   # not 0.1000
    assert np.all(v_m[k:] == 0.0)


def _faulted_rhs_numpy(t, x, u_sv, u_m, p, lp, g_b, t_on):
    """docs/model.md 'Faults', supply loss: the valve flow replaced by -p_f / R_b."""
    dx = plant_derivative(x, np.array([u_sv, u_m, load_force(t, lp)]), p)
    if t_on:
        s = TABLE5.sha
        dx[IX_PF] = 4 * s.bulk_modulus / s.chamber_volume * (
            -g_b * x[IX_PF] - s.piston_area * x[IX_VS])   # R_b: the whole path
    return dx


def test_supply_loss_against_solve_ivp():
    # the sampled-data loop with the compiled controller, the plant integrated by Radau
    # (rtol 1e-10) with the equations written out above; the engine runs the exact
    # discretisation before the onset and RK4 after it, here 4 steps per 100-us sample
    # (so that the comparison checks the faulted equations, not RK4's step error)
    t_f = 0.01
    sc = Scenario("ref", Command("step"), JerkLoad(start_time=0.015, amplitude=2e3,
                                                   rise_time=0.002, hold_time=0.005,
                                                   fall_time=0.002),
                  duration=0.03, substeps=4, fault=Fault("sha-supply-loss", t_f, monitor=False))
    st = get_strategy("pid")
    res = simulate(sc, st)
    job = prepare(sc, st)
    g_b = TABLE5.sha.piston_area**2 / FAULT_PARAMETERS.bypass_damping   # 1/R_b by hand
    x = np.zeros(N_STATES)
    y = np.zeros(N_MEAS)
    out = np.zeros(N_OUT)
    cs = job.cs0.copy()
    atol = np.array([1e-13, 1e-11, 1e-4, 1e-13, 1e-11, 1e-9, 1e-13, 1e-11])
    ref = np.empty((sc.n_samples, N_STATES))
    for k in range(sc.n_samples):
        t = k * job.dt
        ref[k] = x
        measure(x, job.p, y)
        controller_step(job.cmd[k], y, job.d, job.cp, cs, *job.tables, out)
        sol = solve_ivp(_faulted_rhs_numpy, (t, t + job.dt), x, method="Radau", rtol=1e-10,
                        atol=atol, args=(out[O_USV], out[O_UM], job.p, job.lp, g_b,
                                         k >= onset_sample(t_f, sc.sample_rate)))
        x = sol.y[:, -1]
    got = res.log[:, 2:2 + N_STATES]
    scale = np.max(np.abs(ref), axis=0)
    # RK4 with h = 25 us (|lambda_max| h = 0.06): local error ~(0.06)^5/120 ~ 6e-9 of the
    # fastest mode's share per step; the observed agreement is printed by a failure.
    # 1e-6 of each state's range is tight and fails for a 1 % change in R_b (checked)
    err = np.max(np.abs(got - ref), axis=0) / scale
    assert np.all(err < 1e-6), err


def test_linear_law_warns_for_pressure_faults():
    sc = Scenario("w", Command("step"), NO_LOAD, duration=0.02, fault=Fault("ema-jam", 0.01))
    with pytest.warns(HasctlWarning, match="unbounded") as rec:
        prepare(sc, get_strategy("pid"))
    assert len(rec) == 1 and "\n" not in str(rec[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        prepare(sc, get_strategy("pid"), options=ORIFICE)
        prepare(sc.replace(fault=Fault("sha-supply-loss", 0.01)), get_strategy("pid"))


def test_stall_forces_and_null_detection():
    f_sha, f_ema = stall_forces(TABLE5, PlantOptions())
    assert f_sha == pytest.approx(22.396e3, rel=1e-12)     # docs/model.md, 'SHA'
    assert f_ema == pytest.approx(0.64 * 0.9 * 1256 * 40, rel=1e-12)    # 'EMA'
    sc = Scenario("m", Command("step"), NO_LOAD, duration=1.0,
                  fault=Fault("sha-valve-bias", 0.5, 0.0))
    m = fault_metrics(*run_fault_pair(sc, get_strategy("pid")))
    assert m["fault_detection_time_s"] is None
    assert m["fault_transient_deviation_mrad"] == 0.0      # a zero-size fault changes nothing
    assert m["fault_recovery_time_s"] == 0.0


@pytest.mark.parametrize("fault, message", [
    ({"kind": "ema-jam", "time": 1.0, "size": 1e-3}, "is not allowed for fault.kind = 'ema-jam'"),
    ({"kind": "sha-sensor-bias", "time": 1.0}, "needs fault.size [m]"),
    ({"kind": "ema-jam", "time": 5.0}, "fault.time = 5 s is at or after the run's end"),
    ({"kind": "ema-jam", "time": -1.0}, "fault.time = -1"),
    ({"kind": "ema-jamm", "time": 1.0}, "did you mean 'ema-jam'"),
    ({"kind": "sha-valve-bias", "time": 1.0, "size": 5.0}, "fault.size = 5 A"),
    ({"kind": "ema-jam", "time": 1.0, "monitor": 1}, "fault.monitor = 1 must be true"),
    ({"kind": "ema-jam", "tme": 1.0}, "unknown key fault.tme (did you mean 'time'?)"),
    ({"time": 1.0}, "[fault] needs kind"),
    ("ema-jam", "[fault] must be a table"),
])
def test_bad_fault_table_one_line_errors(fault, message):
    with pytest.raises(ParameterError) as exc:
        scenario_from_dict({"base": "step", "fault": fault}, source="f.toml")
    text = str(exc.value)
    assert message in text and "\n" not in text


@pytest.mark.parametrize("argv, message", [
    (["--fault", "ema-jm"], "did you mean 'ema-jam'"),
    (["--fault-size", "1e-4"], "need --fault KIND"),
    (["--fault", "sha-sensor-bias"], "needs fault.size [m]"),
    (["--fault", "ema-jam", "--fault-size", "1"], "is not allowed for fault.kind"),
    (["--fault", "ema-jam", "--fault-time", "nan"], "fault.time"),
    (["--fault", "ema-jam", "--fault-time", "7"], "at or after the run's end"),
])
def test_bad_fault_flags_one_line_errors(argv, message, capsys):
    from hasctl.cli import main
    assert main(["--validate-only", "simulate", "--strategy", "pid", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err


def test_cli_fault_json(capsys):
    import json

    from hasctl.cli import main
    assert main(["simulate", "--scenario", "step", "--strategy", "pid", "--fault",
                 "sha-sensor-bias", "--fault-time", "1.0", "--fault-size", "1e-5",
                 "--no-monitor", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["fault"] == {"kind": "sha-sensor-bias", "time": 1.0, "size": 1e-5,
                            "monitor": False}
    m = doc["fault_metrics"]
    assert all(doc["metrics"][k] == v for k, v in m.items())   # also among the metrics
    assert "initial_force_fight_peak_kN" in doc["metrics"]
    assert m["fault_detection_time_s"] is None
    assert m["sha_stall_force_kN"] == pytest.approx(22.396)
    # the command prints what the library computes from the same pair (bit for bit: the
    # same runs)
    sc = get_scenario("step").replace(fault=Fault("sha-sensor-bias", 1.0, 1e-5, False))
    assert m == fault_metrics(*run_fault_pair(sc, get_strategy("pid")))


@pytest.mark.parametrize("old, new, name", [
    ("hasctl.simulation.faults", "hasctl.simulation.fault_spec", "Fault"),
    ("hasctl.analysis.sensitivity", "hasctl.analysis.margin_sensitivity",
     "parameter_sensitivity"),
])
def test_renamed_module_paths_warn_and_give_the_same_objects(old, new, name):
    import importlib
    old_mod, new_mod = importlib.import_module(old), importlib.import_module(new)
    with pytest.warns(DeprecationWarning, match=new.replace(".", r"\.")):
        obj = getattr(old_mod, name)
    assert obj is getattr(new_mod, name)
    with pytest.raises(AttributeError):
        old_mod.no_such_name  # noqa: B018
