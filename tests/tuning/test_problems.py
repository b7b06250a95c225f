"""The fair-comparison tuning protocol (hasctl.tuning): two-scenario cost, robustness
constraint, omega_tr bound, stored trajectory parameters, checkpoint fingerprint, and a tiny
classical tuning run."""

from __future__ import annotations

import dataclasses
import json

import control
import numpy as np
import pytest

from hasctl.analysis.interconnect import broken_loop
from hasctl.analysis.requirements import Requirements
from hasctl.analysis.trajectory_bound import omega_tr_bound
from hasctl.cli import main
from hasctl.controllers import HAND_TUNED, STRATEGIES, get_strategy
from hasctl.controllers.design import DesignModel
from hasctl.controllers.tuned import (
    data_path,
    read_strategy_tuning,
    read_tuned_gains,
    tuned_pid_gains,
)
from hasctl.errors import ParameterError
from hasctl.parameters import TABLE5
from hasctl.plant import Plant
from hasctl.provenance import digest
from hasctl.simulation import SCENARIOS, simulate
from hasctl.tuning import pso_minimize
from hasctl.tuning.cost import COST_DEFINITION, protocol_cost_definition
from hasctl.tuning.problems import (
    PID_SPACE,
    classical_problem,
    classical_strategy,
    intelligent_problem,
    pid_strategy,
    robust_feasible,
    trajectory_space,
)
from hasctl.tuning.run import evaluate_protocol_cost, tune
from hasctl.tuning.settings import (
    DEFAULT_SETTINGS,
    SCENARIO_WEIGHTS,
    TUNE_DYNAMIC,
    TUNE_SCENARIO,
    TUNE_SCENARIOS,
    TuneSettings,
)
from hasctl.tuning.store import write_strategy_tuning

LIN = Plant(TABLE5).linear()


def _short(sc, name):
    """A 0.5-s cut of a tuning scenario, its jerk load at 0.3 s for 0.1 s (fast tests)."""
    return sc.replace(name=name, duration=0.5, load=dataclasses.replace(
        sc.load, start_time=0.3, hold_time=0.1))


STEP = _short(TUNE_SCENARIO, "short-step")
DYN = _short(TUNE_DYNAMIC, "short-dynamic")
SMALL = TuneSettings(n_particles=2, max_iter=2, seed=7)


def _independent_cost(strategy, weight, scenario):
    """The documented single-scenario cost from one plain simulate() run, numpy trapezoid."""
    r = simulate(scenario, strategy)
    rc = r.params.surface.radius
    t = r.t
    e = 1e3 * np.abs(r.raw("x_r") - r.raw("x_c")) / rc  # [mrad]
    f = np.abs(r.raw("F_s") - r.raw("F_m")) / 1e3  # [kN]
    itae = np.sum(0.5 * ((t * e)[1:] + (t * e)[:-1]) * np.diff(t))
    iaf = np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t))
    return itae + weight * iaf


def _scaled_ema(gains, factor):
    e = gains.ema
    return dataclasses.replace(gains, ema=dataclasses.replace(
        e, kp=e.kp * factor, ki=e.ki * factor, kd=e.kd * factor))


def _ema_margins_by_control(gains):
    """GM [dB], PM [deg] of the EMA loop (SHA closed) by python-control on a fine FRD."""
    sys = broken_loop(Plant(TABLE5), gains, "ema")
    L = sys[sys.output_labels.index("L"), 0]
    w = np.logspace(-1, 5, 20000)
    fr = control.frequency_response(L, w)
    # .complex in python-control 0.10.2 (.response, its deprecated name, in 0.10.1)
    resp = np.squeeze(fr.complex if hasattr(fr, "complex") else fr.response)
    gm, pm, _wg, _wp = control.margin(control.frd(resp, w))
    return 20 * np.log10(gm), pm


def test_protocol_scenarios_are_the_two_report_scenarios_cut_at_4_s():
    for sc, name in zip(TUNE_SCENARIOS, ("step", "dynamic"), strict=True):
        ref = SCENARIOS[name].to_dict()
        got = sc.to_dict()
        assert got.pop("duration") == 4.0 and got.pop("name") == f"tune-{name}"
        ref.pop("duration"), ref.pop("name")
        # the same command and jerk load as the report's scenario, only cut at 4 s
        assert got == ref
    assert SCENARIO_WEIGHTS == (1.0, 1.0)
    text = protocol_cost_definition([s.name for s in TUNE_SCENARIOS], SCENARIO_WEIGHTS)
    assert "tune-step (c = 1)" in text and "tune-dynamic (c = 1)" in text


