"""Layouts of the controller's packed vectors, and :func:`pack_controller`.

One home for every index into the controller parameter vector ``cp``, the
controller state ``cs`` and the output vector ``out`` of
:func:`hasctl.controllers.kernels.step.controller_step`, and for the packing
of a :class:`~hasctl.controllers.strategies.Strategy` into them. Blocks are
declared by name and size; the indices follow from the declarations.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np

from ...errors import ParameterError
from ..gains import gain_unit

if TYPE_CHECKING:
    from ..strategies import Strategy

__all__ = ["CP_BLOCKS", "CS_BLOCKS", "OUTPUT_NAMES", "OUTPUT_UNITS", "N_CP", "N_CSTATE",
           "N_OUT", "OUT_GAINS", "OUT_AW", "OUT_FZLIM", "FZ_BLOCKS", "pack_controller",
           "C_LTI_S", "C_LTI_M", "C_LTI_FS", "C_LTI_FM",
           "fuzzy_tables"]


def _offsets(blocks):
    out, k = {}, 0
    for name, size in blocks:
        out[name] = k
        k += size
    return out, k


CP_BLOCKS = (
    ("dt", 1),            # sample period [s]
    ("traj", 1), ("ff", 1), ("fuzzy", 1), ("force", 1), ("ff_meas", 1),   # flags 0/1
    ("traj_params", 5),   # omega/(2 zeta) [1/s], 2 zeta omega [rad/s], v_max [m/s],
                          # a_max [m/s^2], dt/6 [s] (kernels.trajectory: no division per sample)
    ("gains_sha", 3),     # kp, ki, kd of the fixed SHA PID [A/m, A/(m s), A s/m]
    ("gains_ema", 3),     # kp, ki, kd of the fixed EMA PID [V/m, V/(m s), V s/m]
    ("ranges", 12),       # (min, max) of the 6 scheduled position gains (Eq. 21)
    ("g_e", 1), ("g_de", 1),   # position scheduler input gains [1/m], [s/m]
    ("d_f1", 1), ("d_f2", 1),  # force scheduler input gains [1/N], [s/N]
    ("force_ranges", 12),      # (min, max) of the 6 force gains
    ("fz_limits", 8),     # complete input ranges: pos e lo/hi, de lo/hi, force e lo/hi, de lo/hi
    ("tustin", 6),        # derivative filters (a, b): SHA, EMA position, force
    ("sched_every", 1),   # the schedulers update every n-th sample
    ("lti", 12),          # user LTI position controllers, SHA then EMA (6 each): inputs m
                          # (0: none, the PID runs), states n, offset of A, B, C, D in cp,
                          # offset of x (and n scratch entries) in cs, input selectors 2, 3
    ("lti_force", 12),    # user LTI force controllers, SHA then EMA: the same 6-entry header
                          # (inputs 1: the force error [N]; 0: none, the force PID runs)
)
"""(name, size) of the blocks of ``cp``, in order."""
_CP, N_CP = _offsets(CP_BLOCKS)
C_DT, C_TRAJ, C_FF, C_FUZZY, C_FORCE, C_FF_MEAS = (_CP[k] for k in (
    "dt", "traj", "ff", "fuzzy", "force", "ff_meas"))
C_TW = _CP["traj_params"]
C_SG, C_MG = _CP["gains_sha"], _CP["gains_ema"]
C_R0 = _CP["ranges"]
C_GE, C_GDE, C_DF1, C_DF2 = _CP["g_e"], _CP["g_de"], _CP["d_f1"], _CP["d_f2"]
C_F0 = _CP["force_ranges"]
C_LIM0 = _CP["fz_limits"]
C_LIM_FORCE = C_LIM0 + 4
C_TUS = _CP["tustin"]
C_TUS_S, C_TUS_M, C_TUS_F = C_TUS, C_TUS + 2, C_TUS + 4
C_SCHED = _CP["sched_every"]
C_LTI_S = _CP["lti"]
C_LTI_M = C_LTI_S + 6
C_LTI_FS = _CP["lti_force"]
C_LTI_FM = C_LTI_FS + 6
L_M, L_N, L_CP, L_CS, L_SEL = range(5)
"""Offsets in a 6-entry LTI header: inputs, states, cp offset, cs offset, selectors (2)."""
SEL_F, SEL_V = 1.0, 2.0
"""Selector codes of the extra LTI inputs: own measured force [N], own velocity [m/s]."""

CS_BLOCKS = (
    ("traj", 2),          # x_tr [m], v_tr [m/s]
    ("pid_sha", 3),       # [I, e_prev, d] of the SHA position PID
    ("pid_ema", 3),
    ("pid_fsha", 3),      # force PIDs
    ("pid_fema", 3),
    ("meas_sha", 2),      # measured-force feed-forward: previous F_s, filtered rate
    ("meas_ema", 2),
    ("x_r_prev", 1),      # previous command [m]
    ("sched_count", 1),   # samples since the last scheduler update
    ("kprime", 12),       # held K': position SHA (3), EMA (3), force SHA (3), EMA (3)
)
"""(name, size) of the blocks of the controller state ``cs``, in order."""
_CS, N_CSTATE = _offsets(CS_BLOCKS)
S_TR, S_PS, S_PM, S_FS, S_FM, S_MS, S_MM, S_XRP, S_CNT, S_KQ = (_CS[k] for k, _n in CS_BLOCKS)

OUTPUT_NAMES = (
    "u_sv", "u_m", "x_ref", "x_tr", "v_tr", "a_tr", "j_tr", "u_1", "u_2", "u_ff_sv", "u_ff_m",
    "u_11", "u_21", "Kp_sha", "Ki_sha", "Kd_sha", "Kp_ema", "Ki_ema", "Kd_ema",
    "Kp_fsha", "Ki_fsha", "Kd_fsha", "Kp_fema", "Ki_fema", "Kd_fema", "aw_sha", "aw_ema",
    "fzlim_pos_e_sha", "fzlim_pos_de_sha", "fzlim_pos_e_ema", "fzlim_pos_de_ema",
    "fzlim_force_e_sha", "fzlim_force_de_sha", "fzlim_force_e_ema", "fzlim_force_de_ema")
"""Controller outputs of one sample (``out``), units in :data:`OUTPUT_UNITS`."""
OUTPUT_UNITS = (
    "A", "V", "m", "m", "m/s", "m/s^2", "m/s^3", "A", "V", "A", "V", "A", "V",
    *(gain_unit(a, t, e) for e in ("m", "N") for a in ("sha", "ema") for t in ("kp", "ki", "kd")),
    "-", "-",
    "-", "-", "-", "-", "-", "-", "-", "-")
N_OUT = len(OUTPUT_NAMES)
_O = {n: k for k, n in enumerate(OUTPUT_NAMES)}
O_USV, O_UM, O_XREF, O_XTR, O_VTR, O_ATR, O_JTR, O_U1, O_U2, O_FFS, O_FFM, O_U11, O_U21 = (
    _O[n] for n in OUTPUT_NAMES[:13])
OUT_GAINS = slice(_O["Kp_sha"], _O["Kd_fema"] + 1)
"""The 12 gains applied in the sample: position SHA, EMA, force SHA, EMA (P, I, D each)."""
OUT_AW = slice(_O["aw_sha"], _O["aw_ema"] + 1)
"""Anti-windup flags (1.0 when an integrator was held): SHA, EMA."""
OUT_FZLIM = slice(_O["fzlim_pos_e_sha"], _O["fzlim_force_de_ema"] + 1)
"""Fuzzy-input limited flags (1.0 when limited): 8 inputs, names in OUTPUT_NAMES."""
O_GAIN0 = OUT_GAINS.start
O_GAIN_F = O_GAIN0 + 6
O_AW0 = OUT_AW.start
O_FZ0 = OUT_FZLIM.start

FZ_BLOCKS = (("position", ("Kp", "Ki", "Kd")),
             ("force", ("Kph", "Kih", "Kdh")),
             ("force", ("Kpm", "Kim", "Kdm")))
"""The three inference blocks of a sample: (scheduler, its outputs in P, I, D order);
rows of the fuzzy output table ``fz_out`` in this order (9 rows)."""


def fuzzy_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The fuzzy schedulers as arrays for the compiled step.

    Returns
    -------
    fz_in : ndarray, shape (4, 5, 3)
        Input sets: position e, de, force e, de [universe units].
    fz_rules : ndarray of int64, shape (2, 5, 5)
        Rule tables: position, force.
    fz_out : ndarray, shape (9, 5, 3)
        Output sets of :data:`FZ_BLOCKS` [-].
    fz_same : ndarray of int64, shape (9,)
        ``fz_same[q]`` = the row of the same block whose K' row ``q`` copies (``q``
        itself when it is inferred): rows sharing one output set
        (:meth:`~hasctl.controllers.fuzzy.FuzzyScheduler.output_groups`) are
        inferred once per block.
    limits : ndarray, shape (8,)
        The complete input ranges (:meth:`FuzzyScheduler.limits`).
    """
    from ..fuzzy import FORCE, POSITION
    sched = {"position": POSITION, "force": FORCE}
    fz_in = np.zeros((4, 5, 3))
    fz_rules = np.zeros((2, 5, 5), dtype=np.int64)
    fz_in[0], fz_in[1], fz_in[2], fz_in[3] = POSITION.e_mf, POSITION.de_mf, FORCE.e_mf, \
        FORCE.de_mf
    fz_rules[0], fz_rules[1] = POSITION.rules, FORCE.rules
    fz_out = np.zeros((9, 5, 3))
    fz_same = np.arange(9, dtype=np.int64)
    row = 0
    for sname, names in FZ_BLOCKS:
        s = sched[sname]
        group = {n: gi for gi, (grp, _mf) in enumerate(s.output_groups()) for n in grp}
        for q, name in enumerate(names):
            fz_out[row + q] = s.out_mf(name)
            first = next(k for k, other in enumerate(names) if group[other] == group[name])
            fz_same[row + q] = row + first
        row += len(names)
    (a, b), (c, d) = POSITION.limits()
    (e, f), (g, h) = FORCE.limits()
    limits = np.array([a, b, c, d, e, f, g, h])
    return fz_in, fz_rules, fz_out, fz_same, limits


