"""Sine-stream estimation (hasctl.analysis.sweep) against independent numbers.

- the estimator on a synthetic sampled-data loop (no plant physics: two first-order
  discrete filters simulated with scipy.signal.lfilter) recovers ``L = C P`` to 1e-6;
- the discrete-time linear prediction, assembled here by hand for a scalar loop, matches
  ``loop_response``; its continuous limit matches ``broken_loop`` (both the one loop
  assembler's; tests/analysis/test_sweep_predict.py checks them against
  ``control.interconnect``);
- at small amplitude the estimate of the nonlinear loop equals the discrete-time linear
  prediction within 0.1 dB and 0.5 deg up to 0.2 x Nyquist, both loops;
- with a deliberately small valve-current limit, ``|L_hat| = N(A / i_lim) |L|`` with the
  describing function of a saturation (hand formula) within a derived bound.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from hasctl import TABLE5
from hasctl.analysis.sweep import (
    first_harmonic_ratio,
    harmonics,
    loop_response,
    sine_stream,
    snap_frequency,
)
from hasctl.controllers.design import DesignModel
from hasctl.controllers.strategies import get_strategy
from hasctl.plant.options import PlantOptions

DT = 1e-4
GAINS = get_strategy("pid").gains


def test_harmonics_of_a_known_signal():
    m, periods = 100, 3
    k = np.arange(m * periods)
    th = 2 * np.pi * k / m
    x = 2.0 * np.sin(th + 0.3) + 0.5 * np.cos(3 * th) + 7.0   # offset is bin 0, not read
    h = harmonics(x, m, periods, 4)
    # A sin(theta + phi) = Re(-j A e^{j phi} e^{j theta})
    assert h[0] == pytest.approx(-2j * np.exp(0.3j), abs=1e-12)
    assert h[1] == pytest.approx(0.0, abs=1e-12)
    assert h[2] == pytest.approx(0.5, abs=1e-12)


def test_estimator_recovers_a_synthetic_loop():
    # u = c + d, y = P(z) u, c = -C(z) z^-1 y: P(z) = 0.2 z^-1 / (1 - 0.9 z^-1),
    # C(z) = 1.5 (1 - 0.5 z^-1) / (1 - 0.95 z^-1). Simulated sample by
    # sample (lfilter state carried), 40 periods of settling (the slowest closed-loop pole
    # |z| < 0.93 leaves 0.93^(40 m) ~ 1e-50), then 2 periods analysed.
    bp, ap = [0.0, 0.2], [1.0, -0.9]
    bc, ac = [1.5, -0.75], [1.0, -0.95]
    for m in (16, 50, 400):
        n = 42 * m
        d = np.sin(2 * np.pi * np.arange(n) / m)
        zp, zc = np.zeros(1), np.zeros(1)
        c = np.zeros(n)
        y_prev = 0.0
        for k in range(n):
            # y_k depends on u up to k-1 (strictly proper P): known before c_k
            ck, zc = scipy.signal.lfilter(bc, ac, [-y_prev], zi=zc)
            c[k] = ck[0]
            yk, zp = scipy.signal.lfilter(bp, ap, [c[k] + d[k]], zi=zp)
            y_prev = yk[0]
        # lfilter's y after feeding u_k is y_k = 0.9 y_{k-1} + 0.2 u_{k-1}; the controller
        # reads it one step later (c_{k+1} from y_k): the loop is L = C(z) z^-1 P(z)
        z = np.exp(2j * np.pi / m)
        L = (1.5 * (1 - 0.5 / z) / (1 - 0.95 / z)) / z * (0.2 / z / (1 - 0.9 / z))
        last = slice(n - 2 * m, n)
        est, _ = first_harmonic_ratio(-c[last], (c + d)[last], m, 2)
        assert est == pytest.approx(L, rel=1e-6), m


def test_discrete_and_continuous_predictions():
    import control

    from hasctl.analysis.interconnect import broken_loop
    w = np.array([1.0, 30.0, 300.0, 3000.0])
    # continuous: the formula in sweep against python-control's interconnection
    ref = control.frequency_response(broken_loop(gains=GAINS, loop="sha"), w)
    Lc = loop_response("sha", w, GAINS)
    # frdata (python-control 0.10.2; fresp, its deprecated name, in 0.10.1)
    frdata = ref.frdata if hasattr(ref, "frdata") else ref.fresp
    L_pc = np.asarray(frdata)[1, 0, :]                       # output "L"
    assert np.allclose(Lc, L_pc, rtol=1e-8)
    # discrete: tends to the continuous loop as dt -> 0 (ZOH half-sample delay
    # exp(-j w dt / 2) and the Tustin/Euler errors are O(w dt))
    Ld = loop_response("sha", w, GAINS, dt=1e-7)
    assert np.allclose(Ld, Lc, rtol=1e-3)
    # the discrete closed loop's slowest pole, log(z)/dt, against the continuous one
    # (python-control's eigenvalues of the interconnection): O(|s| dt) = 1e-4 apart at
    # 10 kHz; 1e-3 fails for a 0.1 % change of k_i
    from hasctl.analysis.stability import loop_analysis
    from hasctl.analysis.sweep import discrete_closed_loop_poles
    s_c = max(loop_analysis(gains=GAINS).poles, key=lambda p: p.real)
    s_d = max(np.log(discrete_closed_loop_poles(GAINS).astype(complex)) / DT,
              key=lambda p: p.real)
    assert s_d.real == pytest.approx(s_c.real, rel=1e-3)


def test_snap_frequency():
    f, n_p, d = snap_frequency(0.1, 1e4)
    assert n_p % d == 0 and n_p // d >= 128 and f == pytest.approx(1e4 / n_p, rel=1e-15)
    f, n_p, d = snap_frequency(1000.0, 1e4)
    assert (f, n_p, d) == (1000.0, 10, 1)


@pytest.mark.parametrize("loop, amp", [("sha", 0.005), ("ema", 0.5)])
def test_small_amplitude_estimate_matches_the_discrete_loop(loop, amp):
    # 0.005 A and 0.5 V keep every limit inactive (asserted). Tolerances 0.1 dB / 0.5 deg:
    # the settling residue is bounded by the measured change between the last two periods
    # (asserted below 1e-3, i.e. 0.009 dB), harmonic leakage is zero over whole periods
    # of a snapped frequency, and the only other difference is the plant's nonlinearity at
    # this amplitude. The test can fail: against the continuous loop the zero-order hold's
    # half-sample delay w dt / 2 alone exceeds 0.5 deg above 28 Hz (asserted below).
    sw = sine_stream(loop, amp, frequencies=[0.2, 2.0, 20.0, 200.0, 1000.0], workers=2)
    Ld = loop_response(loop, sw.omega, GAINS, dt=DT)
    Lc = loop_response(loop, sw.omega[-2:], GAINS)
    assert np.all(np.abs(np.degrees(np.angle(sw.response[-2:] / Lc))) > 0.5)
    for p, ld in zip(sw.points, Ld, strict=True):
        assert p.limited_fraction == 0.0
        assert p.residue < 1e-3
        db = 20 * np.log10(abs(p.response) / abs(ld))
        deg = np.degrees(np.angle(p.response / ld))
        assert abs(db) < 0.1 and abs(deg) < 0.5, (p.frequency_hz, db, deg)


@pytest.mark.parametrize("loop, amp", [("sha", 0.005), ("ema", 0.5)])
def test_force_loop_strategy_estimate_matches_the_discrete_frozen_loop(loop, amp):
    """The robustness standard's discrete loop with the force loops closed (classical:
    fixed PIDs, trajectory and feed-forward outside the loop at zero command, force
    loops at mid-range K' = 0.5) against the nonlinear loop; tolerances as above."""
    from hasctl.analysis.sweep import strategy_loop_response
    from hasctl.controllers.strategies import STRATEGIES
    st = STRATEGIES["classical"].replace(force_loop=True)
    sw = sine_stream(loop, amp, frequencies=[2.0, 20.0, 200.0], strategy=st, workers=2)
    Ld = strategy_loop_response(loop, sw.omega, st, dt=DT)
    Lp = loop_response(loop, sw.omega, st.gains, dt=DT)       # without the force loops
    # the force loops matter here: leaving them out is off by more than the tolerance
    assert np.any(np.abs(20 * np.log10(np.abs(Ld / Lp))) > 0.1)
    for p, ld in zip(sw.points, Ld, strict=True):
        assert p.limited_fraction == 0.0 and p.residue < 1e-3
        db = 20 * np.log10(abs(p.response) / abs(ld))
        deg = np.degrees(np.angle(p.response / ld))
        assert abs(db) < 0.1 and abs(deg) < 0.5, (p.frequency_hz, db, deg)


