"""The Monte Carlo study: known answer, reproducibility, resume, interruption, statistics.

Short scenarios (1 s) keep the suite fast; the known-answer case runs 15 s per run so that
the PID's slowest closed-loop mode (-0.94 rad/s) has decayed to 1e-6 of the fight.
"""

from __future__ import annotations

import csv
import json
import math
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from _interrupt import paused_command
from hasctl.cli import main
from hasctl.errors import ParameterError
from hasctl.montecarlo import monte_carlo
from hasctl.montecarlo.stats import quantile_ci, wilson
from hasctl.montecarlo.study import read_runs
from hasctl.montecarlo.uncertainty import uncertainty_from_dict
from hasctl.simulation import SCENARIOS, JerkLoad

SHORT = SCENARIOS["step"].replace(name="short", duration=1.0,
                                  load=JerkLoad(start_time=0.5, hold_time=0.2))
SMALL_UNC = {"sha": {"bulk_modulus": {"distribution": "normal", "unit": "Pa", "std": 8e7,
                                      "low": 5.6e8, "high": 1.04e9},
                     "damping": {"distribution": "uniform", "unit": "N*s/m", "low": 5e3,
                                 "high": 2e4}},
             "ema": {"connection_stiffness": {"distribution": "lognormal", "unit": "N/m",
                                              "sigma": 0.1}}}


def _rows(out):
    """runs.csv rows without the machine-dependent wall_time_s column."""
    with open(Path(out) / "runs.csv", newline="") as f:
        rows = list(csv.reader(f))
    i = rows[0].index("wall_time_s")
    return [r[:i] + r[i + 1:] for r in rows]


@pytest.mark.slow  # two studies each: 35-60 s loaded
def test_rows_do_not_depend_on_workers_or_chunks(tmp_path):
    unc = uncertainty_from_dict(SMALL_UNC)
    a = monte_carlo(12, SHORT, ("pid", "intelligent"), seed=3, uncertainty=unc,
                    out=tmp_path / "a", workers=1, chunk=5, progress=False)
    monte_carlo(12, SHORT, ("pid", "intelligent"), seed=3, uncertainty=unc,
                out=tmp_path / "b", workers=2, chunk=2, progress=False)
    ra, rb = _rows(tmp_path / "a"), _rows(tmp_path / "b")
    assert ra == rb                      # bit-identical text: repr round-trips every float
    assert len(ra) == 1 + 12 * 2
    # common random numbers: both strategies of run k saw the same sampled plant
    d = a.runs()
    for k in range(12):
        rows = [i for i, x in enumerate(d["index"]) if x == k]
        assert len(rows) == 2
        assert d["sha.bulk_modulus"][rows[0]] == d["sha.bulk_modulus"][rows[1]]
    # another seed gives another plant
    monte_carlo(2, SHORT, ("pid",), seed=4, uncertainty=unc, out=tmp_path / "c", workers=1,
                progress=False)
    assert _rows(tmp_path / "c")[1][4] != ra[1][4]
    s = a.summary()
    assert s["pid"]["load_max_deviation_mrad"]["n"] == 12
    for name in ("summary.json", "README.md", "fig_hist.png", "fig_cdf.png",
                 "fig_scatter.png"):
        assert (tmp_path / "a" / name).is_file()
    json.loads((tmp_path / "a" / "summary.json").read_text())      # strict JSON (no NaN)



def test_to_frame_one_row_per_run_and_strategy(tmp_path):
    pd = pytest.importorskip("pandas", reason="to_frame() needs pandas (the sensitivity "
                             "extra), not installed")
    unc = uncertainty_from_dict(SMALL_UNC)
    r = monte_carlo(2, SHORT, ("pid",), seed=3, uncertainty=unc, out=tmp_path / "f",
                    workers=1, linear=False, progress=False)
    df = r.to_frame()
    assert isinstance(df, pd.DataFrame) and len(df) == 2
    assert list(df.columns)[:4] == ["index", "strategy", "status", "message"]
    assert list(df["index"]) == [0, 1] and set(df["strategy"]) == {"pid"}


def test_resume_gives_identical_rows(tmp_path):
    unc = uncertainty_from_dict(SMALL_UNC)
    kw = dict(n=10, scenario=SHORT, strategies=("pid",), seed=9, uncertainty=unc, workers=1,
              chunk=3, progress=False)
    assert monte_carlo(out=tmp_path / "x", stop_after=4, **kw) is None
    st = json.loads((tmp_path / "x" / "state.json").read_text())
    assert st["done"] == 6 and not (tmp_path / "x" / "summary.json").exists()
    # a partial chunk written after the last state update (a crash between the two) is cut
    with open(tmp_path / "x" / "runs.csv", "a") as f:
        f.write("6,pid,ok,,garbage")
    with pytest.raises(ParameterError, match="holds a Monte Carlo study already"):
        monte_carlo(out=tmp_path / "x", **kw)
    r = monte_carlo(out=tmp_path / "x", resume=True, workers=2, progress=False)
    monte_carlo(out=tmp_path / "y", **kw)
    assert _rows(tmp_path / "x") == _rows(tmp_path / "y")
    assert r.summary() == json.loads((tmp_path / "y" / "summary.json").read_text())


