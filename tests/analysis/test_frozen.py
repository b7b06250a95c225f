"""The frozen-gain controller and the robustness standard (hasctl.analysis.frozen).

References independent of the code under test: the loop-at-a-time margins of
``hasctl.analysis.margins.loop_margins`` (built with ``control.interconnect``) for the
position loops alone, and a ``control.interconnect`` assembly with the PIDs written as
``control.tf`` for the loops with the force controllers.
"""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

from hasctl.analysis.frozen import (
    FrozenGains,
    frozen_gains,
    frozen_loop,
    frozen_margins,
    loop_frequency_function,
    reachable_gain_sets,
    robustness,
)
from hasctl.analysis.margins import loop_margins
from hasctl.controllers.ranges import KPRIME_UNIVERSE
from hasctl.controllers.strategies import STRATEGIES
from hasctl.parameters import TABLE5
from hasctl.plant import Plant

LIN = Plant(TABLE5).linear()


@pytest.mark.parametrize("loop", ["sha", "ema"])
def test_position_loops_match_loop_margins(loop):
    fg = frozen_gains(STRATEGIES["pid"])
    m = frozen_margins(LIN, TABLE5, fg, loop, quick=False)
    ref = loop_margins(Plant(TABLE5), STRATEGIES["pid"].gains, loop)
    # same loop, two assemblies (direct here, control.interconnect there) and two
    # evaluations (eigen-expansion here, LU solves there): 1e-9 relative covers the
    # rounding of both on the same default grid and root refinement
    for a, b in ((m.gain_margin_db, ref.gain_margin_db),
                 (m.phase_margin_deg, ref.phase_margin_deg),
                 (m.sensitivity_peak, ref.sensitivity_peak)):
        assert a == pytest.approx(b, rel=1e-9)


def _tf_pid(kp, ki, kd, wd, dt=None):
    if dt is None:
        s = control.tf("s")
        return kp + ki / s + kd * s / (1 + s / wd)
    # the kernel's PID by hand (docs of hasctl.controllers.kernels.pid): forward-Euler
    # integral after the output, Tustin filter d_k = a d_{k-1} + b (e_k - e_{k-1})
    a, b = (2 - wd * dt) / (2 + wd * dt), 2 * wd / (2 + wd * dt)
    z = control.tf([1.0, 0.0], [1.0], dt)
    return kp + ki * dt / (z - 1) + kd * b * (z - 1) / (z - a)


def _interconnect_loop(fg: FrozenGains, loop: str, dt=None):
    """L at the broken input, assembled by control.interconnect from tf PIDs (with ``dt``:
    the plant sampled by control.c2d with a zero-order hold, the PIDs in z)."""
    P = Plant(TABLE5).linear()
    if dt is not None:
        P = control.c2d(P, dt, method="zoh", name="P", copy_names=True)
    g = fg.gains
    (fs, fm, wf) = fg.force
    ts = 0 if dt is None else dt
    blocks = [P,
              control.tf2ss(_tf_pid(g.sha.kp, g.sha.ki, g.sha.kd, g.sha.omega_d, dt),
                            inputs="e_s", outputs="c_s", name="ps"),
              control.tf2ss(_tf_pid(g.ema.kp, g.ema.ki, g.ema.kd, g.ema.omega_d, dt),
                            inputs="e_m", outputs="c_m", name="pm"),
              control.tf2ss(_tf_pid(*fs, wf, dt), inputs="e_fs", outputs="c_fs", name="fs"),
              control.tf2ss(_tf_pid(*fm, wf, dt), inputs="e_fm", outputs="c_fm", name="fm"),
              control.summing_junction(["-x_s"], "e_s", name="se_s", dt=ts),
              control.summing_junction(["-x_m"], "e_m", name="se_m", dt=ts),
              control.ss([], [], [], [[-0.5, 0.5]], inputs=["F_s", "F_m"], outputs=["e_fs"],
                         name="sfs", dt=ts),
              control.ss([], [], [], [[0.5, -0.5]], inputs=["F_s", "F_m"], outputs=["e_fm"],
                         name="sfm", dt=ts)]
    if loop == "sha":
        blocks.append(control.summing_junction(["c_m", "c_fm"], "u_m", name="sum_um", dt=ts))
        blocks.append(control.summing_junction(["-c_s", "-c_fs"], "L", name="L", dt=ts))
        inp = "u_sv"
    else:
        blocks.append(control.summing_junction(["c_s", "c_fs"], "u_sv", name="sum_usv",
                                               dt=ts))
        blocks.append(control.summing_junction(["-c_m", "-c_fm"], "L", name="L", dt=ts))
        inp = "u_m"
    return control.interconnect(blocks, inplist=[inp], outlist=["L"], inputs=[inp],
                                outputs=["L"], check_unused=False)


