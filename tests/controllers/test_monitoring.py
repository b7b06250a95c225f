"""Fault monitors and reconfiguration (docs/model.md, 'Monitoring and reconfiguration').

- the compiled monitor step against hand-counted persistence (synthetic measurements);
- no monitor trips on any healthy, noisy or mismatched run of the fair-comparison
  protocol (and of active/standby operation);
- isolation and its consequences in the plant: a jammed EMA is isolated by its lane
  monitor and declutched (F_m = 0 exactly, x_m = x_c from then on), the SHA then runs on
  its solo gains; a sensor offset is detected but not isolated (the lane monitors stay
  quiet) and the logic keeps the primary lane; active/standby switchover on the active
  lane's failure;
- the SHA in commanded damping mode is the documented damper.
"""

from __future__ import annotations

import numpy as np
import pytest

from hasctl import TABLE5, simulate
from hasctl.analysis.mismatch import MISMATCH_CASES, NOMINAL_DESIGN
from hasctl.analysis.solo import solo_gains
from hasctl.controllers.kernels.monitor import (
    ACT_EMA,
    ACT_NONE,
    ACT_SHA,
    MP_CONFIRM_N,
    MP_FF_N,
    MP_LANE_N,
    MS_ISOLATED,
    MS_KDET,
    MS_WHICH,
    WHICH_NAMES,
    monitor_step,
    new_monitor_state,
)
from hasctl.controllers.monitoring import DEFAULT_MONITOR, pack_monitor
from hasctl.controllers.strategies import get_strategy
from hasctl.parameters import FAULT_PARAMETERS
from hasctl.plant.layout import IY_FM, IY_FS, IY_XM, IY_XS, N_MEAS
from hasctl.plant.options import PlantOptions
from hasctl.plant.sensor_model import SensorModel
from hasctl.simulation.fault_spec import Fault
from hasctl.simulation.scenarios import Command, JerkLoad, Scenario, get_scenario

ORIFICE = PlantOptions(valve_law="orifice")
STRATS = ("pid", "classical", "intelligent")
DT = 1e-4


def _mp(**kw):
    return pack_monitor(DEFAULT_MONITOR.replace(**kw), "active-active", DT, True)


def test_persistence_counts_samples_by_hand():
    # 50 ms at 10 kHz = 500 samples above the 11 kN threshold: the force-fight monitor
    # detects at the 500th consecutive sample (index 499 when it starts at 0), not before;
    # one sample below the threshold restarts the count.
    mp = _mp()
    assert mp[MP_FF_N] == 500 and mp[MP_LANE_N] == 500 and mp[MP_CONFIRM_N] == 1000
    ms = new_monitor_state()
    y = np.zeros(N_MEAS)
    y[IY_FS], y[IY_FM] = 6.0e3, -6.0e3            # |F_s - F_m| = 12 kN > 11 kN
    for k in range(300):
        assert monitor_step(k, y, 0.0, 0.0, True, True, mp, ms) == ACT_NONE
    y[IY_FS] = 4.0e3                               # 10 kN: below, the count restarts
    monitor_step(300, y, 0.0, 0.0, True, True, mp, ms)
    y[IY_FS] = 6.0e3
    for k in range(301, 301 + 499):
        monitor_step(k, y, 0.0, 0.0, True, True, mp, ms)
    assert ms[MS_KDET] == -1.0
    monitor_step(800, y, 0.0, 0.0, True, True, mp, ms)
    assert ms[MS_KDET] == 800 and WHICH_NAMES[int(ms[MS_WHICH])] == "force-fight"
    # detected, never isolated: after the 1000-sample confirmation window the logic keeps
    # the primary lane (the SHA): the EMA is passivated, not isolated
    acts = [monitor_step(k, y, 0.0, 0.0, True, True, mp, ms) for k in range(801, 1801)]
    assert acts[:-1] == [ACT_NONE] * 999 and acts[-1] == ACT_EMA
    assert ms[MS_ISOLATED] == 0.0


