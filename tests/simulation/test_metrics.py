"""Edges of the metric regions, by hand, for both metric implementations.

The regions of :mod:`hasctl.simulation.metrics` (module docstring): *before the load*
``t < t_on``, *load region* ``t >= t_on``, and the pre-load window
``t_on - 0.5 <= t < t_on`` of ``load_extra_deviation_mrad``. Each test puts one spike in
every signal at one sample (baseline exactly zero elsewhere) just before, exactly at and
just after each edge, and checks every metric against values written out by hand from
the definitions, for the numpy implementation (:func:`compute_metrics`, from arrays) and
the compiled in-loop one (:func:`accumulate` sample by sample, then
:func:`finish_metrics`).

The grid is binary-exact: ``dt = 1/64 s``, ``t_k = k dt`` for ``k = 0 .. 127`` (2 s),
``t_on = 1 s`` (sample 64) and ``t_on - 0.5 = 0.5 s`` (sample 32) are exact doubles, so
"exactly at the edge" means bit-equal times and the region of every sample is decided by
its index alone: before = ``k < 64`` (64 samples), load region = ``k >= 64`` (64
samples), pre-load window = ``32 <= k < 64`` (32 samples), whole run 128 samples.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hasctl.simulation.layout import COUNT_NAMES, N_COUNTS
from hasctl.simulation.metrics import (
    accumulate,
    compute_metrics,
    finish_metrics,
    new_accumulators,
)

DT = 1.0 / 64.0               # [s], exact
N = 128                       # samples (2 s)
T = np.arange(N) * DT         # exact multiples of 2^-6 [s]
K_ON = 64                     # index of t_on
T_ON = 1.0                    # [s] == T[K_ON] bit for bit
K_PRE = 32                    # index of t_on - 0.5 == 0.5 s
R_C = 0.125                   # lever arm [m] (2^-3: x = theta r_c is exact)

# spike amplitudes, chosen so that the unit conversions are exact or one rounding away
E_RAD = 2.0 ** -9             # tracking error [rad] -> 1000 / 512 = 1.953125 mrad (exact)
E_MRAD = 1.953125
F_N = 4096.0                  # force fight [N] -> 4.096 kN (one rounding of * 1e-3)
F_KN = 4.096
S_M = 2.0 ** -20              # sync error [m] -> 1e6 / 2^20 = 0.95367431640625 um (exact)
S_UM = 0.95367431640625
U_SV = 0.25                   # valve current [A] (exact)
U_M = 96.0                    # motor voltage [V] (exact)
I_M = 12.0                    # motor current [A] (exact)
LIMITS = (0.5, 128.0, 16.0)   # valve current [A], motor voltage [V], motor current [A] limits
                              # (powers of two or 16: the ratios 0.5, 0.75, 0.75 are exact)

# Tolerance of every hand value: the implementations convert units with one rounding
# (F * 1e-3 is not exact) and form a mean of squares and its square root (two or three
# more roundings), each <= 2^-53 = 1.1e-16 relative: 1e-15 (~9 eps) covers them, while a
# region off by one sample changes a value by 100 % (or by a factor 64/63 ~ 1.6 % for an
# RMS denominator).
REL = 1e-15

METRICS = (
    "initial_force_fight_peak_kN", "load_force_fight_peak_kN", "load_max_deviation_mrad",
    "load_extra_deviation_mrad", "tracking_error_rms_before_load_mrad",
    "tracking_error_max_before_load_mrad", "tracking_error_rms_after_load_mrad",
    "tracking_error_max_after_load_mrad", "force_fight_rms_kN", "sync_error_max_um",
    "sync_error_rms_um", "iae_mrad_s", "itae_mrad_s2", "effort_sha_rms_A", "effort_ema_rms_V",
    "effort_sha_max_A", "effort_ema_max_V", "effort_sha_max_over_limit",
    "effort_ema_max_over_limit", "motor_current_rms_A", "motor_current_max_A",
    "motor_current_max_over_limit")
"""The 22 signal metrics of the module docstring (written out here, not imported)."""


def _signals(k, sign):
    """One spike at sample k in every signal (sign +-1), zero elsewhere.

    Returns the SI arrays: command and surface position at the attachment [m], the two
    actuator forces [N], actuator positions [m], commands [A], [V], motor current [A].
    """
    z = np.zeros(N)
    x_r, x_c, f_s, f_m, x_s, x_m, u_sv, u_m, i_m = (z.copy() for _ in range(9))
    x_c[k] = -sign * E_RAD * R_C        # e = theta_ref - theta_c = sign * E_RAD
    f_s[k] = sign * F_N                 # F_fight = F_s - F_m = sign * F_N
    x_s[k] = sign * S_M                 # x_s - x_m = sign * S_M
    u_sv[k] = -sign * U_SV              # negative peaks count by magnitude
    u_m[k] = sign * U_M
    i_m[k] = -sign * I_M
    return x_r, x_c, f_s, f_m, x_s, x_m, u_sv, u_m, i_m


def _numpy(sig, t_on, counts=None, t=T):
    x_r, x_c, f_s, f_m, x_s, x_m, u_sv, u_m, i_m = sig
    counts = np.zeros(N_COUNTS) if counts is None else counts
    return compute_metrics(t, x_r / R_C, x_c / R_C, f_s - f_m, x_s, x_m, u_sv, u_m, t_on,
                           counts, COUNT_NAMES, DT, i_m=i_m, limits=LIMITS)


def _compiled(sig, t_on, counts=None, t=T):
    x_r, x_c, f_s, f_m, x_s, x_m, u_sv, u_m, i_m = sig
    counts = np.zeros(N_COUNTS) if counts is None else counts
    acc = new_accumulators()
    for k in range(t.size):
        accumulate(acc, t[k], t_on, x_r[k], x_c[k], R_C, f_s[k], f_m[k], x_s[k], x_m[k],
                   u_sv[k], u_m[k], i_m[k])
    return finish_metrics(acc, counts, DT, LIMITS)


IMPLEMENTATIONS = {"compute_metrics": _numpy, "accumulate": _compiled}


def _expected_spike(k):
    """Every metric of a single spike at sample k, by hand from the definitions.

    before = k < 64, after = k >= 64, pre = 32 <= k < 64; a region without the spike
    holds only zeros, so its peak and RMS are 0 (not NaN: the region is not empty).
    """
    before = k < K_ON
    after = not before
    pre = K_PRE <= k < K_ON
    e_after = E_MRAD if after else 0.0
    return {
        "initial_force_fight_peak_kN": F_KN if before else 0.0,
        "load_force_fight_peak_kN": F_KN if after else 0.0,
        "load_max_deviation_mrad": e_after,
        # max |e| in the load region minus max |e| over the 0.5 s before the load
        "load_extra_deviation_mrad": e_after - (E_MRAD if pre else 0.0),
        # RMS over 64 samples of which one is E: sqrt(E^2 / 64) = E / 8
        "tracking_error_rms_before_load_mrad": E_MRAD / 8 if before else 0.0,
        "tracking_error_max_before_load_mrad": E_MRAD if before else 0.0,
        "tracking_error_rms_after_load_mrad": E_MRAD / 8 if after else 0.0,
        "tracking_error_max_after_load_mrad": e_after,
        # whole-run RMS over 128 samples: value / sqrt(128)
        "force_fight_rms_kN": F_KN / math.sqrt(128),
        "sync_error_max_um": S_UM,
        "sync_error_rms_um": S_UM / math.sqrt(128),
        # rectangle rule: one sample of height E, width dt; ITAE weights it with t_k = k dt
        "iae_mrad_s": E_MRAD * DT,
        "itae_mrad_s2": k * DT * E_MRAD * DT,
        "effort_sha_rms_A": U_SV / math.sqrt(128),
        "effort_ema_rms_V": U_M / math.sqrt(128),
        "effort_sha_max_A": U_SV,
        "effort_ema_max_V": U_M,
        "effort_sha_max_over_limit": 0.5,          # 0.25 A / 0.5 A
        "effort_ema_max_over_limit": 0.75,         # 96 V / 128 V
        "motor_current_rms_A": I_M / math.sqrt(128),
        "motor_current_max_A": I_M,                # the magnitude of a negative spike
        "motor_current_max_over_limit": 0.75,      # 12 A / 16 A
    }


def _check(got, want):
    assert set(METRICS) <= set(got)
    for name in METRICS:
        assert math.isclose(got[name], want[name], rel_tol=REL, abs_tol=0.0), \
            f"{name}: got {got[name]!r}, hand value {want[name]!r}"


EDGES = {
    "first": 0,
    "window_start-1": K_PRE - 1,       # t = 0.484375 s: before the load, outside the window
    "window_start": K_PRE,             # t = t_on - 0.5 exactly: inside the window
    "window_start+1": K_PRE + 1,
    "onset-1": K_ON - 1,               # last sample before the load (inside the window)
    "onset": K_ON,                     # t = t_on exactly: load region
    "onset+1": K_ON + 1,
    "last": N - 1,                     # t_end: load region (t_on <= t <= t_end)
}


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("edge", EDGES)
def test_single_spike_at_region_edges(impl, sign, edge):
    k = EDGES[edge]
    assert T[K_ON] == T_ON and T[K_PRE] == T_ON - 0.5   # the edges are on the grid, exactly
    got = IMPLEMENTATIONS[impl](_signals(k, sign), T_ON)
    _check(got, _expected_spike(k))


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_extra_deviation_takes_the_window_maximum(impl):
    """Two spikes: a smaller one in the load region, a larger one at the window's first
    sample, and a still larger one just before the window (which must not count)."""
    sig = [np.zeros(N) for _ in range(9)]
    x_c = sig[1]
    x_c[K_PRE - 1] = -4 * E_RAD * R_C     # 4E at t = 0.484 s: outside the window
    x_c[K_PRE] = -2 * E_RAD * R_C         # 2E at t = t_on - 0.5: the window's maximum
    x_c[K_ON] = -3 * E_RAD * R_C          # 3E at t = t_on
    m = IMPLEMENTATIONS[impl](sig, T_ON)
    # load_extra = max_after - max_pre = 3E - 2E = E; the 4E spike is the max before the load
    assert math.isclose(m["load_extra_deviation_mrad"], E_MRAD, rel_tol=REL)
    assert math.isclose(m["load_max_deviation_mrad"], 3 * E_MRAD, rel_tol=REL)
    assert math.isclose(m["tracking_error_max_before_load_mrad"], 4 * E_MRAD, rel_tol=REL)
    # before: sqrt((16 + 4) E^2 / 64); after: sqrt(9 E^2 / 64)
    assert math.isclose(m["tracking_error_rms_before_load_mrad"], E_MRAD * math.sqrt(20) / 8,
                        rel_tol=REL)
    assert math.isclose(m["tracking_error_rms_after_load_mrad"], 3 * E_MRAD / 8, rel_tol=REL)
    # IAE = (4 + 2 + 3) E dt; ITAE = (4 * 31 + 2 * 32 + 3 * 64) E dt^2
    assert math.isclose(m["iae_mrad_s"], 9 * E_MRAD * DT, rel_tol=REL)
    assert math.isclose(m["itae_mrad_s2"], (4 * 31 + 2 * 32 + 3 * 64) * E_MRAD * DT * DT,
                        rel_tol=REL)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_window_clipped_at_the_start_of_the_run(impl):
    """t_on = 0.25 s (sample 16): the window [t_on - 0.5, t_on) starts before t = 0, so it
    holds samples 0..15, and a spike at sample 0 is in it."""
    sig = _signals(0, 1.0)
    x_c = sig[1]
    x_c[20] = -2 * E_RAD * R_C                     # 2E in the load region (t = 0.3125 s)
    m = IMPLEMENTATIONS[impl](sig, 0.25)
    assert math.isclose(m["load_extra_deviation_mrad"], 2 * E_MRAD - E_MRAD, rel_tol=REL)
    # before: 16 samples, one spike E: sqrt(E^2/16) = E/4; after: 112 samples, one 2E spike
    assert math.isclose(m["tracking_error_rms_before_load_mrad"], E_MRAD / 4, rel_tol=REL)
    assert math.isclose(m["tracking_error_rms_after_load_mrad"], 2 * E_MRAD / math.sqrt(112),
                        rel_tol=REL)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_empty_regions_are_nan(impl):
    sig = _signals(K_ON, 1.0)
    # t_on = 0: nothing before the load (t < 0 holds no sample), no pre-load window
    m = IMPLEMENTATIONS[impl](sig, 0.0)
    for name in ("initial_force_fight_peak_kN", "tracking_error_rms_before_load_mrad",
                 "tracking_error_max_before_load_mrad"):
        assert math.isnan(m[name]), name
    # an empty window subtracts 0 (docstring: "minus max |e| over the 0.5 s before")
    assert math.isclose(m["load_extra_deviation_mrad"], E_MRAD, rel_tol=REL)
    assert math.isclose(m["tracking_error_rms_after_load_mrad"], E_MRAD / math.sqrt(128),
                        rel_tol=REL)
    # t_on after the last sample (t_end = 127/64 s): the load region is empty
    m = IMPLEMENTATIONS[impl](sig, 2.0)
    for name in ("load_force_fight_peak_kN", "load_max_deviation_mrad",
                 "load_extra_deviation_mrad", "tracking_error_rms_after_load_mrad",
                 "tracking_error_max_after_load_mrad"):
        assert math.isnan(m[name]), name
    assert math.isclose(m["initial_force_fight_peak_kN"], F_KN, rel_tol=REL)
    # the whole-run metrics do not depend on t_on
    assert math.isclose(m["force_fight_rms_kN"], F_KN / math.sqrt(128), rel_tol=REL)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_count_metrics_by_name(impl):
    """counts -> time at each limit [s] = count dt, limited fuzzy inputs = count (int),
    anti-windup time [s] = count dt; the names written out by hand."""
    counts = np.arange(1.0, N_COUNTS + 1.0)     # 1, 2, ..., 14 in COUNT_NAMES order
    want = {
        "time_at_limit_isv_s": 1 * DT, "time_at_limit_xsv_s": 2 * DT,
        "time_at_limit_um_s": 3 * DT, "time_at_limit_im_s": 4 * DT,
        "fuzzy_inputs_limited_pos_e_sha": 5, "fuzzy_inputs_limited_pos_de_sha": 6,
        "fuzzy_inputs_limited_pos_e_ema": 7, "fuzzy_inputs_limited_pos_de_ema": 8,
        "fuzzy_inputs_limited_force_e_sha": 9, "fuzzy_inputs_limited_force_de_sha": 10,
        "fuzzy_inputs_limited_force_e_ema": 11, "fuzzy_inputs_limited_force_de_ema": 12,
        "anti_windup_sha_s": 13 * DT, "anti_windup_ema_s": 14 * DT,
    }
    m = IMPLEMENTATIONS[impl](_signals(0, 1.0), T_ON, counts=counts)
    assert set(m) == set(METRICS) | set(want)
    for name, v in want.items():
        assert m[name] == v, name        # count * 2^-6 is exact; the counts are integers
        assert isinstance(m[name], int if name.startswith("fuzzy") else float), name


@pytest.mark.parametrize("t_on", [1.0, 1.23456789])   # on the grid / between samples
def test_implementations_agree_on_random_signals(t_on):
    """compute_metrics (numpy) and accumulate + finish_metrics (compiled, Kahan sums) on
    20000 random samples at dt = 1e-4 s."""
    rng = np.random.default_rng(20240611)
    n, dt = 20_000, 1e-4
    t = np.arange(n) * dt
    x_r = 1e-3 * rng.standard_normal(n)
    x_c = x_r + 1e-5 * rng.standard_normal(n)
    f_s = 2e3 + 1e3 * rng.standard_normal(n)
    f_m = 2e3 + 1e3 * rng.standard_normal(n)
    x_s = x_c + 1e-5 * rng.standard_normal(n)
    x_m = x_c + 1e-5 * rng.standard_normal(n)
    u_sv = 0.05 * rng.standard_normal(n)
    u_m = 50.0 * rng.standard_normal(n)
    i_m = 20.0 * rng.standard_normal(n)
    counts = rng.integers(0, 100, N_COUNTS).astype(float)
    a = compute_metrics(t, x_r / R_C, x_c / R_C, f_s - f_m, x_s, x_m, u_sv, u_m, t_on,
                        counts, COUNT_NAMES, dt, i_m=i_m, limits=LIMITS)
    acc = new_accumulators()
    for k in range(n):
        accumulate(acc, t[k], t_on, x_r[k], x_c[k], R_C, f_s[k], f_m[k], x_s[k], x_m[k],
                   u_sv[k], u_m[k], i_m[k])
    b = finish_metrics(acc, counts, dt, LIMITS)
    assert set(a) == set(b)
    for name in a:
        # maxima are the same doubles; the sums of non-negative terms differ by the
        # summation error: numpy's pairwise sum is within ceil(log2 n) eps = 15 x 1.1e-16
        # = 1.7e-15 relative, the compensated sum within ~2 eps; the square root halves
        # it: 2e-15 relative (a wrong region or definition differs by > 1e-3)
        assert math.isclose(a[name], b[name], rel_tol=2e-15), (name, a[name], b[name])
    # the random signals populate every region (non-trivial comparison)
    assert a["tracking_error_rms_before_load_mrad"] > 0 and a["load_extra_deviation_mrad"] != 0
