"""Linear pre-check of a run: is the frozen-gain closed loop stable before we simulate it?

A loop that diverges but stays finite to the end of a run would otherwise give
metrics of order 1e52. Before ``hasctl simulate`` starts, :func:`linear_precheck`
closes both PID position loops of the coupled linear plant (Eq. 4-15 linearised at
rest, limits inactive) with the strategy's gains frozen:

- a **fixed-gain** strategy (no fuzzy scheduling) is checked at its gains; an
  unstable closed loop is refused with its unstable pole (``--force`` runs it anyway,
  and the engine's divergence envelope then stops it);
- a **scheduled** strategy is checked at the four corners of its gain envelope
  (each loop at ``K_min`` or ``K_max``); an unstable corner is a warning, not a
  refusal (frozen-corner stability is neither necessary nor sufficient for a
  scheduled loop).

Feed-forward and trajectory shaping act outside the loop and cannot destabilise it;
the force loops of the intelligent strategy are not part of this check.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..controllers.strategies import Strategy
    from ..parameters import HASParameters
    from ..plant.options import PlantOptions

__all__ = ["PreCheck", "linear_precheck"]


@dataclass(frozen=True)
class PreCheck:
    """Outcome of :func:`linear_precheck`.

    Attributes
    ----------
    scheduled : bool
        The strategy schedules its gains (corners checked) or not (its gains checked).
    cases : tuple of (str, bool, complex)
        Per gain set checked: label, stable, the rightmost closed-loop pole [rad/s].
    """

    scheduled: bool
    cases: tuple

    @property
    def stable(self) -> bool:
        """Every checked gain set gives a strictly stable closed loop."""
        return all(ok for _label, ok, _p in self.cases)

    def message(self) -> str:
        """One line naming each unstable case and its rightmost pole (empty when stable)."""
        bad = [f"{label}: pole {_pole_text(p)}" for label, ok, p in self.cases if not ok]
        if not bad:
            return ""
        what = ("the frozen-gain closed loop at corners of the gain envelope is unstable"
                if self.scheduled else "the closed loop at these gains is unstable")
        return f"{what} ({'; '.join(bad)})"


def _pole_text(p: complex) -> str:
    return (f"{p.real:.4g} rad/s" if abs(p.imag) < 1e-12 * max(1.0, abs(p))
            else f"{p.real:.4g} {'+' if p.imag >= 0 else '-'} {abs(p.imag):.4g}j rad/s")


def linear_precheck(strategy: Strategy, params: HASParameters, options: PlantOptions | None = None
                   ) -> PreCheck:
    """Stability of the frozen-gain linear closed loop of a strategy on a plant.

    Parameters
    ----------
    strategy : Strategy
        The strategy to run (gains [A/m, V/m, ...]; ranges if scheduled).
    params : HASParameters
        The simulated plant's parameters (SI): the check is about the run, not
        about what the controller believes.
    options : PlantOptions, optional
        Plant options (valve law, efficiency placement); default the package's.

    Returns
    -------
    PreCheck
    """
    from ..plant import Plant
    from ..tuning.problems import closed_loop_stable_poles, corner_gains
    lin = Plant(params, options).linear() if options is not None else Plant(params).linear()
    if strategy.fuzzy:
        labels = ("SHA K_min, EMA K_min", "SHA K_min, EMA K_max", "SHA K_max, EMA K_min",
                  "SHA K_max, EMA K_max")
        sets = list(zip(labels, corner_gains(strategy), strict=True))
    else:
        sets = [(f"gains {strategy.gains.name}", strategy.gains)]
    cases = []
    for label, g in sets:
        ok, poles = closed_loop_stable_poles(lin, g)
        cases.append((label, ok, complex(poles[np.argmax(poles.real)])))
    return PreCheck(bool(strategy.fuzzy), tuple(cases))
