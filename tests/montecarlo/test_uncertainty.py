"""Uncertainty files (hasctl.montecarlo.uncertainty): validation, sampling, per-run seeds.

Sampling is checked against scipy.stats' own distributions (an implementation independent of
the inverse-CDF code under test) by Kolmogorov-Smirnov tests at fixed seeds, and by
hand-derived values (quantiles of a uniform, the median of a lognormal).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from hasctl.errors import ParameterError
from hasctl.montecarlo.uncertainty import (
    DEFAULT_UNCERTAINTY_PATH,
    default_uncertainty,
    load_uncertainty,
    run_uniforms,
    uncertainty_from_dict,
)
from hasctl.parameters import TABLE5


def _one(table, name="sha.bulk_modulus"):
    sec, f = name.split(".")
    return uncertainty_from_dict({sec: {f: table}})


def test_default_file_loads_and_documents_every_tolerance():
    u = default_uncertainty()
    assert len(u.random) == 12
    for d in u.distributions:
        assert d.reason, d.name                       # every tolerance has its reason
    # every default distribution is centred on Table 5 (mean, median or mid-range)
    for d in u.distributions:
        sec, f = d.name.split(".")
        nominal = getattr(getattr(TABLE5, sec), f)
        centre = {"normal": d.mean, "lognormal": d.median,
                  "uniform": 0.5 * (d.low + d.high)}[d.kind]
        if d.kind == "uniform" and d.name in ("sha.damping", "ema.damping"):
            # half to twice the nominal: the geometric mean is the nominal
            centre = np.sqrt(d.low * d.high)
        assert centre == pytest.approx(nominal, rel=1e-12), d.name   # exact decimal data
    # the TOML text written back reads to an equal object
    tmp = uncertainty_from_dict(__import__("tomllib").loads(u.to_toml()))
    assert tmp.distributions == u.distributions


@pytest.mark.parametrize("table, match", [
    ({"distribution": "normal", "unit": "Pa", "std": -1e7, "low": 0.0},
     r"sha.bulk_modulus.std = -1e\+07 Pa is out of range; allowed > 0"),
    ({"distribution": "normal", "unit": "Pa", "std": 1e7, "low": 9e8, "high": 1e9},
     r"truncation \[9e\+08, 1e\+09\] Pa excludes the mean 8e\+08 Pa"),
    ({"distribution": "normal", "unit": "Pa", "std": 1e7},
     r"leaves the allowed range \(0, inf\) Pa \(add a truncation low >= 0 Pa\)"),
    ({"distribution": "normall", "unit": "Pa"}, r"did you mean 'normal'"),
    ({"distribution": "normal", "unit": "bar", "std": 1.0, "low": 0.0},
     r"unit = 'bar' is not allowed; allowed: 'Pa'"),
    ({"distribution": "normal", "std": 1.0, "low": 0.0}, r"sha.bulk_modulus.unit is missing"),
    ({"distribution": "uniform", "unit": "Pa", "low": 9e8, "high": 8e8},
     r"uniform low = 9e\+08 Pa must be below high = 8e\+08 Pa"),
    ({"distribution": "uniform", "unit": "Pa", "low": -1.0, "high": 8e8},
     r"leaves the allowed range"),
    ({"distribution": "lognormal", "unit": "Pa", "sigma": -0.1},
     r"sigma = -0.1 - is out of range; allowed > 0"),
    ({"distribution": "lognormal", "unit": "Pa", "sigmaa": 0.1}, r"did you mean 'sigma'"),
    ({"distribution": "fixed", "unit": "Pa", "value": float("nan")}, r"not finite"),
])
def test_bad_tables_give_one_line_errors(table, match):
    with pytest.raises(ParameterError, match=match) as exc:
        _one(table)
    assert "\n" not in str(exc.value)


def test_unknown_names_and_bounded_quantities():
    with pytest.raises(ParameterError, match=r"unknown parameter sha.bulk_modulu "
                                             r"\(did you mean 'bulk_modulus'\?\)"):
        uncertainty_from_dict({"sha": {"bulk_modulu": {}}})
    with pytest.raises(ParameterError, match=r"unknown section \['shaa'\] \(did you mean"):
        uncertainty_from_dict({"shaa": {}})
    # an efficiency is in (0, 1]: a lognormal is unbounded above, a normal needs high <= 1
    with pytest.raises(ParameterError, match="lognormal is unbounded above"):
        _one({"distribution": "lognormal", "unit": "-", "sigma": 0.1}, "ema.efficiency")
    with pytest.raises(ParameterError, match=r"add a truncation high <= 1"):
        _one({"distribution": "normal", "unit": "-", "std": 0.01, "low": 0.5},
             "ema.efficiency")
    with pytest.raises(ParameterError, match="no parameter is drawn"):
        _one({"distribution": "fixed", "unit": "Pa", "value": 7e8})


def test_load_file_errors_name_the_file(tmp_path):
    p = tmp_path / "u.toml"
    p.write_text("[sha.damping]\ndistribution = 'uniform'\nunit = 'N*s/m'\nlow = 2\n")
    with pytest.raises(ParameterError, match=r"u.toml: sha.damping.high is missing"):
        load_uncertainty(p)
    p.write_text("")
    with pytest.raises(ParameterError, match="contains no parameters"):
        load_uncertainty(p)
    assert DEFAULT_UNCERTAINTY_PATH.is_file()


def _ks(dist, ref_cdf, n=4000, seed=11):
    """KS p-value of n draws through the study's inverse-CDF path against scipy's CDF."""
    u = np.random.default_rng(seed).random(n)
    x = dist.ppf(2.0 ** -54 + u * (1 - 2.0 ** -53))
    return stats.kstest(x, ref_cdf).pvalue, x


def test_sampling_matches_scipy_distributions():
    # Each p-value is of a KS test of 4000 draws at a fixed seed against scipy's own CDF:
    # a correct sampler gives a uniform p-value (here fixed by the seed); a wrong one
    # (e.g. an ignored truncation or sigma in the wrong place) gives p ~ 1e-10 or less.
    # The threshold 1e-3 fails a correct sampler with probability 1e-3 over seeds.
    n = _one({"distribution": "normal", "unit": "Pa", "mean": 8e8, "std": 8e7,
              "low": 7e8, "high": 1.0e9}).random[0]
    a, b = (7e8 - 8e8) / 8e7, (1e9 - 8e8) / 8e7
    p, x = _ks(n, stats.truncnorm(a, b, loc=8e8, scale=8e7).cdf)
    assert p > 1e-3
    assert x.min() >= 7e8 and x.max() <= 1e9                    # truncation holds exactly
    m, s = n.moments()
    ref = stats.truncnorm(a, b, loc=8e8, scale=8e7)
    assert m == pytest.approx(ref.mean(), rel=1e-12)            # same closed form
    assert s == pytest.approx(ref.std(), rel=1e-12)
    ln = _one({"distribution": "lognormal", "unit": "m^3/(s*Pa)", "median": 1e-11,
               "sigma": 0.3}, "sha.leakage").random[0]
    p, x = _ks(ln, stats.lognorm(0.3, scale=1e-11).cdf)
    assert p > 1e-3
    assert ln.ppf(0.5) == pytest.approx(1e-11, rel=1e-15)       # median: ndtri(0.5) = 0
    un = _one({"distribution": "uniform", "unit": "N*s/m", "low": 5e3, "high": 2e4},
              "sha.damping").random[0]
    p, _x = _ks(un, stats.uniform(5e3, 1.5e4).cdf)
    assert p > 1e-3
    assert un.ppf(0.25) == pytest.approx(5e3 + 0.25 * 1.5e4, rel=1e-15)   # hand value


def test_run_draws_depend_only_on_seed_and_index():
    u1, s1 = run_uniforms(7, 5, 12)
    # the same numbers from an independent construction of SeedSequence(7, spawn_key=(5,))
    rng = np.random.default_rng(np.random.SeedSequence(7, spawn_key=(5,)))
    np.testing.assert_array_equal(u1, rng.random(12))
    assert s1 == int(rng.integers(0, 2**63 - 1))
    u2, _ = run_uniforms(7, 6, 12)
    u3, _ = run_uniforms(8, 5, 12)
    assert not np.array_equal(u1, u2) and not np.array_equal(u1, u3)
    # a stateful spawn() would make run 5 depend on how many were spawned before: not here
    np.testing.assert_array_equal(run_uniforms(7, 5, 12)[0], u1)


def test_values_and_params():
    u = default_uncertainty()
    vals = u.values(np.full(len(u.random), 0.5))
    # u = 1/2 is the median: the nominal for the centred normals and the lognormal
    assert vals["sha.bulk_modulus"] == pytest.approx(8e8, rel=1e-14)
    assert vals["sha.leakage"] == pytest.approx(1e-11, rel=1e-14)
    p = u.params(vals)
    assert p.sha.bulk_modulus == vals["sha.bulk_modulus"]
    with pytest.raises(ParameterError, match=r"shape \(3,\)"):
        u.values(np.zeros(3))
