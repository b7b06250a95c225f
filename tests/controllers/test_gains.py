"""The sampled PID's one home (controllers.gains) against the kernel it describes."""

from __future__ import annotations

import numpy as np
import pytest

from hasctl.controllers.gains import discrete_pid_matrices, discrete_pid_response
from hasctl.controllers.kernels.pid import (
    filtered_rate,
    pid_integrate,
    pid_output,
    tustin_coefficients,
)

GAINS = [(12.0, 300.0, 0.02, 800.0), (1.5e4, 1.4e5, 0.7, 1000.0), (3.0, 0.0, 0.0, 50.0)]
DT = 1e-4


def _kernel_run(kp, ki, kd, wd, e):
    """The compiled kernel's PID, sample by sample, no limit active."""
    a, b = tustin_coefficients(wd, DT)
    integral, d, e_prev, out = 0.0, 0.0, 0.0, []
    for ek in e:
        d = filtered_rate(d, ek, e_prev, a, b)
        u = pid_output(ek, integral, d, kp, kd)
        integral, _held = pid_integrate(integral, ek, ki, DT, u, 1e300, False)
        e_prev = ek
        out.append(u)
    return np.array(out)


def _ss_run(A, B, C, D, e):
    z = np.zeros(A.shape[0])
    out = []
    for ek in e:
        out.append(float(C[0] @ z + D[0, 0] * ek))
        z = A @ z + B[:, 0] * ek
    return np.array(out)


@pytest.mark.parametrize("gains", GAINS)
@pytest.mark.parametrize("gained", [False, True])
def test_matrices_run_as_the_kernel(gains, gained):
    e = np.random.default_rng(3).normal(size=200)
    ref = _kernel_run(*gains, e)
    got = _ss_run(*discrete_pid_matrices(*gains, DT, gained_integral=gained), e)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("gains", GAINS)
@pytest.mark.parametrize("gained", [False, True])
def test_response_is_that_of_the_matrices(gains, gained):
    w = np.geomspace(1.0, 0.9 * np.pi / DT, 40)
    A, B, C, D = discrete_pid_matrices(*gains, DT, gained_integral=gained)
    z = np.exp(1j * w * DT)
    ref = np.array([(C @ np.linalg.solve(zk * np.eye(3) - A, B) + D)[0, 0] for zk in z])
    np.testing.assert_allclose(discrete_pid_response(*gains, DT, w), ref, rtol=1e-9)
