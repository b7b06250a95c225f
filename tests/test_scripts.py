"""The analysis script and `hasctl frequency` in quick mode (Agg backend)."""

import json
import os
import subprocess
import sys
from pathlib import Path

from hasctl.analysis.report import RESULT_KEYS
from hasctl.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _check(out: Path):
    assert (out / "frequency_response.md").is_file()
    res = json.loads((out / "results.json").read_text())
    for loop in ("sha", "ema"):
        for k in RESULT_KEYS:
            assert k in res["loops"][loop], (loop, k)
    for name in res["meta"]["figures"].values():
        assert (out / name).stat().st_size > 1000
    md = (out / "frequency_response.md").read_text()
    for name in res["meta"]["figures"].values():
        assert f"({name})" in md
    return res


def test_script_quick(tmp_path):
    out = tmp_path / "rep"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    r = subprocess.run([sys.executable, str(ROOT / "analyses" / "frequency_response.py"),
                        "--quick", "--out", str(out)], capture_output=True, text=True,
                       env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    res = _check(out)
    assert res["meta"]["quick"] is True
    assert res["loops"]["sha"]["kp"] == 80.0  # hand-tuned default gains, gains.py


def test_cli_quick_and_bad_params(tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["frequency", "--quick", "--out", str(out)]) == 0
    _check(out)
    bad = tmp_path / "bad.toml"
    bad.write_text("[sha]\nbulk_modulus = -1\n")
    assert main(["frequency", "--quick", "--out", str(tmp_path / "x"),
                 "--params", str(bad)]) == 2
    assert "bulk_modulus" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
