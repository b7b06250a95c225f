"""The compiled controller step of every strategy (paper Figure 2).

:func:`controller_step` is one sample of the flight-control computer: it reads
the command and the *measurements* (:mod:`hasctl.plant.sensors`), advances every
controller's state and returns the actuator commands (held by the zero-order
hold until the next sample). Everything it knows about the plant comes from
the packed *design model* ``d`` (the parameters and options the controller
believes in, layout :mod:`hasctl.plant.layout`), never from the simulated
plant. It is a numba function, so the engine calls it inside its compiled loop
and the tests call the very same code from Python.

Signal flow (flags from the strategy)::

    x_ref = x_tr (trajectory on) or x_r           e_s = x_ref - x_s, e_m = x_ref - x_m
    u_1   = PID_s(e_s)   [K from Eq. 21 if fuzzy]   u_2 = PID_m(e_m)
    u_ff  = Eq. 18 / 19 along (v_tr, a_tr, j_tr)    (feed-forward on)
    u_11  = PID_fs(e_fs), u_21 = PID_fm(e_fm)        (force loop on), e_f = F_ref - F_own
    u_sv  = u_1 + u_ff_s + u_11,   u_m = u_2 + u_ff_m + u_21
    (u_1 or u_2 from a user's LTI block instead of the PID: :mod:`.lti`; u_11 or u_21
    likewise, from the force error, instead of the force PID)

Layouts of ``cp``, ``cs`` and ``out``, and the packing: :mod:`.layout`.

Within a sample every quantity is a local scalar: the step reads all it needs from
its arrays first, computes with scalar helpers (:mod:`.pid`, :mod:`.trajectory`,
:mod:`.inversion`), and writes the new state and every output once at the end. Arrays
passed between compiled functions cost reference counting and reloads after every
store (aliasing); this layout keeps the 10 kHz step at tens of nanoseconds
(``benchmarks/bench_engine.py``).
"""

from __future__ import annotations

import numpy as np

from ..._jit import njit
from ...plant.layout import (
    IY_FM,
    IY_FS,
    IY_VM,
    IY_VS,
    IY_XM,
    IY_XS,
    P_ISV_MAX,
    P_LIMITS,
    P_UM_MAX,
)
from ..fuzzy.core import centroid_at, limit, rule_strengths
from .inversion import ff_ema, ff_sha, predicted_share
from .layout import (
    C_DF1,
    C_DF2,
    C_DT,
    C_F0,
    C_FF,
    C_FF_MEAS,
    C_FORCE,
    C_FUZZY,
    C_GDE,
    C_GE,
    C_LIM0,
    C_LIM_FORCE,
    C_LTI_FM,
    C_LTI_FS,
    C_LTI_M,
    C_LTI_S,
    C_MG,
    C_R0,
    C_SCHED,
    C_SG,
    C_TRAJ,
    C_TUS_F,
    C_TUS_M,
    C_TUS_S,
    C_TW,
    O_ATR,
    O_AW0,
    O_FFM,
    O_FFS,
    O_FZ0,
    O_GAIN0,
    O_GAIN_F,
    O_JTR,
    O_U1,
    O_U2,
    O_U11,
    O_U21,
    O_UM,
    O_USV,
    O_VTR,
    O_XREF,
    O_XTR,
    S_CNT,
    S_FM,
    S_FS,
    S_KQ,
    S_MM,
    S_MS,
    S_PM,
    S_PS,
    S_TR,
    S_XRP,
)
from .lti import lti_output, lti_update
from .pid import filtered_rate, pid_integrate, pid_output
from .trajectory import sample_jerk, trajectory_step

__all__ = ["controller_step", "position_errors"]