@pytest.mark.parametrize("cw", [(1.0, 1.0), (2.0, 0.5)])
def test_two_scenario_cost_is_the_sum_of_independent_single_scenario_costs(cw):
    st = get_strategy("classical")
    got = evaluate_protocol_cost([st], 1.0, (STEP, DYN), cw)[0]
    a, b = _independent_cost(st, 1.0, STEP), _independent_cost(st, 1.0, DYN)
    # rtol 1e-9: the same deterministic runs, only the summation order differs
    assert got["cost"] == pytest.approx(cw[0] * a + cw[1] * b, rel=1e-9)
    assert got["scenarios"]["short-step"]["cost"] == pytest.approx(a, rel=1e-9)
    assert got["scenarios"]["short-dynamic"]["cost"] == pytest.approx(b, rel=1e-9)
    assert a > 0 and b > 0 and got["failed"] is None


def test_a_candidate_below_the_margins_is_infeasible():
    # the step-only PID set (13.4 dB / 64 deg), so that the hand numbers below stay fixed
    # when the fair defaults are regenerated
    g = read_tuned_gains(data_path("pid", protocol="step-only"))[0]
    gm, pm = _ema_margins_by_control(g)
    # the stored PID meets 6 dB / 45 deg (13.4 dB, 64 deg by python-control)
    assert gm >= 6.0 and pm >= 45.0
    assert robust_feasible(pid_strategy(g), LIN, TABLE5)
    assert robust_feasible(classical_strategy(g, 15.0, 1.0), LIN, TABLE5)
    for factor in (2.5, 10.0):
        hot = _scaled_ema(g, factor)
        gm, pm = _ema_margins_by_control(hot)
        # x2.5: stable but 5.5 dB / 35 deg; x10: -6.6 dB (unstable) by python-control
        assert gm < 6.0 and pm < 45.0
        assert not robust_feasible(pid_strategy(hot), LIN, TABLE5)
        assert not robust_feasible(classical_strategy(hot, 15.0, 1.0), LIN, TABLE5)
    # the requirement is configurable: x2.5 (5.5 dB, 35 deg) meets 5 dB / 30 deg
    loose = Requirements(gain_margin_db=5.0, phase_margin_deg=30.0)
    assert robust_feasible(pid_strategy(_scaled_ema(g, 2.5)), LIN, TABLE5, loose)


def test_problem_feasible_rejects_a_point_of_the_box_below_the_margins():
    prob = classical_problem(LIN)
    k = PID_SPACE.dim
    hot = _scaled_ema(HAND_TUNED, 5.0)  # the upper corner of the EMA box
    x = np.r_[PID_SPACE.from_gains(hot), np.log10(10.0), 1.0]
    gm, pm = _ema_margins_by_control(hot)
    assert gm < 6.0 or pm < 45.0  # by python-control
    assert prob.feasible(x) is False
    x_ok = np.r_[PID_SPACE.from_gains(HAND_TUNED), np.log10(10.0), 1.0]
    assert prob.feasible(x_ok) is True
    assert prob.build(x_ok).gains.ema.kp == pytest.approx(HAND_TUNED.ema.kp, rel=1e-12)
    assert prob.space.dim == k + 2


def test_omega_tr_bounds_come_from_the_trajectory_bound():
    ref = omega_tr_bound(DesignModel(TABLE5), HAND_TUNED, SCENARIOS["step"], 0.7)
    for prob in (classical_problem(LIN), intelligent_problem(LIN, tuned_pid_gains())):
        sp = prob.space
        i, j = sp.names.index("omega_tr"), sp.names.index("zeta_tr")
        assert sp.lower[i] == 5.0 and sp.upper[i] == ref["omega_max_rad_s"]
        assert (sp.lower[j], sp.upper[j]) == (0.7, 1.3)
    # 22.3 rad/s for Table 5 (the feed-forward's current limit); 1e-3: the bisection's rtol
    assert ref["omega_max_rad_s"] == pytest.approx(22.3, rel=2e-3)
    # computed from the design model, not hard-coded: half the valve current lowers it
    weak = TABLE5.replace(sha__max_current=0.5 * TABLE5.sha.max_current)
    lin = Plant(weak).linear()
    sp = classical_problem(lin, weak).space
    ref_weak = omega_tr_bound(DesignModel(weak), HAND_TUNED, SCENARIOS["step"], 0.7)
    assert sp.upper[sp.names.index("omega_tr")] == ref_weak["omega_max_rad_s"]
    assert ref_weak["omega_max_rad_s"] < ref["omega_max_rad_s"]
    with pytest.raises(ParameterError, match=r"omega_tr upper bound = 4 rad/s.*allowed > 5"):
        trajectory_space(4.0)