def test_primary_lane_setting():
    # the same unisolated detection with primary = "ema": the SHA is passivated instead
    mp = _mp(primary="ema")
    ms = new_monitor_state()
    y = np.zeros(N_MEAS)
    y[IY_FS], y[IY_FM] = 6.0e3, -6.0e3
    acts = [monitor_step(k, y, 0.0, 0.0, True, True, mp, ms) for k in range(1500)]
    assert acts[-1] == ACT_SHA and acts.count(ACT_SHA) == 1 and ms[MS_ISOLATED] == 0.0
    with pytest.raises(Exception, match="monitor.primary"):
        DEFAULT_MONITOR.replace(primary="both")


def test_lane_monitor_isolates_the_larger_residual():
    # both lane residuals above 0.63 mm for 500 samples; the EMA's is larger -> EMA
    mp = _mp()
    ms = new_monitor_state()
    y = np.zeros(N_MEAS)
    y[IY_XS], y[IY_XM] = 0.7e-3, 0.9e-3
    acts = [monitor_step(k, y, 0.0, 0.0, True, True, mp, ms) for k in range(500)]
    assert acts[-1] == ACT_EMA and set(acts[:-1]) == {ACT_NONE}
    assert WHICH_NAMES[int(ms[MS_WHICH])] in ("position-discrepancy", "ema-lane")
    assert ms[MS_ISOLATED] == 1.0
    # a passive lane is never a candidate: the same residuals with the EMA passive
    ms = new_monitor_state()
    acts = [monitor_step(k, y, 0.0, 0.0, True, False, mp, ms) for k in range(500)]
    assert acts[-1] == ACT_SHA


def _protocol_runs():
    """The fair-comparison protocol's healthy runs: each strategy on step and dynamic, on
    the nominal plant, with the typical sensors, on every mismatch case and on the orifice
    valve law (the fault study's plant), each with the monitors forced on."""
    for name in STRATS:
        for scn in ("step", "dynamic"):
            sc = get_scenario(scn).replace(monitor=True)
            yield name, sc, TABLE5, PlantOptions(), None
            yield name, sc.replace(sensors=SensorModel.typical(7)), TABLE5, PlantOptions(), None
            yield name, sc, TABLE5, ORIFICE, None
            for case in MISMATCH_CASES:
                yield name, sc, case.params, case.options, NOMINAL_DESIGN


@pytest.mark.slow
def test_no_trip_on_the_fair_protocol():
    tripped = []
    n = 0
    for name, sc, params, options, design in _protocol_runs():
        r = simulate(sc, get_strategy(name), params, options, log_every=0, design=design)
        n += 1
        if r.events["detection_time_s"] is not None:
            tripped.append((name, sc.name, options.valve_law, r.events))
    assert n == 3 * 2 * (3 + len(MISMATCH_CASES))
    assert not tripped, tripped


def test_no_trip_in_active_standby_with_the_ema_active():
    # EMA active on its solo gains, SHA in standby (bypass): healthy, loaded and noisy runs
    for name in STRATS:
        for scn in ("step", "dynamic"):
            sc = get_scenario(scn).replace(monitor=True, operation="ema-active")
            for s in (sc, sc.replace(sensors=SensorModel.typical(7))):
                r = simulate(s, get_strategy(name), log_every=0)
                assert r.events["detection_time_s"] is None, (name, scn, r.events)


def test_sha_active_standby_trips_under_the_design_load():
    # The documented limitation (docs/model.md, 'Monitoring and reconfiguration'): the
    # SHA's solo gains (kp 62 A/m, the most the SHA alone allows at GM 6.5 dB, PM 47 deg)
    # let the 3.5 kN design load deflect the lane by ~2 mm from the no-load reference,
    # above the 0.63 mm lane threshold: the healthy loaded run trips when the load comes;
    # without the load it does not
    for name in STRATS:
        sc = get_scenario("step").replace(monitor=True, operation="sha-active")
        r = simulate(sc, get_strategy(name), log_every=0)
        assert r.events["detected_by"] == "sha-lane"
        assert 2.5 < r.events["detection_time_s"] < 2.5 + 0.2
        r = simulate(sc.replace(load=JerkLoad(enabled=False)), get_strategy(name),
                     log_every=0)
        assert r.events["detection_time_s"] is None


