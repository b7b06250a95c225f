"""Edges of the per-sample conditions behind the counted metrics, and of the cost window.

Exactly at, one ulp inside and one ulp outside each documented edge:

- plant limit flags (``time_at_limit_*_s``; docs/model.md, section 'Limits'): commanded
  ``|u_sv| > i_sv,max``, ``|k_sv sat(u_sv, i_sv,max)| > x_sv,max``, ``|u_m| > u_m,max``
  (strict: a command exactly at its limit is not limited), ``|i_m| >= i_m,max``
  (inclusive: the current limiter holds the current *at* the limit);
- anti-windup (``anti_windup_*_s``; docs/model.md, section 'PID'): held when
  ``|u_total| >= u_max`` and ``(K_i e dt) u_total > 0`` ("at or beyond its limit and the
  increment would push it further");
- fuzzy input limiting (``fuzzy_inputs_limited_*``; ``fuzzy.core.limit``: limited if
  outside the closed span ``[lo, hi]`` of the outermost peaks);
- the tuning cost's window (``tracking_cost(window=(a, b))``: samples with
  ``a <= t <= b``, at least two).

All numbers are binary-exact (powers of two), so "at the edge" is bit-equal.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hasctl.controllers.fuzzy.core import limit
from hasctl.controllers.kernels.pid import pid_integrate
from hasctl.errors import ParameterError
from hasctl.plant.rhs import limit_flags
from hasctl.tuning.cost import tracking_cost

INF = math.inf


def _up(x):
    return math.nextafter(x, INF)


def _down(x):
    return math.nextafter(x, -INF)


# binary-exact limits: valve gain 2^-12 m/A, current 0.5 A, stroke 2^-14 m (= gain x 0.25 A,
# so the stroke limit acts below the current limit), voltage 256 V, motor current 32 A
KSV, ISV, XSV, UM, IM = 2.0 ** -12, 0.5, 2.0 ** -14, 256.0, 32.0


def _flags(u_sv=0.0, u_m=0.0, i_m=0.0, isv=ISV, limits=True):
    return limit_flags(u_sv, u_m, i_m, KSV, isv, XSV, UM, IM, limits)


# mutation: rhs.limit_flags f0 abs(u_sv) > isv_max -> >= -> fails
# mutation: rhs.limit_flags f2 abs(u_m) > um_max -> >= -> fails
# mutation: rhs.limit_flags f3 abs(i_m) >= im_max -> > -> fails
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_limit_flags_at_their_edges(sign):
    # valve current: strict (at the limit the valve still gets what was commanded).
    # Stroke limit raised out of the way (isv = 0.2 A < 0.25 A: k_sv sat(u) <= k_sv 0.2 < x_max)
    for u, want in ((0.2, 0.0), (_up(0.2), 1.0), (_down(0.2), 0.0)):
        assert _flags(u_sv=sign * u, isv=0.2) == (want, 0.0, 0.0, 0.0), u
    # motor voltage: strict
    for u, want in ((UM, 0.0), (_up(UM), 1.0), (_down(UM), 0.0)):
        assert _flags(u_m=sign * u) == (0.0, 0.0, want, 0.0), u
    # motor current: inclusive (|i_m| >= i_max: the limiter holds i_m at the limit)
    for i, want in ((IM, 1.0), (_up(IM), 1.0), (_down(IM), 0.0)):
        assert _flags(i_m=sign * i) == (0.0, 0.0, 0.0, want), i


# mutation: rhs.limit_flags f1 abs(ksv * _sat(u_sv, isv_max)) > xsv_max -> >= -> fails
# mutation: rhs.limit_flags f1 _sat(u_sv, isv_max) -> u_sv -> fails
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_spool_stroke_flag_at_its_edge_and_after_the_current_limit(sign):
    # k_sv u = 2^-12 x 0.25 = 2^-14 = x_max exactly at u = 0.25 A: strict, not limited
    assert _flags(u_sv=sign * 0.25) == (0.0, 0.0, 0.0, 0.0)
    assert _flags(u_sv=sign * _up(0.25)) == (0.0, 1.0, 0.0, 0.0)
    assert _flags(u_sv=sign * _down(0.25)) == (0.0, 0.0, 0.0, 0.0)
    # both: 0.6 A > 0.5 A saturates to 0.5 A, then 2^-13 m > 2^-14 m
    assert _flags(u_sv=sign * 0.6) == (1.0, 1.0, 0.0, 0.0)
    # current limit below 0.25 A: the saturated current can never reach the stop
    # (docs/model.md: 'inactive unless the current limit is raised')
    assert _flags(u_sv=sign * 10.0, isv=0.25) == (1.0, 0.0, 0.0, 0.0)
    assert _flags(u_sv=sign * 10.0, isv=_up(0.25)) == (1.0, 1.0, 0.0, 0.0)


def test_limit_flags_off_without_limits():
    assert _flags(u_sv=10.0, u_m=1e4, i_m=1e3, limits=False) == (0.0, 0.0, 0.0, 0.0)


# mutation: pid.pid_integrate abs(u_total) >= u_max -> > -> fails
# mutation: pid.pid_integrate inc * u_total > 0.0 -> >= 0.0 -> fails
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_anti_windup_at_the_limit(sign):
    i0, e, ki, dt = 0.125, sign * 2.0 ** -10, 512.0, 2.0 ** -13   # increment 2^-14 (exact)
    inc = ki * e * dt
    assert inc == sign * 2.0 ** -14
    # exactly at the limit, increment pushing outward: held (docs/model.md: 'at or beyond')
    assert pid_integrate(i0, e, ki, dt, sign * UM, UM, True) == (i0, True)
    assert pid_integrate(i0, e, ki, dt, sign * _up(UM), UM, True) == (i0, True)
    # one ulp inside: integrates (i0 + 2^-14 is exact)
    assert pid_integrate(i0, e, ki, dt, sign * _down(UM), UM, True) == (i0 + inc, False)
    # at the limit but the increment pulls back inside: integrates
    assert pid_integrate(i0, -e, ki, dt, sign * UM, UM, True) == (i0 - inc, False)
    # zero increment (e = 0): (K_i e dt) u = 0 is not '> 0', so not held
    assert pid_integrate(i0, 0.0, ki, dt, sign * UM, UM, True) == (i0, False)
    # limits disabled in the design model: never held
    assert pid_integrate(i0, e, ki, dt, sign * 2 * UM, UM, False) == (i0 + inc, False)


# mutation: fuzzy.core.limit x < lo -> x <= lo -> fails
# mutation: fuzzy.core.limit x > hi -> x >= hi -> fails
def test_fuzzy_input_limit_is_the_closed_span():
    lo, hi = -10.0, 10.0          # the outermost peaks of Table 2
    for x, want in ((lo, (lo, False)), (hi, (hi, False)), (_up(lo), (_up(lo), False)),
                    (_down(hi), (_down(hi), False)), (_down(lo), (lo, True)),
                    (_up(hi), (hi, True)), (0.0, (0.0, False))):
        assert limit(x, lo, hi) == want, x
    v, flag = limit(math.nan, lo, hi)     # documented: a NaN passes through, not limited
    assert math.isnan(v) and flag is False


# ---- the tuning cost's window ------------------------------------------------------

DT = 1.0 / 64.0                  # [s], exact grid t_k = k dt
T = np.arange(129) * DT          # 0 .. 2 s
K = 64                           # spike at t = 1 s
E = 2.0 ** -10                   # [rad] -> 1000/1024 = 0.9765625 mrad (exact)
E_MRAD = 0.9765625


def _cost(window, **kw):
    ref = np.zeros(T.size)
    ref[K] = E                          # |theta_ref - theta_c| = E at sample K only
    ff = np.zeros(T.size)
    ff[K] = 2048.0                      # |F_fight| = 2.048 kN at sample K only
    return tracking_cost(T, ref, np.zeros(T.size), ff, 1.0, window=window, return_terms=True,
                         **kw)


# mutation: cost.py mask = (t >= a) & (t <= b) -> (t > a) & (t <= b) -> fails
# mutation: cost.py mask = (t >= a) & (t <= b) -> (t >= a) & (t < b) -> fails
def test_cost_window_edges_are_inclusive():
    tk = T[K]
    # the spike as the window's first sample: only the interval to its right sees it, with
    # trapezoid weight dt/2; ITAE weight t_K - t_origin (t_origin = t[0] = 0, not the
    # window start)
    first = _cost((tk, 1.5))
    assert first["itae_mrad_s2"] == tk * E_MRAD * DT / 2            # exact binary products
    assert first["iaf_kN_s"] == pytest.approx(2.048 * DT / 2, rel=1e-15)   # 2048e-3: 1 rounding
    # the spike as the window's last sample: the interval to its left, same weight
    last = _cost((0.5, tk))
    assert last["itae_mrad_s2"] == tk * E_MRAD * DT / 2
    # one ulp past the spike on either side: the spike's sample is outside, nothing seen
    for w in ((_up(tk), 1.5), (0.5, _down(tk))):
        c = _cost(w)
        assert c["itae_mrad_s2"] == 0.0 and c["iaf_kN_s"] == 0.0, w
    # inside: both neighbouring intervals, dt/2 each
    assert _cost((0.5, 1.5))["itae_mrad_s2"] == tk * E_MRAD * DT
    # origin moved to the window start: weight t_K - t_origin = 0 at the first sample
    assert _cost((tk, 1.5), t_origin=tk)["itae_mrad_s2"] == 0.0


# mutation: cost.py mask.sum() < 2 -> mask.sum() < 3 -> fails
def test_cost_window_needs_two_samples_exactly():
    a, b = T[10], T[11]
    c = _cost((a, b))                    # two samples: allowed, spike outside -> 0
    assert c["itae_mrad_s2"] == 0.0
    for w in ((a, _down(b)), (_up(a), b)):
        with pytest.raises(ParameterError, match="holds 1 samples"):
            _cost(w)
    with pytest.raises(ParameterError, match="allowed start < end"):
        _cost((b, b))
