"""Stability margins: dense-grid/brentq method vs hand calculation and python-control."""

import math

import control
import numpy as np
import pytest

from hasctl.analysis import (
    broken_loop,
    check_requirements,
    loop_analysis,
    loop_margins,
    margins_from_response,
    python_control_margins,
)
from hasctl.analysis.frequency import freqresp
from hasctl.analysis.margins import disk_margin_from_sensitivity, scaled_loop_tf
from hasctl.analysis.requirements import Requirements
from hasctl.controllers import HAND_TUNED


def textbook(K):
    """L = K/(s(s+1)(s+2)) as a vectorised frequency-response function."""
    def L(w):
        s = 1j * np.asarray(w)
        return K / (s * (s + 1) * (s + 2))
    return L


def test_textbook_margins_hand_computed():
    # Phase -180 deg where w^2 = 2 (Im of (jw)(jw+1)(jw+2) = 2w - w^3 = 0);
    # there |s(s+1)(s+2)| = sqrt2*sqrt3*sqrt6 = 6, so GM = 6/K. Gain crossover:
    # w^2 (w^2+1)(w^2+4) = K^2, a cubic in w^2 solved by numpy.roots.
    K = 2.0
    m = margins_from_response(textbook(K), poles=np.roots([1, 3, 2, K]))
    assert m.stable
    # brentq refines to 1e-12 relative; 1e-9 leaves room for log/abs rounding
    assert m.phase_crossover_rad_s == pytest.approx(math.sqrt(2), rel=1e-9)
    assert m.gain_margin_db == pytest.approx(20 * math.log10(6 / K), rel=1e-9)
    r = np.roots([1, 5, 4, -K ** 2])
    wgc = math.sqrt(float(r[np.argmin(np.abs(r.imag) + (r.real < 0))].real))
    pm = 180 - 90 - math.degrees(math.atan(wgc)) - math.degrees(math.atan(wgc / 2))
    assert m.gain_crossover_rad_s == pytest.approx(wgc, rel=1e-9)
    assert m.phase_margin_deg == pytest.approx(pm, rel=1e-9)
    assert m.delay_margin_s == pytest.approx(math.radians(pm) / wgc, rel=1e-9)


# python-control's disk_margins (the independent reference of the disk-margin checks) is
# new in python-control 0.10.2; the package itself does not use it, so the supported
# minimum stays 0.10.1 and these comparisons run where the reference exists
needs_disk_margins = pytest.mark.skipif(
    not hasattr(control, "disk_margins"),
    reason=f"python-control {control.__version__} has no disk_margins (new in 0.10.2)")


@needs_disk_margins
def test_textbook_against_python_control_and_disk_margins():
    # A well-scaled TF: python-control's polynomial method is reliable here
    K = 2.0
    L = control.tf([K], [1, 3, 2, 0])
    gm, pm, sm, wpc, wgc, _ = control.stability_margins(L)
    m = margins_from_response(textbook(K))
    assert m.gain_margin_db == pytest.approx(20 * math.log10(gm), rel=1e-8)  # both root-refined
    assert m.phase_margin_deg == pytest.approx(pm, rel=1e-8)
    # Ms on a 4000-point grid refined by a bounded search; sm = 1/Ms from python-control
    assert m.sensitivity_peak == pytest.approx(1 / sm, rel=1e-6)
    # disk margin (skew 0) on the same grid as python-control's disk_margins
    w = np.logspace(-4, 6, 4000)
    dm, dgm, dpm = control.disk_margins(L, w, skew=0.0)
    alpha, lo, hi, ph = disk_margin_from_sensitivity(1 / (1 + textbook(K)(w)))
    assert alpha == pytest.approx(dm, rel=1e-9)  # same formula, same grid
    assert hi == pytest.approx(dgm, rel=1e-9)  # python-control returns DGM in dB
    assert ph == pytest.approx(dpm, rel=1e-9)
    # the refined disk margin of margins_from_response vs a 20000-point grid (python-control):
    # spacing 2.3e-4 in log w puts the grid peak within ~1e-7 of the true (quadratic) peak
    wf = np.logspace(-1, 1, 20_000)
    dm_dense, _, _ = control.disk_margins(L, wf, skew=0.0)
    assert m.disk_margin == pytest.approx(dm_dense, rel=1e-7)


def test_infinite_margins_are_null_with_flag():
    # 0.5/(s+1): |L| < 1 everywhere (no gain crossover), phase > -90 (no phase crossover)
    m = margins_from_response(lambda w: 0.5 / (1j * np.asarray(w) + 1), poles=[-1.5])
    d = m.to_dict()
    assert d["gain_margin_db"] is None and d["gain_margin_infinite"]
    assert d["phase_margin_deg"] is None and d["phase_margin_infinite"]
    assert d["delay_margin_s"] is None and d["delay_margin_infinite"]
    assert check_requirements(m).passed