def test_resume_of_a_complete_study_returns_at_once(tmp_path, monkeypatch):
    """Nothing is simulated, summarised or drawn again: the stored summary is returned."""
    import hasctl.montecarlo.study as study
    unc = uncertainty_from_dict(SMALL_UNC)
    monte_carlo(n=4, scenario=SHORT, strategies=("pid",), seed=9, uncertainty=unc,
                workers=1, out=tmp_path / "x", progress=False)
    files = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "x").iterdir()}

    def fail(*_a, **_k):
        raise AssertionError("a complete study was worked on again")
    monkeypatch.setattr(study, "engine_metrics", fail)
    monkeypatch.setattr(study, "_run_rows", fail)
    monkeypatch.setattr("hasctl.montecarlo.stats.summarise", fail)
    r = monte_carlo(out=tmp_path / "x", resume=True, progress=False)
    assert r is not None and r.n == 4 and r.reused
    assert r.summary() == json.loads((tmp_path / "x" / "summary.json").read_text())
    assert {p.name: p.stat().st_mtime_ns for p in (tmp_path / "x").iterdir()} == files


def test_failed_runs_are_recorded_not_dropped(tmp_path):
    # return_pressure uniform up to above the supply pressure: some samples are not a valid
    # plant (p_r must be below p_s = 20.7 MPa); they are rows with their status and message
    unc = uncertainty_from_dict({"sha": {"return_pressure": {
        "distribution": "uniform", "unit": "Pa", "low": 1e5, "high": 4e7}}})
    r = monte_carlo(8, SHORT, ("pid",), seed=1, uncertainty=unc, out=tmp_path / "f",
                    workers=1, progress=False, linear=False)
    d = r.runs()
    p_r = np.array(d["sha.return_pressure"])
    bad = p_r >= 20.7e6
    assert 0 < bad.sum() < 8           # P(bad) = (40 - 20.7) / 39.9 = 0.48 per run
    assert [s for s, b in zip(d["status"], bad, strict=True) if b] == \
        ["invalid-sample"] * int(bad.sum())
    assert all("must be below sha.supply_pressure" in m
               for m, b in zip(d["message"], bad, strict=True) if b)
    f = r.summary()["failed"]["pid"]
    assert f["count"] == bad.sum() and f["by_status"] == {"invalid-sample": int(bad.sum())}
    assert r.summary()["pid"]["load_max_deviation_mrad"]["n"] == 8 - bad.sum()


def test_sensor_offset_fight_matches_first_order_propagation(tmp_path):
    # Known answer. PID (integrating position loops, no force loop), SHA position sensor
    # biased by b from t_f: each loop drives its measured position to the command, so
    # x_s = x_ref - b, x_m = x_ref, and the spring balance of the surface gives the steady
    # fight F = -2 k_s k_ms b / (k_s + k_ms) (tests/simulation/test_faults.py). With k_s normal
    # (mean mu, std sigma) the first-order propagation is mean F(mu), std |F'(mu)| sigma,
    # F'(k_s) = -2 k_ms^2 b / (k_s + k_ms)^2.
    from hasctl.simulation.fault_spec import Fault
    from hasctl.simulation.scenarios import Command, Scenario
    b, mu, sig, k_ms, n = 1e-5, 1e8, 2e6, 1e8, 48
    sc = Scenario("bias", Command("step"), JerkLoad(enabled=False), duration=15.0,
                  fault=Fault("sha-sensor-bias", 0.5, b, monitor=False))
    unc = uncertainty_from_dict({"sha": {"connection_stiffness": {
        "distribution": "normal", "unit": "N/m", "mean": mu, "std": sig,
        "low": mu - 5 * sig, "high": mu + 5 * sig}}})
    r = monte_carlo(n, sc, ("pid",), seed=2, uncertainty=unc, out=tmp_path / "k",
                    workers=2, progress=False, linear=False)
    d = r.runs()
    f = np.array(d["final_force_fight_kN"]) * 1e3                      # [N]
    k_s = np.array(d["sha.connection_stiffness"])
    # per run: the final state is the spring balance of that run's k_s. Tolerance: the
    # transient left after 14.5 s, exp(-0.94 * 14.5) = 1.2e-6 of the 1 kN fight, x 10
    np.testing.assert_allclose(f, -2 * k_s * k_ms * b / (k_s + k_ms), rtol=1.2e-5, atol=0)
    f_mu = -2 * mu * k_ms * b / (mu + k_ms)                             # -1000 N
    d1 = -2 * k_ms ** 2 * b / (mu + k_ms) ** 2                          # -5e-6 N/(N/m)
    d2 = 4 * k_ms ** 2 * b / (mu + k_ms) ** 3                           # 5e-14 N/(N/m)^2
    s_lin = abs(d1) * sig                                               # 10 N
    # Bounds: 3 standard errors of the sample mean (s/sqrt(n)) and of the sample std
    # (s/sqrt(2(n-1)), normal data), plus the neglected second-order term of the mean,
    # F''/2 sigma^2 = 0.1 N (the truncation at 5 sigma changes sigma by 1e-5 relative)
    assert abs(f.mean() - f_mu) <= 3 * s_lin / math.sqrt(n) + 0.5 * d2 * sig ** 2
    assert abs(f.std(ddof=1) - s_lin) <= 3 * s_lin / math.sqrt(2 * (n - 1)) + 0.01 * s_lin
    s = r.summary()["pid"]["final_force_fight_kN"]
    assert s["mean"]["value"] * 1e3 == pytest.approx(f.mean(), rel=1e-12)   # same numbers
    lo, hi = s["mean"]["ci"]
    assert lo * 1e3 <= f_mu <= hi * 1e3   # the true mean inside the bootstrap interval


