"""``analyses/pso_vs_de.py``: the verdict follows the ratio (a pure function), and the
quick mode compares like with like and prints the verdict its own numbers give."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "analyses" / "pso_vs_de.py"


def _script():
    spec = importlib.util.spec_from_file_location("pso_vs_de", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("ratio, key, ok", [
    (0.2048, "below", False),        # the full-mode ratio (step alone vs step + dynamic)
    (0.9499, "below", False),
    (0.95, "within", True),          # the margin's edges belong to "within"
    (0.9995, "within", True),        # docs/assumptions.md's recorded full-mode ratio
    (1.05, "within", True),
    (1.0501, "above", True),
    (16.0, "above", True),
    (float("nan"), "invalid", False),
    (0.0, "invalid", False),
])
def test_verdict_follows_the_ratio(ratio, key, ok):
    got_key, message, got_ok = _script().verdict(ratio)
    assert (got_key, got_ok) == (key, ok)
    assert ("5 %" in message) == (key != "invalid")


def test_verdict_margin_is_a_parameter():
    v = _script().verdict
    assert v(0.85, margin=0.2)[0] == "within" and v(0.85)[0] == "below"


def test_quick_mode_verdict_is_consistent_with_its_numbers():
    r = subprocess.run([sys.executable, str(SCRIPT), "--quick"], capture_output=True,
                       text=True, timeout=600, env={**os.environ, "MPLBACKEND": "Agg"})
    assert r.returncode in (0, 1), r.stderr
    out = r.stdout
    # like with like: both optimisers on the same quick scenarios (1-s step and sine)
    assert "tune-step (1 s) + tune-dynamic (1 s)" in out
    assert re.search(r"^PSO \(12 particles x 1 iteration", out, re.M)
    pso = float(re.search(r"^PSO .*: cost ([0-9.e+-]+) mrad s\^2$", out, re.M).group(1))
    de = float(re.search(r"^DE .*: cost ([0-9.e+-]+) mrad s\^2;", out, re.M).group(1))
    ratio = float(re.search(r"ratio DE/PSO = ([0-9.]+)", out).group(1))
    # the printed ratio is the printed costs' (5 significant digits each: rel 1e-4)
    assert ratio == pytest.approx(de / pso, rel=1e-4)
    key, message, ok = _script().verdict(ratio)
    assert out.rstrip().splitlines()[-1] == message
    assert r.returncode == (0 if ok else 1)