def _saturation_df(r):
    """Describing function of a unit-slope saturation at input amplitude r = A / limit."""
    if r <= 1.0:
        return 1.0
    x = 1.0 / r
    return 2.0 / np.pi * (np.arcsin(x) + x * np.sqrt(1.0 - x * x))


def test_valve_current_saturation_follows_the_describing_function():
    # valve current limit 0.01 A in the plant (the controller's design model keeps the
    # nominal 0.2 A, so its anti-windup never acts), 0.05 A injected: the commanded input
    # amplitude A is 4-5x the limit near and above crossover. The plant then sees
    # sat(u); with u = u_1 + w (w the harmonics, RMS delta |U_1| / sqrt 2 by the measured
    # distortion delta), |sat(u) - sat(u_1)| <= |w| pointwise and a record's fundamental
    # coefficient is at most 2 RMS, so |Y_1 - N U_1| <= sqrt(2) delta |U_1|: the bound
    # on | |L_hat|/|L| - N | is sqrt(2) delta (plus the settling residue).
    lim = 0.01
    params = TABLE5.replace(sha__max_current=lim)
    sw = sine_stream("sha", 0.05, frequencies=[10.0, 20.0, 40.0, 80.0], params=params,
                     design=DesignModel(TABLE5, PlantOptions()), workers=2)
    L = loop_response("sha", sw.omega, GAINS, dt=DT)
    for p, lin in zip(sw.points, L, strict=True):
        r = p.input_amplitude / lim
        assert r > 2.0 and p.limited_fraction > 0.5        # the limit does bite
        n = _saturation_df(r)
        bound = np.sqrt(2.0) * p.distortion + p.residue
        assert abs(abs(p.response) / abs(lin) - n) <= bound, (p.frequency_hz, r, n)
        # and the DF explains the drop: without it the estimate is 3-4x off
        assert abs(abs(p.response) / abs(lin) - 1.0) > 10 * bound


