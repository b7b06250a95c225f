"""Discrete PID pieces against scipy's bilinear discretisation and hand arithmetic."""

import numpy as np
from scipy import signal

from hasctl.controllers.kernels.pid import (
    filtered_rate,
    pid_integrate,
    pid_output,
    tustin_coefficients,
)


def test_tustin_filter_matches_scipy_bilinear():
    wd, dt = 1000.0, 1e-4
    a, b = tustin_coefficients(wd, dt)
    num, den = signal.bilinear([wd, 0.0], [1.0, wd], fs=1 / dt)
    rng = np.random.default_rng(1)
    e = rng.normal(size=200)
    y_ref = signal.lfilter(num, den, e)
    y = []
    d, e_prev = 0.0, 0.0
    for ek in e:
        d = filtered_rate(d, ek, e_prev, a, b)
        e_prev = ek
        y.append(d)
    y = np.array(y)
    # same difference equation, different arithmetic order: round-off only
    np.testing.assert_allclose(y, y_ref, rtol=1e-10, atol=1e-9)


def test_output_and_conditional_integration():
    # kp e + I + kd d = 80*0.001 + 0.01 + 0.05*2 (hand arithmetic)
    assert abs(pid_output(0.001, 0.01, 2.0, 80.0, 0.05) - 0.19) < 1e-15
    # saturated in the error's direction: held
    i1, held = pid_integrate(0.01, 0.001, 480.0, 1e-4, 0.25, 0.2, True)
    assert held and i1 == 0.01
    # saturated but the error pulls back: integrates
    i2, held = pid_integrate(0.01, -0.001, 480.0, 1e-4, 0.25, 0.2, True)
    assert not held and abs(i2 - (0.01 - 480 * 0.001 * 1e-4)) < 1e-15
    # limits disabled: always integrates
    i3, held = pid_integrate(i2, 0.001, 480.0, 1e-4, 0.25, 0.2, False)
    assert not held and abs(i3 - (i2 + 480 * 0.001 * 1e-4)) < 1e-15
