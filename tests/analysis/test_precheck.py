"""The linear pre-check closes the loop actually run: user LTI blocks (position and force),
and says why it cannot when a loop runs a Python controller.

The reference poles are those of an independent python-control assembly of the same
discrete-time loop (``tests/_discrete_loop.py``).
"""

from __future__ import annotations

import warnings

import control
import numpy as np
import pytest

from _discrete_loop import pid_z, reference_rightmost, static
from hasctl.analysis.precheck import linear_precheck
from hasctl.cli import main
from hasctl.controllers.lti import lti_controller
from hasctl.controllers.python_controller import PythonController
from hasctl.controllers.strategies import STRATEGIES, load_strategy
from hasctl.errors import HasctlWarning, SimulationError
from hasctl.parameters import TABLE5
from hasctl.plant import Plant

UNSTABLE_LTI = 'base = "pid"\n[controllers.ema]\nnum = [2e6]\nden = [1]\n'
SHORT = ('name = "short"\nduration = 0.02\n[command]\nkind = "step"\n'
         '[load]\nenabled = false\n')


PID = STRATEGIES["pid"].gains
FORCE = STRATEGIES["intelligent-no-fuzzy"]


def _mid(pair):
    return 0.5 * (pair[0] + pair[1])


@pytest.mark.parametrize("case", ["ema", "sha", "sha_force", "ema_force"])
def test_an_unstable_user_block_of_each_kind_is_refused_at_the_reference_pole(case):
    g = PID
    if case == "ema":       # the example: EMA loop a static 2e6 V/m
        st = STRATEGIES["pid"].replace(ema_controller=lti_controller(
            control.tf([2e6], [1]), "ema"))
        ref = reference_rightmost(pid_z(g.sha.kp, g.sha.ki, g.sha.kd, g.sha.omega_d),
                                   static(2e6))
    elif case == "sha":     # SHA loop a static 1e4 A/m (the stored kp is 230 A/m)
        st = STRATEGIES["pid"].replace(sha_controller=lti_controller(
            control.tf([1e4], [1]), "sha"))
        ref = reference_rightmost(static(1e4),
                                   pid_z(g.ema.kp, g.ema.ki, g.ema.kd, g.ema.omega_d))
    else:                   # a force loop a static gain, the other force PID at mid-range
        fp, gf = FORCE.force, FORCE.gains
        k = 1e-3 if case == "sha_force" else 1.0      # [A/N] or [V/N]
        st = FORCE.replace(**{f"{case}_controller": lti_controller(control.tf([k], [1]),
                                                                    case)})
        other = "ema" if case == "sha_force" else "sha"
        pid_other = pid_z(_mid(getattr(fp, f"{other}_kp")), _mid(getattr(fp, f"{other}_ki")),
                           _mid(getattr(fp, f"{other}_kd")), fp.omega_d)
        c_fs, c_fm = (static(k), pid_other) if case == "sha_force" else (pid_other,
                                                                           static(k))
        ref = reference_rightmost(
            pid_z(gf.sha.kp, gf.sha.ki, gf.sha.kd, gf.sha.omega_d),
            pid_z(gf.ema.kp, gf.ema.ki, gf.ema.kd, gf.ema.omega_d), c_fs, c_fm)
    check = linear_precheck(st, TABLE5)
    assert ref.real > 0 and not check.stable
    (_label, ok, pole), = check.cases
    # two realisations of the same discrete loop (direct matrix assembly against
    # control.feedback of transfer functions): 1e-6 relative covers the eigen-solvers
    assert not ok and abs(pole - ref) <= 1e-6 * abs(ref)
    assert f"controllers.{case}" in check.message()
    with pytest.raises(SimulationError, match=r"pole .*rad/s.*--force runs it anyway"):
        check.enforce(force=False)
    with pytest.warns(HasctlWarning, match=r"running anyway \(--force\)"):
        check.enforce(force=True)
    # without the user's block the same strategy is stable: the block is what is checked
    base = st.replace(**{f"{case}_controller": None})
    assert linear_precheck(base, TABLE5).stable


