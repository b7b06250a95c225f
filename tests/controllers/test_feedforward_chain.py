"""The per-sample feed-forward chain x_r[k] -> u_ff[k] of the compiled controller step,
against a discrete state-space model built by hand and run with ``scipy.signal.dlsim``.

``tests/controllers/test_feedforward_kernels.py`` checks the kernels ``ff_sha``, ``ff_ema``,
``predicted_share`` against ``feedforward_filters`` at ``s = j w``. What feeds them per
sample - the trajectory generator's RK4 step, its acceleration law and the sample-averaged
jerk with the command-jump term (docs/model.md, section 'Trajectory generator') - is
watched elsewhere only by a closed-loop 10 um tolerance. Here the whole chain, as the
engine calls it (``controller_step`` with the feed-forward on), is compared sample by
sample with a linear model derived independently:

* Feed-forward filter ``u_ff/x_tr = F(s) = c0 + c1 s + c2 s^2 + c3 s^3`` (Eq. 18/19 are
  polynomial in ``s``): the coefficients are read off ``feedforward_filters`` (the
  frequency-domain implementation) at two frequencies, ``Re F(jw) = c0 - c2 w^2``,
  ``Im F(jw) / w = c1 - c3 w^2``; in the time domain ``u = c0 x + c1 v + c2 a + c3 j``.
* Trajectory (unsaturated Eq. 17): ``x' = v``, ``v' = a = w^2 (r - x) - 2 z w v`` with
  ``r = x_r[k]`` held over the sample. One classical RK4 step of a linear system with a
  constant input is exactly the degree-4 Taylor polynomial of the exponential: for the
  augmented matrix ``M = [[A, B], [0, 0]] h``, ``[x; v; r]_{k+1} = (I + M + M^2/2 + M^3/6 +
  M^4/24) [x; v; r]_k``.
* Jerk handed to the feed-forward: ``j[k] = -w^2 v - 2 z w a + w^2 (r[k] - r[k-1]) / h``
  (analytic jerk inside the sample plus the acceleration jump of the command update).

State ``[x_tr, v_tr, r_prev]``, input ``r``, outputs ``u_ff,sv`` and ``u_ff,m``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from hasctl.analysis.feedforward_benefit import feedforward_filters
from hasctl.controllers.kernels.layout import (
    N_OUT,
    O_ATR,
    O_FFM,
    O_FFS,
    O_JTR,
    O_VTR,
    O_XTR,
    pack_controller,
)
from hasctl.controllers.kernels.step import controller_step
from hasctl.controllers.strategies import structure
from hasctl.parameters import TABLE5
from hasctl.plant import PlantOptions
from hasctl.plant.layout import N_MEAS, pack_parameters

H = 1e-4                                   # controller sample period [s]
N = 3000                                   # 0.3 s
# design model with an air-load spring (so that the x term of the feed-forward is not
# zero) and unequal attachment stiffnesses (SHA share 1/4, EMA share 3/4)
LOADED = TABLE5.replace(surface__aero_stiffness=2.0e6, sha__connection_stiffness=1.0e8,
                        ema__connection_stiffness=3.0e8)
# the documented default generator (omega_tr = 40 rad/s, zeta_tr = 1: the hand values
# below assume zeta = 1), independent of the stored tuned sets
STRATEGY = structure("pid+traj+ff")


def _command():
    """A 0.1 mm step at sample 10, a one-sample 50 um pulse at 1000, a 20 um 7 Hz sine
    from 1500 on: small enough that the generator's limits never act (checked below)."""
    k = np.arange(N)
    r = np.where(k >= 10, 1e-4, 0.0)
    r[1000] += 5e-5
    r = r + np.where(k >= 1500, 2e-5 * np.sin(2 * np.pi * 7.0 * (k - 1500) * H), 0.0)
    return r


