"""Sobol' indices (hasctl.montecarlo.sobol, hasctl sensitivity) against analytic values."""

from __future__ import annotations

import json
import math
import os

import pytest

pytest.importorskip("SALib")

from hasctl.cli import main  # noqa: E402
from hasctl.errors import ParameterError  # noqa: E402
from hasctl.montecarlo.sobol import SimulationModel, sobol_study  # noqa: E402
from hasctl.montecarlo.uncertainty import uncertainty_from_dict  # noqa: E402
from hasctl.simulation import SCENARIOS, JerkLoad  # noqa: E402

# three uniform parameters, each mapped linearly onto [-pi, pi] by the model
ISHI_UNC = uncertainty_from_dict({
    "sha": {"damping": {"distribution": "uniform", "unit": "N*s/m", "low": 5e3,
                        "high": 2e4}},
    "ema": {"damping": {"distribution": "uniform", "unit": "N*m*s/rad", "low": 2e-3,
                        "high": 8e-3}},
    "surface": {"inertia": {"distribution": "uniform", "unit": "kg*m^2", "low": 5.0,
                            "high": 7.0}}})
A, B = 7.0, 0.1


class Ishigami:
    """y = sin x1 + a sin^2 x2 + b x3^4 sin x1, x_i uniform on [-pi, pi]."""

    def __call__(self, values):
        x = [-math.pi + 2 * math.pi * (values[d.name] - d.low) / (d.high - d.low)
             for d in ISHI_UNC.distributions]
        return {"y": math.sin(x[0]) + A * math.sin(x[1]) ** 2
                + B * x[2] ** 4 * math.sin(x[0])}


def test_ishigami_indices_within_salibs_intervals():
    # Analytic (Ishigami & Homma 1990; Sobol' decomposition by hand):
    # V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2, V1 = (1 + b pi^4/5)^2 / 2, V2 = a^2/8,
    # V3 = 0, V13 = 8 b^2 pi^8/225 (the only interaction), so
    # S1 = (V1, V2, 0)/V, ST = (V1 + V13, V2, V13)/V = (0.5576, 0.4424, 0.2437).
    v = A * A / 8 + B * math.pi ** 4 / 5 + B * B * math.pi ** 8 / 18 + 0.5
    v1, v2, v13 = 0.5 * (1 + B * math.pi ** 4 / 5) ** 2, A * A / 8, \
        8 * B * B * math.pi ** 8 / 225
    s1 = [v1 / v, v2 / v, 0.0]
    st = [(v1 + v13) / v, v2 / v, v13 / v]
    r = sobol_study(Ishigami(), ISHI_UNC, 1024, seed=1)
    assert r.runs == 1024 * (3 + 2)                                   # N (D + 2)
    ix = r.indices["y"]
    for i, p in enumerate(r.names):
        # SALib's 95 % bootstrap half-width is the tolerance (the check of the issue):
        # a wrong mapping (e.g. the parameters permuted, or a non-uniform ppf) moves the
        # indices by 0.2-0.4, far beyond the 0.03-0.09 half-widths at N = 1024
        assert abs(ix["S1"][p] - s1[i]) <= ix["S1_conf"][p], (p, ix)
        assert abs(ix["ST"][p] - st[i]) <= ix["ST_conf"][p], (p, ix)


def test_intervals_reproducible_for_every_seed():
    # the bootstrap intervals are a function of the study seed, seed 0 included (SALib
    # leaves a falsy seed unseeded; the study passes seed + 1)
    for seed in (0, 3):
        a = sobol_study(Ishigami(), ISHI_UNC, 64, seed=seed).indices
        b = sobol_study(Ishigami(), ISHI_UNC, 64, seed=seed).indices
        assert a == b, seed


def test_power_of_two_and_failed_runs():
    with pytest.raises(ParameterError, match="not a power of two"):
        sobol_study(Ishigami(), ISHI_UNC, 100)
    # return_pressure above the supply pressure for part of the range: invalid plants;
    # reported, and no index computed over the sample with holes
    unc = uncertainty_from_dict({"sha": {"return_pressure": {
        "distribution": "uniform", "unit": "Pa", "low": 1e5, "high": 4e7}},
        "ema": {"damping": {"distribution": "uniform", "unit": "N*m*s/rad", "low": 2e-3,
                            "high": 8e-3}}})
    sc = SCENARIOS["step"].replace(duration=0.3, load=JerkLoad(start_time=0.1,
                                                                hold_time=0.05))
    model = SimulationModel(sc, "pid", unc, ("load_max_deviation_mrad",))
    r = sobol_study(model, unc, 4, seed=0)
    assert r.runs == 16 and r.failed and r.indices == {}
    assert "must be below sha.supply_pressure" in r.failed[0]["message"]


def test_cli_sensitivity(tmp_path, capsys):
    sc = SCENARIOS["step"].replace(name="short", duration=0.6,
                                   load=JerkLoad(start_time=0.3, hold_time=0.1))
    (tmp_path / "short.toml").write_text(sc.to_toml())
    (tmp_path / "u.toml").write_text(
        '[sha.bulk_modulus]\ndistribution = "normal"\nunit = "Pa"\nstd = 8e7\nlow = 5.6e8\n'
        'high = 1.04e9\n[ema.connection_stiffness]\ndistribution = "uniform"\nunit = "N/m"\n'
        'low = 7e7\nhigh = 1.3e8\n')
    old = os.getcwd()
    os.chdir(tmp_path)
    try:
        assert main(["sensitivity", "--n", "8", "--scenario", "short.toml", "--strategy",
                     "pid", "--uncertainty", "u.toml", "--workers", "1", "--out", "s"]) == 0
        out = capsys.readouterr().out
        # announced before the work: N (D + 2) = 8 x 4
        assert out.splitlines()[0].startswith("sensitivity (Sobol'): N = 8, D = 2 "
                                              "parameters: N (D + 2) = 32 runs")
        doc = json.loads((tmp_path / "s" / "sobol.json").read_text())
        ix = doc["strategies"]["pid"]["indices"]["load_max_deviation_mrad"]
        assert set(ix["ST"]) == {"sha.bulk_modulus", "ema.connection_stiffness"}
        assert (tmp_path / "s" / "fig_sobol.png").is_file()
        assert main(["sensitivity", "--n", "6", "--out", "s2"]) == 2
        assert "not a power of two" in capsys.readouterr().err
        assert not (tmp_path / "s2").exists()
    finally:
        os.chdir(old)
