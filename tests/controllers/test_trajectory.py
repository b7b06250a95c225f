"""Trajectory generator (Eq. 17) against scipy and hand-derived properties."""

import numpy as np
import pytest
from scipy import signal

from hasctl.controllers.trajectory import (
    A_MAX,
    OMEGA_TR,
    V_MAX,
    ZETA_TR,
    TrajectoryParams,
    generate_trajectory,
)
from hasctl.errors import ParameterError

DT = 1e-4


def test_defaults():
    assert (OMEGA_TR, ZETA_TR, V_MAX, A_MAX) == (40.0, 1.0, 0.12, 2.0)
    with pytest.raises(ParameterError, match="trajectory.omega"):
        TrajectoryParams(omega=-1.0)


def test_unsaturated_matches_eq17_lsim():
    # small step: a_max and v_max never reached, so the generator is the linear Eq. 17
    w, z = OMEGA_TR, ZETA_TR
    t = np.arange(0, 0.4, DT)
    xr = np.full_like(t, 1e-5)
    out = generate_trajectory(xr, DT)
    sys = signal.StateSpace([[0, 1], [-w**2, -2 * z * w]], [[0], [w**2]], np.eye(2),
                            np.zeros((2, 1)))
    sys_d = sys.to_discrete(DT, method="zoh")  # the command is held over each sample
    _, y, _ = signal.dlsim(sys_d, xr, t=t)
    # RK4 per sample on a linear system vs the exact ZOH discretisation: (w dt)^5/120
    # = 1e-9 relative per step, accumulating to well below 1e-7 of the step
    np.testing.assert_allclose(out[:, 0], y[:, 0], atol=1e-7 * 1e-5)
    np.testing.assert_allclose(out[:, 1], y[:, 1], atol=1e-7 * 1e-5 * w)
    # acceleration is the algebraic Eq. 17 law
    a = w**2 * (xr - out[:, 0]) - 2 * z * w * out[:, 1]
    np.testing.assert_allclose(out[:, 2], a, rtol=1e-12, atol=1e-15)


def test_limits_and_jerk():
    # 50 mm step: both limits active
    t = np.arange(0, 1.0, DT)
    out = generate_trajectory(np.full_like(t, 0.05), DT)
    assert np.max(np.abs(out[:, 1])) <= V_MAX * (1 + 1e-9)   # velocity limit, RK4 round-off
    assert np.max(np.abs(out[:, 2])) <= A_MAX * (1 + 1e-12)  # exact saturation
    assert np.max(np.abs(out[:, 1])) > 0.99 * V_MAX           # and the limit is reached
    # analytic jerk vs central difference of a_tr; skip samples next to limit switches
    # where a_tr has a kink. Central differences of a smooth a_tr are O(dt^2 j'''), so
    # 1e-3 of the peak jerk is generous
    fd = (out[2:, 2] - out[:-2, 2]) / (2 * DT)
    jt = out[1:-1, 3]
    smooth = (np.abs(np.diff(out[:, 3]))[1:] < 1e-2 * np.max(np.abs(jt))) & (
        np.abs(np.diff(out[:, 3]))[:-1] < 1e-2 * np.max(np.abs(jt)))
    assert smooth.sum() > 0.9 * smooth.size
    np.testing.assert_allclose(fd[smooth], jt[smooth], atol=1e-3 * np.max(np.abs(jt)))
    # position converges to the command without overshoot (critically damped)
    assert np.max(out[:, 0]) <= 0.05 * (1 + 1e-9)
    assert abs(out[-1, 0] - 0.05) < 1e-6