def _poly_coefficients(params, options):
    """c0..c3 of the SHA and EMA feed-forward filters from their frequency responses."""
    w1, w2 = 10.0, 1000.0
    f = feedforward_filters(np.array([w1, w2]), params, options)
    out = []
    for resp in f:
        re, im = resp.real, resp.imag / np.array([w1, w2])
        c2 = (re[0] - re[1]) / (w2 ** 2 - w1 ** 2)
        c0 = re[0] + c2 * w1 ** 2
        c3 = (im[0] - im[1]) / (w2 ** 2 - w1 ** 2)
        c1 = im[0] + c3 * w1 ** 2
        out.append(np.array([c0, c1, c2, c3]))
        # self-check at a third frequency: the filter is this cubic (rounding only)
        w3 = 77.0
        (g,) = [feedforward_filters(np.array([w3]), params, options)[len(out) - 1]]
        s = 1j * w3
        assert abs(np.polyval(out[-1][::-1], s) - g[0]) <= 1e-11 * abs(g[0])
    return out


def _model(params, options, tp):
    w, z = tp[0], tp[1]
    a = np.array([[0.0, 1.0], [-w ** 2, -2 * z * w]])
    b = np.array([0.0, w ** 2])
    m = np.zeros((3, 3))
    m[:2, :2] = a * H
    m[:2, 2] = b * H
    taylor = np.eye(3)
    term = np.eye(3)
    for q in range(1, 5):                   # RK4 = 4th-order Taylor polynomial of exp(M)
        term = term @ m / q
        taylor = taylor + term
    # state [x, v, r_prev]: x, v from the Taylor map with r held; r_prev <- r
    ad = np.zeros((3, 3))
    ad[:2, :2] = taylor[:2, :2]
    bd = np.zeros((3, 1))
    bd[:2, 0] = taylor[:2, 2]
    bd[2, 0] = 1.0
    # outputs: rows x, v, a, j of [x, v, r_prev] and r
    c_a, d_a = np.array([-w ** 2, -2 * z * w, 0.0]), w ** 2
    c_j = np.array([0.0, -w ** 2, -w ** 2 / H]) - 2 * z * w * c_a
    d_j = w ** 2 / H - 2 * z * w * d_a
    c_xvaj = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], c_a, c_j])
    d_xvaj = np.array([0.0, 0.0, d_a, d_j])
    cs_, cm_ = _poly_coefficients(params, options)
    cd = np.vstack([c_xvaj, cs_ @ c_xvaj, cm_ @ c_xvaj])
    dd = np.concatenate([d_xvaj, [cs_ @ d_xvaj, cm_ @ d_xvaj]])[:, None]
    return ad, bd, cd, dd


def _compiled(strategy, params, options, r):
    cp, cs, tables = pack_controller(strategy, H)
    d = pack_parameters(params, options)
    y = np.zeros(N_MEAS)            # measurements do not enter the predicted-load FF
    out = np.zeros(N_OUT)
    rows = np.zeros((N, 6))
    for k in range(N):
        controller_step(r[k], y, d, cp, cs, *tables, out)
        rows[k] = out[[O_XTR, O_VTR, O_ATR, O_JTR, O_FFS, O_FFM]]
    return rows


