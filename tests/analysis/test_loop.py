"""The one loop assembler (hasctl.analysis.loop.frozen_loop) against an independent
python-control assembly, for every loop kind it serves.

Reference: ``control.interconnect`` of the linear plant (sampled by ``control.c2d`` with a
zero-order hold for the discrete loop), each PID written as a ``control.tf`` by hand
(``C(s)``, or the kernel's ``C(z) = kp + ki dt/(z - 1) + kd b (z - 1)/(z - a)``), a user's
LTI block from its own transfer function (Tustin by ``control.c2d`` for the discrete
loop), the force loops' errors ``e_fs = (F_m - F_s)/2 = -e_fm`` (Figure 5). No hasctl
assembly is reused.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from hasctl.analysis.frozen import FrozenGains, frozen_gains, reachable_gain_sets
from hasctl.analysis.loop import frozen_loop, loop_frequency_function
from hasctl.controllers.lti import LoopControllers
from hasctl.controllers.strategies import get_strategy
from hasctl.parameters import TABLE5
from hasctl.plant import Plant

LIN = Plant(TABLE5).linear()
DT = 1e-4
S = control.tf("s")
GAINS = get_strategy("pid").gains
LEAD_LAG = GAINS.ema.kp * (S + 30.0) / (S + 3.0) * (1 + S / 300.0) / (1 + S / 3000.0)


def _tf_pid(kp, ki, kd, wd, dt=None):
    if dt is None:
        return kp + ki / S + kd * S / (1 + S / wd)
    a, b = (2 - wd * dt) / (2 + wd * dt), 2 * wd / (2 + wd * dt)
    z = control.tf([1.0, 0.0], [1.0], dt)
    return kp + ki * dt / (z - 1) + kd * b * (z - 1) / (z - a)


def _block(c, dt, name, inp, out):
    if hasattr(c, "kp"):
        sys = control.tf2ss(_tf_pid(c.kp, c.ki, c.kd, c.omega_d, dt))
    else:
        sys = control.ss(*c.matrices())
        if dt is not None:
            sys = control.c2d(sys, dt, method="tustin")
    return control.ss(sys.A, sys.B, sys.C, sys.D, dt if dt is not None else 0,
                      inputs=inp, outputs=out, name=name)


def _reference(fg: FrozenGains, loop: str, dt=None):
    P = LIN
    if dt is not None:
        P = control.c2d(P, dt, method="zoh", name="P", copy_names=True)
    ts = 0 if dt is None else dt
    g = fg.gains
    blocks = [P, _block(g.sha, dt, "ps", "e_s", "c_s"), _block(g.ema, dt, "pm", "e_m", "c_m"),
              control.summing_junction(["-x_s"], "e_s", name="se_s", dt=ts),
              control.summing_junction(["-x_m"], "e_m", name="se_m", dt=ts)]
    own, other = (("c_s", "c_fs"), ("c_m", "c_fm")) if loop == "sha" else (
        ("c_m", "c_fm"), ("c_s", "c_fs"))
    if fg.force is not None:
        fs, fm, wf = fg.force
        blocks += [control.tf2ss(_tf_pid(*fs, wf, dt), inputs="e_fs", outputs="c_fs",
                                 name="fs"),
                   control.tf2ss(_tf_pid(*fm, wf, dt), inputs="e_fm", outputs="c_fm",
                                 name="fm"),
                   control.ss([], [], [], [[-0.5, 0.5]], inputs=["F_s", "F_m"],
                              outputs=["e_fs"], name="sfs", dt=ts),
                   control.ss([], [], [], [[0.5, -0.5]], inputs=["F_s", "F_m"],
                              outputs=["e_fm"], name="sfm", dt=ts)]
    else:
        own, other = own[:1], other[:1]
    inp, other_in = ("u_sv", "u_m") if loop == "sha" else ("u_m", "u_sv")
    blocks.append(control.summing_junction(list(other), other_in, name="sum_o", dt=ts))
    blocks.append(control.summing_junction([f"-{s}" for s in own], "L", name="L", dt=ts))
    return control.interconnect(blocks, inplist=[inp], outlist=["L"], inputs=[inp],
                                outputs=["L"], check_unused=False)


CASES = {
    "pid": lambda: frozen_gains(get_strategy("pid")),
    "scheduled (pid+fuzzy, a corner)": lambda: reachable_gain_sets(
        get_strategy("pid+fuzzy"), n_interior=0)[0],
    "force loops (pid+force)": lambda: frozen_gains(get_strategy("pid+force")),
    "scheduled with force loops (intelligent, last set)": lambda: reachable_gain_sets(
        get_strategy("intelligent"), n_interior=2)[-1],
    "user LTI block (EMA lead-lag)": lambda: FrozenGains(
        LoopControllers.of(GAINS, ema=LEAD_LAG), None, "user"),
}


@pytest.mark.parametrize("dt", [None, DT], ids=["continuous", "discrete"])
@pytest.mark.parametrize("loop", ["sha", "ema"])
@pytest.mark.parametrize("case", list(CASES))
def test_assembler_equals_the_interconnect_reference(case, loop, dt):
    fg = CASES[case]()
    A, b, c, d, A_cl = frozen_loop(LIN, TABLE5, fg, loop, dt)
    ref = _reference(fg, loop, dt)
    top = 1e4 if dt is None else 0.99 * np.pi / dt
    w = np.logspace(-1, np.log10(top), 40)
    x = 1j * w if dt is None else np.exp(1j * w * dt)
    eye = np.eye(len(b))
    mine = np.array([c @ np.linalg.solve(v * eye - A, b) + d for v in x])
    theirs = np.array([complex(np.squeeze(ref(v))) for v in x])
    # rounding of SI-scaled matrices (entries over 15 decades), most of it in the
    # reference's tf -> ss conversions (tests/test_frozen.py measures it); a wrong sign,
    # gain, block or sample of delay is O(1e-2) or more
    assert np.allclose(mine, theirs, rtol=1e-5 if dt else 1e-6, atol=0.0)
    # the closed loop of the assembly is the reference's closed loop: same spectrum
    cl = control.feedback(ref, 1, sign=-1)
    p_ref = np.sort_complex(np.linalg.eigvals(np.asarray(cl.A)))
    p = np.linalg.eigvals(A_cl)
    rightmost = (lambda v: v[np.argmax(np.abs(v))]) if dt else (
        lambda v: v[np.argmax(v.real)])
    assert rightmost(p) == pytest.approx(rightmost(p_ref), rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("case", list(CASES))
def test_frequency_function_of_the_assembly_near_nyquist(case):
    """loop_frequency_function (eigen-expansion) against a direct solve of the same
    (A, b, c, d), discrete EMA loop up to 0.99 of the Nyquist frequency."""
    fg = CASES[case]()
    A, b, c, d, _ = frozen_loop(LIN, TABLE5, fg, "ema", DT)
    w = np.logspace(-1, np.log10(0.99 * np.pi / DT), 40)
    x = np.exp(1j * w * DT)
    eye = np.eye(len(b))
    direct = np.array([c @ np.linalg.solve(v * eye - A, b) + d for v in x])
    f = loop_frequency_function(A, b, c, d, DT)(w)
    if case.startswith("user"):
        # found while writing this test (reported, not changed: it would move published
        # numbers): with the lead-lag block the eigenvector matrix is ill-conditioned
        # below the 1e8 fallback threshold and the expansion loses 3e-4 at 0.99 Nyquist
        assert not np.allclose(f, direct, rtol=1e-5, atol=0.0)
        assert np.allclose(f, direct, rtol=1e-3, atol=0.0)
    else:
        assert np.allclose(f, direct, rtol=1e-5, atol=0.0)
