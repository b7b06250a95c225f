"""Linear pre-check of a run: is the frozen-gain closed loop stable before we simulate it?

A loop that diverges but stays finite to the end of a run would otherwise give
metrics of order 1e52. Before ``hasctl simulate`` starts, :func:`linear_precheck`
closes the loop the run will actually run, on the coupled linear plant (Eq. 4-15
linearised at rest, limits inactive), with the strategy's gains frozen: the
discrete-time loop at the run's sample rate, as the compiled loop computes it (the
plant with a zero-order hold, the controller as the kernel runs it;
:func:`hasctl.analysis.frozen.frozen_loop`, the machinery of the robustness standard).
That loop holds

- both position controllers: the PIDs, or a user's own LTI block in a loop
  (``[controllers.sha]``, ``[controllers.ema]``, :mod:`hasctl.controllers.lti`, its
  measured force and velocity inputs included);
- the force loops when the strategy has them: the force PIDs, or a user's own force
  controller (``[controllers.sha_force]``, ``[controllers.ema_force]``).

Then

- a **fixed-gain** strategy (no fuzzy scheduling) is checked at its gains (force PIDs
  at mid-range, ``K' = 0.5``, as the kernel runs them); an unstable closed loop is
  refused with its unstable pole (``--force`` runs it anyway, and the engine's
  divergence envelope then stops it);
- a **scheduled** strategy is checked at the four corners of its gain envelope (each
  actuator's position and force gains at ``K_min`` or ``K_max``; a loop that runs a
  user's block keeps it at every corner); an unstable corner is a warning, not a
  refusal (frozen-corner stability is neither necessary nor sufficient for a
  scheduled loop);
- a loop that runs a **Python controller**
  (:class:`hasctl.controllers.python_controller.PythonController`) has no transfer
  function: nothing can be checked, and the pre-check says so (a warning with that
  reason, never a refusal: the divergence envelope still stops a run that leaves the
  physical envelope).

Feed-forward and trajectory shaping act outside the loop and cannot destabilise it.
The poles are reported as the equivalent continuous poles ``ln(z)/dt`` [rad/s]
(:func:`hasctl.analysis.frozen.equivalent_poles`), so that they read like those of the
continuous-time analyses (for slow poles they agree to ``O(omega dt)``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions

__all__ = ["PreCheck", "linear_precheck", "DEFAULT_SAMPLE_RATE"]

DEFAULT_SAMPLE_RATE = 10_000.0
"""Sample rate [Hz] of the pre-checked loop when none is given (the scenarios' default)."""


@dataclass(frozen=True)
class PreCheck:
    """Outcome of :func:`linear_precheck`.

    Attributes
    ----------
    scheduled : bool
        The strategy schedules its gains (corners checked) or not (its gains checked).
    cases : tuple of (str, bool, complex)
        Per gain set checked: label, stable, the rightmost closed-loop pole [rad/s]
        (equivalent continuous pole of the discrete-time loop).
    unchecked : str
        Why the loop could not be checked (a loop runs a Python controller); empty when
        it was checked.
    sample_rate : float
        Sample rate of the checked discrete-time loop [Hz].
    """

    scheduled: bool
    cases: tuple
    unchecked: str = ""
    sample_rate: float = DEFAULT_SAMPLE_RATE

    @property
    def stable(self) -> bool:
        """Every checked gain set gives a strictly stable closed loop (True when nothing
        could be checked: see :attr:`unchecked`)."""
        return all(ok for _label, ok, _p in self.cases)

    def message(self) -> str:
        """One line naming each unstable case and its rightmost pole, or why nothing was
        checked (empty when stable)."""
        if self.unchecked:
            return f"not made: {self.unchecked}"
        bad = [f"{label}: pole {_pole_text(p)}" for label, ok, p in self.cases if not ok]
        if not bad:
            return ""
        loop = f"the discrete-time loop at {self.sample_rate:g} Hz"
        what = (f"{loop} is unstable at corners of the gain envelope" if self.scheduled
                else f"{loop} is unstable at these gains")
        return f"{what} ({'; '.join(bad)})"

    def enforce(self, force: bool = False, flag: str = "--force") -> None:
        """Refuse an unstable fixed-gain loop; warn about an unstable scheduled corner or an
        unchecked loop.

        Parameters
        ----------
        force : bool
            Run an unstable fixed-gain loop anyway (a warning instead of the refusal).
        flag : str
            How the caller's interface spells ``force`` (named in the messages).

        Raises
        ------
        SimulationError
            A fixed-gain strategy whose checked loop is unstable, without ``force``.
        """
        from ..errors import HasctlWarning, SimulationError
        if self.unchecked:
            warnings.warn(f"linear pre-check {self.message()}; running unchecked",
                          HasctlWarning, stacklevel=3)
            return
        if self.stable:
            return
        if self.scheduled or force:
            warnings.warn(f"linear pre-check: {self.message()}; running anyway"
                          + ("" if self.scheduled else f" ({flag})"), HasctlWarning,
                          stacklevel=3)
            return
        raise SimulationError(f"linear pre-check: {self.message()}; refusing to run (a "
                              f"diverging run gives meaningless numbers); {flag} runs it "
                              "anyway")


def _pole_text(p: complex) -> str:
    return (f"{p.real:.4g} rad/s" if abs(p.imag) < 1e-12 * max(1.0, abs(p))
            else f"{p.real:.4g} {'+' if p.imag >= 0 else '-'} {abs(p.imag):.4g}j rad/s")


def _python_reason(strategy: Strategy) -> str:
    loops = strategy.python_loops
    if not loops:
        return ""
    names = ", ".join(f"'{loop}' ({getattr(strategy, f'{loop}_controller').name})"
                      for loop in loops)
    return (f"loop {names} runs a Python controller, which cannot be linearised (no "
            "transfer function), so the closed loop's stability is not known")


def checked_gain_sets(strategy: Strategy) -> list:
    """The frozen controllers the pre-check closes the loop with.

    Parameters
    ----------
    strategy : Strategy
        A strategy without Python controllers.

    Returns
    -------
    list of hasctl.analysis.frozen.FrozenGains
        One (its gains) for a fixed-gain strategy; the four corners ``(SHA K_min|K_max,
        EMA K_min|K_max)``, position and force gains together, for a scheduled one; each
        with the strategy's own LTI blocks in the loops that run them.
    """
    from .frozen import FrozenGains, _force_at, _own_controllers, _own_force, frozen_gains
    from .loop_stability import corner_gains
    own = [loop for loop, c in strategy.own_controllers.items() if c is not None]
    with_own = f" with own controllers.{', controllers.'.join(own)}" if own else ""
    if not strategy.fuzzy:
        fg = frozen_gains(strategy)
        return [FrozenGains(fg.gains, fg.force, f"gains {strategy.gains.name}{with_own}",
                            fg.force_controllers)]
    out = []
    for (a, b), g in zip(((0, 0), (0, 1), (1, 0), (1, 1)), corner_gains(strategy),
                         strict=True):
        label = f"SHA {('K_min', 'K_max')[a]}, EMA {('K_min', 'K_max')[b]}{with_own}"
        force = _force_at(strategy.force, a, b) if strategy.force_loop else None
        out.append(FrozenGains(_own_controllers(strategy, g), force, label,
                               _own_force(strategy)))
    return out


def linear_precheck(strategy: Strategy, params: HASParameters, options: PlantOptions | None = None,
                    sample_rate: float | None = None) -> PreCheck:
    """Stability of the frozen-gain linear closed loop a strategy runs on a plant.

    Parameters
    ----------
    strategy : Strategy
        The strategy to run (gains [A/m, V/m, ...]; ranges if scheduled; its own LTI
        position and force controllers, if any).
    params : HASParameters
        The simulated plant's parameters (SI): the check is about the run, not
        about what the controller believes.
    options : PlantOptions, optional
        Plant options (valve law, efficiency placement); default the package's.
    sample_rate : float, optional
        Controller sample rate of the run [Hz] (the scenario's); default
        :data:`DEFAULT_SAMPLE_RATE`.

    Returns
    -------
    PreCheck
        ``unchecked`` set (and no cases) when a loop runs a Python controller.
    """
    from ..plant import Plant
    from .frozen import frozen_loop, plant_visible_poles
    from .interconnect import is_stable
    fs = DEFAULT_SAMPLE_RATE if sample_rate is None else float(sample_rate)
    reason = _python_reason(strategy)
    if reason:
        return PreCheck(bool(strategy.fuzzy), (), reason, fs)
    dt = 1.0 / fs
    lin = Plant(params, options).linear() if options is not None else Plant(params).linear()
    cases = []
    for fg in checked_gain_sets(strategy):
        with np.errstate(all="ignore"):
            _A, _b, _c, _d, A_cl = frozen_loop(lin, params, fg, "sha", dt)
        if np.all(np.isfinite(A_cl)):
            poles = plant_visible_poles(A_cl, fg, dt)
        else:       # a plant mode so fast that its zero-order hold overflows
            poles = _continuous_poles(lin, params, fg)
        ok = is_stable(poles)
        cases.append((fg.label, ok, complex(poles[np.argmax(poles.real)])))
    return PreCheck(bool(strategy.fuzzy), tuple(cases), "", fs)


def _continuous_poles(lin, params, fg) -> np.ndarray:
    """Closed-loop poles of the continuous-time loop [rad/s] (the open-loop plant's when a
    controller is discrete): the fallback when the discretised plant is not finite."""
    from ..errors import ParameterError
    from .frozen import frozen_loop, plant_visible_poles
    try:
        *_lp, A_cl = frozen_loop(lin, params, fg, "sha", None)
        return plant_visible_poles(A_cl, fg)
    except ParameterError:
        return np.linalg.eigvals(np.asarray(lin.A, dtype=float))
