"""Broadband estimation (multisine, chirp, PRBS) of the nonlinear loop and the fitted model
(hasctl.simulation.excitation, hasctl.analysis.broadband, hasctl.analysis.fit), against
independently derived numbers: the discrete-time loop as implemented, the sine stream,
known rational systems."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from hasctl.analysis.broadband import (
    broadband,
    design_signal,
    estimate_lines,
    periods_to_agree,
    sine_stream_seconds,
)
from hasctl.analysis.fit import fit_frd, fitted_margins, order_report
from hasctl.analysis.sweep import (
    discrete_margins,
    frequency_grid,
    loop_response,
    sine_stream,
    snap_frequency,
)
from hasctl.controllers.strategies import get_strategy
from hasctl.errors import ParameterError
from hasctl.plant.sensor_model import SensorModel
from hasctl.simulation.excitation import (
    Excitation,
    lfsr_sequence,
    multisine,
    periodic_chirp,
    prbs,
    schroeder_phases,
)

DT = 1e-4
GAINS = get_strategy("pid").gains
PEAK = {"sha": 0.05, "ema": 5.0}


def _db_deg(a, b):
    r = np.asarray(a) / np.asarray(b)
    return np.abs(20 * np.log10(np.abs(r))), np.abs(np.degrees(np.angle(r)))


# --- signals ----------------------------------------------------------------------------

def test_schroeder_phases_of_consecutive_harmonics():
    # Schroeder 1970 for K consecutive harmonics: phi_k = -pi k (k - 1) / K (exact ints)
    k = np.arange(1, 21)
    assert np.allclose(schroeder_phases(tuple(k)), -np.pi * k * (k - 1) / 20, atol=1e-12)


def test_multisine_spectrum_is_on_its_lines_only():
    e = multisine(0.5, 3.0, 400.0, per_decade=20)
    x = e.period()
    spec = np.abs(np.fft.rfft(x))
    on = np.zeros(spec.size, dtype=bool)
    on[list(e.lines)] = True
    # equal amplitudes on the lines (rounding only) and nothing elsewhere: an irfft of
    # unit-modulus lines, so the off-line bins are exact zeros up to rounding (1e-12)
    assert np.ptp(spec[on]) < 1e-9 * spec[on].max()
    assert spec[~on].max() < 1e-12 * spec[on].max()
    assert np.max(np.abs(x)) == pytest.approx(1.0)
    # the clipping iterations lower the crest factor below Schroeder's alone
    assert e.crest_factor < multisine(0.5, 3.0, 400.0, per_decade=20, crest=0).crest_factor


def test_prbs_is_maximal_length():
    # a maximal-length sequence of order n: period 2^n - 1, 2^(n-1) ones, and a two-valued
    # periodic autocorrelation of the +-1 sequence: N at lag 0, -1 elsewhere (exact)
    for n in (5, 9, 14):
        b = 2 * lfsr_sequence(n) - 1
        N = 2 ** n - 1
        assert b.size == N and np.sum(b == 1) == 2 ** (n - 1)
        r = np.real(np.fft.ifft(np.abs(np.fft.fft(b)) ** 2))
        assert r[0] == pytest.approx(N) and np.allclose(r[1:], -1.0, atol=1e-6)
    e = prbs(9, 70)
    assert e.samples == 511 * 70 and e.crest_factor == pytest.approx(1.0)


def test_chirp_closes_on_its_period():
    # the phase at T, 2 pi f1 T (f2/f1 - 1) / ln(f2/f1), is a whole number of cycles (to
    # the root finder's 1e-9), so the periodic extension is the sweep restarted in phase
    e = periodic_chirp(2.0, 1.0, 200.0)
    cycles = e.f_start * e.period_s * (e.f_stop / e.f_start - 1) / np.log(e.f_stop / e.f_start)
    assert abs(cycles - round(cycles)) < 1e-9
    assert e.period()[0] == 0.0 and np.max(np.abs(e.period())) == pytest.approx(1.0)
    assert e.sweep_rate_decade_s == pytest.approx(np.log10(e.f_stop / e.f_start) / 2.0)


@pytest.mark.parametrize("bad, message", [
    (lambda: multisine(1.0, 300.2, 300.5), "holds no line"),
    (lambda: prbs(9, 70, f_hi=100.0), "above 0.25 x the clock"),
    (lambda: prbs(33, 2), "PRBS order = 33"),
    (lambda: Excitation("noise", 1e4, 100, (1,)), "excitation.kind"),
    (lambda: Excitation("multisine", 1e4, 100, (60,)), "excitation.lines"),
])
def test_signal_errors_are_one_line(bad, message):
    with pytest.raises(ParameterError) as ei:
        bad()
    assert message in str(ei.value) and "\n" not in str(ei.value)


def test_injection_toml_round_trip():
    from hasctl.simulation.injection import Injection, injection_from_table
    e = design_signal("prbs", order=9, clock=70)
    inj = Injection.broadband("u_m", 2.0, e)
    assert injection_from_table(inj.to_dict(), "test") == inj
    with pytest.raises(ParameterError, match="fundamental"):
        Injection("u_m", 2.0, 1.0, e)


# --- estimator --------------------------------------------------------------------------

def test_estimator_recovers_a_filter_and_matches_scipy_coherence():
    # y = G u with G a known discrete filter, in periodic steady state (the lfilter state
    # carried over 4 periods of settling): the per-line estimate equals G(e^{jwT}) to
    # rounding (1e-9 relative); with noise added to y, the coherence equals scipy's
    # (one period per segment, rectangular window, no overlap) to rounding
    e = multisine(0.2, 10.0, 2000.0, per_decade=20)
    n, P = e.samples, 6
    b, a = scipy.signal.butter(3, 0.1)
    u = np.tile(e.period(), 4 + P)
    y = scipy.signal.lfilter(b, a, u)[4 * n:]
    u = u[4 * n:]
    z = np.exp(1j * e.omega * DT)
    G = np.polyval(b, z) / np.polyval(a, z)
    est = estimate_lines(u, y, e, P)
    assert np.max(np.abs(est["response"] / G - 1)) < 1e-9
    yn = y + 0.05 * np.random.default_rng(0).standard_normal(y.size)
    est = estimate_lines(u, yn, e, P)
    with np.errstate(invalid="ignore", divide="ignore"):     # 0/0 on unexcited bins
        f, coh = scipy.signal.coherence(yn, u, fs=1e4, window="boxcar", nperseg=n,
                                        noverlap=0, detrend=False)
    assert np.allclose(est["coherence"], coh[list(e.lines)], rtol=1e-9)


@pytest.mark.parametrize("loop", ["sha", "ema"])
def test_multisine_agrees_with_sine_stream_and_discrete_loop(loop, capsys):
    # ONE multisine run of at most 1/10 of the default sine stream's simulated seconds.
    # Tolerance 0.5 dB / 3 deg (the issue's); measured 2e-4 dB / 3e-3 deg (SHA) and
    # 3e-3 dB / 0.02 deg (EMA) against the discrete loop: the plant is linear at this
    # peak (no limit acts, asserted), and whole periods leave no leakage; what is left is
    # the start-up transient after 2 settling periods (coherence, asserted 1 - 1e-6).
    est = broadband(loop, PEAK[loop], "multisine")
    sine_s = sine_stream_seconds(frequency_grid(1e4, 16))
    print(f"{loop}: multisine {est.simulated_time_s:.4g} s, sine stream {sine_s:.4g} s")
    assert est.simulated_time_s <= sine_s / 10
    assert est.limited_fraction == 0.0
    band = (est.omega >= 1.0) & (est.omega <= 300.0)
    assert band.sum() >= 40
    Ld = loop_response(loop, est.omega, GAINS, dt=DT)
    db, deg = _db_deg(est.response[band], Ld[band])
    assert db.max() < 0.5 and deg.max() < 3.0, (db.max(), deg.max())
    assert np.min(est.coherence[band]) > 1 - 1e-6
    # the sine stream at the lines where its snapping keeps the line's frequency exactly
    n = est.excitation.samples
    ks = [k for k in est.excitation.lines if 2 * np.pi * k * 1e4 / n <= 300.0
          and snap_frequency(k * 1e4 / n, 1e4)[0] == pytest.approx(k * 1e4 / n, rel=1e-12)]
    assert len(ks) >= 4
    sw = sine_stream(loop, {"sha": 0.005, "ema": 0.5}[loop], [k * 1e4 / n for k in ks],
                     workers=1)
    idx = [list(est.excitation.lines).index(k) for k in ks]
    db, deg = _db_deg(est.response[idx], sw.response)
    assert db.max() < 0.5 and deg.max() < 3.0, (db.max(), deg.max())
    assert "sine stream 177.1 s" in capsys.readouterr().out


def test_chirp_and_prbs_agree_with_the_multisine():
    # noiseless, EMA break: every signal estimates the same linear loop; measured within
    # 5e-4 dB (chirp) and 1.3e-3 dB (PRBS) of the discrete loop in 1-300 rad/s; the
    # multisine is interpolated onto the PRBS lines (log-frequency, 30 lines/decade of a
    # smooth response below the 470 rad/s resonance: < 0.02 dB, measured 4e-3 dB).
    # Tolerance 0.05 dB / 0.3 deg.
    ms = broadband("ema", 5.0, "multisine")
    band = (ms.omega >= 1.0) & (ms.omega <= 300.0)
    for kind in ("chirp", "prbs"):
        e = broadband("ema", 5.0, kind)
        # the lines inside the multisine's (no extrapolation)
        sel = (e.omega >= ms.omega[band][0]) & (e.omega <= ms.omega[band][-1])
        lw = np.log(ms.omega[band])
        mag = np.interp(np.log(e.omega[sel]), lw, np.log(np.abs(ms.response[band])))
        ph = np.interp(np.log(e.omega[sel]), lw, np.unwrap(np.angle(ms.response[band])))
        ref = np.exp(mag + 1j * ph)
        db, deg = _db_deg(e.response[sel], ref)
        assert db.max() < 0.05 and deg.max() < 0.3, (kind, db.max(), deg.max())


@pytest.mark.slow
def test_noisy_chirp_and_prbs_within_their_coherence_bounds():
    # typical sensor noise, 10 analysed periods each, independent noise seeds: the relative
    # complex difference to the multisine on each line in 2-300 rad/s must stay below
    # 5 sqrt(eps_a^2 + eps_b^2), eps the coherence-based 1-sigma error (Bendat & Piersol
    # Eq. 9.90) - a Rayleigh tail exp(-25/2) = 4e-6 per line if eps were exact; measured
    # at most 3.4 eps of the truth per estimate. The PRBS spreads its power over 3276
    # lines, so its bound is the wider (coherence down to 0.67 on the EMA).
    ms = broadband("ema", 5.0, "multisine", sensors=SensorModel.typical(seed=2), periods=10)
    band = (ms.omega >= 1.0) & (ms.omega <= 300.0)
    for kind in ("chirp", "prbs"):
        e = broadband("ema", 5.0, kind, sensors=SensorModel.typical(seed=1), periods=10)
        # the lines inside the multisine's (no extrapolation)
        sel = (e.omega >= ms.omega[band][0]) & (e.omega <= ms.omega[band][-1])
        ref = np.interp(np.log(e.omega[sel]), np.log(ms.omega[band]), ms.response[band].real) \
            + 1j * np.interp(np.log(e.omega[sel]), np.log(ms.omega[band]),
                             ms.response[band].imag)
        eps_ref = np.interp(np.log(e.omega[sel]), np.log(ms.omega[band]),
                            ms.error_bound[band])
        bound = 5 * np.hypot(e.error_bound[sel], eps_ref)
        rel = np.abs(e.response[sel] / ref - 1)
        assert np.all(rel <= bound + 0.01), (kind, np.max(rel / bound))
        assert np.min(e.coherence[sel]) < 0.999        # the noise is seen


@pytest.mark.slow
def test_periods_for_half_a_db_under_typical_noise():
    # typical LVDT noise (2.5e-6 m RMS) and 16-bit quantisation: the EMA at 5 V peak agrees
    # with its noiseless estimate within 0.5 dB from one analysed period on, the SHA at
    # 0.05 A from 9 (measured on this seed; the error falls as 1/sqrt(P) and 1/amplitude)
    out = {}
    for loop in ("sha", "ema"):
        ref = broadband(loop, PEAK[loop], "multisine")
        noisy = broadband(loop, PEAK[loop], "multisine", sensors=SensorModel.typical(),
                          periods=30)
        res = periods_to_agree(noisy.extra["result"], loop, 2, ref.response, ref.omega)
        out[loop] = res["periods"]
    assert out["ema"] is not None and out["ema"] <= 3
    assert out["sha"] is not None and out["sha"] <= 15


# --- fit --------------------------------------------------------------------------------

def _modal(poles, c):
    A = scipy.linalg.block_diag(*[[[p.real, -p.imag], [p.imag, p.real]] for p in poles])
    B = np.zeros((A.shape[0], 1))
    B[::2] = 1.0
    return A, B, np.asarray(c, dtype=float)[None, :]


def _rel_pole_error(found, true):
    return max(min(abs(f - t) / abs(t) for f in found) for t in true)


def test_fit_recovers_a_lightly_damped_continuous_system():
    # 4th order, damping 0.025 and 0.02, exact FRD on 200 points: vector fitting is exact
    # for a model in its class; poles within 1e-6 relative (the issue's), measured 1e-15
    p = np.array([-0.5 + 20j, -3 + 150j])
    A, B, C = _modal(p, [300.0, 50.0, 2000.0, -100.0])
    w = np.geomspace(1.0, 1000.0, 200)
    h = np.array([(C @ np.linalg.solve(1j * x * np.eye(4) - A, B))[0, 0] for x in w])
    f = fit_frd((w, h), 4)
    assert f.stable and f.dt is None
    assert _rel_pole_error(f.poles, np.concatenate([p, p.conj()])) < 1e-6
    assert f.rms_error_db < 1e-9


def test_fit_recovers_a_discrete_system_through_the_bilinear_map():
    # the same system sampled with a zero-order hold at 1e-4 s (a rational function of z
    # of order 4: exactly representable after the bilinear map); data from the modal
    # realisation (not tf coefficients, which lose the poles near z = 1 to rounding).
    # True poles z = exp(p dt); recovered within 1e-6 relative in log(z)/dt (measured 1e-14)
    import control
    p = np.array([-0.5 + 20j, -3 + 150j])
    A, B, C = _modal(p, [300.0, 50.0, 2000.0, -100.0])
    sysd = control.c2d(control.ss(A, B, C, 0.0), DT, "zoh")
    Ad, Bd, Cd = (np.asarray(x) for x in (sysd.A, sysd.B, sysd.C))
    w = np.geomspace(1.0, 3000.0, 300)
    h = np.array([(Cd @ np.linalg.solve(z * np.eye(4) - Ad, Bd))[0, 0]
                  for z in np.exp(1j * w * DT)])
    f = fit_frd(control.frd(h, w), 4, dt=DT)
    assert f.stable and f.dt == DT
    assert _rel_pole_error(f.poles_rad_s, np.concatenate([p, p.conj()])) < 1e-6
    # the transfer function returned evaluates to the data, less exactly than the state
    # space: its coefficients in z lose digits to the four poles within 0.015 of z = 1
    # (measured 1.1e-6 relative at 1 rad/s; tolerance 1e-5)
    assert np.max(np.abs(f.tf(np.exp(1j * w[::30] * DT)) / h[::30] - 1)) < 1e-5


def test_fit_order_report_and_errors():
    w = np.geomspace(1.0, 100.0, 30)
    h = 1.0 / (1j * w + 5.0) / (1j * w + 50.0)
    rows = order_report((w, h), range(1, 4))
    # order 2 is the system's: its error is rounding; order 1 cannot be (> 1 dB)
    assert rows[0]["max_error_db"] > 1.0 and rows[1]["max_error_db"] < 1e-9
    for bad, msg in ((0, "fit order = 0"), (50, "fit order = 50")):
        with pytest.raises(ParameterError, match=msg):
            fit_frd((w, h), bad)
    with pytest.raises(ParameterError, match="Nyquist"):
        fit_frd((w * 1e3, h), 2, dt=DT)


def test_fitted_pid_ema_loop_margins_match_the_discrete_analysis():
    # order 6 with the closed-loop weighting, on the multisine estimate: GM/PM within
    # 0.3 dB / 1 deg of the discrete-time analysis (the issue's); measured +0.07 dB,
    # -0.48 deg; the sensitivity peak within 1 % (measured 0.1 %)
    est = broadband("ema", 5.0, "multisine")
    f = fit_frd(est.frd(), 6, dt=DT, weight="loop")
    m = fitted_margins(f)
    d = discrete_margins("ema", GAINS)
    assert f.stable and m.stable
    assert abs(m.gain_margin_db - d.gain_margin_db) < 0.3
    assert abs(m.phase_margin_deg - d.phase_margin_deg) < 1.0
    assert abs(m.sensitivity_peak / d.sensitivity_peak - 1) < 0.01


# --- the closed-loop command response ---------------------------------------------------

@pytest.mark.parametrize("kind", ["multisine", "chirp", "prbs"])
def test_closed_loop_broadband_agrees_with_the_discrete_closed_loop(kind):
    # ONE run with the signal as the pilot command (1 mrad peak), T = theta_c/theta_ref
    # from x_c and x_r, against the sine stream's prediction (command_response_linear: the
    # discrete-time closed loop as implemented), at most 1/10 of the default sine
    # stream's simulated seconds. Tolerance 0.5 dB / 3 deg (the issue's); measured
    # 1.4e-8 dB / 2e-7 deg (multisine), 2e-8 dB (chirp), 8e-8 dB (PRBS) in 1-300 rad/s:
    # no limit acts (asserted) and the command is exact, so only the start-up transient
    # after 2 settling periods is left (coherence 1 - 1e-10, asserted 1 - 1e-6)
    from hasctl.analysis.broadband_closed import broadband_command
    from hasctl.analysis.sweep import command_response_linear
    est = broadband_command(1e-3, kind)
    assert est.loop == "command"
    assert est.simulated_time_s <= sine_stream_seconds(frequency_grid(1e4, 16)) / 10
    assert est.limited_fraction == 0.0
    band = (est.omega >= 1.0) & (est.omega <= 300.0)
    assert band.sum() >= 40
    db, deg = _db_deg(est.response[band], command_response_linear(est.omega[band], GAINS,
                                                                  dt=DT))
    assert db.max() < 0.5 and deg.max() < 3.0, (db.max(), deg.max())
    assert np.min(est.coherence[band]) > 1 - 1e-6
    if kind == "multisine":
        assert est.distortion < 1e-6          # of the output x_c: linear at 1 mrad


def test_closed_loop_multisine_agrees_with_the_sine_stream_and_under_noise():
    # the sine stream's closed mode at the lines where its snapping keeps the frequency
    # (0.5 dB / 3 deg; measured 1e-8 dB); with the typical sensors the estimate stays
    # within 0.5 dB of the noiseless one from one analysed period on (measured 0.08 dB
    # after 1, 0.03 dB after 3 periods; coherence >= 0.99996), and the coherence-based
    # bound covers the difference (5 sigma)
    from hasctl.analysis.broadband_closed import analyse_command, broadband_command
    est = broadband_command(1e-3)
    n = est.excitation.samples
    ks = [k for k in est.excitation.lines if 2 * np.pi * k * 1e4 / n <= 300.0
          and snap_frequency(k * 1e4 / n, 1e4)[0] == pytest.approx(k * 1e4 / n, rel=1e-12)]
    assert len(ks) >= 4
    sw = sine_stream("command", 1e-3, [k * 1e4 / n for k in ks], workers=1)
    idx = [list(est.excitation.lines).index(k) for k in ks]
    db, deg = _db_deg(est.response[idx], sw.response)
    assert db.max() < 0.5 and deg.max() < 3.0, (db.max(), deg.max())
    noisy = broadband_command(1e-3, sensors=SensorModel.typical(), periods=3)
    band = (est.omega >= 1.0) & (est.omega <= 300.0)
    for p in (1, 2, 3):
        e = analyse_command(noisy.extra["result"], 2, p)
        db, _ = _db_deg(e["response"][band], est.response[band])
        assert db.max() < 0.5, (p, db.max())
    rel = np.abs(noisy.response[band] / est.response[band] - 1)
    assert np.all(rel < 5 * noisy.error_bound[band] + 1e-9)
    assert np.min(noisy.coherence[band]) > 0.99


def test_cli_sweep_closed_multisine_fit(tmp_path, capsys):
    # hasctl sweep --closed --signal multisine --fit 10: results.json -> closed.<peak [rad]>
    # with the loop breaks' keys and closed_loop; the order-10 fit's bandwidth and peak
    # against the discrete closed loop on a dense grid (measured -4e-5 rad/s, 1e-6 dB)
    from hasctl.cli import main
    out = tmp_path / "bbc"
    assert main(["sweep", "--closed", "--signal", "multisine", "--fit", "10",
                 "--out", str(out)]) == 0
    r = json.loads((out / "results.json").read_text())["closed"]["0.001"]
    n = len(r["frequency_rad_s"])
    assert len(r["estimate"]["magnitude_db"]) == len(r["coherence"]) == n
    assert r["linear"] is not None and max(map(abs, r["difference"]["db"])) < 0.5
    assert r["simulated_time_s"] == pytest.approx(5 * np.pi, rel=1e-4)
    assert {"estimate", "linear"} <= set(r["closed_loop"]) and "margins" not in r
    f = r["fit"]
    assert {"num", "den", "fit_error_db", "closed_loop", "order_report"} <= set(f)
    assert len(f["den"]) == 11 and f["stable"]
    d = f["closed_loop_difference"]
    assert abs(d["bandwidth_3db_rad_s"]) < 0.5 and abs(d["peak_db"]) < 0.05
    text = capsys.readouterr().out
    assert "peak 1 mrad: one run of 15.71 simulated s" in text
    assert "bandwidth -3 dB" in (out / "README.md").read_text()


# --- command line -----------------------------------------------------------------------

def test_cli_sweep_multisine_fit(tmp_path, capsys):
    from hasctl.cli import main
    out = tmp_path / "bb"
    assert main(["sweep", "--loop", "ema", "--signal", "multisine", "--fit", "6",
                 "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    r = res["ema"]["5"]
    n = len(r["frequency_rad_s"])
    assert len(r["estimate"]["magnitude_db"]) == len(r["estimate"]["phase_deg"]) == n
    assert len(r["coherence"]) == n and r["simulated_time_s"] == pytest.approx(5 * np.pi,
                                                                               rel=1e-4)
    f = r["fit"]
    assert {"num", "den", "margins", "fit_error_db"} <= set(f)
    assert len(f["fit_error_db"]) == n and len(f["den"]) == 7
    assert abs(f["margin_difference"]["phase_margin_deg"]) < 1.0
    text = capsys.readouterr().out
    assert "one run of 15.71 simulated s" in text and "177.1 s" in text
    assert (out / "sweep.png").stat().st_size > 1000
    assert "Model order report" in (out / "README.md").read_text()


@pytest.mark.parametrize("argv, message", [
    (["--loop", "ema", "--fit", "0"], "--fit = 0 poles"),
    (["--closed", "--signal", "prbs", "--periods", "2000"], "--periods = 2000"),
    (["--signal", "chirp", "--periods", "1"], "--periods = 1"),
    (["--noise", "typical"], "--noise applies to a broadband signal"),
])
def test_cli_broadband_bad_input_one_line(argv, message, capsys):
    from hasctl.cli import main
    assert main(["--validate-only", "sweep", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err


def test_frequency_report_broadband_section():
    # the report's comparison: one multisine run per pid loop (period 2 pi s), the fit at
    # the smallest order under 0.01 dB RMS; the fitted loops' GM/PM within 0.3 dB / 1 deg
    # of the discrete analysis (measured SHA order 10: -0.004 dB, -0.02 deg; EMA order 8:
    # 2e-4 dB, 3e-3 deg) and the table rendered with all sources
    from hasctl.analysis.broadband import broadband_comparison
    from hasctl.report.broadband import comparison_lines
    bb = broadband_comparison(GAINS, noise_periods=0)     # the noise study: its own test
    for loop in ("sha", "ema"):
        f = bb[loop]["fit"]
        assert f["rms_error_db"] <= 0.01 and f["stable"]
        d = f["margin_difference"]
        assert abs(d["gain_margin_db"]) < 0.3 and abs(d["phase_margin_deg"]) < 1.0
        assert bb[loop]["simulated_time_s"] <= bb["sine_stream_simulated_time_s"] / 5
    fake_val = {k: {"frequency_rad_s": [1.0, 2.0], "margins": {"estimate": {
        "gain_margin_db": None, "phase_margin_deg": None, "gain_crossover_rad_s": None,
        "phase_crossover_rad_s": None}}} for k in ("sha", "ema")}
    text = "\n".join(comparison_lines(bb, fake_val, "f.png"))
    for row in ("discrete-time analysis", "fitted model (order", "multisine estimate",
                "sine stream (its 2-point grid)"):
        for loop in ("sha", "ema"):
            assert f"| {loop} | {row}" in text, (loop, row)
