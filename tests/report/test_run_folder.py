"""hasctl simulate's run and folder (hasctl.report.run_folder): the library does the work
the command used to do; what it writes equals the run it returns, read independently."""

from __future__ import annotations

import json
import tomllib

import numpy as np

from hasctl.controllers.strategies import get_strategy
from hasctl.parameters import TABLE5
from hasctl.plant.options import PlantOptions
from hasctl.report.run_folder import simulate_run
from hasctl.simulation import SCENARIOS, JerkLoad

SC = SCENARIOS["step"].replace(duration=0.2, load=JerkLoad(start_time=0.1, hold_time=0.05))


def test_simulate_run_publishes_the_run_it_returns(tmp_path):
    out = tmp_path / "run"
    run = simulate_run(SC, get_strategy("pid"), TABLE5, PlantOptions(), log_every=10,
                       out=out, fmt="csv")
    names = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    assert names == ["figure.png", "metrics.json", "scenario.toml", "strategy.toml",
                     "timeseries.csv"]
    met = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert met["metrics"] == run.document["metrics"]
    assert met["log_every"] == 10 and run.fault_metrics is None
    # the series file holds the result's own samples (9 significant digits)
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert data.shape[0] == run.result.t.size
    np.testing.assert_allclose(data[:, 0], run.result.t, rtol=1e-8)
    assert tomllib.loads((out / "scenario.toml").read_text())["duration"] == 0.2
    doc = run.to_json()
    assert doc["metrics"] == run.document["metrics"] and "fault" not in doc


def test_simulate_run_without_a_folder_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = simulate_run(SC, get_strategy("pid"), TABLE5, PlantOptions(), log_every=10)
    assert run.document["log_every"] == 10
    assert list(tmp_path.iterdir()) == []
