"""The analysis script (quick mode, Agg backend) and the `hasctl frequency` command."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hasctl.analysis.linear_study import RESULT_KEYS
from hasctl.cli import main

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def script_report(tmp_path_factory):
    """Run analyses/frequency_response.py --quick once for this module."""
    out = tmp_path_factory.mktemp("script") / "rep"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    r = subprocess.run([sys.executable, str(ROOT / "analyses" / "frequency_response.py"),
                        str(out), "--quick"], capture_output=True, text=True,
                       env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    return out


@pytest.mark.slow  # the analyses/report.py quick run (module fixture): ~76 s loaded
def test_script_quick_writes_report(script_report):
    out = script_report
    assert (out / "frequency_response.md").is_file()
    res = json.loads((out / "results.json").read_text())
    for loop in ("sha", "ema"):
        for k in RESULT_KEYS:
            assert k in res["loops"][loop], (loop, k)
    md = (out / "frequency_response.md").read_text()
    for name in res["meta"]["figures"].values():
        assert (out / name).stat().st_size > 1000
        assert f"({name})" in md
    for section in ("gang_of_four", "command_response", "feedforward", "envelope",
                    "sensitivity", "requirements", "closed_loop"):
        assert section in res
    assert res["meta"]["quick"] is True
    # the default gains are the stored PSO-tuned set, read here with tomllib
    import tomllib
    from importlib import resources
    stored = tomllib.loads((resources.files("hasctl") / "data" / "pid_gains.toml").read_text())
    assert res["loops"]["sha"]["kp"] == stored["sha"]["kp"]
    assert "PASS" in md and "necessary, not sufficient" in md


@pytest.mark.slow  # the analyses/report.py quick run (module fixture): ~76 s loaded
def test_cli_passes_arguments(script_report, tmp_path, monkeypatch, capsys):
    """`hasctl frequency` calls the same library function (its real run is the script's)."""
    import hasctl.report.frequency as rep
    from hasctl.parameters import TABLE5
    calls = []
    res = json.loads((script_report / "results.json").read_text())

    def fake(out_dir, params, gains, quick=False, broadband=False):
        calls.append((out_dir, params, gains, quick, broadband))
        return res
    monkeypatch.setattr(rep, "write_frequency_report", fake)
    assert main(["frequency", "--quick", "--out", str(tmp_path / "c")]) == 0
    assert calls[0][0] == str(tmp_path / "c") and calls[0][1] == TABLE5 and calls[0][3]
    gm = res["loops"]["sha"]["gain_margin_db"]
    assert f"sha: GM {gm:.2f} dB" in capsys.readouterr().out


def test_cli_bad_params_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[sha]\nbulk_modulus = -1\n")
    assert main(["frequency", "--quick", "--out", str(tmp_path / "x"),
                 "--params", str(bad)]) == 2
    assert "bulk_modulus" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
