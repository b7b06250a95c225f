"""The compiled engine's in-loop metrics: every sample reaches the accumulators and counters.

``tests/simulation/test_metrics.py`` pins the region edges of :func:`accumulate` and
:func:`compute_metrics` on synthetic signals. This file pins the *engine's* side of the
in-loop path (:func:`hasctl.simulation.compiled_loop._run_chunk`): that it calls
:func:`accumulate` once per sample with the sample time ``t = k dt``, the load onset
``t_on = load.start_time`` and the same signals it logs, across its 5000-sample chunk
boundary, and that the per-sample counters (limits, limited fuzzy inputs, anti-windup)
count exactly the samples whose documented condition holds (docs/model.md, section
'Limits': commanded ``|u_sv| > i_sv,max``, ``|k_sv sat(u_sv)| > x_sv,max``,
``|u_m| > u_m,max``, ``|i_m| >= i_m,max``; section 'PID': held when ``|u_total| >= u_max``
and ``K_i e dt u_total > 0``).

The expected sample counts are written out by hand from the time grid; the expected
counter values are recomputed here with numpy from the logged signals and the documented
rules (not from the engine's own flags).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hasctl import TABLE5
from hasctl.controllers.fuzzy import POSITION
from hasctl.controllers.strategies import STRATEGIES
from hasctl.simulation import SCENARIOS, JerkLoad, simulate
from hasctl.simulation.layout import A_NA, A_NALL, A_NB, A_NPRE, COUNT_NAMES

DT = 1e-4                   # [s] (10 kHz, the scenarios' rate)
N = 8000                    # 0.8 s: two engine chunks (5000 + 3000 samples)
T_ON = 0.6                  # load onset [s]; the window starts at t_on - 0.5 = 0.1 s (in
#                             binary 0.6 - 0.5 = 0.09999999999999998); both edges fall
#                             cleanly between grid samples or on them (asserted below)
SCEN = SCENARIOS["step"].replace(duration=0.8, load=JerkLoad(start_time=T_ON, hold_time=0.05))
# limits lowered so that the valve-current, voltage and motor-current limits and both
# anti-windups act during the 3 mm step (the spool stop needs the current limit raised: STROKE)
LIMITED = TABLE5.replace(sha__max_current=0.1, ema__max_voltage=15.0, ema__max_current=10.0)
STROKE = TABLE5.replace(sha__max_current=0.3)    # current limit above k_sv x 0.25 A: stroke


@pytest.fixture(scope="module")
def runs():
    return {
        "pid": simulate(SCEN, STRATEGIES["pid"]),
        "limited": simulate(SCEN, STRATEGIES["pid"], params=LIMITED),
        "limited_decimated": simulate(SCEN, STRATEGIES["pid"], params=LIMITED, log_every=7),
        "stroke": simulate(SCEN, STRATEGIES["pid-hand-tuned"], params=STROKE),
        # raw 3 mm step into the fuzzy position schedulers with g_e = 1e4 1/m: |g_e e| = 30
        # > 10 at the start
        "fuzzy": simulate(SCEN, STRATEGIES["intelligent-hand-tuned"].replace(
            trajectory=False, feedforward=False)),
    }


def test_time_grid_is_exact():
    # the hand counts below rely on these products being exact (no sample on the wrong side)
    assert 6000 * DT == T_ON and 5999 * DT < T_ON          # onset: sample 6000 exactly
    assert 1000 * DT >= T_ON - 0.5 > 999 * DT              # window: from sample 1000
    assert SCEN.n_samples == N and SCEN.dt == DT


# mutation: compiled_loop._run_chunk accumulate(acc, t, ...) -> (acc, t + dt, ...) -> fails
# mutation: engine.simulate k1 = min(n, k0 + _CHUNK) -> min(n - 1, k0 + _CHUNK) -> fails
# mutation: compiled_loop._run_chunk t_on = l0 -> t_on = l0 + dt -> fails
@pytest.mark.parametrize("key", ["pid", "limited", "limited_decimated"])
def test_every_sample_reaches_the_accumulators(runs, key):
    acc = runs[key].accumulators
    # samples k = 0 .. 7999, t = k dt: before t < 0.6 -> k < 6000 (6000 samples),
    # load region k >= 6000 (2000), window 0.1 <= t < 0.6 -> 1000 <= k < 6000 (5000)
    assert (acc[A_NB], acc[A_NA], acc[A_NPRE], acc[A_NALL]) == (6000.0, 2000.0, 5000.0, 8000.0)


# mutation: compiled_loop._run_chunk accumulate(..., x[IX_XC], ...) -> x[IX_XS] -> fails
# mutation: compiled_loop._run_chunk accumulate(acc, t + dt, ...), t_on = l0 + dt -> fail (as above)
@pytest.mark.parametrize("key", ["pid", "limited", "stroke", "fuzzy"])
def test_in_loop_metrics_equal_the_log_metrics(runs, key):
    """r.metrics() (accumulated in the loop) vs r.log_metrics() (numpy on the full-rate
    log): the engine must feed accumulate the signals it logs, at the times it logs."""
    r = runs[key]
    a, b = r.metrics(), r.log_metrics()
    assert set(a) == set(b)
    for name in a:
        # maxima are the same doubles; sums of 8000 non-negative terms (compensated in the
        # loop, pairwise in numpy) agree to ~13 eps = 1.5e-15 relative; 4e-15 leaves room
        # for the square root and the unit scalings, while a signal shifted by one sample
        # or taken from the wrong state moves a metric by >= 1e-5 relative
        assert math.isclose(a[name], b[name], rel_tol=4e-15, abs_tol=0.0), (
            name, a[name], b[name])


def test_decimated_log_keeps_every_sample_in_the_metrics(runs):
    full, dec = runs["limited"], runs["limited_decimated"]
    # the loop is the same with or without logging: accumulators and counters bit-equal
    assert np.array_equal(full.accumulators, dec.accumulators)
    assert np.array_equal(full.counts, dec.counts)
    assert full.metrics() == dec.metrics()
    assert dec.t.size == (N - 1) // 7 + 1 == 1143       # rows k = 0, 7, ..., 7994


def _log_counts(r):
    """The counters recomputed with numpy from the logged signals and the documented rules."""
    p = r.params
    u_sv, u_m, i_m = r.raw("u_sv"), r.raw("u_m"), r.raw("i_m")
    isv, xsv, um, im = (p.sha.max_current, p.sha.max_spool_stroke, p.ema.max_voltage,
                        p.ema.max_current)
    c = {
        "lim_isv": np.abs(u_sv) > isv,
        "lim_xsv": np.abs(p.sha.valve_gain * np.clip(u_sv, -isv, isv)) > xsv,
        "lim_um": np.abs(u_m) > um,
        "lim_im": np.abs(i_m) >= im,
    }
    # anti-windup of the position integrators (pid strategies: no force loop): error
    # e = x_ref - x_own, increment K_i e dt with the gain of the sample, held when
    # |u_total| >= u_max and the increment pushes u further out
    for act, u, x, ki, umax in (("sha", u_sv, r.raw("x_s"), r.raw("Ki_sha"), isv),
                                ("ema", u_m, r.raw("x_m"), r.raw("Ki_ema"), um)):
        inc = ki * (r.raw("x_ref") - x) * r.scenario.dt
        c[f"aw_{act}"] = (np.abs(u) >= umax) & (inc * u > 0)
    return {k: int(np.count_nonzero(v)) for k, v in c.items()}


# mutation: compiled_loop._run_chunk counts[K_LIM0 + 1] += c1 -> += c2 -> fails
# mutation: rhs.limit_flags abs(i_m) >= im_max -> > -> fails (the limiter holds i_m at
#   exactly 10 A, so the inclusive edge matters in a real run)
# (rhs.limit_flags abs(u_sv) > isv_max -> >= survives here: no sample sits exactly at
#   0.1 A; tests/controllers/test_limits.py pins that edge)
@pytest.mark.parametrize("key", ["limited", "stroke"])
def test_limit_and_anti_windup_counts_follow_the_documented_rules(runs, key):
    r = runs[key]
    got = dict(zip(COUNT_NAMES, r.counts.tolist(), strict=True))
    want = _log_counts(r)
    for name, n in want.items():
        assert got[name] == n, (name, got[name], n)      # integer counts: exact
    m = r.metrics()
    for lim in ("isv", "xsv", "um", "im"):
        # count x dt [s]: one rounding of an integer times 1e-4
        assert m[f"time_at_limit_{lim}_s"] == pytest.approx(want[f"lim_{lim}"] * DT,
                                                            rel=1e-15)
    # the scenario exercises what it claims to (the counts are not trivially zero)
    active = [k for k, n in want.items() if n > 0]
    if key == "limited":
        assert set(active) == {"lim_isv", "lim_um", "lim_im", "aw_sha", "aw_ema"}
    else:
        assert {"lim_xsv"} <= set(active) and want["lim_xsv"] > want["lim_isv"]


# mutation: compiled_loop._run_chunk counts[K_FZ0 + q] += out[O_FZ0 + q] -> out[O_FZ0] -> fails
# mutation: compiled_loop._run_chunk counts[K_LIM0 + 1] += c1 -> += c2 -> fails
def test_every_counter_equals_its_logged_flags(runs):
    """Counter of each name = number of logged samples with that flag set (full-rate log),
    for the limit, fuzzy-limited and anti-windup blocks alike."""
    for key in ("limited", "stroke", "fuzzy"):
        r = runs[key]
        for name, c in zip(COUNT_NAMES, r.counts, strict=True):
            assert c == np.sum(r.raw(name)), (key, name)


# mutation: kernels/step out[O_FZ0] = 1.0 if fz0 -> if fz1 (flag of the wrong input) -> fails
# (fuzzy.core.limit x > hi -> x >= hi survives here: no g_e e exactly at 10;
#   tests/controllers/test_limits.py pins that edge)
def test_fuzzy_limited_count_of_the_position_error(runs):
    """Position error input of the SHA scheduler, limited when g_e e is outside the span
    of the outermost peaks, at scheduler samples only (every 10th: 1 kHz at 10 kHz)."""
    r = runs["fuzzy"]
    st = r.strategy
    (lo, hi), _ = POSITION.limits()
    assert (lo, hi) == (-10.0, 10.0)      # Table 2: peaks of NB, PB at -10, 10
    assert st.scaling.g_e == 1e4
    e = st.scaling.g_e * (r.raw("x_ref") - r.raw("x_s"))
    k = np.arange(N)
    every = round(1.0 / (DT * st.schedule_rate))
    assert every == 10
    want = int(np.count_nonzero(((e < lo) | (e > hi)) & (k % every == 0)))
    got = r.metrics()["fuzzy_inputs_limited_pos_e_sha"]
    assert isinstance(got, int) and got == want and want > 0
