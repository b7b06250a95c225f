"""``hasctl simulate`` end to end (short runs)."""

import csv
import json

import numpy as np

from hasctl.cli import main
from hasctl.controllers.strategies import STRATEGIES
from hasctl.simulation import load_scenario, simulate


def _short(tmp_path, base="step"):
    f = tmp_path / "short.toml"
    f.write_text(f'base = "{base}"\nduration = 0.3\n[load]\nstart_time = 0.1\n'
                 'hold_time = 0.05\n')
    return f


def test_cli_writes_outputs(tmp_path, capsys):
    sc = _short(tmp_path)
    out = tmp_path / "out"
    assert main(["simulate", "--scenario", str(sc), "--strategy", "intelligent",
                 "--out", str(out), "--log-every", "5"]) == 0
    text = capsys.readouterr().out
    assert "initial_force_fight_peak_kN" in text
    met = json.loads((out / "metrics.json").read_text())
    assert (out / "figure.png").stat().st_size > 1000
    assert load_scenario(out / "scenario.toml") == load_scenario(sc)
    with open(out / "timeseries.csv") as fh:
        header = next(csv.reader(fh))
    assert "F_fight [kN]" in header and "theta_c [mrad]" in header
    # the CLI result is the API result for the same inputs (deterministic engine)
    api = simulate(load_scenario(sc), STRATEGIES["intelligent"], log_every=5).metrics()
    for k in ("initial_force_fight_peak_kN", "load_max_deviation_mrad"):
        assert np.isclose(met["metrics"][k], api[k], rtol=1e-12)   # same code, same numbers


def test_cli_config_and_errors(tmp_path, capsys):
    sc = _short(tmp_path, "dynamic")
    cfg = tmp_path / "run.toml"
    cfg.write_text(f'scenario = "{sc.name}"\nstrategy = "pid"\n[options]\nlimits = false\n')
    assert main(["simulate", "--config", str(cfg), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "load_force_fight_peak_kN" in out["metrics"]
    # the JSON names what was run: the stored tuned gains and their file
    assert out["strategy"] == "pid" and out["gains"]["name"] == "pso-tuned"
    assert out["gains"]["source"].startswith("hasctl/data/pid_gains.toml")
    assert main(["simulate", "--strategy", "intellignt"]) == 2
    assert "did you mean 'intelligent'" in capsys.readouterr().err
    cfg.write_text('scenaro = "step"\n')
    assert main(["simulate", "--config", str(cfg)]) == 2
    assert "did you mean 'scenario'" in capsys.readouterr().err