def test_every_stored_strategy_passes_the_precheck():
    for name, st in STRATEGIES.items():
        assert linear_precheck(st, TABLE5).stable, name


def test_a_measured_input_block_is_in_the_checked_loop():
    """An EMA block reading its own force and velocity: the frozen loop against the
    continuous-time loop python-control's interconnect assembles (loop_margins)."""
    from hasctl.analysis.frozen import FrozenGains, frozen_loop, plant_visible_poles
    from hasctl.analysis.margins import loop_margins
    from hasctl.controllers.lti import LoopControllers
    c = lti_controller(control.ss([[-50.0]], [[1.0, 0.0, 0.0]], [[1e5]],
                                  [[2e4, 1e-2, -50.0]]), "ema", inputs=["e", "F", "v"])
    lc = LoopControllers.of(PID, ema=c)
    *_rest, A_cl = frozen_loop(Plant(TABLE5).linear(), TABLE5, FrozenGains(lc), "sha")
    mine = np.sort_complex(plant_visible_poles(A_cl, FrozenGains(lc)))
    ref = np.sort_complex(np.asarray(loop_margins(Plant(TABLE5), lc, "sha").poles))
    # same continuous loop, two assemblies: 1e-6 of the largest pole covers the
    # eigen-solvers on two realisations
    assert mine.shape == ref.shape
    assert np.max(np.abs(mine - ref)) <= 1e-6 * np.max(np.abs(ref))
    st = STRATEGIES["pid"].replace(ema_controller=c)
    assert len(linear_precheck(st, TABLE5).cases) == 1


def test_a_python_controller_is_not_checked_and_the_warning_says_why():
    def law(t, e, y):
        return 2e6 * e
    st = STRATEGIES["pid"].replace(ema_controller=PythonController(law, "ema"))
    check = linear_precheck(st, TABLE5)
    assert check.cases == () and "cannot be linearised" in check.unchecked
    for force in (False, True):
        with pytest.warns(HasctlWarning, match=r"not made: loop 'ema' \(.*law\) runs a "
                                               r"Python controller.*running unchecked"):
            check.enforce(force=force)


def test_cli_refuses_the_unstable_lti_strategy_and_force_runs_it(tmp_path, capsys):
    (tmp_path / "unstable_lti.toml").write_text(UNSTABLE_LTI, encoding="utf-8")
    (tmp_path / "short.toml").write_text(SHORT, encoding="utf-8")
    rc = main(["simulate", "--strategy", str(tmp_path / "unstable_lti.toml"),
               "--scenario", str(tmp_path / "short.toml"), "--json"])
    err = capsys.readouterr().err
    assert rc == 2
    assert "linear pre-check" in err and "controllers.ema" in err
    assert "pole 227.8 + 574.5j rad/s" in err      # value checked in the test above
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        rc = main(["simulate", "--strategy", str(tmp_path / "unstable_lti.toml"),
                   "--scenario", str(tmp_path / "short.toml"), "--json", "--force"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert "running anyway (--force)" in out.err


def test_toml_strategy_is_the_one_checked(tmp_path):
    (tmp_path / "s.toml").write_text(UNSTABLE_LTI, encoding="utf-8")
    assert not linear_precheck(load_strategy(tmp_path / "s.toml"), TABLE5).stable


def test_the_robustness_standard_reads_the_same_loop():
    """robustness() (the tuning constraint, the report's worst-case margins) closes the same
    loop as the pre-check: unstable with the EMA block, refused with a reason for a
    Python controller."""
    from hasctl.analysis.frozen import robustness
    from hasctl.errors import ParameterError
    st = STRATEGIES["pid"].replace(ema_controller=lti_controller(control.tf([2e6], [1]),
                                                                 "ema"))
    rob = robustness(st, TABLE5)
    assert rob.n_sets == 1 and not rob.all_stable and not rob.meets

    def law(t, e, y):
        return 0.0
    py = STRATEGIES["pid"].replace(ema_controller=PythonController(law, "ema"))
    with pytest.raises(ParameterError, match="Python controller .* no transfer function"):
        robustness(py, TABLE5)
