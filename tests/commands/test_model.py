"""`hasctl model` and the CLI's error handling."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from hasctl import TABLE5
from hasctl.cli import main


def test_model_json_keys_and_values(capsys):
    assert main(["model", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    poles = np.array(d["open_loop_poles"])
    assert poles.shape == (8, 2)
    # independent route: eigenvalues of the analytic A matrix computed here
    import hasctl
    ev = np.linalg.eigvals(hasctl.Plant().linear().A)
    got = np.sort_complex(poles[:, 0] + 1j * poles[:, 1])
    # same matrix, same LAPACK: agreement at rounding level of the 2.3e3 rad/s pole
    np.testing.assert_allclose(got, np.sort_complex(ev), atol=1e-6)
    tf = d["sha_blocked_tf"]
    assert tf["input"] == "u_sv" and tf["output"] == "x_s" and tf["units"] == "m/A"
    S = TABLE5.sha
    # static gain A k_sq k_sv / (k_ce k_s), hand formula; rounding only
    assert tf["num"][-1] / tf["den"][-1] == pytest.approx(
        S.piston_area * S.flow_gain * S.valve_gain / (S.total_flow_pressure
                                                      * S.connection_stiffness), rel=1e-9)
    assert d["parameters"]["sha"]["bulk_modulus"] == 8e8


def test_model_text_and_params_file(tmp_path, capsys):
    f = tmp_path / "my.toml"
    f.write_text("[sha]\nbulk_modulus = 6e8\n")
    assert main(["model", "--params", str(f)]) == 0
    out = capsys.readouterr().out
    assert "bulk_modulus" in out and "6e+08" in out and "rigid" in out


def test_model_bad_params_file_one_line_error(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text("[sha]\nbulk_modulu = 6e8\n")
    assert main(["model", "--params", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "did you mean 'bulk_modulus'" in err[0]
    with pytest.raises(Exception, match="bulk_modulu"):
        main(["--debug", "model", "--params", str(f)])


def test_console_script_and_module_entry_point():
    r = subprocess.run([sys.executable, "-m", "hasctl", "--help"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0 and "model" in r.stdout
    r = subprocess.run([sys.executable, "-m", "hasctl", "model", "--valve-law", "orifise"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "invalid choice" in r.stderr