def _jam(name="pid", monitor=True, operation="active-active"):
    sc = get_scenario("dynamic").replace(duration=2.0, load=JerkLoad(enabled=False),
                                         fault=Fault("ema-jam", 1.0, monitor=monitor),
                                         operation=operation)
    return simulate(sc, get_strategy(name), TABLE5, ORIFICE)


def test_jam_is_isolated_and_the_ema_declutched():
    r = _jam()
    ev = r.events
    assert ev["passivated"] == "ema" and ev["isolated"] is True
    assert ev["detected_by"] in ("position-discrepancy", "ema-lane")
    # a 1 Hz, 30 mrad sine moves the attachment at up to 19 mm/s: the frozen screw's
    # residual passes 0.63 mm within ~35 ms, plus the 50-ms persistence
    assert 0.0 < ev["action_time_s"] - 1.0 < 0.2
    after = r.t > ev["action_time_s"] + 0.5 * r.scenario.dt
    # declutched: the rod rides on the attachment, no force, exactly
    assert np.all(r.raw("F_m")[after] == 0.0)
    assert np.all(r.raw("x_m")[after] == r.raw("x_c")[after])
    assert np.all(r.raw("i_m")[after] == 0.0)
    # the SHA on its solo gains (the logged applied gains), the EMA command zero
    g = solo_gains().sha
    assert np.all(r.raw("Kp_sha")[after] == g.kp)
    assert np.all(r.raw("u_m")[after] == 0.0)
    before = (r.t > 0.9) & (r.t < 1.0)
    assert np.all(r.raw("Kp_sha")[before] == get_strategy("pid").gains.sha.kp)


def test_jam_without_monitors_keeps_the_ema_jammed():
    r = _jam(monitor=False)
    assert r.events["monitored"] is False and r.events["passivated"] is None
    after = r.t >= 1.0
    assert np.all(r.raw("x_m")[after] == r.raw("x_m")[after][0])


@pytest.mark.parametrize("kind", ["sha-sensor-bias", "ema-sensor-bias"])
def test_sensor_offset_is_detected_not_isolated(kind):
    # 0.5 mm offset: until the biased loop has moved its actuator, the measured lanes
    # disagree by the offset (> 0.11 mm): the discrepancy monitor detects; the loops then
    # drive each measured position to the reference, so neither lane residual passes
    # 0.63 mm: no isolation, the primary lane (SHA) is kept and the EMA passivated
    sc = get_scenario("step").replace(duration=2.0, load=JerkLoad(enabled=False),
                                      fault=Fault(kind, 1.0, 0.5e-3))
    r = simulate(sc, get_strategy("classical"), TABLE5, ORIFICE)
    ev = r.events
    assert ev["detected_by"] == "position-discrepancy"
    assert ev["isolated"] is False and ev["passivated"] == "ema"
    cw = DEFAULT_MONITOR.confirm_time + DEFAULT_MONITOR.discrepancy_time
    assert ev["action_time_s"] - 1.0 == pytest.approx(cw, abs=2 * r.scenario.dt)


def test_standby_switchover_on_the_active_lanes_failure():
    # SHA active, EMA in standby (drive inhibited: no current); the SHA's sensor sticks
    # while the surface moves: the SHA lane monitor isolates it, the SHA goes to bypass
    # and the EMA takes over on its solo gains
    sc = get_scenario("dynamic").replace(duration=2.0, load=JerkLoad(enabled=False),
                                         operation="sha-active",
                                         fault=Fault("sha-sensor-stuck", 1.0))
    r = simulate(sc, get_strategy("pid"), TABLE5, ORIFICE)
    ev = r.events
    assert ev["passivated"] == "sha" and ev["isolated"] is True
    k = np.searchsorted(r.t, ev["action_time_s"])
    assert np.all(r.raw("i_m")[:k + 1] == 0.0)          # standby: windings open
    assert np.all(r.raw("u_m")[:k] == 0.0)              # no EMA command while standby
    assert np.all(r.raw("u_sv")[k:] == 0.0)             # SHA passive after the switch
    assert np.all(r.raw("Kp_ema")[k:] == solo_gains().ema.kp)
    assert np.any(r.raw("i_m")[k + 1:] != 0.0)          # the EMA now drives
    # the surface keeps following: after 0.5 s on the EMA the deviation from the command
    # stays within the solo loop's tracking error of a 1 Hz sine (|S| < 1 at 6 rad/s)
    late = r.t > ev["action_time_s"] + 0.5
    err = np.abs(r.signal("theta_c") - r.signal("theta_ref"))[late]
    assert np.max(err) < 30.0