@pytest.mark.parametrize("loop", ["sha", "ema"])
@pytest.mark.parametrize("which", [0, 70, -1])
def test_force_loops_match_an_interconnect_assembly(loop, which):
    st = STRATEGIES["intelligent"]
    fg = reachable_gain_sets(st, n_interior=2)[which]
    A, b, c, d, _ = frozen_loop(LIN, TABLE5, fg, loop)
    ref = _interconnect_loop(fg, loop)
    w = np.logspace(-1, 4, 40)
    mine = loop_frequency_function(A, b, c, d)(w)
    theirs = np.array([complex(np.squeeze(ref(1j * x))) for x in w])
    # two realisations of the same loop: the relative error is rounding of the SI-scaled
    # matrices (entries over 15 decades). The interconnect side (tf PIDs converted to
    # state space by python-control) carries most of it at low frequency, where the
    # integral paths dominate: with the fair-tuned set it reaches 2.8e-7 at 0.1 rad/s,
    # while frozen_loop agrees with a balanced direct solve c (jwI - A)^-1 b to 5e-10
    # (measured); 1e-6 leaves room for the reference, a wrong sign or gain is O(1)
    assert np.allclose(mine, theirs, rtol=1e-6, atol=0.0)


@pytest.mark.parametrize("loop", ["sha", "ema"])
@pytest.mark.parametrize("which", [0, 70, -1])
def test_discrete_force_loops_match_an_interconnect_assembly(loop, which):
    """The discrete-time frozen loop (the robustness standard) against python-control:
    the plant sampled by control.c2d, the PIDs written in z by hand."""
    dt = 1e-4
    fg = reachable_gain_sets(STRATEGIES["intelligent"], n_interior=2)[which]
    A, b, c, d, _ = frozen_loop(LIN, TABLE5, fg, loop, dt)
    ref = _interconnect_loop(fg, loop, dt)
    w = np.logspace(-1, np.log10(0.99 * np.pi / dt), 40)
    mine = loop_frequency_function(A, b, c, d, dt)(w)
    theirs = np.array([complex(np.squeeze(ref(np.exp(1j * x * dt)))) for x in w])
    # as the continuous test (rounding of SI-scaled matrices, most of it in the
    # reference's tf -> ss conversion), plus the z - 1 ~ j w dt cancellation of the
    # integrators at 0.1 rad/s (1e-5 of unity: a digit more of rounding); measured
    # below 1e-6; a wrong sign, gain or missing sample of delay is O(1e-2) or more
    assert np.allclose(mine, theirs, rtol=1e-5, atol=0.0)


def test_discrete_standard_of_the_pid_equals_the_interconnect_assembly():
    """frozen_loop(dt) for the pid against the same discrete loop wired from P_d(z) and the
    kernel's C(z) by control.interconnect (tests/_reference_loops.reference_pid_loops)."""
    from _reference_loops import reference_pid_loops
    st = STRATEGIES["pid"]
    w = np.geomspace(0.1, 3e4, 60)
    for loop in ("sha", "ema"):
        A, b, c, d, _ = frozen_loop(LIN, TABLE5, frozen_gains(st), loop, 1e-4)
        mine = loop_frequency_function(A, b, c, d, 1e-4)(w)
        r = reference_pid_loops(TABLE5, st.gains, 1e-4, loop).frequency_response(w)
        ref = np.asarray(r.frdata if hasattr(r, "frdata") else r.fresp)[0, 0, :]
        # two assemblies of one loop; the reference's rounding near z = 1 (1.2e-6 measured)
        assert np.allclose(mine, ref, rtol=3e-6, atol=0.0)


