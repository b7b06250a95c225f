"""The divergence envelope (issue 11, item 1): a run that leaves the plant's physical
envelope stops with a SimulationError naming the time, the state and the bound, and
nothing of it reaches a metric, a CSV or a tuning cost.

The bounds are checked by hand from Table 5; the crossing time is checked against the
run itself (a run that ends one sample before the reported crossing is within the
envelope at its last sample, and the state named is past its bound one sample later);
the physical runs stay far inside (the golden master is unchanged by the check).
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from hasctl import SimulationError
from hasctl.cli import main
from hasctl.controllers import STRATEGIES
from hasctl.parameters import TABLE5
from hasctl.plant.layout import STATE_NAMES
from hasctl.plant.options import PlantOptions
from hasctl.simulation import SCENARIOS, simulate
from hasctl.simulation.divergence import divergence_bounds
from hasctl.simulation.scenarios import JerkLoad

from .conftest import TRIED

NO_LIMITS = PlantOptions(limits=False)
# SHA integral gain 1e7 A/(m s): the discrete-time frozen loop at 10 kHz has a pole at
# 175.8 +- 1592j rad/s
# (tests/reliability/test_campaign_defects.py checks it against python-control)
UNSTABLE = STRATEGIES["pid"].replace(gains=dataclasses.replace(
    STRATEGIES["pid"].gains, sha=dataclasses.replace(STRATEGIES["pid"].gains.sha, ki=1e7)))
SHORT = dataclasses.replace(SCENARIOS["step"], duration=0.5, load=JerkLoad(enabled=False))
MSG = re.compile(r"simulation diverged: (\w+) = (\S+) \S+ at t = (\S+) s is outside the "
                 r"physical envelope \|\w+\| <= (\S+) ")


def test_bounds_by_hand_for_table5():
    b = dict(zip(STATE_NAMES, divergence_bounds(TABLE5, PlantOptions()), strict=True))
    s, e = TABLE5.sha, TABLE5.ema
    travel = math.pi * 0.1                                   # half a turn at r_c = 0.1 m
    v_sha = 2.7 * 7.6e-5 / 0.0011                            # k_sq x_sv,max / A_j
    v_ema = 270.0 / (0.161 * 1256.0 * 0.9)                   # u_max / (k_e N eta): paper's
    assert v_ema > v_sha                                     # efficiency placement
    expected = {"x_s": travel, "x_m": travel, "x_c": travel, "v_s": 100 * v_ema,
                "v_m": 100 * v_ema, "v_c": 100 * v_ema, "p_f": 10 * 20.7e6,
                "i_m": 100 * 40.0}
    assert (s.max_spool_stroke, e.max_voltage, e.max_current) == (7.6e-5, 270.0, 40.0)
    for name, value in expected.items():
        # the same few products and quotients in another order: a few ulp
        assert b[name] == pytest.approx(value, rel=1e-14), name
    TRIED["reliability II classes (unstable run)"] += 1


def _crossing(strategy, scenario, options):
    with pytest.raises(SimulationError) as info:
        simulate(scenario, strategy, options=options, log_every=0)
    msg = str(info.value)
    assert "\n" not in msg
    m = MSG.search(msg)
    assert m, msg
    return m.group(1), float(m.group(2)), float(m.group(3)), float(m.group(4)), msg


def test_unstable_loop_without_limits_stops_at_the_envelope_while_finite():
    name, value, t, bound, msg = _crossing(UNSTABLE, SHORT, NO_LIMITS)
    assert abs(value) > bound and math.isfinite(value)
    assert "strategy 'pid'" in msg and "scenario 'step'" in msg
    dt = SHORT.dt
    k = round(t / dt)                   # the state after sample k-1 is at time k dt
    before = simulate(dataclasses.replace(SHORT, duration=(k - 1) * dt), UNSTABLE,
                      options=NO_LIMITS)
    bounds = before.job.bounds
    x_all = np.array([before.raw(s) for s in STATE_NAMES]).T
    # every logged sample and the final state (at (k-1) dt) lie within the envelope
    assert np.all(np.abs(x_all) <= bounds) and np.all(np.abs(before.final_state) <= bounds)
    i = STATE_NAMES.index(name)
    # the state named is past its bound at the reported time (4 printed digits: 1e-3)
    assert bound == pytest.approx(bounds[i], rel=1e-3) and abs(value) > bounds[i]
    assert abs(before.final_state[i]) <= bounds[i] < abs(value)
    TRIED["reliability II classes (unstable run)"] += 1


def test_forced_cli_run_exits_2_naming_state_time_and_bound(tmp_path, capsys):
    (tmp_path / "u.toml").write_text('base = "pid"\n[gains.sha]\nki = 1e7\n',
                                     encoding="utf-8")
    # 2 s without load: before the envelope this loop stayed finite to the end and
    # printed metrics of order 1e50 with exit 0 (at 8a62431)
    (tmp_path / "sc.toml").write_text('name = "short"\nduration = 2.0\n[command]\n'
                                      'kind = "step"\n[load]\nenabled = false\n',
                                      encoding="utf-8")
    (tmp_path / "run.toml").write_text('scenario = "sc.toml"\nstrategy = "u.toml"\n'
                                       '[options]\nlimits = false\n', encoding="utf-8")
    out_dir = tmp_path / "out"
    try:
        rc = main(["simulate", "--config", str(tmp_path / "run.toml"), "--force",
                   "--out", str(out_dir)])
    except SystemExit as exc:
        rc = exc.code
    cap = capsys.readouterr()
    assert rc == 2
    lines = cap.err.strip().splitlines()
    # --force: the pre-check's one-line warning, then the envelope's one-line error
    assert len(lines) == 2 and "Traceback" not in cap.err, lines
    assert "warning: linear pre-check" in lines[0] and "unstable" in lines[0]
    assert MSG.search(lines[1]), lines[1]
    assert cap.out.strip() == "" or "metrics" not in cap.out.lower()
    # no metric, CSV or figure written
    assert not out_dir.exists() or not any(p.suffix in (".json", ".csv", ".png", ".md")
                                           for p in out_dir.rglob("*"))
    TRIED["reliability II classes (unstable run)"] += 1


def _cost(result):
    from hasctl.tuning.run import cost_terms
    return cost_terms(result, 1.0)


def test_diverged_candidate_costs_infinity_in_tuning():
    from hasctl.simulation.batch import simulate_many
    jobs = [(SHORT, st, TABLE5, NO_LIMITS) for st in (UNSTABLE, STRATEGIES["pid"])]
    out = simulate_many(jobs, workers=1, errors="return", reduce=_cost)
    bad, good = out
    assert isinstance(bad, SimulationError) or math.isinf(bad["cost"])
    if not isinstance(bad, SimulationError):
        assert "physical envelope" in bad["failed"]
    assert math.isfinite(good["cost"])
    TRIED["reliability II classes (unstable run)"] += 1


@pytest.mark.parametrize("strategy", ["pid", "intelligent", "pid+traj+ff"])
def test_physical_runs_stay_far_inside(strategy):
    """The check cannot touch a physical run: < 5 % of every bound (the largest, p_f,
    peaks near 2 % in the built-in scenarios)."""
    for sc in ("step", "dynamic", "multisine"):
        r = simulate(SCENARIOS[sc], STRATEGIES[strategy])
        x_all = np.array([r.raw(s) for s in STATE_NAMES]).T
        assert np.max(np.abs(x_all) / r.job.bounds) < 0.05, (strategy, sc)
    TRIED["reliability II classes (unstable run)"] += 1
