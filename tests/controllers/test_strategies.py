"""Strategies as data, the feed-forward, and the fuzzy scheduling inside the loop."""

import numpy as np
import pytest

from hasctl import TABLE5, PlantOptions
from hasctl.controllers import HAND_TUNED, POSITION
from hasctl.controllers.gains import GainSet, PIDGains
from hasctl.controllers.kernels.layout import N_OUT, O_GAIN0, pack_controller
from hasctl.controllers.kernels.step import controller_step
from hasctl.controllers.ranges import DEFAULT_RANGES
from hasctl.controllers.strategies import STRATEGIES, load_strategy
from hasctl.errors import ParameterError
from hasctl.plant import pack_parameters
from hasctl.plant.layout import N_MEAS
from hasctl.plant.sensors import measure
from hasctl.simulation import SCENARIOS, JerkLoad, simulate


def test_strategy_catalogue():
    s = STRATEGIES
    assert s["pid"].components == ()
    assert s["intelligent"].components == ("traj", "ff", "fuzzy", "force")
    # 2 (traj off: ff off) x 4 + 2 x 2 x 2 (traj on) = 12 combinations + 5 named ablations
    assert len([k for k in s if (k.startswith("pid") or k == "intelligent")
                and not k.endswith(("-hand-tuned", "-step-only"))]) == 12
    # the fair comparison's classical strategy is the pid+traj+ff structure
    assert s["classical"].components == ("traj", "ff")
    assert s["intelligent-no-traj"].components == ("fuzzy", "force")
    # the defaults are the stored PSO-tuned sets (read here independently with tomllib);
    # the hand-tuned ones stay available by name
    import tomllib
    from importlib import resources
    data = resources.files("hasctl") / "data"
    pid = tomllib.loads((data / "pid_gains.toml").read_text())
    intel = tomllib.loads((data / "intelligent_tuning.toml").read_text())
    assert s["pid"].gains.sha.kp == pid["sha"]["kp"] and s["pid"].gains.name == "pso-tuned"
    assert s["pid"].gains.source.startswith("hasctl/data/pid_gains.toml")
    assert list(s["intelligent"].ranges.ema_ki) == intel["ranges"]["ema_ki"]
    assert s["pid+traj+ff"].gains == s["intelligent"].gains   # ablations: same tuned values
    assert s["pid-hand-tuned"].gains == HAND_TUNED
    assert s["intelligent-hand-tuned"].ranges == DEFAULT_RANGES
    with pytest.raises(ParameterError, match="needs trajectory"):
        s["pid"].replace(feedforward=True)


