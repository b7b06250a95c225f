"""What the particle-swarm optimiser returns: the result and its convergence history.

Split from :mod:`hasctl.tuning.pso` (the optimiser) so that each module holds one
concept; both names are importable from there as before.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

import numpy as np

from .checkpoint import json_settings, nullable

if TYPE_CHECKING:
    from collections.abc import Sequence

    import control
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["PSOHistory", "PSOResult"]


@dataclass(frozen=True, eq=False)
class PSOHistory:
    """Per-iteration convergence history (entry 0 is the initial swarm).

    Attributes
    ----------
    iteration : ndarray of int, shape (n_iter + 1,)
    best_cost : ndarray, shape (n_iter + 1,)
        Global best cost after the iteration [cost units]; ``inf`` while no
        feasible candidate has been found.
    mean_cost : ndarray, shape (n_iter + 1,)
        Mean of the finite costs evaluated in the iteration; ``nan`` if none.
    best_x : ndarray, shape (n_iter + 1, dim)
        Global best position after the iteration.
    evaluations, rejected, nonfinite : ndarray of int, shape (n_iter + 1,)
        Candidates evaluated by ``cost_batch``, rejected by ``constraint``
        before evaluation, and evaluated with a non-finite cost, per iteration.
    """

    iteration: np.ndarray
    best_cost: np.ndarray
    mean_cost: np.ndarray
    best_x: np.ndarray
    evaluations: np.ndarray
    rejected: np.ndarray
    nonfinite: np.ndarray

    def to_dict(self) -> dict:
        """JSON-ready dict; non-finite costs are ``null`` with a per-entry flag."""
        return {
            "iteration": self.iteration.tolist(),
            "best_cost": nullable(self.best_cost),
            "best_cost_is_inf": np.isinf(self.best_cost).tolist(),
            "mean_cost": nullable(self.mean_cost),
            "mean_cost_is_undefined": np.isnan(self.mean_cost).tolist(),
            "best_x": self.best_x.tolist(),
            "evaluations": self.evaluations.tolist(),
            "rejected": self.rejected.tolist(),
            "nonfinite": self.nonfinite.tolist(),
        }


@dataclass(frozen=True, eq=False)
class PSOResult:
    """Outcome of :func:`pso_minimize`.

    Attributes
    ----------
    x_best : ndarray, shape (dim,)
        Best position found (meaningless if ``feasible`` is False).
    cost_best : float
        Its cost; ``inf`` if no candidate was feasible and finite.
    n_iter : int
        Completed swarm updates (the initial swarm is iteration 0).
    n_evaluations : int
        Candidates passed to ``cost_batch`` in total.
    n_rejected : int
        Candidates rejected by ``constraint`` (never evaluated, cost ``inf``).
    n_nonfinite : int
        Evaluated candidates whose cost was NaN or +-inf (treated as ``inf``).
    stop_reason : {"max_iter", "stalled"}
        Why the run ended; ``stop_message`` says it in words.
    stop_message : str
    history : PSOHistory
    settings : dict
        Every setting of the run (bounds, seed, variant, coefficients, ...).
    """

    x_best: np.ndarray
    cost_best: float
    n_iter: int
    n_evaluations: int
    n_rejected: int
    n_nonfinite: int
    stop_reason: str
    stop_message: str
    history: PSOHistory
    settings: dict = field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        """True if a finite cost was found."""
        return bool(np.isfinite(self.cost_best))

    def to_dict(self) -> dict:
        """JSON-ready dict (``cost_best`` is ``null`` with ``cost_best_is_inf`` if infinite)."""
        return {
            "x_best": self.x_best.tolist(),
            "cost_best": self.cost_best if self.feasible else None,
            "cost_best_is_inf": not self.feasible,
            "n_iter": self.n_iter,
            "n_evaluations": self.n_evaluations,
            "n_rejected": self.n_rejected,
            "n_nonfinite": self.n_nonfinite,
            "stop_reason": self.stop_reason,
            "stop_message": self.stop_message,
            "history": self.history.to_dict(),
            "settings": json_settings(self.settings),
        }

    def plot(self, ax: Sequence[Axes] | None = None) -> control.ControlPlot:
        """Convergence plot: best and mean cost per iteration, normalised best position.

        Returns
        -------
        control.ControlPlot
            ``.figure`` is the matplotlib Figure, ``.axes`` its panels (python-control's
            convention, like :meth:`SimulationResult.plot`).
        """
        import matplotlib.pyplot as plt

        from .._plotting import control_plot

        h = self.history
        if ax is None:
            fig, (ax_c, ax_x) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
        else:
            ax_c, ax_x = ax
            fig = cast("Figure", ax_c.figure)
        ax_c.plot(h.iteration, h.best_cost, label="global best")
        ax_c.plot(h.iteration, h.mean_cost, ls="--", label="swarm mean (finite costs)")
        finite = np.concatenate([h.best_cost[np.isfinite(h.best_cost)],
                                 h.mean_cost[np.isfinite(h.mean_cost)]])
        if finite.size and np.all(finite > 0):
            ax_c.set_yscale("log")
        ax_c.set_ylabel("cost")
        ax_c.set_title(f"PSO ({self.settings.get('variant')}), stop: {self.stop_reason}")
        ax_c.legend()
        lo = np.array([b[0] for b in self.settings["bounds"]])
        hi = np.array([b[1] for b in self.settings["bounds"]])
        names = self.settings.get("names") or [f"x{i}" for i in range(lo.size)]
        xn = (h.best_x - lo) / (hi - lo)
        for i in range(lo.size):
            ax_x.plot(h.iteration, xn[:, i], label=names[i])
        ax_x.set_ylim(-0.02, 1.02)
        ax_x.set_xlabel("iteration")
        ax_x.set_ylabel("best position (0 = lower, 1 = upper bound)")
        ax_x.legend(fontsize="small", ncol=2)
        return control_plot(fig, [ax_c, ax_x])
