"""Tests of the PID gain search space and an end-to-end synthetic tuning run."""

from __future__ import annotations

import numpy as np
import pytest

from hasctl.controllers import HAND_TUNED, load_gains
from hasctl.errors import ParameterError
from hasctl.tuning import (
    GAIN_NAMES,
    SearchSpace,
    pso_minimize,
    read_tuned_gains,
    write_tuned_gains,
)


def test_around_builds_decade_box_in_log10():
    sp = SearchSpace.around(HAND_TUNED, names=("sha.kp", "ema.ki"), factor=10.0)
    # by hand: sha.kp = 80 A/m -> [8, 800]; ema.ki = 28000 V/(m s) -> [2800, 280000]
    assert sp.lower == pytest.approx((8.0, 2800.0), rel=1e-15)
    assert sp.upper == pytest.approx((800.0, 280000.0), rel=1e-15)
    # log10(80) +- 1, log10(28000) +- 1; 1e-12 absolute = round-off of log10
    np.testing.assert_allclose(sp.bounds, [[np.log10(8), np.log10(800)],
                                           [np.log10(2800), np.log10(280000)]], atol=1e-12)
    assert sp.log == (True, True) and sp.dim == 2


def test_position_to_gains_and_back():
    sp = SearchSpace(("sha.kp", "sha.kd", "ema.omega_d"), (10.0, 0.0, 100.0),
                   (1000.0, 1.0, 5000.0), log=(True, False, True))
    x = np.array([2.0, 0.25, 3.0])  # -> kp = 10^2, kd = 0.25 (linear), omega_d = 10^3
    g = sp.to_gains(x, name="cand", source="test")
    assert g.sha.kp == pytest.approx(100.0, rel=1e-15) and g.sha.kd == 0.25
    assert g.ema.omega_d == pytest.approx(1000.0, rel=1e-15)
    # everything not searched comes from the base set unchanged
    assert g.sha.ki == HAND_TUNED.sha.ki and g.ema.kp == HAND_TUNED.ema.kp
    assert (g.name, g.source) == ("cand", "test")
    np.testing.assert_allclose(sp.from_gains(g), x, rtol=1e-14)  # log10(10**x) round-off
    # batch mapping (for a whole swarm)
    X = np.array([x, [1.0, 0.0, 2.0]])
    np.testing.assert_allclose(sp.to_physical(X), [[100, 0.25, 1000], [10, 0.0, 100]],
                               rtol=1e-14)
    with pytest.raises(ParameterError, match="sha.kp = 10000 is outside"):
        sp.to_gains([4.0, 0.25, 3.0])  # outside the box: rejected, not clipped
    with pytest.raises(ParameterError, match="last axis must be 3"):
        sp.to_physical([1.0, 2.0])


@pytest.mark.parametrize("args, match", [
    ((("sha.kq",), (1.0,), (2.0,)), "did you mean 'sha.kp'"),
    ((("sha.kp", "sha.kp"), (1.0, 1.0), (2.0, 2.0)), "duplicates"),
    (((), (), ()), "empty"),
    ((("sha.kp",), (0.0,), (2.0,)), "allowed > 0"),
    ((("sha.kp",), (3.0,), (2.0,)), "lower < upper"),
    ((("sha.kp",), (1.0,), (np.inf,)), "finite"),
    ((("sha.kp",), (1.0, 2.0), (3.0,)), "equal lengths"),
])
def test_bad_spaces(args, match):
    with pytest.raises(ParameterError, match=match):
        SearchSpace(*args)


def test_bad_around():
    with pytest.raises(ParameterError, match="factor"):
        SearchSpace.around(factor=1.0)
    with pytest.raises(ParameterError, match="unknown gain"):
        SearchSpace.around(names=("ema.kd2",))
    assert len(GAIN_NAMES) == 8


def test_synthetic_tuning_end_to_end(tmp_path):
    # A stand-in for the closed-loop cost: quadratic in the decade distance to known
    # "optimal" gains. PSO in log10 coordinates must recover them, and the stored file
    # must reproduce them.
    target = {"sha.kp": 150.0, "sha.ki": 900.0, "ema.kp": 4000.0}
    sp = SearchSpace.around(names=tuple(target), factor=10.0)
    t = np.log10([target[n] for n in sp.names])

    def cost_batch(X):
        return np.sum((X - t) ** 2, axis=1)

    r = pso_minimize(cost_batch, sp.bounds, names=sp.names, seed=0)
    g = sp.to_gains(r.x_best, name="pso-tuned")
    # cost < 1e-4 decades^2 (the sphere budget level of test_pso) -> each gain within
    # 10^0.01 = 2.3 % of its target; 3 % leaves round-off margin
    for n, v in target.items():
        act, k = n.split(".")
        assert getattr(getattr(g, act), k) == pytest.approx(v, rel=0.03)
    p = write_tuned_gains(tmp_path / "pso.toml", g, r,
                          {"cost_definition": "synthetic", "command": "pytest",
                           "parameter_names": list(sp.names)})
    g2, meta = read_tuned_gains(p)
    assert g2.sha == g.sha and g2.ema == g.ema and load_gains(p) == g2
    assert meta["parameter_names"] == list(sp.names)
    np.testing.assert_array_equal(sp.from_gains(g2), sp.from_gains(g))
