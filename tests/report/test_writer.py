"""`hasctl report --quick`: every file and key, numbers traceable to plain runs, atomicity."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hasctl.cli import main
from hasctl.report import writer
from hasctl.simulation import simulate
from hasctl.study import SIX_METRICS, comparison_scenarios
from hasctl.tuning import tuned_intelligent, tuned_pid_gains

ROOT = Path(__file__).resolve().parents[2]
FILES = ("README.md", "frequency_response.md", "time_domain.md", "faults.md", "results.json",
         "manifest.json")


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "reports"
    assert main(["report", "--quick", "--montecarlo", "--out", str(out)]) == 0
    return out


@pytest.mark.slow  # the quick report (module fixture): ~115 s loaded
def test_quick_report_files_and_keys(quick_report):
    out = quick_report
    for f in FILES:
        assert (out / f).is_file(), f
    res = json.loads((out / "results.json").read_text())
    for sc in ("step", "dynamic"):
        for st in ("pid", "intelligent"):
            for k in SIX_METRICS:
                assert isinstance(res["time_domain"][sc][st][k], float), (sc, st, k)
    for loop in ("sha", "ema"):
        assert "gain_margin_db" in res["loops"][loop]
    # the PID baseline is the stored PSO-tuned set, in the linear and the time-domain parts
    assert res["gains"]["sha"] == tuned_pid_gains().to_dict()["sha"]
    assert res["loops"]["sha"]["kp"] == tuned_pid_gains().sha.kp
    md = (out / "time_domain.md").read_text() + (out / "README.md").read_text()
    pngs = sorted(p.name for p in out.glob("*.png"))
    for n in range(6, 12):
        assert any(p.startswith(f"fig{n:02d}_") for p in pngs), n
    for name in res["figures_time_domain"].values():
        assert f"({name})" in md and (out / name).stat().st_size > 1000
    man = json.loads((out / "manifest.json").read_text())
    for k in ("hasctl_version", "dependencies", "git_revision", "parameters", "scenarios",
              "strategies", "gains", "seeds"):
        assert k in man
    assert man["dependencies"]["numpy"] == np.__version__
    assert not any(p.name.startswith(".") for p in out.parent.iterdir())  # no temp left


@pytest.mark.slow  # the quick report (module fixture): ~115 s loaded
def test_numbers_trace_to_plain_runs(quick_report):
    res = json.loads((quick_report / "results.json").read_text())
    sc = comparison_scenarios(quick=True)["step"]
    strat = tuned_intelligent()
    r = simulate(sc, strat)
    t_on = sc.load.start_time
    before = r.t < t_on
    fight = (r.raw("F_s") - r.raw("F_m"))[before] / 1e3
    # the same deterministic run; max |F_fight| before the load computed here with numpy
    assert res["time_domain"]["step"]["intelligent"]["initial_force_fight_peak_kN"] == \
        pytest.approx(np.max(np.abs(fight)), rel=1e-12)
    for c in res["claims"]:
        a = res["time_domain"][c["scenario"]]["pid"][c["metric"]]
        b = res["time_domain"][c["scenario"]]["intelligent"][c["metric"]]
        assert c["holds"] == (b < a)
        assert f"| {'**yes**' if c['holds'] else '**no**'} |" in \
            (quick_report / "README.md").read_text()
    # the paper's printed numbers (Section 5.1) appear beside ours
    first = res["claims"][0]
    assert (first["paper_pid"], first["paper_intelligent"]) == (16.3, 3.7)


@pytest.mark.slow  # the quick report (module fixture): ~115 s loaded
def test_fair_comparison_keys(quick_report):
    """The keys issue 12 fixes (results.json), each a number where it is one."""
    from hasctl.analysis.mismatch import CASE_NAMES
    res = json.loads((quick_report / "results.json").read_text())
    fair = ("pid", "classical", "intelligent")
    metrics = SIX_METRICS + ("load_induced_deviation_mrad",
                             "load_induced_force_fight_peak_kN")
    for sc in ("step", "dynamic"):
        for st in fair:
            for k in metrics:
                assert isinstance(res["time_domain"][sc][st][k], float), (sc, st, k)
            assert isinstance(res["noise"][st][sc]["load_induced_deviation_mrad"], float)
            for case in CASE_NAMES:
                row = res["mismatch"][case][st][sc]
                assert row["status"] == "ok", (case, st, sc, row)
                assert isinstance(row["initial_force_fight_peak_kN"], float)
    assert set(res["mismatch"]) == set(CASE_NAMES)
    for st in fair:
        for loop in ("sha", "ema"):
            r = res["robustness"][st][loop]
            for k in ("gain_margin_db", "phase_margin_deg", "sensitivity_peak"):
                assert r[k] is None or isinstance(r[k], float), (st, loop, k)
    for st in ("classical", "intelligent"):
        assert 5.0 <= res["tuning"][st]["omega_tr"] <= 22.4      # the omega_tr bound
        assert 0.7 <= res["tuning"][st]["zeta_tr"] <= 1.3
    assert "omega_tr" not in res["tuning"]["pid"]
    assert set(res["verdicts"]) == {"classical", "intelligent", "intelligent_vs_classical"}
    assert isinstance(res["out_of_sample"]["intelligent"]["multisine"]["itae_mrad_s2"], float)
    md = (quick_report / "time_domain.md").read_text()
    assert "at the command's start, not steady tracking" in md   # the dynamic pre-load label
    for heading in ("## Protocol", "## Headline: three strategies", "re-judged",
                    "## Per-component contributions", "## Imperfect models",
                    "## Noisy sensors", "## Out of sample", "step-only"):
        assert heading in md, heading


@pytest.mark.slow  # the quick report (module fixture): ~115 s loaded
def test_fair_numbers_trace_to_plain_runs(quick_report):
    """An induced metric and a noise figure of the report recomputed from plain runs."""
    from hasctl.analysis.load_rejection import induced_metrics, unloaded_scenario
    from hasctl.controllers import get_strategy
    from hasctl.plant.sensor_model import SensorModel
    res = json.loads((quick_report / "results.json").read_text())
    sc = comparison_scenarios(quick=True)["dynamic"]
    st = get_strategy("classical")
    m = induced_metrics(simulate(sc, st), simulate(unloaded_scenario(sc), st))
    # the same deterministic runs, in this process instead of the report's workers
    assert res["time_domain"]["dynamic"]["classical"]["load_induced_deviation_mrad"] == \
        pytest.approx(m["load_induced_deviation_mrad"], rel=1e-12)
    noisy = sc.replace(sensors=SensorModel.typical(1576))
    r = simulate(noisy, get_strategy("intelligent"), log_every=0)
    assert res["noise"]["intelligent"]["dynamic"]["force_fight_rms_kN"] == pytest.approx(
        r.metrics()["force_fight_rms_kN"], rel=1e-12)


@pytest.mark.slow  # the quick report (module fixture): ~115 s loaded
def test_fault_section(quick_report):
    """The fault section (issue 13): every kind x strategy x monitored/unmonitored with
    every metric; one figure per fault in faults.md; a row traced to a plain paired run."""
    from hasctl.analysis.fault_metrics import FAULT_METRICS, fault_metrics, run_fault_pair
    from hasctl.controllers import get_strategy
    from hasctl.plant import PlantOptions
    from hasctl.simulation.fault_spec import FAULT_KINDS
    from hasctl.study.faults import fault_scenario
    res = json.loads((quick_report / "results.json").read_text())
    md = (quick_report / "faults.md").read_text()
    assert set(res["faults"]) == set(FAULT_KINDS)
    for kind in FAULT_KINDS:
        for st in ("pid", "classical", "intelligent"):
            for case in ("monitored", "unmonitored"):
                row = res["faults"][kind][st][case]
                assert row["status"] in ("ok", "simulation-error"), (kind, st, case)
                if row["status"] == "ok":
                    assert set(FAULT_METRICS) <= set(row), (kind, st, case)
                    assert row["events"]["monitored"] is (case == "monitored")
                else:
                    assert "outside the physical envelope" in row["error"] or \
                        "diverged" in row["error"]
        name = res["figures_faults"][kind]
        assert f"({name})" in md and (quick_report / name).stat().st_size > 1000
        assert f"## {kind}" in md
    assert "## What the results mean" in md and "[faults.md](faults.md)" in \
        (quick_report / "README.md").read_text()
    for size in ("offset_0.5mm", "offset_0.1mm"):
        for kind in ("sha-sensor-bias", "ema-sensor-bias"):
            assert isinstance(res["fault_force_loop"][size][kind]["reduced"], bool)
    # one monitored row recomputed from a plain paired run (the same deterministic runs)
    sc = fault_scenario("ema-jam", True, quick=True)
    a, b = run_fault_pair(sc, get_strategy("intelligent"), options=PlantOptions(
        valve_law="orifice"))
    m = fault_metrics(a, b)
    row = res["faults"]["ema-jam"]["intelligent"]["monitored"]
    assert row["fault_transient_deviation_mrad"] == pytest.approx(
        m["fault_transient_deviation_mrad"], rel=1e-12)
    assert row["events"] == a.events


@pytest.mark.slow  # the quick report (module fixture): ~115 s loaded
def test_montecarlo_section(quick_report):
    """``hasctl report --montecarlo`` (issue 14): the study's folder inside the report, its
    summary in results.json identical to montecarlo/summary.json, every strategy there."""
    res = json.loads((quick_report / "results.json").read_text())
    mc = quick_report / "montecarlo"
    for f in ("README.md", "runs.csv", "state.json", "summary.json"):
        assert (mc / f).is_file(), f
    summary = json.loads((mc / "summary.json").read_text())
    assert res["montecarlo"] == summary
    state = json.loads((mc / "state.json").read_text())
    assert state["n"] == 20 and set(state["strategies"]) == {"pid", "classical", "intelligent"}
    # one row per run x strategy, nothing dropped (header + 60 rows)
    rows = (mc / "runs.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 20 * 3


@pytest.mark.slow  # runs the quick report up to the failure: 65-78 s loaded
def test_failed_run_leaves_previous_report_intact(tmp_path, monkeypatch):
    out = tmp_path / "reports"
    out.mkdir()
    (out / "README.md").write_text("old report\n")

    def fail(stage):
        if stage == "comparison":
            raise RuntimeError("injected failure midway")
    with pytest.raises(RuntimeError, match="injected"):
        writer.write_report(out, quick=True, progress=lambda m: None, _hook=fail)
    assert (out / "README.md").read_text() == "old report\n"
    assert sorted(os.listdir(tmp_path)) == ["reports"]  # temporary folder removed


@pytest.mark.slow  # runs the quick report up to the failure: 65-78 s loaded
def test_interrupt_leaves_previous_report_intact(tmp_path, monkeypatch):
    out = tmp_path / "reports"
    out.mkdir()
    (out / "results.json").write_text("{}")

    def interrupted(study, tmp, *a, **k):
        (tmp / "frequency_response.md").write_text("half-written\n")  # a file in the temp dir
        raise KeyboardInterrupt
    monkeypatch.setattr(writer, "render_frequency_report", interrupted)
    with pytest.raises(KeyboardInterrupt):
        writer.write_report(out, quick=True, progress=lambda m: None)
    assert (out / "results.json").read_text() == "{}"
    assert sorted(os.listdir(tmp_path)) == ["reports"]


@pytest.mark.slow
def test_analysis_script_quick(tmp_path):
    out = tmp_path / "r"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    r = subprocess.run([sys.executable, str(ROOT / "analyses" / "report.py"), "--quick",
                        "--out", str(out)], capture_output=True, text=True, env=env,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert "[report" in r.stderr  # stage progress on stderr
    for f in FILES:
        assert (out / f).is_file()


@pytest.mark.slow
def test_quick_retune(tmp_path):
    out = tmp_path / "rr"
    res = writer.write_report(out, quick=True, retune=True, progress=lambda m: None)
    # the retuned gains are used, and the tuning table says where they came from
    assert res["gains_source"].endswith("(retuned in this run)")
    assert res["tuning"]["files"]["pid_default"]["file"].startswith("(retuned")
    assert res["tuning"]["files"]["pid_default"]["n_particles"] == 16
    assert res["tuning"]["files"]["intelligent_default"]["max_iter"] == 1
    assert res["loops"]["sha"]["kp"] == res["gains"]["sha"]["kp"]
    assert "retuned in this run" in (out / "README.md").read_text()