def test_cli_sweep_results_json(tmp_path, capsys):
    import json

    from hasctl.cli import main
    out = tmp_path / "sw"
    assert main(["sweep", "--loop", "ema", "--amplitudes", "1,30", "--frequencies",
                 "2,20", "--workers", "1", "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    assert set(res["ema"]) == {"1", "30"}
    for amp in ("1", "30"):
        r = res["ema"][amp]
        assert len(r["frequency_rad_s"]) == 2
        for k in ("estimate", "linear"):
            assert len(r[k]["magnitude_db"]) == len(r[k]["phase_deg"]) == 2
        assert len(r["distortion"]) == 2 and set(r["margins"]) == {"estimate", "linear"}
    # 1 V stays linear (every limit off); 30 V puts the motor-current limit to work at
    # 20 Hz (the measured commanded amplitude 2-3x larger than at 2 Hz, the loop's own)
    assert max(res["ema"]["1"]["limited_fraction"]) == 0.0
    assert max(abs(x) for x in res["ema"]["1"]["difference"]["db"]) < 0.1
    assert (out / "README.md").is_file() and (out / "sweep.png").stat().st_size > 1000
    assert main(["sweep", "--closed", "--strategy", "intelligent", "--frequencies", "1",
                 "--workers", "1", "--out", str(tmp_path / "c")]) == 0
    rc = json.loads((tmp_path / "c" / "results.json").read_text())
    assert rc["closed"]["0.001"]["linear"] is None      # scheduled: no linear prediction
    assert rc["closed"]["0.001"]["closed_loop"]["linear"] is None
    assert "amplitude-dependent" in (tmp_path / "c" / "README.md").read_text()


@pytest.mark.parametrize("argv, message", [
    (["--loop", "sha", "--amplitude", "-1"], "--amplitude = -1 A"),
    (["--loop", "ema", "--amplitudes", "1,x"], "--amplitudes = 'x' is not a number [V]"),
    (["--frequencies", "6000"], "Nyquist"),
    (["--strategy", "pdi"], "did you mean"),
    (["--points", "1"], "--points = 1"),
    (["--dask", "tcp://a:1", "--dask-local", "2"], "--dask and --dask-local exclude"),
    (["--dask-local", "0"], "--dask-local = 0"),
])
def test_cli_sweep_bad_input_one_line(argv, message, capsys):
    from hasctl.cli import main
    assert main(["--validate-only", "sweep", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err


@pytest.mark.slow  # the frequency report with its validation sweep: ~32 s loaded
def test_frequency_report_has_discrete_margins_and_validation(tmp_path):
    import json

    from hasctl.analysis.sweep import discrete_margins
    from hasctl.cli import main
    out = tmp_path / "f"
    assert main(["frequency", "--quick", "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    for loop in ("sha", "ema"):
        d = res["loops"][loop]["discrete"]
        # the continuous keys (the realisation check is of the continuous model only), and
        # the robustness standard's verdict on this loop
        assert set(res["loops"][loop]) - {"discrete", "realisation"} == set(d) - {
            "requirement"}
        rq = d["requirement"]
        assert rq["passed"] == (d["gain_margin_db"] >= 6.0 and d["phase_margin_deg"] >= 45.0
                                and d["closed_loop_stable"])
        # the discrete loop's margin, recomputed on the dense grid (the same function is
        # checked against the hand-assembled loop above); the half-sample delay costs gain
        # margin: discrete below continuous
        m = discrete_margins(loop, GAINS)
        assert d["gain_margin_db"] == pytest.approx(m.gain_margin_db, rel=1e-12)
        assert d["gain_margin_db"] < res["loops"][loop]["gain_margin_db"]
        assert res["validation"][loop]["passed"] is True
    md = (out / "frequency_response.md").read_text()
    assert "## Validation against the nonlinear loop" in md and "| PASS |" in md
    # the broadband comparison is part of every report (quick included, no noise study):
    # the fitted loops' GM/PM within 0.3 dB / 1 deg of the discrete analysis, and the table
    # names the report's own sine-stream validation (its 4-point grid in quick mode)
    assert "## Broadband estimate and fitted model" in md
    assert "sine stream (its 4-point grid)" in md
    for loop in ("sha", "ema"):
        f = res["broadband"][loop]["fit"]
        d = f["margin_difference"]
        assert abs(d["gain_margin_db"]) < 0.3 and abs(d["phase_margin_deg"]) < 1.0
        assert f["rms_error_db"] <= 0.01 and "noise_study" not in res["broadband"][loop]
    assert res["meta"]["figures"]["broadband"] == "broadband_fit.png"


def test_closed_loop_figures_by_hand():
    from hasctl.analysis.sweep import closed_loop_figures
    # first-order T = 1/(1 + s/10): -3.01 dB at 10 rad/s; on a fine log grid the
    # interpolated -3 dB point is 9.977 rad/s (|T|^2 = 1/2 at w = 10 exactly is -3.0103
    # dB, so -3 dB falls at w = 10 sqrt(10^0.3 - 1) = 9.976); peak 0 dB at the lowest w
    w = np.geomspace(0.1, 1000, 2001)
    T = 1.0 / (1.0 + 1j * w / 10.0)
    f = closed_loop_figures(w, T)
    assert f["bandwidth_3db_rad_s"] == pytest.approx(10 * np.sqrt(10 ** 0.3 - 1), rel=1e-5)
    assert f["peak_rad_s"] == w[0]


def test_points_whose_snap_is_not_idempotent():
    """Snapping is not idempotent (0.3427 Hz: N_p = 29283 = 227 x 129; snapping 1e4/29283
    again gives 228 x 128): the analysis takes the run's own N_p and decimation. Found by
    the contract check's default-grid sweep (an IndexError before the fix)."""
    from hasctl.analysis.sweep import frequency_grid, point_scenario
    f_bad = frequency_grid(1e4, 16)[2]
    f1, n1, d1 = snap_frequency(f_bad, 1e4)
    assert snap_frequency(f1, 1e4)[1:] != (n1, d1)          # the case exists
    sc, d = point_scenario("ema", 0.5, f_bad, 1e4)
    assert d == d1 and round(1e4 / sc.injection.frequency) == n1
    sw = sine_stream("ema", 0.5, frequencies=[f_bad], workers=1)
    ld = loop_response("ema", sw.omega, GAINS, dt=DT)[0]
    p = sw.points[0]
    assert p.limited_fraction == 0.0
    # the tolerance of the small-amplitude check above
    assert abs(20 * np.log10(abs(p.response) / abs(ld))) < 0.1
