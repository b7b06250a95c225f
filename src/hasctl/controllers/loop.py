"""The compiled controller step of every strategy (paper Figure 2).

:func:`controller_step` is one sample of the flight-control computer: it reads
the command and the measured plant state, advances every controller's state
and returns the actuator commands (held by the zero-order hold until the next
sample). It is a numba function, so the simulation engine calls it inside its
compiled loop and the tests call the very same code from Python.

Signal flow (flags from the strategy)::

    x_ref = x_tr (trajectory on) or x_r           e_s = x_ref - x_s, e_m = x_ref - x_m
    u_1   = PID_s(e_s)   [K from Eq. 21 if fuzzy]   u_2 = PID_m(e_m)
    u_ff  = Eq. 18 / 19 along (v_tr, a_tr, j_tr)    (feed-forward on)
    u_11  = PID_fs(e_fs), u_21 = PID_fm(e_fm)        (force loop on), e_f = F_ref - F_own
    u_sv  = u_1 + u_ff_s + u_11,   u_m = u_2 + u_ff_m + u_21

:func:`pack_controller` turns a :class:`~hasctl.controllers.strategies.Strategy`
into the float vector ``cp`` (indices ``C_*``), the fuzzy tables and a fresh
state vector; the output vector's layout is :data:`OUTPUT_NAMES`.
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from ..plant import rhs
from .feedforward import ff_ema, ff_sha, predicted_share
from .fuzzy import FORCE as _FORCE_SCHED
from .fuzzy import POSITION as _POS_SCHED
from .fuzzy import infer as _infer
from .fuzzy import limit as _limit
from .pid import filtered_rate, pid_integrate, pid_output, tustin_coefficients
from .trajectory import sample_jerk, trajectory_step

__all__ = ["pack_controller", "controller_step", "OUTPUT_NAMES", "OUTPUT_UNITS",
           "N_OUT", "N_CSTATE", "N_WORK", "FUZZY_AVAILABLE"]

(C_DT, C_TRAJ, C_FF, C_FUZZY, C_FORCE, C_FF_MEAS,
 C_TW, C_TZ, C_TV, C_TA,
 C_SKP, C_SKI, C_SKD, C_SWD, C_MKP, C_MKI, C_MKD, C_MWD,
 C_R0) = range(19)            # 12 position ranges from C_R0
C_GE, C_GDE = 31, 32
C_DF1, C_DF2, C_FWD = 33, 34, 35
C_F0 = 36                     # 12 force ranges from C_F0
C_LIM0 = 48                   # 8 fuzzy input limits: pos e lo/hi, de lo/hi, force e lo/hi, de lo/hi
C_TUS = 56                    # Tustin coefficients a_s, b_s, a_m, b_m, a_f, b_f
C_SCHED = 62                  # fuzzy schedulers update every C_SCHED-th sample
N_CP = 63

N_CSTATE = 32
S_TR, S_PS, S_PM, S_FS, S_FM, S_MS, S_MM, S_XRP = 0, 2, 5, 8, 11, 14, 16, 18
S_CNT = 19                    # samples since the last scheduler update
S_KQ = 20                     # held K': position SHA (3), EMA (3), force SHA (3), EMA (3)

OUTPUT_NAMES = (
    "u_sv", "u_m", "x_ref", "x_tr", "v_tr", "a_tr", "j_tr", "u_1", "u_2", "u_ff_sv", "u_ff_m",
    "u_11", "u_21", "Kp_sha", "Ki_sha", "Kd_sha", "Kp_ema", "Ki_ema", "Kd_ema",
    "Kp_fsha", "Ki_fsha", "Kd_fsha", "Kp_fema", "Ki_fema", "Kd_fema", "aw_sha", "aw_ema",
    "fzlim_pos_e_sha", "fzlim_pos_de_sha", "fzlim_pos_e_ema", "fzlim_pos_de_ema",
    "fzlim_force_e_sha", "fzlim_force_de_sha", "fzlim_force_e_ema", "fzlim_force_de_ema")
OUTPUT_UNITS = (
    "A", "V", "m", "m", "m/s", "m/s^2", "m/s^3", "A", "V", "A", "V", "A", "V",
    "A/m", "A/(m*s)", "A*s/m", "V/m", "V/(m*s)", "V*s/m",
    "A/N", "A/(N*s)", "A*s/N", "V/N", "V/(N*s)", "V*s/N", "-", "-",
    "-", "-", "-", "-", "-", "-", "-", "-")
N_OUT = len(OUTPUT_NAMES)
N_WORK = 32
O_GAIN0 = 13
O_AW0 = 25
O_FZ0 = 27

FUZZY_AVAILABLE = True


@njit
def _schedule(e, de, cp, lim0, fz_in, i_in, fz_rules, i_rule, fz_out, fz_same, k0, n,
              kout, ko, out, o_lim):
    """Limit the scaled inputs, infer ``n`` outputs from ``k0`` into ``kout[ko:]`` (dedupe)."""
    el, fe = _limit(e, cp[lim0], cp[lim0 + 1])
    dl, fd = _limit(de, cp[lim0 + 2], cp[lim0 + 3])
    out[o_lim] = 1.0 if fe else 0.0
    out[o_lim + 1] = 1.0 if fd else 0.0
    for q in range(n):
        s = fz_same[k0 + q]
        if s != k0 + q:
            kout[ko + q] = kout[ko + s - k0]
        else:
            kout[ko + q] = _infer(el, dl, fz_in[i_in], fz_in[i_in + 1], fz_rules[i_rule],
                             fz_out[k0 + q])


@njit
def controller_step(x_r, x, p, cp, cs, fz_in, fz_rules, fz_out, fz_same, out, ws):
    """One controller sample: commands ``out[0] = u_sv`` [A], ``out[1] = u_m`` [V].

    Parameters
    ----------
    x_r : float
        Command in actuator units [m] (``r_c theta_ref``).
    x : ndarray, shape (8,)
        Measured plant state [SI] (layout of :mod:`hasctl.plant.rhs`).
    p : ndarray
        Packed plant parameters (the controller's model for the feed-forward).
    cp : ndarray
        Packed controller parameters (:func:`pack_controller`).
    cs : ndarray, shape (N_CSTATE,)
        Controller state, advanced in place.
    fz_in, fz_rules, fz_out, fz_same : ndarray
        Fuzzy tables (:func:`pack_controller`).
    out : ndarray, shape (N_OUT,)
        Outputs, layout :data:`OUTPUT_NAMES`.
    ws : ndarray, shape (N_WORK,)
        Scratch space (no meaning between calls; avoids allocation in the loop).

    Notes
    -----
    Paper Eq. 17 (trajectory), 18-19 (feed-forward, corrected), 20-21 (fuzzy
    PID), Figure 5 (force loop); anti-windup by conditional integration
    (:mod:`hasctl.controllers.pid`).
    """
    dt = cp[C_DT]
    for k in range(N_OUT):
        out[k] = 0.0
    # trajectory (Eq. 17)
    if cp[C_TRAJ] != 0.0:
        xt = cs[S_TR]
        vt = cs[S_TR + 1]
        at, jt = sample_jerk(xt, vt, x_r, cs[S_XRP], dt, cp, C_TW)
        x_ref = xt
    else:
        xt, vt, at, jt = x_r, 0.0, 0.0, 0.0
        x_ref = x_r
    out[2] = x_ref
    out[3] = xt
    out[4] = vt
    out[5] = at
    out[6] = jt
    f_s = p[rhs.P_KS] * (x[rhs.IX_XS] - x[rhs.IX_XC])
    f_m = p[rhs.P_KMS] * (x[rhs.IX_XM] - x[rhs.IX_XC])

    # position loops (Eq. 20-21)
    e_s = x_ref - x[rhs.IX_XS]
    e_m = x_ref - x[rhs.IX_XM]
    a_s, b_s = cp[C_TUS], cp[C_TUS + 1]
    a_m, b_m = cp[C_TUS + 2], cp[C_TUS + 3]
    d_s = filtered_rate(cs, e_s, a_s, b_s, S_PS)
    d_m = filtered_rate(cs, e_m, a_m, b_m, S_PM)
    g = out                   # position gains live in out[O_GAIN0:O_GAIN0 + 6]
    # the schedulers run every C_SCHED-th sample (counter 0), K' held in between
    sched = cs[S_CNT] == 0.0
    cs[S_CNT] = 0.0 if cs[S_CNT] + 1.0 >= cp[C_SCHED] else cs[S_CNT] + 1.0
    if cp[C_FUZZY] != 0.0:
        if sched:
            _schedule(cp[C_GE] * e_s, cp[C_GDE] * d_s, cp, C_LIM0, fz_in, 0, fz_rules, 0,
                      fz_out, fz_same, 0, 3, cs, S_KQ, out, O_FZ0)
            _schedule(cp[C_GE] * e_m, cp[C_GDE] * d_m, cp, C_LIM0, fz_in, 0, fz_rules, 0,
                      fz_out, fz_same, 0, 3, cs, S_KQ + 3, out, O_FZ0 + 2)
        for z in range(6):
            lo = cp[C_R0 + 2 * z]
            g[O_GAIN0 + z] = (cp[C_R0 + 2 * z + 1] - lo) * cs[S_KQ + z] + lo
    else:
        g[O_GAIN0], g[O_GAIN0 + 1], g[O_GAIN0 + 2] = cp[C_SKP], cp[C_SKI], cp[C_SKD]
        g[O_GAIN0 + 3], g[O_GAIN0 + 4], g[O_GAIN0 + 5] = cp[C_MKP], cp[C_MKI], cp[C_MKD]
    u1 = pid_output(cs, e_s, g[O_GAIN0], g[O_GAIN0 + 2], S_PS)
    u2 = pid_output(cs, e_m, g[O_GAIN0 + 3], g[O_GAIN0 + 5], S_PM)
    out[7] = u1
    out[8] = u2

    # feed-forward (Eq. 18-19, corrected)
    uff_s = 0.0
    uff_m = 0.0
    if cp[C_FF] != 0.0:
        if cp[C_FF_MEAS] != 0.0:
            af, bf = cp[C_TUS + 4], cp[C_TUS + 5]
            dfs = af * cs[S_MS + 1] + bf * (f_s - cs[S_MS])
            dfm = af * cs[S_MM + 1] + bf * (f_m - cs[S_MM])
            cs[S_MS], cs[S_MS + 1] = f_s, dfs
            cs[S_MM], cs[S_MM + 1] = f_m, dfm
            uff_s = ff_sha(vt, at, jt, f_s, dfs, p)
            uff_m = ff_ema(vt, at, jt, f_m, dfm, p)
        else:
            fsh, dfsh = predicted_share(xt, vt, at, jt, p)
            uff_s = ff_sha(vt, at, jt, fsh, dfsh, p)
            uff_m = ff_ema(vt, at, jt, fsh, dfsh, p)
    out[9] = uff_s
    out[10] = uff_m

    # force loops (Figure 5): e_f = (F_s + F_m)/2 - F_own
    u11 = 0.0
    u21 = 0.0
    e_fs = 0.0
    e_fm = 0.0
    gf = out                  # force gains live in out[O_GAIN0 + 6:O_GAIN0 + 12] (zeroed)
    o_f = O_GAIN0 + 6
    if cp[C_FORCE] != 0.0:
        f_ref = 0.5 * (f_s + f_m)
        e_fs = f_ref - f_s
        e_fm = f_ref - f_m
        af, bf = cp[C_TUS + 4], cp[C_TUS + 5]
        dfs_e = filtered_rate(cs, e_fs, af, bf, S_FS)
        dfm_e = filtered_rate(cs, e_fm, af, bf, S_FM)
        fuzzy = cp[C_FUZZY] != 0.0
        if fuzzy and sched:
            _schedule(cp[C_DF1] * e_fs, cp[C_DF2] * dfs_e, cp, C_LIM0 + 4, fz_in, 2,
                      fz_rules, 1, fz_out, fz_same, 3, 3, cs, S_KQ + 6, out, O_FZ0 + 4)
            _schedule(cp[C_DF1] * e_fm, cp[C_DF2] * dfm_e, cp, C_LIM0 + 4, fz_in, 2,
                      fz_rules, 1, fz_out, fz_same, 6, 3, cs, S_KQ + 9, out, O_FZ0 + 6)
        for z in range(6):
            kq = cs[S_KQ + 6 + z] if fuzzy else 0.5   # mid-range without scheduling
            lo = cp[C_F0 + 2 * z]
            gf[o_f + z] = (cp[C_F0 + 2 * z + 1] - lo) * kq + lo
        u11 = pid_output(cs, e_fs, gf[o_f], gf[o_f + 2], S_FS)
        u21 = pid_output(cs, e_fm, gf[o_f + 3], gf[o_f + 5], S_FM)
    out[11] = u11
    out[12] = u21

    u_sv = u1 + uff_s + u11
    u_m = u2 + uff_m + u21
    out[0] = u_sv
    out[1] = u_m

    # integrators with conditional integration, then the trajectory state
    lim_on = p[rhs.P_LIMITS] != 0.0
    hs = pid_integrate(cs, e_s, g[O_GAIN0 + 1], dt, u_sv, p[rhs.P_ISV_MAX], lim_on, S_PS)
    hm = pid_integrate(cs, e_m, g[O_GAIN0 + 4], dt, u_m, p[rhs.P_UM_MAX], lim_on, S_PM)
    if cp[C_FORCE] != 0.0:
        hs = pid_integrate(cs, e_fs, gf[o_f + 1], dt, u_sv, p[rhs.P_ISV_MAX], lim_on, S_FS) or hs
        hm = pid_integrate(cs, e_fm, gf[o_f + 4], dt, u_m, p[rhs.P_UM_MAX], lim_on, S_FM) or hm
    out[O_AW0] = 1.0 if hs else 0.0
    out[O_AW0 + 1] = 1.0 if hm else 0.0
    if cp[C_TRAJ] != 0.0:
        trajectory_step(cs, x_r, dt, cp, S_TR, C_TW)
    cs[S_XRP] = x_r


def _fuzzy_tables():
    """Fuzzy tables as arrays: inputs (4,5,3), rules (2,5,5), outputs (9,5,3), dedupe (9,)."""
    fz_in = np.zeros((4, 5, 3))
    fz_rules = np.zeros((2, 5, 5), dtype=np.int64)
    fz_out = np.zeros((9, 5, 3))
    lims = np.zeros(8)
    if FUZZY_AVAILABLE:
        pos, frc = _POS_SCHED, _FORCE_SCHED
        fz_in[0], fz_in[1], fz_in[2], fz_in[3] = pos.e_mf, pos.de_mf, frc.e_mf, frc.de_mf
        fz_rules[0], fz_rules[1] = pos.rules, frc.rules
        names = ("Kp", "Ki", "Kd")
        sets = pos.outputs
        for q, nm in enumerate(names):
            fz_out[q] = sets[nm]
        fsets = frc.outputs
        for q, nm in enumerate(("Kph", "Kih", "Kdh", "Kpm", "Kim", "Kdm")):
            fz_out[3 + q] = fsets[nm]
        (a, b), (c, d) = pos.limits()
        (e, f), (g, h) = frc.limits()
        lims[:] = (a, b, c, d, e, f, g, h)
    fz_same = np.arange(9, dtype=np.int64)
    for grp in ((0, 1, 2), (3, 4, 5), (6, 7, 8)):
        for q in grp:
            for r in grp:
                if r < q and fz_same[r] == r and np.array_equal(fz_out[q], fz_out[r]):
                    fz_same[q] = r
                    break
    return fz_in, fz_rules, fz_out, fz_same, lims


def pack_controller(strategy, dt: float):
    """Pack a strategy for :func:`controller_step`.

    Parameters
    ----------
    strategy : hasctl.controllers.strategies.Strategy
        The controller configuration.
    dt : float
        Controller sample period [s].

    Returns
    -------
    cp : ndarray
        Controller parameter vector.
    cs : ndarray, shape (N_CSTATE,)
        Initial controller state (at rest, zero command).
    tables : tuple of ndarray
        ``(fz_in, fz_rules, fz_out, fz_same)``.
    """
    from ..errors import ParameterError
    if strategy.fuzzy and not FUZZY_AVAILABLE:
        raise ParameterError(f"strategy '{strategy.name}' needs the fuzzy engine "
                             "(hasctl.controllers.fuzzy), which is not installed")
    cp = np.zeros(N_CP)
    cp[C_DT] = dt
    cp[C_TRAJ] = float(strategy.trajectory)
    cp[C_FF] = float(strategy.feedforward)
    cp[C_FUZZY] = float(strategy.fuzzy)
    cp[C_FORCE] = float(strategy.force_loop)
    cp[C_FF_MEAS] = float(strategy.ff_load == "measured")
    cp[C_TW:C_TA + 1] = strategy.trajectory_params.as_array()
    gs, gm = strategy.gains.sha, strategy.gains.ema
    cp[C_SKP:C_SWD + 1] = (gs.kp, gs.ki, gs.kd, gs.omega_d)
    cp[C_MKP:C_MWD + 1] = (gm.kp, gm.ki, gm.kd, gm.omega_d)
    cp[C_R0:C_R0 + 12] = strategy.ranges.as_list()
    cp[C_GE] = strategy.scaling.g_e
    cp[C_GDE] = strategy.scaling.g_de
    cp[C_DF1] = strategy.force.d_f1
    cp[C_DF2] = strategy.force.d_f2
    cp[C_FWD] = strategy.force.omega_d
    cp[C_F0:C_F0 + 12] = strategy.force.as_list()
    fz_in, fz_rules, fz_out, fz_same, lims = _fuzzy_tables()
    cp[C_LIM0:C_LIM0 + 8] = lims
    cp[C_TUS:C_TUS + 2] = tustin_coefficients(gs.omega_d, dt)
    cp[C_TUS + 2:C_TUS + 4] = tustin_coefficients(gm.omega_d, dt)
    cp[C_TUS + 4:C_TUS + 6] = tustin_coefficients(strategy.force.omega_d, dt)
    fs = 1.0 / dt
    every = fs / strategy.schedule_rate
    n_every = max(1, int(round(every)))
    if strategy.schedule_rate < fs and abs(every - n_every) > 1e-9 * every:
        raise ParameterError(
            f"strategy.schedule_rate = {strategy.schedule_rate:g} Hz must divide the "
            f"controller sample rate {fs:g} Hz (the schedulers update every n-th sample)")
    cp[C_SCHED] = float(n_every)
    cs = np.zeros(N_CSTATE)
    return cp, cs, (fz_in, fz_rules, fz_out, fz_same)