@pytest.mark.parametrize("name", ["pid", "classical", "intelligent"])
def test_no_phase_crossover_hides_at_nyquist(name):
    """The discrete grid stops at 0.999 of Nyquist, where L is real: if L(-1) were
    negative with |L| > 10^(-GM/20) the gain margin would be set there and missed."""
    dt = 1e-4
    rob = robustness(STRATEGIES[name], TABLE5)
    for fg in reachable_gain_sets(STRATEGIES[name], n_interior=4):
        for loop in ("sha", "ema"):
            A, b, c, d, _ = frozen_loop(LIN, TABLE5, fg, loop, dt)
            L = complex(loop_frequency_function(A, b, c, d, dt)(np.array([np.pi / dt]))[0])
            assert abs(L.imag) < 1e-9 * max(1.0, abs(L))          # real at z = -1
            gm = rob.worst[loop]["gain_margin_db"]
            assert L.real > 0 or abs(L) < 10 ** (-gm / 20), (fg.label, loop, L)


def test_discrete_and_continuous_standards_side_by_side():
    """The sampled loop loses phase (zero-order hold ~ w dt/2) and so gain margin: each
    loop's discrete GM is below its continuous one, by about the hold's phase at the
    phase crossover turned into gain through the loop's slope (a few tenths of a dB at
    w_pc ~ 1e3 rad/s, dt = 1e-4 s); the PM moves less (lower crossover)."""
    from hasctl.analysis.requirements import Requirements
    for name in ("pid", "classical", "intelligent"):
        st = STRATEGIES[name]
        cont = robustness(st, TABLE5, requirements=Requirements(sample_time_s=None))
        disc = robustness(st, TABLE5)
        for loop in ("sha", "ema"):
            gc, gd = cont.worst[loop]["gain_margin_db"], disc.worst[loop]["gain_margin_db"]
            pc, pd = (cont.worst[loop]["phase_margin_deg"],
                      disc.worst[loop]["phase_margin_deg"])
            # bounds: a hold at 1e4 Hz costs 0.05-2 dB here; 1 deg bounds the PM change at
            # crossovers below 300 rad/s (w dt/2 = 0.86 deg)
            assert 0.05 < gc - gd < 2.0, (name, loop, gc, gd)
            assert 0.0 <= pc - pd < 1.0, (name, loop, pc, pd)


def test_reachable_sets_of_a_scheduled_strategy():
    st = STRATEGIES["intelligent"]
    sets = reachable_gain_sets(st, n_interior=5)
    assert len(sets) == 64 * 2 + 1 + 5
    lo_k, hi_k = KPRIME_UNIVERSE
    r = st.ranges
    # the all-minus corner: every gain K_min + 0.1 (K_max - K_min), by hand
    first = sets[0]
    assert first.gains.sha.kp == pytest.approx(r.sha_kp[0] + lo_k * (r.sha_kp[1] - r.sha_kp[0]),
                                               rel=1e-15)
    assert first.gains.ema.ki == pytest.approx(r.ema_ki[0] + lo_k * (r.ema_ki[1] - r.ema_ki[0]),
                                               rel=1e-15)
    # the force gains of the "force max" variant of that corner are at K' = 1.15
    fmax = sets[1]
    fkp = st.force.sha_kp
    assert fmax.force[0][0] == pytest.approx(fkp[0] + hi_k * (fkp[1] - fkp[0]), rel=1e-15)
    assert first.gains.sha.omega_d == st.gains.sha.omega_d
    assert len(reachable_gain_sets(STRATEGIES["pid"])) == 1


def test_robustness_flags_a_loop_below_the_requirement():
    st = STRATEGIES["pid"]
    ok = robustness(st, TABLE5)
    # the stored pid is tuned under this standard (the tuning constraint): it meets it
    assert ok.meets and ok.all_stable and ok.n_sets == 1
    # 2.5x the EMA gains: the loop-at-a-time EMA margin falls (13.4 dB -> about 5.5 dB)
    g = st.gains
    hot = dataclasses.replace(g, ema=dataclasses.replace(g.ema, kp=g.ema.kp * 2.5,
                                                         ki=g.ema.ki * 2.5, kd=g.ema.kd * 2.5))
    from hasctl.analysis.sweep import discrete_margins
    bad = robustness(st.replace(gains=hot), TABLE5)
    # the standard's loop is the discrete one: the reference is its transfer-function
    # assembly (hasctl.analysis.sweep); different grids, both root-refined: 1e-6
    ref = discrete_margins("ema", hot, TABLE5).gain_margin_db
    assert bad.worst["ema"]["gain_margin_db"] == pytest.approx(ref, rel=1e-6)
    assert bad.meets == (ref >= 6.0) and not bad.meets