@njit
def _schedule3(e, de, cp, lim0, fz_in, i_in, fz_rules, i_rule, fz_out, fz_same, k0):
    """One scheduler block: limit the scaled inputs, infer the three K' of rows ``k0..k0+2``.

    Rows that share an output set copy the first one (``fz_same``,
    :func:`.layout.fuzzy_tables`). Returns ``(K'_0, K'_1, K'_2, e limited, de limited)``.
    """
    el, fe = limit(e, cp[lim0], cp[lim0 + 1])
    dl, fd = limit(de, cp[lim0 + 2], cp[lim0 + 3])
    if el != el or dl != dl:      # NaN in, NaN out (the engine reports the state)
        return np.nan, np.nan, np.nan, fe, fd
    # the rule strengths depend on the inputs only: once for the block's three outputs
    w0, w1, w2, w3, w4 = rule_strengths(el, dl, fz_in, i_in, fz_in, i_in + 1, fz_rules,
                                        i_rule)
    k_0 = centroid_at(w0, w1, w2, w3, w4, fz_out, k0)
    s = fz_same[k0 + 1]
    if s == k0:
        k_1 = k_0
    else:
        k_1 = centroid_at(w0, w1, w2, w3, w4, fz_out, k0 + 1)
    s = fz_same[k0 + 2]
    if s == k0:
        k_2 = k_0
    elif s == k0 + 1:
        k_2 = k_1
    else:
        k_2 = centroid_at(w0, w1, w2, w3, w4, fz_out, k0 + 2)
    return k_0, k_1, k_2, fe, fd


@njit
def _range(cp, i, kq):
    """Eq. 21: ``(K_max - K_min) K' + K_min`` of the range at ``cp[i], cp[i + 1]``."""
    lo = cp[i]
    return (cp[i + 1] - lo) * kq + lo


# _store_loops writes each pair of loop outputs as out[j], out[j + 1]
if O_U2 != O_U1 + 1 or O_U21 != O_U11 + 1:  # pragma: no cover - a layout change
    raise ImportError("controller output layout: u_2 must follow u_1 and u_21 follow u_11")


@njit(inline="always")
def _store_loops(out, i, k0, k1, k2, k3, k4, k5, j, u_sha, u_ema):
    """One pair of loops' sample: the six gains (SHA P, I, D, EMA P, I, D) into
    ``out[i:i + 6]``, the two loop outputs into ``out[j], out[j + 1]``."""
    out[i] = k0
    out[i + 1] = k1
    out[i + 2] = k2
    out[i + 3] = k3
    out[i + 4] = k4
    out[i + 5] = k5
    out[j] = u_sha
    out[j + 1] = u_ema


@njit(inline="always")
def position_errors(x_r: float, y: np.ndarray, cp: np.ndarray, cs: np.ndarray
                    ) -> tuple[float, float]:
    """The position errors ``(e_s, e_m)`` [m] of the sample :func:`controller_step` is about
    to run: ``x_ref - x_s``, ``x_ref - x_m`` with ``x_ref`` the trajectory state
    ``cs[S_TR]`` (trajectory on) or the command ``x_r`` [m], ``y`` the measurements.

    The one home of the rule, for the step and for the engine's Python-controller path
    (:mod:`hasctl.controllers.python_controller`), which needs the errors before the step.
    """
    x_ref = cs[S_TR] if cp[C_TRAJ] != 0.0 else x_r
    return x_ref - y[IY_XS], x_ref - y[IY_XM]


