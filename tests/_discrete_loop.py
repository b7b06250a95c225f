"""Independent reference for the linear pre-check: the discrete-time loop assembled with
python-control.

The plant is discretised with a zero-order hold (``control.c2d``), each controller is a
SISO discrete transfer function written from its difference equation (the PID of
:mod:`hasctl.controllers.kernels.pid`, ``C(z) = kp + ki dt/(z - 1) + kd b (z - 1)/(z - a)``
with the Tustin coefficients of ``omega_d s/(s + omega_d)`` derived by hand), and the loop
is closed by ``control.feedback``: no hasctl assembly is reused.
"""

from __future__ import annotations

import control
import numpy as np

from hasctl.parameters import TABLE5
from hasctl.plant import Plant

DT = 1e-4   # the scenarios' 10 kHz loop [s]


def pid_z(kp, ki, kd, wd, dt=DT):
    """The kernel's discrete PID as a transfer function (module docstring)."""
    a = (2.0 - wd * dt) / (2.0 + wd * dt)       # Tustin pole of omega_d s/(s + omega_d)
    b = 2.0 * wd / (2.0 + wd * dt)              # and its gain [1/s]
    z = control.tf([1.0, 0.0], [1.0], dt)
    return kp + ki * dt / (z - 1) + kd * b * (z - 1) / (z - a)


def static(k, dt=DT):
    return control.tf([float(k)], [1.0], dt)


def reference_rightmost(c_sha, c_ema, c_fs=None, c_fm=None):
    """Rightmost equivalent pole ln(z)/dt [rad/s] of the python-control loop: u_sv =
    C_sha (-x_s) + C_fs e_fs, u_m = C_ema (-x_m) + C_fm e_fm, e_fs = (F_m - F_s)/2 = -e_fm."""
    lin = Plant(TABLE5).linear()
    outs = [list(lin.output_labels).index(n) for n in ("x_s", "x_m", "F_s", "F_m")]
    P = control.ss(lin.A, np.asarray(lin.B)[:, :2], np.asarray(lin.C)[outs, :],
                   np.zeros((4, 2)))
    Pd = control.c2d(P, DT, "zoh")
    blocks = [c_sha, c_ema] + [c for c in (c_fs, c_fm) if c is not None]
    K = control.append(*[control.ss(c) for c in blocks])
    # block inputs from y = [x_s, x_m, F_s, F_m], block outputs to [u_sv, u_m]
    rows_in = [[-1, 0, 0, 0], [0, -1, 0, 0]]
    rows_out = [[1, 0], [0, 1]]
    if c_fs is not None:
        rows_in += [[0, 0, -0.5, 0.5], [0, 0, 0.5, -0.5]]
        rows_out += [[1, 0], [0, 1]]
    Kin = control.ss([], [], [], np.array(rows_in, float), DT)
    Kout = control.ss([], [], [], np.array(rows_out, float).T, DT)
    cl = control.feedback(Pd, Kout * K * Kin, sign=+1)
    z = np.linalg.eigvals(np.asarray(cl.A))
    s = np.log(z.astype(complex)) / DT
    return s[np.argmax(s.real)]