# mutation: kernels/trajectory.sample_jerk  j + (a - a_old) / dt -> j -> fails
# mutation: kernels/trajectory.sample_jerk a_old from x_r instead of x_r_prev -> fails
# mutation: kernels/trajectory.trajectory_step  2.0 * v3 -> 2.0 * v2 -> fails
# mutation: kernels/step cs[S_XRP] = x_r dropped -> fails
# mutation: kernels/inversion.ff_ema  d[P_L] * di -> d[P_L] * i -> fails
# mutation: kernels/inversion.predicted_share  d[P_SHARE_S] <-> d[P_SHARE_M] -> fails
#   (the 'loaded' cases; Table 5's equal shares make it invisible there)
# mutation: kernels/inversion.ff_sha  dload = m j + bj a + df -> m j + bj v + df -> fails
# mutation: kernels/trajectory.trajectory_derivs  (dv_cmd - a_lin) -> (dv_cmd + a_lin) -> fails
@pytest.mark.parametrize("efficiency", ["paper", "physical"])
@pytest.mark.parametrize("params", [TABLE5, LOADED], ids=["table5", "loaded"])
def test_feedforward_chain_equals_discrete_model(params, efficiency):
    opts = PlantOptions(efficiency=efficiency)
    tp = STRATEGY.trajectory_params
    assert (tp.omega, tp.zeta) == (40.0, 1.0)
    r = _command()
    got = _compiled(STRATEGY, params, opts, r)
    ad, bd, cd, dd = _model(params, opts, tp.as_array())
    _, y, xs = signal.dlsim((ad, bd, cd, dd, H), r)
    # the command keeps the generator linear: |a_tr| < a_max, |v_cmd| < v_max everywhere
    assert np.max(np.abs(got[:, 2])) < 0.2 * tp.a_max
    assert np.max(np.abs(tp.omega / (2 * tp.zeta) * (r - got[:, 0]))) < 0.1 * tp.v_max
    # tolerance per output and sample: the componentwise size of the products summed,
    # |C| max|state| + |D| |r_k|, times 1e-12. Both sides carry rounding only: the
    # generator's state a few hundred eps (a damped recursion with a 250-sample time
    # constant 1/(zeta omega)), each output a few eps of its terms (a = w^2 (r - x) - ...
    # cancels as x -> r, hence the absolute form); measured at most 1.6e-14 of this scale
    # (v_tr; 1e-15 for the feed-forward outputs), while a dropped jump term or a wrong
    # coefficient is >= 1e-3 of it
    zmax = np.max(np.abs(xs), axis=0)
    scale = np.abs(cd) @ zmax + np.abs(dd[:, 0])[None, :] * np.abs(r)[:, None]
    err = np.abs(got - y)
    assert np.all(err <= 1e-12 * scale), (np.max(err / scale, axis=0))
    # and the chain moved: the feed-forward is not trivially zero
    assert np.max(np.abs(got[:, 4])) > 1e-3 and np.max(np.abs(got[:, 5])) > 1e-2


def test_impulse_response_sample_by_sample():
    """Unit-area command pulse r = delta_k0 x 1e-5 m: the first two samples by hand, the
    rest against dlsim (same tolerance argument as above)."""
    opts = PlantOptions()
    tp = STRATEGY.trajectory_params
    w = tp.omega
    r = np.zeros(400)
    r[0] = 1e-5
    cp, cs, tables = pack_controller(STRATEGY, H)
    d = pack_parameters(TABLE5, opts)
    out = np.zeros(N_OUT)
    rows = []
    for k in range(r.size):
        controller_step(r[k], np.zeros(N_MEAS), d, cp, cs, *tables, out)
        rows.append(out[[O_XTR, O_VTR, O_ATR, O_JTR]].copy())
    rows = np.array(rows)
    # sample 0 from rest: x = v = 0, a = w^2 r0 = 0.016 m/s^2, j = -2 z w a + w^2 r0 / h
    #   = -1.28 + 160 = 158.72 m/s^3 (zeta = 1)
    a0 = w ** 2 * 1e-5
    assert rows[0, 2] == pytest.approx(a0, rel=1e-15)
    assert rows[0, 3] == pytest.approx(-2 * w * a0 + w ** 2 * 1e-5 / H, rel=1e-14)
    # sample 1: r back to 0; RK4 over sample 0 moved x by ~ a0 h^2/2 and v by ~ a0 h, and
    # the command jump is -w^2 r0: j = -w^2 v - 2 w a - w^2 r0 / h
    x1, v1 = rows[1, 0], rows[1, 1]
    assert x1 == pytest.approx(a0 * H ** 2 / 2 * (1 - 2 * w * H / 3), rel=1e-5)  # Taylor
    assert v1 == pytest.approx(a0 * H * (1 - w * H), rel=1e-5)
    a1 = -w ** 2 * x1 - 2 * w * v1
    assert rows[1, 2] == pytest.approx(a1, rel=1e-12)
    assert rows[1, 3] == pytest.approx(-w ** 2 * v1 - 2 * w * a1 - w ** 2 * 1e-5 / H,
                                       rel=1e-12)
    ad, bd, cd, dd = _model(TABLE5, opts, tp.as_array())
    _, y, xs = signal.dlsim((ad, bd, cd, dd, H), r)
    zmax = np.max(np.abs(xs), axis=0)
    scale = np.abs(cd[:4]) @ zmax + np.abs(dd[:4, 0])[None, :] * np.abs(r)[:, None]
    assert np.all(np.abs(rows - y[:, :4]) <= 1e-12 * scale)