def test_statistics_against_hand_values():
    # Wilson with k = 0: upper end z^2 / (n + z^2) (closed form), n = 40 -> 0.08762
    z = 1.959963984540054
    assert wilson(0, 40)[1] == pytest.approx(z * z / (40 + z * z), rel=1e-12)
    assert wilson(0, 40)[0] == 0.0
    # k = n/2: symmetric about 1/2
    lo, hi = wilson(50, 100)
    assert lo + hi == pytest.approx(1.0, rel=1e-12)
    # median of n = 20: the classical distribution-free 95 % interval is (x_(6), x_(15))
    x = np.arange(1.0, 21.0)
    v, ci = quantile_ci(x, 0.5)
    assert v == 10.5 and ci == [6.0, 15.0]
    # p99 of n = 20: no upper order statistic bounds it
    assert quantile_ci(x, 0.99)[1][1] is None


def _cli(argv, cwd):
    old = os.getcwd()
    os.chdir(cwd)
    try:
        return main(argv)
    finally:
        os.chdir(old)


def test_cli_and_reproduce_a_run_bit_for_bit(tmp_path, capsys):
    (tmp_path / "short.toml").write_text(SHORT.to_toml())
    from hasctl._toml import dumps
    (tmp_path / "u.toml").write_text(dumps(SMALL_UNC))
    assert _cli(["montecarlo", "--n", "6", "--scenario", "short.toml", "--strategy",
                 "pid,classical", "--seed", "4", "--workers", "1", "--uncertainty", "u.toml",
                 "--noise", "typical", "--out", "mc"], tmp_path) == 0
    out = capsys.readouterr().out
    assert "6 runs x 2 strategies" in out and "P(GM < 6 dB)" in out
    d = read_runs(tmp_path / "mc")
    k = 3
    row = [i for i, (x, s) in enumerate(zip(d["index"], d["strategy"], strict=True))
           if x == k and s == "classical"][0]
    assert _cli(["simulate", "--from-montecarlo", "mc", "--run", str(k), "--strategy",
                 "classical", "--json"], tmp_path) == 0
    met = json.loads(capsys.readouterr().out)["metrics"]
    for m, v in met.items():
        if m in d and v is not None:
            assert d[m][row] == v or (math.isnan(d[m][row]) and math.isnan(v)), m  # exact
    assert _cli(["montecarlo", "--resume", "--out", "mc", "--seed", "1"], tmp_path) == 2
    assert "drop --seed" in capsys.readouterr().err
    assert _cli(["simulate", "--from-montecarlo", "mc", "--run", "6", "--strategy", "pid"],
                tmp_path) == 2
    assert "allowed an integer in [0, 5]" in capsys.readouterr().err


@pytest.mark.slow  # two studies each: 35-60 s loaded
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_then_resume_equals_uninterrupted(tmp_path, sig, code):
    (tmp_path / "short.toml").write_text(SHORT.to_toml())
    out = tmp_path / "mc"
    # the study pauses once at least 10 runs are written and says so (a marker file):
    # the signal then arrives mid-study, however loaded the machine (tests/_interrupt)
    argv = ["montecarlo", "--n", "300", "--scenario", str(tmp_path / "short.toml"),
            "--strategy", "pid", "--no-linear", "--workers", "1", "--chunk", "2",
            "--seed", "5", "--out", str(out)]
    with paused_command(argv, "montecarlo.rows:10", tmp_path / "paused") as proc:
        proc.send_signal(sig)
        _o, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    st = json.loads((out / "state.json").read_text())
    assert 10 <= st["done"] < 300                          # really stopped mid-way
    assert not (out / "summary.json").exists() and not (out / ".hasctl.lock").exists()
    assert _cli(["montecarlo", "--resume", "--out", str(out), "--workers", "2"],
                tmp_path) == 0
    unc = None
    from hasctl.montecarlo.study import load_study
    spec, _n, _s = load_study(out)
    unc = spec.uncertainty
    monte_carlo(300, SHORT, ("pid",), seed=5, uncertainty=unc, out=tmp_path / "ref",
                workers=2, linear=False, progress=False)
    assert _rows(out) == _rows(tmp_path / "ref")