@njit(inline="always")
def controller_step(x_r: float, y: np.ndarray, d: np.ndarray, cp: np.ndarray, cs: np.ndarray,
                    fz_in: np.ndarray, fz_rules: np.ndarray, fz_out: np.ndarray,
                    fz_same: np.ndarray, out: np.ndarray) -> None:
    """One controller sample: commands ``out[O_USV] = u_sv`` [A], ``out[O_UM] = u_m`` [V].

    Parameters
    ----------
    x_r : float
        Command in actuator units [m] (``r_c theta_ref``).
    y : ndarray, shape (N_MEAS,)
        Measurements [SI] (:data:`hasctl.plant.layout.MEAS_NAMES`).
    d : ndarray, shape (N_PARAMS,)
        Packed design model (feed-forward, anti-windup limits).
    cp : ndarray
        Packed controller parameters (:func:`.layout.pack_controller`).
    cs : ndarray, shape (N_CSTATE,)
        Controller state, advanced in place.
    fz_in, fz_rules, fz_out, fz_same : ndarray
        Fuzzy tables (:func:`.layout.fuzzy_tables`).
    out : ndarray, shape (N_OUT,)
        Outputs, layout :data:`.layout.OUTPUT_NAMES`. The outputs of a disabled block
        are not written: pass the same array, initially zero, at every sample.

    Notes
    -----
    Paper Eq. 17 (trajectory), 18-19 (feed-forward, corrected), 20-21 (fuzzy
    PID), Figure 5 (force loop); anti-windup by conditional integration
    (:mod:`hasctl.controllers.kernels.pid`).
    """
    dt = cp[C_DT]
    traj = cp[C_TRAJ] != 0.0
    fuzzy = cp[C_FUZZY] != 0.0
    force = cp[C_FORCE] != 0.0
    # Each block reads and writes only its own state and outputs, inside its branch: a
    # disabled block costs nothing, and its outputs keep the zeros ``out`` starts with.

    # trajectory (Eq. 17)
    if traj:
        xt = cs[S_TR]
        vt = cs[S_TR + 1]
        at, jt = sample_jerk(xt, vt, x_r, cs[S_XRP], dt, cp[C_TW], cp[C_TW + 1],
                             cp[C_TW + 2], cp[C_TW + 3])
        x_ref = xt
        out[O_XTR] = xt
        out[O_VTR] = vt
        out[O_ATR] = at
        out[O_JTR] = jt
    else:
        xt, vt, at, jt = x_r, 0.0, 0.0, 0.0
        x_ref = x_r
        out[O_XTR] = x_r
    out[O_XREF] = x_ref

    # position loops (Eq. 20-21)
    e_s, e_m = position_errors(x_r, y, cp, cs)
    ps_i = cs[S_PS]
    pm_i = cs[S_PM]
    d_s = filtered_rate(cs[S_PS + 2], e_s, cs[S_PS + 1], cp[C_TUS_S], cp[C_TUS_S + 1])
    d_m = filtered_rate(cs[S_PM + 2], e_m, cs[S_PM + 1], cp[C_TUS_M], cp[C_TUS_M + 1])
    # the schedulers run every C_SCHED-th sample (counter 0), K' held in between
    cnt = cs[S_CNT]
    sched = cnt == 0.0
    cs[S_CNT] = 0.0 if cnt + 1.0 >= cp[C_SCHED] else cnt + 1.0
    if fuzzy:
        if sched:
            k0, k1, k2, fz0, fz1 = _schedule3(cp[C_GE] * e_s, cp[C_GDE] * d_s, cp, C_LIM0,
                                              fz_in, 0, fz_rules, 0, fz_out, fz_same, 0)
            k3, k4, k5, fz2, fz3 = _schedule3(cp[C_GE] * e_m, cp[C_GDE] * d_m, cp, C_LIM0,
                                              fz_in, 0, fz_rules, 0, fz_out, fz_same, 0)
            cs[S_KQ], cs[S_KQ + 1], cs[S_KQ + 2] = k0, k1, k2
            cs[S_KQ + 3], cs[S_KQ + 4], cs[S_KQ + 5] = k3, k4, k5
            out[O_FZ0] = 1.0 if fz0 else 0.0
            out[O_FZ0 + 1] = 1.0 if fz1 else 0.0
            out[O_FZ0 + 2] = 1.0 if fz2 else 0.0
            out[O_FZ0 + 3] = 1.0 if fz3 else 0.0
        else:
            k0, k1, k2 = cs[S_KQ], cs[S_KQ + 1], cs[S_KQ + 2]
            k3, k4, k5 = cs[S_KQ + 3], cs[S_KQ + 4], cs[S_KQ + 5]
            out[O_FZ0] = 0.0
            out[O_FZ0 + 1] = 0.0
            out[O_FZ0 + 2] = 0.0
            out[O_FZ0 + 3] = 0.0
        g_sp, g_si, g_sd = _range(cp, C_R0, k0), _range(cp, C_R0 + 2, k1), \
            _range(cp, C_R0 + 4, k2)
        g_mp, g_mi, g_md = _range(cp, C_R0 + 6, k3), _range(cp, C_R0 + 8, k4), \
            _range(cp, C_R0 + 10, k5)
    else:
        g_sp, g_si, g_sd = cp[C_SG], cp[C_SG + 1], cp[C_SG + 2]
        g_mp, g_mi, g_md = cp[C_MG], cp[C_MG + 1], cp[C_MG + 2]
    u1 = pid_output(e_s, ps_i, d_s, g_sp, g_sd)
    u2 = pid_output(e_m, pm_i, d_m, g_mp, g_md)
    # a user's LTI block replaces a loop's PID (its gains logged as 0, not scheduled)
    lti_s = cp[C_LTI_S] != 0.0
    lti_m = cp[C_LTI_M] != 0.0
    if lti_s:
        u1 = lti_output(cp, C_LTI_S, cs, e_s, y[IY_FS], y[IY_VS])
        g_sp = g_si = g_sd = 0.0
        if fuzzy:
            out[O_FZ0:O_FZ0 + 2] = 0.0
    if lti_m:
        u2 = lti_output(cp, C_LTI_M, cs, e_m, y[IY_FM], y[IY_VM])
        g_mp = g_mi = g_md = 0.0
        if fuzzy:
            out[O_FZ0 + 2:O_FZ0 + 4] = 0.0
    _store_loops(out, O_GAIN0, g_sp, g_si, g_sd, g_mp, g_mi, g_md, O_U1, u1, u2)

    # feed-forward (Eq. 18-19, corrected)
    uff_s = 0.0
    uff_m = 0.0
    if cp[C_FF] != 0.0:
        f_s = y[IY_FS]
        f_m = y[IY_FM]
        if cp[C_FF_MEAS] != 0.0:
            ms_d = filtered_rate(cs[S_MS + 1], f_s, cs[S_MS], cp[C_TUS_F], cp[C_TUS_F + 1])
            mm_d = filtered_rate(cs[S_MM + 1], f_m, cs[S_MM], cp[C_TUS_F], cp[C_TUS_F + 1])
            cs[S_MS], cs[S_MS + 1], cs[S_MM], cs[S_MM + 1] = f_s, ms_d, f_m, mm_d
            uff_s = ff_sha(vt, at, jt, f_s, ms_d, d)
            uff_m = ff_ema(vt, at, jt, f_m, mm_d, d)
        else:
            fsh, dfsh, fmh, dfmh = predicted_share(xt, vt, at, jt, d)
            uff_s = ff_sha(vt, at, jt, fsh, dfsh, d)
            uff_m = ff_ema(vt, at, jt, fmh, dfmh, d)
        out[O_FFS] = uff_s
        out[O_FFM] = uff_m

    # force loops (Figure 5): e_f = (F_s + F_m)/2 - F_own
    u11 = 0.0
    u21 = 0.0
    lti_fs = lti_fm = False
    if force:
        f_s = y[IY_FS]
        f_m = y[IY_FM]
        f_ref = 0.5 * (f_s + f_m)
        e_fs = f_ref - f_s
        e_fm = f_ref - f_m
        fs_d = filtered_rate(cs[S_FS + 2], e_fs, cs[S_FS + 1], cp[C_TUS_F], cp[C_TUS_F + 1])
        fm_d = filtered_rate(cs[S_FM + 2], e_fm, cs[S_FM + 1], cp[C_TUS_F], cp[C_TUS_F + 1])
        if fuzzy and sched:
            k6, k7, k8, fz4, fz5 = _schedule3(cp[C_DF1] * e_fs, cp[C_DF2] * fs_d, cp,
                                              C_LIM_FORCE, fz_in, 2, fz_rules, 1, fz_out,
                                              fz_same, 3)
            k9, k10, k11, fz6, fz7 = _schedule3(cp[C_DF1] * e_fm, cp[C_DF2] * fm_d, cp,
                                                C_LIM_FORCE, fz_in, 2, fz_rules, 1, fz_out,
                                                fz_same, 6)
            cs[S_KQ + 6], cs[S_KQ + 7], cs[S_KQ + 8] = k6, k7, k8
            cs[S_KQ + 9], cs[S_KQ + 10], cs[S_KQ + 11] = k9, k10, k11
            out[O_FZ0 + 4] = 1.0 if fz4 else 0.0
            out[O_FZ0 + 5] = 1.0 if fz5 else 0.0
            out[O_FZ0 + 6] = 1.0 if fz6 else 0.0
            out[O_FZ0 + 7] = 1.0 if fz7 else 0.0
        elif fuzzy:
            k6, k7, k8 = cs[S_KQ + 6], cs[S_KQ + 7], cs[S_KQ + 8]
            k9, k10, k11 = cs[S_KQ + 9], cs[S_KQ + 10], cs[S_KQ + 11]
            out[O_FZ0 + 4:O_FZ0 + 8] = 0.0
        else:      # mid-range (K' = 0.5) without scheduling
            k6 = k7 = k8 = k9 = k10 = k11 = 0.5
        gf0, gf1, gf2 = _range(cp, C_F0, k6), _range(cp, C_F0 + 2, k7), \
            _range(cp, C_F0 + 4, k8)
        gf3, gf4, gf5 = _range(cp, C_F0 + 6, k9), _range(cp, C_F0 + 8, k10), \
            _range(cp, C_F0 + 10, k11)
        u11 = pid_output(e_fs, cs[S_FS], fs_d, gf0, gf2)
        u21 = pid_output(e_fm, cs[S_FM], fm_d, gf3, gf5)
        # a user's LTI block replaces an actuator's force PID (gains 0, not scheduled)
        lti_fs = cp[C_LTI_FS] != 0.0
        lti_fm = cp[C_LTI_FM] != 0.0
        if lti_fs:
            u11 = lti_output(cp, C_LTI_FS, cs, e_fs, 0.0, 0.0)
            gf0 = gf1 = gf2 = 0.0
            if fuzzy:
                out[O_FZ0 + 4:O_FZ0 + 6] = 0.0
        if lti_fm:
            u21 = lti_output(cp, C_LTI_FM, cs, e_fm, 0.0, 0.0)
            gf3 = gf4 = gf5 = 0.0
            if fuzzy:
                out[O_FZ0 + 6:O_FZ0 + 8] = 0.0
        _store_loops(out, O_GAIN_F, gf0, gf1, gf2, gf3, gf4, gf5, O_U11, u11, u21)

    u_sv = u1 + uff_s + u11
    u_m = u2 + uff_m + u21
    out[O_USV] = u_sv
    out[O_UM] = u_m

    # integrators with conditional integration, then the trajectory state
    lim_on = d[P_LIMITS] != 0.0
    ps_i, hs = pid_integrate(ps_i, e_s, g_si, dt, u_sv, d[P_ISV_MAX], lim_on)
    pm_i, hm = pid_integrate(pm_i, e_m, g_mi, dt, u_m, d[P_UM_MAX], lim_on)
    cs[S_PS], cs[S_PS + 1], cs[S_PS + 2] = ps_i, e_s, d_s
    cs[S_PM], cs[S_PM + 1], cs[S_PM + 2] = pm_i, e_m, d_m
    if lti_s:
        hs = lti_update(cp, C_LTI_S, cs, e_s, y[IY_FS], y[IY_VS], u_sv, d[P_ISV_MAX], lim_on)
    if lti_m:
        hm = lti_update(cp, C_LTI_M, cs, e_m, y[IY_FM], y[IY_VM], u_m, d[P_UM_MAX], lim_on)
    if force:
        fs_i, hfs = pid_integrate(cs[S_FS], e_fs, gf1, dt, u_sv, d[P_ISV_MAX], lim_on)
        fm_i, hfm = pid_integrate(cs[S_FM], e_fm, gf4, dt, u_m, d[P_UM_MAX], lim_on)
        cs[S_FS], cs[S_FS + 1], cs[S_FS + 2] = fs_i, e_fs, fs_d
        cs[S_FM], cs[S_FM + 1], cs[S_FM + 2] = fm_i, e_fm, fm_d
        if lti_fs:
            hfs = lti_update(cp, C_LTI_FS, cs, e_fs, 0.0, 0.0, u_sv, d[P_ISV_MAX], lim_on)
        if lti_fm:
            hfm = lti_update(cp, C_LTI_FM, cs, e_fm, 0.0, 0.0, u_m, d[P_UM_MAX], lim_on)
        hs = hfs or hs
        hm = hfm or hm
    out[O_AW0] = 1.0 if hs else 0.0
    out[O_AW0 + 1] = 1.0 if hm else 0.0
    if traj:
        cs[S_TR], cs[S_TR + 1] = trajectory_step(cs[S_TR], cs[S_TR + 1], x_r, dt,
                                                 cp[C_TW + 4], cp[C_TW], cp[C_TW + 1],
                                                 cp[C_TW + 2], cp[C_TW + 3])
    cs[S_XRP] = x_r
