"""Closed-loop effect of the force loops' sign: the documented sign reduces the force fight,
the opposite sign increases it - for each actuator's force loop alone and for both.

``tests/controllers/test_force.py`` pins the sign and size of ``u_11``, ``u_21`` for hand-made
measurements and shows that the loop lowers the fight on the step scenario. Here the
same strategy is run three times on a short step with the jerk load: force loop off,
on with the documented sign (``e_f = F_ref - F_own``), and on with every force gain
negated (the packed controller vector patched after ``pack_controller``; the
``ForceLoopParams`` validation rightly refuses negative gains). The hand-tuned force
gains (``DEFAULT_FORCE``, fight-loop bandwidth about ``k/2 (0.75 K_ph + 5.5e-3 K_pm)`` =
130 rad/s, docs: ``hasctl.controllers.force``) are used so that the effect is well above
the run-to-run arithmetic (the runs are deterministic; any difference is the loop's).
The SHA's and the EMA's loop contribute comparably (0.75 K_ph = 1.5e-6 against
5.5e-3 K_pm = 1.1e-6), so each is also run alone (the other's gains set to zero): a sign
error in one of them would otherwise hide behind the other.
"""

from __future__ import annotations

import pytest

import hasctl.simulation.job as job
from hasctl.controllers.force import DEFAULT_FORCE
from hasctl.controllers.kernels.layout import C_F0
from hasctl.controllers.strategies import STRATEGIES
from hasctl.simulation import SCENARIOS, JerkLoad, simulate

SCEN = SCENARIOS["step"].replace(duration=0.8, load=JerkLoad(start_time=0.6, hold_time=0.05))
_ZERO = {f"{act}_{k}": (0.0, 0.0) for act in ("sha", "ema") for k in ("kp", "ki", "kd")}
FORCE = {
    "both": DEFAULT_FORCE,
    "sha": DEFAULT_FORCE.__class__(**{**DEFAULT_FORCE.to_dict(),
                                      **{k: v for k, v in _ZERO.items() if k[:3] == "ema"}}),
    "ema": DEFAULT_FORCE.__class__(**{**DEFAULT_FORCE.to_dict(),
                                      **{k: v for k, v in _ZERO.items() if k[:3] == "sha"}}),
}
BASE = STRATEGIES["pid+traj+ff"]


def _negated(original):
    def pack(strategy, dt):
        cp, cs, tables = original(strategy, dt)
        cp = cp.copy()
        cp[C_F0:C_F0 + 12] *= -1.0          # the 6 (min, max) force-gain ranges
        return cp, cs, tables
    return pack


@pytest.fixture(scope="module", params=list(FORCE))
def fights(request):
    st = BASE.replace(force=FORCE[request.param])
    off = simulate(SCEN, st).metrics()
    on = simulate(SCEN, st.replace(force_loop=True)).metrics()
    mp = pytest.MonkeyPatch()
    mp.setattr(job, "pack_controller", _negated(job.pack_controller))
    try:
        flipped = simulate(SCEN, st.replace(force_loop=True)).metrics()
    finally:
        mp.undo()
    return request.param, st, (off, on, flipped)


def test_one_actuator_loops_are_what_they_say():
    assert FORCE["sha"].sha_kp == DEFAULT_FORCE.sha_kp and FORCE["sha"].ema_kp == (0.0, 0.0)
    assert FORCE["ema"].ema_ki == DEFAULT_FORCE.ema_ki and FORCE["ema"].sha_ki == (0.0, 0.0)


# mutation: kernels/step e_fs = f_ref - f_s -> f_s - f_ref -> fails
# mutation: kernels/step u_m = u2 + uff_m + u21 -> u2 + uff_m - u21 -> fails (the 'ema' runs;
#   with both loops on it survived a first version of this test: the SHA loop hid it)
# mutation: kernels/step f_ref = 0.5 (f_s + f_m) -> 0.5 (f_s - f_m) -> fails
@pytest.mark.parametrize("metric", ["force_fight_rms_kN", "load_force_fight_peak_kN",
                                    "initial_force_fight_peak_kN", "sync_error_rms_um"])
def test_documented_sign_reduces_the_fight_and_the_opposite_sign_raises_it(fights, metric):
    which, _st, runs = fights
    off, on, flipped = (m[metric] for m in runs)
    assert on < off < flipped, (which, on, off, flipped)
    # to first order in the force-loop gain the change of the fight is odd in the gain's
    # sign; the loops change the fight by 0.01-8 % here, so the second-order part is a
    # fraction of the first and the two changes agree within a factor 2 (measured
    # (flipped - off) / (off - on) = 0.91 .. 1.31); a loop that does nothing, or acts on
    # the wrong signal, breaks the ordering or the ratio
    ratio = (flipped - off) / (off - on)
    assert 0.5 < ratio < 2.0, (which, ratio)


def test_the_patch_reaches_the_loop(fights):
    """The negated run differs from the documented one (the patch was applied) and the run
    without the loop is unaffected by it (same as a run after the patch was undone)."""
    _which, st, (off, on, flipped) = fights
    assert flipped["force_fight_rms_kN"] != on["force_fight_rms_kN"]
    assert simulate(SCEN, st).metrics() == off
