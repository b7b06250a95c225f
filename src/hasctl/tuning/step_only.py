"""The step-only tuning problems: the protocol of the stored ``*_step_only.toml`` sets.

Before the fair-comparison protocol (:mod:`hasctl.tuning.problems`), the PID baseline and
the intelligent strategy were tuned on the step alone (:data:`TUNE_SCENARIO`) under the
linear stability constraint only, with the trajectory generator left at its documented
defaults. These problems keep that protocol available, so that the step-only files
regenerate and ``hasctl report --retune`` keeps comparing what the stored defaults of
the report were tuned by, until the report moves to the fair protocol:

- ``"pid"``: :data:`~hasctl.tuning.search.PID_SPACE`; feasible if the linear coupled
  closed loop is strictly stable (:func:`~hasctl.analysis.loop_stability.closed_loop_stable`);
- ``"intelligent"``: :data:`~hasctl.tuning.search.INTELLIGENT_SPACE` around the tuned
  PID gains; feasible if stable at the four corners of the ranges.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..analysis.loop_stability import closed_loop_stable, corner_gains
from ..controllers.gains import HAND_TUNED, GainSet
from ..controllers.ranges import ranges_around
from ..controllers.strategies import structure
from ..errors import ParameterError
from .search import INTELLIGENT_SPACE, PID_SPACE, Problem, intelligent_strategy, pid_strategy
from .settings import TUNE_SCENARIO

if TYPE_CHECKING:
    import control

__all__ = ["STEP_ONLY_SCENARIOS", "step_only_problem"]

STEP_ONLY_SCENARIOS = (TUNE_SCENARIO,)
"""The step-only protocol's one tuning scenario (weight 1)."""

_CONSTRAINT = "linear closed-loop stability (step-only protocol)"


def step_only_problem(strategy: str, lin: control.StateSpace, pid_gains: GainSet | None = None
                     ) -> Problem:
    """A tuning problem of the step-only protocol (module docstring).

    Parameters
    ----------
    strategy : {"pid", "intelligent"}
        What is tuned (the classical strategy was not tuned by this protocol).
    lin : control.StateSpace
        Coupled linear plant (SI units).
    pid_gains : GainSet, optional
        Centre gains of the intelligent ranges [A/m, V/m, ...] (required for
        ``"intelligent"``).

    Returns
    -------
    Problem
    """
    if strategy == "pid":
        space = PID_SPACE

        def build(x):
            return pid_strategy(space.to_gains(x, name="pso-tuned", source="hasctl tune"))

        def feasible(x):
            return closed_loop_stable(lin, space.to_gains(x))

        return Problem("pid", space, build, feasible, pid_strategy(HAND_TUNED), _CONSTRAINT)
    if strategy == "intelligent":
        if pid_gains is None:
            raise ParameterError("step_only_problem('intelligent'): pid_gains (the centre of "
                                 "the ranges [A/m, V/m, ...]) is required")
        space = INTELLIGENT_SPACE

        def build_i(x):
            return intelligent_strategy(space.to_physical(x), pid_gains)

        def feasible_i(x):
            return all(closed_loop_stable(lin, g) for g in corner_gains(build_i(x)))

        start = structure("intelligent").replace(gains=pid_gains,
                                                 ranges=ranges_around(pid_gains, 0.5, 1.5))
        return Problem("intelligent", space, build_i, feasible_i, start, _CONSTRAINT)
    raise ParameterError(f"step-only tuning strategy '{strategy}' is not allowed; allowed: pid, "
                         "intelligent (classical was not tuned by the step-only protocol)")