def test_strategy_toml(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('base = "intelligent"\nname = "mine"\nforce_loop = false\n'
                 '[gains.sha]\nkp = 90.0\n[ranges]\nsha_kp = [10.0, 20.0]\n')
    st = load_strategy(f)
    assert (st.name, st.force_loop, st.gains.sha.kp, st.ranges.sha_kp) == (
        "mine", False, 90.0, (10.0, 20.0))
    f.write_text('feedforwrd = true\n')
    with pytest.raises(ParameterError, match="did you mean 'feedforward'"):
        load_strategy(f)


def test_gain_ranges_midpoint_is_hand_tuned():
    g = DEFAULT_RANGES.gains_at(0.5, 0.5)
    # Eq. 21 with K' = 0.5 on (0.5K, 1.5K): exactly K (hand arithmetic)
    assert g.sha.kp == pytest.approx(HAND_TUNED.sha.kp, rel=1e-15)
    assert g.ema.ki == pytest.approx(HAND_TUNED.ema.ki, rel=1e-15)
    g = DEFAULT_RANGES.gains_at((0.1, 1.0, 1.15), 0.0)
    assert g.sha.kp == pytest.approx(0.6 * 80.0, rel=1e-15)
    assert g.sha.ki == pytest.approx(1.5 * 480.0, rel=1e-15)
    assert g.ema.kd == pytest.approx(0.5 * 2.0, rel=1e-15)


def _meas(x, p):
    """Ideal measurements of state x (the controller sees the plant through the sensors)."""
    y = np.zeros(N_MEAS)
    measure(x, p, y)
    return y


def test_loop_schedules_gains_with_eq21():
    st = STRATEGIES["intelligent"]
    dt = 1e-4
    cp, cs, tables = pack_controller(st, dt)
    p = pack_parameters(TABLE5, PlantOptions())
    x = np.zeros(8)
    x[0] = -2.0e-4          # SHA error e_s = +0.2 mm with x_ref = 0 (trajectory at rest)
    x[3] = 3.0e-4           # EMA error e_m = -0.3 mm
    out = np.zeros(N_OUT)
    controller_step(0.0, _meas(x, p), p, cp, cs, *tables, out)
    # filtered rate at the first sample from rest: b * e (Tustin, hand derivation)
    b = 2 * 1000.0 / (2 + 1000.0 * dt)
    for act, e, k0 in (("sha", 2.0e-4, 0), ("ema", -3.0e-4, 3)):
        # the fuzzy engine's own Python API as the independent oracle for K'
        ev = POSITION.firing(st.scaling.g_e * e, st.scaling.g_de * b * e)
        for q, z in enumerate(("kp", "ki", "kd")):
            lo, hi = getattr(st.ranges, f"{act}_{z}")
            kprime = ev.outputs[("Kp", "Ki", "Kd")[q]]
            # same formula, same double arithmetic
            assert out[O_GAIN0 + k0 + q] == pytest.approx((hi - lo) * kprime + lo, rel=1e-12)


def test_schedulers_update_at_schedule_rate_and_hold_in_between():
    """K' re-inferred every fs/schedule_rate-th sample, held in between (docs/assumptions.md)."""
    st = STRATEGIES["intelligent"]            # schedule_rate 1000 Hz
    dt = 1e-4                                 # fs = 10 kHz -> every 10th sample
    cp, cs, tables = pack_controller(st, dt)
    p = pack_parameters(TABLE5, PlantOptions())
    out = np.zeros(N_OUT)
    gains = []
    # the scaled error g_e e from 2 to 7.4: inside the fuzzy input universe [-10, 10] at
    # every sample, so that K' moves with the error (a saturated input would hold it)
    e0 = 2.0 / st.scaling.g_e
    for k in range(25):
        x = np.zeros(8)
        x[0] = -e0 * (1 + 0.1 * k)            # error changes every sample
        controller_step(0.0, _meas(x, p), p, cp, cs, *tables, out)
        gains.append(out[O_GAIN0])
    gains = np.array(gains)
    # updates at samples 0, 10, 20 only: constant within each block (exactly: held value)
    for blk in (gains[0:10], gains[10:20], gains[20:25]):
        assert np.all(blk == blk[0])
    assert gains[10] != gains[0] and gains[20] != gains[10]
    # scheduling at every sample: the gain changes at every sample
    cp2, cs2, tables2 = pack_controller(st.replace(schedule_rate=1e4), dt)
    g2 = []
    for k in range(5):
        x = np.zeros(8)
        x[0] = -e0 * (1 + 0.1 * k)
        controller_step(0.0, _meas(x, p), p, cp2, cs2, *tables2, out)
        g2.append(out[O_GAIN0])
    assert len(set(g2)) == 5
    with pytest.raises(ParameterError, match="schedule_rate = 3000 Hz must divide"):
        pack_controller(st.replace(schedule_rate=3000.0), dt)
    with pytest.raises(ParameterError, match="strategy.schedule_rate = 0 Hz"):
        st.replace(schedule_rate=0.0)


def _tiny(gs: GainSet, f: float) -> GainSet:
    return GainSet(PIDGains(gs.sha.kp * f, gs.sha.ki * f, gs.sha.kd * f, gs.sha.omega_d, "sha"),
                   PIDGains(gs.ema.kp * f, gs.ema.ki * f, gs.ema.kd * f, gs.ema.omega_d, "ema"))


@pytest.mark.parametrize("scen", ["step", "dynamic"])
def test_feedforward_alone_follows_trajectory(scen):
    # perfect model, no load, feedback at 1 % of the hand-tuned gains
    sc = SCENARIOS[scen].replace(duration=1.0, load=JerkLoad(enabled=False))
    g = _tiny(HAND_TUNED, 0.01)
    with_ff = simulate(sc, STRATEGIES["pid+traj+ff"].replace(gains=g))
    without = simulate(sc, STRATEGIES["pid+traj"].replace(gains=g))
    for r in (with_ff, without):
        r.err = max(np.max(np.abs(r.raw("x_tr") - r.raw(x))) for x in ("x_s", "x_m"))
    # without feed-forward the weak loops lag the 3 mm trajectory by a large fraction of it
    assert without.err > 0.3 * 3e-3
    # the model inversion leaves only the zero-order-hold error, of order v_tr dt/2 ~ 2 um
    # plus what the open-loop rigid-body mode accumulates: >= 100x better, and < 10 um
    assert with_ff.err < without.err / 100
    assert with_ff.err < 1e-5


def test_measured_force_ff_is_worse():
    # the paper's literal Eq. 18-19 (measured F with a differentiated rate) closes a
    # high-gain force feedback path: the force fight grows, the valve saturates
    sc = SCENARIOS["step"].replace(duration=1.0, load=JerkLoad(enabled=False))
    pred = simulate(sc, STRATEGIES["pid+traj+ff"]).metrics()
    meas = simulate(sc, STRATEGIES["pid+traj+ff"].replace(ff_load="measured")).metrics()
    assert meas["initial_force_fight_peak_kN"] > 2 * pred["initial_force_fight_peak_kN"]
    assert meas["time_at_limit_isv_s"] > pred["time_at_limit_isv_s"]


@pytest.mark.parametrize("name", sorted(STRATEGIES))
def test_every_strategy_runs_on_both_scenarios(name):
    load = JerkLoad(start_time=0.1, hold_time=0.05)
    for scen in ("step", "dynamic"):
        r = simulate(SCENARIOS[scen].replace(duration=0.3, load=load), STRATEGIES[name])
        m = r.metrics()
        # every run ends finite and near the command: |e| below the 30 mrad amplitude
        assert np.all(np.isfinite(r.final_state))
        assert m["tracking_error_max_after_load_mrad"] < 30.0


@pytest.mark.parametrize("name", ["pid", "intelligent", "intelligent-measured-ff"])
def test_strategy_toml_round_trip(tmp_path, name):
    st = STRATEGIES[name].replace(gains=_tiny(HAND_TUNED, 0.37))
    f = tmp_path / "s.toml"
    f.write_text(st.to_toml())
    assert load_strategy(f) == st     # every field, floats written in round-trip form


def test_scheduler_rate_1khz_matches_full_rate_scheduling():
    """1 kHz gain scheduling changes the paper's metrics by far less than 1 % (step)."""
    st = STRATEGIES["intelligent"]
    a = simulate(SCENARIOS["step"], st).metrics()
    b = simulate(SCENARIOS["step"], st.replace(schedule_rate=1e4)).metrics()
    for k in ("initial_force_fight_peak_kN", "load_force_fight_peak_kN",
              "load_max_deviation_mrad", "tracking_error_rms_before_load_mrad"):
        # the gains move on the loops' time scale (crossovers 6-20 Hz); holding them for
        # 1 ms changes each metric by ~1e-3 relative (measured 0.07 % at most): 1 % bound
        assert a[k] == pytest.approx(b[k], rel=1e-2), k