@pytest.mark.parametrize("base", ["pid+traj+ff", "intelligent"])
def test_stored_file_round_trips_omega_and_zeta_exactly(tmp_path, base):
    res = pso_minimize(lambda X: np.sum((X - 0.25) ** 2, axis=1), [[-1.0, 1.0], [0.0, 2.0]],
                       seed=3, max_iter=2, n_particles=4)
    st = STRATEGIES["classical" if base != "intelligent" else "intelligent"]
    st = st.replace(trajectory_params=dataclasses.replace(
        st.trajectory_params, omega=17.123456789012345, zeta=0.8765432109876543))
    meta = {"cost_definition": "J", "command": "hasctl tune", "scenario": "s", "notes": "n",
            "parameter_names": ["a", "b"], "omega_tr_rad_s": st.trajectory_params.omega,
            "zeta_tr": st.trajectory_params.zeta,
            "robustness": {"sha": {"gain_margin_db": None, "phase_margin_deg": 50.0}}}
    p = write_strategy_tuning(tmp_path / "t.toml", st, res, meta, [0.1, 0.2], base=base)
    back, tun = read_strategy_tuning(p)
    # exact: TOML floats are written with repr precision
    assert back.trajectory_params == st.trajectory_params
    assert tun["omega_tr_rad_s"] == 17.123456789012345 and tun["zeta_tr"] == 0.8765432109876543
    assert tun["robustness"]["sha"]["gain_margin_db"] == "inf"  # no crossover: stored "inf"
    assert back.components == st.components and back.gains.to_dict()["sha"] == \
        st.gains.to_dict()["sha"]
    with pytest.raises(ParameterError, match="base = 'pid'; allowed: intelligent, pid"):
        write_strategy_tuning(tmp_path / "u.toml", st, res, meta, [0.1, 0.2], base="pid")


def test_step_only_files_and_names():
    for side in ("pid", "intelligent"):
        a, b = data_path(side), data_path(side, protocol="step-only")
        assert b.name.endswith("_step_only.toml") and b.is_file()
        # the step-only files are the previous protocol's (one scenario), the defaults
        # the fair one's (two)
        assert "scenario = \"tune-step\"" in b.read_text(encoding="utf-8")
        assert "scenario = \"tune-step + tune-dynamic\"" in a.read_text(encoding="utf-8")
    g, _ = read_tuned_gains(data_path("pid", protocol="step-only"))
    assert STRATEGIES["pid-step-only"].gains.to_dict()["sha"] == g.to_dict()["sha"]
    cs = STRATEGIES["classical-step-only"]
    assert cs.components == ("traj", "ff") and cs.gains.to_dict()["ema"] == g.to_dict()["ema"]
    assert STRATEGIES["intelligent-step-only"].components == ("traj", "ff", "fuzzy", "force")
    # until the fair run writes classical_tuning.toml, classical = today's pid+traj+ff
    if not data_path("classical").is_file():
        assert STRATEGIES["classical"].replace(name="x") == \
            STRATEGIES["pid+traj+ff"].replace(name="x")
    with pytest.raises(ParameterError, match="tuning protocol 'fiar'.*fair"):
        data_path("pid", protocol="fiar")


def test_checkpoint_is_refused_when_the_cost_definition_changed(tmp_path):
    ck = tmp_path / "ck.json"
    kw = dict(settings=SMALL, out=False, workers=1, checkpoint=ck, scenario=(STEP, DYN))
    ref = tune("pid", **kw)["result"]
    # control: the same problem resumes (from the finished state) to the same optimum
    again = tune("pid", resume=True, **kw)["result"]
    assert np.array_equal(again.x_best, ref.x_best)
    with pytest.raises(ParameterError, match="problem.cost_definition"):
        tune("pid", resume=True, scenario_weights=(1.0, 2.0), **kw)
    # a checkpoint of the old single-scenario cost (its cost_definition digest) is refused
    doc = json.loads(ck.read_text())
    doc["settings"]["problem"]["cost_definition"] = digest(COST_DEFINITION)
    ck.write_text(json.dumps(doc))
    with pytest.raises(ParameterError, match="problem.cost_definition"):
        tune("pid", resume=True, **kw)
    assert digest(COST_DEFINITION) != digest(protocol_cost_definition(
        [s.name for s in TUNE_SCENARIOS], SCENARIO_WEIGHTS))