@functools.lru_cache(maxsize=1)
def _shared_fuzzy_tables():
    """:func:`fuzzy_tables`, built once and read-only (every packed strategy shares them)."""
    out = fuzzy_tables()
    for a in out:
        a.setflags(write=False)
    return out


def pack_controller(strategy: Strategy, dt: float
                    ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
    """Pack a strategy for :func:`~hasctl.controllers.kernels.step.controller_step`.

    Parameters
    ----------
    strategy : hasctl.controllers.strategies.Strategy
        The controller configuration.
    dt : float
        Controller sample period [s].

    Returns
    -------
    cp : ndarray, shape (N_CP + tail,)
        Controller parameter vector (:data:`CP_BLOCKS`; the discrete matrices of the
        strategy's LTI controllers, position and force, appended, :func:`_pack_lti`).
    cs : ndarray, shape (N_CSTATE + 2 n_lti,)
        Initial controller state (at rest, zero command; :data:`CS_BLOCKS`, then each LTI
        controller's state and scratch).
    tables : tuple of ndarray
        ``(fz_in, fz_rules, fz_out, fz_same)`` (:func:`fuzzy_tables`; read-only arrays
        shared by every packed strategy).
    """
    from .pid import tustin_coefficients
    from .trajectory import trajectory_gains
    cp = np.zeros(N_CP)
    cp[C_DT] = dt
    cp[C_TRAJ] = float(strategy.trajectory)
    cp[C_FF] = float(strategy.feedforward)
    cp[C_FUZZY] = float(strategy.fuzzy)
    cp[C_FORCE] = float(strategy.force_loop)
    cp[C_FF_MEAS] = float(strategy.ff_load == "measured")
    tp = strategy.trajectory_params
    cp[C_TW:C_TW + 2] = trajectory_gains(tp.omega, tp.zeta)
    cp[C_TW + 2:C_TW + 5] = (tp.v_max, tp.a_max, dt / 6.0)
    gs, gm = strategy.gains.sha, strategy.gains.ema
    cp[C_SG:C_SG + 3] = (gs.kp, gs.ki, gs.kd)
    cp[C_MG:C_MG + 3] = (gm.kp, gm.ki, gm.kd)
    cp[C_R0:C_R0 + 12] = strategy.ranges.as_list()
    cp[C_GE] = strategy.scaling.g_e
    cp[C_GDE] = strategy.scaling.g_de
    cp[C_DF1] = strategy.force.d_f1
    cp[C_DF2] = strategy.force.d_f2
    cp[C_F0:C_F0 + 12] = strategy.force.as_list()
    fz_in, fz_rules, fz_out, fz_same, limits = _shared_fuzzy_tables()
    cp[C_LIM0:C_LIM0 + 8] = limits
    cp[C_TUS_S:C_TUS_S + 2] = tustin_coefficients(gs.omega_d, dt)
    cp[C_TUS_M:C_TUS_M + 2] = tustin_coefficients(gm.omega_d, dt)
    cp[C_TUS_F:C_TUS_F + 2] = tustin_coefficients(strategy.force.omega_d, dt)
    fs = 1.0 / dt
    every = fs / strategy.schedule_rate
    n_every = max(1, int(round(every)))
    if strategy.schedule_rate < fs and abs(every - n_every) > 1e-9 * every:
        raise ParameterError(
            f"strategy.schedule_rate = {strategy.schedule_rate:g} Hz must divide the "
            f"controller sample rate {fs:g} Hz (the schedulers update every n-th sample)")
    cp[C_SCHED] = float(n_every)
    tail, n_cs = _pack_lti(strategy, dt, cp)
    cs = np.zeros(N_CSTATE + n_cs)
    if tail:
        cp = np.concatenate([cp, *tail])
    return cp, cs, (fz_in, fz_rules, fz_out, fz_same)


def _pack_lti(strategy, dt, cp):
    """Write the LTI headers into ``cp``; return the blocks to append and the extra state size.

    Each controller's discrete ``(A, B, C, D)`` (:meth:`LTIController.discrete`) is appended
    to ``cp`` row-major; its state (n entries) and a scratch copy (n entries) follow the fixed
    controller state, in the order SHA, EMA position, SHA, EMA force. No controller: header
    all zero, nothing appended (the packed arrays of every other strategy are unchanged but
    for the 24 zero header entries).
    """
    tail, off, n_cs = [], N_CP, 0
    for h, ctrl in ((C_LTI_S, strategy.sha_controller), (C_LTI_M, strategy.ema_controller),
                    (C_LTI_FS, strategy.sha_force_controller),
                    (C_LTI_FM, strategy.ema_force_controller)):
        if ctrl is None:
            continue
        A, B, C, D = ctrl.discrete(dt)
        n, m = A.shape[0], B.shape[1] if B.size else len(ctrl.inputs)
        sel = [SEL_F if i == "F" else SEL_V for i in ctrl.inputs[1:]] + [0.0, 0.0]
        cp[h:h + 6] = (float(m), float(n), float(off), float(N_CSTATE + n_cs), sel[0], sel[1])
        block = np.concatenate([A.ravel(), B.ravel(), C.ravel(), D.ravel()])
        tail.append(block)
        off += block.size
        n_cs += 2 * n
    return tail, n_cs
