"""analyses/lead_lag_ema.py (the sphinx-gallery example of docs/controllers.md): runs,
writes its .mat file where --out says, and without --out nothing in the working folder."""

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import scipy.io

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "analyses" / "lead_lag_ema.py"


def _run(args, cwd):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    r = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True,
                       env=env, cwd=cwd, timeout=600)
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.mark.slow  # runs the gallery script: 16-19 s loaded
def test_script_writes_the_three_runs(tmp_path):
    out = _run(["--out", str(tmp_path / "ex")], cwd=tmp_path)
    assert "EMA loop, lead-lag" in out
    assert "ema loop, discrete" in out
    runs = {k: scipy.io.loadmat(tmp_path / "ex" / f"{k}.mat", squeeze_me=True)
            for k in ("pid", "intelligent", "lead_lag")}
    for d in runs.values():
        t = d["t"]
        # the step scenario: 5 s at 10 kHz, every sample kept
        assert t.size == 50_000 and t[-1] == 4.9999
        # a 30 mrad step (the scenario's amplitude), settled by the end: within 0.1 %
        # (steady-state errors of the runs are below 0.02 mrad; 0.03 mrad bound)
        assert abs(d["theta_c"][-1] - 30.0) < 0.03
        assert str(d["units"]["theta_c"]) == "mrad"
    # the EMA command of the lead-lag run is not the PID's (its own controller ran)
    assert not np.allclose(runs["lead_lag"]["u_m"], runs["pid"]["u_m"])


@pytest.mark.slow  # runs the gallery script: 16-19 s loaded
def test_script_default_writes_outside_the_working_folder(tmp_path):
    out = _run([], cwd=tmp_path)
    assert list(tmp_path.iterdir()) == []
    written = [Path(x.removeprefix("written: ")) for x in out.strip().splitlines()
               if x.startswith("written: ")]
    assert len(written) == 3 and all(p.is_file() for p in written)
    folder = written[0].parent
    assert Path(tempfile.gettempdir()) in folder.parents
    for p in written:
        p.unlink()
    folder.rmdir()                # nothing else was written there