def test_commanded_damping_mode_is_the_documented_damper():
    # SHA in standby (mode valve in bypass, commanded, no fault), EMA active but detached
    # (k_ms = 1e-3 N/m); a constant 1 kN pushes the surface: at steady velocity the surface
    # balance gives F_s = F_air and the bypass A_j v = -p_f/R_b, so F_s/v = -(c_b + B_j)
    # (docs/model.md, 'Faults': the same equation as a supply loss)
    sc = Scenario("damp", Command("step", amplitude=0.0),
                  JerkLoad(start_time=0.5, amplitude=1e3, rise_time=0.01, hold_time=0.4,
                           fall_time=0.01), duration=1.0, operation="ema-active")
    params = TABLE5.replace(ema__connection_stiffness=1e-3)
    r = simulate(sc, get_strategy("pid"), params)
    win = (r.t > 0.8) & (r.t < 0.9)
    ratio = r.raw("F_s")[win] / r.raw("v_s")[win]
    hand = -(FAULT_PARAMETERS.bypass_damping + params.sha.damping)
    # transient gone to exp(-25) (time constant (M_c + m_j)/c ~ 12 ms, 0.3 s after the
    # edge); 1e-8 fails for a 0.1 % change in c_b
    assert ratio == pytest.approx(hand, rel=1e-8)


def test_no_monitor_flag_and_healthy_default():
    assert not get_scenario("step").monitoring
    assert get_scenario("step").replace(fault=Fault("ema-jam", 1.0)).monitoring
    assert not get_scenario("step").replace(fault=Fault("ema-jam", 1.0, monitor=False)
                                            ).monitoring
    assert get_scenario("step").replace(monitor=True).monitoring


@pytest.mark.parametrize("doc, message", [
    ({"operation": "standby"}, "scenario.operation = 'standby'"),
    ({"operation": "sha-activ"}, "did you mean 'sha-active'"),
    ({"monitor": 2}, "scenario.monitor = 2 must be true, false or left out"),
    ({"operatoin": "sha-active"}, "unknown key 'operatoin' (did you mean 'operation'?)"),
])
def test_bad_operation_and_monitor_one_line_errors(doc, message):
    from hasctl.errors import ParameterError
    from hasctl.simulation.scenarios import scenario_from_dict
    with pytest.raises(ParameterError) as exc:
        scenario_from_dict({"base": "step", **doc}, source="s.toml")
    text = str(exc.value)
    assert message in text and "\n" not in text, text


def test_operation_and_monitor_round_trip_through_toml():
    import tomllib

    from hasctl.simulation.scenarios import scenario_from_dict
    sc = get_scenario("dynamic").replace(operation="ema-active", monitor=False,
                                         fault=Fault("ema-jam", 1.0))
    assert scenario_from_dict(tomllib.loads(sc.to_toml())) == sc
    # the healthy default writes neither key (files written before them read the same)
    text = get_scenario("step").to_toml()
    assert "operation" not in text and "monitor" not in text


def test_bad_settings_one_line_errors():
    from hasctl.errors import ParameterError
    for kw, message in (({"lane": -1.0}, "monitor.lane"),
                        ({"force_fight_time": 100.0}, "monitor.force_fight_time"),
                        ({"discrepancy": float("nan")}, "monitor.discrepancy")):
        with pytest.raises(ParameterError) as exc:
            DEFAULT_MONITOR.replace(**kw)
        assert message in str(exc.value) and "\n" not in str(exc.value)


def test_cli_operation_flag(capsys):
    from hasctl.cli import main
    assert main(["simulate", "--scenario", "step", "--strategy", "pid", "--operation",
                 "ema-active", "--json"]) == 0
    import json
    doc = json.loads(capsys.readouterr().out)
    assert doc["events"]["operation"] == "ema-active"
    assert doc["events"]["monitored"] is False