def _force_set():
    from hasctl.analysis.frozen import reachable_gain_sets
    return reachable_gain_sets(STRATEGIES["intelligent"])[0]


def test_neutral_mode_of_three_integrators_by_hand():
    """Position integrators I_s, I_m and the shared force integrator z act on u_sv, u_m
    through ki_s I_s + ki_fs z and ki_m I_m - ki_fm z: the direction
    (I_s, I_m, z) = (-ki_fs / ki_s, ki_fm / ki_m, 1) changes neither input."""
    from hasctl.analysis.frozen import _controller, neutral_controller_modes
    fg = _force_set()
    N = neutral_controller_modes(fg)
    assert N.shape == (6, 1)
    (_skp, s_ki, _skd), (_mkp, m_ki, _mkd), _wf = fg.force
    hand = np.zeros(6)          # states: [I_s, D_s, I_m, D_m, z, D_f]
    hand[[0, 2, 4]] = (-s_ki / fg.gains.sha.ki, m_ki / fg.gains.ema.ki, 1.0)
    hand /= np.linalg.norm(hand)
    v = N[:, 0] * np.sign(N[4, 0])
    # an SVD null vector of a row-scaled matrix: rounding of the 1e-7..1e5 gains only
    np.testing.assert_allclose(v, hand, atol=1e-9)
    Ak, _Bk, Ck, _Dk = _controller(fg)
    assert np.abs(Ak @ hand).max() == 0.0 and np.abs(Ck @ hand).max() < 1e-12
    # without force loops there is none
    from hasctl.analysis.frozen import frozen_gains
    assert neutral_controller_modes(frozen_gains(STRATEGIES["pid"])).shape[1] == 0


@pytest.mark.parametrize("loop", ["sha", "ema"])
def test_plant_visible_poles_drop_exactly_one_zero(loop):
    from hasctl.analysis.frozen import plant_visible_poles
    fg = _force_set()
    _A, _b, _c, _d, A_cl = frozen_loop(LIN, TABLE5, fg, loop)
    full = np.linalg.eigvals(A_cl)
    kept = plant_visible_poles(A_cl, fg)
    assert len(kept) == len(full) - 1
    i0 = np.argmin(np.abs(full))
    assert abs(full[i0]) < 1e-6                    # the neutral mode (rounding only)
    rest = np.delete(full, i0)
    # the same spectrum through an orthogonal similarity: eigen-solver rounding,
    # relative to each pole's size (poles span 1e-1 .. 1e5 rad/s)
    for p in rest:
        assert np.min(np.abs(kept - p)) <= 1e-6 * max(1.0, abs(p))


def test_a_real_unstable_mode_still_counts_with_force_loops():
    """Deflating the neutral mode must not hide instability: SHA ki x 1e4 with the
    force loops on is unstable (as without them, test_reliability_ii's pole)."""
    import dataclasses

    from hasctl.analysis.frozen import plant_visible_poles
    from hasctl.analysis.interconnect import is_stable
    fg = _force_set()
    bad = dataclasses.replace(fg, gains=dataclasses.replace(
        fg.gains, sha=dataclasses.replace(fg.gains.sha, ki=1e7)))
    _A, _b, _c, _d, A_cl = frozen_loop(LIN, TABLE5, bad, "sha")
    assert not is_stable(plant_visible_poles(A_cl, bad))


def test_nothing_is_dropped_when_the_direction_is_not_invariant():
    """A matrix that does not annihilate the neutral direction keeps its full spectrum."""
    from hasctl.analysis.frozen import plant_visible_poles
    fg = _force_set()
    _A, _b, _c, _d, A_cl = frozen_loop(LIN, TABLE5, fg, "sha")
    bent = A_cl.copy()
    bent[-2, -2] -= 1.0     # the force integrator (shared state z) now leaks: not neutral
    assert len(plant_visible_poles(bent, fg)) == A_cl.shape[0]
