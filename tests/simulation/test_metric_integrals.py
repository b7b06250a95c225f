"""The one ITAE of the package (:func:`hasctl.simulation.metrics.itae`) against hand sums
and scipy.integrate, in its two uses: the run metric and the tuning cost's term."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from hasctl.simulation.metrics import compute_metrics, itae, trapezoid_integral
from hasctl.tuning.cost import tracking_cost


def test_rectangle_rule_is_the_hand_sum():
    t = np.array([0.0, 0.5, 1.0, 1.5])
    e = np.array([2.0, -1.0, 4.0, 0.0])
    # sum t_k |e_k| dt = (0*2 + 0.5*1 + 1*4 + 1.5*0) * 0.5 = 2.25
    assert itae(t, np.abs(e), rule="rectangle") == pytest.approx(2.25, rel=1e-15)
    # from another origin: sum (t_k - 1)|e_k| dt = (-2 - 0.5 + 0 + 0) * 0.5
    assert itae(t, np.abs(e), rule="rectangle", t_origin=1.0) == pytest.approx(-1.25)
    assert itae(t, np.abs(e), rule="rectangle", dt=0.25) == pytest.approx(1.125)


def test_trapezoid_rule_matches_scipy():
    rng = np.random.default_rng(7)
    t = np.cumsum(rng.uniform(1e-3, 2e-3, 400))
    e = rng.normal(size=(3, t.size))
    got = itae(t, np.abs(e), rule="trapezoid", t_origin=t[0])
    want = integrate.trapezoid((t - t[0]) * np.abs(e), t, axis=-1)
    np.testing.assert_allclose(got, want, rtol=1e-13)
    np.testing.assert_allclose(trapezoid_integral(np.abs(e), t), integrate.trapezoid(np.abs(e), t),
                               rtol=1e-13)


def test_itae_of_a_linear_error_is_the_analytic_integral():
    # |e| = 3 t on [0, 2]: int t * 3t dt = t^3 |_0^2 = 8; trapezoid error O(h^2)
    t = np.linspace(0.0, 2.0, 20001)
    assert itae(t, 3 * t, rule="trapezoid") == pytest.approx(8.0, rel=1e-7)
    # left-rectangle sum over every sample (the run metric's rule) overshoots by ~ h f(2)
    assert itae(t, 3 * t, rule="rectangle") == pytest.approx(8.0, rel=2e-3)


def test_unknown_rule_refused():
    with pytest.raises(ValueError, match="rule"):
        itae([0.0, 1.0], [1.0, 1.0], rule="simpson")


def test_the_two_uses_differ_as_documented():
    t = np.arange(0, 1001) * 1e-3 + 0.2          # a run that starts at 0.2 s
    theta_ref = np.full(t.size, 1e-3)            # 1 mrad error, constant
    theta_c = np.zeros(t.size)
    z = np.zeros(t.size)
    run = compute_metrics(t, theta_ref, theta_c, z, z, z, z, z, t_on=10.0,
                          counts=np.zeros(0), count_names=(), dt=1e-3)
    # run metric: rectangles, weight t from 0: sum t_k * 1 * dt
    assert run["itae_mrad_s2"] == pytest.approx(np.sum(t) * 1e-3, rel=1e-14)
    # cost term: trapezoid, weight from the scenario start t[0]: int_0^1 tau dtau = 0.5
    terms = tracking_cost(t, theta_ref, theta_c, z, 0.0, return_terms=True)
    assert terms["itae_mrad_s2"] == pytest.approx(0.5, rel=1e-12)
    assert run["itae_mrad_s2"] != pytest.approx(terms["itae_mrad_s2"], rel=1e-3)