def test_tiny_classical_tuning_run(tmp_path):
    out = tmp_path / "classical_tuning.toml"
    r = tune("classical", settings=SMALL, out=out, workers=1, scenario=(STEP, DYN))
    res, best = r["result"], r["strategy"]
    assert res.n_evaluations + res.n_rejected == SMALL.n_particles * (res.n_iter + 1)
    back, meta = read_strategy_tuning(out)
    assert back.trajectory_params == best.trajectory_params
    assert back.components == ("traj", "ff") and back.gains.sha == best.gains.sha
    assert 5.0 <= meta["omega_tr_rad_s"] <= 22.4 and 0.7 <= meta["zeta_tr"] <= 1.3
    assert meta["robustness"]["meets_requirement"] is True
    assert meta["robustness"]["n_gain_sets"] == 1
    # the stored cost is the sum of the two independently computed scenario costs
    # (rtol 1e-9: same runs, other summation order)
    indep = _independent_cost(back, 1.0, STEP) + _independent_cost(back, 1.0, DYN)
    assert meta["cost"] == pytest.approx(indep, rel=1e-9)
    assert meta["command"] == "hasctl tune --strategy classical --particles 2 --iterations 2 " \
                              "--seed 7"
    assert "short-step (c = 1), short-dynamic (c = 1)" in meta["cost_definition"]


def test_cli_tune_classical_quick(tmp_path, capsys):
    out = tmp_path / "c.toml"
    assert main(["tune", "--strategy", "classical", "--quick", "--workers", "1",
                 "--out", str(out)]) == 0
    assert "classical" in capsys.readouterr().out
    st, meta = read_strategy_tuning(out)
    assert st.trajectory and meta["scenario"] == "tune-step + tune-dynamic"


def test_bad_settings_are_one_line_parameter_errors():
    with pytest.raises(ParameterError, match=r"gain_margin_db.*= -1.*dB"):
        TuneSettings(gain_margin_db=-1.0)
    with pytest.raises(ParameterError, match=r"scenario weight of b = -1"):
        protocol_cost_definition(["a", "b"], [1.0, -1.0])
    with pytest.raises(ParameterError, match="2 scenario names and 1 scenario weights"):
        protocol_cost_definition(["a", "b"], [1.0])
    assert DEFAULT_SETTINGS.requirements.gain_margin_db == 6.0
    assert DEFAULT_SETTINGS.requirements.phase_margin_deg == 45.0


def test_step_only_protocol_keeps_the_old_problems():
    # the protocol of the *_step_only.toml files: no trajectory variables, stability only
    from hasctl.tuning.problems import INTELLIGENT_SPACE, make_problem
    p = make_problem("pid", LIN, protocol="step-only")
    assert p.space == PID_SPACE and "stability" in p.constraint
    i = make_problem("intelligent", LIN, pid_gains=tuned_pid_gains(), protocol="step-only")
    assert i.space == INTELLIGENT_SPACE
    # x5 on the hand-tuned EMA: stable (step-only feasible) but below 6 dB / 45 deg
    hot = _scaled_ema(HAND_TUNED, 5.0)
    x = PID_SPACE.from_gains(hot)
    assert p.feasible(x) and not make_problem("pid", LIN).feasible(x)
    with pytest.raises(ParameterError, match="classical was not tuned by the step-only"):
        make_problem("classical", LIN, protocol="step-only")
    r = tune("pid", settings=SMALL, out=False, workers=1, scenario=STEP, protocol="step-only")
    assert r["result"].feasible and not r["strategy"].trajectory


def test_intelligent_without_a_feasible_candidate_says_so():
    # every force-loop strategy fails is_robust today (force-PID integrator eigenvalues at
    # 0; docs/tuning.md "Open"): the run must end with a clear error, not store anything
    from hasctl.errors import SimulationError
    with pytest.raises(SimulationError, match="no feasible candidate.*rejected by the "
                                              "constraint 'is_robust"):
        tune("intelligent", settings=SMALL, out=False, workers=1, scenario=(STEP, DYN))