def test_unstable_loop_flagged_and_fails_requirement():
    # K = 10 > 6: closed loop s^3+3s^2+2s+10 has right-half-plane roots
    m = margins_from_response(textbook(10.0), poles=np.roots([1, 3, 2, 10.0]))
    assert m.stable is False
    assert m.gain_margin_db < 0
    assert "UNSTABLE" in m.to_dict()["note"]
    c = check_requirements(m)
    assert not c.passed and any("unstable" in r for r in c.reasons)


def test_requirement_thresholds_configurable():
    m = margins_from_response(textbook(2.0), poles=np.roots([1, 3, 2, 2.0]))
    # GM = 9.54 dB, PM ~ 32.6 deg (hand values above): fails PM 45, passes PM 30
    assert not check_requirements(m).passed
    assert check_requirements(m, Requirements(6.0, 30.0)).passed
    assert not check_requirements(m, Requirements(10.0, 30.0)).passed


@pytest.mark.parametrize("loop", ["sha", "ema"])
@pytest.mark.parametrize("other", ["closed", "detached"])
def test_has_loops_against_python_control(loop, other):
    """Coupled-plant loops (PI + rigid-body integrators) vs python-control, two ways."""
    m = loop_margins(loop=loop, other=other)
    sys = broken_loop(loop=loop, other=other)
    # (1) polynomial method on a slycot-free, time-scaled TF of the 12-state loop:
    # the TF coefficients carry ~1e-6 relative conversion error (15-decade SI scaling)
    pc = python_control_margins(sys)
    assert m.gain_margin_db == pytest.approx(pc["gain_margin_db"], rel=1e-4)
    assert m.phase_margin_deg == pytest.approx(pc["phase_margin_deg"], rel=1e-4)
    assert m.gain_crossover_rad_s == pytest.approx(pc["gain_crossover_rad_s"], rel=1e-4)
    assert m.phase_crossover_rad_s == pytest.approx(pc["phase_crossover_rad_s"], rel=1e-4)
    assert m.sensitivity_peak == pytest.approx(1 / pc["stability_margin"], rel=1e-4)
    # (2) python-control's frd method on a dense grid: it interpolates the data
    # linearly between grid points, so agreement is limited by the grid spacing
    w = np.logspace(-3, 5, 8000)  # 0.23 % spacing
    frd = control.frd(freqresp(sys, w, 0, "L"), w)
    gm, pm, sm, wpc, wgc, _ = control.stability_margins(frd)
    assert m.phase_margin_deg == pytest.approx(pm, rel=1e-3)
    assert m.gain_margin_db == pytest.approx(20 * math.log10(gm), rel=1e-3)
    assert m.stable
    # (3) disk margin: python-control's disk_margins on the scaled TF (w/w0) vs ours from
    # S on the same grid (needs python-control >= 0.10.2, see needs_disk_margins)
    if not hasattr(control, "disk_margins"):
        return
    wd = w[::4]
    Ld = freqresp(sys, wd, 0, "L")
    alpha, _, _, ph = disk_margin_from_sensitivity(1 / (1 + Ld))
    tf, w0 = scaled_loop_tf(sys)
    Lt = np.squeeze(tf(1j * wd / w0))
    dm, _, dpm = control.disk_margins(tf, wd / w0, skew=0.0)
    # python-control on the TF = our formula on the TF's own response (same grid)
    assert disk_margin_from_sensitivity(1 / (1 + Lt))[0] == pytest.approx(dm, rel=1e-9)
    # Our alpha (from the state-space response Ld) and python-control's (from the TF) differ
    # only by the TF conversion's error, and that error is rounding noise: tf_coefficients
    # forms the numerator as poly(A - BC) - poly(A), a cancellation whose noise leaves
    # spurious highest-order numerator coefficients (1.4e-9 of the largest for closed-sha,
    # above the 1e-10 zero threshold). As |L| -> 0 they dominate, so the *relative* error of
    # L is unbounded at high frequency and set by the BLAS kernels' rounding, i.e. by the
    # CPU code path, not by a library version: max |Lt/Ld - 1| = 3.7e-3 at 9.9e4 rad/s with
    # numpy 1.26.4/scipy 1.11.4 and with numpy 2.4.6/scipy 1.17.1 alike (bit-identical, AMD
    # EPYC, OpenBLAS Zen/Haswell kernels), 6.1e-3 with OPENBLAS_CORETYPE=Sandybridge or
    # Prescott (no FMA), under the former fixed bound 2.5e-3 on the machine that wrote it
    # (2026-12-24). What alpha reads is S = 1/(1 + L), and the bound follows from that:
    # alpha = 1/max|S - 1/2|, and a sup norm moves by at most the largest pointwise change,
    # so |1/alpha - 1/dm| <= dS = max|St - Sd|, i.e. |alpha - dm| <= alpha dm dS; the disk
    # phase margin 2 atan(alpha/2) moves relatively by at most as much as alpha (its
    # log-log slope is <= 1). Measured for closed-sha: dS = 4.8e-5 (Zen kernels) / 4.1e-5
    # (no FMA), |alpha/dm - 1| = 3.4e-5 / 1.5e-5. The 1e-9 covers the second order.
    dS = float(np.max(np.abs(1 / (1 + Lt) - 1 / (1 + Ld))))
    assert abs(alpha - dm) <= alpha * dm * dS + 1e-9 * dm
    assert abs(ph - dpm) <= (alpha * dS + 1e-9) * dpm
    # and the TF is accurate enough for the cross-check to mean something: the bound on
    # alpha is below 5e-4 relative (the tolerance these checks had; dS is ~10x under it)
    assert alpha * dS < 5e-4


