"""PID blocks and loop assembly against independent formulas."""

import numpy as np
import pytest
import scipy.signal

from hasctl.analysis import broken_loop, closed_loop, freqresp, pid_ss
from hasctl.controllers import HAND_TUNED
from hasctl.errors import ParameterError
from hasctl.plant import Plant


@pytest.mark.parametrize("key", ["sha", "ema"])
def test_pid_state_space_matches_formula(key):
    g = getattr(HAND_TUNED, key)
    w = np.logspace(-2, 5, 200)
    # C(s) over a common denominator s(s+wd), evaluated by scipy.signal.freqs
    wd = g.omega_d
    num = np.polyadd(np.polymul([g.kp, g.ki], [1, wd]), [g.kd * wd, 0, 0])
    _, ref = scipy.signal.freqs(num, [1, wd, 0], worN=w)
    # rounding only: relative 1e-12 of values up to 1e6
    np.testing.assert_allclose(freqresp(pid_ss(g), w), ref, rtol=1e-10)
    np.testing.assert_allclose(g.freqresp(w), ref, rtol=1e-10)


def test_broken_loop_is_controller_times_plant():
    # L(jw) of the SHA-alone loop = C(jw) * x_s/u_sv of Plant.sha_linear("free"),
    # the plant evaluated independently through its slycot-free TF coefficients
    plant = Plant()
    w = np.logspace(-1, 4, 300)
    tf = plant.sha_tf("free")
    P = np.polyval(tf.num[0][0], 1j * w) / np.polyval(tf.den[0][0], 1j * w)
    L = freqresp(broken_loop(plant, HAND_TUNED, loop="sha", other="detached"), w, 0, "L")
    # TF-coefficient evaluation loses ~1e-8 relative to cancellation in the polynomials
    np.testing.assert_allclose(L, HAND_TUNED.sha.freqresp(w) * P, rtol=1e-6)


def test_closed_loop_dc_tracking():
    # both loops have integrators: x_s = x_m = x_ref at DC, no force fight (k_s = k_ms)
    cl = closed_loop()
    w = np.array([1e-7])
    for out in ("x_s", "x_m", "x_c"):
        g = freqresp(cl, w, "x_ref_s", out) + freqresp(cl, w, "x_ref_m", out)
        assert abs(g[0] - 1) < 1e-4  # residual ~ w / (slowest pole 0.21 rad/s)


def test_bad_loop_name():
    with pytest.raises(ParameterError, match="loop"):
        broken_loop(loop="foo")


@pytest.mark.parametrize("loop", ["sha", "ema"])
def test_direct_assembly_matches_interconnect(loop):
    from hasctl.analysis.interconnect import broken_loop_direct
    from hasctl.controllers import DEFAULT_RANGES
    gains = DEFAULT_RANGES.gains_at((0.1, 1.15, 0.3), (1.15, 0.1, 0.7))
    w = np.logspace(-3, 5, 300)
    a = broken_loop(Plant(), gains, loop)
    b = broken_loop_direct(Plant().linear(), gains, loop)
    for out in (0, 1):
        # same model, two assemblies: rounding only
        np.testing.assert_allclose(freqresp(b, w, 0, out), freqresp(a, w, 0, out), rtol=1e-9)
    # identical closed-loop spectra (eigenvalues are similarity invariant)
    from hasctl.analysis.margins import closed_loop_from_broken
    ea = np.sort_complex(np.linalg.eigvals(closed_loop_from_broken(a)))
    eb = np.sort_complex(np.linalg.eigvals(closed_loop_from_broken(b)))
    np.testing.assert_allclose(eb, ea, rtol=1e-8)


@pytest.mark.parametrize("other", ["closed", "detached", "passive"])
@pytest.mark.parametrize("loop", ["sha", "ema"])
def test_broken_loop_equals_the_interconnect_reference(loop, other):
    # broken_loop is the one assembler (hasctl.analysis.loop.frozen_loop) on the plant of
    # each mode; the reference wires the same blocks with control.interconnect
    from _reference_loops import reference_broken_loop
    from hasctl.analysis.margins import closed_loop_from_broken
    w = np.logspace(-3, 5, 300)
    a = reference_broken_loop(Plant(), HAND_TUNED, loop, other)
    b = broken_loop(Plant(), HAND_TUNED, loop, other)
    assert list(b.input_labels) == list(a.input_labels)
    assert list(b.output_labels) == list(a.output_labels)
    assert b.nstates == a.nstates
    for out in (0, 1):
        # same model, two assemblies: rounding only
        np.testing.assert_allclose(freqresp(b, w, 0, out), freqresp(a, w, 0, out), rtol=1e-9)
    ea = np.sort_complex(np.linalg.eigvals(closed_loop_from_broken(a)))
    eb = np.sort_complex(np.linalg.eigvals(closed_loop_from_broken(b)))
    np.testing.assert_allclose(eb, ea, rtol=1e-8, atol=1e-9)
