"""The compiled sampled-data loop: sensors, controllers, hold and plant in one numba function.

Every controller sample the sensor layer (:func:`hasctl.plant.sensors.measure`, then
with non-ideal sensors :func:`hasctl.plant.sensors.corrupt`: noise and quantisation)
turns the true plant state into measurements; the controllers
(:func:`hasctl.controllers.kernels.step.controller_step`) read those and their
design model, and their commands are held constant (zero-order hold) while the
continuous plant, :func:`hasctl.plant.rhs.plant_rhs` (the same function as
:meth:`hasctl.Plant.nonlinear`), is integrated to the next sample with
``substeps`` classical RK4 steps. The jerk load is evaluated at the RK4 stage
times (it is continuous, not sampled). The whole loop is one numba function
(``cache=True``), run in chunks so that a wall-time cap can stop a runaway run
between chunks. :func:`hasctl.simulation.runner.run_job` runs a prepared job through it;
:func:`hasctl.simulation.engine.simulate` is the public entry point.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from .._jit import njit
from ..controllers.kernels.layout import N_OUT, O_UM, O_USV, S_PM, S_PS
from ..controllers.kernels.monitor import (
    ACT_EMA,
    ACT_NONE,
    ACT_SHA,
    MP_ON,
    MS_LATCH,
    monitor_step,
)
from ..controllers.kernels.step import controller_step
from ..plant.faults import (
    F_K0,
    F_KIND,
    F_SIZE,
    PLANT_FAULTS,
    SENSOR_FAULTS,
    VALVE_BIAS,
    fault_onset,
    modes_commanded,
    reconfigure,
    sensor_fault,
)
from ..plant.layout import (
    IU_M,
    IU_SV,
    IX_IM,
    IX_VM,
    IX_XC,
    IX_XM,
    IX_XS,
    N_INPUTS,
    N_MEAS,
    N_STATES,
    P_IM_MAX,
    P_INV_L,
    P_ISV_MAX,
    P_KE,
    P_KMS,
    P_KS,
    P_KSV,
    P_LIMITS,
    P_NKIN,
    P_R,
    P_UM_MAX,
    P_XSV_MAX,
)
from ..plant.rhs import connection_forces, held, limit_flags
from ..plant.sensors import corrupt, measure
from .discrete import N_Z, Z_DF, Z_F, Z_UM, Z_XSV
from .layout import (
    K_AW0,
    K_FZ0,
    K_LIM0,
    L_CMD,
    L_FORCE0,
    L_LIM0,
    L_LOAD,
    L_OUT0,
    L_STATE0,
    L_T,
    N_AW,
    N_FZ,
    N_LOG,
    O_AW0,
    O_FZ0,
    S_CLAMPED,
    S_EVENTS,
    S_EXACT,
    S_HYBRID,
    S_KINK,
    S_RK4,
)
from .load import trapezoid
from .metrics import accumulate
from .plant_step import Q_TAYLOR, fault_rk4_step, hybrid_step, rk4_step

if TYPE_CHECKING:
    pass

__all__ = ["N_WORK"]

_CHUNK = 5000
# work space of the compiled loop: offsets into one array
_W_OUT = 0
_W_Y = _W_OUT + N_OUT
_W_U = _W_Y + N_MEAS
_W_R = _W_U + N_INPUTS
_W_Z = _W_R + 5 * N_STATES
_W_V = _W_Z + N_Z
N_WORK = _W_V + (Q_TAYLOR + 1) * N_Z


_LOG_AHEAD = 8
"""Log rows the loop prefetches ahead of the one it writes."""


@intrinsic
def _prefetch_row(typingctx, arr, row):
    """Prefetch (for writing) the cache lines of row ``row`` of a C-contiguous 2-D float64
    array: a hint only (no effect on any value; a prefetch never faults).

    The log is written one row per sample; without the hint each new line's fetch
    before the write stalls the loop (read-for-ownership from memory), ~40 % of the
    log's cost (``benchmarks/bench_engine.py``).
    """
    if not (isinstance(arr, types.Array) and arr.ndim == 2 and arr.layout == "C"
            and isinstance(row, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        i64 = ir.IntType(64)
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]),
            "llvm.prefetch.p0")
        stride = builder.extract_value(ary.strides, 0)
        start = builder.add(builder.ptrtoint(ary.data, i64),
                            builder.mul(builder.sext(args[1], i64), stride))
        n_lines = (signature.args[0].dtype.bitwidth // 8 * N_LOG + 63) // 64
        for line in range(n_lines + 1):     # the row may start inside a line
            addr = builder.inttoptr(builder.add(start, i64(64 * line)), i8p)
            builder.call(fn, [addr, i32(1), i32(3), i32(1)])   # write, keep, data
        return context.get_dummy_value()

    return types.void(arr, row), codegen


class _NoDisc:
    """Placeholder arrays for the compiled loop in RK4 mode (never read there)."""

    D = DL = np.zeros((N_Z, N_STATES))
    M = ML = np.zeros((N_Z, N_Z))
    kbad = np.array([2**62], dtype=np.int64)
    corr = np.zeros((1, N_STATES))


_NO_DISC = _NoDisc()


@njit(_nrt=False)
def _run_chunk(k0, k1, x, p, d, cp, cs, fz_in, fz_rules, fz_out, fz_same, cmd, lp, dt, nsub,
               mode, D, DL, M, ML, kbad, corr, r_c, log_every, log, counts, acc, stats, lim,
               wk, bounds, sens_on, noise, quanta, fp, mp, ms, ref, cp_solo, lane, inj, inj_ch):
    """Samples k0..k1-1; returns (status, index, state): 0 ok, 1 a state non-finite or
    outside its envelope ``|x_i| <= bounds[i]`` after sample ``index`` (checked every
    sample; :mod:`hasctl.simulation.divergence`).

    ``mode`` 0: RK4 (``nsub`` steps per sample) for every sample; 1: exact (``D``,
    ``DL``), hybrid through limiter events (``M``, ``ML``), kink corrections (``kbad``,
    ``corr``). ``log_every`` 0: no log. ``lim[0]``: limiter state carried between
    chunks (0 free, +-1 current held). ``wk``: work space (:data:`N_WORK` zeros), the
    same array for every chunk of a run (the outputs of a disabled controller block
    keep their initial zero). ``sens_on`` 1: the measurements get sample ``k``'s row of
    ``noise`` and are quantised to ``quanta`` (:func:`hasctl.plant.sensors.corrupt`); 0:
    ideal sensors (``noise`` is then never read). ``fp``: the packed fault
    (:mod:`hasctl.plant.faults`; kind 0 none): from its onset sample on, a sensor fault
    corrupts the measured position after the noise, a valve bias is added to the valve
    current the plant sees (the log keeps the controller's command), and a plant fault is
    integrated with :func:`fault_rk4_step` (the onset sample's state change first,
    :func:`hasctl.plant.faults.fault_onset`).

    Monitoring and reconfiguration (docs/model.md, 'Monitoring and reconfiguration'):
    with ``mp[MP_ON]`` set, every sample until they latch the monitors
    (:func:`hasctl.controllers.kernels.monitor.monitor_step`) read the measurements and
    the design model's predicted lane positions ``ref[k]``; their action passivates a
    lane in the plant (:func:`hasctl.plant.faults.reconfigure`) from this sample on and
    switches the controller to ``cp_solo``. ``lane``: ``[SHA active, EMA active,
    switched this sample]``, carried between chunks. A passive lane's command is zero
    and its position integrator tracks it (``I -= u``: its output stays zero); at a
    switch the surviving lane's position PID restarts with a zero integral (the integral
    built against the failed lane is not the survivor's equilibrium). Any commanded lane
    mode (also a standby lane) integrates the plant with :func:`fault_rk4_step`.
    ``inj_ch`` 1 or 2: ``inj[k]`` is added to ``u_sv`` or ``u_m`` after the controller
    (the plant sees the sum, the log keeps the controller's output;
    :mod:`hasctl.simulation.injection`); 0: ``inj`` is never read.

    Compiled without numba's reference counting (``_nrt=False``): the loop allocates
    nothing, and with reference counting every array variable of the inlined controller
    step cost an atomic increment and decrement per sample (about half the run time,
    ``benchmarks/bench_engine.py``). The arrays arrive without a memory-info pointer, so
    what reference counting the callees keep is a test for null.

    Within a sample the plant side works on local scalars; the loop-invariant
    parameters are read once per chunk.
    """
    out = wk[_W_OUT:_W_OUT + N_OUT]
    y = wk[_W_Y:_W_Y + N_MEAS]
    u = wk[_W_U:_W_U + N_INPUTS]
    r1 = wk[_W_R:_W_R + N_STATES]
    r2 = wk[_W_R + N_STATES:_W_R + 2 * N_STATES]
    r3 = wk[_W_R + 2 * N_STATES:_W_R + 3 * N_STATES]
    r4 = wk[_W_R + 3 * N_STATES:_W_R + 4 * N_STATES]
    xn = wk[_W_R + 4 * N_STATES:_W_R + 5 * N_STATES]
    z = wk[_W_Z:_W_Z + N_Z]
    V = wk[_W_V:_W_V + (Q_TAYLOR + 1) * N_Z].reshape((Q_TAYLOR + 1, N_Z))
    lim_on = p[P_LIMITS] != 0.0
    k_s, k_ms = p[P_KS], p[P_KMS]
    ksv, isv_max, xsv_max = p[P_KSV], p[P_ISV_MAX], p[P_XSV_MAX]
    um_max, im_max = p[P_UM_MAX], p[P_IM_MAX]
    ke_n = p[P_KE] * p[P_NKIN]
    r_m = p[P_R]
    inv_l = p[P_INV_L]
    l0, l1, l2, l3, l4 = lp[0], lp[1], lp[2], lp[3], lp[4]
    t_on = l0
    k_fault, f_plant, f_sens, f_bias = _fault_flags(fp, k1 + 1)
    mon_on = mp[MP_ON] != 0.0
    cmd_modes = modes_commanded(fp)
    act_s = lane[0] != 0.0
    act_m = lane[1] != 0.0
    switched = lane[2] != 0.0
    ib = 0
    while kbad[ib] < k0:
        ib += 1
    clamp = lim[0]
    n_rows = log.shape[0]
    if log_every > 0:       # the next logged sample and its row
        r = (k0 + log_every - 1) // log_every
        k_log = r * log_every
    else:
        r = 0
        k_log = -1
    for k in range(k0, k1):
        t = k * dt
        x_r = cmd[k]
        f_on = _sense(k, t, x, p, y, sens_on, noise, quanta, fp, f_sens, k_fault)
        f_s, f_m = connection_forces(x[IX_XS], x[IX_XM], x[IX_XC], k_s, k_ms)
        if mon_on and ms[MS_LATCH] == 0.0:
            a = monitor_step(k, y, ref[k, 0], ref[k, 1], act_s, act_m, mp, ms)
            if a != ACT_NONE:
                reconfigure(x, fp, 0 if a == ACT_SHA else 1)
                act_s = a != ACT_SHA
                act_m = a != ACT_EMA
                switched = True
                cmd_modes = modes_commanded(fp)
        both = act_s and act_m
        cpk = cp if both else cp_solo
        pre_s = cs[S_PS]        # the integrals before this sample's step
        pre_m = cs[S_PM]
        controller_step(x_r, y, d, cpk, cs, fz_in, fz_rules, fz_out, fz_same, out)
        u_sv = out[O_USV]
        u_m = out[O_UM]
        if switched or not both:
            if not act_s:
                cs[S_PS] -= u_sv
                u_sv = 0.0
            elif switched:          # the survivor's PID restarts with a zero integral
                cs[S_PS] -= pre_s
                u_sv -= pre_s
            if not act_m:
                cs[S_PM] -= u_m
                u_m = 0.0
            elif switched:
                cs[S_PM] -= pre_m
                u_m -= pre_m
            out[O_USV] = u_sv
            out[O_UM] = u_m
            switched = False
        u_sv_cmd = u_sv
        u_m_cmd = u_m
        if inj_ch != 0:
            if inj_ch == 1:
                u_sv = u_sv + inj[k]
            else:
                u_m = u_m + inj[k]
        if f_on and f_bias:
            u_sv = u_sv + fp[F_SIZE]
        fa = trapezoid(t, l0, l1, l2, l3, l4)
        c0, c1, c2, c3 = limit_flags(u_sv, u_m, x[IX_IM], ksv, isv_max, xsv_max, um_max,
                                     im_max, lim_on)
        counts[K_LIM0] += c0
        counts[K_LIM0 + 1] += c1
        counts[K_LIM0 + 2] += c2
        counts[K_LIM0 + 3] += c3
        for q in range(N_FZ):
            counts[K_FZ0 + q] += out[O_FZ0 + q]
        for q in range(N_AW):
            counts[K_AW0 + q] += out[O_AW0 + q]
        accumulate(acc, t, t_on, x_r, x[IX_XC], r_c, f_s, f_m, x[IX_XS], x[IX_XM], u_sv_cmd,
                   u_m_cmd, x[IX_IM])
        if k == k_log:
            log[r, L_T] = t
            log[r, L_CMD] = x_r
            for i in range(N_STATES):
                log[r, L_STATE0 + i] = x[i]
            log[r, L_FORCE0] = f_s
            log[r, L_FORCE0 + 1] = f_m
            log[r, L_LOAD] = fa
            log[r, L_LIM0] = c0
            log[r, L_LIM0 + 1] = c1
            log[r, L_LIM0 + 2] = c2
            log[r, L_LIM0 + 3] = c3
            for q in range(N_OUT):
                log[r, L_OUT0 + q] = out[q]
            r += 1
            k_log += log_every
            if r + _LOG_AHEAD < n_rows:
                _prefetch_row(log, r + _LOG_AHEAD)
        f_rk4 = (f_on and f_plant) or cmd_modes
        use_rk4 = mode == 0 or f_rk4
        if not use_rk4:
            xsv, um = held(u_sv, u_m, ksv, isv_max, xsv_max, um_max, lim_on)
            dfa = trapezoid(t + dt, l0, l1, l2, l3, l4) - fa
            at_bp = kbad[ib] == k
            i_m = x[IX_IM]
            di0 = (um - ke_n * x[IX_VM] - r_m * i_m) * inv_l
            if clamp == 0 and lim_on:      # the limiter engages where the drive pushes past it
                if i_m >= im_max and di0 > 0.0:
                    clamp = 1
                elif i_m <= -im_max and di0 < 0.0:
                    clamp = -1
            Dk = DL if clamp != 0 else D
            for i in range(N_STATES):
                acc_i = (Dk[Z_XSV, i] * xsv + Dk[Z_UM, i] * um + Dk[Z_F, i] * fa
                         + Dk[Z_DF, i] * dfa)
                for j in range(N_STATES):
                    acc_i += Dk[j, i] * x[j]
                xn[i] = acc_i
            if at_bp:
                for i in range(N_STATES):
                    xn[i] += corr[ib, i]
            slow = False
            if clamp == 0 and lim_on:
                # |i_m| can reach its limit inside the sample only if an endpoint plus half
                # a sample of the larger endpoint slope does (smooth i_m over 100 us)
                di1 = (um - ke_n * xn[IX_VM] - r_m * xn[IX_IM]) * inv_l
                reach = max(abs(i_m), abs(xn[IX_IM])) + 0.5 * dt * max(abs(di0), abs(di1))
                slow = reach >= im_max
            elif clamp != 0:
                xn[IX_IM] = clamp * im_max
                # held current: released where the free derivative stops pushing outward
                di1 = (um - ke_n * xn[IX_VM] - r_m * xn[IX_IM]) * inv_l
                slow = not clamp * di1 > 0.0
            if slow and at_bp:
                use_rk4 = True
            elif slow:
                for i in range(N_STATES):
                    z[i] = x[i]
                z[Z_XSV] = xsv
                z[Z_UM] = um
                z[Z_F] = fa
                z[Z_DF] = dfa
                clamp, n_ev = hybrid_step(z, clamp, dt, M, ML, V, im_max, um, ke_n, r_m)
                for i in range(N_STATES):
                    x[i] = z[i]
                stats[S_HYBRID] += 1.0
                stats[S_EVENTS] += n_ev
            else:
                for i in range(N_STATES):
                    x[i] = xn[i]
                stats[S_CLAMPED if clamp != 0 else S_EXACT] += 1.0
            if at_bp:
                ib += 1
                stats[S_KINK] += 0.0 if use_rk4 else 1.0
        if use_rk4:
            u[IU_SV] = u_sv
            u[IU_M] = u_m
            if f_rk4:
                fault_rk4_step(x, u, p, fp, t, dt, nsub, lp, r1, r2, r3, r4, xn)
            else:
                rk4_step(x, u, p, t, dt, nsub, lp, r1, r2, r3, r4, xn)
            stats[S_RK4] += 1.0
            clamp = 0
        for i in range(N_STATES):
            if not abs(x[i]) <= bounds[i]:      # also true for NaN
                lim[0] = clamp
                _store_lanes(lane, act_s, act_m, switched)
                return 1, k, i
    lim[0] = clamp
    _store_lanes(lane, act_s, act_m, switched)
    return 0, k1, -1


@njit(inline="always")
def _fault_flags(fp, k_none):
    """``(k_fault, plant fault, sensor fault, valve bias)`` of the packed fault ``fp``.

    ``k_fault`` is the onset sample, or ``k_none`` (a sample the run never reaches) when
    there is no fault.
    """
    f_kind = int(fp[F_KIND])
    k_fault = int(fp[F_K0]) if f_kind != 0 else k_none
    f_plant = False
    f_sens = False
    for q in PLANT_FAULTS:
        f_plant = f_plant or f_kind == q
    for q in SENSOR_FAULTS:
        f_sens = f_sens or f_kind == q
    return k_fault, f_plant, f_sens, f_kind == VALVE_BIAS


@njit(inline="always")
def _sense(k, t, x, p, y, sens_on, noise, quanta, fp, f_sens, k_fault):
    """The measurements ``y`` of sample ``k`` (time ``t`` [s]); returns whether the fault is on.

    At the fault's onset sample its state change is applied to ``x`` first (and a stuck
    sensor's value stored in ``fp``); then the sensor layer, the noise and quantisation
    (``sens_on``), and a sensor fault. The one home of this order: the compiled loop and
    the Python-controller path (:func:`_run_python`, on copies of ``x`` and ``fp``) both
    call it.
    """
    f_on = k >= k_fault
    if f_on and k == k_fault:
        fault_onset(x, fp)
    measure(x, p, y)
    if sens_on != 0:
        corrupt(y, noise, k, quanta)
    if f_on and f_sens:
        sensor_fault(y, fp, k == k_fault, t)
    return f_on


@njit(inline="always")
def _store_lanes(lane, act_s, act_m, switched):
    lane[0] = 1.0 if act_s else 0.0
    lane[1] = 1.0 if act_m else 0.0
    lane[2] = 1.0 if switched else 0.0
