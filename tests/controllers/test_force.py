"""The force loops (docs/model.md, section 'Force loops'; paper Figure 5): sign and effect.

Documented rule: equal load sharing, ``F_ref = (F_s + F_m)/2``, ``e_fs = F_ref - F_s =
-F_fight/2``, ``e_fm = F_ref - F_m = +F_fight/2``, ``u_11 = PID_fs(e_fs)`` [A] added to
``u_sv``, ``u_21 = PID_fm(e_fm)`` [V] added to ``u_m``; with ``F_fight > 0`` (SHA pushing
harder) the SHA's correction is negative and the EMA's positive. Without scheduling the
force PIDs use the mid-range gains (``K' = 0.5`` in Eq. 21); the rate of the D-term is the
Tustin filtered derivative with corner ``force.omega_d``; the integral is forward Euler
after the output (:mod:`hasctl.controllers.kernels.pid`).

The unit tests call the compiled ``controller_step`` from Python with hand-made
measurements ``y = [x_s, x_m, F_s, F_m, v_s, v_m]`` (positions zero and no trajectory, so
the position PIDs and the feed-forward contribute exactly nothing) and compare with the
PID written out by hand. The closed-loop tests run the step scenario with and without the
force loop and recompute ``u_11``, ``u_21`` from the logged forces with numpy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hasctl.controllers.force import ForceLoopParams
from hasctl.controllers.fuzzy import FORCE
from hasctl.controllers.kernels.layout import (
    N_OUT,
    O_GAIN_F,
    O_U1,
    O_U2,
    O_U11,
    O_U21,
    O_UM,
    O_USV,
    OUTPUT_NAMES,
    pack_controller,
)
from hasctl.controllers.kernels.step import controller_step
from hasctl.controllers.strategies import STRATEGIES, Strategy
from hasctl.parameters import TABLE5
from hasctl.plant import PlantOptions
from hasctl.plant.layout import IY_FM, IY_FS, N_MEAS, pack_parameters
from hasctl.simulation import SCENARIOS, simulate

DT = 1e-4                                     # controller sample period [s]
D = pack_parameters(TABLE5, PlantOptions())   # design model (limits on: 0.2 A, 270 V)
# force gains with a non-zero D-term so that the Tustin derivative is exercised;
# ranges (min, max): SHA [A/N, A/(N s), A s/N], EMA [V/N, V/(N s), V s/N]
FORCE_PARAMS = ForceLoopParams(sha_kp=(1e-6, 3e-6), sha_ki=(1e-5, 3e-5), sha_kd=(1e-9, 3e-9),
                               ema_kp=(1e-4, 3e-4), ema_ki=(1e-3, 3e-3), ema_kd=(1e-7, 3e-7),
                               omega_d=1000.0)
# mid-range gains by hand, K = (K_max - K_min) 0.5 + K_min = (K_min + K_max)/2
KP_S, KI_S, KD_S = 2e-6, 2e-5, 2e-9
KP_M, KI_M, KD_M = 2e-4, 2e-3, 2e-7
# Tustin filter of omega_d s/(s + omega_d) at dt: a = (2 - w dt)/(2 + w dt) = 1.9/2.1,
# b = 2 w/(2 + w dt) = 2000/2.1 [1/s]
A_T, B_T = 1.9 / 2.1, 2000.0 / 2.1
# Every hand value below is the same handful of products and sums as the compiled step,
# in a possibly different order: a few roundings, 1e-14 relative (a sign error is -100 %,
# a dropped term >= 10 %).
REL = 1e-14


def _step(strategy, f_s, f_m, n=1):
    """n controller samples with x_s = x_m = 0, zero command and forces F_s, F_m [N]."""
    cp, cs, tables = pack_controller(strategy, DT)
    y = np.zeros(N_MEAS)
    y[IY_FS], y[IY_FM] = f_s, f_m
    outs = []
    for _ in range(n):
        out = np.zeros(N_OUT)
        controller_step(0.0, y, D, cp, cs, *tables, out)
        outs.append(out)
    return outs


PID_FORCE = Strategy(name="pid+force", force_loop=True, force=FORCE_PARAMS)


def test_layout_names():
    assert (OUTPUT_NAMES[O_U11], OUTPUT_NAMES[O_U21]) == ("u_11", "u_21")
    assert OUTPUT_NAMES[O_GAIN_F:O_GAIN_F + 6] == (
        "Kp_fsha", "Ki_fsha", "Kd_fsha", "Kp_fema", "Ki_fema", "Kd_fema")


def test_sha_pushing_harder_first_sample_by_hand():
    """F_s = 3 kN > F_m = 1 kN: F_ref = 2 kN, e_fs = -1 kN, e_fm = +1 kN."""
    (out,) = _step(PID_FORCE, 3000.0, 1000.0)
    # first sample from rest: filtered rate d = b (e - 0), integral 0
    u11 = KP_S * -1000.0 + KD_S * B_T * -1000.0      # -2e-3 - 1.9048e-3 = -3.9048e-3 A
    u21 = KP_M * 1000.0 + KD_M * B_T * 1000.0        # 0.2 + 0.19048 = 0.39048 V
    assert math.isclose(u11, -3.9047619e-3, rel_tol=1e-7)    # the digits written above
    assert math.isclose(out[O_U11], u11, rel_tol=REL)
    assert math.isclose(out[O_U21], u21, rel_tol=REL)
    assert out[O_U11] < 0 < out[O_U21]                         # both reduce the fight
    # the position PIDs see no error; the commands are the force-loop outputs alone
    assert out[O_U1] == 0.0 and out[O_U2] == 0.0
    assert out[O_USV] == out[O_U11] and out[O_UM] == out[O_U21]
    # the gains of the sample: mid-range (K' = 0.5) without scheduling
    for got, want in zip(out[O_GAIN_F:O_GAIN_F + 6], (KP_S, KI_S, KD_S, KP_M, KI_M, KD_M),
                         strict=True):
        assert math.isclose(got, want, rel_tol=1e-15)          # (hi - lo) 0.5 + lo: 1 ulp


def test_second_sample_integral_and_filtered_rate_by_hand():
    """Constant forces: the second sample adds I = K_i e dt and the rate decays to a d_1."""
    o1, o2 = _step(PID_FORCE, 3000.0, 1000.0, n=2)
    e_s, e_m = -1000.0, 1000.0
    u11 = KP_S * e_s + KI_S * e_s * DT + KD_S * A_T * B_T * e_s
    u21 = KP_M * e_m + KI_M * e_m * DT + KD_M * A_T * B_T * e_m
    assert math.isclose(o2[O_U11], u11, rel_tol=REL)
    assert math.isclose(o2[O_U21], u21, rel_tol=REL)
    # the integral moves in the correcting direction too
    assert o2[O_U11] - KP_S * e_s - KD_S * A_T * B_T * e_s < 0
    assert o2[O_U21] - KP_M * e_m - KD_M * A_T * B_T * e_m > 0


def test_ema_pushing_harder_reverses_both_signs():
    (a,) = _step(PID_FORCE, 3000.0, 1000.0)
    (b,) = _step(PID_FORCE, 1000.0, 3000.0)
    assert b[O_U11] > 0 > b[O_U21]
    # e_f changes sign and nothing else: the outputs are exact negatives
    assert b[O_U11] == -a[O_U11] and b[O_U21] == -a[O_U21]


def test_common_load_is_not_fed_back():
    """F_s = F_m (any common load): e_fs = e_fm = 0, no correction."""
    for f in (5000.0, -2500.0):
        out, out2 = _step(PID_FORCE, f, f, n=2)
        assert out[O_U11] == 0.0 and out[O_U21] == 0.0
        assert out2[O_U11] == 0.0 and out2[O_U21] == 0.0


def test_only_the_difference_matters():
    """Adding a common force to both leaves the outputs unchanged (e_f = -+F_fight/2)."""
    (a,) = _step(PID_FORCE, 3000.0, 1000.0)
    (b,) = _step(PID_FORCE, 13000.0, 11000.0)
    assert math.isclose(a[O_U11], b[O_U11], rel_tol=REL)
    assert math.isclose(a[O_U21], b[O_U21], rel_tol=REL)


def test_without_force_loop_outputs_stay_zero():
    st = PID_FORCE.replace(force_loop=False)
    (out,) = _step(st, 3000.0, 1000.0)
    assert out[O_U11] == 0.0 and out[O_U21] == 0.0
    assert np.all(out[O_GAIN_F:O_GAIN_F + 6] == 0.0)          # block not written
    assert out[O_USV] == 0.0 and out[O_UM] == 0.0              # forces reach nothing else


def test_fuzzy_scheduled_force_loop_signs_and_gains():
    """With scheduling (intelligent, trajectory and feed-forward off to isolate the force
    loop), the gains are Eq. 21 with K' from the force scheduler's own Python API, and the
    signs are the same as without scheduling."""
    st = STRATEGIES["intelligent"].replace(trajectory=False, feedforward=False)
    fp = st.force
    for f_s, f_m in ((3000.0, 1000.0), (1000.0, 3000.0)):
        (out,) = _step(st, f_s, f_m)
        for o_u, o_g, e, names, act in ((O_U11, O_GAIN_F, 0.5 * (f_m - f_s),
                                         ("Kph", "Kih", "Kdh"), "sha"),
                                        (O_U21, O_GAIN_F + 3, 0.5 * (f_s - f_m),
                                         ("Kpm", "Kim", "Kdm"), "ema")):
            ev = FORCE.firing(fp.d_f1 * e, fp.d_f2 * B_T * e)   # first-sample rate b e
            gains = []
            for q, (name, z) in enumerate(zip(names, ("kp", "ki", "kd"), strict=True)):
                lo, hi = getattr(fp, f"{act}_{z}")
                gains.append((hi - lo) * ev.outputs[name] + lo)
                # K' from two implementations of the same inference: 1e-12
                assert math.isclose(out[o_g + q], gains[-1], rel_tol=1e-12, abs_tol=0.0)
            assert math.isclose(out[o_u], gains[0] * e + gains[2] * B_T * e, rel_tol=1e-12)
            assert np.sign(out[o_u]) == np.sign(e) != 0       # e_fs < 0 < e_fm for F_s > F_m


# ---- closed loop ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def step_runs():
    """The step scenario (5 s, 3.5 kN jerk load at 2.5 s) with pid+traj+ff, without and
    with the force loop (same tuned gains otherwise)."""
    st = STRATEGIES["pid+traj+ff"]
    return simulate(SCENARIOS["step"], st), simulate(SCENARIOS["step"],
                                                     st.replace(force_loop=True))


def test_force_loop_reduces_the_fight(step_runs):
    off, on = step_runs
    m_off, m_on = off.metrics(), on.metrics()
    assert m_on["force_fight_rms_kN"] < m_off["force_fight_rms_kN"]
    assert m_on["load_force_fight_peak_kN"] < m_off["load_force_fight_peak_kN"]
    # the run without the loop really logs no force-loop output
    assert np.all(off.raw("u_11") == 0.0) and np.all(off.raw("u_21") == 0.0)


def test_force_loop_output_opposes_the_fight_over_the_run(step_runs):
    _, on = step_runs
    fight = on.raw("F_s") - on.raw("F_m")
    dt = on.scenario.dt
    # <u_11, F_fight> < 0 (SHA backs off when it pushes harder), <u_21, F_fight> > 0
    assert np.sum(on.raw("u_11") * fight) * dt < 0
    assert np.sum(on.raw("u_21") * fight) * dt > 0
    # (the plain sums of u_11, u_21 against that of the fight are no law: the integral
    # part carries the sign of past errors, and with the fair-tuned sets the SHA output's
    # sum has the fight's sign while its inner product with the fight stays negative)


def test_logged_force_loop_outputs_follow_the_documented_pid(step_runs):
    """u_11, u_21 of every sample recomputed with numpy from the logged F_s, F_m: e_f =
    (F_s + F_m)/2 - F_own, mid-range gains, Tustin rate, Euler integral after the output."""
    _, on = step_runs
    assert on.counts[-2:].tolist() == [0.0, 0.0]   # no anti-windup hold (else I would differ)
    fp = STRATEGIES["pid+traj+ff"].force
    f_s, f_m = on.raw("F_s"), on.raw("F_m")
    dt = on.scenario.dt
    w = fp.omega_d
    a, b = (2 - w * dt) / (2 + w * dt), 2 * w / (2 + w * dt)
    for e, rng, col in ((0.5 * (f_s + f_m) - f_s, ("sha_kp", "sha_ki", "sha_kd"), "u_11"),
                        (0.5 * (f_s + f_m) - f_m, ("ema_kp", "ema_ki", "ema_kd"), "u_21")):
        kp, ki, kd = (0.5 * (getattr(fp, r)[0] + getattr(fp, r)[1]) for r in rng)
        de = np.diff(e, prepend=0.0)
        d = np.empty_like(e)
        acc = 0.0
        for k in range(e.size):          # d_k = a d_(k-1) + b (e_k - e_(k-1)), d_(-1) = 0
            acc = a * acc + b * de[k]
            d[k] = acc
        integral = np.concatenate(([0.0], np.cumsum(ki * e * dt)[:-1]))
        u = kp * e + integral + kd * d
        got = on.raw(col)
        # rounding only: the sum of 50000 integral increments and the gain products in
        # another association, relative to the output's range: 1e-12
        assert np.max(np.abs(got - u)) <= 1e-12 * np.max(np.abs(u)), col
        assert np.max(np.abs(u)) > 0
