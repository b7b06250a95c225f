"""Tests of the engine-agnostic tuning cost against hand-computed integrals."""

from __future__ import annotations

import numpy as np
import pytest

from hasctl.errors import ParameterError
from hasctl.tuning import COST_DEFINITION, tracking_cost


def test_constant_signals_by_hand():
    # e = 1 mrad, F_fight = 5 kN on [0, 2] s:
    # ITAE = int_0^2 t * 1 dt = 2 mrad s^2, IAF = 5 kN * 2 s = 10 kN s,
    # J = 2 + 0.1 * 10 = 3. The integrands are linear/constant, so the trapezoidal
    # rule is exact: tolerance is round-off only.
    t = np.linspace(0.0, 2.0, 201)
    terms = tracking_cost(t, np.full_like(t, 1e-3), np.zeros_like(t), np.full_like(t, 5e3),
                          0.1, return_terms=True)
    assert terms["itae_mrad_s2"] == pytest.approx(2.0, rel=1e-12)
    assert terms["iaf_kN_s"] == pytest.approx(10.0, rel=1e-12)
    assert terms["cost"] == pytest.approx(3.0, rel=1e-12)
    # the sign of the error and of the force fight does not matter (absolute values)
    assert tracking_cost(t, np.zeros_like(t), np.full_like(t, 1e-3), np.full_like(t, -5e3),
                         0.1) == pytest.approx(3.0, rel=1e-12)


def test_exponential_error_and_sinusoidal_force_fight_by_hand():
    tau, e0, T = 0.2, 2.0, 1.0  # e = e0 exp(-t/tau) mrad
    A, w = 3e3, 4.0 * np.pi  # F_fight = A sin(w t) N, T = 2 periods
    t = np.linspace(0.0, T, 20001)
    h = t[1] - t[0]
    theta_ref = 1e-3 * e0 * np.exp(-t / tau)
    f = A * np.sin(w * t)
    itae_hand = e0 * tau**2 * (1.0 - np.exp(-T / tau) * (1.0 + T / tau))  # int t e0 e^{-t/tau}
    iaf_hand = (A / 1e3) * 2.0 * (w * T / np.pi) / w  # |sin| integrates to 2/w per half period
    terms = tracking_cost(t, theta_ref, np.zeros_like(t), f, 0.5, return_terms=True)
    # trapezoidal error bound h^2 T max|g''| / 12 with g = t e0 e^{-t/tau}:
    # |g''| <= e0 (2/tau + T/tau^2) -> ~1e-8 here; 1e-7 gives a factor 10 of headroom
    assert terms["itae_mrad_s2"] == pytest.approx(itae_hand, abs=1e-7)
    # zeros of sin fall on samples (w T / pi * 5000 steps per half period), so the kinks
    # of |sin| are resolved: same h^2 bound with |g''| = A w^2 / 1e3 -> ~1.2e-7; use 1e-6
    assert terms["iaf_kN_s"] == pytest.approx(iaf_hand, abs=1e-6)
    assert terms["cost"] == pytest.approx(itae_hand + 0.5 * iaf_hand, abs=2e-6)
    assert h**2 * T * A * w**2 / 1e3 / 12 < 1e-6  # the bound used above


def test_batch_window_and_origin():
    t = np.linspace(0.0, 3.0, 301)
    ref = np.full((2, t.size), 1e-3)
    ref[1] *= 2.0  # second run: 2 mrad error
    c = tracking_cost(t, ref, np.zeros(t.size), np.zeros(t.size), 1.0)
    # ITAE = int_0^3 t dt * e = 4.5 e (exact for linear integrand)
    np.testing.assert_allclose(c, [4.5, 9.0], rtol=1e-12)
    # window [1, 2] with origin 0: int_1^2 t dt = 1.5; origin 1: int_1^2 (t-1) dt = 0.5
    assert tracking_cost(t, ref[0], 0.0 * t, 0.0 * t, 1.0, window=(1.0, 2.0)) == \
        pytest.approx(1.5, rel=1e-12)
    assert tracking_cost(t, ref[0], 0.0 * t, 0.0 * t, 1.0, window=(1.0, 2.0), t_origin=1.0) \
        == pytest.approx(0.5, rel=1e-12)
    assert "ITAE" in COST_DEFINITION and "kN s" in COST_DEFINITION


def test_nonfinite_samples_raise_or_give_inf():
    t = np.linspace(0.0, 1.0, 11)
    ref = np.zeros((3, t.size))
    ff = np.zeros((3, t.size))
    ff[1, 4] = np.nan
    ref[2, 7] = np.inf
    # signals are checked in argument order: theta_ref (run 2) is reported first
    with pytest.raises(ParameterError, match=r"theta_ref is not finite at t = 0.7 s in run \(2,\)"):
        tracking_cost(t, ref, 0.0 * t, ff, 1.0)
    c = tracking_cost(t, ref, 0.0 * t, ff, 1.0, nonfinite="inf")
    assert c[0] == 0.0 and np.isinf(c[1]) and np.isinf(c[2])
    ref[2, 7] = 0.0
    with pytest.raises(ParameterError, match=r"f_fight is not finite at t = 0.4 s in run \(1,\)"):
        tracking_cost(t, ref, 0.0 * t, ff, 1.0)
    # outside the window the NaN is not integrated and does not matter
    assert tracking_cost(t, ref, 0.0 * t, ff, 1.0, window=(0.5, 1.0))[1] == 0.0


@pytest.mark.parametrize("kwargs, match", [
    (dict(t=[0.0]), "t has shape"),
    (dict(t=[0.0, 1.0, 1.0]), "not strictly increasing at index 1"),
    (dict(t=[0.0, np.nan, 2.0]), "non-finite"),
    (dict(weight_ff=-1.0), "weight_ff = -1.0 mrad s/kN"),
    (dict(weight_ff=np.inf), "weight_ff"),
    (dict(theta_c=np.zeros(4)), "theta_c has shape"),
    (dict(theta_c=np.zeros((2, 3)), f_fight=np.zeros((3, 3))), "do not broadcast"),
    (dict(window=(2.0, 1.0)), "window"),
    (dict(window=(0.1, 0.2)), "0 samples"),
    (dict(window=3.0), "window"),
    (dict(nonfinite="skip"), "nonfinite"),
    (dict(t_origin=np.nan), "t_origin"),
])
def test_bad_inputs(kwargs, match):
    kw = dict(t=[0.0, 1.0, 2.0], theta_ref=np.zeros(3), theta_c=np.zeros(3),
              f_fight=np.zeros(3), weight_ff=1.0)
    kw.update(kwargs)
    n = len(kw["t"])
    for k in ("theta_ref", "theta_c", "f_fight"):
        if k not in kwargs:
            kw[k] = np.zeros(n)
    with pytest.raises(ParameterError, match=match):
        tracking_cost(kw.pop("t"), kw.pop("theta_ref"), kw.pop("theta_c"), kw.pop("f_fight"),
                      kw.pop("weight_ff"), **kw)