def test_hand_tuned_coupled_loop_physics():
    """Crossovers and slow pole quoted in the brief (independent eigen/TF computations)."""
    la = loop_analysis(gains=HAND_TUNED)
    # slow closed-loop pole: eigenvalues of the closed-loop A (brief: ~ -0.21 rad/s)
    slow = la.poles[np.argmax(la.poles.real)]
    assert slow.real == pytest.approx(-0.21, abs=0.01)  # 2-digit value from the brief
    assert la.margins["sha"].gain_crossover_rad_s == pytest.approx(0.36, abs=0.01)
    assert la.margins["ema"].gain_crossover_rad_s == pytest.approx(33, abs=0.5)
    assert la.stable




@pytest.fixture(scope="module")
def with_slycot():
    """Reference results computed before slycot is hidden (module fixtures run first)."""
    pytest.importorskip("slycot")
    return (loop_analysis(quick=True).to_dict(),
            {k: python_control_margins(broken_loop(loop=k)) for k in ("sha", "ema")})


def test_identical_with_and_without_slycot(with_slycot, no_slycot):
    import control.exception as ce
    assert not ce.slycot_installed
    without = loop_analysis(quick=True).to_dict()
    pc_without = {k: python_control_margins(broken_loop(loop=k)) for k in ("sha", "ema")}
    assert with_slycot[0] == without  # no slycot code path at all: bitwise identical
    assert with_slycot[1] == pc_without


def test_unstable_ema_gains_reported_with_reasons():
    """EMA gains x8 (its loop-at-a-time GM is 14.6 dB = x5.4): the EMA loop must fail with
    negative margins, and the SHA loop must fail because the EMA loop inside its L is
    unstable (L has unstable poles)."""
    import dataclasses

    from hasctl.report.frequency import _loops_section
    ema = dataclasses.replace(HAND_TUNED.ema, kp=8 * 7000.0, ki=8 * 28000.0, kd=8 * 2.0)
    la = loop_analysis(gains=dataclasses.replace(HAND_TUNED, ema=ema), quick=True)
    assert not la.stable
    assert la.margins["ema"].gain_margin_db < 0
    assert not la.checks["ema"].passed
    assert any("other loop" in r for r in la.checks["sha"].reasons)
    lines = []
    _loops_section(la, lines)
    text = "\n".join(lines)
    assert "**ema FAILS**" in text and "**sha FAILS**" in text and "UNSTABLE" in text


def test_a_zero_on_the_imaginary_axis_is_not_a_phase_crossover():
    # L(jw) = (wz^2 - w^2) g(jw) passes through 0 at wz, where its phase jumps by 180 deg
    # and sin(phase) changes sign without angle L = -180 deg: the EMA loop alone has such a
    # zero at 1000/sqrt(6) rad/s (its derivative filter), which was listed as a phase
    # crossover or not depending on the rounding of L ~ 1e-13 there (on or off with the
    # CPU's BLAS kernels; golden master, 2026-12-24). g = 0.5 at angle 100 deg, so Re L < 0
    # just below wz, as in that loop; the root search lands on either side of the jump.
    found = []
    for wz in np.linspace(400.0, 420.0, 21):
        def L(w, wz=wz):
            w = np.asarray(w, dtype=float)
            return (wz ** 2 - w ** 2) / wz ** 2 * 0.5 * np.exp(1j * np.deg2rad(100.0))
        m = margins_from_response(L)
        found += [x for x in m.phase_crossovers if abs(x / wz - 1) < 1e-6]
    assert found == []
